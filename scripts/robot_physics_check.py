"""Kinematic prediction against MuJoCo physics over a 20-move hex path, and the physics real-time factor.

    PYTHONPATH=src python scripts/robot_physics_check.py [--moves 20 --seed 0 --out docs/img/robot-physics.png]

The Controller rolls a seeded random 20-move hex path on the MuJoCo robot. After every tip the
simulated centre is compared with the calibrated kinematic prediction (what the Controller
uses) and with ideal no-slip rigid rolling of the same tips from the same start. Prints the
errors (strut lengths), the deviation of both from the hex path, and the real-time factor
(simulated seconds per wall second inside the physics).
"""

from __future__ import annotations

import argparse
import random

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from satplanner.robot.calibration import gait_model
from satplanner.robot.controller import Controller, polyline_distance, roll_path
from satplanner.robot.physics import MujocoActuators
from satplanner.world.hexgrid import neighbor


def random_path(moves: int, seed: int) -> list[tuple[int, int]]:
    """A seeded walk of ``moves`` hex moves that never revisits a cell (restarts its choice if stuck)."""
    rng = random.Random(seed)
    path = [(0, 0)]
    while len(path) <= moves:
        options = [n for n in (neighbor(path[-1], d) for d in range(6)) if n not in path]
        path.append(rng.choice(options) if options else neighbor(path[-1], rng.randrange(6)))
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--moves", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="docs/img/robot-physics.png")
    args = ap.parse_args()

    model, rigid = gait_model(), gait_model(rigid=True)
    path = random_path(args.moves, args.seed)
    robot = MujocoActuators(model, model.rest(model.robot.equilateral_faces[0]))
    start = robot.observe()
    controller = Controller(robot, model)
    reports = roll_path(controller, path)
    metrics = controller.finish()
    print(
        f"{sum(r.ok for r in reports)}/{len(reports)} moves, {len(controller.sent)} tips, stopped: {metrics['stopped']}"
    )

    # replay the executed tips with both models from the robot's measured start
    length = model.robot.params.strut_length
    state_rigid, rigid_ends, rigid_track = start, [], [start.pose.centre.copy()]
    for command in controller.sent:
        hinge = rigid.tip_for_cable(state_rigid.face, command.cable)
        rigid_track.extend(rigid.tip_arc(state_rigid, hinge, 12)[1:])
        state_rigid = rigid.tip(state_rigid, hinge)
        rigid_ends.append(state_rigid.footprint)
    trace = np.array([(s.x, s.y) for s in robot.trace])
    tip_centres = np.array([reported for reported, _ in controller.reported])
    rigid_error = np.linalg.norm(tip_centres - np.array(rigid_ends), axis=1) / length
    calibrated_error = controller.tracking_errors()
    assert controller.mapping is not None
    cells = np.array([controller.mapping.ground(c) for c in path])
    robot_dev = polyline_distance(trace, cells) / length
    print("physics centre vs prediction after each tip (strut lengths):")
    print(f"  calibrated kinematics: mean {calibrated_error.mean():.4f} max {calibrated_error.max():.4f}")
    print(f"  rigid no-slip kinematics: mean {rigid_error.mean():.3f} max {rigid_error.max():.3f}")
    print("deviation from the hex path (strut lengths):")
    print(f"  predicted track: mean {metrics['mean_deviation']:.3f} max {metrics['max_deviation']:.3f}")
    print(f"  physics trace: mean {robot_dev.mean():.3f} max {robot_dev.max():.3f}")
    print(
        f"rolls per hex move {metrics['rolls_per_move']:.2f}; real-time factor {robot.realtime_factor:.1f}x "
        f"({robot.sim_time:.0f} s simulated in {robot.wall_time:.1f} s)"
    )

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 5))
    ax.plot(cells[:, 0], cells[:, 1], "o-", color="#2b5ea7", ms=3, label="hex path")
    track = controller.predicted_track()
    ax.plot(track[:, 0], track[:, 1], "-", color="#e07b00", label="calibrated kinematics")
    rt = np.array(rigid_track)
    ax.plot(rt[:, 0], rt[:, 1], ":", color="grey", label="rigid no-slip kinematics")
    ax.plot(trace[:, 0], trace[:, 1], "--", color="#1a9850", label="MuJoCo")
    ax.set_aspect("equal")
    ax.set_title(f"{args.moves}-move path (seed {args.seed})")
    ax.legend(fontsize=8)
    bx.semilogy(np.arange(1, len(rigid_error) + 1), rigid_error, ".-", color="grey", label="rigid no-slip")
    bx.semilogy(
        np.arange(1, len(calibrated_error) + 1),
        np.maximum(calibrated_error, 1e-6),
        ".-",
        color="#e07b00",
        label="calibrated",
    )
    bx.set_xlabel("tip")
    bx.set_ylabel("|physics centre − prediction| (strut lengths)")
    bx.set_title(f"prediction error after each tip; physics {robot.realtime_factor:.0f}× real time")
    bx.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
