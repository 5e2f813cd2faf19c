"""SATPlanner (paper, Section IV): the agent planning in an unknown map, as a planner.

The map is hidden: the agent learns it only through the LiDAR scans of the executor that
moves the robot (:mod:`satplanner.agent`; on ``plan`` and ``bench``, the grid simulator).
The path is the path the robot actually executed, start to goal.

**Search space** = the number of distinct cells whose state was put in front of the
reasoner: the union of all observation windows of the trial (the window's content is
exactly what the reasoner is shown, and Memory stores only window contents, so nothing
the reasoner uses lies outside it). LiDAR cells that no window showed do not count,
because no decision used them. ``explored`` lists those cells for drawing.

Options: the agent's (:class:`~satplanner.agent.agent.AgentConfig`: the ablation switches
``memory``, ``aow`` and ``self_check`` of Table II, the LiDAR range, the largest window, the
move budget ``max_steps``, the summary interval, the local-memory relevance threshold and
Self-Check's retries) plus ``reasoner``: a reasoner spec, default ``rule`` (the embedded
deterministic policy — not an LLM), with the reasoner's own options in parentheses, e.g.
``satplanner:memory=false,reasoner=llm(model=o1,llm_cache=o1.sqlite)`` or
``satplanner:reasoner=rule(lookahead=10,wall_cost=2,wall_reach=4)`` (the look along the plan and
the plan's prices are the ``rule`` reasoner's: :class:`~satplanner.agent.rule.RuleOptions`).

**Stored keys.** Results are keyed by :meth:`SATPlanner.config`, which writes the ``rule`` options
where they stood before they moved onto the reasoner (:func:`legacy_config`): every result stored
before the move keeps its key.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from satplanner.agent.agent import Agent, AgentConfig, AgentOutcome
from satplanner.agent.reasoner import Reasoner, make_reasoner, reasoner_class
from satplanner.agent.trace import TraceWriter
from satplanner.planners.base import OnlinePlanner, PlanResult, Problem
from satplanner.sim.executor import Executor, NavigationProblem
from satplanner.spec import Spec, coerce

RULE_OPTIONS_BEFORE: dict[str, Any] = {
    "lookahead": 6,
    "look_past_unseen": False,
    "unseen_cost": 1.0,
    "wall_cost": 1.0,
    "wall_reach": 6,
}
"""The ``rule`` reasoner's options that were the planner's before they moved onto the reasoner, with the defaults
they had then. ``lookahead`` was keyed always, the others only when set (``keyed_if_set``)."""


@dataclass(frozen=True)
class SATPlannerOptions(AgentConfig):
    """SATPlanner's options: the agent's configuration (one source of truth) and the reasoner that drives it."""

    reasoner: Spec = field(
        default=Spec("rule"), metadata={"registry": "reasoner", "moved_in": dict.fromkeys(RULE_OPTIONS_BEFORE, "rule")}
    )
    """The reasoner and its options, e.g. ``rule(lookahead=10)`` or ``llm(model=o1,llm_cache=o1.sqlite)``."""


NETWORK_REASONERS = frozenset({"llm", "hybrid"})
"""Reasoners whose decisions wait on a remote model (``replay`` reads its cache)."""


class SATPlanner(OnlinePlanner):
    """The SATPlanner agent behind the common planner interface."""

    name = "satplanner"
    family = "proposed"
    writes_trace = True
    Options = SATPlannerOptions

    def __init__(self, **options: object) -> None:
        super().__init__(**options)
        opts: SATPlannerOptions = self.options
        self.agent_config = AgentConfig(**{f.name: getattr(opts, f.name) for f in fields(AgentConfig)})
        self._agent: Agent | None = None
        self.trace_path: Path | None = None
        self._local = threading.local()
        self._agent_lock = threading.Lock()

    @property
    def last_outcome(self) -> AgentOutcome | None:
        """This thread's last trial's full outcome (per-turn decision times, cells shown), for evaluation scripts."""
        return getattr(self._local, "last_outcome", None)

    def trace_to(self, path: str | Path | None) -> None:
        """Write the JSONL trace of the next trials to ``path`` (None: no trace)."""
        self.trace_path = None if path is None else Path(path)

    def agent(self) -> Agent:
        """The agent (created on first use: an LLM reasoner may start a server), shared by all threads: the first
        trials of an LLM configuration start together, and a second agent would leave its client unclosed."""
        with self._agent_lock:
            if self._agent is None:
                self._agent = self._make_agent()
            return self._agent

    def _make_agent(self) -> Agent:
        opts: SATPlannerOptions = self.options
        reasoner = make_reasoner(opts.reasoner.name, **dict(opts.reasoner.options))
        name = reasoner.fallback_reasoner
        fallback: Reasoner | None = None
        if name is not None:
            fallback = reasoner if name == opts.reasoner.name else make_reasoner(name)
        return Agent(reasoner, fallback, self.agent_config)

    def _plan(self, problem: Problem) -> PlanResult:
        self._local.world = problem.hexmap  # for the trace's drawing only; the agent never sees it
        try:
            return super()._plan(problem)
        finally:
            self._local.world = None

    def _drive(self, executor: Executor, problem: NavigationProblem) -> PlanResult:
        agent = self.agent()
        world = getattr(self._local, "world", None)
        trace = TraceWriter(self.trace_path, world) if self.trace_path is not None else None
        try:
            out = agent.run(executor, problem, trace)
        finally:
            if trace is not None:
                trace.close()
        self._local.last_outcome = out
        return PlanResult(
            planner=self.name,
            success=out.success,
            path=out.path if out.success else [],
            search_space=len(out.shown),
            nodes_generated=None,
            failure_reason=out.failure_reason,
            failure_kind=out.failure_kind,
            details={
                "reasoner": agent.reasoner.name,
                "reasoner_is_llm": out.attribution.decided_by() == "model",
                "decided_by": out.attribution.decided_by(),
                "fallback": None if agent.fallback in (None, agent.reasoner) else agent.fallback.name,
                **({} if out.success else {"executed_path": [[x, y] for x, y in out.path]}),
                **out.details(),
            },
            explored=sorted(out.shown),
        )

    def config(self) -> dict[str, object]:
        """The configuration that keys stored results: the reasoner's options that change no decision are left out,
        and the ``rule`` options written where results stored before keep them (:func:`legacy_config`)."""
        config = super().config()
        unkeyed = reasoner_class(self.options.reasoner.name).unkeyed_options
        pairs = config.get("reasoner_options")
        if unkeyed and isinstance(pairs, list):
            config["reasoner_options"] = [p for p in pairs if p[0] not in unkeyed]
        return legacy_config(config)

    def needs_network(self) -> bool:
        """True with an ``llm`` or ``hybrid`` reasoner (:data:`NETWORK_REASONERS`)."""
        return self.options.reasoner.name in NETWORK_REASONERS

    def prompt_version(self) -> str | None:
        """The Prompt Manager's version when the reasoner prompts a model (part of a stored result's key)."""
        version = getattr(reasoner_class(self.options.reasoner.name), "prompt_version", None)
        return None if version is None else str(version)

    def check_ready(self) -> None:
        """The reasoner's own check (an LLM reasoner needs its API key for a remote endpoint)."""
        self.agent().reasoner.check_ready()

    def close(self) -> None:
        """Release the reasoner's resources."""
        if self._agent is not None:
            self._agent.reasoner.close()


def legacy_config(config: dict[str, object]) -> dict[str, object]:
    """``config`` with the ``rule`` reasoner's look and prices written as the planner's options, as before they
    moved (:data:`RULE_OPTIONS_BEFORE`): the one place that maps the new configuration to the stored one.

    ``lookahead`` is written for every reasoner, as it was (an LLM reasoner was keyed with the default, which it
    never used); the others only when set. Their text values are typed as they were stored.
    """
    pairs = config.get("reasoner_options")
    moved: dict[str, object] = {}
    if config.get("reasoner") == "rule" and isinstance(pairs, list):
        moved = {k: coerce(v, type(RULE_OPTIONS_BEFORE[k]), k) for k, v in pairs if k in RULE_OPTIONS_BEFORE}
        config["reasoner_options"] = [p for p in pairs if p[0] not in RULE_OPTIONS_BEFORE]
    out: dict[str, object] = {}
    for key, value in config.items():
        if key == "reasoner":
            out["lookahead"] = moved.pop("lookahead", RULE_OPTIONS_BEFORE["lookahead"])
            out.update(moved)
        out[key] = value
    return out
