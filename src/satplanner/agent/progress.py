"""Per-turn progress lines for trials that wait on a model: turn, window, moves, seconds per call.

An LLM turn can take many seconds (a local 7B model: over a minute), so a trial of a dozen turns
is a long silence. The agent reports each turn of an LLM reasoner on the ``satplanner.progress``
logger at INFO; nothing listens by default. The command line attaches :func:`stderr_lines` while
it waits (``plan``, and ``bench`` for LLM-bound planners), so the lines go to stderr and never mix
into ``--json`` output.
"""

from __future__ import annotations

import logging
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # type hints only: plan and bench import this module for every planner
    from satplanner.agent.selfcheck import Attempt
    from satplanner.agent.window import ObservationWindow

LOGGER = logging.getLogger("satplanner.progress")


def model_latencies(attempts: Sequence[Attempt]) -> list[float]:
    """Seconds of each model call (not answered from the cache) among a turn's proposals, in order."""
    out = []
    for a in attempts:
        llm = (a.decision.extra if a.decision is not None else {}).get("llm") or a.extra.get("llm")
        if llm and not llm.get("cached"):
            out.append(float(llm.get("latency_s") or 0.0))
    return out


def turn_line(label: str, turn: int, mode: str, size: int, moves: int, latencies: list[float], turn_s: float) -> str:
    """One progress line, e.g.
    ``(1, 26)->(16, 29) turn 4: window disc 1, 5 moves so far, 1 model call, 3.2 s/call, turn 3.3 s``."""
    calls = len(latencies)
    per_call = f", {sum(latencies) / calls:.1f} s/call" if calls else ""
    return (
        f"{label} turn {turn}: window {mode} {size}, {moves} move{'s' if moves != 1 else ''} so far, "
        f"{calls} model call{'s' if calls != 1 else ''}{per_call}, turn {turn_s:.1f} s"
    )


def report_turn(
    label: str, turn: int, window: ObservationWindow, moves: int, attempts: Sequence[Attempt], turn_s: float
) -> None:
    """Log one LLM turn (cheap when nobody listens: the line is built only when INFO is enabled)."""
    if LOGGER.isEnabledFor(logging.INFO):
        LOGGER.info(turn_line(label, turn, window.mode, window.size, moves, model_latencies(attempts), turn_s))


@contextmanager
def stderr_lines() -> Iterator[None]:
    """While inside, per-turn progress lines go to stderr as plain text."""
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(message)s"))
    previous = LOGGER.level, LOGGER.propagate
    LOGGER.addHandler(handler)
    LOGGER.setLevel(logging.INFO)
    LOGGER.propagate = False
    try:
        yield
    finally:
        LOGGER.removeHandler(handler)
        LOGGER.setLevel(previous[0])
        LOGGER.propagate = previous[1]
