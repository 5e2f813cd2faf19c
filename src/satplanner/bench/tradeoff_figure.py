"""The trade-off experiment's figure: path length against cells used, both relative to A* on the full map."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
from matplotlib.patches import Rectangle
from matplotlib.ticker import ScalarFormatter

from satplanner.bench.figures import planner_colour, save_both
from satplanner.bench.tradeoff import TARGET_CELLS, TARGET_PATH, TradeoffPoint


def plot_tradeoff(points: list[TradeoffPoint], floor: float | None, out_stem: Path) -> list[Path]:
    """One scatter (x log-scaled): our points filled; the paper's hollow; the default point's target box.

    D* Lite's range sweep and SATPlanner's knob (the look budget; dashed: with cells shown unseen priced above
    one move) are each joined by a line, and D* Lite's
    curve is drawn again at half its cells (dotted): the knob's curve beats D* Lite by a factor of two in
    cells where it lies below that one. ``floor`` (the window-1 footprint of the optimal paths, relative
    to A*) is drawn as a dashed line.
    """
    fig, ax = plt.subplots(figsize=(8.5, 5.6), constrained_layout=True)
    ax.set_xscale("log")
    ours = [p for p in points if p.source == "ours"]
    for planner in dict.fromkeys(p.planner for p in ours):
        series = sorted((p for p in ours if p.planner == planner), key=lambda p: p.cells_ratio)
        colour = planner_colour(planner)
        xs, ys = [p.cells_ratio for p in series], [p.path_ratio for p in series]
        if planner == "dstar-lite":  # one sweep: join it, and draw it again at half its cells
            ax.plot(xs, ys, "-", color=colour, lw=1, alpha=0.6)
            ax.plot([0.5 * x for x in xs], ys, ":", color=colour, lw=1.2, label="dstar-lite at half its cells")
        for priced, style in ((False, "-"), (True, "--")):  # the look budget's curve, and with unseen cells priced
            knob = sorted((p for p in series if p.on_knob and p.priced == priced), key=lambda p: -p.path_ratio)
            if knob:
                xk, yk = [p.cells_ratio for p in knob], [p.path_ratio for p in knob]
                ax.plot(xk, yk, style, color=colour, lw=1, alpha=0.6)
        ax.scatter(xs, ys, s=42, color=colour, zorder=3, label=f"{planner} (ours, this dataset)")
        if planner == "dstar-lite":
            for p in series:
                ax.annotate(p.detail, (p.cells_ratio, p.path_ratio), xytext=(5, 4), textcoords="offset points",
                            fontsize=7.5, color=colour)  # fmt: skip
            continue
        # SATPlanner's points sit close together: label them left and right in turn, without the default range.
        for i, p in enumerate(sorted(series, key=lambda p: -p.path_ratio)):
            left = i % 2 == 0
            ax.annotate(
                p.detail.split(" (")[0], (p.cells_ratio, p.path_ratio), xytext=(-6 if left else 6, 0),
                textcoords="offset points", fontsize=7, color=colour, ha="right" if left else "left", va="center",
            )  # fmt: skip
    for p in (p for p in points if p.source == "paper"):
        ax.scatter([p.cells_ratio], [p.path_ratio], s=60, facecolors="none", edgecolors="black", zorder=3)
        ax.annotate(f"{p.label} ({p.detail})", (p.cells_ratio, p.path_ratio), xytext=(6, -11),
                    textcoords="offset points", fontsize=7.5)  # fmt: skip
    x0 = min(0.3, *(p.cells_ratio * 0.8 for p in points))
    ax.add_patch(Rectangle((x0, 0.995), TARGET_CELLS - x0, TARGET_PATH - 0.995, color="tab:green", alpha=0.15, lw=0))
    target = f"target box of the default point\n(≤ {TARGET_CELLS} × cells, ≤ {TARGET_PATH} × path)"
    ax.annotate(target, (x0 * 1.02, 1.0), fontsize=7.5, color="darkgreen", va="bottom")
    ax.axhline(1.0, color="grey", lw=0.8, ls=":")
    if floor is not None:
        ax.axvline(floor, color="tab:green", lw=0.9, ls="--")
        ax.annotate(f"window-1 footprint of the\noptimal paths: {floor:.3f}", (floor, 1.12), xytext=(4, 0),
                    textcoords="offset points", fontsize=7.5, color="darkgreen")  # fmt: skip
    ax.set_xlim(x0, max(p.cells_ratio for p in points) * 1.6)
    ax.xaxis.set_major_formatter(ScalarFormatter())
    ax.xaxis.set_minor_formatter(ScalarFormatter())
    ax.tick_params(axis="x", which="minor", labelsize=7)
    ax.set_xlabel("cells used / A*'s search space (SATPlanner: cells shown to the reasoner; D* Lite: cells observed)")
    ax.set_ylabel("path length / A*'s optimal length")
    ax.set_title("What an unknown-map agent pays for information (paired ratios over solved trials)", fontsize=11)
    ax.grid(True, which="both", lw=0.3, alpha=0.5)
    ax.legend(fontsize=8, loc="upper right", frameon=False)
    return save_both(fig, out_stem)
