"""The paper's figures, regenerated: a Fig. 4-like comparison panel, a Fig. 5-like step sequence and
the search-space scatter.

* :func:`comparison_panel` — one map, one small multiple per planner: the cells that
  counted toward its search space shaded in its colour, its path drawn on top (a failed
  run's trajectory dashed, when the planner reports it as ``details["executed_path"]``), start
  and goal marked (the paper's Fig. 4 shows A*, RRT*, the RL agent, DWA and SATPlanner this way).
* :func:`step_sequence` — one SATPlanner trial traced and drawn turn by turn, with the
  agent's own trace renderer (:mod:`satplanner.agent.trace_render`).
* :func:`search_space_scatter` — search space against path length, one point per
  successful trial and one colour per planner, over stored trials (every one, or chosen runs'; log–log).

Both draw with the hex helpers of :mod:`satplanner.world.render` and write PNG and SVG.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import ScalarFormatter

from satplanner.bench.specs import PlannerSpec, SpecKey
from satplanner.bench.store import ResultsDB
from satplanner.bench.tables import table1_position
from satplanner.bench.trial import trial_seed
from satplanner.planners.base import PlanResult, Problem
from satplanner.planners.registry import planner_class, planner_names
from satplanner.world.render import centers, draw_cells, draw_endpoints, draw_map, draw_path, path_offsets
from satplanner.world.scenario import Trial


def planner_colour(name: str) -> str:
    """A fixed colour per registered planner (tab10, in Table I order), the same in every figure."""
    names = sorted(planner_names(), key=lambda n: table1_position(n, planner_class(n).family))
    index = names.index(name) if name in names else len(names)
    return str(matplotlib.colors.to_hex(matplotlib.colormaps["tab10"](index % 10)))


def save_both(fig: Figure, stem: Path, dpi: int = 150) -> list[Path]:
    """Save ``fig`` as ``stem``.png and ``stem``.svg and close it."""
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = []
    for suffix in (".png", ".svg"):
        path = stem.with_suffix(suffix)
        fig.savefig(path, dpi=dpi, bbox_inches="tight")
        paths.append(path)
    plt.close(fig)
    return paths


def pick_trial(trials: list[Trial]) -> Trial:
    """A representative trial with a detour: the longest optimal path among trials whose optimal
    length exceeds the obstacle-free hex distance by at least 4 moves, within the 90th percentile
    of lengths (so the picture is not an outlier)."""
    from satplanner.world.hexgrid import distance

    lengths = sorted(t.optimal_length for t in trials)
    cap = lengths[int(0.9 * (len(lengths) - 1))]
    detours = [t for t in trials if t.optimal_length <= cap and t.optimal_length - distance(t.start, t.goal) >= 4]
    pool = detours or trials
    return max(pool, key=lambda t: (t.optimal_length, t.trial_id))


def comparison_panel(trial: Trial, results: list[tuple[str, PlanResult]], stem: Path) -> list[Path]:
    """Fig. 4-like small multiples: every path together, then per planner its searched cells and its path."""
    n = len(results) + 1
    cols = min(4, n)
    rows = math.ceil(n / cols)
    aspect = trial.hexmap.height * 0.866 / trial.hexmap.width
    fig, axes = plt.subplots(
        rows, cols, figsize=(3.6 * cols, (3.6 * aspect + 0.5) * rows + 0.3), squeeze=False, layout="constrained"
    )
    flat = list(axes.flat)
    overview = flat[0]
    draw_map(overview, trial.hexmap, grid_lines=False)
    for (label, result), offset in zip(results, path_offsets(len(results), 0.09), strict=True):
        draw_path(overview, result.path, planner_colour(result.planner), label, 1.3, offset)  # side by side
    draw_endpoints(overview, trial.start, trial.goal)
    overview.set_title("all planners' paths", fontsize=9)
    handles, labels = overview.get_legend_handles_labels()
    if len(flat) > n:  # a free panel: the legend goes there, off the map
        flat[n].legend(handles, labels, loc="center", fontsize=9, frameon=False)
    else:
        overview.legend(handles, labels, fontsize=6, loc="upper left", bbox_to_anchor=(0.0, -0.02), ncols=4)
    for ax, (label, result) in zip(flat[1:], results, strict=False):
        colour = planner_colour(result.planner)
        if result.explored:  # shading first, so obstacles stay black on top of it
            draw_cells(ax, result.explored, facecolor=colour, edgecolor="none", alpha=0.28)
        draw_map(ax, trial.hexmap, grid_lines=False)
        draw_path(ax, result.path, colour, width=2.2)
        tried = result.details.get("executed_path") if not result.success else None
        if tried:  # a failed run's trajectory, when the planner reports it
            pts = centers([(int(x), int(y)) for x, y in tried])
            ax.plot(pts[:, 0], pts[:, 1], "--", color=colour, lw=1.8, zorder=4)
        draw_endpoints(ax, trial.start, trial.goal)
        outcome = f"{result.path_length} moves" if result.success else f"failed: {result.failure_reason or '?'}"
        space = "search space /" if result.search_space is None else f"search space {result.search_space}"
        ax.set_title(f"{label}\n{outcome}, {space}", fontsize=9)
    for ax in flat[n:]:
        ax.set_axis_off()
    fig.suptitle(
        f"{trial.trial_id}: {trial.start} → {trial.goal}, optimal {trial.optimal_length} moves "
        "(shaded: cells counted as search space)",
        fontsize=10,
    )
    return save_both(fig, stem)


def step_sequence(trial: Trial, stem: Path, spec: PlannerSpec, panels: int = 6) -> list[Path]:
    """Trace ``spec`` (a SATPlanner configuration) on ``trial`` and draw the step sequence (PNG and SVG).

    Returns no paths when the planner writes no trace (:attr:`~satplanner.planners.base.Planner.writes_trace`) or
    the agent's trace renderer is not installed.
    """
    try:
        from satplanner.agent.trace_render import render_trace
    except ImportError:
        return []
    planner = spec.build()
    if not planner.writes_trace:
        return []
    stem.parent.mkdir(parents=True, exist_ok=True)
    trace = stem.with_suffix(".jsonl")
    planner.trace_to(trace)
    planner.plan(Problem(trial.hexmap, trial.start, trial.goal, seed=trial_seed(trial.trial_id)))
    return [render_trace(trace, stem.with_suffix(suffix), panels=panels) for suffix in (".png", ".svg")]


def search_space_scatter(db: ResultsDB, pairs: list[tuple[SpecKey, str]], stem: Path) -> list[Path]:
    """Search space against path length, one point per successful stored trial of these (spec key, dataset) pairs.

    Small multiples, one panel per planner spec (its trials on every dataset given) on shared log–log axes: the
    spec's trials in its colour with their binned median, every other spec's trials in light grey behind them.
    """
    by_key: dict[SpecKey, list[dict]] = {}
    for key, dataset in pairs:
        by_key.setdefault(key, []).extend(r for r in db.outcomes(key, dataset) if r["success"] and r["search_space"])
    data = {}
    for key in sorted(by_key, key=lambda k: table1_position(k.spec.name, k.family)):  # the panel's order
        if rows := by_key[key]:
            data[key] = (
                np.array([r["path_length"] for r in rows], float),
                np.array([r["search_space"] for r in rows], float),
            )
    n = max(1, len(data))
    cols = min(4, n)
    rows_n = math.ceil(n / cols)
    fig, axes = plt.subplots(
        rows_n, cols, figsize=(3.4 * cols, 2.9 * rows_n + 0.4), sharex=True, sharey=True, squeeze=False,
        layout="constrained",
    )  # fmt: skip
    every = np.concatenate([np.stack(v, axis=1) for v in data.values()]) if data else np.zeros((0, 2))
    rng = np.random.default_rng(0)
    for ax, (key, (lengths, spaces)) in zip(axes.flat, data.items(), strict=False):
        colour = planner_colour(key.spec.name)
        ax.scatter(every[:, 0], every[:, 1], s=3, color="#cfcfcf", edgecolors="none", rasterized=True)
        jitter = 1.0 + rng.uniform(-0.02, 0.02, len(lengths))  # integer lengths would stack
        ax.scatter(lengths * jitter, spaces, s=5, alpha=0.45, color=colour, edgecolors="none", rasterized=True)
        edges = np.geomspace(lengths.min(), lengths.max() + 1, 9)
        mids, medians = [], []
        for lo, hi in itertools.pairwise(edges):
            inside = (lengths >= lo) & (lengths < hi)
            if inside.sum() >= 5:
                mids.append(math.sqrt(lo * hi))
                medians.append(float(np.median(spaces[inside])))
        ax.plot(mids, medians, "-", color="black", lw=1.2)
        ax.plot(mids, medians, "-", color=colour, lw=0.8)
        ax.set_title(f"{key.label}: median {np.median(spaces):.0f} (n={len(lengths)})", fontsize=9)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.grid(True, which="major", lw=0.3, alpha=0.5)
    for ax in list(axes.flat)[len(data) :]:
        ax.set_axis_off()
    for i, ax in enumerate(list(axes.flat)[: len(data)]):
        if i + cols >= len(data):  # nothing below this panel: it carries the x axis
            ax.set_xlabel("path length (moves)")
            ax.tick_params(labelbottom=True)
            ax.xaxis.set_major_formatter(ScalarFormatter())
    for ax in axes[:, 0]:
        ax.set_ylabel("search space (cells)")
        ax.yaxis.set_major_formatter(ScalarFormatter())
    fig.suptitle(
        f"Search space against path length over {sum(db.dataset_trials(d) for d in {d for _, d in pairs})} trials "
        "(successful trials; line: binned median; grey: all planners)",
        fontsize=10,
    )
    return save_both(fig, stem)
