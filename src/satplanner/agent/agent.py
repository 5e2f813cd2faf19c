"""The SATPlanner agent loop (paper, Fig. 3): Sensors → Memory → window → Reasoning → Self-Check → Controller.

Each turn:

1. **Sensors**: the belief map holds every LiDAR scan so far (free / blocked / unknown).
2. **Adaptive Observation Window**: the window the reasoner asked for is built from the
   belief; its cells join the search space (the union of all windows).
3. **Memory**: the summary, the recent turns and the local memories relevant here.
4. **Reasoning**: the reasoner gets the window, the memory and the goal, and decides.
5. **Self-Check**: the decision is verified; rejected ones are retried with the reason,
   then the fallback ``rule`` reasoner decides (or, without a fallback, the trial ends as
   ``self-check-exhausted``). An invalid move is never executed. Every executed decision is
   attributed to the model or to ``rule`` (:mod:`satplanner.agent.attribution`).
6. **Controller**: the moves go to the executor one at a time; each new scan updates the belief.

The agent is given an :class:`~satplanner.sim.executor.Executor` and the
:class:`~satplanner.sim.executor.NavigationProblem` (start, goal, map size), never the map: the
scans come from wherever the robot really is, and a move that ends elsewhere than intended (slip)
is followed by a new decision from the cell the robot reports (a roll that left the robot where it
was is not a step of the path: :func:`~satplanner.sim.executor.record_arrival`). A move into a cell the belief held
free but the robot found blocked marks that cell blocked (a new obstacle, not a failure); a move
into a cell the agent knew was blocked (possible only without Self-Check) is a collision and ends
the trial, as is a move the executor refused (not a neighbour) or could not carry out (stopped).

The trial ends at the goal, when the goal is declared unreachable (with the reason), or on
a budget (moves, or turns). Ablations: ``memory=False`` gives the reasoner no memory,
``aow=False`` fixes the window at size 1, ``self_check=False`` executes decisions unverified.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import asdict, dataclass, field
from typing import Any

from satplanner.agent.attribution import RULE_FALLBACK, Attribution
from satplanner.agent.memory import (
    DEFAULT_RELEVANCE_THRESHOLD,
    DEFAULT_SUMMARY_INTERVAL,
    DecisionPoint,
    Hypothesis,
    Memory,
    ObstaclePattern,
    TurnRecord,
)
from satplanner.agent.progress import report_turn
from satplanner.agent.reasoner import Decision, Reasoner, ReasonerUnavailable, SummaryRequest, TurnInput
from satplanner.agent.selfcheck import CheckedDecision, SelfCheck
from satplanner.agent.trace import TraceWriter
from satplanner.agent.window import (
    BOUNDARY,
    AdaptiveObservationWindow,
    Frontier,
    ObservationWindow,
    WindowRequest,
)
from satplanner.failure import Failure, FailureKind
from satplanner.sim.executor import Executor, MoveReport, MoveStatus, NavigationProblem, record_arrival
from satplanner.sim.sensors import BLOCKED, BeliefMap
from satplanner.spec import Checked
from satplanner.world.compiled import one_off_seconds
from satplanner.world.hexgrid import Offset


@dataclass(frozen=True)
class AgentConfig(Checked):
    """The agent's switches and bounds; the ``satplanner`` planner's options are these plus its reasoner.

    Ranges are declared beside the fields and checked however the configuration is made (:class:`Checked`).
    """

    memory: bool = True
    """Memory module on (Table II ablation: false)."""
    aow: bool = True
    """Adaptive Observation Window on; false fixes the window at size 1 (Table II ablation)."""
    self_check: bool = True
    """Self-Check verifies every decision; false executes them unverified (Table II ablation)."""
    lidar_range: int = field(default=6, metadata={"min": 1})
    """LiDAR range in cells."""
    max_window: int = field(default=0, metadata={"min": 0})
    """Largest window size; 0 = the LiDAR range."""
    max_steps: int = field(default=0, metadata={"formerly": "step_budget", "min": 0})
    """Moves allowed (turns: this plus 16 × the largest window); 0 = 4 × the number of cells of the map."""
    summary_interval: int = DEFAULT_SUMMARY_INTERVAL
    """Turns between two state summaries written into Memory."""
    relevance_threshold: float = DEFAULT_RELEVANCE_THRESHOLD
    """Smallest relevance of a local memory to be shown to the reasoner."""
    max_retries: int = field(default=2, metadata={"min": 0})
    """Self-Check's retries of a rejected decision before the fallback rule reasoner decides."""

    def window_bound(self) -> int:
        if not self.aow:
            return 1
        return self.max_window if self.max_window > 0 else self.lidar_range

    def move_budget(self, map_size: tuple[int, int]) -> int:
        return self.max_steps if self.max_steps > 0 else 4 * map_size[0] * map_size[1]


@dataclass
class AgentOutcome:
    """What one trial of the agent produced (cells are odd-r offset)."""

    success: bool
    path: list[Offset]
    failure_reason: str | None
    shown: set[Offset]
    """Every cell put in front of the reasoner: the search space."""
    turns: int
    decision_times: list[float]
    window: dict[str, Any]
    self_check: dict[str, Any]
    memory: dict[str, Any]
    reasoner: dict[str, Any] = field(default_factory=dict)
    attribution: Attribution = field(default_factory=Attribution)
    """Who decided each executed decision (the model, ``hybrid``'s fast ``rule``, the ``rule`` fallback)."""
    failure_kind: FailureKind | None = None

    def details(self) -> dict[str, Any]:
        """JSON-safe statistics for ``PlanResult.details``."""
        times = self.decision_times
        return {
            "turns": self.turns,
            "moves": len(self.path) - 1,
            "decision_time_median_s": statistics.median(times) if times else 0.0,
            "decision_time_max_s": max(times, default=0.0),
            "window": self.window,
            "self_check": self.self_check,
            "memory": self.memory,
            "attribution": self.attribution.to_dict(),
            "reasoner_stats": self.reasoner,
        }


class Agent:
    """One SATPlanner agent: a reasoner, its fallback (None: none) and the configuration; runs trials."""

    def __init__(self, reasoner: Reasoner, fallback: Reasoner | None, config: AgentConfig | None = None) -> None:
        self.reasoner = reasoner
        self.fallback = fallback
        self.config = config or AgentConfig()

    def run(self, executor: Executor, problem: NavigationProblem, trace: TraceWriter | None = None) -> AgentOutcome:
        """Drive the started ``executor`` from ``problem.start`` to ``problem.goal``, learning the world from scans."""
        return _Episode(self, executor, problem, trace).run()


class _Episode:
    """The state of one run (kept apart from :class:`Agent`, which is reused across runs)."""

    def __init__(self, agent: Agent, executor: Executor, problem: NavigationProblem, trace: TraceWriter | None) -> None:
        cfg = agent.config
        self.agent, self.cfg, self.trace = agent, cfg, trace
        self.start, self.goal = problem.start, problem.goal
        self.map_size = problem.map_size
        self.executor = executor
        self.belief = BeliefMap(*problem.map_size)
        lookahead, look_past_unseen = agent.reasoner.look() if cfg.aow else (0, False)
        self.aow = AdaptiveObservationWindow(cfg.window_bound(), look_past_unseen)
        self.memory = Memory(self.goal, cfg.summary_interval, cfg.relevance_threshold)
        self.check = SelfCheck(cfg.max_retries, cfg.self_check)
        self.budget = cfg.move_budget(problem.map_size)
        self.path = [self.start]
        self.decision_times: list[float] = []
        self.attribution = Attribution()
        self.fallback = agent.fallback if agent.fallback is not agent.reasoner else None
        self.fixed_input: dict[str, Any] = {
            "start": self.start,
            "goal": self.goal,
            "map_size": self.map_size,
            "max_steps": self.budget,
            "max_window": self.aow.max_size,
            "lookahead": lookahead,
            "window_fixed": not cfg.aow,
        }
        """The fields of every turn's :class:`TurnInput` that stay the same all trial."""
        self.retrieve = agent.reasoner.reads_local_memories or trace is not None
        """Memory's views list the local memories near the robot (the reasoner reads them, or the trace shows them)."""
        if trace is not None:
            trace.write(
                "trial",
                {
                    **trace.world_record(problem.map_size),
                    "start": list(self.start),
                    "goal": list(self.goal),
                    "reasoner": agent.reasoner.name,
                    "is_llm": agent.reasoner.is_llm,
                    "fallback": None if agent.fallback is None else agent.fallback.name,
                    "config": asdict(cfg),
                },
            )

    def run(self) -> AgentOutcome:
        reasoner = self.agent.reasoner
        reasoner.begin_trial(self.start, self.goal, self.map_size)
        if self.fallback is not None:
            self.fallback.begin_trial(self.start, self.goal, self.map_size)
        self.belief.update(self.executor.observe())
        self.memory.record_position(self.start)
        failure = self._loop()
        stats = reasoner.end_trial()
        if self.fallback is not None:
            self.fallback.end_trial()
        outcome = AgentOutcome(
            success=failure is None,
            path=self.path,
            failure_reason=None if failure is None else failure.reason,
            failure_kind=None if failure is None else failure.kind,
            shown=self.aow.shown,
            turns=len(self.decision_times),
            decision_times=self.decision_times,
            window={**self.aow.stats(), "changes_log": [c.to_dict() for c in self.aow.changes]},
            self_check={
                "enabled": self.cfg.self_check,
                "rejections": self.check.rejections,
                "by_check": dict(sorted(self.check.by_check.items())),
                "fallbacks": self.check.fallbacks,
            },
            memory={"enabled": self.cfg.memory, "summaries": self.memory.context.summaries},
            reasoner=stats,
            attribution=self.attribution,
        )
        if self.trace is not None:
            self.trace.write(
                "result",
                {
                    "success": outcome.success,
                    "path": [list(c) for c in outcome.path],
                    "failure_kind": None if failure is None else failure.kind.value,
                    "failure_reason": outcome.failure_reason,
                    "search_space": len(outcome.shown),
                    **outcome.details(),
                },
            )
        return outcome

    def _loop(self) -> Failure | None:
        """Turns until the goal (None) or a failure (its kind and reason)."""
        turn_budget = self.budget + 16 * self.aow.max_size
        for turn in range(turn_budget):
            position = self.executor.position
            if position == self.goal:
                return None
            if len(self.path) - 1 >= self.budget:
                return Failure(FailureKind.BUDGET, f"budget: {self.budget} moves without reaching the goal")
            failure = self._turn(turn, position)
            if failure is not None:
                return failure
        if self.executor.position == self.goal:
            return None
        return Failure(FailureKind.BUDGET, f"budget: {turn_budget} turns")

    def _turn(self, turn: int, position: Offset) -> Failure | None:
        t0 = time.perf_counter()
        window = self.aow.build(self.belief, position)
        view = self.memory.view(position, self.retrieve) if self.cfg.memory else None
        turn_input = TurnInput(
            turn=turn, steps=len(self.path) - 1, position=position, window=window, memory=view, **self.fixed_input
        )
        booked = one_off_seconds()
        t1 = time.perf_counter()
        try:
            checked = self.check.decide(self.agent.reasoner, turn_input, self.fallback)
        except ReasonerUnavailable as exc:
            self._trace_turn(turn, turn_input, None, [], t0, None)
            return Failure(exc.kind, exc.reason)
        t2 = time.perf_counter() - (one_off_seconds() - booked)  # a kernel's first load is not the decision's
        self.decision_times.append(t2 - t1)
        decision = checked.decision
        if decision is None or checked.source is None:
            self._trace_turn(turn, turn_input, checked, [], t0, t2 - t1)
            return Failure(FailureKind.SELF_CHECK_EXHAUSTED, _no_decision(turn, checked))
        reports, failure = self._execute(decision)
        moved = tuple(r.target for r in reports if r.ok)
        self.attribution.add(checked.source, checked.attempt, len(moved))
        self._remember(turn, position, window, decision, checked, moved)
        if self.cfg.aow:
            self.aow.apply(turn, decision.window)
        self._trace_turn(turn, turn_input, checked, reports, t0, t2 - t1)
        if self.agent.reasoner.is_llm:
            elapsed = time.perf_counter() - t0
            report_turn(f"{self.start}->{self.goal}", turn, window, len(self.path) - 1, checked.attempts, elapsed)
        self._maybe_summarize(turn)
        return failure

    def _execute(self, decision: Decision) -> tuple[list[MoveReport], Failure | None]:
        """Send the moves to the executor (module docstring: which outcomes end the run)."""
        if decision.unreachable is not None:
            return [], Failure(FailureKind.UNREACHABLE, f"unreachable: {decision.unreachable}")
        reports: list[MoveReport] = []
        for target in decision.moves:
            report = self.executor.move(target)
            reports.append(report)
            status = report.status
            if status is MoveStatus.COLLIDED and self.belief.get(target) != BLOCKED:
                self.belief.mark_blocked(target)  # the world differs from the belief: re-decide
                break
            if status is MoveStatus.COLLIDED:
                why = "collision with an obstacle"
                return reports, Failure(FailureKind.COLLISION, f"collision: move to {target} refused ({why})")
            if status is MoveStatus.REFUSED:
                return reports, Failure(FailureKind.COLLISION, f"collision: move to {target} refused ({report.reason})")
            if status is MoveStatus.STOPPED:
                return reports, Failure(FailureKind.STOPPED, f"stopped: {report.reason}")
            if record_arrival(self.path, report):
                self.memory.record_position(report.position)
                self.belief.update(self.executor.observe())
            if status is MoveStatus.OFF_TARGET or report.position == self.goal:
                break
        return reports, None

    def _remember(
        self,
        turn: int,
        position: Offset,
        window: ObservationWindow,
        decision: Decision,
        checked: CheckedDecision,
        moved: tuple[Offset, ...],
    ) -> None:
        """Write the turn into Memory: the context record (``moved``: the cells reached), explored obstacles, key
        decision points."""
        attempts = checked.attempts
        rejections = (
            ()
            if len(attempts) == 1 and not attempts[0].verdicts
            else tuple(v.reason for a in attempts for v in a.verdicts)
        )
        rationale = f"[rule fallback] {decision.rationale}" if checked.source == RULE_FALLBACK else decision.rationale
        self.memory.record_turn(TurnRecord(turn, position, window, moved, rationale, rejections))  # type: ignore[arg-type]
        frontier = window.frontier
        if frontier is not None and (frontier.done or window.size >= self.aow.max_size):
            self._remember_frontier(frontier)
        if decision.side is not None:
            self.memory.add_decision_point(DecisionPoint(turn, position, "side-choice", decision.rationale))
        if checked.fell_back:
            self.memory.add_decision_point(DecisionPoint(turn, position, "fallback", "; ".join(rejections)))
        if self.cfg.aow and _changes_window(self.aow.request, decision.window):
            self.memory.add_decision_point(DecisionPoint(turn, position, "window", decision.window.reason))

    def _remember_frontier(self, frontier: Frontier) -> None:
        ends = tuple(t.boundary for t in frontier.traces if t.status == BOUNDARY and t.boundary is not None)
        words = ", ".join(f"{t.direction} {t.status}" for t in frontier.traces)
        self.memory.add_pattern(
            ObstaclePattern(frontier.obstacle, ends, f"continuous obstacle at {frontier.contact} ({words})")
        )
        for t in frontier.traces:
            if t.status != BOUNDARY and t.cells:
                self.memory.add_hypothesis(
                    Hypothesis(
                        (t.cells[-1],), f"the obstacle may continue {t.direction} beyond {t.cells[-1]} ({t.note})"
                    )
                )

    def _maybe_summarize(self, turn: int) -> None:
        if not (self.cfg.memory and self.memory.context.due()):
            return
        position = self.executor.position
        request = SummaryRequest(
            turn,
            position,
            self.goal,
            self.memory.view(position, self.retrieve),
            self.memory.draft_summary(turn, position),
        )
        summary = self.agent.reasoner.summarize(request)
        self.memory.context.replace_with(summary)
        if self.trace is not None:
            self.trace.write("summary", summary.to_dict())

    def _trace_turn(
        self,
        turn: int,
        turn_input: TurnInput,
        checked: CheckedDecision | None,
        reports: list[MoveReport],
        t0: float,
        decide_s: float | None,
    ) -> None:
        if self.trace is None:
            return
        view = turn_input.memory
        self.trace.write(
            "turn",
            {
                "turn": turn,
                "position": list(turn_input.position),
                "steps": turn_input.steps,
                "window": turn_input.window.to_dict(),
                "memory": None
                if view is None
                else {
                    "summary_turn": None if view.summary is None else view.summary.turn,
                    "recent_turns": len(view.recent),
                    "retrieved": [list(r.entry.cell) for r in view.retrieved],
                },
                "attempts": [] if checked is None else [a.to_dict() for a in checked.attempts],
                "fell_back": None if checked is None else checked.fell_back,
                "decided_by": None if checked is None else checked.source,
                "accepted_attempt": None if checked is None else checked.attempt,
                "moves": [r.to_dict() for r in reports],
                "next_window": {"size": self.aow.request.size, "mode": self.aow.request.mode},
                "timing": {"decide_s": decide_s, "turn_s": time.perf_counter() - t0},
            },
        )


def _no_decision(turn: int, checked: CheckedDecision) -> str:
    """The failure reason of a turn without an executable decision."""
    if checked.fell_back:
        return "self-check: no valid decision (reasoner and fallback rejected)"
    reasons = list(dict.fromkeys(v.reason for a in checked.attempts for v in a.verdicts))
    shown = "; ".join(r[:120] for r in reasons[:2]) + (f" (+{len(reasons) - 2} more)" if len(reasons) > 2 else "")
    return f"self-check-exhausted: all {len(checked.attempts)} answers of turn {turn} rejected, no fallback: {shown}"


def _changes_window(current: WindowRequest, requested: WindowRequest) -> bool:
    return (current.size, current.mode) != (requested.size, requested.mode)
