"""Kill a bench run with SIGKILL half-way: the rerun loses nothing, counts nothing twice, and a
rerun of a finished run does nothing, quickly."""

from __future__ import annotations

import contextlib
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from satplanner.world.dataset import write_dataset

HERE = Path(__file__).parent
SRC = HERE.parents[1] / "src"


def _stored(db: Path) -> int:
    if not db.exists():
        return 0
    try:
        with sqlite3.connect(db, timeout=5) as conn:
            return int(conn.execute("SELECT COUNT(*) FROM trials").fetchone()[0])
    except sqlite3.OperationalError:  # schema not created yet
        return 0


def _rows(db: Path) -> list[tuple]:
    with sqlite3.connect(db) as conn:
        return conn.execute(
            "SELECT trial_id, success, path_length, search_space, path FROM trials ORDER BY trial_id"
        ).fetchall()


def _bench(scen: Path, db: Path, planner: str) -> list[str]:
    return [sys.executable, str(HERE / "slowbench.py"), "bench", "--scen", str(scen), "--planner", planner,
            "--db", str(db), "--workers", "2", "--quiet"]  # fmt: skip


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("killset")
    write_dataset(root, maps=12, pairs=5, seed=2)
    return root


def test_sigkill_then_resume(dataset: Path, tmp_path: Path) -> None:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(SRC), str(HERE)])}
    db = tmp_path / "killed.sqlite"
    proc = subprocess.Popen(_bench(dataset, db, "slow-astar"), env=env, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while _stored(db) < 10 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)  # the run's own pool workers, if any survived
    killed_at = _stored(db)
    assert 10 <= killed_at < 60, f"the kill came too late to test anything ({killed_at} stored)"

    subprocess.run(_bench(dataset, db, "slow-astar"), env=env, check=True, capture_output=True, timeout=120)
    rows = _rows(db)
    assert len(rows) == 60 == len({r[0] for r in rows})  # nothing lost, nothing twice

    reference = tmp_path / "reference.sqlite"
    subprocess.run(_bench(dataset, reference, "astar"), env=env, check=True, capture_output=True, timeout=120)
    assert rows == _rows(reference)  # same outcomes as an uninterrupted run of the same search

    # Rerunning a finished run does nothing (its time is measured by scripts, not asserted here).
    subprocess.run(_bench(dataset, db, "slow-astar"), env=env, check=True, capture_output=True, timeout=60)
    assert _rows(db) == rows
    log = sorted((tmp_path / "killed-logs").glob("run-*.log"))[-1].read_text()
    assert "dispatched 0 trials, stored 0" in log


def _default_sigint() -> None:
    """In the child: Ctrl-C as in a terminal, even when this suite runs with SIGINT ignored (a background job)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_stops_at_once_and_keeps_what_finished(dataset: Path, tmp_path: Path) -> None:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(SRC), str(HERE)])}
    db = tmp_path / "interrupted.sqlite"
    proc = subprocess.Popen(_bench(dataset, db, "slow-astar"), env=env, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_default_sigint)  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while _stored(db) < 10 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGINT)  # as a terminal does: the whole process group
        t0 = time.monotonic()
        _, stderr = proc.communicate(timeout=20)
        stopped_in = time.monotonic() - t0
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, stderr
    assert "rerun the same command to resume" in stderr and "Traceback" not in stderr, stderr
    assert stopped_in < 3.0
    assert 10 <= _stored(db) < 60
