"""Rolling kinematics of the six-strut tensegrity (paper, Section III and Fig. 2).

The robot is a rigid body resting on one hull face. A *tip* rotates it about one edge of that
face (the *hinge*) until the neighbouring face lies on the ground. The paper's gait is the
*two-step roll*: from an equilateral face, tip over one of its cables onto the isosceles face
beyond, then over that face's other cable onto the next equilateral face. From each
equilateral face there are three rolls (one leads back), and the centre's footprints form a
honeycomb lattice (see :mod:`satplanner.robot.groundmap`).

Which cable to contract for a tip (found in physics, see docs/robot.md): from an equilateral
face, to tip over hinge ``(p, q)`` whose isosceles neighbour has its gap at ``p``, contract the
base cable opposite ``p``; from an isosceles face with apex ``a``, to tip over the cable
``(a, b)``, contract ``(a', b)`` where ``a'`` is the other end of ``a``'s strut.

Ground frame: x east, y north, z up (metres). A :class:`Pose` maps body coordinates to it.
Real feet slide under cable tension, so steps are shorter and turned against a no-slip rigid
roll: an optional :class:`TipSlip` per kind of tip replaces the rigid ground displacement and
adds a yaw (measured in MuJoCo by ``benchmarks/robot_calibrate.py``; None = ideal rigid rolling).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from satplanner.robot.model import Edge, Face, Tensegrity, edge, face_edges

Z_DOWN = np.array([0.0, 0.0, -1.0])


@dataclass(frozen=True)
class Pose:
    """Rigid placement of the body: ground = ``rotation @ body + translation``."""

    rotation: np.ndarray
    translation: np.ndarray

    def apply(self, points: np.ndarray) -> np.ndarray:
        """Ground coordinates of body-frame ``points`` (shape (..., 3))."""
        return points @ self.rotation.T + self.translation

    @property
    def centre(self) -> np.ndarray:
        """Ground position of the geometric centre (the body origin)."""
        return self.translation


@dataclass(frozen=True)
class RobotState:
    """The face on the ground and the body's pose."""

    face: Face
    pose: Pose

    @property
    def footprint(self) -> np.ndarray:
        """Ground (x, y) of the centre's projection."""
        return self.pose.centre[:2].copy()


@dataclass(frozen=True)
class TipSlip:
    """How a real tip differs from rigid rolling, in the hinge's frame (mirror-symmetric).

    The frame: ``along`` the hinge from its *pivot* node (the gap node of an equilateral face's
    hinge, the apex of an isosceles face) to its other node, ``out`` horizontal away from the
    face being left. ``along`` and ``out`` are the centre's ground displacement in strut
    lengths; ``yaw`` (degrees) turns the body about the vertical, counter-clockwise when the
    (along, out) frame is right-handed, clockwise otherwise.
    """

    along: float
    out: float
    yaw: float


@dataclass(frozen=True)
class Tip:
    """One tip: from ``face`` over ``hinge`` onto ``onto``, driven by contracting ``cable``."""

    face: Face
    hinge: Edge
    onto: Face
    cable: Edge


@dataclass(frozen=True)
class Roll:
    """A two-step roll equilateral → isosceles → equilateral (the paper's gait unit)."""

    first: Tip
    second: Tip

    @property
    def tips(self) -> tuple[Tip, Tip]:
        """The two tips in order."""
        return self.first, self.second


def _frame(x_axis: np.ndarray, z_axis: np.ndarray) -> np.ndarray:
    """Orthonormal frame (columns) with the given z axis and x axis projected orthogonal to it."""
    z = z_axis / np.linalg.norm(z_axis)
    x = x_axis - np.dot(x_axis, z) * z
    x /= np.linalg.norm(x)
    (z0, z1, z2), (x0, x1, x2) = z.tolist(), x.tolist()
    y = [z1 * x2 - z2 * x1, z2 * x0 - z0 * x2, z0 * x1 - z1 * x0]  # np.cross(z, x), the same products, cheaper
    return np.column_stack([x, y, z])


def _rotation_about_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix about unit ``axis`` by ``angle`` (Rodrigues)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def _similarity(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The 2-D rotation-and-scale matrix taking vector ``source`` to vector ``target``."""
    a, b = complex(*source), complex(*target)
    z = b / a
    return np.array([[z.real, -z.imag], [z.imag, z.real]])


@dataclass(frozen=True)
class PlanarFrame:
    """A turn about the vertical and a shift on the ground: where a resting robot lies relative to ``rest(face)``."""

    rotation: np.ndarray
    """(3, 3) rotation about z."""
    shift: np.ndarray
    """(3,) ground shift (z = 0)."""

    @classmethod
    def of(cls, model: RollingModel, state: RobotState) -> PlanarFrame | None:
        """The frame of ``state``; None when it is not ``rest(face)`` turned and shifted on the ground."""
        reference = model.reference_pose(state.face)
        turn = state.pose.rotation @ reference.rotation.T
        if abs(turn[2, 2] - 1.0) > 1e-9:
            return None
        rotation = _rotation_about_z(float(np.arctan2(turn[1, 0], turn[0, 0])))
        shift = state.pose.translation - rotation @ reference.translation
        if abs(shift[2]) > 1e-9:
            return None
        shift[2] = 0.0
        return cls(rotation, shift)

    def points(self, points: np.ndarray) -> np.ndarray:
        """Ground points (n, 2) or (n, 3) moved into this frame."""
        d = points.shape[1]
        out: np.ndarray = points @ self.rotation[:d, :d].T + self.shift[:d]
        return out

    def state(self, state: RobotState) -> RobotState:
        """A state computed from ``rest(face)`` moved into this frame."""
        pose = Pose(self.rotation @ state.pose.rotation, self.rotation @ state.pose.translation + self.shift)
        return RobotState(state.face, pose)


@dataclass(frozen=True)
class RollingModel:
    """Rolling of a :class:`Tensegrity` on flat ground: rigid, or with measured slip.

    ``slip[0]`` describes a tip from an equilateral face, ``slip[1]`` one from an isosceles face;
    ``slip=None`` is ideal no-slip rigid rolling.
    """

    robot: Tensegrity = field(default_factory=Tensegrity)
    slip: tuple[TipSlip, TipSlip] | None = None

    # --- poses -----------------------------------------------------------------------------

    def resting_pose(self, face: Face, xy: tuple[float, float] = (0.0, 0.0), heading: float = 0.0) -> Pose:
        """Pose with ``face`` on the ground and the centre above ``xy``.

        ``heading`` (radians, counter-clockwise) turns the body about the vertical; at 0 the
        face's first node points along +x from the face centroid.
        """
        upright, height = self._upright(face)
        return Pose(_rotation_about_z(heading) @ upright, np.array([xy[0], xy[1], height]))

    def _upright(self, face: Face) -> tuple[np.ndarray, float]:
        """The rotation putting ``face`` on the ground at heading 0, and the centre's height (cached per face)."""
        cache = self._uprights
        if face not in cache:
            nodes = self.robot.nodes
            centroid = nodes[list(face)].mean(axis=0)
            body = _frame(nodes[face[0]] - centroid, self.robot.outward_normal(face))
            rotation = _frame(np.array([1.0, 0.0, 0.0]), Z_DOWN) @ body.T
            cache[face] = (rotation, float(-(nodes @ rotation.T)[face[0], 2]))
        return cache[face]

    @cached_property
    def _uprights(self) -> dict[Face, tuple[np.ndarray, float]]:
        return {}

    def rest(self, face: Face, xy: tuple[float, float] = (0.0, 0.0), heading: float = 0.0) -> RobotState:
        """The robot resting on ``face`` (see :meth:`resting_pose`)."""
        return RobotState(face, self.resting_pose(face, xy, heading))

    def reference_pose(self, face: Face) -> Pose:
        """``rest(face).pose``, computed once per face: the reference every :class:`PlanarFrame` is taken from.

        Shared and read-only (its arrays cannot be written): callers get a fresh pose from :meth:`rest`.
        """
        cache = self._references
        pose = cache.get(face)
        if pose is None:
            pose = self.resting_pose(face)
            pose.rotation.setflags(write=False)
            pose.translation.setflags(write=False)
            cache[face] = pose
        return pose

    @cached_property
    def _references(self) -> dict[Face, Pose]:
        return {}

    def match(self, face: Face, nodes: np.ndarray) -> RobotState:
        """The resting state on ``face`` that best matches measured ground node positions (12, 3).

        Centre above the nodes' mean ground position; heading from a 2-D Kabsch fit of the
        nodes' ground projections. This is how a simulated (or tracked) robot is read back.
        """
        centre = nodes[:, :2].mean(axis=0)
        reference = self.resting_pose(face).apply(self.robot.nodes)[:, :2]
        reference -= reference.mean(axis=0)
        h = reference.T @ (nodes[:, :2] - centre)
        heading = float(np.arctan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1]))
        return self.rest(face, (float(centre[0]), float(centre[1])), heading)

    @cached_property
    def _rest_tips(self) -> dict[tuple[Face, Edge], RobotState]:
        """Tips from ``rest(face)``, computed once per (face, hinge): see :meth:`tip`."""
        return {}

    @cached_property
    def _rest_arcs(self) -> dict[tuple[Face, Edge, int], np.ndarray]:
        """Arcs from ``rest(face)``, computed once per (face, hinge, samples): see :meth:`tip_arc`."""
        return {}

    @cached_property
    def _last_tip(self) -> list[tuple[RobotState, Edge, RobotState] | None]:
        """The last tip placed on a resting state, in a one-slot list: see :meth:`tip`."""
        return [None]

    def _rest_tip(self, face: Face, hinge: Edge) -> RobotState:
        key = (face, hinge)
        tipped = self._rest_tips.get(key)
        if tipped is None:
            tipped = self._rest_tips[key] = self._tip(self.rest(face), hinge)
        return tipped

    def _rest_arc(self, face: Face, hinge: Edge, samples: int) -> np.ndarray:
        key = (face, hinge, samples)
        arc = self._rest_arcs.get(key)
        if arc is None:
            arc = self._rest_arcs[key] = self._tip_arc(self.rest(face), hinge, samples)
        return arc

    def tip(self, state: RobotState, hinge: Edge) -> RobotState:
        """Tip the robot over the ground edge ``hinge`` of its face onto the neighbouring face.

        Tipping commutes with turning and shifting the robot on flat ground (the slip is defined in
        the hinge's frame), so a tip from a resting pose is the cached tip from ``rest(face)`` moved
        there (:class:`PlanarFrame`): planning and simulating rolls then cost array products. The
        last tip placed is remembered: the Controller predicts, from the very state a simulated
        robot reported, the tip that robot has just carried out.
        """
        last = self._last_tip[0]
        if last is not None and last[0] is state and last[1] == hinge:
            return last[2]
        frame = PlanarFrame.of(self, state)
        if frame is None:
            return self._tip(state, hinge)
        tipped = frame.state(self._rest_tip(state.face, hinge))
        self._last_tip[0] = (state, hinge, tipped)
        return tipped

    def tip_with_arc(self, state: RobotState, hinge: Edge, samples: int) -> tuple[RobotState, np.ndarray]:
        """:meth:`tip` and :meth:`tip_arc` at once (the same values), placing the cached tip on ``state`` once."""
        frame = PlanarFrame.of(self, state)
        if frame is None:
            return self._tip(state, hinge), self._tip_arc(state, hinge, samples)
        tipped = frame.state(self._rest_tip(state.face, hinge))
        self._last_tip[0] = (state, hinge, tipped)
        return tipped, frame.points(self._rest_arc(state.face, hinge, samples))

    def _tip(self, state: RobotState, hinge: Edge) -> RobotState:
        rigid = self.rigid_tip(state, hinge)
        if self.slip is None:
            return rigid
        along, out, handed = self.hinge_frame(state, hinge)
        slip = self.slip[0 if self.robot.is_equilateral(state.face) else 1]
        length = self.robot.params.strut_length
        translation = rigid.pose.translation.copy()
        translation[:2] = state.pose.translation[:2] + length * (slip.along * along + slip.out * out)
        rotation = _rotation_about_z(np.radians(slip.yaw) * handed) @ rigid.pose.rotation
        return RobotState(rigid.face, Pose(rotation, translation))

    def rigid_tip(self, state: RobotState, hinge: Edge) -> RobotState:
        """No-slip rotation about ``hinge`` until the neighbouring face lies on the ground."""
        onto = self.robot.neighbour_face(state.face, hinge)
        nodes = self.robot.nodes
        a, b = hinge
        ground = state.pose.apply(nodes)
        body = _frame(nodes[b] - nodes[a], self.robot.outward_normal(onto))
        world = _frame(ground[b] - ground[a], Z_DOWN)
        rotation = world @ body.T
        return RobotState(onto, Pose(rotation, ground[a] - rotation @ nodes[a]))

    def hinge_frame(self, state: RobotState, hinge: Edge) -> tuple[np.ndarray, np.ndarray, float]:
        """Unit ground vectors (along, out) of :class:`TipSlip`'s frame and +1/-1 for its handedness."""
        pivot = self.gap_node(state.face, hinge) if self.robot.is_equilateral(state.face) else self._apex(state.face)
        other = hinge[0] if hinge[1] == pivot else hinge[1]
        ground = state.pose.apply(self.robot.nodes)[:, :2]
        along = ground[other] - ground[pivot]
        along /= np.linalg.norm(along)
        out = np.array([-along[1], along[0]])
        if np.dot(out, (ground[pivot] + ground[other]) / 2.0 - ground[list(state.face)].mean(axis=0)) < 0:
            out = -out
        return along, out, float(np.sign(along[0] * out[1] - along[1] * out[0]))

    def tip_arc(self, state: RobotState, hinge: Edge, samples: int) -> np.ndarray:
        """Centre positions along the tip over ``hinge`` (``samples`` + 1 points, both ends included).

        The rigid rotation about the hinge; with slip, its ground track is turned and scaled so
        that the arc ends exactly at :meth:`tip`'s centre (cached like :meth:`tip`).
        """
        frame = PlanarFrame.of(self, state)
        if frame is None:
            return self._tip_arc(state, hinge, samples)
        return frame.points(self._rest_arc(state.face, hinge, samples))

    def _tip_arc(self, state: RobotState, hinge: Edge, samples: int) -> np.ndarray:
        rigid = self.rigid_tip(state, hinge)
        ground = state.pose.apply(self.robot.nodes)
        pivot = ground[hinge[0]]
        axis = ground[hinge[1]] - pivot
        axis /= np.linalg.norm(axis)
        delta = rigid.pose.rotation @ state.pose.rotation.T
        angle = float(np.arccos(np.clip((np.trace(delta) - 1.0) / 2.0, -1.0, 1.0)))
        if (
            np.dot(np.array([delta[2, 1] - delta[1, 2], delta[0, 2] - delta[2, 0], delta[1, 0] - delta[0, 1]]), axis)
            < 0
        ):
            axis = -axis
        start = state.pose.centre
        track = _similarity(rigid.pose.centre[:2] - start[:2], self._tip(state, hinge).pose.centre[:2] - start[:2])
        points = []
        for u in np.linspace(0.0, 1.0, samples + 1):
            p = pivot + _axis_angle(axis, u * angle) @ (start - pivot)
            p[:2] = start[:2] + track @ (p[:2] - start[:2])
            points.append(p)
        return np.array(points)

    # --- the gait ----------------------------------------------------------------------------

    def gap_node(self, face: Face, hinge: Edge) -> int:
        """Node of ``hinge`` (an edge of an equilateral face) where the isosceles face beyond has its gap."""
        beyond = self.robot.neighbour_face(face, hinge)
        for gap in self.robot.gaps:
            if set(gap) <= set(beyond):
                return gap[0] if gap[0] in hinge else gap[1]
        raise ValueError(f"face {beyond} beyond {hinge} has no gap")

    def contraction_cable(self, face: Face, hinge: Edge) -> Edge:
        """The cable whose contraction tips the robot from ``face`` over ``hinge`` (module docstring)."""
        if self.robot.is_equilateral(face):
            pivot = self.gap_node(face, hinge)
            return edge(*(n for n in face if n != pivot))
        apex = self._apex(face)
        if apex not in hinge:
            raise ValueError(f"tipping over the gap {hinge} of {face} is not a gait step")
        other = hinge[0] if hinge[1] == apex else hinge[1]
        return edge(self.robot.strut_partner(apex), other)

    def tip_for_cable(self, face: Face, cable: Edge) -> Edge | None:
        """The hinge over which contracting ``cable`` tips the robot from ``face``; None if no gait step (cached)."""
        key = (face, edge(*cable))
        cache = self._hinges
        if key not in cache:
            cache[key] = self._tip_for_cable(*key)
        return cache[key]

    @cached_property
    def _hinges(self) -> dict[tuple[Face, Edge], Edge | None]:
        return {}

    def _tip_for_cable(self, face: Face, cable: Edge) -> Edge | None:
        candidates = list(face_edges(face))
        if not self.robot.is_equilateral(face):
            candidates = [h for h in candidates if self._apex(face) in h]
        for hinge in candidates:
            if self.contraction_cable(face, hinge) == cable:
                return hinge
        return None

    def _apex(self, face: Face) -> int:
        """The node of an isosceles face opposite its gap."""
        for gap in self.robot.gaps:
            if set(gap) <= set(face):
                return next(n for n in face if n not in gap)
        raise ValueError(f"{face} is not an isosceles face")

    def make_tip(self, face: Face, hinge: Edge) -> Tip:
        """The :class:`Tip` from ``face`` over ``hinge`` with its cable."""
        return Tip(face, edge(*hinge), self.robot.neighbour_face(face, hinge), self.contraction_cable(face, hinge))

    def two_step_roll(self, face: Face, hinge: Edge) -> Roll:
        """The roll that leaves equilateral ``face`` over its cable ``hinge``."""
        if not self.robot.is_equilateral(face):
            raise ValueError(f"a two-step roll starts on an equilateral face, not {face}")
        first = self.make_tip(face, hinge)
        apex = self._apex(first.onto)
        second_hinge = next(h for h in face_edges(first.onto) if apex in h and h != first.hinge)
        return Roll(first, self.make_tip(first.onto, second_hinge))

    def rolls(self, face: Face) -> tuple[Roll, Roll, Roll]:
        """The three two-step rolls from equilateral ``face`` (cached per face)."""
        cache = self._rolls
        if face not in cache:
            a, b, c = face_edges(face)
            cache[face] = (self.two_step_roll(face, a), self.two_step_roll(face, b), self.two_step_roll(face, c))
        return cache[face]

    @cached_property
    def _rolls(self) -> dict[Face, tuple[Roll, Roll, Roll]]:
        return {}

    def roll(self, state: RobotState, roll: Roll) -> RobotState:
        """The state after both tips of ``roll``."""
        for tip in roll.tips:
            if tip.face != state.face:
                raise ValueError(f"tip from {tip.face} but the robot rests on {state.face}")
            state = self.tip(state, tip.hinge)
        return state

    # --- measured figures --------------------------------------------------------------------

    @cached_property
    def roll_length(self) -> float:
        """Ground distance between footprints of one two-step roll (the lattice's edge, metres)."""
        start = self.rest(self.robot.equilateral_faces[0])
        end = self.roll(start, self.rolls(start.face)[0])
        return float(np.linalg.norm(end.footprint - start.footprint))
