"""Hand-made hard maps for tests, demos and the benchmark's sanity checks.

Each function returns a :class:`MapProblem`: a :class:`~satplanner.world.hexmap.HexMap` with a
start and a goal (odd-r offset cells). The maps are built to defeat a particular kind of
planner: local minima for potential fields and greedy agents (``u_trap``, ``comb``),
long detours for windowed observers (``far_gap_wall``, ``spiral``), many branches for
search and sampling (``maze``, ``rooms``), and a goal that cannot be reached at all
(``unreachable``). :data:`HARD_MAPS` lists them by name.
"""

from __future__ import annotations

from collections.abc import Callable
from itertools import pairwise
from typing import NamedTuple

import numpy as np

from satplanner.world.hexgrid import Offset, ring
from satplanner.world.hexmap import HexMap


class MapProblem(NamedTuple):
    """A map with a start and a goal (odd-r offset cells)."""

    hexmap: HexMap
    start: Offset
    goal: Offset


def _grid(width: int, height: int) -> np.ndarray:
    return np.zeros((height, width), dtype=bool)


def _block(grid: np.ndarray, cells: list[Offset]) -> None:
    """Block the odd-r offset ``cells`` that lie on the grid."""
    h, w = grid.shape
    for x, y in cells:
        if 0 <= x < w and 0 <= y < h:
            grid[y, x] = True


def u_trap(size: int = 21) -> MapProblem:
    """A U-shaped cup open towards the start's far side: the goal lies straight behind its bottom.

    A planner that descends the straight-line distance walks into the cup and must back
    out around one of its arms.
    """
    g = _grid(size, size)
    mid = size // 2
    top, bottom, left, right = 3, size - 7, 4, size - 5
    _block(g, [(x, bottom) for x in range(left, right + 1)])
    _block(g, [(left, y) for y in range(top, bottom + 1)])
    _block(g, [(right, y) for y in range(top, bottom + 1)])
    return MapProblem(HexMap(g, "u_trap"), (mid, top + 2), (mid, size - 2))


def comb(size: int = 21, teeth: int = 5) -> MapProblem:
    """A comb of dead-end corridors between the start and the goal; the way round is at the far end."""
    g = _grid(size, size)
    spine = size // 2
    _block(g, [(x, spine) for x in range(0, size - 2)])
    step = max(2, (size - 4) // teeth)
    for k in range(teeth):
        x = 2 + k * step
        _block(g, [(x, y) for y in range(2, spine)])
    return MapProblem(HexMap(g, "comb"), (1, 1), (1, size - 2))


def spiral(size: int = 21) -> MapProblem:
    """A square spiral wall: the start at the centre, the goal in a corner outside; the path winds round every turn.

    The wall is one polyline of rows and columns, inset by two cells per turn, so a
    corridor one row or column wide leads from the outer border to the centre.
    """
    g = _grid(size, size)
    lo, hi = 1, size - 2
    corners = [(lo, lo), (hi, lo), (hi, hi), (lo, hi)]
    while hi - lo > 4:
        lo, hi = lo + 2, hi - 2
        corners += [(lo - 2, lo), (hi, lo), (hi, hi), (lo, hi)]
    for (x0, y0), (x1, y1) in pairwise(corners):
        _block(g, [(x, y) for x in range(min(x0, x1), max(x0, x1) + 1) for y in range(min(y0, y1), max(y0, y1) + 1)])
    c = size // 2
    g[c, c] = False
    return MapProblem(HexMap(g, "spiral"), (c, c), (0, 0))


def far_gap_wall(width: int = 30, height: int = 16) -> MapProblem:
    """A wall across the whole map with a single gap next to one edge, far from the straight line."""
    g = _grid(width, height)
    wall_y = height // 2
    _block(g, [(x, wall_y) for x in range(0, width - 2)])
    return MapProblem(HexMap(g, "far_gap_wall"), (2, 1), (2, height - 2))


def maze(cells: int = 9, seed: int = 0) -> MapProblem:
    """A perfect maze carved on a square lattice drawn on the hex grid, corner to corner.

    Rooms sit at odd ``(x, y)``; carving removes the wall cell between two rooms. On the
    odd-r grid the extra diagonal neighbours only join cells that already share a room,
    so the maze keeps its single route.
    """
    rng = np.random.default_rng(seed)
    n = 2 * cells + 1
    g = np.ones((n, n), dtype=bool)
    stack = [(0, 0)]
    seen = {(0, 0)}
    g[1, 1] = False
    while stack:
        i, j = stack[-1]
        options = [(i + di, j + dj) for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))]
        options = [(a, b) for a, b in options if 0 <= a < cells and 0 <= b < cells and (a, b) not in seen]
        if not options:
            stack.pop()
            continue
        a, b = options[int(rng.integers(len(options)))]
        g[2 * b + 1, 2 * a + 1] = False
        g[b + j + 1, a + i + 1] = False
        seen.add((a, b))
        stack.append((a, b))
    return MapProblem(HexMap(g, "maze"), (1, 1), (n - 2, n - 2))


def rooms(rooms_per_side: int = 4, room: int = 5, seed: int = 0) -> MapProblem:
    """A grid of square rooms joined by one-cell doors at random places on their walls."""
    rng = np.random.default_rng(seed)
    n = rooms_per_side * (room + 1) + 1
    g = np.zeros((n, n), dtype=bool)
    for k in range(rooms_per_side + 1):
        g[k * (room + 1), :] = True
        g[:, k * (room + 1)] = True
    for r in range(rooms_per_side):
        for c in range(rooms_per_side):
            y0, x0 = r * (room + 1), c * (room + 1)
            if c + 1 < rooms_per_side:  # door in the east wall
                g[y0 + 1 + int(rng.integers(room)), x0 + room + 1] = False
            if r + 1 < rooms_per_side:  # door in the south wall
                g[y0 + room + 1, x0 + 1 + int(rng.integers(room))] = False
    return MapProblem(HexMap(g, "rooms"), (1, 1), (n - 2, n - 2))


def unreachable(size: int = 15) -> MapProblem:
    """The goal sealed inside a closed ring of blocked cells: no planner can reach it."""
    g = _grid(size, size)
    goal = (size - 4, size - 4)
    _block(g, ring(goal, 2))
    return MapProblem(HexMap(g, "unreachable"), (1, 1), goal)


HARD_MAPS: dict[str, Callable[[], MapProblem]] = {
    "u_trap": u_trap,
    "comb": comb,
    "spiral": spiral,
    "far_gap_wall": far_gap_wall,
    "maze": maze,
    "rooms": rooms,
    "unreachable": unreachable,
}
"""Every hard map by name, with default sizes."""

REACHABLE_HARD_MAPS: tuple[str, ...] = tuple(n for n in HARD_MAPS if n != "unreachable")
"""The hard maps whose goal can be reached."""
