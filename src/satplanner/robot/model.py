"""The six-strut spherical tensegrity robot (paper, Section III and Fig. 1): geometry and parameters.

Twelve nodes at the ends of six struts, in three parallel pairs (the NASA Tensegrity Robotics
Toolkit's six-bar layout), 24 cables, and 20 triangular faces on the hull: 8 closed
*equilateral* faces whose edges are all cables and 12 open *isosceles* faces whose base is the
(cable-less) gap between the ends of two parallel struts.

Every physical number the kinematics, the Controller and the MuJoCo model use lives in
:class:`RobotParams`, so the kinematic prediction and the physics are built from one source.
Coordinates here are body coordinates in metres, centred on the robot's geometric centre.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from satplanner.errors import InputError

Edge = tuple[int, int]
"""An undirected edge between two nodes, stored with the smaller node first."""
Face = tuple[int, int, int]
"""A triangular face, its three nodes sorted."""


def edge(a: int, b: int) -> Edge:
    """The canonical (sorted) form of the edge between nodes ``a`` and ``b``."""
    return (a, b) if a < b else (b, a)


@dataclass(frozen=True)
class RobotParams:
    """Physical parameters of the robot, the cables and the physics (SI units).

    Defaults are a 1 m robot that rolls reliably in MuJoCo (see docs/robot.md); ``rest_ratio``
    is the cables' rest length over their nominal length, which sets the pretension. The last
    group are the gait's cable-command settings, from which the Controller builds its commands.
    """

    strut_length: float = 1.0
    strut_spacing: float = 0.25
    """Distance between parallel struts' axes over 2·strut_length (s = L/4 in the notes)."""
    strut_mass: float = 0.5
    strut_radius: float = 0.02
    cable_stiffness: float = 1000.0
    """N/m: the gain of each cable's pull-only position actuator."""
    cable_damping: float = 10.0
    max_cable_force: float = 2000.0
    rest_ratio: float = 0.95
    joint_damping: float = 0.01
    """N·m·s/rad on the struts' free joints; without it struts spin on their axes like rollers."""
    friction: float = 1.0
    timestep: float = 0.002
    gravity: float = 9.81
    # The gait's cable commands (how far, how fast, when to release):
    contract_floor: tuple[float, float] = (0.45, 0.55)
    """Deepest rest length (fraction of nominal) for a tip from an equilateral / isosceles face."""
    contract_speed: float = 0.1
    """Strut lengths per second while contracting; faster kicks the feet."""
    release_speed: float = 0.5
    """Strut lengths per second when releasing; slower than ≈ 0.3 rolls on through the next face."""
    lift_threshold: float = 0.005
    """Metres: release as soon as a base node has lifted this far."""
    settle_time: float = 3.0

    def __post_init__(self) -> None:
        positive = (
            "strut_length", "strut_mass", "strut_radius", "cable_stiffness", "max_cable_force", "timestep",
            "contract_speed", "release_speed", "lift_threshold",
        )  # fmt: skip
        for name in positive:
            if not getattr(self, name) > 0:
                raise InputError(f"robot parameter {name} must be > 0, got {getattr(self, name)}")
        if not 0.0 < self.strut_spacing < 0.5:
            raise InputError(f"robot parameter strut_spacing must be in (0, 0.5), got {self.strut_spacing}")
        if not 0.0 < self.rest_ratio <= 1.0:
            raise InputError(f"robot parameter rest_ratio must be in (0, 1], got {self.rest_ratio}")


@dataclass(frozen=True)
class Tensegrity:
    """The robot's topology and body-frame geometry, derived from :class:`RobotParams`.

    Node ``2k`` and ``2k + 1`` are the ends of strut ``k``; struts ``(0, 1)``, ``(2, 3)``, ``(4, 5)``
    are parallel pairs along y, z and x respectively.
    """

    params: RobotParams = field(default_factory=RobotParams)

    @cached_property
    def nodes(self) -> np.ndarray:
        """(12, 3) body-frame node positions in metres."""
        half = self.params.strut_length / 2.0
        s = self.params.strut_spacing * self.params.strut_length
        return np.array(
            [
                (-s, -half, 0), (-s, half, 0), (s, -half, 0), (s, half, 0),  # along y
                (0, -s, -half), (0, -s, half), (0, s, -half), (0, s, half),  # along z
                (-half, 0, s), (half, 0, s), (-half, 0, -s), (half, 0, -s),  # along x
            ],
            dtype=float,
        )  # fmt: skip

    @cached_property
    def struts(self) -> tuple[Edge, ...]:
        """The six struts as node pairs."""
        return tuple((2 * k, 2 * k + 1) for k in range(6))

    def strut_partner(self, node: int) -> int:
        """The node at the other end of ``node``'s strut."""
        return node ^ 1

    def family(self, node: int) -> int:
        """Which parallel pair (0: along y, 1: along z, 2: along x) ``node``'s strut belongs to."""
        return node // 4

    @cached_property
    def cables(self) -> tuple[Edge, ...]:
        """The 24 cables: each joins a node to its four nearest nodes on non-parallel struts."""
        pairs = [(a, b) for a, b in itertools.combinations(range(12), 2) if self.family(a) != self.family(b)]
        dist = {p: self.distance(*p) for p in pairs}
        shortest = min(dist.values())
        return tuple(sorted(p for p in pairs if math.isclose(dist[p], shortest, rel_tol=1e-9)))

    @cached_property
    def gaps(self) -> tuple[Edge, ...]:
        """The 6 cable-less hull edges joining the same-side ends of two parallel struts."""
        return tuple(
            sorted(
                (a, b)
                for a, b in itertools.combinations(range(12), 2)
                if self.family(a) == self.family(b) and a // 2 != b // 2 and (a & 1) == (b & 1)
            )
        )

    @cached_property
    def faces(self) -> tuple[Face, ...]:
        """The 20 hull triangles: triangles of the graph of cables and gaps."""
        edges = set(self.cables) | set(self.gaps)
        return tuple(
            f
            for f in itertools.combinations(range(12), 3)
            if {edge(f[0], f[1]), edge(f[0], f[2]), edge(f[1], f[2])} <= edges
        )

    @cached_property
    def equilateral_faces(self) -> tuple[Face, ...]:
        """The 8 closed faces whose three edges are cables (one per octant)."""
        cables = set(self.cables)
        return tuple(f for f in self.faces if all(e in cables for e in face_edges(f)))

    @cached_property
    def isosceles_faces(self) -> tuple[Face, ...]:
        """The 12 open faces: one gap and two cables."""
        return tuple(f for f in self.faces if f not in self.equilateral_faces)

    def is_equilateral(self, face: Face) -> bool:
        """True for one of the 8 closed all-cable faces."""
        return face in self.equilateral_faces

    def cable_index(self, cable: Edge) -> int:
        """Index of ``cable`` in :attr:`cables` (the actuator number); InputError if not a cable."""
        try:
            return self.cables.index(edge(*cable))
        except ValueError:
            raise InputError(f"({cable[0]},{cable[1]}) is not a cable") from None

    def neighbour_face(self, face: Face, hinge: Edge) -> Face:
        """The face on the other side of the hull edge ``hinge`` of ``face``."""
        others = [f for f in self.faces if f != face and set(hinge) <= set(f)]
        if len(others) != 1 or not set(hinge) <= set(face):
            raise ValueError(f"{hinge} is not an edge of face {face}")
        return others[0]

    def distance(self, a: int, b: int) -> float:
        """Euclidean distance between nodes ``a`` and ``b`` (metres)."""
        return float(np.linalg.norm(self.nodes[a] - self.nodes[b]))

    @cached_property
    def cable_length(self) -> float:
        """Nominal length of every cable (√6/4·L for the default spacing)."""
        return self.distance(*self.cables[0])

    @cached_property
    def rest_length(self) -> float:
        """Rest length of a relaxed (pretensioned) cable: the actuators' neutral command."""
        return self.params.rest_ratio * self.cable_length

    def outward_normal(self, face: Face) -> np.ndarray:
        """Unit normal of ``face`` pointing away from the body centre (body frame)."""
        a, b, c = (self.nodes[i] for i in face)
        n = np.cross(b - a, c - a)
        n /= np.linalg.norm(n)
        return n if float(np.dot(n, a)) > 0 else -n

    @property
    def total_mass(self) -> float:
        """Mass of the six struts (cables are massless)."""
        return 6 * self.params.strut_mass


def face_edges(face: Face) -> tuple[Edge, Edge, Edge]:
    """The three edges of a triangular face."""
    a, b, c = face
    return edge(a, b), edge(a, c), edge(b, c)
