"""What the reasoner knows, and the optimistic path on it: helpers shared by the ``rule`` reasoner and Self-Check.

The knowledge of a turn is what has been *shown* to the reasoner (the memory's obstacles and the
current window); everything else is assumed free (the free-space assumption of D* Lite-style
navigation). Both the ``rule`` reasoner, which plans on it, and Self-Check, which verifies that an
answer is consistent with it, need the same view, so it lives here rather than in either.

The optimistic path is computed here rather than with :func:`satplanner.world.graphsearch.best_first`
because it runs on a set of shown obstacles (everything else assumed free) and breaks ties between
equally short paths toward the straight line to the goal, which keeps the most alternatives open in
an unknown map.
"""

from __future__ import annotations

import heapq
import math
import threading
from collections.abc import Callable, Iterable, Mapping, Set
from dataclasses import dataclass

import numpy as np

from satplanner.agent.obstacles import KnownObstacles, added_obstacles
from satplanner.agent.reasoner import TurnInput
from satplanner.sim.sensors import BLOCKED
from satplanner.world.graphsearch import compiled_kernel
from satplanner.world.hexgrid import OFFSET_STEPS, SQRT3, Offset, distance, neighbors


def known_obstacles(turn: TurnInput) -> Set[Offset]:
    """Every obstacle cell the reasoner has been shown: memory plus the current window (an immutable set)."""
    shown = turn.window.cells_in(BLOCKED)
    if turn.memory is None:
        return frozenset(shown)
    held = turn.memory.known_blocked()
    return held.with_cells(shown) if isinstance(held, KnownObstacles) else held | frozenset(shown)


def explored_obstacles(turn: TurnInput) -> Set[Offset]:
    """Obstacle cells already explored by a frontier window (summary patterns and recent frontier windows)."""
    memory = turn.memory
    if memory is None:
        return frozenset()
    patterns = memory.summary.pattern_cells() if memory.summary is not None else frozenset()
    recent = [c for rec in memory.recent if rec.window.frontier is not None for c in rec.window.frontier.obstacle]
    return patterns.union(recent) if recent else patterns


def euclid(a: Offset, b: Offset) -> float:
    """Straight-line distance between the centres of ``a`` and ``b`` (odd-r offset cells): the A*'s tie key.

    A float rather than the exact integer key ``dX * dX + 3 * dY * dY`` (doubled coordinates), because that key
    ties the cells at equal distance (60° rotations of one another), which this float orders by its last bit,
    and so changed the decisions in 82 of the 207 trials ``tests/agent/test_decision_digests.py`` pins (all six
    digests).
    """
    ax, ay = a[0] + 0.5 * (a[1] & 1), a[1] * (SQRT3 / 2.0)
    bx, by = b[0] + 0.5 * (b[1] & 1), b[1] * (SQRT3 / 2.0)
    return math.hypot(ax - bx, ay - by)


def optimistic_astar(
    start: Offset,
    goal: Offset,
    blocked: Set[Offset],
    map_size: tuple[int, int],
    horizon: int = 0,
    prices: Prices | None = None,
) -> list[Offset] | None:
    """A* from ``start`` to ``goal`` (odd-r offset) on the map's bounds with ``blocked`` cells removed.

    With ``prices`` a move into one of their cells costs its price instead of 1 (the ``unseen_cost`` and
    ``wall_cost`` plans), and ``horizon`` counts moves, not cost.

    With a ``horizon`` (moves; 0: none) the search stops at the first cell it closes that far from ``start``
    and returns the path to it, the start of a shortest path when nothing known lies beyond: a search then
    costs the horizon, not the path left. A search that closes more than :data:`FLOOD_FACTOR` times the
    horizon's cells (known obstacles in the way) searches to the goal after all, so a goal cut off is still
    found cut off. A goal closer than the horizon gets the full search's path.

    The compiled form of :func:`weighted_optimistic_astar`, the reference: the same heap key, the same
    expansions, the same path, with prices and without (``tests/agent/test_astar_reference.py`` checks it on
    thousands of random maps, obstacle sets, prices and pairs). A priced search of
    ``rule(lookahead=10,wall_cost=2,wall_reach=4)`` on the first 200 default trials takes 28 µs here, 324 µs in
    the reference (its 5,646 searches replayed).

    Runs as a compiled kernel on per-map-size work arrays that persist between calls: the
    obstacle grid is updated by the cells that changed since the last call, and the search
    arrays are stamped per call instead of refilled, so a call costs the cells it expands.
    The open list is sized to what the searches need (it doubles when full), not to the map.
    """
    if start in blocked or goal in blocked:
        return None
    ws = _workspace(map_size)
    ws.sync(blocked)
    w = map_size[0]
    s, t = start[1] * w + start[0], goal[1] * w + goal[0]
    budget = FLOOD_FACTOR * horizon
    priced = prices is not None and len(prices.cells) > 0
    if priced:
        assert prices is not None
        price, g, moves = ws.priced(prices)
    else:
        price = g = moves = _NO_PRICES
    while True:
        ws.stamp += 1
        heap = ws.priced_heap if priced else ws.heap
        length = _kernel()(
            ws.grid, price, g, moves, w, map_size[1], s, t, horizon, budget, ws.stamp, ws.seen, ws.parent, ws.pos,
            *heap,
        )  # fmt: skip
        if length == FLOODED:
            horizon = budget = 0
        elif length == FULL:
            ws.grow_heap(priced)  # search again with twice the room (a few times per process)
        else:
            break
    if length == 0:
        return None
    ys, xs = np.divmod(ws.pos[length - 1 :: -1], w)
    return list(zip(xs.tolist(), ys.tolist(), strict=True))


def weighted_optimistic_astar(
    start: Offset, goal: Offset, blocked: Set[Offset], costs: Mapping[Offset, float], map_size: tuple[int, int]
) -> list[Offset] | None:
    """A* from ``start`` to ``goal`` where a move into a cell of ``costs`` costs its value (>= 1) instead of 1.

    The reference search of this module, written to be read: plain ``heapq`` with lazy deletion. Heap
    key ``(g + h, h, e, x * height + y)``: hex distance ``h`` is exact in open space (still admissible:
    no move costs less than 1), and among equally short paths the node whose centre is closest to the
    goal in straight line (``e``, :func:`euclid`) goes first, then the smaller ``(x, y)``. It is the reference
    of :func:`optimistic_astar`'s compiled kernel, which must return the same path with the same ``costs``
    (as :class:`Prices`) and without; only the tests run it.
    """
    if start in blocked or goal in blocked:
        return None
    w, hgt = map_size
    g: dict[Offset, float] = {start: 0.0}
    parent: dict[Offset, Offset] = {}
    h0 = distance(start, goal)
    heap: list[tuple[float, int, float, int, Offset]] = [(h0, h0, 0.0, start[0] * hgt + start[1], start)]
    closed: set[Offset] = set()
    while heap:
        _, _, _, _, u = heapq.heappop(heap)
        if u in closed:
            continue
        if u == goal:
            path = [u]
            while u != start:
                u = parent[u]
                path.append(u)
            return path[::-1]
        closed.add(u)
        gu = g[u]
        for v in neighbors(u):
            if not (0 <= v[0] < w and 0 <= v[1] < hgt) or v in blocked or v in closed:
                continue
            gv = gu + costs.get(v, 1.0)
            if gv >= g.get(v, math.inf):
                continue
            g[v], parent[v] = gv, u
            h = distance(v, goal)
            heapq.heappush(heap, (gv + h, h, euclid(v, goal), v[0] * hgt + v[1], v))
    return None


WALL_REACH = 6
"""How far past a shown wall the walls-continue prior predicts it to go on, by default (the LiDAR range)."""


def wall_continuations(
    blocked: Set[Offset], free: Set[Offset], map_size: tuple[int, int], reach: int = WALL_REACH
) -> set[Offset]:
    """Cells predicted to be wall because a shown straight wall runs into them: the ``walls continue`` prior.

    For every shown obstacle cell ``b`` and neighbour ``a`` of it shown blocked or free, the cells ``b + k (b - a)``
    (``k`` = 1 .. ``reach``, odd-r offset steps, so rows and columns of the map as drawn) up to the first cell
    shown free or off the map. Offset steps rather than hex axes because maps are drawn on the offset
    grid (mazes, rooms, combs, MovingAI imports): their straight walls are offset rows and columns.
    A prediction only prices a plan (``wall_cost``); it never blocks one, so every reachable goal stays so.

    The reference of :func:`wall_continuation_cells`, written to be read; only the tests run it.
    """
    w, h = map_size
    out: set[Offset] = set()
    for b in blocked:
        for a in neighbors(b):
            if a not in blocked and a not in free:
                continue
            dx, dy = b[0] - a[0], b[1] - a[1]
            x, y = b
            for _ in range(reach):
                x, y = x + dx, y + dy
                c = (x, y)
                if not (0 <= x < w and 0 <= y < h) or c in free:
                    break
                if c not in blocked:
                    out.add(c)
    return out


def wall_continuation_cells(
    blocked: Set[Offset], free: Set[Offset], map_size: tuple[int, int], reach: int = WALL_REACH
) -> np.ndarray:
    """:func:`wall_continuations`' cells as sorted flat indices (``y * width + x``), from a compiled kernel.

    The kernel reads the obstacle grid :func:`optimistic_astar` keeps (synced with ``blocked`` here, so the
    search that follows pays nothing for it) and a grid of ``free`` kept beside it, both updated by the
    cells that changed since the last call. The rule reasoner's prior calls it every turn of a trial: in
    Python it was 30% of the CPU time of ``rule(lookahead=10,wall_cost=2,wall_reach=4)`` on the default set;
    replaying that setting's 9,299 calls on the first 200 default trials, a call takes 18 µs here, 132 µs in
    :func:`wall_continuations`.
    """
    ws = _workspace(map_size)
    ws.sync(blocked)
    xy = ws.coordinates()
    ws.sync_free(free)
    off = ws.off_map + ws.free_off  # cells off the map shown blocked or free (windows show none)
    ws.stamp += 1
    found = ws.found()
    n = compiled_kernel(_wall_kernel)(
        ws.grid, ws.free, ws.width, ws.height, xy, _coordinates(off), reach, ws.stamp, ws.seen, found
    )
    return np.sort(found[:n])


@dataclass(frozen=True, eq=False)
class Prices:
    """What a planned move into a cell costs where it is not 1: sorted flat indices (``y * width + x``) and prices.

    Equal when they price the same cells the same (the rule reasoner reuses a plan only while they are).
    """

    cells: np.ndarray
    """int64, sorted, distinct."""
    costs: np.ndarray

    @staticmethod
    def of(parts: list[tuple[np.ndarray, float]]) -> Prices | None:
        """The prices of ``parts`` (cells and their price), the highest where they overlap; None if no cell."""
        parts = [(cells, cost) for cells, cost in parts if len(cells)]
        if not parts:
            return None
        if len(parts) == 1:  # one part's cells are sorted and distinct already
            cells = np.asarray(parts[0][0], np.int64)
            return Prices(cells, np.full(len(cells), parts[0][1]))
        cells = np.unique(np.concatenate([c for c, _ in parts]).astype(np.int64))
        costs = np.ones(len(cells))
        for part, cost in parts:
            at = np.searchsorted(cells, part)
            costs[at] = np.maximum(costs[at], cost)
        return Prices(cells, costs)

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, Prices)
            and np.array_equal(self.cells, other.cells)
            and np.array_equal(self.costs, other.costs)
        )

    __hash__ = None  # type: ignore[assignment]


def flat_cells(cells: Iterable[Offset], map_size: tuple[int, int]) -> np.ndarray:
    """The on-map ``cells`` as sorted distinct flat indices (``y * width + x``); cells off the map are dropped (no
    move enters one)."""
    w, h = map_size
    return np.unique(np.array([y * w + x for x, y in cells if 0 <= x < w and 0 <= y < h], dtype=np.int64))


class _Workspace:
    """Work arrays of :func:`optimistic_astar` for one map size, and the obstacle set its grid holds.

    10 bytes a cell (the grid, int32 stamps and heap positions, the parent as a direction; no array of ``g``)
    and an open list that grows with what the searches hold: 10.5 MB at 1024² where nine map-sized int64 and
    float64 arrays took 73 MB, the most of a first SATPlanner trial's peak (``satplanner experiment targets``).
    Priced searches and the walls-continue prior add 25 bytes a cell, allocated on their first call.
    """

    def __init__(self, width: int, height: int) -> None:
        n = width * height
        self.width, self.height = width, height
        self.grid = np.zeros(n, np.bool_)
        self.marked: Set[Offset] = frozenset()
        self.seen = np.zeros(n, np.int32)
        self.parent = np.zeros(n, np.int8)
        """The direction (0-5) of the step into a reached cell from its parent."""
        self.pos = np.zeros(n, np.int32)
        self.heap = _open_list(1024)
        """The open list's columns: ``g + h``, ``h``, ``e``, ``x * height + y`` (the key) and the flat index."""
        self.priced_heap = _open_list(0, np.float64)
        """The same for priced searches, whose ``g + h`` is a float (allocated on the first one)."""
        self.stamp = 0
        self.xy = np.zeros((0, 2), np.int64)
        """Coordinates of the cells of :attr:`marked` (on the map or off it), but for :attr:`pending`."""
        self.pending: list[Offset] | None = []
        """Cells marked since :attr:`xy` was last brought up to date (None: every cell, the set was replaced)."""
        self.off_map: list[Offset] = []
        """The cells of :attr:`xy` off the map."""
        self._priced: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.priced_as: Prices | None = None
        """The prices the price array holds (1 elsewhere)."""
        self._found = np.zeros(0, np.int32)
        self.free = np.zeros(0, np.bool_)
        """The on-map cells of :attr:`free_marked` (the prior's free cells; allocated on its first call)."""
        self.free_marked: Set[Offset] = frozenset()
        self.free_off: list[Offset] = []

    def grow_heap(self, priced: bool = False) -> None:
        if priced:
            self.priced_heap = _open_list(2 * len(self.priced_heap[0]), np.float64)
        else:
            self.heap = _open_list(2 * len(self.heap[0]))

    def priced(self, prices: Prices) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A priced search's map-sized arrays: each cell's price (``prices``), ``g``, moves from ``s``.

        The prices are kept between searches and only the cells whose price changed are written (a merge of the
        two sorted lists): writing them all and resetting them after each search cost 0.14 ms a search late in
        the scale experiment's 1,500-move trial (5,300 cells priced), the merge 0.03 ms.
        """
        if self._priced is None:
            n = self.width * self.height
            self._priced = np.ones(n), np.zeros(n), np.zeros(n, np.int32)
            self.priced_heap = _open_list(1024, np.float64)
        if prices is not self.priced_as:
            was = self.priced_as or _NO_PRICE_CELLS
            compiled_kernel(_reprice_kernel)(self._priced[0], was.cells, was.costs, prices.cells, prices.costs)
            self.priced_as = prices
        return self._priced

    def found(self) -> np.ndarray:
        """A map-sized buffer the walls-continue kernel lists its cells in."""
        if len(self._found) == 0:
            self._found = np.zeros(self.width * self.height, np.int32)
        return self._found

    def sync(self, blocked: Set[Offset]) -> None:
        """Make the grid hold exactly the on-map cells of ``blocked`` (touching only the changes).

        A later snapshot of the obstacles it holds costs only the cells added since
        (:func:`~satplanner.agent.obstacles.added_obstacles`); any other set is compared in full.
        """
        added = added_obstacles(self.marked, blocked)
        if added is None:
            self._mark([c for c in self.marked if c not in blocked], False)
            added = [c for c in blocked if c not in self.marked]
            self.pending = None
        elif self.pending is not None:
            self.pending.extend(added)
        self._mark(added, True)
        self.marked = blocked if isinstance(blocked, (frozenset, KnownObstacles)) else frozenset(blocked)

    def coordinates(self) -> np.ndarray:
        """The coordinates of every cell of :attr:`marked`, in no particular order (:attr:`off_map` updated)."""
        w, h = self.width, self.height
        if self.pending is None:
            self.pending, self.xy, self.off_map = list(self.marked), _coordinates([]), []
        if self.pending:
            self.xy = np.concatenate((self.xy, _coordinates(self.pending)))
            self.off_map += [(x, y) for x, y in self.pending if not (0 <= x < w and 0 <= y < h)]
        self.pending = []
        return self.xy

    def sync_free(self, free: Set[Offset]) -> None:
        """Make :attr:`free` hold exactly the on-map cells of ``free``, and :attr:`free_off` its cells off the map.

        Like :meth:`sync`: a later snapshot of the same log (the rule reasoner's free cells) costs the cells added.
        """
        if len(self.free) == 0:
            self.free = np.zeros(self.width * self.height, np.bool_)
        old = self.free_marked
        if free is not old:
            added = added_obstacles(old, free)
            if added is None:
                self._mark(list(old), False, self.free)
                added, self.free_off = list(free), []
            self._mark(added, True, self.free)
            w, h = self.width, self.height
            self.free_off += [(x, y) for x, y in added if not (0 <= x < w and 0 <= y < h)]
            self.free_marked = free if isinstance(free, (frozenset, KnownObstacles)) else frozenset(free)

    def _mark(self, cells: list[Offset], value: bool, grid: np.ndarray | None = None) -> None:
        w, h = self.width, self.height
        grid = self.grid if grid is None else grid
        for x, y in cells:
            if 0 <= x < w and 0 <= y < h:
                grid[y * w + x] = value


def _coordinates(cells: list[Offset]) -> np.ndarray:
    """``cells`` as an ``(n, 2)`` int64 array."""
    return np.array(cells, dtype=np.int64).reshape(-1, 2)


def _open_list(capacity: int, key: type = np.int32) -> tuple[np.ndarray, ...]:
    """Empty columns of an open list of ``capacity`` entries (see :attr:`_Workspace.heap`); ``key``: the type of
    ``g + h`` (a float for priced searches)."""
    return (np.zeros(capacity, key), np.zeros(capacity, np.int32), np.zeros(capacity, np.float64),
            np.zeros(capacity, np.int32), np.zeros(capacity, np.int32))  # fmt: skip


_NO_PRICES = np.zeros(0, np.int32)
"""The price, ``g`` and move arrays of a search without prices (the kernel reads none of them)."""
_NO_PRICE_CELLS = Prices(np.zeros(0, np.int64), np.zeros(0))


_local = threading.local()


def _workspace(map_size: tuple[int, int]) -> _Workspace:
    """This thread's workspace for ``map_size`` (the last one is kept: a trial runs on one map).

    Kept, it saves what a new one per search costs: 12% more instructions per move of the default ``satplanner``
    (0.655 M against 0.583 M, callgrind over the trials of ``benchmarks/agent_cost_breakdown.py --trials 200``).
    """
    ws: _Workspace | None = getattr(_local, "workspace", None)
    if ws is None or (ws.width, ws.height) != map_size:
        ws = _local.workspace = _Workspace(*map_size)
    return ws


def _kernel() -> Callable[..., int]:
    return compiled_kernel(_optimistic_kernel)


_STEPS = OFFSET_STEPS
"""Offset steps per row parity, a global tuple the kernel reads as a compile-time constant."""
FULL = -1
"""The kernel's answer when its open list is full (grow it and search again)."""
FLOODED = -2
"""The kernel's answer when a search with a horizon closed more than its budget of cells (search to the goal)."""
FLOOD_FACTOR = 8
"""A search with a horizon closes at most this many cells per move of it before it searches to the goal instead."""


def _optimistic_kernel(  # type: ignore[no-untyped-def]
    grid, price, g, moves, w, hgt, s, t, horizon, budget, stamp, seen, parent, pos, hf, hh, he, hc, hn
):
    """The search of :func:`optimistic_astar` over flat indices; the path's length (0: none), path in ``pos``; or
    :data:`FULL` (the open list is full) or :data:`FLOODED` (more than ``budget`` cells closed, when it is not 0).
    ``horizon`` > 0: the path ends at the first cell closed that many moves from ``s``, if one comes before ``t``.

    Priced (``price`` not empty: what a move into each cell costs, ``hf`` floats): a cell's ``g`` and its moves
    from ``s`` are kept in ``g`` and ``moves``, valid while it is open. Without prices the kernel reads neither
    and its arithmetic stays integer (numba compiles one version per argument types).

    ``seen[v] == stamp``: ``v`` is open in this call (``parent``, ``pos`` valid, ``g`` is its key's ``f - h``);
    ``-stamp``: closed. The open list is an indexed binary heap with decrease-key, keyed by
    ``(hf, hh, he, hc)`` = ``(g + h, h, e, x * height + y)``: it pops cells in the order a heap of key
    tuples with lazy deletion pops its live entries (a cell's newest entry is its smallest), so the
    expansions are that heap's. Everything is inlined: numba compiles this one function. ``e`` is
    :func:`euclid`'s, computed as CPython's ``math.hypot`` computes it (its vector_norm for two values: scaling,
    Dekker squaring, compensated sum, corrected root), not with the C library's ``hypot``, whose
    last bit differs in ~0.5% of cases and would reorder ties.
    """
    c = SQRT3 / 2.0
    ty = t // w
    tx = t - ty * w
    tq = tx - (ty - (ty & 1)) // 2
    bx, by = tx + 0.5 * (ty & 1), ty * c
    sy = s // w
    sx = s - sy * w
    dq0, dr0 = sx - (sy - (sy & 1)) // 2 - tq, sy - ty
    h0 = (abs(dq0) + abs(dr0) + abs(dq0 + dr0)) // 2
    priced = price.shape[0] > 0
    seen[s] = stamp
    hf[0], hh[0], he[0], hc[0], hn[0] = h0, h0, 0.0, sx * hgt + sy, s
    pos[s] = 0
    if priced:
        g[s], moves[s] = 0.0, 0
    size = 1
    closed = 0
    while size > 0:
        u = hn[0]
        gu = g[u] if priced else hf[0] - hh[0]  # unpriced, an open cell's g is its key's f - h (no array of g)
        mu = moves[u] if priced else gu
        size -= 1
        if size > 0:  # the last entry sifts down from the root
            kf, kh, ke, kc, kn = hf[size], hh[size], he[size], hc[size], hn[size]
            i = 0
            while True:
                j = 2 * i + 1
                if j >= size:
                    break
                m = j + 1
                if m < size and (
                    hf[m] < hf[j]
                    or (
                        hf[m] == hf[j]
                        and (
                            hh[m] < hh[j] or (hh[m] == hh[j] and (he[m] < he[j] or (he[m] == he[j] and hc[m] < hc[j])))
                        )
                    )
                ):
                    j = m
                if not (
                    hf[j] < kf
                    or (hf[j] == kf and (hh[j] < kh or (hh[j] == kh and (he[j] < ke or (he[j] == ke and hc[j] < kc)))))
                ):
                    break
                hf[i], hh[i], he[i], hc[i], hn[i] = hf[j], hh[j], he[j], hc[j], hn[j]
                pos[hn[i]] = i
                i = j
            hf[i], hh[i], he[i], hc[i], hn[i] = kf, kh, ke, kc, kn
            pos[kn] = i
        if u == t or (horizon > 0 and mu >= horizon):  # the path, goal first, into pos (no longer needed)
            n = 0
            while u != s:
                pos[n] = u
                n += 1
                uy = u // w  # back one step: the neighbour in the direction opposite the parent's step
                k = (parent[u] + 3) % 6
                u = (uy + _STEPS[uy & 1][k][1]) * w + u - uy * w + _STEPS[uy & 1][k][0]
            pos[n] = s
            return n + 1
        seen[u] = -stamp
        closed += 1
        if budget > 0 and closed > budget:
            return FLOODED
        uy = u // w
        ux = u - uy * w
        odd = uy & 1
        for k in range(6):
            vx = ux + _STEPS[odd][k][0]
            vy = uy + _STEPS[odd][k][1]
            if vx < 0 or vx >= w or vy < 0 or vy >= hgt:
                continue
            v = vy * w + vx
            sv = seen[v]
            if grid[v] or sv == -stamp:
                continue
            gv = gu + (price[v] if priced else 1)
            if sv == stamp and gv >= (g[v] if priced else hf[pos[v]] - hh[pos[v]]):
                continue
            parent[v] = k
            if priced:
                g[v], moves[v] = gv, mu + 1
            dq, dr = vx - (vy - (vy & 1)) // 2 - tq, vy - ty
            kh = (abs(dq) + abs(dr) + abs(dq + dr)) // 2
            kf = gv + kh
            # e = math.hypot(dx, dy), CPython's algorithm (see the docstring).
            ax, ay = abs(vx + 0.5 * (vy & 1) - bx), abs(vy * c - by)
            mx = ax if ax > ay else ay
            if mx == 0.0:
                ke = 0.0
            else:
                scale = math.ldexp(1.0, -math.frexp(mx)[1])
                csum, frac1, frac2 = 1.0, 0.0, 0.0
                for x in (ax * scale, ay * scale):
                    tt = x * 134217729.0  # Veltkamp-Dekker split, then the exact square hi + lo
                    xh = tt - (tt - x)
                    xl = x - xh
                    ph = xh * xh
                    pq = xh * xl + xl * xh
                    hi = ph + pq
                    lo = ph - hi + pq + xl * xl
                    sm = csum + hi
                    frac1 += lo
                    frac2 += hi - (sm - csum)
                    csum = sm
                r = math.sqrt(csum - 1.0 + (frac1 + frac2))
                nh, nl = -r, r  # dl_mul(-r, r)
                tt = nh * 134217729.0
                xh = tt - (tt - nh)
                xl = nh - xh
                tt = nl * 134217729.0
                yh = tt - (tt - nl)
                yl = nl - yh
                ph = xh * yh
                pq = xh * yl + xl * yh
                hi = ph + pq
                lo = ph - hi + pq + xl * yl
                sm = csum + hi
                frac1 += lo
                frac2 += hi - (sm - csum)
                csum = sm
                x = csum - 1.0 + (frac1 + frac2)
                r += x / (2.0 * r)
                ke = r / scale
            kc = vx * hgt + vy
            if sv == stamp:
                i = pos[v]
            else:
                if size == hn.shape[0]:
                    return FULL
                seen[v] = stamp
                i = size
                size += 1
            while i > 0:  # sift up: the key of v never increases
                p = (i - 1) >> 1
                if not (
                    kf < hf[p]
                    or (kf == hf[p] and (kh < hh[p] or (kh == hh[p] and (ke < he[p] or (ke == he[p] and kc < hc[p])))))
                ):
                    break
                hf[i], hh[i], he[i], hc[i], hn[i] = hf[p], hh[p], he[p], hc[p], hn[p]
                pos[hn[i]] = i
                i = p
            hf[i], hh[i], he[i], hc[i], hn[i] = kf, kh, ke, kc, v
            pos[v] = i
    return 0


def _wall_kernel(grid, free, w, hgt, xy, off, reach, stamp, seen, found):  # type: ignore[no-untyped-def]
    """The cells of :func:`wall_continuations` into ``found`` (each once: ``seen[c] == stamp``); how many.

    ``grid``, ``free``: the on-map cells shown blocked, shown free; ``xy``: every cell shown blocked, ``(x, y)``
    rows; ``off``: the cells off the map shown blocked or free (a linear scan: there are none or few).
    """
    n = 0
    for i in range(xy.shape[0]):
        bx, by = xy[i, 0], xy[i, 1]
        odd = by & 1
        for k in range(6):
            ax = bx + _STEPS[odd][k][0]
            ay = by + _STEPS[odd][k][1]
            if 0 <= ax < w and 0 <= ay < hgt:
                shown = grid[ay * w + ax] or free[ay * w + ax]
            else:
                shown = False
                for j in range(off.shape[0]):
                    if off[j, 0] == ax and off[j, 1] == ay:
                        shown = True
                        break
            if not shown:
                continue
            dx, dy = bx - ax, by - ay
            x, y = bx, by
            for _ in range(reach):
                x, y = x + dx, y + dy
                if not (0 <= x < w and 0 <= y < hgt):
                    break
                c = y * w + x
                if free[c]:
                    break
                if not grid[c] and seen[c] != stamp:
                    seen[c] = stamp
                    found[n] = c
                    n += 1
    return n


def _reprice_kernel(price, was_cells, was_costs, cells, costs):  # type: ignore[no-untyped-def]
    """Bring ``price`` from the prices ``was_*`` to ``cells``, ``costs`` (both sorted by cell): a merge of the two."""
    i = j = 0
    while i < was_cells.shape[0] or j < cells.shape[0]:
        if j == cells.shape[0] or (i < was_cells.shape[0] and was_cells[i] < cells[j]):
            price[was_cells[i]] = 1.0
            i += 1
        else:
            if i == was_cells.shape[0] or cells[j] < was_cells[i]:
                price[cells[j]] = costs[j]
            else:
                if was_costs[i] != costs[j]:
                    price[cells[j]] = costs[j]
                i += 1
            j += 1
