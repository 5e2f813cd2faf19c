"""Best-first graph search on the hex grid: the engine under A*, Dijkstra and BFS.

Written by hand rather than taken from networkx because the hot loop must run on flat
integer indices over a precomputed neighbour table (see :class:`~satplanner.hexmap.HexMap`);
``scripts/bench_search.py`` measures the gain against networkx on the same graph.

Tie-breaking (deterministic, documented): the open list is ordered by ``(f, h, seq)`` —
lowest f first, then lowest h (the deeper node, which finishes ties faster), then
insertion order. Nodes are never re-opened: the heuristics used are consistent.
"""

from __future__ import annotations

import heapq
from collections import deque
from dataclasses import dataclass

import numpy as np

from satplanner.hexgrid import SQRT3, Offset
from satplanner.hexmap import HexMap


@dataclass
class SearchOutcome:
    """Result of one search: the path (odd-r offset cells), expanded and generated counts."""

    path: list[Offset] | None
    expanded: int
    generated: int
    closed: list[int]
    """Flat indices of the expanded cells, in expansion order (for drawing)."""


def euclidean_heuristic(hexmap: HexMap, goal: Offset) -> list[float]:
    """Per flat index, the Euclidean distance between cell centres and the goal (Eq. 2)."""
    h, w = hexmap.height, hexmap.width
    ys, xs = np.mgrid[0:h, 0:w]
    cx = xs + 0.5 * (ys & 1)
    cy = ys * (SQRT3 / 2.0)
    gx, gy = goal[0] + 0.5 * (goal[1] & 1), goal[1] * (SQRT3 / 2.0)
    dist: list[float] = np.hypot(cx - gx, cy - gy).ravel().tolist()
    return dist


def hex_heuristic(hexmap: HexMap, goal: Offset) -> list[int]:
    """Per flat index, the exact obstacle-free hex distance to the goal (tight and consistent)."""
    h, w = hexmap.height, hexmap.width
    ys, xs = np.mgrid[0:h, 0:w]
    q = xs - (ys - (ys & 1)) // 2
    gq = goal[0] - (goal[1] - (goal[1] & 1)) // 2
    dq, dr = q - gq, ys - goal[1]
    dist: list[int] = ((np.abs(dq) + np.abs(dr) + np.abs(dq + dr)) // 2).ravel().tolist()
    return dist


def best_first(hexmap: HexMap, start: Offset, goal: Offset, heuristic: list[float] | list[int] | None) -> SearchOutcome:
    """A* with the given per-index heuristic (``None`` = Dijkstra); unit move costs."""
    nbrs = hexmap.neighbor_lists
    s, t = hexmap.index(start), hexmap.index(goal)
    n = hexmap.width * hexmap.height
    g = [-1] * n
    parent = [-1] * n
    closed_flag = bytearray(n)
    closed: list[int] = []
    hv = heuristic
    h0 = hv[s] if hv is not None else 0
    g[s] = 0
    heap: list[tuple[float, float, int, int]] = [(h0, h0, 0, s)]
    seq = 1
    push, pop = heapq.heappush, heapq.heappop
    while heap:
        _, _, _, u = pop(heap)
        if closed_flag[u]:
            continue
        closed_flag[u] = 1
        closed.append(u)
        if u == t:
            return SearchOutcome(_walk_back(hexmap, parent, t), len(closed), seq, closed)
        gu = g[u] + 1
        for v in nbrs[u]:
            if closed_flag[v] or (g[v] != -1 and g[v] <= gu):
                continue
            g[v] = gu
            parent[v] = u
            hvv = hv[v] if hv is not None else 0
            push(heap, (gu + hvv, hvv, seq, v))
            seq += 1
    return SearchOutcome(None, len(closed), seq, closed)


def _walk_back(hexmap: HexMap, parent: list[int], t: int) -> list[Offset]:
    out = []
    u = t
    while u != -1:
        out.append(hexmap.cell(u))
        u = parent[u]
    out.reverse()
    return out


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
