"""One traced turn of an LLM reasoner, drawn: the window on the map beside the prompt and the answer.

``satplanner render --trace T.jsonl --turn N --out turn.png`` draws turn ``N`` the way the
agent's trace renderer draws a step (map, shown cells, window, path), and next to it, for
every proposal of the turn: the observation part of the prompt (o_sensor and any
Self-Check feedback; the system prompt and the memory are the same kind of text every
turn and are summarised by their length), the raw answer, the reasoning content if any,
Self-Check's verdicts, and the call's latency and tokens.
"""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt

from satplanner.agent.trace import TraceView
from satplanner.agent.trace_render import draw_turn
from satplanner.errors import InputError

WIDTH = 96
"""Characters per line of the text panel."""
MAX_LINES = 90


def turn_text(record: dict[str, Any]) -> list[str]:
    """The text panel's lines for one trace turn record."""
    lines: list[str] = []
    for i, attempt in enumerate(record["attempts"], start=1):
        decision = attempt.get("decision") or {}
        llm = (decision.get("extra") or {}).get("llm") or (attempt.get("extra") or {}).get("llm")
        verdicts = "; ".join(f"{v['check']}: {v['reason']}" for v in attempt["verdicts"]) or "accepted"
        lines.append(f"== proposal {i} by {attempt['reasoner']}: {verdicts}")
        if llm is None:
            lines.append("   (no model call: decided by the embedded rule reasoner)")
            continue
        prompt = llm["prompt"]
        cut = prompt.find("OBSERVATION (turn")
        head = prompt[:cut] if cut > 0 else ""
        lines.append(f"-- prompt ({len(prompt)} chars; system prompt and memory: {len(head)} chars, not shown)")
        lines += prompt[cut:].splitlines() if cut > 0 else prompt.splitlines()
        lines.append(f"-- answer ({llm.get('completion_tokens')} tokens, {llm.get('latency_s', 0) * 1000:.0f} ms"
                     f"{', from the cache' if llm.get('cached') else ''})")  # fmt: skip
        lines += llm["answer"].splitlines() or ["(empty)"]
        if llm.get("reasoning"):
            lines.append("-- reasoning content")
            lines += llm["reasoning"].splitlines()
    wrapped = [w for line in lines for w in (textwrap.wrap(line, WIDTH, subsequent_indent="    ") or [""])]
    return wrapped[:MAX_LINES] + ([f"... ({len(wrapped) - MAX_LINES} more lines)"] if len(wrapped) > MAX_LINES else [])


def render_llm_turn(trace: str | Path, turn: int, out: str | Path) -> Path:
    """Draw turn ``turn`` of ``trace`` with its prompts and answers to ``out`` (.png or .svg)."""
    out_path = Path(out)
    if out_path.suffix.lower() not in (".png", ".svg"):
        raise InputError(f"--out must end in .png or .svg with --turn, got {out_path.name!r}")
    view = TraceView(trace)
    if not 0 <= turn < len(view.turns):
        raise InputError(f"--turn {turn}: the trace has turns 0..{len(view.turns) - 1}", trace)
    lines = turn_text(view.turns[turn])
    fig, (ax_map, ax_text) = plt.subplots(
        1, 2, figsize=(15, max(5.0, 0.105 * len(lines) + 1)), gridspec_kw={"width_ratios": [1, 1.5]}
    )
    draw_turn(ax_map, view, turn)
    ax_text.axis("off")
    ax_text.text(0, 1, "\n".join(lines), family="monospace", fontsize=6.5, va="top", ha="left")
    fig.suptitle(f"{view.header['reasoner']}: turn {turn} of {len(view.turns)}", fontsize=10)
    fig.tight_layout()
    fig.savefig(out_path, dpi=110)
    plt.close(fig)
    return out_path
