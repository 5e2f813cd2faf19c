"""Drawing a trial trace like the paper's Fig. 5: the step sequence of the agent.

Each panel (or GIF frame) shows one turn: the hidden map faintly, the cells shown to the
reasoner so far (pale), the obstacles it has been shown (black), the current observation
window (blue; frontier traces in orange), the path so far (red), the robot, start and goal.
Panels are chosen evenly over the trial, always including the turns where the window
changed size; ``.gif`` output animates every turn (subsampled to at most ``max_frames``).
Uses the hexagon helpers of :mod:`satplanner.world.render`.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from PIL import Image

from satplanner.errors import InputError
from satplanner.world.hexgrid import SQRT3
from satplanner.world.render import cell_axes, centers, draw_cells, draw_endpoints, draw_path

from .trace import TraceView


def draw_turn(ax: Any, view: TraceView, turn: int) -> None:
    """One Fig. 5-like panel for ``turn`` on ``ax``."""
    hexmap = view.hexmap
    rec = view.turns[turn]
    shown, blocked, path = view.state_at(turn)
    ys, xs = np.nonzero(hexmap.blocked)
    draw_cells(ax, np.stack([xs, ys], axis=1), facecolor="#e4e4e4", edgecolor="#e4e4e4")
    free_shown = sorted(shown - blocked)
    if free_shown:
        draw_cells(ax, free_shown, facecolor="#fff3c4", edgecolor="#e8d48a")
    if blocked:
        draw_cells(ax, sorted(blocked), facecolor="#202020", edgecolor="#202020")
    window = [(x, y) for x, y, _ in rec["window"]["cells"] if (x, y) not in blocked]  # obstacles stay black
    draw_cells(ax, window, facecolor="#4f8fe0", edgecolor="#1f4f9f", alpha=0.45)
    frontier = rec["window"].get("frontier")
    if frontier:
        trace_cells = [tuple(c) for t in frontier["traces"] for c in t["cells"]]
        if trace_cells:
            draw_cells(ax, trace_cells, facecolor="#ff9f3f", edgecolor="#b05f00", alpha=0.7)
    draw_path(ax, path, "#d62728", width=2.5)
    draw_endpoints(ax, view.start, view.goal)
    ((rx, ry),) = centers([tuple(rec["position"])])
    ax.plot(rx, ry, "o", ms=7, color="#1f4f9f", mec="white", zorder=6)
    w = rec["window"]
    decision = rec["attempts"][-1]["decision"] if rec["attempts"] else None
    side = f", side {decision['side']}" if decision and decision.get("side") else ""
    ax.set_title(f"turn {rec['turn']}: {w['mode']} window, size {w['size']}{side}", fontsize=9)
    ax.set_xlim(-1.0, hexmap.width + 0.5)
    ax.set_ylim(hexmap.height * SQRT3 / 2.0 + 0.5, -1.0)
    ax.set_aspect("equal")
    cell_axes(ax, hexmap.width, hexmap.height)


def render_trace(trace: str | Path, out: str | Path, panels: int = 6, max_frames: int = 150) -> Path:
    """Draw ``trace`` to ``out``: step panels (``.png``/``.svg``) or an animated ``.gif``."""
    out_path = Path(out)
    suffix = out_path.suffix.lower()
    if suffix not in (".png", ".svg", ".gif"):
        raise InputError(f"--out must end in .png, .svg or .gif, got {out_path.name!r}")
    view = TraceView(trace)
    if suffix == ".gif":
        return _gif(view, out_path, max_frames)
    turns = view.key_turns(panels)
    cols = min(3, len(turns))
    rows = math.ceil(len(turns) / cols)
    aspect = view.hexmap.height * SQRT3 / 2 / max(view.hexmap.width, 1)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, (4.2 * aspect + 0.5) * rows + 0.6), squeeze=False)
    for ax, turn in zip(axes.ravel(), turns, strict=False):
        draw_turn(ax, view, turn)
    for ax in axes.ravel()[len(turns) :]:
        ax.axis("off")
    fig.suptitle(_title(view), fontsize=10)
    fig.legend(handles=_legend_handles(), loc="lower center", ncol=7, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0.0, 0.05, 1.0, 1.0))
    fig.savefig(out_path, dpi=110)
    plt.close(fig)
    return out_path


def _legend_handles() -> list[Any]:
    """What the colours of :func:`draw_turn` mean, for the figure's shared legend."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    return [
        Patch(facecolor="#4f8fe0", edgecolor="#1f4f9f", alpha=0.45, label="this turn's window"),
        Patch(facecolor="#ff9f3f", edgecolor="#b05f00", alpha=0.7, label="frontier traces"),
        Patch(facecolor="#fff3c4", edgecolor="#e8d48a", label="free cells shown so far"),
        Patch(facecolor="#202020", label="obstacles shown so far"),
        Patch(facecolor="#e4e4e4", label="obstacles never shown"),
        Line2D([], [], color="#d62728", lw=2.5, label="path so far"),
        Line2D([], [], marker="o", color="#1f4f9f", mec="white", lw=0, label="robot"),
    ]


def _title(view: TraceView) -> str:
    res = view.result
    reasoner = view.header["reasoner"] + " " + _decided_by(view.header, res)
    if res is None:
        outcome = "unfinished"
    elif res["success"]:
        outcome = f"reached the goal in {len(res['path']) - 1} moves, search space {res['search_space']}"
    else:
        outcome = f"failed: {res['failure_reason']}"
    return f"{view.hexmap.name or 'map'}: {view.start} -> {view.goal}, reasoner {reasoner}; {outcome}"


def _decided_by(header: dict[str, Any], result: dict[str, Any] | None) -> str:
    """What decided the trial, from the result's attribution: "(model 40%, rule fallback 60% of decisions)"."""
    if not header.get("is_llm"):
        return "(deterministic, not an LLM)"
    attribution = (result or {}).get("attribution")
    if not attribution:
        return "(LLM; unfinished)"
    counts = attribution["decisions"]
    total = sum(counts.values()) or 1
    words = {
        "model_first": "model",
        "model_feedback": "model after feedback",
        "rule_fast": "rule fast turns",
        "rule_fallback": "rule fallback",
    }
    parts = [f"{word} {100 * counts[key] / total:.0f}%" for key, word in words.items() if counts.get(key)]
    return "(" + (", ".join(parts) or "no decision") + " of decisions)"


def _gif(view: TraceView, out: Path, max_frames: int) -> Path:
    n = len(view.turns)
    step = max(1, math.ceil(n / max_frames))
    frames = []
    aspect = view.hexmap.height * SQRT3 / 2 / max(view.hexmap.width, 1)
    for turn in [*range(0, n, step), n - 1] if (n - 1) % step else range(0, n, step):
        fig, ax = plt.subplots(figsize=(5.0, 5.0 * aspect + 0.4))
        draw_turn(ax, view, turn)
        fig.tight_layout()
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=80)
        plt.close(fig)
        buf.seek(0)
        frames.append(Image.open(buf).convert("P", palette=Image.Palette.ADAPTIVE))
    frames[0].save(out, save_all=True, append_images=frames[1:], duration=250, loop=0)
    return out
