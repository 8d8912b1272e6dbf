"""``sphygmo.analysis`` on numpy arrays equals ``sphygmo analyze`` on the same samples written to CSV."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import sphygmo
from sphygmo import analysis

from conftest import run_cli

BEATS = 6


@pytest.fixture(scope="module")
def record(standard_py, tmp_path_factory):
    """Six beats of the standard case at the aortic root and the radial artery, as arrays and as a CSV (every
    sample printed shortest-round-trip, so the CLI reads exactly these numbers)."""
    r = standard_py
    cols = {
        "aortic_root_pressure_mmhg": np.tile(r.pressure("aortic root"), BEATS),
        "aortic_root_flow_ml_s": np.tile(r.flow("aortic root"), BEATS),
        "radial_pressure_mmhg": np.tile(r.pressure("radial"), BEATS),
    }
    n = len(cols["radial_pressure_mmhg"])
    lines = ["time_s," + ",".join(cols)]
    for i in range(n):
        lines.append(f"{i / 1000:.3f}," + ",".join(repr(float(c[i])) for c in cols.values()))
    path = tmp_path_factory.mktemp("record") / "record.csv"
    path.write_text("\n".join(lines) + "\n")
    time = pd.read_csv(path)["time_s"].to_numpy()
    return path, time, cols


def test_features_equal_the_clis(record, sphygmo_bin):
    path, time, cols = record
    cli = json.loads(run_cli(sphygmo_bin, "analyze", "features", "--waveform", str(path), "--column", "radial", "--format", "json").stdout)
    py = analysis.features(cols["radial_pressure_mmhg"], time=time)
    assert py["mean"] == cli["mean"]
    assert "inflection_time_s" in py["mean"] and "augmentation_index" in py["mean"]
    assert len(py["beats"]) == len(cli["beats"]) == BEATS - 1
    for a, b in zip(py["beats"], cli["beats"]):
        assert a == b
    # The same with dt given instead of the time column.
    assert analysis.features(cols["radial_pressure_mmhg"], dt=time[1] - time[0])["beats"][0]["systolic"] == cli["beats"][0]["systolic"]


def test_impedance_equals_the_clis(record, sphygmo_bin, tmp_path):
    path, time, cols = record
    out = run_cli(sphygmo_bin, "analyze", "impedance", str(path), "--site", "aortic_root", "--out", str(tmp_path)).stdout
    cli = pd.read_csv(tmp_path / "record_aortic_root_impedance.csv", comment="#")
    py = analysis.impedance(cols["aortic_root_pressure_mmhg"], cols["aortic_root_flow_ml_s"], time=time)
    assert list(py["harmonic"]) == list(cli["harmonic"])
    # The CSV's printed decimals: frequency and PRU 6, dyn·s/cm⁵ and degrees 3, amplitudes 5; half a unit of each.
    for ours, theirs, decimals in [
        ("frequency_hz", "frequency_hz", 6),
        ("modulus_pru", "modulus_pru", 6),
        ("modulus_dyn_s_cm5", "modulus_dyn_s_cm5", 3),
        ("phase_deg", "phase_deg", 3),
        ("pressure_amplitude_mmhg", "pressure_amplitude_mmhg", 5),
        ("flow_amplitude_ml_s", "flow_amplitude_ml_s", 5),
    ]:
        err = np.max(np.abs(py[ours] - cli[theirs].to_numpy()))
        assert err <= 0.5 * 10.0**-decimals + 1e-9, (ours, err)
    # Over the same whole beats (onset of the first to onset of the last).
    assert py["beats"] == int(re.search(r"(\d+) beats \(", out).group(1)) >= BEATS - 2


def test_separation_equals_the_clis(record, sphygmo_bin, tmp_path):
    path, time, cols = record
    out = run_cli(sphygmo_bin, "analyze", "separate", str(path), "--site", "aortic_root", "--out", str(tmp_path)).stdout
    csv_path = tmp_path / "record_aortic_root_separation.csv"
    cli = pd.read_csv(csv_path, comment="#")
    py = analysis.separate(cols["aortic_root_pressure_mmhg"], cols["aortic_root_flow_ml_s"], time=time)
    z0 = float(re.search(r"Z0 = ([0-9.]+) PRU", out).group(1))
    gamma = float(re.search(r"reflection magnitude \(backward / forward pulse amplitude\) = ([0-9.]+)", out).group(1))
    assert abs(py["z0_pru"] - z0) <= 0.5e-5
    assert abs(py["reflection_magnitude"] - gamma) <= 0.5e-3
    for ours, theirs in [
        ("p_forward_mmhg", "p_forward_mmhg"),
        ("p_backward_mmhg", "p_backward_mmhg"),
        ("q_forward_ml_s", "q_forward_ml_s"),
        ("q_backward_ml_s", "q_backward_ml_s"),
    ]:
        assert len(py[ours]) == len(cli)
        assert np.max(np.abs(py[ours] - cli[theirs].to_numpy())) <= 0.5e-5 + 1e-9, ours


def test_pwv_equals_the_clis(record, sphygmo_bin):
    path, time, cols = record
    out = run_cli(
        sphygmo_bin, "analyze", "pwv", str(path), "--from", "aortic_root", "--to", "radial", "--distance-cm", "80"
    ).stdout
    m_s = float(re.search(r": ([0-9.]+) m/s = ([0-9.]+) cm/s", out).group(1))
    delay_ms = float(re.search(r"foot-to-foot delay: ([0-9.]+) ms", out).group(1))
    py = analysis.pwv(cols["aortic_root_pressure_mmhg"], cols["radial_pressure_mmhg"], 80.0, time=time)
    assert abs(py["velocity_m_s"] - m_s) <= 0.5e-3
    assert abs(1e3 * py["delay_s"] - delay_ms) <= 0.5e-2
    assert py["velocity_cm_s"] == pytest.approx(80.0 / py["delay_s"])
    assert len(py["delays_s"]) >= BEATS - 2


def test_analysis_accepts_lists_and_integer_arrays(record):
    _, time, cols = record
    p = cols["radial_pressure_mmhg"]
    as_list = analysis.features(list(p), dt=0.001)
    assert as_list["mean"] == analysis.features(p, dt=0.001)["mean"]
    rounded = analysis.features(np.round(p).astype(np.int64), dt=0.001)
    assert rounded["mean"]["systolic"] == pytest.approx(p.max(), abs=1.0)
