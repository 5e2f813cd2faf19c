"""Plumbing shared by the continuous real-time planners (DWA, APF) on the unknown hex map.

The robot is a point moving in the Euclidean plane of cell centres (``hexgrid.center``: neighbouring
centres one unit apart). It knows the map's bounds but not its contents: it senses with the same
LiDAR as every unknown-map planner, through the executor (:mod:`satplanner.sim.executor`), from the
cell that contains it, each time it enters a new cell, and remembers the centres of the obstacle
cells it has sensed (plus the cells just beyond the map edge within range, since the bounds are
known). A local policy sees only those remembered obstacles.

Motion goes through the executor: the trajectory is followed in sub-steps of at most ``SUBSTEP``
cell widths, mapped to the cells it passes through (``hexgrid.point_to_cell``); each new cell is
one move of the executor, and a move the world refuses (a blocked or off-map cell) ends the run
with a collision. A move that ends in another cell (slip) puts the point at that cell's centre. The cells visited, with
consecutive repeats removed, form the reported path (on success; a failed run reports no path, only
its number of ``moves`` in ``details``, like every planner); if a sub-step ever jumps between two cells
that are not neighbours, the hex line between them is inserted, so the path is always contiguous
(an inserted blocked cell is a collision too).

:func:`run_local_planner` is the loop common to both planners: command, move, goal test, progress
watchdog (``stuck``) and step budget (``budget``); a :class:`LocalPolicy` is the part each defines.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import numpy.typing as npt

from satplanner.failure import FailureKind
from satplanner.planners.base import PlanResult
from satplanner.sim.env import DEFAULT_LIDAR_RANGE
from satplanner.sim.executor import Executor, MoveStatus, NavigationProblem, record_arrival
from satplanner.sim.sensors import BLOCKED, Lidar, Scan
from satplanner.sim.watchdog import ProgressWatchdog
from satplanner.spec import Checked
from satplanner.world.hexgrid import SQRT3, Offset, center, direction_between, line, points_to_cells

SUBSTEP = 0.02
"""Longest straight piece (cell widths) when following a trajectory through the cells."""
HEX_CIRCUMRADIUS = 1.0 / SQRT3
"""Centre-to-corner distance of a cell: a disc of this radius covers the whole hexagon."""
HEX_INRADIUS = 0.5
"""Centre-to-edge distance of a cell: a disc of this radius lies inside the hexagon."""


@dataclass(frozen=True)
class LocalPlannerOptions(Checked):
    """Options shared by DWA and APF (units: cell widths, seconds of simulated time, control steps)."""

    lidar_range: int = field(default=DEFAULT_LIDAR_RANGE, metadata={"min": 1})
    """LiDAR range in cells (the same sensor as every unknown-map planner)."""
    max_steps: int = field(default=1000, metadata={"min": 1})
    """Step budget: control steps before the run fails with "budget"."""
    patience: int = field(default=80, metadata={"min": 1})
    """Control steps without getting closer to the goal (by ``min_gain``) before failing with "stuck"."""
    min_gain: float = field(default=0.05, metadata={"min": 0})
    """Smallest gain in Euclidean distance to the goal that counts as progress."""


class SensedObstacles:
    """Centres of the obstacle cells sensed so far (odd-r offset cells -> plane points), without repeats."""

    def __init__(self, map_size: tuple[int, int], lidar_range: int) -> None:
        self.map_size = map_size
        self.lidar = Lidar(lidar_range)
        self.cells: set[Offset] = set()
        self.observed: set[Offset] = set()
        """Every on-map cell the LiDAR has seen (free or blocked)."""
        self._points: list[tuple[float, float]] = []
        self._array = np.zeros((0, 2))

    def sense(self, scan: Scan) -> None:
        """Remember the new obstacles of ``scan``, and the map edge just beyond within its range."""
        xs, ys, codes = self.lidar.codes(scan)
        w, h = self.map_size
        inside = (xs >= 0) & (xs < w) & (ys >= 0) & (ys < h)
        edge = ~inside & (xs >= -1) & (xs <= w) & (ys >= -1) & (ys <= h)
        seen = codes != 0
        self.observed.update(zip(xs[seen].tolist(), ys[seen].tolist(), strict=True))
        hits = (codes == BLOCKED) | edge
        for c in zip(xs[hits].tolist(), ys[hits].tolist(), strict=True):
            if c not in self.cells:
                self.cells.add(c)
                self._points.append(center(c))
        if len(self._points) != len(self._array):
            self._array = np.array(self._points, dtype=np.float64)

    def near(self, point: tuple[float, float], radius: float) -> npt.NDArray[np.float64]:
        """``(m, 2)`` centres of the sensed obstacles within ``radius`` of ``point``."""
        if not len(self._array):
            return self._array
        d = np.hypot(self._array[:, 0] - point[0], self._array[:, 1] - point[1])
        return self._array[d <= radius]


class PlaneRobot:
    """A point robot on the unknown map: position in the plane, the cells it visited, what it sensed."""

    def __init__(self, executor: Executor, problem: NavigationProblem) -> None:
        self.executor = executor
        self.goal_cell = problem.goal
        self.goal = center(problem.goal)
        self.position = center(problem.start)
        self.cells: list[Offset] = [problem.start]
        self.obstacles = SensedObstacles(problem.map_size, executor.lidar_range)
        self.obstacles.sense(executor.observe())
        self.travelled = 0.0
        self.collision_cell: Offset | None = None

    @property
    def cell(self) -> Offset:
        """The odd-r offset cell containing the robot."""
        return self.cells[-1]

    @property
    def at_goal(self) -> bool:
        return self.cell == self.goal_cell

    def distance_to_goal(self) -> float:
        """Euclidean distance from the robot to the goal cell's centre."""
        return math.hypot(self.goal[0] - self.position[0], self.goal[1] - self.position[1])

    def follow(self, points: npt.NDArray[np.float64]) -> bool:
        """Move through ``points`` (``(n, 2)`` plane positions) in order; False on a collision.

        Stops early on reaching the goal cell, and on a collision stays at the last point before
        it. Each segment is cut into sub-steps of at most :data:`SUBSTEP`; every cell entered is
        a move of the executor and sensed from.
        """
        if self._stays_inside(points):
            return True
        fine = substeps(np.vstack([self.position, points]))
        steps = np.hypot(*np.diff(np.vstack([self.position, fine]), axis=0).T)
        cells = points_to_cells(fine)
        prev = np.vstack([self.cell, cells[:-1]])
        stop = len(fine)
        ok = True
        slipped = False
        for i in np.flatnonzero((cells != prev).any(axis=1)):
            entered = self._enter((int(cells[i, 0]), int(cells[i, 1])))
            if entered is None:
                stop, ok = int(i), False
                break
            if self.at_goal or not entered:
                stop, slipped = int(i) + 1, not entered
                break
        if slipped:
            self.position = center(self.cell)
        elif stop:
            self.position = (float(fine[stop - 1, 0]), float(fine[stop - 1, 1]))
            self.travelled += float(steps[:stop].sum())
        return ok

    def _stays_inside(self, points: npt.NDArray[np.float64]) -> bool:
        """Fast path: move if the robot and ``points`` all lie in the current cell's inscribed disc.

        The disc is convex and inside the hexagon, so the whole polyline stays in the cell.
        """
        cx, cy = center(self.cell)
        x, y = self.position
        if math.hypot(x - cx, y - cy) >= HEX_INRADIUS:
            return False
        length = 0.0
        for px, py in points.tolist():
            if math.hypot(px - cx, py - cy) >= HEX_INRADIUS:
                return False
            length += math.hypot(px - x, py - y)
            x, y = px, py
        self.position = (x, y)
        self.travelled += length
        return True

    def _enter(self, cell: Offset) -> bool | None:
        """Move into odd-r offset ``cell`` (filling a non-neighbour jump with the hex line).

        True when the robot arrived, False when it ended in another cell (slip), None on a collision.
        """
        if cell == self.cell:
            return True
        steps = [cell] if direction_between(self.cell, cell) is not None else line(self.cell, cell)[1:]
        for c in steps:
            report = self.executor.move(c)
            if report.status not in (MoveStatus.REACHED, MoveStatus.OFF_TARGET):
                self.collision_cell = c
                return None
            record_arrival(self.cells, report)
            self.obstacles.sense(self.executor.observe())
            if not report.ok:
                return False
        return True


def substeps(points: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """The polyline through ``points`` resampled so no piece exceeds :data:`SUBSTEP` (first point dropped)."""
    seg = np.diff(points, axis=0)
    n = np.maximum(1, np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / SUBSTEP)).astype(np.int64)
    owner = np.repeat(np.arange(len(seg)), n)
    t = (np.arange(len(owner)) - np.repeat(np.cumsum(n) - n, n) + 1) / np.repeat(n, n)
    out: npt.NDArray[np.float64] = points[owner] + seg[owner] * t[:, None]
    return out


class LocalPolicy(Protocol):
    """One real-time planner's local decision rule: the motion of the next control step.

    Not the paper's Controller (:mod:`satplanner.robot.controller`, which turns a hex path into
    the robot's gait): DWA's and APF's policies decide where to go next from local sensing.
    """

    def command(self, robot: PlaneRobot) -> npt.NDArray[np.float64]:
        """``(n, 2)`` plane points the robot moves through during the next control step."""
        ...


def run_local_planner(
    name: str, executor: Executor, problem: NavigationProblem, opts: LocalPlannerOptions, policy: LocalPolicy
) -> PlanResult:
    """Drive ``policy`` through ``executor`` until the goal, a collision, the stuck rule or the step budget."""
    robot = PlaneRobot(executor, problem)
    watchdog = ProgressWatchdog(opts.patience, opts.min_gain)
    watchdog.update(robot.distance_to_goal())
    kind: FailureKind | None = FailureKind.BUDGET
    steps = 0
    while steps < opts.max_steps and not robot.at_goal:
        steps += 1
        if not robot.follow(policy.command(robot)):
            kind = FailureKind.COLLISION
            break
        if not robot.at_goal and watchdog.update(robot.distance_to_goal()):
            kind = FailureKind.STUCK
            break
    if robot.at_goal:
        kind = None
    details: dict[str, object] = {
        "moves": len(robot.cells) - 1,
        "control_steps": steps,
        "trajectory_length": round(robot.travelled, 3),
        "observed_cells": len(robot.obstacles.observed),
    }
    if robot.collision_cell is not None:
        details["collision_cell"] = list(robot.collision_cell)
    return PlanResult(
        planner=name,
        success=kind is None,
        path=robot.cells if kind is None else [],
        search_space=None,
        failure_reason=None if kind is None else kind.value,
        failure_kind=kind,
        details=details,
    )
