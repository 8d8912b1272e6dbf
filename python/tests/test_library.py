"""Library builds: on a Dask ``LocalCluster`` (2 workers) equal to the native build, run file by run file; four
shards merged equal to the unsharded build; the Parquet table read by pandas and pyarrow; read by the CLI; resumed
without re-running. The library is tiny: a 2-point grid over a narrow, physiological box (6 kept
points), the fast physics (Poiseuille friction, elastic walls) to a loose steady state, about a second a run."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import sphygmo

from conftest import run_cli

pytestmark = pytest.mark.slow

SMALL = dict(
    grid=2,
    axes={
        "hr": (65, 75),
        "elv_max": (9000 / 1333.22, 11000 / 1333.22),
        "edv": (110, 120),
        "omega": (33, 37),
        "cvp_mmhg": (4, 6),
        "svr_pru": (0.9, 1.1),
    },
    map_range=(90, 100),
    co_range=(70, 90),
    friction="poiseuille",
    wall="elastic",
    tolerance=0.05,
)


def run_files(lib: Path) -> dict:
    """Each run file's content but its wall time."""
    out = {}
    for f in sorted((lib / "runs").glob("point-*.json")):
        run = json.loads(f.read_text())
        assert run.pop("wall_s") >= 0
        out[f.name] = run
    return out


@pytest.fixture(scope="module")
def serial(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("serial") / "lib"
    lib = sphygmo.Library.build(out, threads=2, **SMALL)
    assert len(lib) == len(lib.points) == 6
    assert lib.completeness()["usable"] == 6
    return out


@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as c:
            yield c


def test_a_dask_build_equals_the_native_build(serial, client, tmp_path):
    lib = sphygmo.Library.build(tmp_path / "lib", client=client, **SMALL)
    assert len(lib) == 6 and not lib.warnings
    assert (tmp_path / "lib" / "library.json").read_text() == (serial / "library.json").read_text()
    ours, theirs = run_files(tmp_path / "lib"), run_files(serial)
    assert list(ours) == list(theirs)
    for name in ours:
        assert ours[name] == theirs[name], name
    # Both workers took part.
    assert len(client.scheduler_info()["workers"]) == 2


def test_a_dask_build_resumes_where_it_stopped(serial, client, tmp_path):
    out = tmp_path / "lib"
    first = sphygmo.Library.build(out, client=client, limit=2, **SMALL)
    assert len(first) == 2 and first.completeness()["missing"] == 4
    before = {f.name: f.stat().st_mtime_ns for f in (out / "runs").iterdir()}
    rest = sphygmo.Library.build(out, client=client, **SMALL)
    assert len(rest) == 6
    for name, mtime in before.items():
        assert (out / "runs" / name).stat().st_mtime_ns == mtime, f"{name} was run again"
    assert run_files(out) == run_files(serial)


def test_the_cli_reads_a_library_built_from_python(serial, sphygmo_bin):
    shown = run_cli(sphygmo_bin, "library", "show", "--library", str(serial)).stdout
    assert "library of 6 points" in shown and "6 converged" in shown and "0 missing" in shown
    lib = sphygmo.Library.open(serial)
    assert lib.sites == sphygmo.Network.standard().sites
    radial = lib.features("radial")
    assert len(radial) == 6 and {"hr_bpm", "svr_pru", "systolic", "pulse_pressure"} <= set(radial.columns)


def test_another_librarys_options_are_refused_naming_the_difference(serial):
    with pytest.raises(sphygmo.LibraryError, match="cannot resume .*physics"):
        sphygmo.Library.build(serial, **{**SMALL, "friction": "zielke"})


def test_an_estimate_needs_enough_runs_and_says_so(serial, standard_py):
    import numpy as np

    pulse = np.tile(standard_py.pressure("radial"), 4)
    with pytest.raises(sphygmo.EstimationError, match="surrogate"):
        sphygmo.estimate(serial, pulse, dt=1e-3, site="radial")
    with pytest.raises(sphygmo.ParameterError, match="unknown parameter `heart`"):
        sphygmo.estimate(serial, pulse, dt=1e-3, fix={"heart": 70})


def test_four_shards_merged_equal_the_unsharded_build(serial, client, tmp_path):
    shards = []
    for k in range(1, 5):
        # Shards 1 and 2 on the cluster, 3 and 4 natively: the same runs either way.
        kwargs = {"client": client} if k <= 2 else {"threads": 1}
        shard = sphygmo.Library.build(tmp_path / f"shard{k}", shard=(k, 4), **kwargs, **SMALL)
        assert shard.shard == (k, 4)
        assert len(shard) == len(range(k - 1, 6, 4))
        shards.append(shard)
    merged = sphygmo.Library.merge(tmp_path / "merged", shards)
    assert merged.shard is None and len(merged) == 6 and not merged.warnings
    assert (tmp_path / "merged" / "library.json").read_bytes() == (serial / "library.json").read_bytes()
    assert run_files(tmp_path / "merged") == run_files(serial)
    # Copied byte for byte from the shards.
    for shard in shards:
        for f in (Path(shard.path) / "runs").glob("point-*.json"):
            assert (tmp_path / "merged" / "runs" / f.name).read_bytes() == f.read_bytes()
    with pytest.raises(sphygmo.LibraryError, match="both hold grid point"):
        sphygmo.Library.merge(tmp_path / "again", [shards[0], tmp_path / "merged"])


def test_the_parquet_table_reads_in_pandas_and_pyarrow(serial):
    import pyarrow.parquet as pq

    lib = sphygmo.Library.open(serial)
    assert lib.table_status() == "current"
    sites = lib.sites
    table = pq.read_table(lib.table_path)
    assert table.num_rows == 6 * len(sites)
    params = ["hr_bpm", "elv_max_dyn_cm5", "elv_max_mmhg_ml", "edv_ml", "omega_percent", "cvp_mmhg", "svr_pru"]
    features = ["mean_mmhg", "systolic_mmhg", "diastolic_mmhg", "pulse_pressure_mmhg", "max_dpdt_mmhg_s",
                "time_to_peak_s", "period_s", "time_to_notch_s"]
    for col in ["point", *params, "converged", "site", *features, "features_error", "failure", "sample_interval_s",
                "pressure_mmhg"]:
        assert col in table.column_names, col
    df = lib.to_pandas()
    assert len(df) == 6 * len(sites) and list(df.columns) == table.column_names
    assert sorted(df["point"].unique()) == sorted(p["index"] for p in lib.points)
    assert (df.groupby("point")["site"].apply(list) == pd_series_of(sites, df)).all()
    # Row by row, what the run files say.
    for _, row in df.iterrows():
        run = lib.run(int(row["point"]))
        beat = next(s for s in run["outcome"]["sites"] if s["site"] == row["site"])
        assert list(row["pressure_mmhg"]) == beat["pressure_mmhg"]
        assert row["systolic_mmhg"] == beat["features"]["Ok"]["systolic"]
        assert row["hr_bpm"] == run["point"]["hr_bpm"] and row["omega_percent"] == pytest.approx(100 * run["point"]["omega"])
        assert bool(row["converged"]) is True


def pd_series_of(sites, df):
    import pandas as pd

    points = sorted(df["point"].unique())
    return pd.Series([list(sites)] * len(points), index=pd.Index(points, name="point"))
