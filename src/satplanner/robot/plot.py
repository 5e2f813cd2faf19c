"""Drawing a rolled path: hex cells on the ground, the kinematic prediction and the robot's trace.

The simulated counterpart of the paper's Fig. 5: the path as hexagons and a polyline through
their centres, the Controller's predicted centre track, and the simulated robot's centre.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt
from matplotlib.patches import RegularPolygon

from satplanner.robot.simulation import SimulationResult


def plot_simulation(result: SimulationResult, out: Path, cell_size: float, heading: float) -> None:
    """Write the figure of ``result`` to ``out`` (.png or .svg); cells drawn ``cell_size`` m apart."""
    fig, ax = plt.subplots(figsize=(7, 6))
    radius = cell_size / math.sqrt(3)
    for x, y in result.path_xy:
        # pointy-top hexagon turned with the mapping's heading
        ax.add_patch(
            RegularPolygon((x, y), 6, radius=radius, orientation=heading, facecolor="#eef3fb", edgecolor="#9db3d6")
        )
    px, py = result.path_xy[:, 0], result.path_xy[:, 1]
    ax.plot(px, py, "o-", color="#2b5ea7", lw=1.5, ms=4, label="hex path")
    ax.plot(result.predicted[:, 0], result.predicted[:, 1], "-", color="#e07b00", lw=1.5, label="kinematic prediction")
    if len(result.trace):
        ax.plot(result.trace[:, 1], result.trace[:, 2], "--", color="#1a9850", lw=1.2, label=f"{result.backend} robot")
    ax.plot(px[0], py[0], "s", color="black", ms=8, label="start")
    ax.plot(px[-1], py[-1], "*", color="crimson", ms=12, label="goal")
    m = result.metrics
    ax.set_title(
        f"{m['moves_done']}/{m['moves_requested']} moves, {m['rolls_per_move'] or 0:.1f} rolls/move, "
        f"deviation mean {m['mean_deviation'] or 0:.3f} / max {m['max_deviation'] or 0:.3f} L",
        fontsize=10,
    )
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, east)")
    ax.set_ylabel("y (m, north)")
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
