"""The Artificial Potential Field (Khatib 1986) on the unknown hex map.

The robot descends the potential ``U = U_att + sum U_rep`` in fixed-length gradient steps in the
plane of cell centres:

* attractive (quadratic near the goal, conic beyond ``attractive_radius`` so far goals do not
  dominate): force ``-attractive_gain * (p - g)``, its magnitude capped at ``attractive_gain * attractive_radius``;
* repulsive, for every *sensed* obstacle cell whose surface (centre distance minus the cell's
  circumradius) is within ``influence_radius``: Khatib's
  ``repulsive_gain * (1/rho - 1/rho0) / rho**2`` along the direction away from the obstacle.

Each control step moves ``step_size`` along the total force. Where attraction and repulsion cancel
(a local minimum, e.g. inside a U-shaped obstacle facing the goal) the robot stops or oscillates
and the run fails with "stuck". Sensing, cell conversion, collision and the give-up rules are those of
:mod:`satplanner.planners.continuous`. Search space: not applicable (None), as in the paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from satplanner.planners.base import OnlinePlanner, PlanResult
from satplanner.planners.continuous import HEX_CIRCUMRADIUS, LocalPlannerOptions, PlaneRobot, run_local_planner
from satplanner.sim.executor import Executor, NavigationProblem

MIN_RHO = 1e-3
"""Floor of the obstacle-surface distance, so the repulsion stays finite on contact."""


@dataclass(frozen=True)
class APFOptions(LocalPlannerOptions):
    """APF parameters (cell widths); defaults tuned by ``benchmarks/tune_realtime.py``."""

    step_size: float = field(default=0.05, metadata={"above": 0})
    """Length of one gradient step (cells); one step is one control step of ``max_steps``/``patience``."""
    attractive_gain: float = field(default=1.0, metadata={"above": 0})
    """Gain of the goal's attraction."""
    attractive_radius: float = field(default=1.0, metadata={"above": 0})
    """Distance to the goal beyond which the attraction stops growing (quadratic -> conic)."""
    repulsive_gain: float = field(default=0.03, metadata={"min": 0})
    """Gain of the obstacles' repulsion."""
    influence_radius: float = field(default=2.0, metadata={"above": 0})
    """Obstacles whose surface is farther than this (cells) exert no force (Khatib's rho0)."""


class APFPolicy:
    """Gradient descent on the potential of the goal and the sensed obstacles."""

    def __init__(self, opts: APFOptions) -> None:
        self.o = opts

    def force(self, robot: PlaneRobot) -> npt.NDArray[np.float64]:
        """The total force (negative potential gradient) at the robot's position."""
        o = self.o
        p = np.array(robot.position)
        to_goal = np.array(robot.goal) - p
        dist = float(np.hypot(*to_goal))
        total = o.attractive_gain * to_goal * min(1.0, o.attractive_radius / dist) if dist > 0 else np.zeros(2)
        obstacles = robot.obstacles.near(robot.position, o.influence_radius + HEX_CIRCUMRADIUS)
        if len(obstacles):
            away = p - obstacles
            centre = np.hypot(away[:, 0], away[:, 1])
            rho = np.maximum(centre - HEX_CIRCUMRADIUS, MIN_RHO)
            magnitude = o.repulsive_gain * (1.0 / rho - 1.0 / o.influence_radius) / rho**2
            total = total + (magnitude / np.maximum(centre, MIN_RHO)) @ away
        return total

    def command(self, robot: PlaneRobot) -> npt.NDArray[np.float64]:
        """One step of ``step_size`` along the force (no move where the force vanishes)."""
        f = self.force(robot)
        norm = math.hypot(f[0], f[1])
        p = np.array(robot.position)
        step = f * (self.o.step_size / norm) if norm > 1e-12 else np.zeros(2)
        return (p + step)[None, :]


class APF(OnlinePlanner):
    """Artificial Potential Field on the unknown map (see the module docstring)."""

    name = "apf"
    family = "real-time"
    Options = APFOptions

    def _drive(self, executor: Executor, problem: NavigationProblem) -> PlanResult:
        opts: APFOptions = self.options
        return run_local_planner(self.name, executor, problem, opts, APFPolicy(opts))
