"""The robot's cable actuators as the Controller sees them, and the kinematic simulated robot.

:class:`Actuators` is the hand-off below the Controller (paper, Fig. 3): it executes one
:class:`~satplanner.robot.commands.CableCommand` at a time and reports the face on the ground.
Three things implement it: :class:`KinematicActuators` (rigid or calibrated rolling),
:class:`~satplanner.robot.physics.MujocoActuators` (MuJoCo) and
:class:`~satplanner.robot.client.RobotClient` (a robot on the LAN).
"""

from __future__ import annotations

import threading
import time
from abc import ABC, abstractmethod
from typing import NamedTuple

from satplanner.robot.commands import CableCommand, StepOutcome
from satplanner.robot.kinematics import RobotState, RollingModel
from satplanner.robot.model import Face


class TraceSample(NamedTuple):
    """One sample of the robot's centre trajectory (ground frame, metres, seconds of robot time).

    A named tuple, not a frozen dataclass: a simulated robot records a dozen per tip, and a named
    tuple is built three times faster.
    """

    time: float
    x: float
    y: float
    z: float


class Actuators(ABC):
    """Executes cable commands on a robot (simulated or real) and reports the face on the ground."""

    trace: list[TraceSample]
    """Centre trajectory recorded so far (empty when the robot cannot observe itself)."""

    @abstractmethod
    def face(self) -> Face:
        """The face currently on the ground."""

    @abstractmethod
    def execute(self, command: CableCommand, abort: threading.Event | None = None) -> StepOutcome:
        """Carry out ``command``; stop early (cables back to rest) when ``abort`` gets set."""

    def observe(self) -> RobotState | None:
        """Where the robot really is, when it can be measured (simulation, tracking); else None."""
        return None

    def moves_completed(self) -> int | None:
        """The robot's own count of the moves it completed since this Controller took over, if it keeps one.

        Asked after a failure, when the Controller's own account may be short (the answer to
        a move's last command lost): a robot on the LAN says what it did.
        """
        return None

    def commands_completed(self) -> int | None:
        """The cable commands the robot carried out for this Controller, by its own count if it keeps one.

        None when the actuators keep no count apart from the Controller's (a simulation, which
        loses no answer).
        """
        return None

    @abstractmethod
    def safe_stop(self) -> None:
        """Bring every cable back to its rest length and let the robot settle."""

    def close(self) -> None:  # noqa: B027 - most actuators hold nothing to release
        """Release resources (sockets, simulations)."""


class KinematicActuators(Actuators):
    """A simulated robot that rolls as ``model`` predicts: a command tips it over the gait's hinge.

    No lift is modelled: the cable is taken to ``contract_to`` and back. A command whose cable is
    no gait step from the current face (or that is aborted) leaves the robot where it is, with
    ``lifted=False``. ``step_time`` is the wall time each command takes (0 = instantaneous), so
    that faults can strike mid-command in tests. Durations are nominal robot time (contraction,
    release, settling), so traces carry realistic time stamps.
    """

    def __init__(self, model: RollingModel, state: RobotState, step_time: float = 0.0, samples: int = 12) -> None:
        self.model = model
        self.state = state
        self.step_time = step_time
        self.samples = samples
        self.clock = 0.0
        c = state.pose.centre
        self.trace = [TraceSample(0.0, float(c[0]), float(c[1]), float(c[2]))]

    def face(self) -> Face:
        return self.state.face

    def observe(self) -> RobotState:
        return self.state

    def execute(self, command: CableCommand, abort: threading.Event | None = None) -> StepOutcome:
        if self.step_time > 0:
            if abort is None:
                time.sleep(self.step_time)
            elif abort.wait(self.step_time):
                return self._outcome(False, self.model.robot.params.rest_ratio, 0.0, aborted=True)
        robot = self.model.robot
        travel = max(robot.params.rest_ratio - command.contract_to, 0.0) * robot.cable_length
        contract = travel / (command.speed * robot.params.strut_length)
        duration = contract + travel / (command.release_speed * robot.params.strut_length) + command.settle
        hinge = self.model.tip_for_cable(self.state.face, command.cable)
        if hinge is None:
            return self._outcome(False, command.contract_to, duration)
        tipped, arc = self.model.tip_with_arc(self.state, hinge, self.samples)
        for i, p in enumerate(arc[1:-1].tolist(), start=1):
            t = self.clock + contract * i / self.samples
            self.trace.append(TraceSample(t, p[0], p[1], p[2]))
        self.state = tipped
        return self._outcome(True, command.contract_to, duration)

    def _outcome(self, lifted: bool, contracted_to: float, duration: float, aborted: bool = False) -> StepOutcome:
        self.clock += duration
        c = self.state.pose.centre
        centre = (float(c[0]), float(c[1]), float(c[2]))
        self.trace.append(TraceSample(self.clock, *centre))
        return StepOutcome(self.state.face, lifted, contracted_to, duration, centre, aborted)

    def safe_stop(self) -> None:
        """Rigid cables are always back at rest after a command: nothing to do."""
