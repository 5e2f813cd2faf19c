"""The Dynamic Window Approach (Fox, Burgard & Thrun 1997) on the unknown hex map.

A unicycle robot (position, yaw, forward velocity ``v``, yaw rate ``w``) chooses, every control
step ``dt``, the command ``(v, w)`` that maximises

    G(v, w) = heading_weight * heading + clearance_weight * clearance + velocity_weight * velocity

over the *dynamic window*: the velocities reachable within one ``dt`` under the acceleration
limits, intersected with the velocity limits. Each candidate is simulated at constant ``(v, w)``
for ``predict_time`` seconds (the circular-arc assumption of the original paper). ``dist(v, w)`` is
the distance driven along the arc before it first comes closer than one cell's circumradius (plus
``robot_radius``) to a sensed obstacle centre; as in Fox et al., a velocity is admissible only if
the robot can still stop before that point, ``v <= sqrt(2 * dist * max_accel)``. The three terms
are each normalised to [0, 1]:

* heading — ``1 - |angle between yaw and bearing to the goal| / pi``, taken (as in Fox et al.) at the
  pose reached after this control step followed by a full-deceleration stop;
* clearance — ``dist(v, w)`` capped at ``clearance_cap``, divided by it;
* velocity — ``v / max_speed``.

This is the formulation commonly used in practice (e.g. PythonRobotics' ``dynamic_window_approach``),
written here for the hex plane (cell widths, seconds). The robot senses only with its LiDAR
(:mod:`satplanner.planners.continuous`), so it falls into local minima such as U-shaped
obstacles; the run then fails with "stuck". Search space: not applicable (None), as in the paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from satplanner.planners.base import OnlinePlanner, PlanResult
from satplanner.planners.continuous import HEX_CIRCUMRADIUS, LocalPlannerOptions, PlaneRobot, run_local_planner
from satplanner.sim.executor import Executor, NavigationProblem
from satplanner.world.hexgrid import center

ARC_RESOLUTION = 0.05
"""Spacing (cell widths) of the points of the executed arc handed to the robot."""


@dataclass(frozen=True)
class DWAOptions(LocalPlannerOptions):
    """DWA parameters (cell widths, seconds, radians); defaults tuned by ``benchmarks/tune_realtime.py``."""

    max_speed: float = field(default=1.0, metadata={"above": 0})
    """Top forward speed (cells/s); the robot never drives backwards (min speed 0)."""
    max_yaw_rate: float = field(default=1.0, metadata={"above": 0})
    """Top yaw rate (rad/s)."""
    max_accel: float = field(default=2.0, metadata={"above": 0})
    """Forward acceleration limit (cells/s²), which sets the window's velocity extent."""
    max_yaw_accel: float = field(default=6.0, metadata={"above": 0})
    """Yaw acceleration limit (rad/s²)."""
    dt: float = field(default=0.2, metadata={"above": 0})
    """Control period (s): one command per step, the unit of ``max_steps`` and ``patience``."""
    predict_time: float = field(default=1.6, metadata={"above": 0})
    """Horizon of each simulated arc (s)."""
    v_samples: int = field(default=5, metadata={"min": 2})
    """Velocities sampled across the window."""
    w_samples: int = field(default=11, metadata={"min": 2})
    """Yaw rates sampled across the window."""
    heading_weight: float = 0.1
    """Weight of the heading term (facing the goal) in an arc's score."""
    clearance_weight: float = 2.0
    """Weight of the clearance term (distance to the nearest obstacle) in an arc's score."""
    velocity_weight: float = 1.0
    """Weight of the forward-speed term in an arc's score."""
    clearance_cap: float = field(default=1.5, metadata={"above": 0})
    """Clearance beyond this (cells) scores the same as this."""
    robot_radius: float = field(default=0.05, metadata={"min": 0})
    """Safety margin added to the obstacle radius (the robot itself is a point rolling between cells)."""


class DWAPolicy:
    """The dynamic window and its objective; keeps the robot's yaw and current velocities."""

    def __init__(self, opts: DWAOptions, problem: NavigationProblem) -> None:
        self.o = opts
        (sx, sy), (gx, gy) = center(problem.start), center(problem.goal)
        self.yaw = math.atan2(gy - sy, gx - sx)  # the robot starts at rest, facing the goal
        self.v = 0.0
        self.w = 0.0
        self.horizon = max(1, round(opts.predict_time / opts.dt))
        v_grid, w_grid = np.meshgrid(np.linspace(0, 1, opts.v_samples), np.linspace(0, 1, opts.w_samples))
        self._v_grid, self._w_grid = v_grid.ravel(), w_grid.ravel()

    def window(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Sampled velocities and yaw rates reachable within one ``dt`` (the dynamic window)."""
        o = self.o
        v_lo, v_hi = max(0.0, self.v - o.max_accel * o.dt), min(o.max_speed, self.v + o.max_accel * o.dt)
        w_lo = max(-o.max_yaw_rate, self.w - o.max_yaw_accel * o.dt)
        w_hi = min(o.max_yaw_rate, self.w + o.max_yaw_accel * o.dt)
        return v_lo + (v_hi - v_lo) * self._v_grid, w_lo + (w_hi - w_lo) * self._w_grid

    def rollout(
        self, start: tuple[float, float], v: npt.NDArray[np.float64], w: npt.NDArray[np.float64]
    ) -> npt.NDArray[np.float64]:
        """Unicycle arcs at constant ``(v, w)`` over the horizon: ``(k, horizon, 2)`` points, one per ``dt``."""
        dt = self.o.dt
        yaw = self.yaw + np.outer(w, np.arange(1, self.horizon + 1) * dt)
        xs = start[0] + np.cumsum(v[:, None] * np.cos(yaw) * dt, axis=1)
        ys = start[1] + np.cumsum(v[:, None] * np.sin(yaw) * dt, axis=1)
        return np.stack([xs, ys], axis=-1)

    def command(self, robot: PlaneRobot) -> npt.NDArray[np.float64]:
        """Pick the best admissible ``(v, w)``, apply it for one ``dt``, return the points driven through."""
        o = self.o
        v, w = self.window()
        arcs = self.rollout(robot.position, v, w)
        dist = self.free_distance(robot, arcs, v)
        admissible = v <= np.sqrt(2.0 * dist * o.max_accel)  # Fox et al.: the robot can still stop in time
        if admissible.any():
            # Fox et al.: heading at the pose reached after this interval plus a full-deceleration stop.
            k = np.minimum(np.ceil((o.dt + v / o.max_accel) / o.dt).astype(np.int64), self.horizon) - 1
            pose = arcs[np.arange(len(v)), k]
            bearing = np.arctan2(robot.goal[1] - pose[:, 1], robot.goal[0] - pose[:, 0])
            off = (bearing - self.yaw - w * (k + 1) * o.dt + math.pi) % (2 * math.pi) - math.pi
            heading = 1.0 - np.abs(off) / math.pi
            clearance = np.minimum(dist, o.clearance_cap) / o.clearance_cap
            score = o.heading_weight * heading + o.clearance_weight * clearance + o.velocity_weight * v / o.max_speed
            best = int(np.argmax(np.where(admissible, score, -np.inf)))
            self.v, self.w = float(v[best]), float(w[best])
        else:  # nothing admissible: brake as hard as the window allows
            self.v = max(0.0, self.v - o.max_accel * o.dt)
        return self.drive(robot.position)

    def drive(self, start: tuple[float, float]) -> npt.NDArray[np.float64]:
        """Apply the chosen ``(v, w)`` for one ``dt`` from ``start``: the points driven through (updates yaw)."""
        fine = max(1, math.ceil(self.v * self.o.dt / ARC_RESOLUTION))
        h = self.o.dt / fine
        x, y = start
        points = np.empty((fine, 2))
        for i in range(fine):
            self.yaw += self.w * h
            x += self.v * math.cos(self.yaw) * h
            y += self.v * math.sin(self.yaw) * h
            points[i] = x, y
        return points

    def free_distance(
        self, robot: PlaneRobot, arcs: npt.NDArray[np.float64], v: npt.NDArray[np.float64]
    ) -> npt.NDArray[np.float64]:
        """Per arc, the distance driven before it first hits a sensed obstacle (``inf`` if it never does).

        An obstacle is hit when the arc comes within the cell circumradius plus ``robot_radius`` of its
        centre, or, if the robot is already that close, when it comes any closer.
        """
        o = self.o
        reach = o.max_speed * o.predict_time + HEX_CIRCUMRADIUS + o.robot_radius  # no arc gets farther
        obstacles = robot.obstacles.near(robot.position, reach)
        if not len(obstacles):
            return np.full(len(v), np.inf)
        now = np.hypot(obstacles[:, 0] - robot.position[0], obstacles[:, 1] - robot.position[1])
        limit = np.minimum(HEX_CIRCUMRADIUS + o.robot_radius, now - 1e-9)
        d = np.hypot(arcs[..., None, 0] - obstacles[:, 0], arcs[..., None, 1] - obstacles[:, 1])
        hit = (d < limit).any(axis=2)
        first = np.argmax(hit, axis=1)
        return np.where(hit.any(axis=1), first * v * o.dt, np.inf)


class DWA(OnlinePlanner):
    """Dynamic Window Approach on the unknown map (see the module docstring)."""

    name = "dwa"
    family = "real-time"
    Options = DWAOptions

    def _drive(self, executor: Executor, problem: NavigationProblem) -> PlanResult:
        opts: DWAOptions = self.options
        return run_local_planner(self.name, executor, problem, opts, DWAPolicy(opts, problem))
