"""The response cache: record a run once against a paid API, rerun it bit-for-bit for free.

An SQLite file (WAL mode, so parallel benchmark workers can share it) maps the hash of a
request — model, messages and sampling parameters, never the API key — to the answer the
model gave. With ``--llm-cache PATH`` the ``llm`` and ``hybrid`` reasoners read and fill it;
``--reasoner replay`` answers only from it, and a request it does not hold is an error
(:class:`ReplayMissError`) that names the missing turn.
"""

from __future__ import annotations

import hashlib
import json
import sqlite3
import threading
import time
from pathlib import Path
from typing import Any

from satplanner.errors import InputError, SatplannerError
from satplanner.llm.secrets import redact_data

_SCHEMA = """
CREATE TABLE IF NOT EXISTS responses (
    key TEXT PRIMARY KEY,
    model TEXT NOT NULL,
    params TEXT NOT NULL,
    request TEXT NOT NULL,
    reply TEXT NOT NULL,
    created REAL NOT NULL
)
"""


class ReplayMissError(SatplannerError):
    """Replay asked for an answer the cache does not hold."""


def canonical_json(value: Any) -> str:
    """Deterministic JSON text (sorted keys, no spaces): the same request always hashes the same."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=False)


def request_key(model: str, messages: list[dict[str, str]], params: dict[str, Any]) -> str:
    """SHA-256 key of a request: model, messages and parameters (the API key is not part of a request)."""
    body = canonical_json({"model": model, "messages": messages, "params": params})
    return hashlib.sha256(body.encode("utf-8")).hexdigest()


class ResponseCache:
    """An SQLite response cache at ``path`` (created on first use)."""

    def __init__(self, path: str | Path, *, read_only: bool = False) -> None:
        self.path = Path(path)
        self.read_only = read_only
        if read_only and not self.path.is_file():
            raise InputError(f"LLM cache {self.path} does not exist (replay needs a recorded cache)")
        if not read_only:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        self._db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None, check_same_thread=False)
        self._lock = threading.Lock()  # one connection, shared by the benchmark's LLM threads
        if not read_only:
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute(_SCHEMA)
        elif self._db.execute("SELECT 1 FROM sqlite_master WHERE name = 'responses'").fetchone() is None:
            self._db.close()
            raise InputError(f"{self.path} is not a satplanner LLM cache (no 'responses' table)")

    def get(self, key: str) -> dict[str, Any] | None:
        """The stored reply for ``key``, or None."""
        with self._lock:
            row = self._db.execute("SELECT reply FROM responses WHERE key = ?", (key,)).fetchone()
        return None if row is None else dict(json.loads(row[0]))

    def put(
        self, key: str, model: str, messages: list[dict[str, str]], params: dict[str, Any], reply: dict[str, Any]
    ) -> None:
        """Store ``reply`` under ``key`` (the first answer recorded for a request wins)."""
        if self.read_only:
            return
        row = (
            key,
            model,
            canonical_json(params),
            canonical_json(redact_data({"model": model, "messages": messages, "params": params})),
            canonical_json(redact_data(reply)),
            time.time(),
        )
        with self._lock:
            self._db.execute("INSERT OR IGNORE INTO responses VALUES (?, ?, ?, ?, ?, ?)", row)

    def recorded_models(self) -> list[str]:
        """The distinct model names the cache holds answers for."""
        return [r[0] for r in self._db.execute("SELECT DISTINCT model FROM responses ORDER BY model")]

    def __len__(self) -> int:
        return int(self._db.execute("SELECT COUNT(*) FROM responses").fetchone()[0])

    def close(self) -> None:
        """Close the database connection."""
        self._db.close()
