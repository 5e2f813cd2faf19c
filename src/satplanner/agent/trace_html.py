"""A trial trace as one self-contained interactive HTML page (``satplanner view TRACE --out trace.html``).

The page needs no server and no network: the trace's data is embedded as JSON, the map is drawn
as inline SVG by a few lines of inline JavaScript, and the styles are inline too. A slider and step
buttons (or the arrow keys) move through the turns; each shows, like the Fig. 5-like panels of
:mod:`satplanner.agent.trace_render`, the hidden map faintly, the cells shown to the reasoner so far,
the obstacles it has been shown, the current observation window (frontier traces in orange), the
path so far and this turn's moves, the robot, start and goal — and beside the map the turn's
window size and mode, the window change for the next turn with its reason, who decided, every
proposal with Self-Check's verdicts, and for LLM turns the prompt and the answer (collapsed).
"""

from __future__ import annotations

import html
import json
from importlib.resources import files
from pathlib import Path
from typing import Any

from satplanner.errors import InputError

from .trace import TraceView

TEMPLATE = "trace_view.html"
"""The page (HTML, CSS and JavaScript, beside this module) with ``__TITLE__`` and ``__DATA__`` to fill in."""


def _llm(attempt: dict[str, Any]) -> dict[str, Any] | None:
    """The model call behind a proposal (from its decision or, for an unreadable answer, the attempt)."""
    decision = attempt.get("decision") or {}
    llm = (decision.get("extra") or {}).get("llm") or (attempt.get("extra") or {}).get("llm")
    if not llm:
        return None
    return {
        "prompt": llm.get("prompt", ""),
        "answer": llm.get("answer", ""),
        "reasoning": llm.get("reasoning") or "",
        "latency_s": llm.get("latency_s"),
        "tokens": llm.get("completion_tokens"),
        "cached": bool(llm.get("cached")),
    }


def _attempt(attempt: dict[str, Any]) -> dict[str, Any]:
    decision = attempt.get("decision") or {}
    return {
        "reasoner": attempt.get("reasoner", ""),
        "verdicts": [[v["check"], v["reason"]] for v in attempt.get("verdicts", [])],
        "rationale": decision.get("rationale", ""),
        "window_reason": (decision.get("window") or {}).get("reason", ""),
        "moves": decision.get("moves", []),
        "unreachable": decision.get("unreachable"),
        "llm": _llm(attempt),
    }


def trace_payload(view: TraceView) -> dict[str, Any]:
    """What the page needs, turn by turn (compact JSON: the page recomputes the cumulative state)."""
    changes = {c["turn"]: c for c in ((view.result or {}).get("window") or {}).get("changes_log", [])}
    turns = []
    steps = 0
    for rec in view.turns:
        window = rec["window"]
        frontier = window.get("frontier") or {}
        before = steps
        steps += sum(1 for m in rec["moves"] if m["ok"])
        change = changes.get(rec["turn"])
        turns.append(
            {
                "turn": rec["turn"],
                "position": rec["position"],
                "size": window["size"],
                "mode": window["mode"],
                "cells": window["cells"],
                "traces": [t["cells"] for t in frontier.get("traces", [])],
                "moves": [[*m["target"], bool(m["ok"])] for m in rec["moves"]],
                "steps_before": before,
                "steps_after": steps,
                "next": rec.get("next_window"),
                "change": None if change is None else {"from": change["from"], "to": change["to"],
                                                       "reason": change["reason"]},
                "decided_by": rec.get("decided_by", ""),
                "fell_back": bool(rec.get("fell_back")),
                "attempts": [_attempt(a) for a in rec["attempts"]],
                "decide_s": (rec.get("timing") or {}).get("decide_s"),
            }
        )  # fmt: skip
    result = view.result
    return {
        "name": view.header["map"].get("name", ""),
        "width": view.hexmap.width,
        "height": view.hexmap.height,
        "blocked": ["".join("1" if b else "0" for b in row) for row in view.hexmap.blocked],
        "start": list(view.start),
        "goal": list(view.goal),
        "reasoner": view.header.get("reasoner", ""),
        "is_llm": bool(view.header.get("is_llm")),
        "result": None
        if result is None
        else {
            "success": result.get("success"),
            "moves": result.get("moves"),
            "failure_reason": result.get("failure_reason"),
            "search_space": result.get("search_space"),
        },
        "turns": turns,
    }


def embed_json(data: Any) -> str:
    """``data`` as JSON that cannot end or change the ``<script>`` element holding it.

    Every ``<``, ``>`` and ``&`` is written as a ``\\u`` escape (they occur only inside strings), so
    no text — ``</script>``, or ``<!--<script>``, after which the browser would read the rest of
    the page as script — is markup, and JSON.parse gives back the same strings. A number that
    is not finite (JSON.parse refuses NaN) raises ValueError.
    """
    text = json.dumps(data, separators=(",", ":"), allow_nan=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def write_trace_html(trace: str | Path, out: str | Path) -> Path:
    """Write the interactive page of ``trace`` to ``out`` (.html)."""
    out_path = Path(out)
    if out_path.suffix.lower() not in (".html", ".htm"):
        raise InputError(f"--out must end in .html, got {out_path.name!r}")
    view = TraceView(trace)
    try:
        data = embed_json(trace_payload(view))
    except ValueError:
        raise InputError("the trace holds a number that is not finite (NaN or infinity)", trace) from None
    title = f"SATPlanner trace: {view.header['map'].get('name') or Path(trace).name}"
    template = files("satplanner.agent").joinpath(TEMPLATE).read_text(encoding="utf-8")
    page = template.replace("__TITLE__", html.escape(title)).replace("__DATA__", data)
    try:
        out_path.write_text(page, encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot write the page: {exc.strerror}", out_path) from None
    return out_path
