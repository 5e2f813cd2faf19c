"""Why a planner found no path, as a typed kind beside the human-readable reason.

OMPL's ``PlannerStatus`` is the model: a small closed set of outcomes a program can count
and branch on, while the reason text (``"budget: no path after 2000 iterations"``) stays
for people. Every :class:`~satplanner.planners.base.PlanResult` that failed carries one
:class:`FailureKind`; the results database stores it in its own column and the tables count
failures by it. It lives in the foundation layer because the agent (below the planners)
ends its trials with one too.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum


class FailureKind(StrEnum):
    """The kind of a failed trial; the value is what JSON, CSV and the database hold."""

    UNREACHABLE = "unreachable"
    """The goal cannot be reached: a search exhausted the start's component, or it is cut off on the known map."""
    BUDGET = "budget"
    """An iteration, move or turn budget ran out before the goal."""
    STUCK = "stuck"
    """A local policy stopped making progress toward the goal (a local minimum)."""
    COLLISION = "collision"
    """A move ran into an obstacle."""
    STOPPED = "stopped"
    """The robot could not go on: its link was lost, it safe-stopped, a roll landed on the wrong face."""
    INVALID_PATH = "invalid-path"
    """The returned path failed the independent path check (the benchmark turns a success into this)."""
    SELF_CHECK_EXHAUSTED = "self-check-exhausted"
    """Self-Check rejected every proposal of a turn: the reasoner's retries, and the fallback's if there is one
    (an LLM reasoner's default ``fallback=none`` has none: its trial then fails here)."""
    LLM_UNAVAILABLE = "llm-unavailable"
    """The model's endpoint stayed down; transient: the benchmark does not store such a trial."""
    LLM_REFUSED = "llm-refused"
    """The endpoint refused the request itself (bad model name, bad key, unsupported parameter)."""
    LLM_CALL_LIMIT = "llm-call-limit"
    """An LLM reasoner made its ``max_calls`` model calls in the trial without reaching the goal."""
    REPLAY_MISS = "replay-miss"
    """The replay reasoner was asked for an answer its cache does not hold."""
    UNKNOWN = "unknown"
    """A planner that failed without saying why (a third-party planner that sets no kind)."""
    TIMEOUT = "timeout"
    """The trial outran the benchmark's per-trial wall-time limit (``bench --trial-timeout``) and its worker process
    was stopped; transient: the benchmark does not store such a trial (see :attr:`transient`)."""

    @property
    def transient(self) -> bool:
        """True when the trial's outcome is not the planner's own: it is retried, never stored or counted.

        An LLM outage is the world's. A timeout is the run's: the wall-time limit and the machine's load are not
        part of a stored trial's key, so a stored timeout would stand in every later run, one with a larger limit
        or on an idle machine included, and two machines would store different results for one configuration;
        left unstored, it is reported (exit 1) and the next run retries it, under whatever limit that run has.
        """
        return self in (FailureKind.LLM_UNAVAILABLE, FailureKind.TIMEOUT)


@dataclass(frozen=True)
class Failure:
    """A failed trial's kind and its reason in words (``reason`` names the kind first, as before)."""

    kind: FailureKind
    reason: str


__all__ = ["Failure", "FailureKind"]
