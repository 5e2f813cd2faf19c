"""The Adaptive Observation Window (paper, Section IV-C).

The window is the part of the sensors' belief that is put in front of the reasoner in a
turn: its content is *exactly* what the reasoner is shown, nothing else. Its size and
every change of size (with the reason) are recorded, and the union of all windows of a
trial is SATPlanner's search space.

Two modes (odd-r offset cells throughout):

* ``disc`` of size ``k``: every on-map cell within hex distance ``k`` of the robot, the
  robot's own cell included. Size 1 = the robot's cell and its six neighbours (7 cells):
  the "fast thinking" window for open space with discrete obstacles.
* ``frontier`` of size ``k``: the "slow thinking" window for a continuous obstacle that
  blocks the way. It holds the six neighbours plus the obstacle's *frontier*, traced from
  the contact cell (a blocked neighbour of the robot) along the obstacle in the positive
  direction (direction index increasing, counter-clockwise on screen) and in the negative
  direction, through cells the sensors know, out to hex distance ``k`` from the robot.
  Each trace stops when it finds the obstacle's end (its *boundary*: the contour turns round
  the obstacle, so free space continues round it), at the window's edge (growing ``k`` in a
  later turn explores further), or at a bound (a cell the sensors have not seen, or a
  closed contour).

Any window may also carry a *plan look-ahead*: the next cells of the reasoner's planned path,
shown up to the first one that is blocked or unseen. It lets a reasoner check its plan against
what the sensors know before it commits to it, for a few cells per turn instead of a disc.
While the robot stands in one cell, the blocked cells its looks ended at stay in its windows: a
look that voided one plan is still shown when the reasoner looks along the next (without this, a
reasoner with no Memory would forget the find, plan the voided way again, and look back and forth
between two plans forever; with Memory it knows those cells anyway).

Which size and mode to use next is the reasoner's decision (:class:`WindowRequest`); this
module only builds what is shown and keeps the books.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from itertools import compress
from typing import Any

from satplanner.records import fast_init
from satplanner.sim.sensors import BLOCKED, FREE, UNKNOWN, BeliefMap
from satplanner.world.hexgrid import OFFSET_STEPS, Offset, direction_between, disc, distance, neighbor

DISC = "disc"
FRONTIER = "frontier"
MODES = (DISC, FRONTIER)

POSITIVE = "positive"
NEGATIVE = "negative"
BOTH = "both"

DEFAULT_LOOKAHEAD = 6
"""Default look budget: cells of its plan a reasoner may have shown each turn (as far as the default LiDAR reaches)."""

EXPLORING = "exploring"
"""A trace reached the window's edge: a larger window would follow the obstacle further."""
BOUNDARY = "boundary"
"""A trace found the obstacle's end: the contour turned round it (free space continues round the obstacle)."""

END_TURN = 3
"""Turn of a trace's heading toward the obstacle, in hex directions (60° each), that marks the obstacle's end.

Following a wall, the heading zig-zags but keeps its course; at the wall's tip the contour wraps round
the obstacle and the heading turns by 180° (3 directions) toward it. Concave corners turn it away."""
BOUND = "bound"
"""A trace cannot go on: the next cell is unknown to the sensors, or the contour closed on itself."""


@fast_init
@dataclass(frozen=True)
class WindowRequest:
    """The window a reasoner asks for in its next turn."""

    size: int
    mode: str = DISC
    contact: Offset | None = None
    """Frontier mode: the blocked cell (a neighbour of the robot) whose obstacle is explored."""
    side: str = BOTH
    """Frontier mode: trace ``both`` directions, or only ``positive`` / ``negative``."""
    reason: str = ""
    plan: tuple[Offset, ...] = ()
    """Plan look-ahead (any mode): the next cells of the reasoner's planned path, from the robot's neighbour on.
    The window also shows them, in order, up to and including the first one blocked or not seen by the sensors."""


@dataclass(frozen=True)
class FrontierTrace:
    """One direction of a frontier exploration along a continuous obstacle."""

    direction: str
    """:data:`POSITIVE` or :data:`NEGATIVE`."""
    cells: tuple[Offset, ...]
    """Free cells along the obstacle, from the robot outward, in order."""
    status: str
    """:data:`EXPLORING`, :data:`BOUNDARY` or :data:`BOUND`."""
    boundary: Offset | None = None
    """The leave point (last cell of the trace) when ``status`` is :data:`BOUNDARY`."""
    note: str = ""
    """Why the trace stopped, in words."""

    def to_dict(self) -> dict[str, Any]:
        return {
            "direction": self.direction,
            "cells": [list(c) for c in self.cells],
            "status": self.status,
            "boundary": None if self.boundary is None else list(self.boundary),
            "note": self.note,
        }


@dataclass(frozen=True)
class Frontier:
    """The frontier exploration shown in a ``frontier`` window."""

    contact: Offset
    """The blocked cell next to the robot where the exploration starts."""
    obstacle: tuple[Offset, ...]
    """Blocked cells of the obstacle seen along the traces."""
    traces: tuple[FrontierTrace, ...]
    """The traces, positive first when both were asked for."""

    @property
    def done(self) -> bool:
        """True when no trace can be extended by a larger window."""
        return all(t.status != EXPLORING for t in self.traces)

    def trace(self, direction: str) -> FrontierTrace | None:
        """The trace in ``direction``, if it was explored."""
        return next((t for t in self.traces if t.direction == direction), None)

    def to_dict(self) -> dict[str, Any]:
        return {
            "contact": list(self.contact),
            "obstacle": [list(c) for c in self.obstacle],
            "traces": [t.to_dict() for t in self.traces],
        }


@fast_init
@dataclass(frozen=True)
class ObservationWindow:
    """What the reasoner is shown in one turn: cells and their sensed states.

    ``states[i]`` is the :mod:`satplanner.sim.sensors` code (UNKNOWN/FREE/BLOCKED) of ``cells[i]``;
    cells are on the map, robot first, then in order of distance (disc) or of the traces.
    """

    center: Offset
    """The robot's cell."""
    size: int
    mode: str
    cells: tuple[Offset, ...]
    states: tuple[int, ...]
    frontier: Frontier | None = None
    plan: tuple[Offset, ...] = ()
    """The planned cells the reasoner asked to look along (see :attr:`WindowRequest.plan`)."""
    lookahead: tuple[Offset, ...] = ()
    """The planned cells shown: a prefix of :attr:`plan`, ending at its first blocked or unseen cell if any."""

    def __post_init__(self) -> None:
        if len(self.cells) != len(self.states):
            raise ValueError("an observation window needs one state per cell")

    def state(self, cell: Offset) -> int | None:
        """Shown state of ``cell``, or None when the cell is not in the window."""
        return self._index().get(cell)

    def cells_in(self, state: int) -> tuple[Offset, ...]:
        """The window's cells shown with ``state``, in window order (each state's cells listed once, on first ask).

        (Listing them on every ask instead costs 5% more instructions per move of the default ``satplanner``:
        0.614 M against 0.583 M, callgrind over the trials of ``benchmarks/agent_cost_breakdown.py --trials 200``.)
        """
        by_state: dict[int, tuple[Offset, ...]] | None = self.__dict__.get("_by_state_cache")
        if by_state is None:
            by_state = self.__dict__["_by_state_cache"] = {}
        cells = by_state.get(state)
        if cells is None:
            cells = by_state[state] = tuple(compress(self.cells, [s == state for s in self.states]))
        return cells

    def _index(self) -> dict[Offset, int]:
        """State by cell, built on the first lookup and kept in the instance's ``__dict__``.

        (A window is built every turn and not always looked up; ``functools.cached_property`` would do the
        same, but takes a lock on every read in Python 3.11. Building it on every lookup instead costs 9% more
        instructions per move of the default ``satplanner``: 0.637 M against 0.583 M, measured as for
        :meth:`~satplanner.agent.window.ObservationWindow.cells_in`.)
        """
        index: dict[Offset, int] | None = self.__dict__.get("_index_cache")
        if index is None:
            index = self.__dict__["_index_cache"] = dict(zip(self.cells, self.states, strict=True))
        return index

    def __len__(self) -> int:
        return len(self.cells)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (for the trace)."""
        return {
            "center": list(self.center),
            "size": self.size,
            "mode": self.mode,
            "cells": [[x, y, s] for (x, y), s in zip(self.cells, self.states, strict=True)],
            "frontier": None if self.frontier is None else self.frontier.to_dict(),
            "lookahead": [list(c) for c in self.lookahead],
        }


@dataclass(frozen=True)
class WindowChange:
    """One change of the window's size or mode, with the reason the reasoner gave."""

    turn: int
    old_size: int
    new_size: int
    old_mode: str
    new_mode: str
    reason: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "turn": self.turn,
            "from": [self.old_mode, self.old_size],
            "to": [self.new_mode, self.new_size],
            "reason": self.reason,
        }


class AdaptiveObservationWindow:
    """Builds each turn's window from the sensors' belief and records sizes and changes.

    ``max_size`` bounds every request (default: the LiDAR range, beyond which the sensors
    know nothing new). :attr:`shown` is the union of every window's cells: the search space.
    """

    def __init__(self, max_size: int, look_past_unseen: bool = False) -> None:
        if max_size < 1:
            raise ValueError("the largest window size must be at least 1")
        self.max_size = max_size
        self.look_past_unseen = look_past_unseen
        self.request = WindowRequest(1, DISC, reason="start: open-space window")
        self.changes: list[WindowChange] = []
        self.sizes: list[int] = []
        self.modes: list[str] = []
        self.shown: set[Offset] = set()
        self._standing: Offset | None = None
        self._finds: dict[Offset, int] = {}
        """The blocked cells looks ended at since the robot came to :attr:`_standing` (module docstring)."""

    def build(self, belief: BeliefMap, center: Offset) -> ObservationWindow:
        """The window of the current request around ``center`` (the robot's cell); counts its cells as shown."""
        req = self.request
        if req.mode == FRONTIER and req.contact is not None:
            window = frontier_window(belief, center, req.size, req.contact, req.side)
        else:
            window = disc_window(belief, center, req.size)
        if center != self._standing:
            self._standing, self._finds = center, {}
        if req.plan or self._finds:
            window = with_lookahead(window, belief, req.plan, self.look_past_unseen, self._finds)
            if window.lookahead and window.state(window.lookahead[-1]) == BLOCKED:
                self._finds[window.lookahead[-1]] = BLOCKED
        self.sizes.append(window.size)
        self.modes.append(window.mode)
        self.shown.update(window.cells)
        return window

    def apply(self, turn: int, request: WindowRequest) -> WindowRequest:
        """Install the reasoner's request for the next turn (clamped to ``1..max_size``); records a change."""
        size = min(max(request.size, 1), self.max_size)
        mode = request.mode if request.mode in MODES else DISC
        if mode == FRONTIER and request.contact is None:
            mode = DISC
        if (size, mode) == (request.size, request.mode):
            new = request  # within bounds as asked (a request is immutable: no copy)
        else:
            new = WindowRequest(size, mode, request.contact, request.side, request.reason, request.plan)
        old = self.request
        if (old.size, old.mode) != (new.size, new.mode):
            self.changes.append(WindowChange(turn, old.size, new.size, old.mode, new.mode, new.reason))
        self.request = new
        return new

    def stats(self) -> dict[str, Any]:
        """JSON-safe window statistics for the result."""
        n = len(self.sizes)
        return {
            "turns": n,
            "mean_size": (sum(self.sizes) / n) if n else 0.0,
            "max_size": max(self.sizes, default=0),
            "frontier_turns": sum(m == FRONTIER for m in self.modes),
            "changes": len(self.changes),
            "cells_shown": len(self.shown),
        }


def disc_window(belief: BeliefMap, center: Offset, size: int) -> ObservationWindow:
    """Every on-map cell within hex distance ``size`` of ``center``, centre first (odd-r offset)."""
    cells = _disc_cells(center, size, belief.width, belief.height)
    item = belief.state.item
    return ObservationWindow(center, size, DISC, cells, tuple([item(y, x) for x, y in cells]))


@lru_cache(maxsize=1 << 14)
def _disc_cells(center: Offset, size: int, width: int, height: int) -> tuple[Offset, ...]:
    """The on-map cells of the disc, centre first (they depend only on the map's size: kept for every map of it,
    and for the robot's next turns in the same cell)."""
    x0, y0 = center
    return tuple(
        (x, y) for dx, dy in _disc_steps(size, y0 & 1) if 0 <= (x := x0 + dx) < width and 0 <= (y := y0 + dy) < height
    )


@lru_cache(maxsize=64)
def _disc_steps(size: int, parity: int) -> tuple[Offset, ...]:
    """Odd-r offset steps from a cell of row parity ``parity`` to every cell of its disc, in :func:`disc` order.

    Built once per size and parity: windows are built every turn, and :func:`disc`'s coordinate conversions
    would cost more than the window itself.
    """
    origin = (0, parity)
    return tuple((x, y - parity) for x, y in disc(origin, size))


def frontier_window(
    belief: BeliefMap, center: Offset, size: int, contact: Offset, side: str = BOTH
) -> ObservationWindow:
    """The six neighbours plus the traced frontier of the obstacle at ``contact`` (see the module docstring).

    Falls back to the size-1 disc when ``contact`` is not a blocked neighbour of ``center``.
    """
    d0 = direction_between(center, contact)
    if d0 is None or _code(belief, contact) != BLOCKED:
        return disc_window(belief, center, 1)
    base = disc_window(belief, center, 1)
    order: dict[Offset, int] = dict(zip(base.cells, base.states, strict=True))
    senses = [(POSITIVE, 1), (NEGATIVE, -1)]
    traces = []
    obstacle: dict[Offset, None] = {contact: None}
    for direction, sense in senses:
        if side not in (BOTH, direction):
            continue
        trace, seen = _trace(belief, center, size, d0, sense, direction)
        traces.append(trace)
        for cell in seen:
            if 0 <= cell[0] < belief.width and 0 <= cell[1] < belief.height:
                order.setdefault(cell, _code(belief, cell))
                if order[cell] == BLOCKED:
                    obstacle[cell] = None
    frontier = Frontier(contact, tuple(obstacle), tuple(traces))
    return ObservationWindow(center, size, FRONTIER, tuple(order), tuple(order.values()), frontier)


def with_lookahead(
    window: ObservationWindow,
    belief: BeliefMap,
    plan: tuple[Offset, ...],
    past_unseen: bool = False,
    extra: dict[Offset, int] | None = None,
) -> ObservationWindow:
    """``window`` plus the cells of ``plan`` in order, up to and including the first blocked or unseen one.

    A blocked cell ends the look because the plan is void beyond it; an unseen one because the
    sensors know nothing there (the reasoner assumes it free anyway). Off-map cells end it too.
    With ``past_unseen`` an unseen cell is shown (as unseen) and the look goes on: a cell the
    LiDAR saw blocked beyond it still voids the plan. ``extra`` (cell -> state) are cells shown before
    the plan's, unless it holds them already (the looks' finds): one window is built for both.
    """
    item, w, h = belief.state.item, belief.width, belief.height
    index = dict(zip(window.cells, window.states, strict=True))
    for cell, code in (extra or {}).items():
        index.setdefault(cell, code)
    shown: list[Offset] = []
    for cell in plan:
        x, y = cell
        if not (0 <= x < w and 0 <= y < h):
            break
        code = item(y, x)
        index.setdefault(cell, code)
        shown.append(cell)
        if code == BLOCKED or (code != FREE and not past_unseen):
            break
    v = window
    cells, states = tuple(index), tuple(index.values())
    out = ObservationWindow(v.center, v.size, v.mode, cells, states, v.frontier, plan, tuple(shown))
    out.__dict__["_index_cache"] = index  # the lookup ObservationWindow.state builds on first use, built here already
    return out


def _code(belief: BeliefMap, cell: Offset) -> int:
    """Belief code of ``cell``; off-map reads BLOCKED (the map edge is a known wall)."""
    x, y = cell
    if 0 <= x < belief.width and 0 <= y < belief.height:
        return int(belief.state.item(y, x))
    return BLOCKED


def _trace(
    belief: BeliefMap, center: Offset, size: int, d0: int, sense: int, direction: str
) -> tuple[FrontierTrace, list[Offset]]:
    """Follow the obstacle's contour from ``center`` (obstacle in direction ``d0``), rotating by ``sense``.

    The trace ends at the obstacle's end when its heading has turned by :data:`END_TURN` toward the
    obstacle (rotating by ``sense`` looks for free space, so turning toward the obstacle is ``-sense``),
    or when it is stopped by an unseen cell after turning by at least 120° toward it: it was going
    round the end, whose far side the sensors have not seen (walls hide what is behind them).

    Returns the trace and every cell it looked at (the trace's cells, the obstacle cells
    passed and the unknown cell that stopped it, if any), in order. It ends: every step goes to a
    ``(cell, obstacle direction)`` not visited before, within the window's finite disc.
    """
    cell, d = center, d0
    cells: list[Offset] = []
    seen: list[Offset] = [neighbor(center, d0)]
    visited = {(cell, d)}
    last: int | None = None
    turned = 0
    while True:
        nxt, nd, looked, stop = _contour_step(belief, cell, d, sense)
        seen += looked
        if stop:
            if cells and turned >= END_TURN - 1:  # wrapping round the end when its far side went out of sight
                return FrontierTrace(
                    direction, tuple(cells), BOUNDARY, cells[-1], f"round the obstacle's end; {stop}"
                ), seen
            return FrontierTrace(direction, tuple(cells), BOUND, None, stop), seen
        assert nxt is not None
        if distance(center, nxt) > size:
            return FrontierTrace(direction, tuple(cells), EXPLORING, None, "window edge"), seen
        if (nxt, nd) in visited:
            return FrontierTrace(direction, tuple(cells), BOUND, None, "closed contour"), seen
        visited.add((nxt, nd))
        heading = direction_between(cell, nxt)
        assert heading is not None
        if last is not None:
            turned += _turn_toward(heading - last, sense)
        last = heading
        cell, d = nxt, nd
        if cell != center:
            cells.append(cell)
            seen.append(cell)
            if turned >= END_TURN:
                return FrontierTrace(direction, tuple(cells), BOUNDARY, cell, "round the obstacle's end"), seen


def _turn_toward(change: int, sense: int) -> int:
    """A heading change (in directions) as a turn toward the obstacle; a reversal is a dead end (away, -3)."""
    change %= 6
    if change == 3:
        return -3
    return -sense * (change if change < 3 else change - 6)


def _contour_step(belief: BeliefMap, cell: Offset, d: int, sense: int) -> tuple[Offset | None, int, list[Offset], str]:
    """One step of hex contour following: rotate from the obstacle direction ``d`` to the first free neighbour.

    Returns ``(next cell, its obstacle direction, cells looked at, stop reason)``; the stop
    reason is empty unless the rotation met an unknown cell or found no free neighbour.
    (:func:`neighbor` and :func:`_code` inlined: a frontier window takes dozens of these steps.)
    """
    x, y = cell
    steps, w, h, item = OFFSET_STEPS[y & 1], belief.width, belief.height, belief.state.item
    looked: list[Offset] = []
    for k in range(1, 6):
        e = (d + sense * k) % 6
        n = (x + steps[e][0], y + steps[e][1])
        code = item(n[1], n[0]) if 0 <= n[0] < w and 0 <= n[1] < h else BLOCKED
        looked.append(n)
        if code == UNKNOWN:
            return None, d, looked, f"cell {n} not seen by the sensors"
        if code == FREE:
            back = steps[(e - sense) % 6]
            nd = direction_between(n, (x + back[0], y + back[1]))
            assert nd is not None
            return n, nd, looked, ""
    return None, d, looked, "no free neighbour: enclosed"
