"""The Controller's kinematic prediction against MuJoCo physics over a seeded hex path (``experiment robot-physics``).

The Controller rolls a seeded random hex path (``moves`` moves, four tips each) on the MuJoCo
robot. After every tip the simulated centre is compared with the calibrated kinematic
prediction (what the Controller uses) and with ideal no-slip rigid rolling of the same tips
from the same start. Reported: the moves that landed, the errors in strut lengths, the deviation
of both tracks from the hex path, and the physics real-time factor. Needs ``satplanner[physics]``.
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from satplanner.world.hexgrid import Offset, neighbor


def random_path(moves: int, seed: int) -> list[Offset]:
    """A seeded walk of ``moves`` hex moves that avoids revisiting cells (a revisit only when boxed in)."""
    rng = random.Random(seed)
    path: list[Offset] = [(0, 0)]
    while len(path) <= moves:
        options = [n for n in (neighbor(path[-1], d) for d in range(6)) if n not in path]
        path.append(rng.choice(options) if options else neighbor(path[-1], rng.randrange(6)))
    return path


@dataclass
class PhysicsCheck:
    """One run's figures (errors and deviations in strut lengths) and the tracks to draw."""

    moves: int
    seed: int
    moves_ok: int
    tips: int
    stopped: Any
    calibrated_error: npt.NDArray[np.float64]
    rigid_error: npt.NDArray[np.float64]
    predicted_deviation: tuple[float, float]
    physics_deviation: tuple[float, float]
    rolls_per_move: float
    realtime_factor: float
    sim_time_s: float
    wall_time_s: float
    cells: npt.NDArray[np.float64]
    predicted_track: npt.NDArray[np.float64]
    rigid_track: npt.NDArray[np.float64]
    physics_trace: npt.NDArray[np.float64]

    def summary(self) -> dict[str, Any]:
        """The printed figures as JSON-ready values."""
        return {
            "moves": self.moves, "seed": self.seed, "moves_ok": self.moves_ok, "tips": self.tips,
            "calibrated_error_mean": float(self.calibrated_error.mean()),
            "calibrated_error_max": float(self.calibrated_error.max()),
            "rigid_error_mean": float(self.rigid_error.mean()), "rigid_error_max": float(self.rigid_error.max()),
            "predicted_deviation_mean_max": list(self.predicted_deviation),
            "physics_deviation_mean_max": list(self.physics_deviation),
            "rolls_per_move": self.rolls_per_move, "realtime_factor": self.realtime_factor,
            "sim_time_s": self.sim_time_s, "wall_time_s": self.wall_time_s,
        }  # fmt: skip


def physics_check(moves: int = 20, seed: int = 0) -> PhysicsCheck:
    """Roll a seeded ``moves``-move path in MuJoCo and compare it with both kinematic models."""
    from satplanner.robot.calibration import gait_model
    from satplanner.robot.controller import Controller, polyline_distance, roll_path
    from satplanner.robot.physics import MujocoActuators  # mujoco only here

    model, rigid = gait_model(), gait_model(rigid=True)
    path = random_path(moves, seed)
    robot = MujocoActuators(model, model.rest(model.robot.equilateral_faces[0]))
    start = robot.observe()
    controller = Controller(robot, model)
    reports = roll_path(controller, path)
    metrics = controller.finish()
    length = model.robot.params.strut_length
    state, rigid_ends, rigid_track = start, [], [start.pose.centre.copy()]
    for command in controller.sent:  # replay the executed tips with the rigid model from the measured start
        hinge = rigid.tip_for_cable(state.face, command.cable)
        rigid_track.extend(rigid.tip_arc(state, hinge, 12)[1:])
        state = rigid.tip(state, hinge)
        rigid_ends.append(state.footprint)
    trace = np.array([(s.x, s.y) for s in robot.trace])
    tip_centres = np.array([reported for reported, _ in controller.reported])
    assert controller.mapping is not None
    cells = np.array([controller.mapping.ground(c) for c in path])
    physics_dev = polyline_distance(trace, cells) / length
    return PhysicsCheck(
        moves=moves,
        seed=seed,
        moves_ok=sum(r.ok for r in reports),
        tips=len(controller.sent),
        stopped=metrics["stopped"],
        calibrated_error=controller.tracking_errors(),
        rigid_error=np.linalg.norm(tip_centres - np.array(rigid_ends), axis=1) / length,
        predicted_deviation=(float(metrics["mean_deviation"]), float(metrics["max_deviation"])),
        physics_deviation=(float(physics_dev.mean()), float(physics_dev.max())),
        rolls_per_move=float(metrics["rolls_per_move"]),
        realtime_factor=float(robot.realtime_factor),
        sim_time_s=float(robot.sim_time),
        wall_time_s=float(robot.wall_time),
        cells=cells,
        predicted_track=controller.predicted_track(),
        rigid_track=np.array(rigid_track),
        physics_trace=trace,
    )


def plot_physics(check: PhysicsCheck, out: Path) -> Path:
    """Left: the hex path and the three tracks; right: the prediction error after each tip. Writes ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 5))
    c, t, r, p = check.cells, check.predicted_track, check.rigid_track, check.physics_trace
    ax.plot(c[:, 0], c[:, 1], "o-", color="#2b5ea7", ms=3, label="hex path")
    ax.plot(t[:, 0], t[:, 1], "-", color="#e07b00", label="calibrated kinematics")
    ax.plot(r[:, 0], r[:, 1], ":", color="grey", label="rigid no-slip kinematics")
    ax.plot(p[:, 0], p[:, 1], "--", color="#1a9850", label="MuJoCo")
    ax.set_aspect("equal")
    ax.set_xlabel("ground x")
    ax.set_ylabel("ground y")
    ax.set_title(f"{check.moves}-move path (seed {check.seed})")
    ax.legend(fontsize=8)
    tips = np.arange(1, len(check.rigid_error) + 1)
    bx.semilogy(tips, check.rigid_error, ".-", color="grey", label="rigid no-slip")
    bx.semilogy(tips[: len(check.calibrated_error)], np.maximum(check.calibrated_error, 1e-6), ".-",
                color="#e07b00", label="calibrated")  # fmt: skip
    bx.set_xlabel("tip")
    bx.set_ylabel("|physics centre − prediction| (strut lengths)")
    bx.set_title(f"prediction error after each tip; physics {check.realtime_factor:.0f}× real time")
    bx.legend(fontsize=8)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
