"""MuJoCo physics of the tensegrity, built from the same :class:`~satplanner.robot.model.RobotParams`.

Struts are capsules on free joints (a site at each end), cables are spatial tendons between
sites with pull-only ``position`` actuators whose control is the cable's rest length. The
robot starts resting on a face in the pose :class:`~satplanner.robot.kinematics.RollingModel`
gives it, so the physics trajectory and the kinematic prediction share one ground frame.

A cable command ramps the chosen cable's rest length down at ``speed`` until a base node lifts
``lift`` metres (or the cable reaches ``contract_to``), releases it at ``release_speed`` and lets
the robot settle. ``mujoco`` is imported here only, so the rest of satplanner runs without it.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from satplanner.errors import InputError
from satplanner.robot.actuators import Actuators, TraceSample
from satplanner.robot.commands import CableCommand, StepOutcome
from satplanner.robot.kinematics import RobotState, RollingModel
from satplanner.robot.model import Face, Tensegrity


def _import_mujoco() -> Any:
    if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
        os.environ["MUJOCO_GL"] = "egl"  # headless rendering (videos); must be chosen before the import
    try:
        import mujoco
    except ImportError:
        raise InputError("the mujoco backend needs the 'physics' extra: pip install 'satplanner[physics]'") from None
    return mujoco


def mjcf(robot: Tensegrity, nodes: np.ndarray) -> str:
    """MJCF text of the robot with its nodes at ground positions ``nodes`` (12, 3) on a floor plane."""
    p = robot.params
    bodies = []
    for k, (a, b) in enumerate(robot.struts):
        centre = (nodes[a] + nodes[b]) / 2.0
        ra, rb = nodes[a] - centre, nodes[b] - centre
        bodies.append(
            f'<body name="strut{k}" pos="{_xyz(centre)}"><joint type="free" damping="{p.joint_damping}"/>'
            f'<geom type="capsule" fromto="{_xyz(ra)} {_xyz(rb)}" size="{p.strut_radius}" mass="{p.strut_mass}" '
            f'rgba="0.85 0.45 0.1 1"/>'
            f'<site name="node{a}" pos="{_xyz(ra)}"/><site name="node{b}" pos="{_xyz(rb)}"/></body>'
        )
    tendons = "".join(
        f'<spatial name="cable{i}" damping="{p.cable_damping}" width="0.005" rgba="0.1 0.3 0.8 1">'
        f'<site site="node{a}"/><site site="node{b}"/></spatial>'
        for i, (a, b) in enumerate(robot.cables)
    )
    actuators = "".join(
        f'<position name="motor{i}" tendon="cable{i}" kp="{p.cable_stiffness}" '
        f'forcerange="{-p.max_cable_force} 0" ctrlrange="0 {2 * robot.cable_length}"/>'
        for i in range(len(robot.cables))
    )
    return (
        f'<mujoco model="six-strut tensegrity">'
        f'<option timestep="{p.timestep}" gravity="0 0 {-p.gravity}" integrator="implicitfast"/>'
        f'<default><geom friction="{p.friction}" condim="3"/></default>'
        '<asset><texture name="grid" type="2d" builtin="checker" rgb1=".92 .92 .92" rgb2=".8 .8 .8" '
        'width="256" height="256"/><material name="floor" texture="grid" texrepeat="200 200" reflectance="0"/></asset>'
        f'<worldbody><light pos="0 0 10" dir="0 0 -1"/>'
        '<geom name="floor" type="plane" size="100 100 0.1" material="floor"/>'
        f"{''.join(bodies)}</worldbody><tendon>{tendons}</tendon><actuator>{actuators}</actuator></mujoco>"
    )


def _xyz(v: np.ndarray) -> str:
    return f"{v[0]:.9f} {v[1]:.9f} {v[2]:.9f}"


class MujocoActuators(Actuators):
    """The robot in MuJoCo, placed as ``state`` (face down) and settled before the first command.

    A robot fresh from an ideal pose steps differently on its first roll (its feet have never
    slid), so by default it first *warms up*: one roll out and one back, after which it rests on
    ``state.face`` again close to where it started; :meth:`observe` reads back where exactly.
    ``record_every`` is the trace's sampling period in robot seconds; ``realtime_factor`` is
    simulated seconds per wall second spent in commands.
    """

    def __init__(
        self,
        model: RollingModel,
        state: RobotState,
        record_every: float = 0.02,
        settle: float = 2.0,
        warmup: bool = True,
    ) -> None:
        mujoco = _import_mujoco()
        self.mujoco_module = mujoco
        self.model = model
        self.robot = model.robot
        nodes = state.pose.apply(self.robot.nodes)
        nodes[:, 2] += self.robot.params.strut_radius
        self.mj_model = mujoco.MjModel.from_xml_string(mjcf(self.robot, nodes))
        self.data = mujoco.MjData(self.mj_model)
        self.sites = [mujoco.mj_name2id(self.mj_model, mujoco.mjtObj.mjOBJ_SITE, f"node{i}") for i in range(12)]
        self.rest = self.robot.rest_length
        self.data.ctrl[:] = self.rest
        self.record_every = max(record_every, self.robot.params.timestep)
        self.trace = []
        self._next_record = 0.0
        self.on_frame: Callable[[], None] | None = None
        """Called every ``frame_every`` simulated seconds (video recording)."""
        self.frame_every = 0.25
        self._next_frame = 0.0
        self.sim_time = 0.0
        self.wall_time = 0.0
        self._run(settle)
        if warmup:
            self._warm_up(state.face)
        self.trace = []
        self._next_record = self.data.time
        self._record()

    def _warm_up(self, face: Face) -> None:
        """Roll out over the first cable of ``face`` and straight back."""
        out = self.model.rolls(face)[0]
        back = self.model.two_step_roll(out.second.onto, out.second.hinge)
        for roll in (out, back):
            for tip in roll.tips:
                self.execute(CableCommand.for_tip(self.robot.params, tip.cable, self.robot.is_equilateral(tip.face)))
        self.sim_time = self.wall_time = 0.0

    # --- state --------------------------------------------------------------------------------

    def nodes(self) -> np.ndarray:
        """(12, 3) ground positions of the nodes now."""
        return self.data.site_xpos[self.sites].copy()

    def centre(self) -> np.ndarray:
        """The geometric centre (mean of the nodes)."""
        return self.nodes().mean(axis=0)

    def face(self) -> Face:
        """The hull face nearest the ground: the face whose nodes' mean height is lowest."""
        z = self.nodes()[:, 2]
        return min(self.robot.faces, key=lambda f: float(z[list(f)].sum()))

    def observe(self) -> RobotState:
        """The simulated robot read back as a kinematic resting state."""
        return self.model.match(self.face(), self.nodes())

    @property
    def realtime_factor(self) -> float:
        """Simulated seconds per wall-clock second spent in commands."""
        return self.sim_time / self.wall_time if self.wall_time > 0 else float("nan")

    # --- stepping -----------------------------------------------------------------------------

    def _step(self) -> None:
        """One ``mj_step``, then the frame and trace hooks when they are due (time read once)."""
        self.mujoco_module.mj_step(self.mj_model, self.data)
        now = self.data.time
        if self.on_frame is not None and now >= self._next_frame:
            self._next_frame = now + self.frame_every
            self.on_frame()
        if now >= self._next_record:
            self._record()

    def _record(self) -> None:
        c = self.centre()
        self.trace.append(TraceSample(float(self.data.time), float(c[0]), float(c[1]), float(c[2])))
        self._next_record += self.record_every

    def _run(self, seconds: float, abort: threading.Event | None = None) -> None:
        for _ in range(round(seconds / self.robot.params.timestep)):
            if abort is not None and abort.is_set():
                return
            self._step()

    def _release_all(self, speed: float) -> None:
        """Ramp every cable's control back up to rest at ``speed`` (strut lengths/s).

        Only the cables below rest move (commands only shorten a cable: none is above it), each ramped as a
        float, as ``np.minimum(rest, ctrl + dl)`` over the whole array ramps it, to the same values: per
        step that saves three whole-array numpy calls (of the step's wrapper cost, 1.23-1.31x ``mj_step``).
        """
        dl = speed * self.robot.params.strut_length * self.robot.params.timestep
        ctrl, rest = self.data.ctrl, self.rest
        low = [(i, float(ctrl[i])) for i in np.flatnonzero(ctrl < rest).tolist()]
        while low:
            low = [(i, min(rest, c + dl)) for i, c in low]
            for i, c in low:
                ctrl[i] = c
            self._step()
            low = [(i, c) for i, c in low if c < rest]

    # --- commands -----------------------------------------------------------------------------

    def execute(self, command: CableCommand, abort: threading.Event | None = None) -> StepOutcome:
        start_wall, start_sim = time.perf_counter(), float(self.data.time)
        index = self.robot.cable_index(command.cable)
        # The lift test reads the base nodes' heights one by one off a view of the sites' z (a fancy index,
        # a subtraction and a max over arrays per step cost more than the three reads; same comparisons).
        z = self.data.site_xpos[:, 2]
        base = [(self.sites[i], float(z[self.sites[i]])) for i in self.face()]
        floor = command.contract_to * self.robot.cable_length
        dl = command.speed * self.robot.params.strut_length * self.robot.params.timestep
        ctrl, lifted, aborted = float(self.data.ctrl[index]), False, False
        while ctrl > floor:
            if abort is not None and abort.is_set():
                aborted = True
                break
            ctrl = max(floor, ctrl - dl)
            self.data.ctrl[index] = ctrl
            self._step()
            if any(z[i] - z0 > command.lift for i, z0 in base):
                lifted = True
                break
        self._release_all(command.release_speed)
        self._run(command.settle, abort)
        aborted = aborted or (abort is not None and abort.is_set())
        self.sim_time += float(self.data.time) - start_sim
        self.wall_time += time.perf_counter() - start_wall
        self._record()
        c = self.centre()
        return StepOutcome(
            face=self.face(),
            lifted=lifted,
            contracted_to=ctrl / self.robot.cable_length,
            duration=float(self.data.time) - start_sim,
            centre=(float(c[0]), float(c[1]), float(c[2])),
            aborted=aborted,
        )

    def safe_stop(self) -> None:
        """All cables back to rest at the gait's release speed, then let the robot settle."""
        self._release_all(self.robot.params.release_speed)
        self._run(self.robot.params.settle_time)
