"""The MuJoCo check: the robot built from the same parameters rolls where the kinematics predict.

Stated tolerance: after every tip the simulated centre is within 0.01 strut lengths of the
Controller's calibrated kinematic prediction, and every tip lands on the intended face.
"""

from __future__ import annotations

import os
import threading

import numpy as np
import pytest

if not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")  # offscreen rendering for the video test; set before mujoco loads
pytest.importorskip("mujoco")

from satplanner.robot.calibration import PHYSICS_SLIP, gait_model, measure_slip
from satplanner.robot.commands import CableCommand
from satplanner.robot.controller import Controller, roll_path
from satplanner.robot.physics import MujocoActuators
from satplanner.world.hexgrid import neighbor

TOLERANCE = 0.01
"""Strut lengths: how far the simulated centre may be from the prediction after a tip."""

MODEL = gait_model()
START = MODEL.robot.equilateral_faces[0]

pytestmark = pytest.mark.slow


def test_model_is_built_from_the_parameters() -> None:
    robot = MujocoActuators(MODEL, MODEL.rest(START), warmup=False)
    m = robot.mj_model
    assert (m.nbody, m.ntendon, m.nu) == (7, 24, 24)
    assert np.allclose(m.dof_damping, MODEL.robot.params.joint_damping)
    assert np.allclose(m.body_mass[1:], MODEL.robot.params.strut_mass)
    assert np.allclose(m.actuator_forcerange, [[-MODEL.robot.params.max_cable_force, 0.0]] * 24)
    # pretension: every cable pulls while the robot rests, and the robot rests on its start face
    assert (robot.data.actuator_force < 0).all()
    assert robot.face() == START


def test_rolls_six_hex_moves_onto_the_intended_faces_along_the_prediction() -> None:
    path = [(0, 0)]
    for d in (0, 1, 2, 2, 4, 5, 0):
        path.append(neighbor(path[-1], d))
    robot = MujocoActuators(MODEL, MODEL.rest(START))
    controller = Controller(robot, MODEL)
    reports = roll_path(controller, path)
    assert [r.ok for r in reports] == [True] * 7, controller.stopped  # each tip checked against its intended face
    metrics = controller.finish()
    assert metrics["commands"] == 4 * 7 and metrics["rolls_per_move"] == 2.0
    assert len(controller.reported) == 28
    assert metrics["max_tracking_error"] < TOLERANCE
    assert robot.face() == controller.state.face
    assert robot.realtime_factor > 1.0


def test_stored_calibration_matches_a_fresh_measurement() -> None:
    fresh = measure_slip(gait_model(rigid=True), rolls=3, seed=1)
    assert fresh.landed == fresh.tips == 6
    for stored, measured in zip(PHYSICS_SLIP, fresh.slip, strict=True):
        assert measured.along == pytest.approx(stored.along, abs=0.005)
        assert measured.out == pytest.approx(stored.out, abs=0.005)
        assert measured.yaw == pytest.approx(stored.yaw, abs=0.5)


def test_an_aborted_command_returns_the_cables_to_rest() -> None:
    robot = MujocoActuators(MODEL, MODEL.rest(START), warmup=False)
    tip = MODEL.rolls(START)[0].first
    abort = threading.Event()
    abort.set()
    outcome = robot.execute(CableCommand.for_tip(MODEL.robot.params, tip.cable, True), abort)
    assert outcome.aborted and not outcome.lifted and outcome.face == START
    assert np.allclose(robot.data.ctrl, MODEL.robot.rest_length)
    robot.safe_stop()
    assert np.allclose(robot.data.ctrl, MODEL.robot.rest_length)


def test_a_video_of_a_tip(tmp_path) -> None:
    from PIL import Image

    from satplanner.errors import InputError
    from satplanner.robot.video import GifRecorder

    robot = MujocoActuators(MODEL, MODEL.rest(START), warmup=False)
    try:
        recorder = GifRecorder(robot, every=0.5, size=(96, 72))
    except InputError as exc:  # no OpenGL for offscreen rendering here
        pytest.skip(str(exc))
    tip = MODEL.rolls(START)[0].first
    robot.execute(CableCommand.for_tip(MODEL.robot.params, tip.cable, True))
    out = tmp_path / "tip.gif"
    frames = recorder.save(out)
    with Image.open(out) as gif:
        assert gif.n_frames == frames > 5
