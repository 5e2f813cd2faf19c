"""The complexity experiment's figure: search space against problem size, log–log, with the fits."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes

from satplanner.bench.complexity import Measurement, PowerFit
from satplanner.bench.figures import planner_colour

_MARKERS = {"sparse-axis": "o", "sparse-30deg": "^", "wall": "s"}
_TITLES = {
    "sparse-axis": "(a) sparse obstacles, goal along a hex axis",
    "sparse-30deg": "(b) sparse obstacles, goal 30° off-axis",
    "wall": "(c) continuous wall, h = 3w",
}


def plot_complexity(measurements: list[Measurement], fits: list[PowerFit], out_stem: Path) -> list[Path]:
    """Three panels (sparse on-axis, sparse off-axis, wall); writes ``out_stem``.png and .svg."""
    planners = list(dict.fromkeys(m.planner for m in measurements))
    colour = {p: planner_colour(p.split(":", 1)[0]) for p in planners}
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8), constrained_layout=True)
    for ax, scenario in zip(axes, ("sparse-axis", "sparse-30deg", "wall"), strict=True):
        against = "h*w" if scenario == "wall" else "L"
        for planner in planners:
            ms = [m for m in measurements if m.scenario == scenario and m.planner == planner and m.success]
            if not ms:
                continue
            xs = np.array([m.h * m.w if scenario == "wall" else m.optimal_length for m in ms], float)
            ys = np.array([m.search_space or np.nan for m in ms], float)
            fit = next((f for f in fits if (f.scenario, f.planner, f.against) == (scenario, planner, against)), None)
            label = planner if fit is None else f"{planner}: p = {fit.exponent:.2f} [{fit.low:.2f}, {fit.high:.2f}]"
            ax.scatter(xs, ys, s=18, marker=_MARKERS[scenario], color=colour[planner], alpha=0.75, label=label)
            if fit is not None:
                grid = np.geomspace(xs.min(), xs.max(), 50)
                ax.plot(grid, fit.prefactor * grid**fit.exponent, "-", color=colour[planner], lw=1.2)
        ax.set_xscale("log")
        ax.set_yscale("log")
        _guides(ax, scenario)
        ax.set_xlabel("wall area h·w (cells)" if scenario == "wall" else "optimal path length L (moves)")
        ax.set_ylabel("search space S (cells)")
        ax.set_title(_TITLES[scenario], fontsize=11)
        ax.grid(True, which="both", lw=0.3, alpha=0.5)
        ax.legend(fontsize=8, loc="upper left", frameon=False)
    paths = []
    for suffix in (".png", ".svg"):
        path = out_stem.with_suffix(suffix)
        fig.savefig(path, dpi=150)
        paths.append(path)
    plt.close(fig)
    return paths


def _guides(ax: Axes, scenario: str) -> None:
    """Dotted reference slopes (1 and 2 against L; 1/2 and 1 against h·w), anchored at the lower left."""
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    slopes = (0.5, 1.0) if scenario == "wall" else (1.0, 2.0)
    grid = np.geomspace(x0, x1, 20)
    for p in slopes:
        ax.plot(grid, y0 * (grid / x0) ** p, ":", color="grey", lw=0.8)
        ax.annotate(f"slope {p:g}", (grid[-6], y0 * (grid[-6] / x0) ** p), fontsize=7, color="grey")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
