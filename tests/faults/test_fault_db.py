"""Results databases that are damaged, read-only, foreign or on a full disk, and a benchmark parent killed alone.

A bad file is refused with one line (exit 2), never a traceback and never a table from it; a row
whose values were altered is named and left out, never counted; a full disk is said as such and
the database kept; a read-only database still gives its tables; workers never outlive a killed
benchmark.
"""

from __future__ import annotations

import contextlib
import json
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

from satplanner.bench.store import ResultsDB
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
    return db, table.stdout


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


DAMAGED = "fail their checksum"


def damaged_rows(stderr: str) -> list[tuple[str, str]]:
    """The ``(planner, trial id)`` of the rows a command named as failing their checksum."""
    line = next((x for x in stderr.splitlines() if DAMAGED in x), None)
    if line is None:
        return []
    return [tuple(name.split(" ", 1)) for name in line.split(": ", 2)[2].split(", ")]


def table_without(db: Path, rows: list[tuple[str, str]], tmp_path: Path) -> str:
    """``table --json`` of ``db`` with ``rows`` deleted (what a table that leaves them out must print)."""
    copy = tmp_path / "without.sqlite"
    shutil.copy(db, copy)
    with sqlite3.connect(copy) as conn:
        conn.executemany("DELETE FROM trials WHERE planner=? AND trial_id=?", rows)
    result = CliRunner().invoke(app, ["table", str(copy), "--json"])
    assert result.exit_code == 0, result.output
    return result.stdout


def read_flipped(copy: Path, db: Path, expected: str, tmp_path: Path) -> str:
    """``table`` of a damaged copy: 'refused' (one clear error), 'named' (rows named and left out) or 'same'."""
    result = CliRunner().invoke(app, ["table", str(copy), "--json"])
    if result.exception is not None:
        assert isinstance(result.exception, InputError), repr(result.exception)
        return "refused"
    assert result.exit_code == 0 and "Traceback" not in result.stderr, result.output
    rows = damaged_rows(result.stderr)
    assert result.stdout == (table_without(db, rows, tmp_path) if rows else expected), result.stderr
    return "named" if rows else "same"


def test_bit_flipped_copies_are_refused_or_read_exactly(good_db, tmp_path: Path) -> None:
    """200 flipped bits per copy: each copy gives one clear error, or the table of its undamaged rows."""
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
        copies += 1
        refused += read_flipped(copy, db, expected, tmp_path) == "refused"
    assert refused >= 10  # 200 flips in a 40 kB file nearly always hit the structure
    record("db-bitflips", copies, "200 bits each: refused with one line (at least 10 of 12), or the table of the "
           "rows that pass their checksum; never a wrong table")  # fmt: skip


def _varint(n: int) -> bytes:
    """SQLite's big-endian base-128 varint (values below 2**56)."""
    out = [n & 0x7F]
    n >>= 7
    while n:
        out.append(0x80 | (n & 0x7F))
        n >>= 7
    return bytes(reversed(out))


def _serial(value: object) -> tuple[int, int]:
    """A value's SQLite record serial type and body size (file format 4; an integral REAL is stored as an integer)."""
    if value is None:
        return 0, 0
    if isinstance(value, float) and not value.is_integer():
        return 7, 8
    if isinstance(value, str):
        size = len(value.encode())
        return 2 * size + 13, size
    n = int(value)  # type: ignore[call-overload]
    if n in (0, 1):
        return 8 + n, 0
    kind = next(
        k
        for k, size in ((1, 1), (2, 2), (3, 3), (4, 4), (5, 6), (6, 8))
        if -(1 << (8 * size - 1)) <= n < 1 << (8 * size - 1)
    )
    return kind, (0, 1, 2, 3, 4, 6, 8)[kind]


def row_bytes(db: Path, data: bytes, planner: str, trial_id: str) -> tuple[int, int, range]:
    """Where one trials row's ``success`` serial type and ``path_length`` byte sit in ``data``, and its record.

    The record's body starts with its five key columns' text, which the primary key's index repeats; the
    table's copy is the one whose header (the serial types just before the body) matches the row's values.
    """
    with sqlite3.connect(db) as conn:
        row = conn.execute("SELECT * FROM trials WHERE planner=? AND trial_id=?", (planner, trial_id)).fetchone()
    types = [_serial(v) for v in row]
    key_body = "".join(row[:5]).encode()
    after_success = b"".join(_varint(t) for t, _ in types[6:])
    at = data.find(key_body)
    while at >= 0 and data[at - len(after_success) : at] != after_success:
        at = data.find(key_body, at + 1)
    assert at >= 0, "the row's record was not found"
    success = at - len(after_success) - 1
    assert data[success] == types[5][0] == 9 and types[6] == (1, 1), "the row's header is not as expected"
    header = len(b"".join(_varint(t) for t, _ in types))
    return success, at + len(key_body), range(at - header, at + sum(size for _, size in types))


def test_a_flipped_bit_in_a_rows_values_is_named_and_never_counted(good_db, tmp_path: Path) -> None:
    """A success read as a failure or a path one move longer passes integrity_check: the row's checksum catches it.

    Targeted flips (``success`` 1 to 0, the path length's low bit) and 40 random bits of one row's record: each
    copy is refused with one line or prints the table of the other rows, naming the row; ``bench`` reruns it.
    """
    db, expected = good_db
    data = db.read_bytes()
    with sqlite3.connect(db) as conn:
        trial = conn.execute("SELECT min(trial_id) FROM trials WHERE planner='astar' AND success=1").fetchone()[0]
    success, length, whole = row_bytes(db, data, "astar", trial)
    rng = random.Random(0)
    flips = [(success, 0), (length, 0), *((rng.choice(whole), rng.randrange(8)) for _ in range(40))]
    seen: dict[str, int] = {"named": 0, "refused": 0, "same": 0}
    for i, (at, bit) in enumerate(flips):
        bad = bytearray(data)
        bad[at] ^= 1 << bit
        copy = tmp_path / f"row{i}.sqlite"
        copy.write_bytes(bytes(bad))
        outcome = read_flipped(copy, db, expected, tmp_path)
        seen[outcome] += 1
        assert i >= 2 or outcome == "named", (i, outcome)  # the two targeted flips: the row named, the rest read
    assert seen["named"] >= 30
    repaired = tmp_path / "row0.sqlite"
    args = ["bench", "--scen", str(db.parent / "data"), "--planner", "astar", "--planner", "dijkstra",
            "--db", str(repaired), "--workers", "1", "--quiet"]  # fmt: skip
    rerun = CliRunner().invoke(app, args)
    assert rerun.exit_code == 0 and "failed their checksum, run and stored again: 1" in rerun.stderr
    after = CliRunner().invoke(app, ["table", str(repaired), "--json"])
    assert after.exit_code == 0 and DAMAGED not in after.stderr
    assert _without_times(json.loads(after.stdout)) == _without_times(json.loads(expected))
    record("db-row-values", len(flips), f"{seen['named']} read with the row named and left out (the table of the "
           f"others), {seen['refused']} refused with one line, {seen['same']} read exactly; never counted; bench "
           "runs the row again", lost="nothing (bench runs the damaged trial again)")  # fmt: skip


def _without_times(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if not k.startswith("wall_time")} for r in rows]


def test_a_full_disk_is_said_and_the_database_kept(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """SQLITE_FULL mid-bench (the database capped at its current size) is the disk full, not a damaged file."""
    write_dataset(tmp_path / "data", maps=2, pairs=5, seed=3)
    db = tmp_path / "full.sqlite"
    args = ["bench", "--scen", str(tmp_path / "data"), "--db", str(db), "--workers", "1", "--quiet", "--json"]
    first = CliRunner().invoke(app, [*args, "--planner", "astar"])
    assert first.exit_code == 0, first.output
    connect = ResultsDB._connect

    def full(self: ResultsDB, create: bool) -> sqlite3.Connection:
        conn = connect(self, create)
        pages = conn.execute("PRAGMA page_count").fetchone()[0]
        conn.execute(f"PRAGMA max_page_count = {pages}")  # no page more: what a full disk does to SQLite
        return conn

    tried = 0
    with monkeypatch.context() as patched:
        patched.setattr(ResultsDB, "_connect", full)
        for planner in ("dijkstra", "astar,dijkstra"):
            result = CliRunner().invoke(app, [*args, "--planner", planner])
            tried += 1
            assert isinstance(result.exception, InputError), repr(result.exception)
            assert "the disk is full" in str(result.exception) and "damaged" not in str(result.exception)
    kept = CliRunner().invoke(app, ["table", str(db), "--json"])
    assert kept.exit_code == 0, kept.output  # every trial stored before the disk filled is there, and readable
    before, after = json.loads(first.stdout)[0], json.loads(kept.stdout)[0]
    assert after["planner"] == "astar" and after["trials"] == 10 and after["path_length"] == before["path_length"]
    resumed = CliRunner().invoke(app, [*args, "--planner", "astar,dijkstra"])
    assert resumed.exit_code == 0 and [r["trials"] for r in json.loads(resumed.stdout)] == [10, 10]
    with sqlite3.connect(db) as conn:
        assert conn.execute("PRAGMA integrity_check").fetchone() == ("ok",)
    record("db-disk-full", tried, "said 'the disk is full' with one line, exit 2; the database kept (every trial "
           "stored before the disk filled reads) and the rerun resumed to 10 of 10")  # fmt: skip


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
def tiny_disk(folder: Path, kilobytes: int):
    """A ``kilobytes`` tmpfs mounted on ``folder`` (root only; skipped where it cannot be mounted)."""
    folder.mkdir()
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={kilobytes}k", "tmpfs", str(folder)],
                             capture_output=True, check=False)  # fmt: skip
    if mounted.returncode != 0:
        pytest.skip("cannot mount a small tmpfs here (needs root)")
    try:
        yield folder
    finally:
        subprocess.run(["umount", "--lazy", str(folder)], capture_output=True, check=False)  # even if still open


@pytest.mark.parametrize("left_kb", [0, 64])
def test_a_real_full_disk_is_said_and_the_database_kept(tmp_path: Path, left_kb: int) -> None:
    """A disk really full: at 0 kB left SQLite fails making its shared-memory file (an I/O error), at 64 kB
    mid-run appending to its log (SQLITE_FULL); both are the disk full, one line, and the rerun resumes."""
    write_dataset(tmp_path / "data", maps=2, pairs=5, seed=3)
    with tiny_disk(tmp_path / "disk", 384) as disk:
        db = disk / "r.sqlite"
        args = ["bench", "--scen", str(tmp_path / "data"), "--db", str(db), "--workers", "1", "--quiet", "--json"]
        assert satplanner(*args, "--planner", "astar").returncode == 0
        with contextlib.closing(sqlite3.connect(db)) as conn:
            conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
        filler = disk / "filler"
        filler.write_bytes(bytes(max(0, shutil.disk_usage(disk).free - 1024 * left_kb)))
        full = satplanner(*args, "--planner", "dijkstra,apf")
        assert_refused(full, "the disk is full")
        assert "damaged" not in full.stderr
        filler.unlink()
        kept = satplanner("table", str(db), "--run", "1", "--json")  # the run stored before the disk filled
        assert kept.returncode == 0 and json.loads(kept.stdout)[0]["trials"] == 10, kept.stderr
        resumed = satplanner(*args, "--planner", "dijkstra,apf")
        assert resumed.returncode == 0 and [r["trials"] for r in json.loads(resumed.stdout)] == [10, 10]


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
