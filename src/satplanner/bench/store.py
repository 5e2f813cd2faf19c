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
(after the first fourteen, so databases written before it existed are upgraded in place by one
``ALTER TABLE`` plus one ``UPDATE`` that reads the kind their reasons then began with).

Every trial row carries a ``checksum`` (last column) over its fifteen stored values, checked on
every read: ``integrity_check`` verifies the file's structure but not what a row says, so a flipped
bit that turns a success into a failure, or a path length 12 into 13, would otherwise be counted.
A row whose values do not match is left out of every read (tables, exports, figures, resume) and
named on stderr when the database is closed; a bench run over it runs those trials again and stores
them afresh. A database written before checksums is upgraded by its first writer, which computes
the checksums of the rows it holds (from then on they are protected; what was damaged before
cannot be told); a reader, which never writes, reads such a file's rows as they are. The rows of
``configs``, ``datasets`` and ``runs`` carry one too (:data:`_SEALED`): one that does not match
refuses what reads it (that run's table, that dataset's size), with one line naming it.

A full disk (``SQLITE_FULL``) is said as such: SQLite rolls the unfinished transaction back, so the
database keeps every trial stored before, and a rerun resumes once there is space.
"""

from __future__ import annotations

import functools
import hashlib
import json
import shutil
import sqlite3
import stat
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple, ParamSpec, TypeVar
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
    checksum TEXT,
    PRIMARY KEY (planner, config_hash, prompt_version, dataset_hash, trial_id)
);
CREATE TABLE IF NOT EXISTS configs (
    config_hash TEXT PRIMARY KEY,
    planner TEXT NOT NULL,
    label TEXT NOT NULL,
    family TEXT NOT NULL,
    options TEXT NOT NULL,
    config TEXT NOT NULL,
    checksum TEXT
);
CREATE TABLE IF NOT EXISTS datasets (
    dataset_hash TEXT PRIMARY KEY,
    trials INTEGER NOT NULL,
    source TEXT NOT NULL,
    checksum TEXT
);
CREATE TABLE IF NOT EXISTS runs (
    run_id INTEGER PRIMARY KEY AUTOINCREMENT,
    kind TEXT NOT NULL,
    dataset_hash TEXT NOT NULL,
    specs TEXT NOT NULL,
    command TEXT NOT NULL,
    started_at REAL NOT NULL,
    finished_at REAL,
    checksum TEXT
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

    @property
    def pairs(self) -> list[tuple[SpecKey, str]]:
        """The run's (spec key, dataset) pairs: what it stored trials under."""
        return [(key, self.dataset_hash) for key in self.keys]


_P = ParamSpec("_P")
_R = TypeVar("_R")


def _first_problem(rows: list[str]) -> str:
    """The first problem ``PRAGMA integrity_check`` reported, on one line: SQLite heads a damaged tree's list with
    ``*** in database main ***`` and puts each problem on a line of its own, sometimes in a single row."""
    lines = [line.strip() for row in rows for line in row.splitlines()]
    problems = [line for line in lines if line and not line.startswith("***")] or ["no detail given"]
    return problems[0] + (", and more" if len(problems) > 1 else "")


def _database_error(exc: Exception, path: Path) -> InputError:
    """One clear line for an SQLite failure (damage, read-only, not a database, a full disk).

    A damaged schema can make SQLite's own message undecodable: it is then shown with the bad bytes replaced.
    """
    text = exc.object.decode("utf-8", "replace") if isinstance(exc, UnicodeDecodeError) else str(exc)
    code = getattr(exc, "sqlite_errorcode", 0)
    if code == sqlite3.SQLITE_FULL or (code & 0xFF == sqlite3.SQLITE_IOERR and _nearly_full(path)):
        return InputError(
            "the disk is full: the results database is kept as it was, with every trial stored before; "
            "free some space and rerun the same command to resume",
            path,
        )
    if code & 0xFF == sqlite3.SQLITE_IOERR:
        return InputError(
            f"the disk failed reading or writing the results database ({getattr(exc, 'sqlite_errorname', text)}); "
            "check the disk: the database itself may be whole",
            path,
        )
    if "not a database" in text:
        return InputError("not a satplanner results database (not an SQLite file)", path)
    if "readonly" in text or "read-only" in text:
        return InputError("the results database is read-only (file or folder not writable): cannot store trials", path)
    if "unable to open" in text:
        return InputError("cannot open the results database (is its folder readable and writable?)", path)
    return InputError(f"the results database is damaged ({text}); restore it from a copy or start a new one", path)


FULL_BELOW = 1024 * 1024
"""Free bytes under which a disk I/O error is taken for a full disk: SQLite's first write on a full disk (its
shared-memory file) fails as an I/O error, not as SQLITE_FULL."""


def _nearly_full(path: Path) -> bool:
    """True when the database's folder has under :data:`FULL_BELOW` bytes free."""
    try:
        return shutil.disk_usage(path.parent).free < FULL_BELOW
    except OSError:
        return False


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
        self.damaged: dict[tuple[str, ...], str] = {}
        """Rows read whose checksum does not match, by primary key: their spec label and trial id."""
        self.stored_again = 0
        """How many of :attr:`damaged` were replaced by a fresh result (:meth:`add`)."""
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
        except (sqlite3.DatabaseError, UnicodeDecodeError) as exc:
            raise _database_error(exc, self.path) from None
        try:
            self._check()
            if create:
                self.conn.execute("PRAGMA journal_mode=WAL")
                self.conn.execute("PRAGMA synchronous=NORMAL")
                self.conn.executescript(SCHEMA)
                self._upgrade()
        except (sqlite3.DatabaseError, UnicodeDecodeError) as exc:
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
        self._sealed = {t for t in (*_SEALED, "trials") if t not in tables or "checksum" in self._columns(t)}
        problems = [row[0] for row in self.conn.execute("PRAGMA integrity_check(3)")]
        if problems != ["ok"]:
            raise InputError(
                f"the results database is damaged ({_first_problem(problems)}); restore it from a copy or start a "
                "new one",
                self.path,
            )

    def _columns(self, table: str) -> set[str]:
        """The columns ``table`` has."""
        return {row[1] for row in self.conn.execute(f"PRAGMA table_info({table})")}

    @_guarded
    def _upgrade(self) -> None:
        """Give a database from before typed failure kinds or checksums those columns, filled in (in that order)."""
        columns = {row[1] for row in self.conn.execute("PRAGMA table_info(trials)")}
        if "failure_kind" not in columns:
            with self.conn:
                self.conn.execute("ALTER TABLE trials ADD COLUMN failure_kind TEXT")
                cases = " ".join(
                    f"WHEN failure_reason LIKE '{prefix}%' THEN '{kind}'" for prefix, kind in _LEGACY_PREFIXES
                )
                self.conn.execute(
                    f"UPDATE trials SET failure_kind = CASE {cases} ELSE '{FailureKind.UNKNOWN}' END WHERE success = 0"
                )
        for table, names in {**_SEALED, "trials": _COLUMNS}.items():
            if table not in self._sealed:
                with self.conn:
                    self.conn.execute(f"ALTER TABLE {table} ADD COLUMN checksum TEXT")
                    rows = self.conn.execute(f"SELECT rowid, {names} FROM {table}").fetchall()
                    self.conn.executemany(
                        f"UPDATE {table} SET checksum = ? WHERE rowid = ?", [(checksum(r[1:]), r[0]) for r in rows]
                    )
                self._sealed.add(table)

    def _seal(self, table: str, rowid: int) -> None:
        """(Re)compute the checksum of one row of a :data:`_SEALED` table (inside the caller's transaction)."""
        values = self.conn.execute(f"SELECT {_SEALED[table]} FROM {table} WHERE rowid = ?", (rowid,)).fetchone()
        self.conn.execute(f"UPDATE {table} SET checksum = ? WHERE rowid = ?", (checksum(values), rowid))

    def _sealed_row(self, table: str, where: str, args: tuple[Any, ...], what: str) -> tuple[Any, ...] | None:
        """The :data:`_SEALED` columns of the row ``where`` picks, None if there is none; InputError naming
        ``what`` when its checksum does not match (a damaged run record or size would give a wrong table)."""
        stored = "checksum" if table in self._sealed else "NULL"
        row = self.conn.execute(f"SELECT {_SEALED[table]}, {stored} FROM {table} WHERE {where}", args).fetchone()
        if row is None:
            return None
        *values, sealed = row
        if table in self._sealed and sealed != checksum(values):
            raise InputError(
                f"the results database is damaged: {what} fails its checksum; restore it from a copy or start a "
                "new one",
                self.path,
            )
        return tuple(values)

    def close(self) -> None:
        """Close the connection (everything is already committed); name on stderr any row that failed its checksum."""
        self.conn.close()
        note = self.damage_note()
        if note:
            sys.stderr.write(f"warning: {note}\n")

    def damage_note(self) -> str | None:
        """One line on the rows read so far that failed their checksum (left out of every count), else None."""
        parts = []
        if self.damaged:
            names = list(self.damaged.values())
            listed = ", ".join(names[:10]) + (f" and {len(names) - 10} more" if len(names) > 10 else "")
            parts.append(
                "stored trials that fail their checksum (their values were altered on disk) are left out of every "
                f"count and export; rerun the bench to run them again ({len(names)}): {listed}"
            )
        if self.stored_again:
            parts.append(f"stored trials that failed their checksum, run and stored again: {self.stored_again}")
        return "; ".join(parts) or None

    def __enter__(self) -> ResultsDB:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- writing ------------------------------------------------------------------------------

    @_guarded
    def register(self, keys: list[SpecKey], dataset_hash: str, trials: int, source: str) -> None:
        """Record the configurations and the dataset a run uses (idempotent)."""
        configs = [
            (k.config_hash, k.spec.name, k.label, k.family, json.dumps(k.spec.to_json()["options"]), _dump(k.config))
            for k in keys
        ]
        dataset = (dataset_hash, int(trials), source)
        with self.conn:
            self.conn.executemany(
                "INSERT OR IGNORE INTO configs VALUES (?, ?, ?, ?, ?, ?, ?)", [(*c, checksum(c)) for c in configs]
            )
            self.conn.execute("INSERT OR IGNORE INTO datasets VALUES (?, ?, ?, ?)", (*dataset, checksum(dataset)))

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
            run_id = int(cur.lastrowid or 0)
            self._seal("runs", run_id)
        return run_id

    @_guarded
    def finish_run(self, run_id: int) -> None:
        """Mark a run as having completed every trial."""
        with self.conn:
            self.conn.execute("UPDATE runs SET finished_at = ? WHERE run_id = ?", (time.time(), run_id))
            self._seal("runs", run_id)

    @_guarded
    def add(self, key: SpecKey, dataset_hash: str, outcomes: Iterable[TrialOutcome]) -> int:
        """Store finished trials in one transaction; already-stored keys are ignored. Returns rows added.

        A stored row that failed its checksum when read (:attr:`damaged`) is replaced by the new outcome.
        """
        rows = [_stored_row(key, dataset_hash, o) for o in outcomes if o.error is None]
        stale = [row[:5] for row in rows if row[:5] in self.damaged]
        with self.conn:
            self.conn.executemany(
                "DELETE FROM trials WHERE planner=? AND config_hash=? AND prompt_version=? AND dataset_hash=? "
                "AND trial_id=?",
                stale,
            )
            before = self.conn.total_changes
            self.conn.executemany(
                "INSERT OR IGNORE INTO trials VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
                [(*row, checksum(row)) for row in rows],
            )
            added = self.conn.total_changes - before
        for pk in stale:
            del self.damaged[pk]
        self.stored_again += len(stale)
        return added

    # --- reading ------------------------------------------------------------------------------

    @_guarded
    def _rows(self, key: SpecKey, dataset_hash: str) -> list[StoredRow]:
        """The stored rows of one configuration on one dataset in trial order, less those failing their checksum.

        Every reader below reads through here, so a damaged row is counted nowhere; it is kept in :attr:`damaged`.
        Text that is not UTF-8 (a bit flip can make it so) is read again leniently, so it fails that row's checksum
        alone rather than the whole read.
        """
        query = (
            f"SELECT {_COLUMNS}, {'checksum' if 'trials' in self._sealed else 'NULL'} FROM trials "
            "WHERE planner=? AND config_hash=? AND prompt_version=? AND dataset_hash=? ORDER BY trial_id"
        )
        args = (key.spec.name, key.config_hash, key.prompt_version, dataset_hash)
        try:
            found = self.conn.execute(query, args).fetchall()
        except sqlite3.OperationalError as exc:
            if "decode" not in str(exc):
                raise
            self.conn.text_factory = _lenient_text
            try:
                found = self.conn.execute(query, args).fetchall()
            finally:
                self.conn.text_factory = str
        rows = []
        for *values, stored in found:
            if "trials" in self._sealed and stored != checksum(values):
                self.damaged[tuple(values[:5])] = f"{key.label} {values[4]}"
            else:
                rows.append(StoredRow._make(values))
        return rows

    def done_trials(self, key: SpecKey, dataset_hash: str) -> set[str]:
        """Trial ids already stored for this configuration on this dataset."""
        return {row.trial_id for row in self._rows(key, dataset_hash)}

    def tally(self, key: SpecKey, dataset_hash: str) -> tuple[int, int]:
        """(stored trials, successes) of one configuration on one dataset."""
        rows = self._rows(key, dataset_hash)
        return len(rows), sum(row.success for row in rows)

    def records(self, key: SpecKey, dataset_hash: str) -> list[TrialRecord]:
        """The stored trials of one configuration as metric records (labelled by the spec), in trial order."""
        return [
            TrialRecord(key.label, r.trial_id, bool(r.success), r.path_length, r.search_space, r.wall_time_s,
                        _kind(r.failure_kind))
            for r in self._rows(key, dataset_hash)
        ]  # fmt: skip

    @_guarded
    def outcomes(self, key: SpecKey, dataset_hash: str) -> list[dict[str, Any]]:
        """Full stored rows (path and details included) of one configuration, for figures."""
        return [
            {
                "trial_id": r.trial_id,
                "success": r.success,
                "path_length": r.path_length,
                "search_space": r.search_space,
                "wall_time_s": r.wall_time_s,
                "failure_kind": _kind(r.failure_kind),
                "failure_reason": r.failure_reason,
                "path": json.loads(r.path),
                "details": json.loads(r.details),
            }
            for r in self._rows(key, dataset_hash)
        ]

    @_guarded
    def dataset_trials(self, dataset_hash: str) -> int:
        """How many trials the dataset has (0 if unknown)."""
        row = self._sealed_row("datasets", "dataset_hash=?", (dataset_hash,), f"dataset {dataset_hash[:12]}'s size")
        return int(row[1]) if row else 0

    @_guarded
    def run(self, run_id: int | None = None, kind: str | None = None) -> RunInfo:
        """A recorded run (the latest one, optionally of one kind, when ``run_id`` is None)."""
        if run_id is None:
            query = "SELECT run_id FROM runs" + (" WHERE kind=?" if kind is not None else "")
            found = self.conn.execute(query + " ORDER BY run_id DESC LIMIT 1", () if kind is None else (kind,))
            run_id = next((row[0] for row in found), None)
        row = None if run_id is None else self._sealed_row("runs", "run_id=?", (run_id,), f"run {run_id}'s record")
        if row is None:
            what = f"run {run_id}" if run_id is not None else (f"{kind} run" if kind else "recorded run")
            raise InputError(f"the database has no {what} (run satplanner bench first)", self.path)
        rkind, dataset, specs, command, _, finished = row
        keys = [self._key(s) for s in json.loads(specs)]
        return RunInfo(run_id, rkind, dataset, keys, command, finished is not None)

    @_guarded
    def runs(self) -> list[RunInfo]:
        """Every recorded run, oldest first."""
        ids = [row[0] for row in self.conn.execute("SELECT run_id FROM runs ORDER BY run_id")]
        return [self.run(run_id) for run_id in ids]

    @_guarded
    def stored_pairs(self) -> list[tuple[SpecKey, str]]:
        """Every (spec key, dataset) the database holds trials of, in the order they were first stored.

        A key is read as the first run that recorded its configuration wrote it, else from ``configs`` (an
        experiment that stores trials without a run), else as the bare planner name.
        """
        recorded: dict[tuple[str, str], SpecKey] = {}
        for run in self.runs():
            for key in run.keys:
                recorded.setdefault((key.config_hash, key.prompt_version), key)
        found = self.conn.execute(
            "SELECT planner, config_hash, prompt_version, dataset_hash FROM trials "
            "GROUP BY planner, config_hash, prompt_version, dataset_hash ORDER BY MIN(rowid)"
        ).fetchall()
        return [
            (recorded.get((config_hash, prompt)) or self._key(self._entry(planner, config_hash, prompt)), dataset)
            for planner, config_hash, prompt, dataset in found
        ]

    def _entry(self, planner: str, config_hash: str, prompt_version: str) -> dict[str, Any]:
        """A run's spec entry for a configuration no run recorded, from its ``configs`` row when there is one."""
        row = self._sealed_row("configs", "config_hash=?", (config_hash,), f"configuration {config_hash}")
        _, _, _, family, options, config = row or ("", "", "", "", "[]", "{}")
        return {
            "planner": planner, "options": json.loads(options), "family": family, "config_hash": config_hash,
            "prompt_version": prompt_version, "network_bound": False,
            "executor": json.loads(config).get("executor", "grid"),
        }  # fmt: skip

    @_guarded
    def _key(self, entry: dict[str, Any]) -> SpecKey:
        """A run's stored spec entry as a :class:`SpecKey` (no planner is instantiated)."""
        spec = PlannerSpec.from_json({"name": entry["planner"], "options": entry["options"]})
        config_hash = entry["config_hash"]
        row = self._sealed_row("configs", "config_hash=?", (config_hash,), f"configuration {config_hash}")
        config = json.loads(row[5]) if row else {}
        return SpecKey(
            spec, entry["family"], config, entry["config_hash"], entry["prompt_version"], entry["network_bound"],
            entry.get("executor", "grid"),
        )  # fmt: skip


class StoredRow(NamedTuple):
    """One ``trials`` row's stored values, in column order (the checksum aside)."""

    planner: str
    config_hash: str
    prompt_version: str
    dataset_hash: str
    trial_id: str
    success: int
    path_length: int | None
    search_space: int | None
    wall_time_s: float
    failure_reason: str | None
    warning: str | None
    path: str
    details: str
    finished_at: float
    failure_kind: str | None


_COLUMNS = ", ".join(StoredRow._fields)
"""The checksummed columns, for a SELECT."""

_SEALED = {
    "configs": "config_hash, planner, label, family, options, config",
    "datasets": "dataset_hash, trials, source",
    "runs": "kind, dataset_hash, specs, command, started_at, finished_at",
}
"""The other tables whose rows carry a checksum, and the columns it covers (a run's id is its row's key)."""


def _stored_row(key: SpecKey, dataset_hash: str, o: TrialOutcome) -> StoredRow:
    """What :meth:`ResultsDB.add` stores for ``o``, typed as SQLite gives it back (so its checksum reads the same)."""
    return StoredRow(
        key.spec.name, key.config_hash, key.prompt_version, dataset_hash, o.trial_id, int(o.success),
        _int(o.path_length), _int(o.search_space), float(o.wall_time_s), o.failure_reason, o.warning,
        json.dumps(o.path), _dump(o.details), time.time(), None if o.failure_kind is None else o.failure_kind.value,
    )  # fmt: skip


def checksum(values: Sequence[Any]) -> str:
    """A trials row's checksum: BLAKE2b-128 of its fifteen stored values' Python ``repr`` (a changed bit changes it).

    ``repr`` tells the types apart (``1``, ``1.0``, ``'1'``) and gives floats exactly.
    """
    return hashlib.blake2b(repr(list(values)).encode(), digest_size=16).hexdigest()


def _lenient_text(data: bytes) -> str:
    """Stored text as a string even when it is not UTF-8 (undecodable bytes kept as surrogates, never equal)."""
    return data.decode("utf-8", "surrogateescape")


def _int(value: int | None) -> int | None:
    """An INTEGER column's value as SQLite returns it."""
    return None if value is None else int(value)


_TRIAL_COLUMNS = frozenset(
    {"planner", "config_hash", "prompt_version", "dataset_hash", "trial_id", "success", "path_length",
     "search_space", "wall_time_s", "failure_reason", "warning", "path", "details", "finished_at"}
)  # fmt: skip
"""The ``trials`` columns every version has had (``failure_kind`` and ``checksum`` are added by
:meth:`ResultsDB._upgrade`)."""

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
