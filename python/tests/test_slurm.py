"""The README's Slurm set-up: ``dask_jobqueue.SLURMCluster`` with one single-threaded worker per job, running this
interpreter (whose ``sphygmo`` the workers import). No Slurm here: the job script is checked, nothing submitted."""

from __future__ import annotations

import sys

import pytest


def test_the_readmes_slurm_cluster_writes_one_single_threaded_worker_per_job():
    jobqueue = pytest.importorskip("dask_jobqueue")
    cluster = jobqueue.SLURMCluster(
        cores=1,
        processes=1,
        memory="2GB",
        walltime="02:00:00",
        queue="normal",
        scheduler_options={"dashboard_address": None},
    )
    try:
        script = cluster.job_script()
    finally:
        cluster.close()
    assert "#SBATCH -p normal" in script and "#SBATCH --cpus-per-task=1" in script and "#SBATCH -t 02:00:00" in script
    assert f"{sys.executable} -m distributed.cli.dask_worker" in script
    assert "--nthreads 1" in script
