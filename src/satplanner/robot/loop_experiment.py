"""The closed loop against open-loop rolling, on a long navigation (``satplanner experiment robot-loop``).

A sensing planner navigates a long trial through the robot executor (:mod:`satplanner.robot.executors`:
the cell from the measured centre, the Controller re-anchored on the measured pose before each
move). The cells it drove are then rolled again, open loop, by the Controller alone on a fresh
robot of the same backend (as ``robot simulate`` does: predicted from the start, never corrected).
Reported for both: the robot's centre track, its largest distance from the hex path (strut
lengths), and the moves whose measured end cell is not the intended one; for the closed loop also
the rolls, the real-time factor (MuJoCo) and the wall time. The figure draws the world's
obstacles near the path, the planned cells, the open-loop track and the closed-loop track (in the
spirit of the paper's Fig. 5(b)-(e)).

``prediction`` is the rolling model the Controller predicts with, in both runs: ``calibrated``
(the default: the slip measured in MuJoCo) or ``rigid`` (ideal rigid rolling, no slip: a
Controller whose model does not match its robot, as on a robot that was never calibrated or on
other ground). On MuJoCo the simulated robot is the same either way, so the rigid prediction
shows what each loop does when the prediction and the robot part (on the kinematic backend the
robot *is* the model, so the two never part).

The default trial is a serpentine: ``turns`` walls across a ``width``-wide corridor, open at
alternate ends, so the path doubles back ``turns`` times (about ``(turns + 1) * width`` moves).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from satplanner.errors import check_choice
from satplanner.planners.base import OnlinePlanner, PlanResult
from satplanner.robot.calibration import gait_model
from satplanner.robot.controller import Controller, polyline_distance, roll_path
from satplanner.robot.executors import robot_executor
from satplanner.robot.kinematics import RollingModel
from satplanner.robot.simulation import make_robot
from satplanner.sim.executor import NavigationProblem
from satplanner.sim.grid import on_grid
from satplanner.world.hexgrid import Offset
from satplanner.world.hexmap import HexMap


def serpentine(width: int, turns: int, gap: int = 2) -> tuple[HexMap, Offset, Offset]:
    """A map of ``turns`` walls 3 rows apart, each leaving a ``gap``-cell opening at alternate ends; start, goal."""
    height = 3 * turns + 3
    grid = np.zeros((height, width), dtype=bool)
    for k in range(turns):
        row = 3 * (k + 1)
        grid[row, :] = True
        if k % 2 == 0:
            grid[row, width - gap :] = False
        else:
            grid[row, :gap] = False
    start, goal = (1, 1), ((width - 2) if turns % 2 == 0 else 1, height - 2)
    return HexMap(grid, f"serpentine-{width}x{turns}"), start, goal


@dataclass
class LoopRun:
    """One rolled path: the cells, the robot's centre track (n, 2, metres), the deviation and the off-target moves."""

    cells: list[Offset]
    track: np.ndarray
    max_deviation: float
    mean_deviation: float
    off_target: list[int] = field(default_factory=list)
    """Indices of the moves whose measured end cell is not the intended one."""
    metrics: dict[str, Any] = field(default_factory=dict)


PREDICTIONS = ("calibrated", "rigid")


def prediction_model(prediction: str) -> RollingModel:
    """The Controller's rolling model for ``prediction`` (:data:`PREDICTIONS`; module docstring)."""
    check_choice(prediction, PREDICTIONS, "prediction")
    return gait_model(rigid=prediction == "rigid")


def run_loop_experiment(
    world: HexMap,
    start: Offset,
    goal: Offset,
    planner: OnlinePlanner,
    backend: str = "mujoco",
    prediction: str = "calibrated",
) -> tuple[PlanResult, LoopRun, LoopRun]:
    """Closed-loop navigation, then the same cells rolled open loop; see the module docstring.

    The planner first drives the same trial once on the grid simulator, untimed and discarded (as
    the benchmark warms a planner up): the process's one-off costs, such as loading the compiled
    kernels the LiDAR and the agent share, then fall on no move of the measured run.
    """
    model = prediction_model(prediction)
    planner.drive(*on_grid(world, start, goal, planner.lidar_range))
    executor = robot_executor(world, backend, planner.lidar_range, model)
    wall = time.perf_counter()
    result = planner.drive(executor, NavigationProblem(start, goal, (world.width, world.height)))
    wall = time.perf_counter() - wall
    mapping = executor.controller.mapping
    assert mapping is not None
    length = executor.model.robot.params.strut_length
    closed_track = np.array([(s.x, s.y) for s in executor.actuators.trace])
    cells = [start] + [r.position for r in executor.reports if r.status.value in ("reached", "off-target")]
    off = [i for i, r in enumerate(executor.reports) if r.status.value == "off-target"]
    metrics = executor.finish()
    metrics["wall_time_s"] = wall
    vertices = np.array([mapping.ground(c) for c in cells])
    gap = polyline_distance(closed_track, vertices) / length
    closed = LoopRun(cells, closed_track, float(gap.max()), float(gap.mean()), off, metrics)
    open_run = _open_loop(cells, backend, model, mapping.to_dict())
    return result, closed, open_run


def _open_loop(cells: list[Offset], backend: str, model: RollingModel, fitted: dict[str, Any]) -> LoopRun:
    """Roll ``cells`` with the Controller alone on a fresh robot; measure where it really ended each move."""
    robot = make_robot(backend, model)
    controller = Controller(robot, model)
    t0 = time.perf_counter()
    if len(cells) > 1:
        roll_path(controller, cells)
    wall = time.perf_counter() - t0
    mapping = controller.mapping
    assert mapping is not None
    track = np.array([(s.x, s.y) for s in robot.trace])
    length = model.robot.params.strut_length
    vertices = np.array([mapping.ground(c) for c in cells])
    gap = polyline_distance(track, vertices) / length
    measured = [mapping.cell(p) for p in _move_end_points(controller, robot)]
    off = [i for i, (m, c) in enumerate(zip(measured, cells[1:], strict=False)) if m != c]
    robot.close()
    return LoopRun(cells, track, float(gap.max()), float(gap.mean()), off, {"wall_time_s": wall, "mapping": fitted})


def _move_end_points(controller: Controller, robot: Any) -> list[np.ndarray]:
    """The robot's measured centre after each completed move (from the outcome reported by its last tip)."""
    points = [np.array(r) for r, _ in controller.reported]
    tips_per_move = [2 * m.rolls for m in controller.moves if m.ok]
    out, k = [], 0
    for n in tips_per_move:
        k += n
        out.append(points[k - 1])
    return out


def plot_loop(
    world: HexMap,
    closed: LoopRun,
    open_run: LoopRun,
    mapping: dict[str, Any],
    out: Path,
    prediction: str = "calibrated",
) -> None:
    """The planned cells, the open-loop and the closed-loop track over the world's obstacles near the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import RegularPolygon

    from satplanner.robot.groundmap import HexGroundMap

    ground = HexGroundMap(
        tuple(mapping["anchor"]),  # type: ignore[arg-type]
        tuple(mapping["origin"]),  # type: ignore[arg-type]
        float(mapping["cell_size_m"]),
        math.radians(float(mapping["heading_deg"])),
    )
    fig, ax = plt.subplots(figsize=(9, 8))
    radius = ground.scale / math.sqrt(3)
    near = {(x + dx, y + dy) for x, y in closed.cells for dx in (-1, 0, 1) for dy in (-1, 0, 1)}
    for x, y in sorted(near):
        if world.in_bounds((x, y)) and not world.is_free((x, y)):
            ax.add_patch(
                RegularPolygon(
                    tuple(ground.ground((x, y))),
                    6,
                    radius=radius,
                    orientation=ground.heading,
                    facecolor="#555555",
                    edgecolor="#333333",
                )
            )
    for c in closed.cells:
        ax.add_patch(
            RegularPolygon(
                tuple(ground.ground(c)),
                6,
                radius=radius,
                orientation=ground.heading,
                facecolor="#eef3fb",
                edgecolor="#9db3d6",
                lw=0.5,
            )
        )
    centres = np.array([ground.ground(c) for c in closed.cells])
    ax.plot(centres[:, 0], centres[:, 1], ".", color="#2b5ea7", ms=3, label="planned cells (centres)")
    for run, name, color in ((open_run, "open loop", "#d73027"), (closed, "closed loop", "#1a9850")):
        label = f"{name}: max {run.max_deviation:.2f} L from the path, {len(run.off_target)} moves off"
        ax.plot(run.track[:, 0], run.track[:, 1], "-", color=color, lw=1.0, label=label)
    ax.plot(*centres[0], "s", color="black", ms=8, label="start")
    ax.plot(*centres[-1], "*", color="crimson", ms=12, label="goal")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, east)")
    ax.set_ylabel("y (m, north)")
    ax.set_title(f"{len(closed.cells) - 1} moves on {world.name}, {prediction} prediction", fontsize=10)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=130)
    plt.close(fig)


def navigate_over_faulty_link(trials: int, faults: Any, planner: OnlinePlanner, key: bytes) -> list[dict[str, Any]]:
    """``trials`` navigations across a serpentine through a lossy relay (:class:`~satplanner.robot.faultlink.Faults`).

    Each trial is a fresh kinematic robot serving the world on loopback, reached through a
    :class:`~satplanner.robot.faultlink.FaultyLink` with its own seed. Both sides are counted:
    the cable commands the robot carried out (its own record) and those the Controller sent, and
    the rolls the agent's reports add up to — a double or a missing roll shows as a difference.
    """
    from satplanner.robot.actuators import KinematicActuators
    from satplanner.robot.faultlink import FaultyLink
    from satplanner.robot.onboard import Onboard
    from satplanner.robot.remote import RemoteExecutor
    from satplanner.robot.server import RobotServer

    world, start, goal = serpentine(10, 1)
    model = gait_model()
    rows = []
    for seed in range(trials):
        robot = KinematicActuators(model, model.rest(model.robot.equilateral_faces[0]))
        server = RobotServer(robot, key)
        Onboard(world, start, robot, model).attach(server)
        server.start()
        link = FaultyLink(server.address, faults, seed=seed)
        executor = RemoteExecutor(link.address, key, reconnect_for=0.0)
        try:
            t0 = time.perf_counter()
            result = planner.drive(executor, NavigationProblem(start, goal, (world.width, world.height)))
            wall = time.perf_counter() - t0
            stats = executor.finish()
        finally:
            link.stop()
            server.stop()
        executed = [e for e in server.executed if not e.aborted]
        ids = [(e.sid, e.id) for e in executed]
        rows.append({
            "seed": seed, "success": result.success, "moves": stats["moves"], "rolls_reported": stats["rolls"],
            "commands_sent": stats["link"]["cable_commands"], "commands_executed": len(executed),
            "executed_twice": len(ids) - len(set(ids)), "retransmissions": stats["link"]["retransmissions"],
            "faults": dict(link.counts), "wall_time_s": wall,
        })  # fmt: skip
    return rows
