"""The trial trace: one JSON object per line (JSONL), written while the trial runs.

Lines, each with a ``kind`` (:class:`TraceView` reads them back):

* ``trial`` — first line: map (size; when the writer was given the world: its name, digest and
  the hidden map itself as ``.map`` text, for drawing only — the agent never reads it), start,
  goal, reasoner (and whether it is an LLM), the agent's configuration;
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
from satplanner.sim.sensors import BLOCKED
from satplanner.world.hexgrid import Offset
from satplanner.world.hexmap import HexMap
from satplanner.world.mapio import format_map, parse_map


class TraceWriter:
    """Appends JSONL records to a file (one trial per file, or several trials one after another).

    ``world`` is the hidden map, when the caller holds it (the grid simulator), written for drawing.
    """

    def __init__(self, path: str | Path, world: HexMap | None = None) -> None:
        self.path = Path(path)
        self.world = world
        try:
            self._file: IO[str] | None = self.path.open("w", encoding="utf-8")
        except OSError as exc:
            raise InputError(f"cannot write the trace: {exc.strerror}", self.path) from None

    def write(self, kind: str, record: dict[str, Any]) -> None:
        """Write one line ``{"kind": kind, **record}``."""
        assert self._file is not None, "trace already closed"
        self._file.write(json.dumps({"kind": kind, **record}, separators=(",", ":")) + "\n")

    def world_record(self, map_size: tuple[int, int]) -> dict[str, Any]:
        """The ``trial`` record's map fields: the size, and the map itself when the writer holds it."""
        if self.world is None:
            return {"map": {"width": map_size[0], "height": map_size[1]}}
        w = self.world
        return {
            "map": {"name": w.name, "width": w.width, "height": w.height, "digest": w.digest},
            "map_text": format_map(w),
        }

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


class TraceView:
    """A trace file read back: the hidden map, the trial header, the turns and the result."""

    def __init__(self, path: str | Path) -> None:
        records = read_trace(path)
        if not records or records[0]["kind"] != "trial":
            raise InputError("not a satplanner trace: the first record must be the trial header", path)
        self.header = records[0]
        self.turns = [r for r in records if r["kind"] == "turn"]
        results = [r for r in records if r["kind"] == "result"]
        self.result: dict[str, Any] | None = results[-1] if results else None
        if not self.turns:
            raise InputError("the trace has no turns", path)
        if "map_text" not in self.header:
            raise InputError("the trace holds no map to draw on (the world was on the robot)", path)
        self.hexmap: HexMap = parse_map(self.header["map_text"], path)
        self.start: Offset = tuple(self.header["start"])  # type: ignore[assignment]
        self.goal: Offset = tuple(self.header["goal"])  # type: ignore[assignment]

    def key_turns(self, panels: int) -> list[int]:
        """``panels`` turn indices: first and last, each frontier exploration's start and side choice, then evenly."""
        n = len(self.turns)
        if n <= panels:
            return list(range(n))
        modes = [rec["window"]["mode"] for rec in self.turns]
        episodes = [i for i in range(1, n) if modes[i] != modes[i - 1]]
        marks = [i if modes[i] == "frontier" else i - 1 for i in episodes]
        picks = {0, n - 1}
        for i in marks:
            if len(picks) < panels:
                picks.add(i)
        for k in range(panels):
            if len(picks) >= panels:
                break
            picks.add(round(k * (n - 1) / (panels - 1)))
        return sorted(picks)

    def state_at(self, turn: int) -> tuple[set[Offset], set[Offset], list[Offset]]:
        """Cells shown and obstacles shown up to and including ``turn``, and the path executed before it."""
        shown: set[Offset] = set()
        blocked: set[Offset] = set()
        for rec in self.turns[: turn + 1]:
            for x, y, s in rec["window"]["cells"]:
                shown.add((x, y))
                if s == BLOCKED:
                    blocked.add((x, y))
        path = [self.start] + [tuple(m["position"]) for rec in self.turns[:turn] for m in rec["moves"] if _arrived(m)]
        return shown, blocked, path  # type: ignore[return-value]


def _arrived(move: dict[str, Any]) -> bool:
    """True when the robot moved on this move (to its target or, slipping, to another cell)."""
    return bool(move["ok"]) or move.get("status") == "off-target"
