"""Self-Check (paper, Section IV-B): verify a decision before anything is executed.

The paper describes it as "semantic verification of the chain of thought" from two perspectives,
path topology and obstacle locations. What is checked here, precisely, is the *decision* and the
*claims an answer makes* (the obstacle cells it says it relies on, a declaration that the goal is
unreachable) against what the agent was shown — not the free-text rationale: a model's reasoning
is kept in the trace, never parsed for facts, so a wrong sentence with a right move passes and a
right sentence with a wrong move does not.

Two families of checks, as in the paper, plus the plumbing ones a real model needs:

* **path topology** — every move goes to a neighbour of the previous cell (the first to a
  neighbour of the robot), on the map, so the executed path never breaks;
* **obstacles** — every move's target is shown free in the window (never a known obstacle,
  never an unseen cell), and every obstacle claim agrees with what was shown (window and
  memory): a cell claimed blocked must have been shown blocked, a cell claimed free must
  have been shown free;
* **declarations** — "unreachable" is accepted only when no path exists on the shown
  obstacles even with every unseen cell free; a decision that neither moves nor changes
  the window *in a way the agent allows* (a stall; asking to look along a new plan is a
  change) is rejected — with the window fixed (no AOW) every decision must move, and a
  request beyond the size bound is what the agent will build, not a change;
* **parse** — an answer the reasoner could not turn into a decision
  (:class:`~satplanner.agent.reasoner.ReasonerError`, e.g. malformed JSON from a model).

A reasoner that raises is a rejected proposal too, except :class:`ReasonerUnavailable`
(e.g. an LLM endpoint that stays down), which ends the trial with its reason.

A rejected decision's reasons are fed back to the reasoner (``TurnInput.feedback``) for a
bounded number of retries, with the attempt's number and the first moves already rejected
(``TurnInput.attempt``, ``TurnInput.rejected_moves``: an LLM reasoner takes them out of the
answers its per-turn schema allows, so no retry repeats a request or a rejected move); then
the fallback reasoner (``rule``) decides, or, without a
fallback (an LLM reasoner's ``fallback=none``), the turn has no decision and the trial
ends as ``self-check-exhausted``. Every rejection is counted and kept; an invalid move is
never executed. Every accepted decision is attributed to its source
(:mod:`satplanner.agent.attribution`): the model's first answer, its answer after
feedback, ``hybrid``'s fast ``rule`` turn, or the ``rule`` fallback.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from satplanner.agent.attribution import source_of
from satplanner.agent.knowledge import known_obstacles, optimistic_astar
from satplanner.agent.reasoner import Decision, Reasoner, ReasonerError, ReasonerUnavailable, TurnInput
from satplanner.agent.window import DISC, FRONTIER, ObservationWindow
from satplanner.records import fast_init
from satplanner.sim.sensors import BLOCKED, FREE
from satplanner.world.hexgrid import Offset, direction_between

TOPOLOGY = "topology"
OBSTACLE = "obstacle"
CLAIM = "claim"
DECLARATION = "declaration"
STALL = "stall"
PARSE = "parse"
REASONER_ERROR = "reasoner-error"
CHECKS = (TOPOLOGY, OBSTACLE, CLAIM, DECLARATION, STALL, PARSE, REASONER_ERROR)


@dataclass(frozen=True)
class Verdict:
    """One failed check: which check and why, in words the reasoner is given back."""

    check: str
    reason: str

    def to_dict(self) -> dict[str, str]:
        return {"check": self.check, "reason": self.reason}


@fast_init
@dataclass(frozen=True)
class Attempt:
    """One proposal and its verdicts (empty verdicts = accepted)."""

    reasoner: str
    decision: Decision | None
    verdicts: tuple[Verdict, ...]
    extra: dict[str, Any] = field(default_factory=dict)
    """For a proposal that raised: the exception's JSON-safe ``extra`` (an LLM's prompt and unreadable answer)."""

    @property
    def accepted(self) -> bool:
        return self.decision is not None and not self.verdicts

    def to_dict(self) -> dict[str, Any]:
        return {
            "reasoner": self.reasoner,
            "decision": None if self.decision is None else self.decision.to_dict(),
            "verdicts": [v.to_dict() for v in self.verdicts],
            **({"extra": self.extra} if self.extra else {}),
        }


@fast_init
@dataclass(frozen=True)
class CheckedDecision:
    """The decision to execute (None if even the fallback failed, or there is none) and every attempt."""

    decision: Decision | None
    attempts: tuple[Attempt, ...]
    fell_back: bool
    source: str | None = None
    """Who decided (:mod:`satplanner.agent.attribution`); None without a decision."""
    attempt: int = 0
    """1-based number of the accepted attempt of the reasoner (0: the fallback's or none)."""

    @property
    def rejections(self) -> int:
        return sum(not a.accepted for a in self.attempts)


def verify(decision: Decision, turn: TurnInput) -> tuple[Verdict, ...]:
    """Every check ``decision`` fails for ``turn`` (empty when it passes)."""
    window = turn.window
    out: list[Verdict] = []
    if decision.unreachable is not None:
        if decision.moves:
            out.append(Verdict(DECLARATION, "a decision that declares the goal unreachable must not move"))
        elif optimistic_astar(turn.position, turn.goal, known_obstacles(turn), turn.map_size) is not None:
            out.append(Verdict(DECLARATION, "the goal is not unreachable: a path exists around every obstacle shown"))
        return tuple(out)
    out += _check_moves(decision.moves, turn.position, window, turn.map_size)
    out += _check_claims(decision, turn)
    if not decision.moves and turn.window_fixed:
        out.append(Verdict(STALL, "the decision does not move, and the window is fixed at a size-1 disc here"))
    elif not decision.moves and _same_window(decision, turn):
        out.append(Verdict(STALL, "the decision neither moves nor changes the observation window"))
    return tuple(out)


def _check_moves(
    moves: tuple[Offset, ...], position: Offset, window: ObservationWindow, map_size: tuple[int, int]
) -> list[Verdict]:
    """The first move of ``moves`` that breaks the path, leaves the map or enters a cell not shown free, if any."""
    prev = position
    for i, target in enumerate(moves):
        problem = _move_problem(prev, target, window, map_size)
        if problem is not None:
            check, what = problem
            return [Verdict(check, f"move {i + 1} to {target} {what}")]
        prev = target
    return []


def _move_problem(
    prev: Offset, target: Offset, window: ObservationWindow, map_size: tuple[int, int]
) -> tuple[str, str] | None:
    """Why the move from ``prev`` to ``target`` fails its check (the check, the words), or None when it passes."""
    w, h = map_size
    if direction_between(prev, target) is None:
        return TOPOLOGY, f"is not a neighbour of {prev}: the path would break"
    if not (0 <= target[0] < w and 0 <= target[1] < h):
        return TOPOLOGY, f"leaves the map ({w}x{h})"
    state = window.state(target)
    if state == BLOCKED:
        return OBSTACLE, "enters a known obstacle"
    if state != FREE:
        return OBSTACLE, "enters a cell not shown free in the window"
    return None


def _check_claims(decision: Decision, turn: TurnInput) -> list[Verdict]:
    if not decision.claims:
        return []
    shown_blocked = known_obstacles(turn)
    out = []
    for claim in decision.claims:
        state = turn.window.state(claim.cell)
        if claim.blocked and claim.cell not in shown_blocked:
            seen = "shown free" if state == FREE else "never shown blocked"
            out.append(Verdict(CLAIM, f"claimed obstacle at {claim.cell} is {seen}"))
        elif not claim.blocked and state != FREE:
            seen = "a known obstacle" if claim.cell in shown_blocked else "not shown in the window"
            out.append(Verdict(CLAIM, f"claimed free cell {claim.cell} is {seen}"))
    return out


def _with_feedback(
    turn: TurnInput, reasons: list[str], attempt: int = 1, rejected: tuple[Offset, ...] = ()
) -> TurnInput:
    """``turn`` for proposal number ``attempt``: Self-Check's ``reasons`` once each, in first-seen order (a model
    repeating one mistake is told once), and the first moves already ``rejected``; ``turn`` itself on the first
    attempt (no copy)."""
    if attempt == 1 and not reasons:
        return turn
    return dataclasses.replace(
        turn, feedback=tuple(dict.fromkeys(reasons)), attempt=attempt, rejected_moves=tuple(dict.fromkeys(rejected))
    )


def _same_window(decision: Decision, turn: TurnInput) -> bool:
    """True when the window the agent would build for the request is the current one (sizes clamped to the bound)."""
    window, req = turn.window, decision.window
    size = min(max(req.size, 1), turn.max_window)
    mode = req.mode if req.mode in (DISC, FRONTIER) and not (req.mode == FRONTIER and req.contact is None) else DISC
    contact = window.frontier.contact if window.frontier is not None else None
    if (size, mode, req.contact if mode != DISC else None) != (window.size, window.mode, contact):
        return False
    return not req.plan or req.plan == window.plan  # looking along a new plan is progress; dropping the look is not


@dataclass
class SelfCheck:
    """Verify, feed back, retry, fall back; counts every rejection."""

    max_retries: int = 2
    enabled: bool = True
    rejections: int = 0
    by_check: dict[str, int] = field(default_factory=dict)
    fallbacks: int = 0

    def decide(self, reasoner: Reasoner, turn: TurnInput, fallback: Reasoner | None) -> CheckedDecision:
        """Ask ``reasoner`` (retrying with feedback), then ``fallback``; only a verified decision is returned.

        With the check switched off (ablation) the first proposal is returned unverified.
        Without a fallback (None, or the reasoner itself) a turn whose every attempt was
        rejected has no decision.
        """
        if not self.enabled:
            attempt = self._attempt(reasoner, turn)
            return self._accepted(reasoner, attempt, (attempt,), 1)
        attempts: list[Attempt] = []
        feedback: list[str] = []
        rejected: list[Offset] = []
        for n in range(1, self.max_retries + 2):
            attempt = self._attempt(reasoner, _with_feedback(turn, feedback, n, tuple(rejected)))
            attempts.append(attempt)
            if attempt.accepted:
                return self._accepted(reasoner, attempt, tuple(attempts), n)
            feedback += [v.reason for v in attempt.verdicts]
            if attempt.decision is not None and attempt.decision.moves:
                rejected.append(attempt.decision.moves[0])
        if fallback is not None and fallback is not reasoner:
            self.fallbacks += 1
            attempt = self._attempt(fallback, _with_feedback(turn, feedback, 1, tuple(rejected)))
            attempts.append(attempt)
            if attempt.accepted:
                return CheckedDecision(attempt.decision, tuple(attempts), True, source_of(False, False, 0, True))
            return CheckedDecision(None, tuple(attempts), True)
        return CheckedDecision(None, tuple(attempts), False)

    @staticmethod
    def _accepted(reasoner: Reasoner, attempt: Attempt, attempts: tuple[Attempt, ...], n: int) -> CheckedDecision:
        decision = attempt.decision
        if decision is None:  # unchecked ablation: a proposal that raised
            return CheckedDecision(None, attempts, False)
        return CheckedDecision(decision, attempts, False, source_of(reasoner.is_llm, decision.delegated, n, False), n)

    def _attempt(self, reasoner: Reasoner, turn: TurnInput) -> Attempt:
        try:
            decision = reasoner.decide(turn)
        except ReasonerUnavailable:
            raise
        except ReasonerError as exc:
            attempt = Attempt(reasoner.name, None, (Verdict(exc.check, exc.reason),), exc.extra)
        except Exception as exc:  # a reasoner's failure is a rejected proposal, never a crash of the trial
            verdict = Verdict(REASONER_ERROR, f"{type(exc).__name__}: {exc}")
            extra = getattr(exc, "extra", None)
            attempt = Attempt(reasoner.name, None, (verdict,), dict(extra) if isinstance(extra, dict) else {})
        else:
            attempt = Attempt(reasoner.name, decision, verify(decision, turn) if self.enabled else ())
        if attempt.verdicts:
            self.rejections += 1
            for v in attempt.verdicts:
                self.by_check[v.check] = self.by_check.get(v.check, 0) + 1
        return attempt
