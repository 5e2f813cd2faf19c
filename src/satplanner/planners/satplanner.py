"""SATPlanner (paper, Section IV): the agent planning in an unknown map, as a planner.

The map is hidden: the agent learns it only through its LiDAR while the simulated
Controller moves the robot (:mod:`satplanner.agent`). The path is the path the robot
actually executed, start to goal.

**Search space** = the number of distinct cells whose state was put in front of the
reasoner: the union of all observation windows of the trial (the window's content is
exactly what the reasoner is shown, and Memory stores only window contents, so nothing
the reasoner uses lies outside it). LiDAR cells that no window showed do not count,
because no decision used them. ``explored`` lists those cells for drawing.

Options: ``reasoner`` (a registered reasoner name, default ``rule``, the embedded
deterministic policy — not an LLM), ``reasoner_options`` (``key=value`` pairs for it),
the ablation switches ``memory``, ``aow`` and ``self_check`` (Table II), the LiDAR range,
the largest window, the move budget, the summary interval, the local-memory relevance
threshold and Self-Check's retries.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from pathlib import Path

from satplanner.agent.agent import Agent, AgentConfig, TrialOutcome
from satplanner.agent.memory import DEFAULT_RELEVANCE_THRESHOLD, DEFAULT_SUMMARY_INTERVAL
from satplanner.agent.reasoner import Reasoner, make_reasoner, reasoner_class
from satplanner.agent.trace import TraceWriter
from satplanner.errors import InputError
from satplanner.planners.base import Planner, PlanResult, Problem
from satplanner.sim.env import DEFAULT_LIDAR_RANGE


@dataclass(frozen=True)
class SATPlannerOptions:
    """SATPlanner's options (see the module docstring)."""

    reasoner: str = "rule"
    reasoner_options: tuple[tuple[str, str], ...] | str = ()
    """Options passed to the reasoner: ``(key, value)`` pairs, or ``"key=value;key=value"`` text (CLI)."""
    memory: bool = True
    aow: bool = True
    self_check: bool = True
    lidar_range: int = DEFAULT_LIDAR_RANGE
    max_window: int = 0
    """Largest window size; 0 = the LiDAR range."""
    step_budget: int = 0
    """Moves allowed (turns: this plus 16 × the largest window); 0 = 4 × the number of cells of the map."""
    summary_interval: int = DEFAULT_SUMMARY_INTERVAL
    relevance_threshold: float = DEFAULT_RELEVANCE_THRESHOLD
    max_retries: int = 2


class SATPlanner(Planner):
    """The SATPlanner agent behind the common planner interface."""

    name = "satplanner"
    family = "proposed"
    knows_map = False
    Options = SATPlannerOptions

    def __init__(self, **options: object) -> None:
        super().__init__(**options)
        opts: SATPlannerOptions = self.options
        if opts.lidar_range < 1:
            raise InputError("satplanner option lidar_range must be at least 1")
        self.agent_config = AgentConfig(
            memory=opts.memory,
            aow=opts.aow,
            self_check=opts.self_check,
            lidar_range=opts.lidar_range,
            max_window=opts.max_window,
            step_budget=opts.step_budget,
            summary_interval=opts.summary_interval,
            relevance_threshold=opts.relevance_threshold,
            max_retries=opts.max_retries,
        )
        self._agent: Agent | None = None
        self.trace_path: Path | None = None
        self._local = threading.local()

    @property
    def last_outcome(self) -> TrialOutcome | None:
        """This thread's last trial's full outcome (per-turn decision times, cells shown), for evaluation scripts."""
        return getattr(self._local, "last_outcome", None)

    def trace_to(self, path: str | Path | None) -> None:
        """Write the JSONL trace of the next trials to ``path`` (None: no trace)."""
        self.trace_path = None if path is None else Path(path)

    def agent(self) -> Agent:
        """The agent (created on first use: an LLM reasoner may start a server)."""
        if self._agent is None:
            opts: SATPlannerOptions = self.options
            reasoner = make_reasoner(opts.reasoner, **reasoner_kwargs(opts.reasoner_options))
            name = reasoner.fallback_reasoner
            fallback: Reasoner | None = None
            if name is not None:
                fallback = reasoner if name == opts.reasoner else make_reasoner(name)
            self._agent = Agent(reasoner, fallback, self.agent_config)
        return self._agent

    def _plan(self, problem: Problem) -> PlanResult:
        agent = self.agent()
        trace = TraceWriter(self.trace_path) if self.trace_path is not None else None
        try:
            out = agent.run(problem.hexmap, problem.start, problem.goal, problem.seed, trace)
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

    def prompt_version(self) -> str | None:
        """The Prompt Manager's version when the reasoner prompts a model (part of a stored result's key)."""
        version = getattr(reasoner_class(self.options.reasoner), "prompt_version", None)
        return None if version is None else str(version)

    def check_ready(self) -> None:
        """The reasoner's own check (an LLM reasoner needs its API key for a remote endpoint)."""
        self.agent().reasoner.check_ready()

    def close(self) -> None:
        """Release the reasoner's resources."""
        if self._agent is not None:
            self._agent.reasoner.close()


def reasoner_kwargs(options: tuple[tuple[str, str], ...] | str) -> dict[str, str]:
    """The reasoner's options as a dict, from pairs or from ``"key=value;key=value"`` text."""
    if not isinstance(options, str):
        return dict(options)
    out = {}
    for item in filter(None, (p.strip() for p in options.split(";"))):
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise InputError(f"bad reasoner option {item!r}: expected KEY=VALUE (several separated by ';')")
        out[key.strip()] = value.strip()
    return out


def agent_cli_options(
    planner: str, reasoner: str | None, trace: Path | None, no_memory: bool, no_aow: bool, no_self_check: bool
) -> list[str]:
    """``satplanner plan``'s agent flags as ``key=value`` options; an error for any other planner."""
    flags = {
        "--reasoner": reasoner is not None,
        "--trace": trace is not None,
        "--no-memory": no_memory,
        "--no-aow": no_aow,
        "--no-self-check": no_self_check,
    }
    used = [name for name, on in flags.items() if on]
    if planner != SATPlanner.name:
        if used:
            raise InputError(f"{', '.join(used)} only apply to --planner {SATPlanner.name}, not {planner!r}")
        return []
    out = [f"reasoner={reasoner}"] if reasoner is not None else []
    out += [
        f"{key}=false" for key, off in (("memory", no_memory), ("aow", no_aow), ("self_check", no_self_check)) if off
    ]
    return out
