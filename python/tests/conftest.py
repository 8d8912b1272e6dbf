"""Shared fixtures: the CLI binary (``SPHYGMO_BIN``, which ``.ci/python`` sets), and the standard case run once from
Python and once by the CLI, for the tests that compare them."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

import sphygmo

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def sphygmo_bin() -> str:
    path = os.environ.get("SPHYGMO_BIN")
    if not path:
        for candidate in (REPO / "target" / "release" / "sphygmo", REPO / "target" / "debug" / "sphygmo"):
            if candidate.exists():
                path = str(candidate)
                break
    if not path or not Path(path).exists():
        pytest.fail("set SPHYGMO_BIN to the sphygmo CLI binary (cargo build -p sphygmo-cli)")
    return path


def run_cli(bin_path: str, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    p = subprocess.run([bin_path, *args], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"sphygmo {' '.join(args)} exited {p.returncode}:\n{p.stderr}")
    return p


@pytest.fixture(scope="session")
def standard_cli(sphygmo_bin: str, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The CLI's ``simulate --out DIR`` on the standard case: the folder with summary.json and waveforms.csv."""
    out = tmp_path_factory.mktemp("cli-standard") / "out"
    run_cli(sphygmo_bin, "simulate", "--out", str(out))
    return out


@pytest.fixture(scope="session")
def standard_py() -> sphygmo.Result:
    """The standard case run from Python with the defaults."""
    return sphygmo.Network.standard().simulate()


def read_json(path: Path):
    return json.loads(path.read_text())
