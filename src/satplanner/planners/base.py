"""The planner interface shared by every planner, in the spirit of OMPL.

A :class:`Problem` (map, start, goal, seed) is separate from the :class:`Planner` that
solves it. A planner is configured once with typed options (a frozen dataclass, so the
configuration can be hashed into the results database) and then solves any number of
problems. Every planner returns the same :class:`PlanResult`; a failed one says why twice,
as a typed :class:`~satplanner.failure.FailureKind` (OMPL's ``PlannerStatus`` is the model)
and as a reason in words.

An :class:`OnlinePlanner` (the planners that sense: SATPlanner, D* Lite, DWA, APF, RL) does not
read the map: it drives an :class:`~satplanner.sim.executor.Executor` that senses and moves the
robot. :meth:`OnlinePlanner.drive` runs it on any executor (the kinematic or MuJoCo robot, a
robot on the LAN); :meth:`Planner.plan` runs it on the grid simulator of the problem's map.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

from satplanner.errors import InputError
from satplanner.failure import FailureKind
from satplanner.sim.executor import Executor, NavigationProblem
from satplanner.sim.grid import on_grid
from satplanner.spec import Configurable, NoOptions, config_dict
from satplanner.world.compiled import one_off_seconds
from satplanner.world.hexgrid import Offset
from satplanner.world.hexmap import HexMap

FAMILIES: tuple[str, ...] = ("search-based", "sample-based", "real-time", "learning-based", "proposed")
"""Table I's planner families, in the paper's row order."""


@dataclass(frozen=True)
class Problem:
    """A start–goal problem on a map; ``start`` and ``goal`` are odd-r offset cells."""

    hexmap: HexMap
    start: Offset
    goal: Offset
    seed: int = 0

    def __post_init__(self) -> None:
        self.hexmap.check_cell(self.start, "start")
        self.hexmap.check_cell(self.goal, "goal")

    def navigation(self) -> NavigationProblem:
        """What an online planner is told: start, goal and the map's size, not the map."""
        return NavigationProblem(self.start, self.goal, (self.hexmap.width, self.hexmap.height))


@dataclass(slots=True)
class PlanResult:
    """What every planner reports (slotted: 0.05 µs less to build, and no ``__dict__`` for the garbage collector to
    track, in each of a graph search's 5 µs short queries).

    ``search_space`` is None where the metric does not apply (DWA, APF), as in the paper.
    A failed result carries ``failure_kind`` (what programs count) and ``failure_reason``
    (what people read); :meth:`Planner.plan` sets the kind to ``unknown`` if a planner left it out.
    ``details`` holds planner-specific figures (reasoner, window statistics, ...).
    """

    planner: str
    success: bool
    path: Sequence[Offset]
    """Start to goal (a graph search's is a :class:`~satplanner.world.hexmap.CellList`, converted when read)."""
    search_space: int | None
    nodes_generated: int | None = None
    wall_time_s: float = 0.0
    """Seconds of the search itself (warm: one-off loading is in ``load_time_s``)."""
    load_time_s: float = 0.0
    """Seconds of the planner's one-off set-up before its first search in this process (compiled
    search code, models); 0 on every later search."""
    failure_reason: str | None = None
    details: dict[str, Any] = field(default_factory=dict)
    explored: Sequence[Offset] = field(default_factory=list)
    """Cells that counted toward the search space (expanded or observed), for drawing; not in JSON."""
    failure_kind: FailureKind | None = None

    @property
    def path_length(self) -> int | None:
        """Length of a successful path in moves, else None."""
        return len(self.path) - 1 if self.success else None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (the fields of ``satplanner plan --json``)."""
        return {
            "planner": self.planner,
            "success": self.success,
            "path": [[int(x), int(y)] for x, y in self.path],
            "path_length": self.path_length,
            "search_space": self.search_space,
            "nodes_generated": self.nodes_generated,
            "wall_time_s": self.wall_time_s,
            "load_time_s": self.load_time_s,
            "failure_kind": None if self.failure_kind is None else self.failure_kind.value,
            "failure_reason": self.failure_reason,
            **self.details,
        }


class Planner(ABC, Configurable):
    """Base class of every planner: ``Planner(**options).plan(problem) -> PlanResult``.

    Options are typed by the class's ``Options`` dataclass and checked on construction
    (:class:`~satplanner.spec.Configurable`); a planner is written as a spec
    ``NAME[:KEY=VALUE,...]`` on every command (:mod:`satplanner.spec`).
    """

    name: ClassVar[str]
    kind: ClassVar[str] = "planner"
    family: ClassVar[str]
    knows_map: ClassVar[bool] = True
    """True when the planner reads the whole map in advance (A*, RRT*); False for unknown-map planners."""
    writes_trace: ClassVar[bool] = False
    """True when :meth:`trace_to` writes a trace of the turns (SATPlanner); ``--trace`` is refused otherwise."""
    Options: ClassVar[type] = NoOptions

    def config(self) -> dict[str, Any]:
        """The planner's full configuration (name and every option), for hashing and records."""
        return {"planner": self.name, **config_dict(self.options)}

    def plan(self, problem: Problem) -> PlanResult:
        """Solve ``problem``; the wall time is measured here, the same way for every planner.

        The first call runs :meth:`load` first and reports its time apart (``load_time_s``), with the
        compiled kernels a search loads on its first use of them (their one-off time is booked by
        :func:`~satplanner.world.compiled.one_off_seconds`), so ``wall_time_s`` is the warm time of the
        search itself.
        """
        return self._timed(self._plan, problem)

    _loaded = False
    """Whether :meth:`load` has run (a class default, so the first read needs no ``getattr`` fallback)."""

    def _timed(self, solve: Callable[..., PlanResult], *args: Any) -> PlanResult:
        """Run ``solve(*args)`` after the one-off :meth:`load`, timing both apart (see :meth:`plan`)."""
        load_s = 0.0
        if not self._loaded:
            t0 = time.perf_counter()
            self.load()
            self._loaded = True
            load_s = time.perf_counter() - t0
        booked = one_off_seconds()
        t0 = time.perf_counter()
        result = solve(*args)
        wall_s = time.perf_counter() - t0
        paid = one_off_seconds() - booked  # kernels first loaded (or compiled) inside this search
        result.wall_time_s = wall_s - paid
        result.load_time_s = load_s + paid
        if not result.success and result.failure_kind is None:
            result.failure_kind = FailureKind.UNKNOWN
        return result

    def load(self) -> None:
        """One-off set-up before the first search (none by default); timed apart from the searches."""

    def check_ready(self) -> None:
        """Raise :class:`InputError` when the planner cannot run here at all (an LLM without its API key).

        Cheap and side-effect free: the benchmark calls it once per spec before running anything.
        """

    def needs_network(self) -> bool:
        """True when the planner's decisions wait on the network (an LLM): the benchmark runs its trials in threads,
        one at a time per unit. False by default."""
        return False

    def prompt_version(self) -> str | None:
        """The prompt version that is part of a stored result's key (an LLM planner's); None (the default): none."""
        return None

    def trace_to(self, path: str | Path | None) -> None:
        """Write a trace of the next plans to ``path`` (None: no trace) when :attr:`writes_trace`; else nothing."""

    def close(self) -> None:
        """Release what the planner holds (an LLM's local model server) once it is done; nothing by default."""

    @abstractmethod
    def _plan(self, problem: Problem) -> PlanResult:
        """Planner-specific solve; ``wall_time_s`` is filled in by :meth:`plan`."""


class OnlinePlanner(Planner):
    """A planner that senses and moves through an :class:`~satplanner.sim.executor.Executor` (module docstring)."""

    knows_map = False

    @property
    def lidar_range(self) -> int:
        """The LiDAR range (cells) this planner senses with: the executor it drives must have it."""
        return int(self.options.lidar_range)

    def drive(self, executor: Executor, problem: NavigationProblem) -> PlanResult:
        """Navigate ``executor``'s robot from ``problem.start`` to ``problem.goal``; timed as :meth:`plan` is."""

        def solve() -> PlanResult:
            executor.start(problem.start)
            if executor.lidar_range != self.lidar_range:
                raise InputError(
                    f"planner {self.name!r} senses with LiDAR range {self.lidar_range}, "
                    f"the executor's LiDAR has range {executor.lidar_range}"
                )
            return self._drive(executor, problem)

        return self._timed(solve)

    def _plan(self, problem: Problem) -> PlanResult:
        """On a known problem, the robot is the grid simulator of its (hidden) map."""
        return self._drive(*on_grid(problem.hexmap, problem.start, problem.goal, self.lidar_range))

    @abstractmethod
    def _drive(self, executor: Executor, problem: NavigationProblem) -> PlanResult:
        """Planner-specific navigation on a started ``executor``; ``wall_time_s`` is filled in by the caller."""
