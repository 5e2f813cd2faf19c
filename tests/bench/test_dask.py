"""The same benchmark on a Dask ``LocalCluster`` stores exactly what a local run stores."""

from __future__ import annotations

import logging
from pathlib import Path

import pytest
from benchutil import bench_json, without_times

distributed = pytest.importorskip("distributed")


def test_dask_cluster_equals_local_run(small_dataset: Path, tmp_path: Path) -> None:
    args = ("--scen", str(small_dataset), "--planner", "astar,astar-hex,dijkstra")
    local = bench_json(*args, "--db", str(tmp_path / "local.sqlite"), "--workers", "2")
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=logging.ERROR,
    ) as cluster:
        remote = bench_json(*args, "--db", str(tmp_path / "dask.sqlite"), "--dask-scheduler", cluster.scheduler_address)
    assert without_times(remote) == without_times(local)
    assert [r["trials"] for r in remote] == [20, 20, 20]
