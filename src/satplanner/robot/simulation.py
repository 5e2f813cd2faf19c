"""Rolling a hex path on a simulated robot without the network (``satplanner robot simulate``).

The Controller drives a kinematic or a MuJoCo robot along the path; the result holds the hex
path on the ground, the Controller's predicted centre track and the simulated robot's own
trace, so they can be written as CSV and drawn side by side (the simulated counterpart of the
paper's Fig. 5).
"""

from __future__ import annotations

import csv
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from satplanner.errors import InputError, check_choice
from satplanner.robot.actuators import Actuators, KinematicActuators
from satplanner.robot.calibration import gait_model
from satplanner.robot.controller import Controller, ControllerOptions, polyline_distance, roll_path
from satplanner.robot.groundmap import HexGroundMap, MappingSpec
from satplanner.robot.kinematics import RollingModel
from satplanner.world.hexgrid import Offset

BACKENDS = ("kinematic", "mujoco")


def make_robot(backend: str, model: RollingModel) -> Actuators:
    """A simulated robot of ``backend`` (:data:`BACKENDS`) resting on the first equilateral face at the origin."""
    check_choice(backend, BACKENDS, "backend")
    start = model.rest(model.robot.equilateral_faces[0])
    if backend == "kinematic":
        return KinematicActuators(model, start)
    from satplanner.robot.physics import MujocoActuators

    return MujocoActuators(model, start)


@dataclass
class SimulationResult:
    """A rolled path: the cells' ground positions, the predicted track, the robot's trace, metrics."""

    backend: str
    path: list[Offset]
    path_xy: np.ndarray
    predicted: np.ndarray
    trace: np.ndarray
    """(n, 4): time, x, y, z of the simulated robot's centre."""
    metrics: dict[str, Any]

    def write_csv(self, out: Path) -> None:
        """One row per point: ``series`` (path | predicted | robot), index, cell, time, x, y, z (metres, s)."""
        with open(out, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["series", "index", "cell_x", "cell_y", "time", "x", "y", "z"])
            for i, (cell, p) in enumerate(zip(self.path, self.path_xy, strict=True)):
                w.writerow(["path", i, cell[0], cell[1], "", f"{p[0]:.6f}", f"{p[1]:.6f}", 0.0])
            for i, p in enumerate(self.predicted):
                w.writerow(["predicted", i, "", "", "", f"{p[0]:.6f}", f"{p[1]:.6f}", f"{p[2]:.6f}"])
            for i, (t, x, y, z) in enumerate(self.trace):
                w.writerow(["robot", i, "", "", f"{t:.4f}", f"{x:.6f}", f"{y:.6f}", f"{z:.6f}"])


def simulate(
    path: list[Offset],
    backend: str = "kinematic",
    model: RollingModel | None = None,
    mapping: HexGroundMap | MappingSpec | None = None,
    options: ControllerOptions | None = None,
    video: Path | None = None,
) -> SimulationResult:
    """Roll ``path`` (odd-r offset cells) with the Controller on a ``backend`` robot (``video``: mujoco only)."""
    if video is not None and backend != "mujoco":
        raise InputError("a video needs the mujoco backend")
    model = model or gait_model()
    robot = make_robot(backend, model)
    recorder = None
    if video is not None:
        from satplanner.robot.video import GifRecorder

        recorder = GifRecorder(robot)  # type: ignore[arg-type]
    controller = Controller(robot, model, mapping, options)
    wall = time.perf_counter()
    roll_path(controller, path)
    wall = time.perf_counter() - wall
    if recorder is not None and video is not None:
        recorder.save(video)
    metrics = controller.finish()
    trace = np.array([(s.time, s.x, s.y, s.z) for s in robot.trace])
    assert controller.mapping is not None
    path_xy = np.array([controller.mapping.ground(c) for c in path])
    length = model.robot.params.strut_length
    robot_deviation = polyline_distance(trace[:, 1:3], path_xy[: metrics["moves_done"] + 1]) / length
    metrics.update(
        backend=backend,
        robot_mean_deviation=float(robot_deviation.mean()),
        robot_max_deviation=float(robot_deviation.max()),
        robot_time_s=float(trace[-1, 0] - trace[0, 0]),
        wall_time_s=wall,
    )
    if backend == "mujoco":
        metrics["realtime_factor"] = robot.realtime_factor  # type: ignore[attr-defined]
    robot.close()
    return SimulationResult(backend, path, path_xy, controller.predicted_track(), trace, metrics)
