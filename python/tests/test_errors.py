"""Bad input raises a typed exception carrying the library's message, never a crash of the interpreter."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import sphygmo
from sphygmo import analysis
from sphygmo.errors import (
    AnalysisError,
    ConfigError,
    LibraryError,
    NetworkError,
    ParameterError,
    SolverError,
    SphygmoError,
)

from conftest import REPO

BROKEN = sorted((REPO / "tests" / "broken-networks").glob("*.toml"))


def test_the_hierarchy():
    for cls in (NetworkError, ParameterError, ConfigError, AnalysisError):
        assert issubclass(cls, SphygmoError) and issubclass(cls, ValueError)
    for cls in (SolverError, LibraryError, sphygmo.EstimationError):
        assert issubclass(cls, SphygmoError) and issubclass(cls, RuntimeError)


@pytest.mark.parametrize("path", BROKEN, ids=[p.stem for p in BROKEN])
def test_every_broken_network_is_a_network_error_with_the_expected_message(path: Path):
    data = path.read_bytes()
    expected = re.match(rb"# expect: (.*)\n", data).group(1).decode()
    with pytest.raises(NetworkError) as e:
        sphygmo.Network.from_toml(data)
    assert expected in str(e.value)


def test_bad_toml_text():
    with pytest.raises(NetworkError, match="TOML parse error at line 1, column 8"):
        sphygmo.Network.from_toml("name = \n")
    with pytest.raises(TypeError):
        sphygmo.Network.from_toml(42)  # type: ignore[arg-type]


def test_openbf_errors_name_the_file(tmp_path):
    with pytest.raises(NetworkError, match="cannot read .*missing.yaml"):
        sphygmo.Network.from_openbf(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("project_name: x\nnetwork: [\n")
    with pytest.raises(NetworkError, match="bad.yaml"):
        sphygmo.Network.from_openbf(bad, inlet=REPO / "tests" / "openbf" / "bifurcation_inlet.dat")


@pytest.fixture(scope="module")
def net():
    return sphygmo.Network.standard()


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        ({"heart_rate": 70}, ParameterError, "unknown parameter `heart_rate`; known: hr, elv_max"),
        ({"hr": 500}, ParameterError, "hr = 500 bpm is outside its allowed range [20, 200] bpm"),
        ({"hr": float("nan")}, ParameterError, "hr = NaN bpm is outside its allowed range"),
        ({"hr": "fast"}, ParameterError, "parameter `hr`: 'fast' is not a number"),
        ({"svr": 50.0}, ParameterError, "svr = 50 PRU: svr_scale = 54.79"),
        ({"edv": 100.0}, ParameterError, "`edv` is an estimation parameter of the reduced model; pass reduced=True"),
        ({"reduced": True, "edv": 5.0}, ConfigError, "the end-diastolic volume must lie in [20, 300] ml"),
        ({"svr": 1.0, "svr_scale": 1.0}, ParameterError, "give svr (PRU) or svr_scale, not both"),
        ({"friction": "sticky"}, ConfigError, 'friction must be "poiseuille" or "zielke", not "sticky"'),
        ({"wall": "rigid"}, ConfigError, 'wall must be "elastic" or "viscoelastic", not "rigid"'),
        ({"beats": 0}, ConfigError, "beats must lie in 1..=10000, got 0"),
        ({"tolerance": 2.0}, ConfigError, "tolerance must lie in (0, 1)"),
        ({"cfl": 1.5}, ConfigError, "the CFL factor must lie in [0.01, 1], got 1.5"),
        ({"probes": [(999, 0.5)]}, ConfigError, "probe (999, 0.5): no segment with id 999"),
        ({"probes": [(1, 1.5)]}, ConfigError, "probe (1, 1.5): the fraction along the segment must lie in [0, 1], got 1.5"),
        ({"probes": [(1,)]}, ConfigError, "is not (segment id, fraction)"),
    ],
)
def test_bad_runs_are_refused_before_they_start(net, kwargs, error, message):
    with pytest.raises(error) as e:
        net.simulate(**kwargs)
    assert message in str(e.value)


def test_a_run_without_steady_state_is_a_solver_error_unless_allowed(net):
    with pytest.raises(SolverError, match="no periodic steady state after 1 beats"):
        net.simulate(beats=1, friction="poiseuille", wall="elastic")
    r = net.simulate(beats=1, friction="poiseuille", wall="elastic", allow_unconverged=True)
    assert r.summary["converged"] is False and not r.converged


GOOD = 80 + 40 * np.sin(np.linspace(0, 12 * np.pi, 4000)) ** 2


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: analysis.features(np.full(4000, np.nan), dt=1e-3), "sample 0 is not a finite number (NaN)"),
        (lambda: analysis.features(np.r_[GOOD[:10], np.inf, GOOD[11:]], dt=1e-3), "sample 10 is not a finite number (inf)"),
        (lambda: analysis.features(GOOD[:5], dt=1e-3), "has 5 samples, need at least 16"),
        (lambda: analysis.features(GOOD, dt=1.0), "coarser than 0.05 s (20 Hz): is it in seconds (not ms)?"),
        (lambda: analysis.features(GOOD, dt=-1e-3), "must be a positive sampling interval"),
        (lambda: analysis.features(GOOD), "give the sampling interval dt (s) or the time column time (s)"),
        (lambda: analysis.features(GOOD / 7.5, dt=1e-3), "mmHg"),
        (lambda: analysis.features(np.full(4000, 90.0), dt=1e-3), "beat onset"),
        (lambda: analysis.features(GOOD.reshape(40, 100), dt=1e-3), "a signal is a 1-D array, got shape (40, 100)"),
        (lambda: analysis.features(["a", "b"], dt=1e-3), "not an array of numbers"),
        (lambda: analysis.features(GOOD, time=np.arange(4000.0) ** 2), "time"),
        (lambda: analysis.impedance(GOOD, GOOD[:-1], dt=1e-3), "different lengths (4000 and 3999 samples)"),
        (lambda: analysis.separate(GOOD, GOOD[:100], dt=1e-3), "different lengths (4000 and 100 samples)"),
        (lambda: analysis.separate(GOOD, GOOD, dt=1e-3, z0=-1.0), "z0"),
        (lambda: analysis.pwv(GOOD, GOOD[:-5], 50.0, dt=1e-3), "different lengths"),
        (lambda: analysis.pwv(GOOD, GOOD, 5000.0, dt=1e-3), "at most 500 cm"),
        (lambda: analysis.impedance(GOOD, GOOD, dt=1e-3, harmonics=0), "harmonics must lie in 1..=1000"),
    ],
)
def test_bad_waveforms_are_analysis_errors_with_the_message(call, message):
    with pytest.raises(AnalysisError) as e:
        call()
    assert message in str(e.value)


def test_library_errors(tmp_path):
    with pytest.raises(LibraryError, match="is .* a library"):
        sphygmo.Library.open(tmp_path)
    (tmp_path / "library.json").write_text("{ not json")
    with pytest.raises(LibraryError, match="is not a library header"):
        sphygmo.Library.open(tmp_path)
    with pytest.raises(ConfigError, match="grid"):
        sphygmo.Library.build(tmp_path / "lib", grid=1)
    with pytest.raises(ConfigError, match="unknown parameter `heart`; the estimation parameters are hr"):
        sphygmo.Library.build(tmp_path / "lib", axes={"heart": (1, 2)})
    with pytest.raises(ConfigError, match="Ω is given in % of the cycle"):
        sphygmo.Library.build(tmp_path / "lib", axes={"omega": (0.3, 0.4)})
    with pytest.raises(ConfigError, match=r"map_range \(90, 50\): needs finite MIN < MAX"):
        sphygmo.Library.build(tmp_path / "lib", map_range=(90, 50))
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(LibraryError, match="holds other files"):
        sphygmo.Library.build(other, grid=2, friction="poiseuille", wall="elastic", limit=0)
