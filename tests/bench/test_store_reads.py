"""What the results database reads back: each key's own trials, the true tallies and kinds, the right run.

Each test pins one behaviour a silent bug would corrupt: resume skipping trials of another
dataset or prompt version as done, failures counted as successes, a trial that raised stored as
a result, an unknown failure kind lost, the wrong run picked, an unfinished run read as finished,
a foreign SQLite file taken for a results database.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import shutil
import sqlite3
import subprocess
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from satplanner.bench.specs import PlannerSpec, resolve
from satplanner.bench.store import ResultsDB, StoredRow, checksum
from satplanner.bench.trial import TrialOutcome
from satplanner.errors import InputError
from satplanner.failure import FailureKind


def ok(trial_id: str) -> TrialOutcome:
    return TrialOutcome(trial_id, True, 3, 30, 0.001, path=[[0, 0]])


def failed(trial_id: str) -> TrialOutcome:
    return TrialOutcome(trial_id, False, None, 12, 0.002, "stuck at (1, 2)", FailureKind.STUCK)


def rewrite(db: ResultsDB, trial_id: str, **values: object) -> None:
    """Change a stored row's values as a newer version would write them (its checksum computed anew)."""
    columns = ", ".join(StoredRow._fields)
    row = StoredRow._make(db.conn.execute(f"SELECT {columns} FROM trials WHERE trial_id=?", (trial_id,)).fetchone())
    row = row._replace(**values)
    with db.conn:
        db.conn.execute("DELETE FROM trials WHERE trial_id=?", (trial_id,))
        db.conn.execute(f"INSERT INTO trials ({columns}, checksum) VALUES ({', '.join('?' * 16)})",
                        (*row, checksum(row)))  # fmt: skip


def test_done_trials_are_those_of_the_same_dataset_and_prompt_version(tmp_path: Path) -> None:
    """Resume must redo a new dataset's or a new prompt's trials, not skip them as done."""
    key = resolve(PlannerSpec("astar"))
    newer_prompt = dataclasses.replace(key, prompt_version="v2")
    with ResultsDB(tmp_path / "r.sqlite") as db:
        db.add(key, "data-1", [ok("t#0"), ok("t#1")])
        db.add(key, "data-2", [ok("t#2")])
        db.add(newer_prompt, "data-1", [ok("t#3")])
        assert db.done_trials(key, "data-1") == {"t#0", "t#1"}
        assert db.done_trials(key, "data-2") == {"t#2"}
        assert db.done_trials(newer_prompt, "data-1") == {"t#3"}
        assert db.done_trials(newer_prompt, "data-2") == set()
        assert db.tally(newer_prompt, "data-1") == (1, 1)
        assert [r.trial_id for r in db.records(key, "data-1")] == ["t#0", "t#1"]


def test_tally_counts_failures_apart_from_successes(tmp_path: Path) -> None:
    key = resolve(PlannerSpec("apf"))
    with ResultsDB(tmp_path / "r.sqlite") as db:
        db.add(key, "d", [ok("t#0"), failed("t#1"), failed("t#2")])
        assert db.tally(key, "d") == (3, 1)
        assert db.tally(key, "other") == (0, 0)


def test_a_trial_that_raised_is_not_stored(tmp_path: Path) -> None:
    """Its error is reported and the next run retries it: a stored row would end it as a result."""
    key = resolve(PlannerSpec("astar"))
    raised = dataclasses.replace(failed("t#1"), error="Traceback ...\nZeroDivisionError")
    with ResultsDB(tmp_path / "r.sqlite") as db:
        assert db.add(key, "d", [ok("t#0"), raised]) == 1
        assert db.done_trials(key, "d") == {"t#0"}


def test_failure_kinds_read_back_and_an_unknown_one_reads_as_unknown(tmp_path: Path) -> None:
    """A kind written by a newer version is still a failure of some kind, never None (a success's kind)."""
    key = resolve(PlannerSpec("apf"))
    with ResultsDB(tmp_path / "r.sqlite") as db:
        db.add(key, "d", [ok("t#0"), failed("t#1"), failed("t#2")])
        rewrite(db, "t#2", failure_kind="from-the-future")
        kinds = {r.trial_id: r.failure_kind for r in db.records(key, "d")}
        stored = {o["trial_id"]: o["failure_kind"] for o in db.outcomes(key, "d")}
    assert kinds == stored == {"t#0": None, "t#1": FailureKind.STUCK, "t#2": FailureKind.UNKNOWN}


def test_run_picks_the_newest_run_of_a_kind_and_reads_whether_it_finished(tmp_path: Path) -> None:
    keys = [resolve(PlannerSpec("astar"))]
    with ResultsDB(tmp_path / "r.sqlite") as db:
        first = db.start_run("table1", "data-1", keys, "bench 1")
        db.finish_run(first)
        second = db.start_run("table1", "data-2", keys, "bench 2")
        ablation = db.start_run("table2", "data-3", keys, "bench --table2")
        db.finish_run(ablation)
        newest = db.run(kind="table1")
        assert (newest.run_id, newest.dataset_hash, newest.command) == (second, "data-2", "bench 2")
        assert not newest.finished
        assert db.run(first).finished and db.run(first).dataset_hash == "data-1"
        assert db.run().run_id == ablation and db.run().finished
        assert [k.config_hash for k in newest.keys] == [keys[0].config_hash]
        with pytest.raises(InputError, match="no run 99"):
            db.run(99)


def test_a_foreign_sqlite_file_is_refused_and_left_unchanged(tmp_path: Path) -> None:
    foreign = tmp_path / "other.sqlite"
    with sqlite3.connect(foreign) as conn:
        conn.execute("CREATE TABLE customers (name TEXT)")
    before = foreign.read_bytes()
    for create in (True, False):
        with pytest.raises(InputError, match=r"not a satplanner results database .*customers"):
            ResultsDB(foreign, create=create)
    assert foreign.read_bytes() == before


def sqlite_error(code: int, name: str) -> sqlite3.OperationalError:
    exc = sqlite3.OperationalError("disk I/O error" if name.startswith("SQLITE_IOERR") else "database or disk is full")
    exc.sqlite_errorcode, exc.sqlite_errorname = code, name
    return exc


def test_a_full_disk_or_a_failing_one_is_not_called_damage(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """On a full disk SQLite's first failure is often an I/O error (its shared-memory file): free space decides."""
    from satplanner.bench import store

    def said(code: int, name: str, free: int) -> str:
        monkeypatch.setattr(store.shutil, "disk_usage", lambda _: shutil._ntuple_diskusage(10**9, 10**9 - free, free))
        return str(store._database_error(sqlite_error(code, name), tmp_path / "r.sqlite"))

    assert "the disk is full" in said(sqlite3.SQLITE_FULL, "SQLITE_FULL", 10**8)
    assert "the disk is full" in said(4874, "SQLITE_IOERR_SHMSIZE", 4096)
    failing = said(778, "SQLITE_IOERR_WRITE", 10**8)
    assert "the disk failed" in failing and "SQLITE_IOERR_WRITE" in failing and "damaged" not in failing


def test_stored_pairs_read_each_configuration_as_a_run_recorded_it_else_from_its_configs_row(tmp_path: Path) -> None:
    """Trials stored without a run (an experiment) are still read under their label, family and robot; trials of a
    configuration nothing recorded under the bare planner name."""
    run_key = resolve(PlannerSpec("astar"))
    experiment_key = resolve(PlannerSpec.of("dstar-lite", lidar_range=4), executor="kinematic")
    unrecorded = resolve(PlannerSpec("apf"))
    with ResultsDB(tmp_path / "r.sqlite") as db:
        db.start_run("table1", "d", [run_key], "bench")
        db.add(run_key, "d", [ok("t#0")])
        db.register([experiment_key], "e", 2, "experiment")
        db.add(experiment_key, "e", [ok("t#0"), failed("t#1")])
        db.add(unrecorded, "d", [ok("t#1")])
        pairs = db.stored_pairs()
    assert [(key, dataset) for key, dataset in pairs[:2]] == [(run_key, "d"), (experiment_key, "e")]
    key = pairs[1][0]
    assert (key.label, key.family, key.executor, key.config) == (
        "dstar-lite:lidar_range=4@kinematic", "search-based", "kinematic", experiment_key.config
    )  # fmt: skip
    bare, dataset = pairs[2]
    assert dataset == "d" and (bare.spec, bare.family, bare.executor) == (PlannerSpec("apf"), "", "grid")
    assert bare.config == {}
    assert (bare.config_hash, bare.prompt_version, bare.network_bound) == (unrecorded.config_hash, "-", False)


def test_every_value_of_a_trial_reads_back_as_it_was_stored(tmp_path: Path) -> None:
    key = resolve(PlannerSpec("astar"))
    invalid = TrialOutcome(
        "t#1", False, None, 17, 0.25, "invalid path: it crosses (2, 3)", FailureKind.INVALID_PATH,
        warning="the path crosses an obstacle", path=[[0, 0], [1, 0]], details={"repairs": 2, "why": ["x"]},
    )  # fmt: skip
    with ResultsDB(tmp_path / "r.sqlite") as db:
        db.add(key, "d", [ok("t#0"), invalid])
        records = db.records(key, "d")
        outcomes = db.outcomes(key, "d")
        warnings = db.conn.execute("SELECT trial_id, warning FROM trials ORDER BY trial_id").fetchall()
    assert [(r.success, r.path_length, r.search_space, r.wall_time_s, r.failure_kind) for r in records] == [
        (True, 3, 30, 0.001, None), (False, None, 17, 0.25, FailureKind.INVALID_PATH),
    ]  # fmt: skip
    assert outcomes[1] == {
        "trial_id": "t#1", "success": 0, "path_length": None, "search_space": 17, "wall_time_s": 0.25,
        "failure_kind": FailureKind.INVALID_PATH, "failure_reason": "invalid path: it crosses (2, 3)",
        "path": [[0, 0], [1, 0]], "details": {"repairs": 2, "why": ["x"]},
    }  # fmt: skip
    assert (outcomes[0]["search_space"], outcomes[0]["details"]) == (30, {})
    assert warnings == [("t#0", None), ("t#1", "the path crosses an obstacle")]


def test_a_full_or_failing_disk_is_said_in_full_naming_the_database(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from satplanner.bench import store

    db = tmp_path / "results" / "r.sqlite"
    asked: list[Path] = []

    def usage(folder: Path) -> shutil._ntuple_diskusage:
        asked.append(folder)
        return shutil._ntuple_diskusage(10**9, 10**9 - store.FULL_BELOW, store.FULL_BELOW)

    monkeypatch.setattr(store.shutil, "disk_usage", usage)
    full = store._database_error(sqlite_error(sqlite3.SQLITE_FULL, "SQLITE_FULL"), db)
    assert (full.path, full.cause) == (
        str(db),
        "the disk is full: the results database is kept as it was, with every trial stored before; "
        "free some space and rerun the same command to resume",
    )
    failing = store._database_error(sqlite_error(4874, "SQLITE_IOERR_SHMSIZE"), db)  # exactly FULL_BELOW free
    assert asked == [db.parent] and failing.path == str(db)
    assert failing.cause == (
        "the disk failed reading or writing the results database (SQLITE_IOERR_SHMSIZE); "
        "check the disk: the database itself may be whole"
    )
    unnamed = sqlite3.OperationalError("disk I/O error")
    unnamed.sqlite_errorcode = 778
    assert "(disk I/O error); check the disk" in store._database_error(unnamed, db).cause

    def gone(folder: Path) -> None:
        raise FileNotFoundError(folder)

    monkeypatch.setattr(store.shutil, "disk_usage", gone)  # the folder cannot be measured: not taken for full
    assert store._database_error(sqlite_error(4874, "SQLITE_IOERR_SHMSIZE"), db).cause.startswith("the disk failed")


def test_a_schema_that_does_not_decode_is_named_damaged_with_its_bad_bytes_replaced(tmp_path: Path) -> None:
    from satplanner.bench import store

    error = UnicodeDecodeError("utf-8", b"table tr\xffals", 8, 9, "invalid start byte")
    said = store._database_error(error, tmp_path / "r.sqlite")
    assert said.cause == (
        "the results database is damaged (table tr\ufffdals); restore it from a copy or start a new one"
    )


@pytest.mark.parametrize(
    ("message", "said"),
    [
        ("file is not a database", "not a satplanner results database (not an SQLite file)"),
        ("attempt to write a readonly database", "the results database is read-only (file or folder not writable): "
         "cannot store trials"),
        ("attempt to write a read-only database", "the results database is read-only (file or folder not writable): "
         "cannot store trials"),
        ("unable to open database file", "cannot open the results database (is its folder readable and writable?)"),
        ("database disk image is malformed", "the results database is damaged (database disk image is malformed); "
         "restore it from a copy or start a new one"),
    ],
)  # fmt: skip
def test_each_sqlite_failure_is_said_in_one_line_naming_the_database(tmp_path: Path, message: str, said: str) -> None:
    from satplanner.bench import store

    error = store._database_error(sqlite3.DatabaseError(message), tmp_path / "r.sqlite")
    assert (error.cause, error.path) == (said, str(tmp_path / "r.sqlite"))


@contextlib.contextmanager
def unwritable(folder: Path) -> Iterator[None]:
    """``folder`` read-only, also for root (who ignores permission bits): made immutable, else chmod."""
    root = os.geteuid() == 0
    if root and shutil.which("chattr") is None:
        pytest.skip("root without chattr cannot make a folder read-only")
    mode = folder.stat().st_mode
    try:
        if root:
            subprocess.run(["chattr", "+i", str(folder)], check=True, capture_output=True)
        else:
            folder.chmod(0o555)
        yield
    finally:
        if root:
            subprocess.run(["chattr", "-i", str(folder)], capture_output=True)
        folder.chmod(mode)


def test_a_reader_reads_a_database_in_a_folder_it_cannot_write(tmp_path: Path) -> None:
    """SQLite cannot make the write-ahead log's files there: the reader opens the file as immutable instead."""
    folder = tmp_path / "ro"
    folder.mkdir()
    key = resolve(PlannerSpec("astar"))
    with ResultsDB(folder / "r.sqlite") as db:
        db.add(key, "d", [ok("t#0"), failed("t#1")])
    with unwritable(folder), ResultsDB(folder / "r.sqlite", create=False) as db:
        assert db.tally(key, "d") == (2, 1) and db.done_trials(key, "d") == {"t#0", "t#1"}
    assert [p.name for p in folder.iterdir()] == ["r.sqlite"]


def test_a_second_writer_waits_for_the_first_writers_transaction(tmp_path: Path) -> None:
    """Longer than SQLite's default five seconds: a bench storing its trials is not refused while another writes."""
    path = tmp_path / "r.sqlite"
    key = resolve(PlannerSpec("astar"))
    ResultsDB(path).close()
    holding = threading.Event()

    def write_slowly() -> None:
        conn = sqlite3.connect(path)
        conn.execute("BEGIN IMMEDIATE")
        holding.set()
        time.sleep(6)
        conn.commit()
        conn.close()

    other = threading.Thread(target=write_slowly)
    other.start()
    holding.wait()
    with ResultsDB(path) as db:
        assert db.add(key, "d", [ok("t#0")]) == 1
    other.join()


def test_a_foreign_sqlite_file_is_named_with_its_first_five_tables(tmp_path: Path) -> None:
    foreign = tmp_path / "shop.sqlite"
    with sqlite3.connect(foreign) as conn:
        for name in ("orders", "customers", "items", "stock", "prices", "zones", "accounts"):
            conn.execute(f"CREATE TABLE {name} (x)")
    with pytest.raises(InputError) as e:
        ResultsDB(foreign, create=False)
    assert (e.value.cause, e.value.path) == (
        "not a satplanner results database (it holds other tables: accounts, customers, items, orders, prices)",
        str(foreign),
    )


def test_a_trials_table_without_the_stored_columns_is_refused_naming_those_it_lacks(tmp_path: Path) -> None:
    other = tmp_path / "other.sqlite"
    columns = [c for c in StoredRow._fields if c not in ("path", "details", "failure_kind")]
    with sqlite3.connect(other) as conn:
        conn.execute(f"CREATE TABLE trials ({', '.join(columns)})")
    with pytest.raises(InputError) as e:
        ResultsDB(other, create=False)
    assert (e.value.cause, e.value.path) == (
        "not a satplanner results database (its trials table lacks details, path)",
        str(other),
    )


def test_stored_pairs_refuse_an_altered_configuration_naming_it(tmp_path: Path) -> None:
    key = resolve(PlannerSpec.of("dstar-lite", lidar_range=4))
    path = tmp_path / "r.sqlite"
    with ResultsDB(path) as db:
        db.register([key], "e", 1, "experiment")
        db.add(key, "e", [ok("t#0")])
    with sqlite3.connect(path) as conn:
        conn.execute("UPDATE configs SET family = 'sampling-based'")
    with ResultsDB(path, create=False) as db, pytest.raises(InputError) as e:
        db.stored_pairs()
    assert e.value.cause.startswith(f"the results database is damaged: configuration {key.config_hash} fails its")
