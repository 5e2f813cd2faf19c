"""Best-first graph search on the hex grid: the engine under A*, Dijkstra and BFS.

Written by hand rather than taken from networkx because the hot loop must run on flat
integer indices over a precomputed neighbour table (see :class:`~satplanner.world.hexmap.HexMap`),
compiled with numba: the same loop in tight pure Python (neighbour lists, heapq) ran only
1.2-2x faster than networkx on 256x256 maps; compiled it is an order of magnitude faster
(``satplanner experiment scale`` measures it against networkx's ``astar_path``).

Tie-breaking (deterministic, documented): A*'s heap key is ``g + (1 + 1e-9) h``, so f-ties
go to the lower h (the deeper node), then to the lowest flat index. With integer move costs
the tiny weight cannot change the optimal length (weighted A* returns at most
``(1 + 1e-9) C* < C* + 1``). Nodes are never re-opened: both heuristics are consistent.
Dijkstra expands in order of g, then of insertion (first generated, first expanded).
"""

from __future__ import annotations

import sys
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

# compiled_kernel is re-exported: the kernels of other modules (sensors, the agent) import it from here
from satplanner.world.compiled import compiled_kernel as compiled_kernel
from satplanner.world.hexgrid import OFFSET_STEPS, SQRT3, Offset
from satplanner.world.hexmap import CellList, HexMap

HEURISTICS = ("euclidean", "hex")
"""A*'s heuristics: the paper's Euclidean distance between cell centres (Eq. 2), or the exact
obstacle-free hex distance. Both are admissible and consistent: a move is one unit long."""

SMALL_MAP_CELLS = 2500
"""Maps up to this many cells may be searched by the uncompiled kernels (see :func:`load_kernels`):
a one-off query on a small map (``satplanner plan``) takes milliseconds in Python, importing numba
and loading its compiled code ~0.3-0.4 s."""
INTERPRETED_BUDGET_S = 0.25
"""Seconds of uncompiled small-map searching after which a process loads the compiled kernels."""

_STEPS = np.array(OFFSET_STEPS, dtype=np.int64).reshape(-1)
"""``_STEPS[12 * (y & 1) + 2 * d + i]`` = coordinate ``i`` of the odd-r offset step of direction ``d``
(neighbours computed from coordinates; flat, so the uncompiled kernels can take it as a list)."""


@dataclass
class SearchOutcome:
    """Result of one search: the path (odd-r offset cells), expanded and generated counts."""

    path: CellList | None
    """Start to goal, converted from the kernel's flat indices when first read (most callers only count it)."""
    expanded: int
    generated: int
    closed: np.ndarray
    """Flat indices of the expanded cells, in expansion order (for drawing)."""


class _Buffers:
    """Whole-map work arrays of one map, reused by every query on it (one set per thread).

    A query does not refill them: ``seen[v] == stamp`` says ``g[v]``/``parent[v]``/``pos[v]`` belong
    to the current query, ``seen[v] == -stamp`` that ``v`` is closed; the stamp grows by one per query.
    ``ints`` holds the rows seen, g, parent, pos and the heap's nodes: one argument instead of five cuts
    numba's dispatch by a quarter (a no-op kernel of these types: 4.6 µs with 15 arguments, 3.5 µs with 11,
    at load average 12; a 15-move query on 1024² costs 2.4 µs in all on a lighter load). ``order`` has
    room for the closed cells and, after them, the path (every path cell is closed: at most ``2n``).
    """

    def __init__(self, n: int, as_lists: bool = False) -> None:
        if as_lists:  # the uncompiled kernels index lists faster
            self.ints: Any = [[0] * n for _ in range(5)]
            self.order: Any = [0] * (2 * n)
            self.heap_key: Any = [0.0] * n
        else:
            self.ints, self.order, self.heap_key = np.zeros((5, n), np.int64), np.zeros(2 * n, np.int64), np.zeros(n)
        self.stamp = 0
        self.blocked: Any = None
        """The map's flat occupancy, set by :func:`_buffers`."""

    def next_stamp(self) -> int:
        self.stamp += 1
        return self.stamp


def _buffers(hexmap: HexMap) -> _Buffers:
    """This thread's :class:`_Buffers` for ``hexmap`` (kept on the map, freed with it)."""
    local = hexmap.__dict__.get("_search_buffers")
    if local is None:
        local = hexmap.__dict__.setdefault("_search_buffers", threading.local())
    buf: _Buffers | None = getattr(local, "buffers", None)
    if buf is None:
        buf = local.buffers = _Buffers(hexmap.width * hexmap.height)
        buf.blocked = hexmap.blocked.reshape(-1)  # kept: a new view per query costs 0.2 µs (7% of a short query)
    return buf


_compiled: dict[str, Callable[..., Any]] = {}
"""The kernels loaded for this process's queries, by name (see :func:`load_kernels`)."""
_interpreted_s = 0.0
"""Seconds this process has spent in uncompiled kernels (the rent paid instead of loading numba)."""


def load_kernels(force: bool = False) -> None:
    """Choose the compiled search kernels for this process's queries (numba's import is booked as one-off time).

    A planner's one-off set-up (see :meth:`~satplanner.planners.base.Planner.load`): it chooses them
    when numba is already in the process (cheap) or with ``force``. Otherwise the choice waits for
    the queries: a map above :data:`SMALL_MAP_CELLS` loads them at once, small maps are searched
    uncompiled until that has cost :data:`INTERPRETED_BUDGET_S` (then the loading, a few hundred
    milliseconds, happens in the query that crosses the budget: at most twice the cheaper choice).
    Wherever it happens, the loading is booked on :func:`~satplanner.world.compiled.one_off_seconds`,
    so a query's reported time is its search alone.
    """
    if (force or "numba" in sys.modules) and not _compiled:
        for fn in (_astar, _dijkstra):
            compiled_kernel(fn)
            _compiled[fn.__name__] = fn


def _compiled_wanted(cells: int) -> bool:
    """True when this query should run compiled (see :func:`load_kernels`); loads the kernels if so."""
    if _compiled:
        return True
    if cells <= SMALL_MAP_CELLS and _interpreted_s < INTERPRETED_BUDGET_S:
        return False
    load_kernels(force=True)
    return True


def best_first(hexmap: HexMap, start: Offset, goal: Offset, heuristic: str | None) -> SearchOutcome:
    """A* with ``heuristic`` ("euclidean" or "hex"), or Dijkstra when it is None; unit move costs.

    ``start`` and ``goal`` are odd-r offset cells; search space = ``expanded`` (the closed set).
    """
    if heuristic is not None and heuristic not in HEURISTICS:
        raise ValueError(f"unknown heuristic {heuristic!r}; known: {HEURISTICS}")
    s, t = hexmap.index(start), hexmap.index(goal)
    w, h = hexmap.width, hexmap.height
    global _interpreted_s
    compiled = _compiled_wanted(w * h)
    fn = _dijkstra if heuristic is None else _astar
    blocked: Any
    steps: Any
    if compiled:
        buf = _buffers(hexmap)
        kernel, blocked, steps = compiled_kernel(fn), buf.blocked, _STEPS
    else:
        kernel, blocked, steps, buf = fn, hexmap.blocked.reshape(-1).tolist(), _STEPS.tolist(), _Buffers(w * h, True)
    stamp = buf.next_stamp()
    t0 = time.perf_counter()
    if heuristic is None:
        nclosed, generated, moves = kernel(blocked, w, h, steps, s, t, stamp, buf.ints, buf.order)
    else:
        nclosed, generated, moves = kernel(
            blocked, w, h, steps, s, t, heuristic == "hex", stamp, buf.ints, buf.order, buf.heap_key
        )
    if not compiled:
        _interpreted_s += time.perf_counter() - t0
    # The closed cells, then the path if any, in one copy (the buffers serve the next query).
    cells = buf.order[: nclosed + moves + 1].copy() if compiled else np.array(buf.order[: nclosed + moves + 1])
    path = CellList(cells[nclosed:], w) if moves >= 0 else None
    return SearchOutcome(path, nclosed, generated, cells[:nclosed])


def _astar(blocked, w, h, steps, s, t, use_hex, stamp, ints, order, hkey):  # type: ignore[no-untyped-def]
    """A* over flat indices; returns (closed count, generated, moves). See :func:`_dijkstra` for ``order``.

    The open list is an indexed binary heap on ``(g + (1+1e-9) h, index)`` with decrease-key: it
    pops cells in the order a heap of tuples with lazy deletion pops their live entries, so the
    expansion order (and the generated count, one per improvement of ``g``) is unchanged.
    """
    seen, g, parent, pos, hnode = ints[0], ints[1], ints[2], ints[3], ints[4]
    c = SQRT3 / 2.0
    ty = t // w
    tx = t - ty * w
    gx, gy, gq = tx + 0.5 * (ty & 1), ty * c, tx - (ty - (ty & 1)) // 2
    weight = 1.0 + 1e-9
    seen[s] = stamp
    g[s] = 0
    parent[s] = -1
    hkey[0] = 0.0
    hnode[0] = s
    pos[s] = 0
    size = 1
    nclosed = 0
    generated = 1
    while size > 0:
        u = hnode[0]
        size -= 1
        if size > 0:  # sift the last entry down from the root (inlined: numba compiles one function)
            key, v, i = hkey[size], hnode[size], 0
            while True:
                j = 2 * i + 1
                if j >= size:
                    break
                if j + 1 < size and (hkey[j + 1] < hkey[j] or (hkey[j + 1] == hkey[j] and hnode[j + 1] < hnode[j])):
                    j += 1
                if key < hkey[j] or (key == hkey[j] and v < hnode[j]):
                    break
                hkey[i] = hkey[j]
                hnode[i] = hnode[j]
                pos[hnode[i]] = i
                i = j
            hkey[i] = key
            hnode[i] = v
            pos[v] = i
        seen[u] = -stamp
        order[nclosed] = u
        nclosed += 1
        if u == t:  # walk the path back into order[nclosed:] (inlined: numba compiles one function)
            moves, v = 0, t
            while v != s:
                v = parent[v]
                moves += 1
            v = t
            for i in range(nclosed + moves, nclosed - 1, -1):
                order[i] = v
                v = parent[v]
            return nclosed, generated, moves
        gu = g[u] + 1
        uy = u // w
        ux = u - uy * w
        par = uy & 1
        for k in range(6):
            vx = ux + steps[12 * par + 2 * k]
            vy = uy + steps[12 * par + 2 * k + 1]
            if vx < 0 or vx >= w or vy < 0 or vy >= h:
                continue
            v = vy * w + vx
            if blocked[v]:
                continue
            sv = seen[v]
            if sv == -stamp or (sv == stamp and gu >= g[v]):
                continue
            g[v] = gu
            parent[v] = u
            if use_hex:
                dq, dr = vx - (vy - (vy & 1)) // 2 - gq, vy - ty
                hv = ((abs(dq) + abs(dr) + abs(dq + dr)) // 2) * 1.0
            else:
                hv = np.hypot(vx + 0.5 * (vy & 1) - gx, vy * c - gy)
            key = gu + hv * weight
            generated += 1
            if sv == stamp:
                i = pos[v]
            else:
                seen[v] = stamp
                i = size
                size += 1
            while i > 0:  # sift up (the key of v never increases)
                p = (i - 1) >> 1
                if hkey[p] < key or (hkey[p] == key and hnode[p] < v):
                    break
                hkey[i] = hkey[p]
                hnode[i] = hnode[p]
                pos[hnode[i]] = i
                i = p
            hkey[i] = key
            hnode[i] = v
            pos[v] = i
    return nclosed, generated, -1


def _dijkstra(blocked, w, h, steps, s, t, stamp, ints, queue):  # type: ignore[no-untyped-def]
    """Dijkstra for unit costs with a FIFO bucket queue (Dial's algorithm); stops when the goal is expanded.

    A FIFO queue pops nodes in non-decreasing g and, within equal g, in insertion order:
    the expansion order of a heap Dijkstra keyed by (g, insertion), without the log factor.
    Returns (expanded count, generated, moves): the expanded cells are ``queue[:expanded]``, and when the
    goal was reached (``moves`` ≥ 0; -1: unreachable) the path from start to goal follows them. The path is
    walked back here rather than in Python: on a 128-move maze path that loop cost more than the search.
    """
    seen, parent = ints[0], ints[2]
    head, tail = 0, 1
    queue[0] = s
    seen[s] = stamp
    parent[s] = -1
    while head < tail:
        u = queue[head]
        head += 1
        if u == t:  # walk the path back into queue[head:] (inlined: numba compiles one function)
            moves, v = 0, t
            while v != s:
                v = parent[v]
                moves += 1
            v = t
            for i in range(head + moves, head - 1, -1):
                queue[i] = v
                v = parent[v]
            return head, tail, moves
        uy = u // w
        ux = u - uy * w
        par = uy & 1
        for k in range(6):
            vx = ux + steps[12 * par + 2 * k]
            vy = uy + steps[12 * par + 2 * k + 1]
            if vx < 0 or vx >= w or vy < 0 or vy >= h:
                continue
            v = vy * w + vx
            if not blocked[v] and seen[v] != stamp:
                seen[v] = stamp
                parent[v] = u
                queue[tail] = v
                tail += 1
    return head, tail, -1


def bfs_distances(hexmap: HexMap, source: Offset) -> np.ndarray:
    """Move-count distance from ``source`` to every cell, as an ``(H, W)`` int array (-1 unreachable)."""
    nbrs = hexmap.neighbor_lists
    n = hexmap.width * hexmap.height
    dist = [-1] * n
    s = hexmap.index(source)
    dist[s] = 0
    queue = deque([s])
    while queue:
        u = queue.popleft()
        du = dist[u] + 1
        for v in nbrs[u]:
            if dist[v] < 0:
                dist[v] = du
                queue.append(v)
    return np.array(dist, dtype=np.int64).reshape(hexmap.height, hexmap.width)


def bare_kernel(hexmap: HexMap, start: Offset, goal: Offset, heuristic: str | None) -> Callable[[], object]:
    """A call of the compiled kernel alone on this query, with everything :func:`best_first` prepares done once:
    the reference against which ``satplanner experiment scale`` measures what the Python around it costs."""
    load_kernels(force=True)
    best_first(hexmap, start, goal, heuristic)  # the kernel's first call: the registry then holds numba's dispatcher
    buf, s, t, w, h = _buffers(hexmap), hexmap.index(start), hexmap.index(goal), hexmap.width, hexmap.height
    if heuristic is None:
        dijkstra = compiled_kernel(_dijkstra)
        return lambda: dijkstra(buf.blocked, w, h, _STEPS, s, t, buf.next_stamp(), buf.ints, buf.order)
    astar, use_hex = compiled_kernel(_astar), heuristic == "hex"
    return lambda: astar(buf.blocked, w, h, _STEPS, s, t, use_hex, buf.next_stamp(), buf.ints, buf.order, buf.heap_key)
