"""Recovering a robot that an interrupted drive left between two cells, on an isosceles face.

A hex move is four tips (two two-step rolls, paper Section III); a drive that stops after an
odd number of them (Controller killed, link lost, safe stop) leaves the robot on an isosceles
face, where no two-step roll starts. One more tip, over one of that face's two cables, brings it
onto an equilateral face again: it finishes or undoes the half roll (both neighbours are
equilateral), after which any path can start there.
"""

from __future__ import annotations

from satplanner.errors import SatplannerError
from satplanner.robot.actuators import Actuators
from satplanner.robot.commands import CableCommand, StepOutcome
from satplanner.robot.kinematics import RollingModel, Tip
from satplanner.robot.model import Face, face_edges

RECOVERY_MOVE = -1
"""The ``move`` number of a recovery command (it belongs to no hex move and completes none)."""


class RecoveryError(SatplannerError):
    """The recovery tip did not bring the robot onto an equilateral face."""


def recovery_tip(model: RollingModel, face: Face) -> Tip | None:
    """The tip from isosceles ``face`` onto an equilateral face (None if ``face`` is equilateral).

    Of the two (over the face's two cables), the one over the lower-numbered hinge, so that
    the choice is deterministic.
    """
    if model.robot.is_equilateral(face):
        return None
    tips = []
    for hinge in sorted(face_edges(face)):
        try:
            tip = model.make_tip(face, hinge)
        except ValueError:  # the gap: no cable tips the robot over it
            continue
        if model.robot.is_equilateral(tip.onto):
            tips.append(tip)
    if not tips:
        raise RecoveryError(f"no tip from face {face} leads to an equilateral face")
    return tips[0]


def recover(actuators: Actuators, model: RollingModel) -> StepOutcome | None:
    """Tip the robot onto an equilateral face if it rests on an isosceles one; the outcome, or None."""
    tip = recovery_tip(model, actuators.face())
    if tip is None:
        return None
    command = CableCommand.for_tip(model.robot.params, tip.cable, False, move=RECOVERY_MOVE, step=0, last=False)
    outcome = actuators.execute(command)
    if not model.robot.is_equilateral(outcome.face):
        raise RecoveryError(f"recovery tip from {tip.face} landed on {outcome.face}, not an equilateral face")
    return outcome
