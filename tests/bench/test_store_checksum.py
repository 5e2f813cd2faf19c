"""Each stored trial carries a checksum of its values: an altered row is named and counted nowhere.

``integrity_check`` sees a damaged file, not a row whose success or path length changed; the
checksum does. A database from before checksums still reads, and its first writer adds them.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest

from satplanner.bench.specs import PlannerSpec, SpecKey, resolve
from satplanner.bench.store import ResultsDB, StoredRow, _first_problem, checksum
from satplanner.bench.trial import TrialOutcome
from satplanner.errors import InputError


def stored(path: Path) -> tuple[SpecKey, SpecKey]:
    """A database of A* and Dijkstra on three trials each (all successes); their keys."""
    astar, dijkstra = resolve(PlannerSpec("astar")), resolve(PlannerSpec("dijkstra"))
    with ResultsDB(path) as db:
        for key in (astar, dijkstra):
            db.add(key, "d", [TrialOutcome(f"t#{i}", True, 3 + i, 30, 0.001, path=[[0, 0]]) for i in range(3)])
    return astar, dijkstra


def alter(path: Path, sql: str) -> None:
    """Change stored values behind the store's back, as a flipped bit on disk would."""
    with sqlite3.connect(path) as conn:
        conn.execute(sql)


def test_an_altered_row_is_named_and_left_out_of_every_read(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    path = tmp_path / "r.sqlite"
    astar, dijkstra = stored(path)
    alter(path, "UPDATE trials SET success = 0 WHERE planner = 'astar' AND trial_id = 't#1'")
    alter(path, "UPDATE trials SET path_length = path_length + 1 WHERE planner = 'dijkstra' AND trial_id = 't#2'")
    with ResultsDB(path, create=False) as db:
        assert db.tally(astar, "d") == (2, 2)
        assert db.done_trials(astar, "d") == {"t#0", "t#2"}
        assert [r.trial_id for r in db.records(dijkstra, "d")] == ["t#0", "t#1"]
        assert [o["trial_id"] for o in db.outcomes(dijkstra, "d")] == ["t#0", "t#1"]
        assert list(db.damaged.values()) == ["astar t#1", "dijkstra t#2"]
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("warning: stored trials that fail their checksum")
    assert err.endswith("rerun the bench to run them again (2): astar t#1, dijkstra t#2\n")


def test_a_missing_checksum_or_undecodable_text_is_damage_too(tmp_path: Path) -> None:
    path = tmp_path / "r.sqlite"
    astar, _ = stored(path)
    alter(path, "UPDATE trials SET checksum = NULL WHERE planner = 'astar' AND trial_id = 't#0'")
    alter(path, "UPDATE trials SET path = CAST(X'5bff5d' AS TEXT) WHERE planner = 'astar' AND trial_id = 't#2'")
    with ResultsDB(path, create=False) as db:
        assert [r.trial_id for r in db.records(astar, "d")] == ["t#1"]
        assert sorted(db.damaged.values()) == ["astar t#0", "astar t#2"]
        db.damaged.clear()  # reported above: keep the test's output quiet


def test_bench_stores_a_damaged_trial_again(tmp_path: Path) -> None:
    path = tmp_path / "r.sqlite"
    astar, _ = stored(path)
    alter(path, "UPDATE trials SET success = 0 WHERE planner = 'astar' AND trial_id = 't#1'")
    with ResultsDB(path) as db:
        assert db.done_trials(astar, "d") == {"t#0", "t#2"}  # what resume reruns: t#1
        assert db.add(astar, "d", [TrialOutcome("t#1", True, 4, 30, 0.001)]) == 1
        assert db.tally(astar, "d") == (3, 3) and db.damaged == {}
        assert db.damage_note() == "stored trials that failed their checksum, run and stored again: 1"
        db.damaged[("astar", "x", "-", "d", "t#9")] = "astar t#9"
        assert db.damage_note() == (
            "stored trials that fail their checksum (their values were altered on disk) are left out of every count "
            "and export; rerun the bench to run them again (1): astar t#9; "
            "stored trials that failed their checksum, run and stored again: 1"
        )
        db.damaged.clear()
        db.stored_again = 0


def test_a_database_from_before_checksums_reads_and_its_first_writer_adds_them(tmp_path: Path) -> None:
    path = tmp_path / "old.sqlite"
    astar, _ = stored(path)
    alter(path, "ALTER TABLE trials DROP COLUMN checksum")
    before = path.read_bytes()
    with ResultsDB(path, create=False) as db:  # a reader writes nothing: the rows are read as they are
        assert db.tally(astar, "d") == (3, 3) and db.damaged == {}
    assert path.read_bytes() == before
    with ResultsDB(path) as db:
        assert db.tally(astar, "d") == (3, 3) and db.damaged == {}
        columns = ", ".join(StoredRow._fields)
        rows = db.conn.execute(f"SELECT {columns}, checksum FROM trials").fetchall()
    assert len(rows) == 6 and all(row[-1] == checksum(row[:-1]) for row in rows)
    alter(path, "UPDATE trials SET wall_time_s = 0.5 WHERE planner = 'astar' AND trial_id = 't#0'")
    with ResultsDB(path, create=False) as db:  # protected from then on
        assert db.tally(astar, "d") == (2, 2)
        db.damaged.clear()


def test_the_checksum_covers_every_stored_value() -> None:
    row = StoredRow("astar", "c", "-", "d", "t#0", 1, 3, 30, 0.001, None, None, "[]", "{}", 1.0, None)
    sums = {checksum(row)}
    for i, value in enumerate(row):
        changed = list(row)
        changed[i] = "x" if value is None else (value + 1 if isinstance(value, int | float) else value + "x")
        sums.add(checksum(changed))
    assert len(sums) == len(row) + 1


def test_the_checksum_of_a_row_is_pinned() -> None:
    """Every database written so far holds these sums: a changed checksum would read all its rows as damaged."""
    row = StoredRow("astar", "c", "-", "d", "t#0", 1, 3, 30, 0.001, None, None, "[]", "{}", 1.0, None)
    assert checksum(row) == "cf3a83329dffa73aa5e27e46c17b5f99"


@pytest.mark.parametrize(
    ("sql", "named"),
    [
        ("UPDATE runs SET specs = replace(specs, '\"astar\"', '\"dijkstra\"')", "run 1's record"),
        ("UPDATE runs SET finished_at = NULL", "run 1's record"),
        ("UPDATE datasets SET trials = trials + 1", "dataset d's size"),
        ("UPDATE configs SET config = replace(config, 'astar', 'dijkstra')", "configuration "),
    ],
)
def test_an_altered_run_dataset_or_configuration_is_refused_naming_it(tmp_path: Path, sql: str, named: str) -> None:
    """A run's specs, its end, the dataset's size or a configuration read wrong would give a wrong table."""
    path = tmp_path / "r.sqlite"
    astar = resolve(PlannerSpec("astar"))
    with ResultsDB(path) as db:
        db.register([astar], "d", 3, "test")
        db.finish_run(db.start_run("table1", "d", [astar], "bench"))
        assert db.run(1).finished and db.dataset_trials("d") == 3
    alter(path, sql)
    refused = pytest.raises(InputError, match=f"damaged: {named}.*fails its checksum")
    with ResultsDB(path, create=False) as db, refused as e:
        db.run(1)
        db.dataset_trials("d")
    assert e.value.path == str(path) and e.value.cause.endswith("; restore it from a copy or start a new one")


def test_runs_datasets_and_configurations_from_before_checksums_read_and_are_sealed(tmp_path: Path) -> None:
    path = tmp_path / "old.sqlite"
    astar = resolve(PlannerSpec("astar"))
    with ResultsDB(path) as db:
        db.register([astar], "d", 3, "test")
        db.start_run("table1", "d", [astar], "bench")
    for table in ("runs", "datasets", "configs"):
        alter(path, f"ALTER TABLE {table} DROP COLUMN checksum")
    with ResultsDB(path, create=False) as db:
        assert db.run(1).keys == [astar] and db.dataset_trials("d") == 3
    with ResultsDB(path) as db:
        db.run(1)
    alter(path, "UPDATE runs SET command = 'bench --other'")
    with ResultsDB(path, create=False) as db, pytest.raises(InputError, match="run 1's record fails its checksum"):
        db.run(1)


@pytest.mark.parametrize(("altered", "listed"), [(10, ""), (11, " and 1 more"), (12, " and 2 more")])
def test_the_damage_note_names_ten_altered_rows_and_counts_the_rest(tmp_path: Path, altered: int, listed: str) -> None:
    path = tmp_path / "r.sqlite"
    astar = resolve(PlannerSpec("astar"))
    with ResultsDB(path) as db:
        db.add(astar, "d", [TrialOutcome(f"t#{i:02}", True, 3, 30, 0.001, path=[[0, 0]]) for i in range(12)])
    alter(path, f"UPDATE trials SET path_length = 4 WHERE trial_id < 't#{altered:02}'")
    with ResultsDB(path, create=False) as db:
        assert db.tally(astar, "d") == (12 - altered, 12 - altered)
        note = db.damage_note()
    names = ", ".join(f"astar t#{i:02}" for i in range(10))
    assert note is not None and note.endswith(f"rerun the bench to run them again ({altered}): {names}{listed}")


def test_a_damaged_index_is_refused_on_opening_naming_what_integrity_check_found(tmp_path: Path) -> None:
    """The primary key's index emptied on disk: ``integrity_check`` sees it before any read."""
    path = tmp_path / "r.sqlite"
    stored(path)
    with sqlite3.connect(path) as conn:
        conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
        index = conn.execute("SELECT name FROM sqlite_master WHERE type='index' AND tbl_name='trials'").fetchone()[0]
        rootpage = conn.execute("SELECT rootpage FROM sqlite_master WHERE name=?", (index,)).fetchone()[0]
        page_size = conn.execute("PRAGMA page_size").fetchone()[0]
    raw = bytearray(path.read_bytes())
    start = page_size * (rootpage - 1)
    raw[start + 8 : start + page_size] = bytes(page_size - 8)
    path.write_bytes(bytes(raw))
    for create in (False, True):
        with pytest.raises(InputError) as e:
            ResultsDB(path, create=create)
        assert e.value.path == str(path), create
        assert e.value.cause.startswith("the results database is damaged (On tree page ") and "\n" not in str(e.value)
        assert e.value.cause.endswith(", and more); restore it from a copy or start a new one")  # one line, the first


@pytest.mark.parametrize(
    ("rows", "said"),
    [
        (["*** in database main ***\nOn page 3 cell 5: bad\nOn page 3 cell 4: bad"], "On page 3 cell 5: bad, and more"),
        (["row 7 missing from index i", "row 9 missing from index i"], "row 7 missing from index i, and more"),
        (["  wrong # of entries in index i  "], "wrong # of entries in index i"),
        (["*** in database main ***"], "no detail given"),
    ],
)  # fmt: skip
def test_integrity_check_s_report_is_told_in_one_line(rows: list[str], said: str) -> None:
    assert _first_problem(rows) == said
