"""Map figures: obstacles stay black under shading, shared paths run side by side, axes are in cells."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import PolyCollection

from satplanner.world.hexgrid import SQRT3, Offset
from satplanner.world.hexmap import HexMap
from satplanner.world.render import centers, draw_map, offset_line, path_offsets, render_problem


@dataclass
class Drawn:
    planner: str
    path: list[Offset]
    explored: list[Offset] = field(default_factory=list)
    success: bool = True

    @property
    def path_length(self) -> int:
        return len(self.path) - 1


def test_offsets_move_a_path_sideways_by_the_amount_and_keep_its_shape() -> None:
    pts = centers([(0, 0), (1, 0), (2, 0), (3, 0)])
    up = offset_line(pts, 0.2)
    np.testing.assert_allclose(up[:, 0], pts[:, 0])
    np.testing.assert_allclose(up[:, 1], pts[:, 1] - 0.2)  # rows grow downwards: left of east is up
    bent = centers([(0, 0), (1, 0), (1, 1), (1, 2)])
    gap = np.linalg.norm(offset_line(bent, 0.1) - bent, axis=1)
    np.testing.assert_allclose(gap, 0.1)
    assert path_offsets(3) == [-0.12, 0.0, 0.12] and path_offsets(1) == [0.0]


def test_shading_leaves_obstacles_black_and_every_path_visible(tmp_path: Path, monkeypatch) -> None:
    hexmap = HexMap(np.zeros((6, 8), dtype=bool)).with_blocked([(3, 2)])
    path = [(0, 2), (1, 2), (2, 1), (3, 1), (4, 2)]
    explored = [(x, y) for y in range(6) for x in range(8)]  # every cell, the obstacle too
    drawn: list = []
    monkeypatch.setattr(plt.Figure, "savefig", lambda fig, *a, **k: drawn.append(fig))
    render_problem(hexmap, (0, 2), (4, 2), [Drawn("a", path, explored), Drawn("b", path)], tmp_path / "x.png", "a")
    ax = drawn[0].axes[0]
    shaded = [c for c in ax.collections if isinstance(c, PolyCollection) and str(c.get_label()).startswith("explored")]
    assert len(shaded) == 1 and len(shaded[0].get_paths()) == len(explored) - 1  # not the obstacle
    assert "explored by a (48)" in [t.get_text() for t in ax.get_legend().get_texts()]
    a, b = (line.get_xydata() for line in ax.get_lines()[:2])
    assert np.linalg.norm(a - b, axis=1).min() > 0.1  # the same path twice, side by side


def test_map_axes_are_labelled_in_cells() -> None:
    fig, ax = plt.subplots()
    draw_map(ax, HexMap(np.zeros((39, 39), dtype=bool)))
    assert [t.get_text() for t in ax.get_xticklabels()] == ["0", "5", "10", "15", "20", "25", "30", "35"]
    np.testing.assert_allclose(ax.get_yticks()[:2], [0.0, 5 * SQRT3 / 2])
    assert ax.get_xlabel() == "x (column)" and ax.get_ylabel() == "y (row)"
    plt.close(fig)
