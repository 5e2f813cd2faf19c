"""The trial trace: one JSON object per line (JSONL), written while the trial runs.

Lines, each with a ``kind``:

* ``trial`` — first line: map (name, size, digest, and the hidden map itself as ``.map``
  text, for drawing only — the agent never reads it), start, goal, reasoner (and whether
  it is an LLM), the agent's configuration;
* ``turn`` — one per turn: the position, the window shown (size, mode, cells with states,
  frontier traces), the memory shown (summary turn, recent turns, retrieved entries), every
  attempt (the reasoner's decision, Self-Check's verdicts), the moves executed with their
  outcome, the window change for the next turn, and the timing (``decide_s``: reasoner plus
  Self-Check; ``turn_s``: the whole turn);
* ``summary`` — when a state summary replaces the older turns: the seven fields;
* ``result`` — last line: success, path, failure reason and the statistics.

Reasoner-specific fields (an LLM's prompt, raw answer, reasoning content, latency, tokens)
travel in :attr:`Decision.extra <satplanner.agent.reasoner.Decision.extra>` and appear in
each attempt's ``decision.extra``: the trace needs no change for a new reasoner.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import IO, Any

from satplanner.errors import InputError


class TraceWriter:
    """Appends JSONL records to a file (one trial per file, or several trials one after another)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        try:
            self._file: IO[str] | None = self.path.open("w", encoding="utf-8")
        except OSError as exc:
            raise InputError(f"cannot write the trace: {exc.strerror}", self.path) from None

    def write(self, kind: str, record: dict[str, Any]) -> None:
        """Write one line ``{"kind": kind, **record}``."""
        assert self._file is not None, "trace already closed"
        self._file.write(json.dumps({"kind": kind, **record}, separators=(",", ":")) + "\n")

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


def read_trace(path: str | Path) -> list[dict[str, Any]]:
    """All records of a trace file; a malformed line raises :class:`InputError` naming it."""
    p = Path(path)
    try:
        lines = p.read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        raise InputError(f"cannot read the trace: {exc.strerror}", p) from None
    out = []
    for lineno, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError as exc:
            raise InputError(f"not JSON: {exc.msg}", p, lineno) from None
        if not isinstance(record, dict) or "kind" not in record:
            raise InputError("a trace record needs a 'kind'", p, lineno)
        out.append(record)
    return out
