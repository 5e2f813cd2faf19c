"""Results databases that are damaged, read-only or foreign, and a benchmark parent killed alone.

A bad file is refused with one line (exit 2), never a traceback and never a table from it; a
read-only database still gives its tables; workers never outlive a killed benchmark.
"""

from __future__ import annotations

import contextlib
import os
import random
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
from fault_table import record
from typer.testing import CliRunner

from satplanner.cli.main import app
from satplanner.errors import InputError
from satplanner.world.dataset import write_dataset

ROOT = Path(__file__).resolve().parents[2]
BENCH_TESTS = ROOT / "tests" / "bench"


@pytest.fixture(scope="module")
def good_db(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """A results database of two planners on a 10-trial dataset, and the table it prints."""
    root = tmp_path_factory.mktemp("faultdb")
    write_dataset(root / "data", maps=2, pairs=5, seed=3)
    db = root / "good.sqlite"
    args = ["bench", "--scen", str(root / "data"), "--planner", "astar", "--planner", "dijkstra", "--db", str(db)]
    result = CliRunner().invoke(app, [*args, "--workers", "1", "--quiet", "--json"])
    assert result.exit_code == 0, result.output
    with sqlite3.connect(db) as conn:  # fold the WAL in, so a copy is the whole database
        conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    table = CliRunner().invoke(app, ["table", str(db), "--json"])
    assert table.exit_code == 0, table.output
    return db, table.output


def satplanner(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    return subprocess.run([sys.executable, "-m", "satplanner", *args], capture_output=True, text=True, env=env,
                          timeout=120)  # fmt: skip


def table(db: Path) -> subprocess.CompletedProcess[str]:
    return satplanner("table", str(db), "--json")


def assert_refused(out: subprocess.CompletedProcess[str] | object, cause: str) -> None:
    stderr = getattr(out, "stderr", "") or getattr(out, "output", "")
    code = getattr(out, "returncode", getattr(out, "exit_code", None))
    assert code == 2 and "Traceback" not in stderr and cause in stderr, stderr
    assert len([line for line in stderr.splitlines() if line.startswith("error:")]) == 1


def test_bit_flipped_copies_are_refused_or_read_exactly(good_db, tmp_path: Path) -> None:
    """200 flipped bits per copy: each copy gives the original table or one clear error."""
    db, expected = good_db
    data = db.read_bytes()
    refused = copies = 0
    for seed in range(12):
        rng = random.Random(seed)
        bad = bytearray(data)
        for _ in range(200):
            bad[rng.randrange(len(bad))] ^= 1 << rng.randrange(8)
        copy = tmp_path / f"flipped{seed}.sqlite"
        copy.write_bytes(bytes(bad))
        result = CliRunner().invoke(app, ["table", str(copy), "--json"])
        copies += 1
        if result.exception is not None:
            assert isinstance(result.exception, InputError), repr(result.exception)
            refused += 1
        else:
            assert result.exit_code == 0 and result.output == expected, result.output[:300]
    assert refused >= 10  # 200 flips in a 40 kB file nearly always hit the structure
    record("db-bitflips", copies, "200 bits each: refused with one line (at least 10 of 12), or read exactly; "
           "never a wrong table")  # fmt: skip


def test_truncated_and_emptied_databases_are_refused(good_db, tmp_path: Path) -> None:
    db, _ = good_db
    data = db.read_bytes()
    cuts = [len(data) // 2, len(data) - 1000, 4096, 100]
    for n in cuts:
        copy = tmp_path / f"cut{n}.sqlite"
        copy.write_bytes(data[:n])
        assert_refused(table(copy), "error:")
    record("db-truncated", len(cuts), "refused with one line, exit 2")


def test_a_damaged_index_is_caught_before_any_table(good_db, tmp_path: Path) -> None:
    """A damaged primary-key index let duplicates through: integrity_check sees it (quick_check does not)."""
    db, _ = good_db
    copy = tmp_path / "dupes.sqlite"
    shutil.copy(db, copy)
    with sqlite3.connect(copy) as conn:
        conn.execute("PRAGMA writable_schema=ON")
        index = conn.execute("SELECT name FROM sqlite_master WHERE type='index' AND tbl_name='trials'").fetchone()[0]
        rootpage = conn.execute("SELECT rootpage FROM sqlite_master WHERE name=?", (index,)).fetchone()[0]
    raw = bytearray(copy.read_bytes())
    page = 4096 * (rootpage - 1)
    raw[page + 8 : page + 4096] = bytes(4088)  # the index's root page emptied
    copy.write_bytes(bytes(raw))
    assert_refused(table(copy), "damaged")


def test_foreign_and_non_sqlite_files_are_refused_and_left_alone(tmp_path: Path) -> None:
    foreign = tmp_path / "other.sqlite"
    with sqlite3.connect(foreign) as conn:
        conn.execute("CREATE TABLE customers (name TEXT)")
    before = foreign.read_bytes()
    assert_refused(table(foreign), "not a satplanner results database")
    result = CliRunner().invoke(app, ["bench", "--planner", "astar", "--db", str(foreign), "--quiet"])
    assert isinstance(result.exception, InputError) and "not a satplanner results database" in str(result.exception)
    assert foreign.read_bytes() == before  # not extended with our tables
    wrong = tmp_path / "wrong.sqlite"
    with sqlite3.connect(wrong) as conn:
        conn.execute("CREATE TABLE trials (x TEXT)")
    assert_refused(table(wrong), "lacks")
    text = tmp_path / "notes.sqlite"
    text.write_text("just text\n" * 100)
    assert_refused(table(text), "not an SQLite file")
    assert_refused(table(tmp_path), "not a regular file")
    record("db-foreign", 4, "refused with one line (and the foreign file left unchanged)")


@contextlib.contextmanager
def read_only(*paths: Path):
    """Make ``paths`` read-only even for root (who ignores permission bits): immutable, else chmod."""
    root = os.geteuid() == 0
    if root and shutil.which("chattr") is None:
        pytest.skip("root without chattr cannot make a file read-only")
    modes = {p: p.stat().st_mode for p in paths}
    try:
        for p in paths:
            if root:
                subprocess.run(["chattr", "+i", str(p)], check=True, capture_output=True)
            else:
                p.chmod(0o555 if p.is_dir() else 0o444)
        yield
    finally:
        for p in reversed(paths):
            if root:
                subprocess.run(["chattr", "-i", str(p)], capture_output=True)
            p.chmod(modes[p])


def test_a_read_only_database_gives_its_table_and_refuses_writing(good_db, tmp_path: Path) -> None:
    db, expected = good_db
    folder = tmp_path / "ro"
    folder.mkdir()
    copy = folder / "ro.sqlite"
    shutil.copy(db, copy)
    with read_only(copy):  # a read-only file
        read = table(copy)
        assert read.returncode == 0 and read.stdout == expected, read.stderr
        result = CliRunner().invoke(app, ["bench", "--planner", "astar", "--db", str(copy), "--quiet"])
        assert isinstance(result.exception, InputError) and "read-only" in str(result.exception)
    with read_only(folder):  # a writable file in a read-only folder: the reader needs no -wal or -shm
        read = table(copy)
        assert read.returncode == 0 and read.stdout == expected, read.stderr
        assert_refused(satplanner("bench", "--planner", "astar", "--db", str(copy), "--quiet"), "cannot")
    record("db-readonly", 4, "tables read (nothing written); the writer refused with one line")


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


@pytest.mark.slow
def test_workers_exit_when_the_benchmark_parent_is_killed(tmp_path: Path) -> None:
    write_dataset(tmp_path / "data", maps=12, pairs=5, seed=2)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), str(BENCH_TESTS)])}
    db = tmp_path / "orphans.sqlite"
    args = [sys.executable, str(BENCH_TESTS / "slowbench.py"), "bench", "--scen", str(tmp_path / "data"),
            "--planner", "slow-astar", "--db", str(db), "--workers", "2", "--quiet"]  # fmt: skip
    proc = subprocess.Popen(args, env=env, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None:
            with contextlib.suppress(sqlite3.Error), sqlite3.connect(db, timeout=5) as conn:
                if conn.execute("SELECT COUNT(*) FROM trials").fetchone()[0] >= 5:
                    break
            time.sleep(0.05)
        os.kill(proc.pid, signal.SIGKILL)  # the parent alone, as the OOM killer does
        proc.wait(timeout=10)
        deadline = time.monotonic() + 15
        while _group_alive(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        left = _group_alive(proc.pid)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
    assert not left, "pool processes outlived the killed benchmark"
    record("db-orphans", 1, "workers, fork server and resource tracker all exited within 15 s")
