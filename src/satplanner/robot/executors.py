"""The robot as an Executor: the Controller, a world map, and a LiDAR at the cell the robot occupies.

:class:`RobotExecutor` closes the paper's loop (Fig. 3) around a simulated tensegrity: the world
(a hex map the robot rolls on) holds the obstacles, the LiDAR scans from the robot's cell, and
each move is rolled by the :class:`~satplanner.robot.controller.Controller` with the calibrated
gait. The robot's cell is determined from its *measured* centre (the nearest cell of the ground
mapping, :meth:`~satplanner.robot.groundmap.HexGroundMap.cell`), never from the command sent, so a
roll that slipped into another cell is reported ``OFF_TARGET`` with the cell it reached.

Closed loop: before each move the Controller is re-anchored on the measured pose
(:meth:`~satplanner.robot.controller.Controller.reanchor`), so it plans the rolls from where the
robot really is, heading included, and drift does not accumulate (open loop is the Controller
alone trusting its prediction, as ``robot simulate`` rolls a path). The gait's footprints form a
slightly twisted lattice, so now and then no roll sequence ends inside the target hexagon; when
the robot is then measured in a neighbour of the target, it rolls on from there toward the
target (up to ``corrections`` times) before the move is reported.

A move into a blocked cell or off the world is ``COLLIDED`` without rolling (the robot's own
sensing refuses it). The simulated ground has no walls, so a robot whose rolls carried it into a
cell the world holds blocked is ``STOPPED`` there, saying so (a real one would have hit the obstacle).
Backends: ``kinematic`` (the calibrated kinematic model; its measured pose
is the prediction) and ``mujoco`` (physics; its measured pose is read back from the simulation).
Execution metrics (:meth:`RobotExecutor.finish`, strut lengths): rolls per move, the measured
centre's deviation from the hex path (per move, from the segment between the two cells), the
off-target arrivals and, for MuJoCo, the real-time factor.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from satplanner.errors import InputError
from satplanner.robot.actuators import Actuators
from satplanner.robot.calibration import gait_model
from satplanner.robot.controller import Controller, ControllerOptions, segment_distance
from satplanner.robot.kinematics import RollingModel
from satplanner.robot.simulation import make_robot
from satplanner.sim.executor import Executor, MoveReport, MoveStatus, refusal
from satplanner.sim.sensors import DEFAULT_LIDAR_RANGE, Lidar, Scan
from satplanner.world.hexgrid import Offset
from satplanner.world.hexmap import HexMap


class RobotExecutor(Executor):
    """A simulated tensegrity on ``world`` (see the module docstring); ``backend`` names its actuators."""

    def __init__(
        self,
        world: HexMap,
        actuators: Actuators,
        model: RollingModel,
        backend: str,
        lidar_range: int = DEFAULT_LIDAR_RANGE,
        options: ControllerOptions | None = None,
        corrections: int = 2,
    ) -> None:
        self.world = world
        self.corrections = corrections
        """Extra roll sequences toward the target when the robot was measured in a neighbouring cell instead."""
        self.corrected = 0
        self.actuators = actuators
        self.model = model
        self.backend = backend
        self.lidar = Lidar(lidar_range)
        self.lidar_range = lidar_range
        self.controller = Controller(actuators, model, options=options)
        self._cell: Offset | None = None
        self._scan: Scan | None = None
        self.reports: list[MoveReport] = []
        self.deviations: list[float] = []
        """Per carried-out move: the largest distance of the measured centre from the move's segment (L)."""
        self.busy_s = 0.0
        """CPU time spent inside :meth:`observe` and :meth:`move` (LiDAR, gait planning, the simulated robot)."""

    def start(self, start: Offset) -> None:
        self.world.check_cell(start, "start")
        self.controller.start(start)
        self._cell = (int(start[0]), int(start[1]))
        self._scan = None
        self.reports, self.deviations = [], []

    @property
    def position(self) -> Offset:
        if self._cell is None:
            raise RuntimeError("RobotExecutor.start() must come before use")
        return self._cell

    def observe(self) -> Scan:
        if self._scan is None:
            t0 = time.process_time()
            self._scan = self.lidar.scan(self.world, self.position)
            self.busy_s += time.process_time() - t0
        return self._scan

    def move(self, target: Offset) -> MoveReport:
        t0 = time.process_time()
        report = self._move(self.position, (int(target[0]), int(target[1])))
        self.reports.append(report)
        self.busy_s += time.process_time() - t0
        return report

    def _move(self, cell: Offset, target: Offset) -> MoveReport:
        refused = refusal(cell, target)
        if refused is not None:
            return refused
        if self.controller.stopped is not None:
            return MoveReport(target, MoveStatus.STOPPED, cell, f"stopped: {self.controller.stopped}")
        if not self.world.is_free(target):
            return MoveReport(target, MoveStatus.COLLIDED, cell, "the cell is blocked")
        trace_from = len(self.actuators.trace)
        rolls, here = 0, cell
        for _ in range(1 + self.corrections):
            measured = self.actuators.observe()
            if measured is not None:
                self.controller.reanchor(measured, here)
            rolled = self.controller.execute(target)
            rolls += rolled.rolls
            here = self.measured_cell()
            if rolled.status is not MoveStatus.REACHED or here == target or refusal(here, target) is not None:
                break
            self.corrected += 1  # slipped into a neighbour of the target: roll on from there
        rolled = MoveReport(rolled.target, rolled.status, rolled.position, rolled.reason, rolls, rolled.info)
        reached = here
        self._cell, self._scan = reached, None
        mapping = self.controller.mapping
        assert mapping is not None
        trace = np.array([(s.x, s.y) for s in self.actuators.trace[trace_from:]]).reshape(-1, 2)
        if len(trace):
            gap = segment_distance(trace, mapping.ground(cell), mapping.ground(target)).max()
            self.deviations.append(float(gap) / self.controller.length)
        if rolled.status is MoveStatus.STOPPED:
            return MoveReport(target, MoveStatus.STOPPED, reached, rolled.reason, rolled.rolls, rolled.info)
        if not self.world.is_free(reached):
            # The simulated ground has no walls: a robot that rolled into an obstacle's cell would have hit it.
            why = f"the robot was measured in {reached}, a cell its world holds blocked (it would have hit it)"
            self.controller.stopped = why
            return MoveReport(target, MoveStatus.STOPPED, reached, why, rolled.rolls, rolled.info)
        status = MoveStatus.REACHED if reached == target else MoveStatus.OFF_TARGET
        reason = "" if reached == target else f"the robot arrived in {reached}"
        info = {**rolled.info, "deviation": self.deviations[-1] if len(trace) else None}
        return MoveReport(target, status, reached, reason, rolled.rolls, info)

    def measured_cell(self) -> Offset:
        """The cell of the ground mapping nearest the robot's measured centre (the Controller's cell if unmeasured)."""
        measured = self.actuators.observe()
        mapping = self.controller.mapping
        if measured is None or mapping is None:
            assert self.controller.cell is not None
            return self.controller.cell
        return mapping.cell(measured.footprint)

    def finish(self) -> dict[str, Any]:
        """Execution metrics (module docstring), JSON-safe; releases the simulated robot."""
        done = [r for r in self.reports if r.status in (MoveStatus.REACHED, MoveStatus.OFF_TARGET)]
        rolls = sum(r.rolls for r in done)
        out: dict[str, Any] = {
            "backend": self.backend,
            "moves": len(done),
            "rolls": rolls,
            "rolls_per_move": rolls / len(done) if done else None,
            "mean_deviation": float(np.mean(self.deviations)) if self.deviations else None,
            "max_deviation": max(self.deviations, default=None),
            "off_target": [list(r.position) for r in done if r.status is MoveStatus.OFF_TARGET],
            "corrections": self.corrected,
            "collided": sum(r.status is MoveStatus.COLLIDED for r in self.reports),
            "stopped": self.controller.stopped,
            "executor_cpu_ms_per_move": 1000 * self.busy_s / len(done) if done else None,
            "units": "strut lengths",
        }
        if self.backend == "mujoco":
            out["realtime_factor"] = float(self.actuators.realtime_factor)  # type: ignore[attr-defined]
            out["robot_time_s"] = float(self.actuators.sim_time)  # type: ignore[attr-defined]
        self.actuators.close()
        return out


def robot_executor(
    world: HexMap,
    backend: str = "kinematic",
    lidar_range: int = DEFAULT_LIDAR_RANGE,
    model: RollingModel | None = None,
) -> RobotExecutor:
    """A fresh simulated robot of ``backend`` (kinematic | mujoco) with the calibrated gait, on ``world``."""
    if lidar_range < 1:
        raise InputError(f"LiDAR range must be at least 1, got {lidar_range}")
    model = model or gait_model()
    return RobotExecutor(world, make_robot(backend, model), model, backend, lidar_range)
