"""D* Lite (Koenig & Likhachev 2002, the optimized version of their Fig. 4) on the hex graph, in an unknown map.

The classical answer to navigation in unknown terrain, which the paper leaves out. The
robot knows only the map's size. Under the *free-space assumption* every cell it has not
seen blocked is taken as free; it senses with the same LiDAR as SATPlanner, through the
executor that moves it (:mod:`satplanner.sim.executor`; range
:data:`satplanner.sim.env.DEFAULT_LIDAR_RANGE` by default), moves one cell along its current
shortest path, and when a scan reveals new obstacles (or the robot bumps into one the scan
missed) it raises the costs of their edges and repairs the search incrementally instead of
planning from scratch. A move that ends in another cell (slip) continues from there.

The search runs backwards from the goal: ``g`` and ``rhs`` are goal distances, the
priority queue holds the locally inconsistent cells keyed by
``[min(g, rhs) + h(start, s) + km, min(g, rhs)]`` with ``h`` the hex distance (consistent
for unit moves) and ``km`` the key modifier that keeps old keys valid as the robot moves.
Keys are integers, so ties and equalities are exact; queue ties go to the lower cell index.
Next-move ties break in direction order (E, NE, NW, W, SW, SE). The search is one compiled
kernel (:mod:`satplanner.planners.dstar_kernel`: flat stamped arrays, an indexed heap) that makes
the decisions of the plain-Python search it replaced (:mod:`satplanner.planners.dstar_lite_reference`,
the option ``reference=true``); ``satplanner experiment scale`` measures both in one run.

Search space = vertex expansions summed over the first search and every repair; the cells
the LiDAR observed are reported too (``details["observed_cells"]``).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import numpy.typing as npt

from satplanner.failure import Failure, FailureKind
from satplanner.planners import dstar_kernel as dk
from satplanner.planners.base import OnlinePlanner, PlanResult
from satplanner.planners.dstar_lite_reference import ReferenceDStarLite
from satplanner.sim.env import DEFAULT_LIDAR_RANGE
from satplanner.sim.executor import Executor, MoveStatus, NavigationProblem, record_arrival
from satplanner.sim.sensors import BLOCKED, UNKNOWN, BeliefMap, Scan
from satplanner.spec import Checked
from satplanner.world.compiled import compiled_kernel
from satplanner.world.hexgrid import Offset
from satplanner.world.hexmap import CellList


class Search(Protocol):
    """What :func:`navigate` drives: :class:`DStarLite`, or :class:`ReferenceDStarLite` with the same decisions."""

    @property
    def start(self) -> int: ...
    @property
    def expansions(self) -> int: ...
    @property
    def pushes(self) -> int: ...
    @property
    def expanded(self) -> npt.ArrayLike: ...
    def block(self, cells: list[int]) -> None: ...
    def compute_shortest_path(self) -> None: ...
    def next_cell(self) -> int | None: ...
    def move_to(self, cell: int) -> None: ...
    def planned_path(self) -> list[int] | None: ...


_NO_CELLS = np.zeros(0, np.int64)


class DStarLite:
    """The incremental search state of D* Lite on a ``width`` x ``height`` hex grid (flat cell indices), compiled.

    Cells start unknown, hence free; :meth:`block` reports newly seen obstacles,
    :meth:`compute_shortest_path` repairs, :meth:`next_cell` and :meth:`move_to` move the robot.
    The state lives in arrays the kernel updates (:mod:`satplanner.planners.dstar_kernel`).
    """

    def __init__(self, width: int, height: int, start: Offset, goal: Offset, first_direction: int = 0) -> None:
        self.width, self.height = width, height
        self.first_direction = first_direction
        """Next-move ties break in direction order starting here (0: E, NE, NW, W, SW, SE)."""
        self.goal = goal[1] * width + goal[0]
        self._ws = dk.workspace(width * height)
        self._stamp = self._ws.lend(self)
        self._st = np.zeros(7, np.int64)
        self._st[dk.START] = self._st[dk.LAST] = start[1] * width + start[0]
        self._hk, self._hn, self._order = (np.empty(32, np.int64) for _ in range(3))
        self._grow(order=True)
        self._run(dk.OP_INIT)

    def _run(self, op: int, arg: int = 0, cells: npt.NDArray[np.int64] = _NO_CELLS) -> int:
        """Run the kernel's operation ``op``, doubling the heap and the expansion order while it asks to."""
        kernel = compiled_kernel(dk.dstar_kernel)
        while True:
            out: int = kernel(op, arg, cells, *self._state)
            if out != dk.GROW:
                return out
            self._grow(order=True)

    def _grow(self, order: bool = False) -> None:
        """Double the heap (and the expansion order with ``order``), keeping their entries."""
        self._hk, self._hn = _doubled(self._hk), _doubled(self._hn)
        if order:
            self._order = _doubled(self._order)
        ws = self._ws
        # The kernel's arguments after (op, arg, cells), built once per growth rather than per call: that saves
        # a fifth of a compiled D* Lite move's Python time on the default set.
        self._state = (self.width, self.height, self.goal, self.first_direction, self._stamp,
                       ws.mark, ws.g, ws.rhs, ws.pos, ws.flags, self._hk, self._hn, self._order, self._st)  # fmt: skip

    @property
    def start(self) -> int:
        """The robot's cell."""
        return int(self._st[dk.START])

    @property
    def expansions(self) -> int:
        """Vertex expansions so far (the search space)."""
        return int(self._st[dk.EXPANSIONS])

    @property
    def pushes(self) -> int:
        """Queue insertions and key changes so far (the generated count)."""
        return int(self._st[dk.PUSHES])

    @property
    def expanded(self) -> npt.NDArray[np.int64]:
        """Distinct expanded cells, in first-expansion order (for drawing)."""
        return self._order[: self._st[dk.EXPANDED]]

    @property
    def g(self) -> _Distances:
        """Goal distances ``g``, read cell by cell."""
        return _Distances(self._ws.g, self._ws.mark, self._stamp)

    @property
    def rhs(self) -> _Distances:
        """One-step lookahead goal distances ``rhs``, read cell by cell."""
        return _Distances(self._ws.rhs, self._ws.mark, self._stamp)

    def block(self, cells: list[int]) -> None:
        """Newly seen obstacles: every edge touching them goes from cost 1 to infinity; repair ``rhs``.

        Edges that were already infinite (towards cells known blocked before) are unchanged.
        """
        if not cells:
            return
        while len(self._hk) < self._st[dk.SIZE] + dk.HEAP_PER_CELL * len(cells):
            self._grow()
        self._run(dk.OP_BLOCK, cells=np.array(cells, np.int64))

    def compute_shortest_path(self) -> None:
        """Process inconsistent cells until the start's goal distance is settled."""
        self._run(dk.OP_SEARCH)

    def best_successor(self, u: int) -> int:
        """The first neighbour ``s`` of ``u`` minimising ``c(u, s) + g(s)``, directions from :attr:`first_direction`."""
        return self._run(dk.OP_SUCCESSOR, u)

    def next_cell(self) -> int | None:
        """The robot's next cell on its current shortest path, or None if the goal is cut off."""
        nxt = self._run(dk.OP_NEXT)
        return None if nxt < 0 else nxt

    def move_to(self, cell: int) -> None:
        self._st[dk.START] = cell

    def planned_path(self) -> list[int] | None:
        """The current shortest path from the robot to the goal (flat cells), following ``g``; None if none."""
        if self.rhs[self.start] == np.inf:
            return None
        path, u = [self.start], self.start
        while u != self.goal and len(path) <= self.width * self.height:
            u = self.best_successor(u)
            path.append(u)
        return path


class _Distances:
    """One of a search's goal-distance arrays read cell by cell: ``inf`` where infinite or not touched by the search."""

    def __init__(self, values: npt.NDArray[np.int32], mark: npt.NDArray[np.int32], stamp: int) -> None:
        self.values, self.mark, self.stamp = values, mark, stamp

    def __getitem__(self, u: int) -> float:
        value = int(self.values[u]) if self.mark[u] == self.stamp else dk.INF
        return np.inf if value >= dk.INF else value


def _doubled(a: npt.NDArray[np.int64]) -> npt.NDArray[np.int64]:
    return np.concatenate([a, np.empty_like(a)])


@dataclass
class Navigation:
    """What a D* Lite run produced: the robot's trajectory (odd-r offset cells) and its figures."""

    path: list[Offset]
    reached: bool
    failure: Failure | None
    search: Search
    belief: BeliefMap
    replans: int
    observed: int
    """Cells the robot has seen (or bumped into), counted as they were learnt: no whole-map count."""


def navigate(
    executor: Executor,
    problem: NavigationProblem,
    max_steps: int,
    on_replan: Callable[[Search, BeliefMap], None] | None = None,
    first_direction: int = 0,
    search_type: Callable[..., Search] = DStarLite,
) -> Navigation:
    """Drive the started ``executor``'s robot from ``problem.start`` to ``problem.goal``, sensing and repairing.

    ``on_replan`` is called after the first search and after every repair (the regression
    tests check each plan there). ``search_type`` is :class:`DStarLite` or the reference.
    """
    start, goal = problem.start, problem.goal
    w, h = problem.map_size
    search = search_type(w, h, start, goal, first_direction)
    belief = BeliefMap(w, h)
    pos, path, replans, observed = start, [start], 0, 0

    def sense(bumped: Offset | None = None) -> bool:
        nonlocal observed
        scan = executor.observe()
        new = _fresh_obstacles(scan, belief)
        if bumped is not None:
            observed += int(belief.state[bumped[1], bumped[0]] == UNKNOWN)
            belief.mark_blocked(bumped)
            new.append(bumped[1] * w + bumped[0])
        observed += belief.update(scan)
        search.block(new)
        return bool(new)

    sense()
    search.compute_shortest_path()
    if on_replan:
        on_replan(search, belief)
    failure = None
    while pos != goal:
        nxt = search.next_cell()
        if nxt is None:
            failure = Failure(FailureKind.UNREACHABLE, "unreachable: the goal is cut off on the known map")
            break
        if len(path) - 1 >= max_steps:
            failure = Failure(FailureKind.BUDGET, f"budget: {max_steps} moves without reaching the goal")
            break
        report = executor.move((nxt % w, nxt // w))
        if report.status in (MoveStatus.REFUSED, MoveStatus.STOPPED):
            failure = Failure(FailureKind.STOPPED, f"stopped: {report.reason}")
            break
        bumped = report.target if report.status is MoveStatus.COLLIDED else None
        if bumped is None:
            pos = report.position
            search.move_to(pos[1] * w + pos[0])
            record_arrival(path, report)
        if sense(bumped):
            replans += 1
            search.compute_shortest_path()
            if on_replan:
                on_replan(search, belief)
    return Navigation(path, failure is None, failure, search, belief, replans, observed)


def _fresh_obstacles(scan: Scan, belief: BeliefMap) -> list[int]:
    """Flat indices of the cells ``scan`` saw blocked that ``belief`` does not hold blocked yet, in the scan's order."""
    w = belief.width
    if scan.codes is not None and scan.slots is not None and "numba" in sys.modules:
        fresh = compiled_kernel(dk.fresh_obstacles)(*scan.slots, scan.codes, belief.state, w)
        return fresh.tolist()  # type: ignore[no-any-return]
    return [y * w + x for x, y in scan.blocked if belief.state[y, x] != BLOCKED]


@dataclass(frozen=True)
class DStarLiteOptions(Checked):
    """``lidar_range`` in cells (the agent's default); ``max_steps`` moves before giving up (0 = 4 per map cell)."""

    lidar_range: int = field(default=DEFAULT_LIDAR_RANGE, metadata={"min": 1})
    """LiDAR range in cells."""
    max_steps: int = field(default=0, metadata={"min": 0})
    """Moves before giving up; 0 = 4 per map cell."""
    first_direction: int = field(default=0, metadata={"keyed_if_set": True, "min": 0, "max": 5})
    """Next-move ties break in direction order from this direction (0 E, 1 NE, 2 NW, 3 W, 4 SW, 5 SE)."""
    reference: bool = field(default=False, metadata={"keyed_if_set": True})
    """Search with the plain-Python D* Lite the compiled one reproduces (same decisions, slower): for measuring."""


class DStarLitePlanner(OnlinePlanner):
    """D* Lite with the free-space assumption and LiDAR sensing, on an unknown map."""

    name = "dstar-lite"
    family = "search-based"
    Options = DStarLiteOptions

    def _drive(self, executor: Executor, problem: NavigationProblem) -> PlanResult:
        w, h = problem.map_size
        max_steps = self.options.max_steps or 4 * w * h
        search_type = ReferenceDStarLite if self.options.reference else DStarLite
        nav = navigate(
            executor, problem, max_steps, first_direction=self.options.first_direction, search_type=search_type
        )
        search = nav.search
        return PlanResult(
            planner=self.name,
            success=nav.reached,
            path=nav.path if nav.reached else [],
            search_space=search.expansions,
            nodes_generated=search.pushes,
            failure_reason=None if nav.failure is None else nav.failure.reason,
            failure_kind=None if nav.failure is None else nav.failure.kind,
            details={
                "setting": "unknown map",
                "observed_cells": nav.observed,
                "repairs": nav.replans,
                "moves": len(nav.path) - 1,
                "lidar_range": self.options.lidar_range,
            },
            explored=CellList(np.array(search.expanded, dtype=np.int64), w),
        )
