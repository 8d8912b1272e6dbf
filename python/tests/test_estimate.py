"""``sphygmo.estimate`` on an array equals ``sphygmo estimate --json`` on the same samples as CSV, from a library
built from Python. The library: the 31 points of a 2-point grid over a narrow box that the screening keeps (the
6-D Shepard surrogates need at least 28), the fast physics, about a second a run on two threads."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

import sphygmo

from conftest import run_cli
from test_library import SMALL

pytestmark = pytest.mark.slow

ESTIMATION = {**SMALL, "map_range": (50, 200), "co_range": (20, 91)}


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    out = tmp_path_factory.mktemp("estimation") / "lib"
    lib = sphygmo.Library.build(out, threads=2, **ESTIMATION)
    assert lib.completeness()["usable"] == len(lib.points) == 31
    return lib


def test_the_estimate_equals_the_clis(library, standard_py, sphygmo_bin, tmp_path):
    pulse = np.tile(standard_py.pressure("radial"), 6)
    path = tmp_path / "pulse.csv"
    path.write_text("time_s,radial_pressure_mmhg\n" + "".join(f"{i / 1000:.3f},{float(v)!r}\n" for i, v in enumerate(pulse)))
    time = pd.read_csv(path)["time_s"].to_numpy()
    cli = json.loads(
        run_cli(
            sphygmo_bin, "estimate", "--library", library.path, "--waveform", str(path), "--fix", "cvp=5", "--json"
        ).stdout
    )
    py = sphygmo.estimate(library, pulse, time=time, site="radial", fix={"cvp": 5})
    # The point estimate to the digit; the posterior's quantiles to its Monte-Carlo precision: the CLI under test is
    # a debug build and the package a release one, whose last bits differ (LLVM lowers `powi` by opt level), and a
    # chain of 54 000 steps carries a last-bit difference into a different, equally valid, sample.
    assert py["parameters"].keys() == cli["parameters"].keys()
    for name, p in py["parameters"].items():
        c = cli["parameters"][name]
        assert {k: p[k] for k in ("value", "unit", "fixed")} == {k: c[k] for k in ("value", "unit", "fixed")}, name
        assert p.get("verdict") == c.get("verdict"), name
        if "median" in p:
            span = max(c["hi90"] - c["lo90"], 1e-9 * abs(c["median"]))
            for q in ("median", "lo90", "hi90"):
                assert abs(p[q] - c[q]) <= 0.05 * span + 1e-9 * abs(c[q]), (name, q, p[q], c[q])
    assert py["parameters"]["cvp"] == {"value": 5.0, "unit": "mmHg", "fixed": True}
    assert py["features"] == cli["features"]
    assert py["misfit"] == cli["misfit"] and py["library_runs"] == cli["library_runs"] == 31
    # The same warnings (the standard case lies outside this small library's box), by kind.
    assert sorted(w["kind"] for w in py["warnings"]) == sorted(w["kind"] for w in cli["warnings"])
