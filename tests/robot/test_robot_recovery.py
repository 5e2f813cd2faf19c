"""Recovery of a robot an interrupted drive left on an isosceles face (between two cells)."""

from __future__ import annotations

import pytest

from satplanner.robot.actuators import KinematicActuators
from satplanner.robot.calibration import gait_model
from satplanner.robot.commands import CableCommand
from satplanner.robot.controller import Controller, roll_path
from satplanner.robot.recovery import RECOVERY_MOVE, recover, recovery_tip

MODEL = gait_model()


@pytest.mark.parametrize("roll", [0, 1, 2])
def test_a_half_roll_is_finished_or_undone_and_a_drive_starts_there(roll: int) -> None:
    start = MODEL.robot.equilateral_faces[0]
    robot = KinematicActuators(MODEL, MODEL.rest(start))
    tip = MODEL.rolls(start)[roll].first
    robot.execute(CableCommand.for_tip(MODEL.robot.params, tip.cable, True))
    assert not MODEL.robot.is_equilateral(robot.face())  # between cells: no drive can start
    with pytest.raises(Exception, match="equilateral"):
        Controller(robot, MODEL).start((0, 0))
    planned = recovery_tip(MODEL, robot.face())
    outcome = recover(robot, MODEL)
    assert outcome is not None and planned is not None and outcome.face == planned.onto
    assert MODEL.robot.is_equilateral(robot.face())
    assert recover(robot, MODEL) is None  # nothing more to do
    controller = Controller(robot, MODEL)
    roll_path(controller, [(0, 0), (1, 0)])
    assert controller.finish()["moves_done"] == 1


def test_the_recovery_command_belongs_to_no_move() -> None:
    start = MODEL.robot.equilateral_faces[0]
    robot = KinematicActuators(MODEL, MODEL.rest(start))
    tip = MODEL.rolls(start)[0].first
    robot.execute(CableCommand.for_tip(MODEL.robot.params, tip.cable, True))
    sent: list[CableCommand] = []
    original = robot.execute

    def spy(command, abort=None):
        sent.append(command)
        return original(command, abort)

    robot.execute = spy  # type: ignore[method-assign]
    recover(robot, MODEL)
    assert [(c.move, c.last) for c in sent] == [(RECOVERY_MOVE, False)]
