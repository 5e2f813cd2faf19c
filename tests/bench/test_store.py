"""The results database keeps each trial once, whatever is stored again (its primary key)."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import numpy as np
import pytest

from satplanner.bench.specs import PlannerSpec, resolve
from satplanner.bench.store import ResultsDB, default_db, results_path
from satplanner.bench.trial import TrialOutcome
from satplanner.errors import InputError


def outcome(trial_id: str, length: int) -> TrialOutcome:
    return TrialOutcome(trial_id, True, length, 10 * length, 0.001, path=[[0, 0]])


def test_a_trial_stored_twice_is_kept_once_with_its_first_outcome(tmp_path: Path) -> None:
    key = resolve(PlannerSpec("astar"))
    with ResultsDB(tmp_path / "r.sqlite") as db:
        assert db.add(key, "data", [outcome("a#0", 3), outcome("a#1", 4)]) == 2
        assert db.add(key, "data", [outcome("a#0", 99), outcome("a#2", 5)]) == 1  # a#0 again: ignored
        assert db.tally(key, "data") == (3, 3)
        assert [r.path_length for r in db.records(key, "data")] == [3, 4, 5]
        other = resolve(PlannerSpec("dijkstra"))
        assert db.add(other, "data", [outcome("a#0", 3)]) == 1  # same trial, another planner: its own row
        assert db.add(key, "other-data", [outcome("a#0", 3)]) == 1  # same trial id, another dataset
    with sqlite3.connect(tmp_path / "r.sqlite") as conn:
        keys = [row[1] for row in conn.execute("PRAGMA table_info(trials)") if row[5]]
        count = conn.execute("SELECT COUNT(*) FROM trials").fetchone()[0]
    assert keys == ["planner", "config_hash", "prompt_version", "dataset_hash", "trial_id"] and count == 5


def test_the_default_database_is_results_sqlite_in_the_data_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("SATPLANNER_DATA", str(tmp_path / "data"))
    assert default_db() == results_path(None) == tmp_path / "data" / "results.sqlite"
    assert results_path("elsewhere.sqlite") == Path("elsewhere.sqlite")
    monkeypatch.delenv("SATPLANNER_DATA")
    assert default_db() == Path("satplanner-data") / "results.sqlite"


def test_a_missing_a_dangling_or_a_folder_database_is_refused_naming_it(tmp_path: Path) -> None:
    missing, dangling, folder = tmp_path / "missing.sqlite", tmp_path / "dangling.sqlite", tmp_path / "folder.sqlite"
    dangling.symlink_to(tmp_path / "gone.sqlite")
    folder.mkdir()
    said = {}
    for path in (missing, dangling, folder):
        with pytest.raises(InputError) as e:
            ResultsDB(path, create=path != missing)
        said[path.name] = (e.value.cause, e.value.path)
    assert said == {
        "missing.sqlite": ("results database not found", str(missing)),
        "dangling.sqlite": ("cannot read the results database: No such file or directory", str(dangling)),
        "folder.sqlite": ("the results database is not a regular file", str(folder)),
    }


def test_details_are_stored_as_canonical_json(tmp_path: Path) -> None:
    """Sorted keys, and values JSON has no type for (a path, a numpy number) as their text: same details, same text."""
    key = resolve(PlannerSpec("astar"))
    details = {"where": Path("maps") / "a.json", "moves": np.int64(7), "b": 1, "a": [2]}
    with ResultsDB(tmp_path / "r.sqlite") as db:
        db.add(key, "data", [TrialOutcome("a#0", True, 3, 30, 0.001, path=[[0, 0]], details=details)])
        (stored,) = db.conn.execute("SELECT details FROM trials").fetchone()
    assert stored == '{"a": [2], "b": 1, "moves": "7", "where": "maps/a.json"}'


def test_a_new_database_gets_its_folders_or_says_why_it_cannot(tmp_path: Path) -> None:
    with ResultsDB(tmp_path / "a" / "b" / "r.sqlite") as db:
        assert db.tally(resolve(PlannerSpec("astar")), "data") == (0, 0)
    (tmp_path / "file").write_text("")
    below_a_file = tmp_path / "file" / "sub" / "r.sqlite"
    with pytest.raises(InputError) as e:
        ResultsDB(below_a_file)
    assert (e.value.cause, e.value.path) == (
        "cannot create the results database's folder: Not a directory",
        str(below_a_file),
    )


@pytest.mark.parametrize("create", [True, False])
def test_a_file_that_is_not_sqlite_is_refused_naming_it(tmp_path: Path, create: bool) -> None:
    text = tmp_path / "notes.sqlite"
    text.write_text("not a database, only some notes\n" * 200)
    with pytest.raises(InputError) as e:
        ResultsDB(text, create=create)
    assert (e.value.cause, e.value.path) == ("not a satplanner results database (not an SQLite file)", str(text))
    assert text.read_text() == "not a database, only some notes\n" * 200
