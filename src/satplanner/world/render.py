"""Drawing hex maps, paths and searched cells with matplotlib (real pointy-top hexagons).

All cells are drawn at once as one ``PolyCollection`` built from vectorised vertex
arrays, so a 200×200 map (40,000 hexagons) renders in about a second. Coordinates are
odd-r offset cells; the picture uses :func:`satplanner.world.hexgrid.center` (unit spacing
between neighbouring centres) with rows growing downwards, as in the map file.

The module never picks a matplotlib backend: :func:`render_problem` draws on a bare ``Figure`` (saved
without one), and the ``draw_*`` helpers take any ``Axes``, so in a notebook they draw inline.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure

from satplanner.world.hexgrid import SQRT3, Offset
from satplanner.world.hexmap import HexMap

if TYPE_CHECKING:
    from matplotlib.axes import Axes


class DrawnPath(Protocol):
    """What :func:`render_problem` draws of a planner's result (a ``PlanResult`` has these fields)."""

    planner: str
    success: bool
    path: list[Offset]
    explored: Sequence[Offset]

    @property
    def path_length(self) -> int | None: ...


PALETTE = ("#d62728", "#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22")
"""Colours for planners' paths, in order (colour-blind-friendly tab10 subset)."""
_CORNER_ANGLES = np.deg2rad(30.0 + 60.0 * np.arange(6))
_CORNERS = np.stack([np.cos(_CORNER_ANGLES), np.sin(_CORNER_ANGLES)], axis=1) / SQRT3


def centers(cells: Sequence[Offset] | np.ndarray) -> np.ndarray:
    """``(n, 2)`` Euclidean centres of odd-r offset cells (vectorised :func:`hexgrid.center`)."""
    arr = np.asarray(cells, dtype=np.float64).reshape(-1, 2)
    x, y = arr[:, 0], arr[:, 1]
    return np.stack([x + 0.5 * (y.astype(np.int64) & 1), y * (SQRT3 / 2.0)], axis=1)


def hex_polygons(cells: Sequence[Offset] | np.ndarray) -> np.ndarray:
    """``(n, 6, 2)`` corner coordinates of the hexagons of odd-r offset cells."""
    return centers(cells)[:, None, :] + _CORNERS[None, :, :]


def draw_cells(ax: Axes, cells: Sequence[Offset] | np.ndarray, **style: object) -> PolyCollection:
    """Fill the hexagons of ``cells`` on ``ax`` (style: facecolor, edgecolor, alpha, label...)."""
    style.setdefault("linewidths", 0.3)
    coll = PolyCollection(hex_polygons(cells), **style)  # type: ignore[arg-type]
    ax.add_collection(coll)
    return coll


def cell_axes(ax: Axes, width: int, height: int, fontsize: float = 7.0) -> None:
    """Label the axes in cells: columns ``x`` along the bottom, rows ``y`` down the side (about 8 ticks each)."""
    step_x = max(1, math.ceil(width / 8 / 5) * 5) if width > 10 else 1
    step_y = max(1, math.ceil(height / 8 / 5) * 5) if height > 10 else 1
    xs = np.arange(0, width, step_x)
    ys = np.arange(0, height, step_y)
    ax.set_xticks(xs, [str(x) for x in xs], fontsize=fontsize)
    ax.set_yticks(ys * (SQRT3 / 2.0), [str(y) for y in ys], fontsize=fontsize)
    ax.tick_params(length=2, pad=1)
    ax.set_xlabel("x (column)", fontsize=fontsize, labelpad=1)
    ax.set_ylabel("y (row)", fontsize=fontsize, labelpad=1)


def draw_map(ax: Axes, hexmap: HexMap, grid_lines: bool | None = None) -> None:
    """Obstacles in black; free cells outlined when the map is small enough to read them; axes in cells."""
    ys, xs = np.nonzero(hexmap.blocked)
    if grid_lines is None:
        grid_lines = hexmap.width * hexmap.height <= 80 * 80
    if grid_lines:
        fys, fxs = np.nonzero(~hexmap.blocked)
        draw_cells(ax, np.stack([fxs, fys], axis=1), facecolor="white", edgecolor="#d0d0d0")
    draw_cells(ax, np.stack([xs, ys], axis=1), facecolor="#202020", edgecolor="#202020", label="obstacle")
    ax.set_xlim(-1.0, hexmap.width + 0.5)
    ax.set_ylim(hexmap.height * SQRT3 / 2.0 + 0.5, -1.0)
    ax.set_aspect("equal")
    cell_axes(ax, hexmap.width, hexmap.height)


def offset_line(points: np.ndarray, offset: float) -> np.ndarray:
    """``points`` shifted sideways by ``offset`` (left of the direction of travel), so paths that share
    cells run side by side instead of hiding each other; the normal at a vertex averages its two segments."""
    if offset == 0.0 or len(points) < 2:
        return points
    tangent = np.gradient(points, axis=0)
    norm = np.linalg.norm(tangent, axis=1, keepdims=True)
    tangent = tangent / np.where(norm > 0, norm, 1.0)
    normal = np.stack([tangent[:, 1], -tangent[:, 0]], axis=1)  # rows grow downwards: (ty, -tx) is on the left
    shifted: np.ndarray = points + offset * normal
    return shifted


def path_offsets(n: int, spacing: float = 0.12) -> list[float]:
    """Sideways offsets (cell units) for ``n`` paths drawn together, centred on the cell centres."""
    return [(i - (n - 1) / 2) * spacing for i in range(n)]


def draw_path(
    ax: Axes, path: Sequence[Offset], color: str, label: str | None = None, width: float = 2.0, offset: float = 0.0
) -> None:
    """A path as a polyline through cell centres (``offset`` cells to the side, see :func:`offset_line`)."""
    if not path:
        return
    pts = offset_line(centers(path), offset)
    ax.plot(pts[:, 0], pts[:, 1], "-", color=color, lw=width, label=label, solid_capstyle="round", zorder=4)


def draw_endpoints(ax: Axes, start: Offset, goal: Offset) -> None:
    """Start (green circle) and goal (red star) markers."""
    (sx, sy), (gx, gy) = centers([start, goal])
    ax.plot(sx, sy, "o", ms=9, color="#2ca02c", mec="black", label="start", zorder=5)
    ax.plot(gx, gy, "*", ms=14, color="#d62728", mec="black", label="goal", zorder=5)


def render_problem(
    hexmap: HexMap,
    start: Offset | None,
    goal: Offset | None,
    results: Sequence[DrawnPath],
    out: str | Path,
    shade: str | None = None,
    title: str | None = None,
) -> Path:
    """Draw the map, each result's path in its own colour, and ``shade``'s explored cells; save to ``out``.

    Paths run side by side (:func:`path_offsets`), so planners that found the same path stay visible.
    Only the free explored cells are shaded: an obstacle stays black (the count in the legend is all
    of them). With no start and goal, only the map is drawn.
    """
    scale = max(hexmap.width, hexmap.height * SQRT3 / 2) / 40.0
    side = max(6.0, 8.0 * min(scale, 3.0))
    fig = Figure(figsize=(side, side))
    ax = fig.subplots()
    draw_map(ax, hexmap)
    for result in results:
        if shade is not None and result.planner == shade and result.explored:
            label = f"explored by {shade} ({len(result.explored)})"
            free = [c for c in result.explored if not hexmap.blocked[c[1], c[0]]]
            draw_cells(ax, free, facecolor="#ffd54f", edgecolor="#e0b000", alpha=0.55, label=label)
    for i, (result, offset) in enumerate(zip(results, path_offsets(len(results)), strict=True)):
        length = f"{result.path_length} moves" if result.success else "failed"
        draw_path(ax, result.path, PALETTE[i % len(PALETTE)], f"{result.planner} ({length})", 2.0, offset)
    name = f"{hexmap.name or 'map'} {hexmap.width}x{hexmap.height}"
    if start is not None and goal is not None:
        draw_endpoints(ax, start, goal)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=9, frameon=False)
        name += f": {start} -> {goal}"
    ax.set_title(title or name)
    out_path = Path(out)
    fig.savefig(out_path, dpi=120, bbox_inches="tight")
    return out_path
