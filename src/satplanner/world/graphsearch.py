"""Best-first graph search on the hex grid: the engine under A*, Dijkstra and BFS.

Written by hand rather than taken from networkx because the hot loop must run on flat
integer indices over a precomputed neighbour table (see :class:`~satplanner.world.hexmap.HexMap`),
compiled with numba: the same loop in tight pure Python (neighbour lists, heapq) ran only
1.2-2x faster than networkx on 256x256 maps; compiled it is an order of magnitude faster
(``scripts/bench_search.py`` prints the ratio).

Tie-breaking (deterministic, documented): A*'s heap key is ``g + (1 + 1e-9) h``, so f-ties
go to the lower h (the deeper node), then to the lowest flat index. With integer move costs
the tiny weight cannot change the optimal length (weighted A* returns at most
``(1 + 1e-9) C* < C* + 1``). Nodes are never re-opened: both heuristics are consistent.
Dijkstra expands in order of g, then of insertion (first generated, first expanded).
"""

from __future__ import annotations

import heapq
import math
from collections import deque
from dataclasses import dataclass

import numpy as np
from numba import njit

from satplanner.world.hexgrid import Offset
from satplanner.world.hexmap import HexMap

HEURISTICS = ("euclidean", "hex")
"""A*'s heuristics: the paper's Euclidean distance between cell centres (Eq. 2), or the exact
obstacle-free hex distance. Both are admissible and consistent: a move is one unit long."""


@dataclass
class SearchOutcome:
    """Result of one search: the path (odd-r offset cells), expanded and generated counts."""

    path: list[Offset] | None
    expanded: int
    generated: int
    closed: np.ndarray
    """Flat indices of the expanded cells, in expansion order (for drawing)."""


_KERNELS_LOADED = False


def load_kernels() -> None:
    """Load the compiled search kernels (numba's on-disk cache, or a compile on its first run) by
    searching a 2×1 map once: a one-off cost of a few hundred milliseconds per process that a
    planner pays before its first timed search (see :meth:`~satplanner.planners.base.Planner.load`)."""
    global _KERNELS_LOADED
    if not _KERNELS_LOADED:
        tiny = HexMap(np.zeros((1, 2), dtype=bool))
        for heuristic in (None, *HEURISTICS):
            best_first(tiny, (0, 0), (1, 0), heuristic)
        _KERNELS_LOADED = True


def best_first(hexmap: HexMap, start: Offset, goal: Offset, heuristic: str | None) -> SearchOutcome:
    """A* with ``heuristic`` ("euclidean" or "hex"), or Dijkstra when it is None; unit move costs.

    ``start`` and ``goal`` are odd-r offset cells; search space = ``expanded`` (the closed set).
    """
    s, t = hexmap.index(start), hexmap.index(goal)
    if heuristic is None:
        parent, order, generated = _dijkstra_kernel(hexmap.neighbor_table, s, t)
    elif heuristic in HEURISTICS:
        cx, cy = hexmap.center_arrays
        parent, order, generated = _astar_kernel(
            hexmap.neighbor_table, cx, cy, hexmap.axial_q, hexmap.width, s, t, heuristic == "hex"
        )
    else:
        raise ValueError(f"unknown heuristic {heuristic!r}; known: {HEURISTICS}")
    found = len(order) > 0 and order[-1] == t
    return SearchOutcome(_walk_back(hexmap, parent, t) if found else None, len(order), int(generated), order)


@njit(cache=True)
def _astar_kernel(table, cx, cy, q, width, s, t, use_hex):  # type: ignore[no-untyped-def]
    """A* over flat indices (heap of ``(g + (1+1e-9) h, index)``); returns (parent, closed order, generated)."""
    n = table.shape[0]
    g = np.full(n, n, np.int64)
    parent = np.full(n, -1, np.int64)
    closed = np.zeros(n, np.bool_)
    order = np.empty(n, np.int64)
    nclosed = 0
    gx, gy, gq, gr = cx[t], cy[t], q[t], t // width
    weight = 1.0 + 1e-9
    g[s] = 0
    heap = [(0.0, s)]
    generated = 1
    while len(heap) > 0:
        u = heapq.heappop(heap)[1]
        if closed[u]:
            continue
        closed[u] = True
        order[nclosed] = u
        nclosed += 1
        if u == t:
            break
        gu = g[u] + 1
        for k in range(6):
            v = table[u, k]
            if v >= 0 and gu < g[v]:
                g[v] = gu
                parent[v] = u
                if use_hex:
                    dq, dr = q[v] - gq, v // width - gr
                    h = ((abs(dq) + abs(dr) + abs(dq + dr)) // 2) * 1.0
                else:
                    h = math.hypot(cx[v] - gx, cy[v] - gy)
                heapq.heappush(heap, (gu + h * weight, v))
                generated += 1
    return parent, order[:nclosed], generated


@njit(cache=True)
def _dijkstra_kernel(table, s, t):  # type: ignore[no-untyped-def]
    """Dijkstra for unit costs with a FIFO bucket queue (Dial's algorithm); stops when the goal is expanded.

    A FIFO queue pops nodes in non-decreasing g and, within equal g, in insertion order:
    the expansion order of a heap Dijkstra keyed by (g, insertion), without the log factor.
    """
    n = table.shape[0]
    parent = np.full(n, -1, np.int64)
    seen = np.zeros(n, np.bool_)
    queue = np.empty(n, np.int64)
    head, tail = 0, 1
    queue[0] = s
    seen[s] = True
    while head < tail:
        u = queue[head]
        head += 1
        if u == t:
            break
        for k in range(6):
            v = table[u, k]
            if v >= 0 and not seen[v]:
                seen[v] = True
                parent[v] = u
                queue[tail] = v
                tail += 1
    return parent, queue[:head], tail


def _walk_back(hexmap: HexMap, parent: np.ndarray, t: int) -> list[Offset]:
    chain = []
    u = t
    while u != -1:
        chain.append(u)
        u = int(parent[u])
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
