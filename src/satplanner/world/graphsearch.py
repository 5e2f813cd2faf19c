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
import numpy.typing as npt

from satplanner.world.compiled import compiled_kernel
from satplanner.world.hexgrid import OFFSET_STEPS, SQRT3, Offset
from satplanner.world.hexmap import HexMap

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

    path: list[Offset] | None
    expanded: int
    generated: int
    closed: np.ndarray
    """Flat indices of the expanded cells, in expansion order (for drawing)."""


class _Buffers:
    """Whole-map work arrays of one map, reused by every query on it (one set per thread).

    A query does not refill them: ``seen[v] == stamp`` says ``g[v]``/``parent[v]``/``pos[v]`` belong
    to the current query, ``seen[v] == -stamp`` that ``v`` is closed; the stamp grows by one per query.
    """

    def __init__(self, n: int, as_lists: bool = False) -> None:
        def new(dtype: type) -> Any:
            return [0] * n if as_lists else np.zeros(n, dtype)  # lists: the uncompiled kernels index them faster

        self.seen, self.g, self.parent, self.pos, self.order = (new(np.int64) for _ in range(5))
        self.heap_key, self.heap_node = new(np.float64), new(np.int64)
        self.stamp = 0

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
    if not _compiled and cells <= SMALL_MAP_CELLS and _interpreted_s < INTERPRETED_BUDGET_S:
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
        kernel, blocked, steps, buf = compiled_kernel(fn), hexmap.blocked.reshape(-1), _STEPS, _buffers(hexmap)
    else:
        kernel, blocked, steps, buf = fn, hexmap.blocked.reshape(-1).tolist(), _STEPS.tolist(), _Buffers(w * h, True)
    stamp = buf.next_stamp()
    t0 = time.perf_counter()
    if heuristic is None:
        nclosed, generated = kernel(blocked, w, h, steps, s, t, stamp, buf.seen, buf.parent, buf.order)
    else:
        nclosed, generated = kernel(
            blocked, w, h, steps, s, t, heuristic == "hex", stamp,
            buf.seen, buf.g, buf.parent, buf.pos, buf.order, buf.heap_key, buf.heap_node,
        )  # fmt: skip
    if not compiled:
        _interpreted_s += time.perf_counter() - t0
    order = np.array(buf.order[:nclosed], dtype=np.int64)
    found = nclosed > 0 and order[-1] == t
    return SearchOutcome(_walk_back(hexmap, buf.parent, s, t) if found else None, int(nclosed), int(generated), order)


def _astar(blocked, w, h, steps, s, t, use_hex, stamp, seen, g, parent, pos, order, hkey, hnode):  # type: ignore[no-untyped-def]
    """A* over flat indices; returns (closed count, generated). Closed cells land in ``order``.

    The open list is an indexed binary heap on ``(g + (1+1e-9) h, index)`` with decrease-key: it
    pops cells in the order a heap of tuples with lazy deletion pops their live entries, so the
    expansion order (and the generated count, one per improvement of ``g``) is unchanged.
    """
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
        if u == t:
            break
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
    return nclosed, generated


def _dijkstra(blocked, w, h, steps, s, t, stamp, seen, parent, queue):  # type: ignore[no-untyped-def]
    """Dijkstra for unit costs with a FIFO bucket queue (Dial's algorithm); stops when the goal is expanded.

    A FIFO queue pops nodes in non-decreasing g and, within equal g, in insertion order:
    the expansion order of a heap Dijkstra keyed by (g, insertion), without the log factor.
    Returns (expanded count, generated); the expanded cells are ``queue[:expanded]``.
    """
    head, tail = 0, 1
    queue[0] = s
    seen[s] = stamp
    parent[s] = -1
    while head < tail:
        u = queue[head]
        head += 1
        if u == t:
            break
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
    return head, tail


def _walk_back(hexmap: HexMap, parent: npt.NDArray[np.int64], s: int, t: int) -> list[Offset]:
    chain = [t]
    u = t
    while u != s:
        u = int(parent[u])
        chain.append(u)
    return list(reversed(hexmap.cells(chain)))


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
