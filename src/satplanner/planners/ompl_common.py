"""Shared plumbing of the OMPL planners (``rrtstar``, ``bitstar``): the hex map as a continuous plane.

The robot plans in the Euclidean plane of the map (cell centres at unit spacing, see
:func:`satplanner.world.hexgrid.center`):

* a **state** ``(px, py)`` is valid when the cell containing it is on the map and free;
* a **motion** between two states is valid when every cell of the hex line between the
  two endpoint cells (endpoints included) is free. The same line is used to turn the
  solution into cells, so the converted path contains exactly the cells that were
  checked: each step is a neighbour move through free cells and no corner is cut;
* the solution's waypoints are converted into a contiguous hex-cell path (loops that
  the discretisation may create are cut out) whose length is reported in moves.

Reproducibility: a planner stops on a *counting* termination condition (an iteration
budget), with a wall-clock cap only as a safety net, and OMPL's RNG is seeded for every
problem from ``Problem.seed``. OMPL seeds each of its random generators from one
process-wide seed generator; reseeding it after the first use makes OMPL print
"Random number generation already started" — harmless here because every OMPL object of
a problem is created after the reseed, so the warning is muted for that one call. The
same problem and seed then give the same result within and across processes
(``tests/planners/test_ompl_planners.py`` checks both).

OMPL's logging is silenced by default (option ``log_level``).
"""

from __future__ import annotations

import math
import time
from abc import abstractmethod
from dataclasses import dataclass, field
from functools import lru_cache
from itertools import pairwise
from typing import Any, ClassVar

from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from satplanner.failure import FailureKind
from satplanner.planners.base import Planner, PlanResult, Problem
from satplanner.spec import Checked
from satplanner.world.hexgrid import SQRT3, Offset, center, line, point_to_cell
from satplanner.world.hexmap import HexMap

LOG_LEVELS: dict[str, Any] = {
    "none": ou.LOG_NONE,
    "error": ou.LOG_ERROR,
    "warn": ou.LOG_WARN,
    "info": ou.LOG_INFO,
    "debug": ou.LOG_DEBUG,
}
"""Accepted values of the ``log_level`` option."""

GOAL_TOLERANCE = 0.45
"""Radius of the goal region around the goal cell's centre: below 0.5 (the hexagon's inradius),
so every state that reaches the goal region lies inside the goal cell."""

HEX_CIRCUMRADIUS = 1.0 / SQRT3
"""Centre-to-corner distance of a hexagon whose neighbouring centres are 1 apart."""


ITERATIONS = {"min": 1}
"""The range of ``iterations``: a subclass that changes its default declares the field again with this."""


@dataclass(frozen=True)
class OmplOptions(Checked):
    """Options shared by the OMPL planners.

    ``iterations`` is the budget: the number of times the planner asks the termination
    condition whether to stop, i.e. its main-loop iterations (one sample for RRT*, one
    queue step for BIT*). ``max_time_s`` is a wall-clock safety net that should never fire
    at the defaults (``details["stopped_by"]`` says which limit ended the run).
    ``first_solution`` stops at the first exact solution instead of spending the whole
    budget improving it. ``log_level`` is OMPL's console level.
    """

    iterations: int = field(default=1000, metadata=ITERATIONS)
    """The budget: main-loop iterations of the planner."""
    max_time_s: float = field(default=1.0, metadata={"above": 0})
    """Wall-clock safety net (s); should never fire at the defaults."""
    first_solution: bool = False
    """Stop at the first exact solution instead of spending the whole budget improving it."""
    log_level: str = field(default="none", metadata={"choices": tuple(LOG_LEVELS)})
    """OMPL's console level."""


class HexPlane:
    """The continuous plane of a hex map: state validity, motion validity and path conversion."""

    def __init__(self, hexmap: HexMap) -> None:
        self.hexmap = hexmap
        self._blocked: list[bool] = hexmap.blocked.ravel().tolist()
        self._width, self._height = hexmap.width, hexmap.height
        self._segments: dict[tuple[Offset, Offset], bool] = {}
        self._cells: dict[tuple[float, float], Offset] = {}
        self.valid_states: list[Offset] = []
        """Cells of the states that a validity check found valid, in check order (BIT*'s samples)."""

    def bounds(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """``((x_low, x_high), (y_low, y_high))``: the box holding every cell of the map."""
        h, w = self.hexmap.height, self.hexmap.width
        return (-0.5, w), (-HEX_CIRCUMRADIUS, (h - 1) * SQRT3 / 2.0 + HEX_CIRCUMRADIUS)

    def cell_of(self, state: Any) -> Offset:
        """Odd-r offset cell containing an OMPL state (or any ``[x, y]`` point); cached, as a tree
        vertex takes part in many motion checks."""
        key = (state[0], state[1])
        cell = self._cells.get(key)
        if cell is None:
            cell = self._cells[key] = point_to_cell(*key)
        return cell

    def is_valid(self, state: Any) -> bool:
        """State validity: the containing cell is on the map and free."""
        cell = self.cell_of(state)
        ok = self.hexmap.is_free(cell)
        if ok:
            self.valid_states.append(cell)
        return ok

    def segment_free(self, a: Offset, b: Offset) -> bool:
        """Whether every cell of the hex line between offset cells ``a`` and ``b`` is free (cached)."""
        key = (a, b) if a <= b else (b, a)
        ok = self._segments.get(key)
        if ok is None:
            ok = self._line_free(*key)
            self._segments[key] = ok
        return ok

    def _line_free(self, a: Offset, b: Offset) -> bool:
        w, h, blocked = self._width, self._height, self._blocked
        for dx, dy in _line_steps(b[0] - a[0], b[1] - a[1], a[1] & 1):
            x, y = a[0] + dx, a[1] + dy
            if not (0 <= x < w and 0 <= y < h) or blocked[y * w + x]:
                return False
        return True

    def motion_valid(self, s1: Any, s2: Any) -> bool:
        """Motion validity between two OMPL states (see the module docstring)."""
        return self.segment_free(self.cell_of(s1), self.cell_of(s2))

    def cell_path(self, points: list[tuple[float, float]]) -> list[Offset]:
        """Contiguous hex-cell path through the waypoints, loops cut out (odd-r offset cells)."""
        cells = [self.cell_of(p) for p in points]
        out: list[Offset] = [cells[0]]
        seen = {cells[0]: 0}
        for a, b in pairwise(cells):
            for c in segment_cells(a, b)[1:]:
                if c in seen:  # a loop: go back to the first visit
                    del out[seen[c] + 1 :]
                    seen = {cell: i for i, cell in enumerate(out)}
                else:
                    seen[c] = len(out)
                    out.append(c)
        return out


def segment_cells(a: Offset, b: Offset) -> list[Offset]:
    """The hex line from ``a`` to ``b`` (odd-r offset), drawn in a canonical direction.

    Validation and conversion must see the same cells whichever way OMPL checks a motion,
    so the line is always drawn from the smaller to the larger cell and reversed if needed.
    """
    lo, hi = (a, b) if a <= b else (b, a)
    cells = [(lo[0] + dx, lo[1] + dy) for dx, dy in _line_steps(hi[0] - lo[0], hi[1] - lo[1], lo[1] & 1)]
    return cells if lo == a else cells[::-1]


@lru_cache(maxsize=1 << 16)
def _line_steps(dx: int, dy: int, parity: int) -> tuple[Offset, ...]:
    """Offset steps of :func:`satplanner.world.hexgrid.line` from a cell of row parity ``parity`` to ``(+dx, +dy)``.

    A hex line only depends on the displacement and on the start row's parity (shifting
    both ends by an even number of rows and any number of columns shifts every cell
    alike), so the lines of a whole search come from a small cache.
    """
    cells = line((0, parity), (dx, parity + dy))
    return tuple((x, y - parity) for x, y in cells)


class _HexMotionValidator(ob.MotionValidator):
    """OMPL motion validator delegating to :meth:`HexPlane.motion_valid`."""

    def __init__(self, si: Any, plane: HexPlane) -> None:
        super().__init__(si)
        self.plane = plane

    def checkMotion(self, s1: Any, s2: Any) -> bool:
        return self.plane.motion_valid(s1, s2)


class _Budget:
    """A counting termination condition with a wall-clock safety net (and optionally: first solution)."""

    def __init__(self, options: OmplOptions, planner: Any) -> None:
        self.iterations = options.iterations
        self.deadline = time.perf_counter() + options.max_time_s
        self.planner = planner if options.first_solution else None
        self.calls = 0
        self.stopped_by = "planner"

    def __call__(self) -> bool:
        self.calls += 1
        if self.calls > self.iterations:
            self.stopped_by = "iterations"
        elif time.perf_counter() > self.deadline:
            self.stopped_by = "wall_clock"
        elif self.planner is not None and math.isfinite(self.planner.bestCost().value()):
            self.stopped_by = "first_solution"
        else:
            return False
        return True


def ompl_seed(seed: int) -> int:
    """OMPL's seed for a problem seed: OMPL ignores 0, so map any int into 1..2**32-1."""
    return seed % 0xFFFFFFFF + 1


def reseed(seed: int, level: Any) -> None:
    """Reseed OMPL's seed generator with its "already started" warning muted, then set ``level``."""
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(ompl_seed(seed))
    ou.setLogLevel(level)


class OmplPlanner(Planner):
    """An OMPL geometric planner on the hex plane; subclasses choose the OMPL planner."""

    family = "sample-based"
    Options: ClassVar[type] = OmplOptions

    @abstractmethod
    def _make_planner(self, si: Any) -> Any:
        """The configured OMPL planner for space information ``si``."""

    @abstractmethod
    def _search_space(self, ss: Any, si: Any, plane: HexPlane) -> tuple[int, list[Offset]]:
        """The planner's search space after solving and the cells it covers (see each planner's docstring)."""

    def _plan(self, problem: Problem) -> PlanResult:
        opts = self.options
        reseed(problem.seed, LOG_LEVELS[opts.log_level])
        plane = HexPlane(problem.hexmap)
        ss, si = _simple_setup(plane, problem)
        planner = self._make_planner(si)
        ss.setPlanner(planner)
        budget = _Budget(opts, planner)
        ss.solve(ob.PlannerTerminationCondition(budget))
        details: dict[str, Any] = {
            "iterations": int(planner.numIterations()),
            "stopped_by": budget.stopped_by,
            "ompl_seed": ompl_seed(problem.seed),
        }
        search_space, explored = self._search_space(ss, si, plane)
        if not ss.haveExactSolutionPath():
            return PlanResult(
                planner=self.name,
                success=False,
                path=[],
                search_space=search_space,
                failure_reason=f"budget: no path after {details['iterations']} iterations ({budget.stopped_by})",
                failure_kind=FailureKind.BUDGET,
                details=details,
                explored=explored,
            )
        solution = ss.getSolutionPath()
        points = [(s[0], s[1]) for s in solution.getStates()]
        details["ompl_cost"] = float(solution.length()) if math.isfinite(solution.length()) else None
        details["waypoints"] = len(points)
        path = plane.cell_path(points)
        return PlanResult(
            planner=self.name,
            success=True,
            path=path,
            search_space=search_space,
            details=details,
            explored=explored,
        )


def _simple_setup(plane: HexPlane, problem: Problem) -> tuple[Any, Any]:
    """OMPL's SimpleSetup for ``problem`` on ``plane`` (path-length objective) and its space information."""
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    for dim, (low, high) in enumerate(plane.bounds()):
        bounds.setLow(dim, low)
        bounds.setHigh(dim, high)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(plane.is_valid)
    si.setMotionValidator(_HexMotionValidator(si, plane))
    si.setup()
    ss = og.SimpleSetup(si)
    start, goal = space.allocState(), space.allocState()
    start[0], start[1] = center(problem.start)
    goal[0], goal[1] = center(problem.goal)
    ss.setStartAndGoalStates(start, goal, GOAL_TOLERANCE)
    ss.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    return ss, si


def planner_data_vertices(ss: Any, si: Any, plane: HexPlane) -> tuple[int, list[Offset]]:
    """Number of vertices in OMPL's planner data and their distinct cells (in vertex order)."""
    data = ob.PlannerData(si)
    ss.getPlannerData(data)
    n = int(data.numVertices())
    cells = dict.fromkeys(plane.cell_of(data.getVertex(i).getState()) for i in range(n))
    return n, list(cells)
