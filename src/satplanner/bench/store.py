"""The results database: every finished trial, in SQLite (WAL), keyed so nothing is counted twice.

A trial's key is ``(planner, config_hash, prompt_version, dataset_hash, trial_id)``, the
table's primary key; rows are inserted with ``INSERT OR IGNORE``, so rerunning a trial
that is already stored changes nothing. Each completed unit of work is committed in its
own transaction the moment it arrives, so an interrupted run (Ctrl-C, ``kill -9``, a
crashed worker) loses at most the units still in flight, which the next run redoes.

Besides trials the database keeps each configuration's JSON (``configs``), each dataset's
size (``datasets``) and each bench invocation (``runs``: which specs, which dataset), so
``satplanner table DB`` rebuilds exactly the table a run printed, without rerunning.

Opening a file checks it first (one clear error, never a table from a bad file): that it is
a regular file, SQLite, with this schema (a foreign SQLite file is refused, not extended), and
whole (``PRAGMA integrity_check``, which unlike ``quick_check`` also verifies that the primary
key's index matches the table: a damaged index is how a damaged file came to count 1,002 trials
of a 1,000-trial dataset). Reading needs no write access: a reader (``create=False``) opens the
file read-only, so a database in a read-only folder or a read-only file still gives its tables;
a writer on such a file is refused with one line.

A failed trial's :class:`~satplanner.failure.FailureKind` has its own column, ``failure_kind``
(last, so databases written before it existed are upgraded in place by one ``ALTER TABLE``
plus one ``UPDATE`` that reads the kind their reasons then began with).
"""

from __future__ import annotations

import functools
import json
import sqlite3
import stat
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ParamSpec, TypeVar
from urllib.parse import quote

from satplanner.bench.metrics import TrialRecord
from satplanner.bench.specs import PlannerSpec, SpecKey
from satplanner.bench.trial import TrialOutcome
from satplanner.errors import InputError
from satplanner.failure import FailureKind
from satplanner.world.dataset import data_dir

SCHEMA = """
CREATE TABLE IF NOT EXISTS trials (
    planner TEXT NOT NULL,
    config_hash TEXT NOT NULL,
    prompt_version TEXT NOT NULL,
    dataset_hash TEXT NOT NULL,
    trial_id TEXT NOT NULL,
    success INTEGER NOT NULL,
    path_length INTEGER,
    search_space INTEGER,
    wall_time_s REAL NOT NULL,
    failure_reason TEXT,
    warning TEXT,
    path TEXT NOT NULL,
    details TEXT NOT NULL,
    finished_at REAL NOT NULL,
    failure_kind TEXT,
    PRIMARY KEY (planner, config_hash, prompt_version, dataset_hash, trial_id)
);
CREATE TABLE IF NOT EXISTS configs (
    config_hash TEXT PRIMARY KEY,
    planner TEXT NOT NULL,
    label TEXT NOT NULL,
    family TEXT NOT NULL,
    options TEXT NOT NULL,
    config TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS datasets (
    dataset_hash TEXT PRIMARY KEY,
    trials INTEGER NOT NULL,
    source TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS runs (
    run_id INTEGER PRIMARY KEY AUTOINCREMENT,
    kind TEXT NOT NULL,
    dataset_hash TEXT NOT NULL,
    specs TEXT NOT NULL,
    command TEXT NOT NULL,
    started_at REAL NOT NULL,
    finished_at REAL
);
"""


def default_db() -> Path:
    """``$SATPLANNER_DATA/results.sqlite`` (default ``./satplanner-data/results.sqlite``), beside the dataset."""
    return data_dir() / "results.sqlite"


def results_path(db: str | Path | None) -> Path:
    """``db``, else :func:`default_db`: the one place a command's or a benchmark's default database is resolved."""
    return Path(db) if db is not None else default_db()


@dataclass(frozen=True)
class RunInfo:
    """One recorded bench invocation."""

    run_id: int
    kind: str
    dataset_hash: str
    keys: list[SpecKey]
    command: str
    finished: bool


_P = ParamSpec("_P")
_R = TypeVar("_R")


def _database_error(exc: Exception, path: Path) -> InputError:
    """One clear line for an SQLite failure (damage, read-only, not a database)."""
    text = str(exc)
    if "not a database" in text:
        return InputError("not a satplanner results database (not an SQLite file)", path)
    if "readonly" in text or "read-only" in text:
        return InputError("the results database is read-only (file or folder not writable): cannot store trials", path)
    if "unable to open" in text:
        return InputError("cannot open the results database (is its folder readable and writable?)", path)
    return InputError(f"the results database is damaged ({text}); restore it from a copy or start a new one", path)


def _guarded(method: Callable[_P, _R]) -> Callable[_P, _R]:
    """Turn SQLite errors (and unreadable stored JSON) of a :class:`ResultsDB` method into one clear InputError."""

    @functools.wraps(method)
    def run(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        try:
            return method(*args, **kwargs)
        except (sqlite3.DatabaseError, json.JSONDecodeError, UnicodeDecodeError) as exc:
            db = args[0]
            assert isinstance(db, ResultsDB)
            raise _database_error(exc, db.path) from None

    return run


class ResultsDB:
    """A results database file; one writer (the bench's main process) at a time.

    ``create=False`` opens an existing file read-only (for tables and figures).
    """

    def __init__(self, path: str | Path, create: bool = True) -> None:
        self.path = Path(path)
        if self.path.exists() or self.path.is_symlink():
            try:
                mode = self.path.stat().st_mode
            except OSError as exc:
                raise InputError(f"cannot read the results database: {exc.strerror}", self.path) from None
            if not stat.S_ISREG(mode):
                raise InputError("the results database is not a regular file", self.path)
        elif not create:
            raise InputError("results database not found", self.path)
        else:
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise InputError(f"cannot create the results database's folder: {exc.strerror}", self.path) from None
        try:
            self.conn = self._connect(create)
        except sqlite3.DatabaseError as exc:
            raise _database_error(exc, self.path) from None
        try:
            self._check()
            if create:
                self.conn.execute("PRAGMA journal_mode=WAL")
                self.conn.execute("PRAGMA synchronous=NORMAL")
                self.conn.executescript(SCHEMA)
                self._upgrade()
        except sqlite3.DatabaseError as exc:
            self.conn.close()
            raise _database_error(exc, self.path) from None
        except InputError:
            self.conn.close()
            raise

    def _connect(self, create: bool) -> sqlite3.Connection:
        """A writer's connection, or a read-only one (immutable if the folder does not allow the WAL's files)."""
        if create:
            return sqlite3.connect(self.path, timeout=30.0)
        uri = f"file:{quote(str(self.path.resolve()))}?mode=ro"
        conn = sqlite3.connect(uri, uri=True, timeout=30.0)
        try:
            conn.execute("SELECT count(*) FROM sqlite_master").fetchone()
        except sqlite3.OperationalError:  # WAL in a read-only folder: no -shm can be made
            conn.close()
            conn = sqlite3.connect(uri + "&immutable=1", uri=True, timeout=30.0)
        return conn

    def _check(self) -> None:
        """InputError unless the file is an (empty or) satplanner results database, undamaged."""
        tables = {row[0] for row in self.conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        if tables and "trials" not in tables:
            listed = ", ".join(sorted(tables)[:5])
            raise InputError(f"not a satplanner results database (it holds other tables: {listed})", self.path)
        if tables:
            columns = {row[1] for row in self.conn.execute("PRAGMA table_info(trials)")}
            missing = sorted(_TRIAL_COLUMNS - columns)
            if missing:
                raise InputError(
                    f"not a satplanner results database (its trials table lacks {', '.join(missing)})", self.path
                )
        problems = [row[0] for row in self.conn.execute("PRAGMA integrity_check(3)")]
        if problems != ["ok"]:
            raise InputError(
                f"the results database is damaged ({problems[0]}); restore it from a copy or start a new one",
                self.path,
            )

    @_guarded
    def _upgrade(self) -> None:
        """Give a database from before typed failure kinds its ``failure_kind`` column, filled in."""
        columns = {row[1] for row in self.conn.execute("PRAGMA table_info(trials)")}
        if "failure_kind" in columns:
            return
        with self.conn:
            self.conn.execute("ALTER TABLE trials ADD COLUMN failure_kind TEXT")
            cases = " ".join(f"WHEN failure_reason LIKE '{prefix}%' THEN '{kind}'" for prefix, kind in _LEGACY_PREFIXES)
            self.conn.execute(
                f"UPDATE trials SET failure_kind = CASE {cases} ELSE '{FailureKind.UNKNOWN}' END WHERE success = 0"
            )

    def close(self) -> None:
        """Close the connection (everything is already committed)."""
        self.conn.close()

    def __enter__(self) -> ResultsDB:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- writing ------------------------------------------------------------------------------

    @_guarded
    def register(self, keys: list[SpecKey], dataset_hash: str, trials: int, source: str) -> None:
        """Record the configurations and the dataset a run uses (idempotent)."""
        with self.conn:
            self.conn.executemany(
                "INSERT OR IGNORE INTO configs VALUES (?, ?, ?, ?, ?, ?)",
                [
                    (
                        k.config_hash,
                        k.spec.name,
                        k.label,
                        k.family,
                        json.dumps(k.spec.to_json()["options"]),
                        _dump(k.config),
                    )
                    for k in keys
                ],
            )
            self.conn.execute("INSERT OR IGNORE INTO datasets VALUES (?, ?, ?)", (dataset_hash, trials, source))

    @_guarded
    def start_run(self, kind: str, dataset_hash: str, keys: list[SpecKey], command: str) -> int:
        """Record a bench invocation; returns its run id."""
        specs = [
            {
                "planner": k.spec.name,
                "options": k.spec.to_json()["options"],
                "family": k.family,
                "config_hash": k.config_hash,
                "prompt_version": k.prompt_version,
                "network_bound": k.network_bound,
                **({} if k.executor == "grid" else {"executor": k.executor}),  # grid runs read as they always did
            }
            for k in keys
        ]
        with self.conn:
            cur = self.conn.execute(
                "INSERT INTO runs (kind, dataset_hash, specs, command, started_at) VALUES (?, ?, ?, ?, ?)",
                (kind, dataset_hash, _dump(specs), command, time.time()),
            )
        return int(cur.lastrowid or 0)

    @_guarded
    def finish_run(self, run_id: int) -> None:
        """Mark a run as having completed every trial."""
        with self.conn:
            self.conn.execute("UPDATE runs SET finished_at = ? WHERE run_id = ?", (time.time(), run_id))

    @_guarded
    def add(self, key: SpecKey, dataset_hash: str, outcomes: Iterable[TrialOutcome]) -> int:
        """Store finished trials in one transaction; already-stored keys are ignored. Returns rows added."""
        rows = [
            (
                key.spec.name,
                key.config_hash,
                key.prompt_version,
                dataset_hash,
                o.trial_id,
                int(o.success),
                o.path_length,
                o.search_space,
                o.wall_time_s,
                o.failure_reason,
                o.warning,
                json.dumps(o.path),
                _dump(o.details),
                time.time(),
                None if o.failure_kind is None else o.failure_kind.value,
            )
            for o in outcomes
            if o.error is None
        ]
        with self.conn:
            before = self.conn.total_changes
            self.conn.executemany("INSERT OR IGNORE INTO trials VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)", rows)
            return self.conn.total_changes - before

    # --- reading ------------------------------------------------------------------------------

    @_guarded
    def done_trials(self, key: SpecKey, dataset_hash: str) -> set[str]:
        """Trial ids already stored for this configuration on this dataset."""
        cur = self.conn.execute(
            "SELECT trial_id FROM trials WHERE planner=? AND config_hash=? AND prompt_version=? AND dataset_hash=?",
            (key.spec.name, key.config_hash, key.prompt_version, dataset_hash),
        )
        return {row[0] for row in cur}

    @_guarded
    def tally(self, key: SpecKey, dataset_hash: str) -> tuple[int, int]:
        """(stored trials, successes) of one configuration on one dataset."""
        row = self.conn.execute(
            "SELECT COUNT(*), COALESCE(SUM(success), 0) FROM trials "
            "WHERE planner=? AND config_hash=? AND prompt_version=? AND dataset_hash=?",
            (key.spec.name, key.config_hash, key.prompt_version, dataset_hash),
        ).fetchone()
        return int(row[0]), int(row[1])

    @_guarded
    def records(self, key: SpecKey, dataset_hash: str) -> list[TrialRecord]:
        """The stored trials of one configuration as metric records (labelled by the spec), in trial order."""
        cur = self.conn.execute(
            "SELECT trial_id, success, path_length, search_space, wall_time_s, failure_kind FROM trials "
            "WHERE planner=? AND config_hash=? AND prompt_version=? AND dataset_hash=? ORDER BY trial_id",
            (key.spec.name, key.config_hash, key.prompt_version, dataset_hash),
        )
        return [TrialRecord(key.label, tid, bool(ok), pl, ss, wt, _kind(fk)) for tid, ok, pl, ss, wt, fk in cur]

    @_guarded
    def outcomes(self, key: SpecKey, dataset_hash: str) -> list[dict[str, Any]]:
        """Full stored rows (path and details included) of one configuration, for figures."""
        cur = self.conn.execute(
            "SELECT trial_id, success, path_length, search_space, wall_time_s, failure_kind, failure_reason, path, "
            "details FROM trials WHERE planner=? AND config_hash=? AND prompt_version=? AND dataset_hash=? "
            "ORDER BY trial_id",
            (key.spec.name, key.config_hash, key.prompt_version, dataset_hash),
        )
        names = ("trial_id", "success", "path_length", "search_space", "wall_time_s", "failure_kind", "failure_reason")
        return [
            {
                **dict(zip(names, row[:7], strict=True)),
                "failure_kind": _kind(row[5]),
                "path": json.loads(row[7]),
                "details": json.loads(row[8]),
            }
            for row in cur
        ]

    @_guarded
    def dataset_trials(self, dataset_hash: str) -> int:
        """How many trials the dataset has (0 if unknown)."""
        row = self.conn.execute("SELECT trials FROM datasets WHERE dataset_hash=?", (dataset_hash,)).fetchone()
        return int(row[0]) if row else 0

    @_guarded
    def run(self, run_id: int | None = None, kind: str | None = None) -> RunInfo:
        """A recorded run (the latest one, optionally of one kind, when ``run_id`` is None)."""
        query = "SELECT run_id, kind, dataset_hash, specs, command, finished_at FROM runs"
        if run_id is not None:
            row = self.conn.execute(query + " WHERE run_id=?", (run_id,)).fetchone()
        elif kind is not None:
            row = self.conn.execute(query + " WHERE kind=? ORDER BY run_id DESC LIMIT 1", (kind,)).fetchone()
        else:
            row = self.conn.execute(query + " ORDER BY run_id DESC LIMIT 1").fetchone()
        if row is None:
            what = f"run {run_id}" if run_id is not None else (f"{kind} run" if kind else "recorded run")
            raise InputError(f"the database has no {what} (run satplanner bench first)", self.path)
        rid, rkind, dataset, specs, command, finished = row
        keys = [self._key(s) for s in json.loads(specs)]
        return RunInfo(rid, rkind, dataset, keys, command, finished is not None)

    @_guarded
    def _key(self, entry: dict[str, Any]) -> SpecKey:
        """A run's stored spec entry as a :class:`SpecKey` (no planner is instantiated)."""
        spec = PlannerSpec.from_json({"name": entry["planner"], "options": entry["options"]})
        row = self.conn.execute("SELECT config FROM configs WHERE config_hash=?", (entry["config_hash"],)).fetchone()
        config = json.loads(row[0]) if row else {}
        return SpecKey(
            spec, entry["family"], config, entry["config_hash"], entry["prompt_version"], entry["network_bound"],
            entry.get("executor", "grid"),
        )  # fmt: skip


_TRIAL_COLUMNS = frozenset(
    {"planner", "config_hash", "prompt_version", "dataset_hash", "trial_id", "success", "path_length",
     "search_space", "wall_time_s", "failure_reason", "warning", "path", "details", "finished_at"}
)  # fmt: skip
"""The ``trials`` columns every version has had (``failure_kind`` is added by :meth:`ResultsDB._upgrade`)."""

_LEGACY_PREFIXES: tuple[tuple[str, FailureKind], ...] = (
    ("budget", FailureKind.BUDGET),
    ("stuck", FailureKind.STUCK),
    ("collision", FailureKind.COLLISION),
    ("unreachable", FailureKind.UNREACHABLE),
    ("invalid path", FailureKind.INVALID_PATH),
    ("self-check", FailureKind.SELF_CHECK_EXHAUSTED),
    ("llm-refused", FailureKind.LLM_REFUSED),
    ("replay-miss", FailureKind.REPLAY_MISS),
)
"""How the reasons of a database written before failure kinds began, once, for :meth:`ResultsDB._upgrade`."""


def _kind(value: str | None) -> FailureKind | None:
    """A stored ``failure_kind``; a value this version does not know reads as ``unknown``."""
    if value is None:
        return None
    try:
        return FailureKind(value)
    except ValueError:
        return FailureKind.UNKNOWN


def _dump(value: Any) -> str:
    """Canonical JSON text."""
    return json.dumps(value, sort_keys=True, default=str)
