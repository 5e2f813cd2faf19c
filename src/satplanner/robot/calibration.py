"""Measuring how real tips slip: the :class:`~satplanner.robot.kinematics.TipSlip` of each kind of tip.

The robot rolls a seeded random walk in MuJoCo. Before and after every tip its simulated state
is read back as a kinematic resting state (``RollingModel.match``: the face on the ground, the
centre's ground position, the best-fitting heading), and the centre's ground displacement and
the body's yaw are expressed in the hinge's frame; their means over the walk are the slip.
``benchmarks/robot_calibrate.py`` prints them; :data:`PHYSICS_SLIP` holds the values it gave for
the default :class:`~satplanner.robot.model.RobotParams`.
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from satplanner.robot.commands import CableCommand
from satplanner.robot.kinematics import RollingModel, TipSlip
from satplanner.robot.model import RobotParams, Tensegrity

PHYSICS_SLIP: tuple[TipSlip, TipSlip] = (TipSlip(-0.0004, 0.2187, -19.0723), TipSlip(-0.0146, 0.2772, 9.0933))
"""Measured by ``benchmarks/robot_calibrate.py`` (default parameters, 40 rolls, seed 0; spread < 0.01°, 1e-4 L)."""


@lru_cache(maxsize=8)
def gait_model(params: RobotParams | None = None, rigid: bool = False) -> RollingModel:
    """The rolling model the Controller predicts with: calibrated slip, or ideal rigid rolling.

    The stored calibration belongs to the default parameters; other parameters are calibrated
    on the spot in MuJoCo (about ten seconds). One model per setting and process (it is
    immutable, and its cached tips are what make planning a move cheap).
    """
    robot = Tensegrity(params or RobotParams())
    if rigid:
        return RollingModel(robot)
    if robot.params == RobotParams():
        return RollingModel(robot, PHYSICS_SLIP)
    return RollingModel(robot, measure_slip(RollingModel(robot)).slip)


@dataclass(frozen=True)
class SlipMeasurement:
    """Calibrated slip per kind of tip, with the spread (standard deviation) of each value."""

    slip: tuple[TipSlip, TipSlip]
    spread: tuple[TipSlip, TipSlip]
    tips: int
    landed: int
    """How many tips landed on the intended face."""


def measure_slip(model: RollingModel, rolls: int = 40, seed: int = 0) -> SlipMeasurement:
    """Roll a random walk (never straight back) in MuJoCo and average each kind of tip's slip."""
    from satplanner.robot.physics import MujocoActuators

    rigid = RollingModel(model.robot)
    start = rigid.rest(rigid.robot.equilateral_faces[0])
    physics = MujocoActuators(rigid, start)
    rng = random.Random(seed)
    samples: list[list[tuple[float, float, float]]] = [[], []]
    landed, previous = 0, None
    face = start.face
    for _ in range(rolls):
        choices = [r for r in rigid.rolls(face) if r.first.hinge != previous]
        roll = rng.choice(choices)
        for kind, tip in enumerate(roll.tips):
            before = rigid.match(tip.face, physics.nodes())
            along, out, handed = rigid.hinge_frame(before, tip.hinge)
            outcome = physics.execute(CableCommand.for_tip(rigid.robot.params, tip.cable, kind == 0))
            landed += outcome.face == tip.onto
            after = rigid.match(tip.onto, physics.nodes()).pose
            step = (after.centre[:2] - before.pose.centre[:2]) / rigid.robot.params.strut_length
            turn = after.rotation @ rigid.rigid_tip(before, tip.hinge).pose.rotation.T
            yaw = float(np.degrees(np.arctan2(turn[1, 0], turn[0, 0]))) * handed
            samples[kind].append((float(step @ along), float(step @ out), yaw))
        face, previous = roll.second.onto, roll.second.hinge
    means = tuple(TipSlip(*np.mean(s, axis=0).round(4).tolist()) for s in samples)
    spreads = tuple(TipSlip(*np.std(s, axis=0).round(4).tolist()) for s in samples)
    return SlipMeasurement(means, spreads, 2 * rolls, landed)  # type: ignore[arg-type]
