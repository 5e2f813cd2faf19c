"""Where the agent's hex cells lie on the ground: the explicit, configurable cell ↔ ground mapping.

The footprints of two-step rolls form a honeycomb (rigid rolling) or a slightly twisted one
(with slip): every second footprint, reached by two rolls, lies on a triangular lattice whose
six directions play the role of the six hex moves. :meth:`HexGroundMap.aligned` fits that
lattice around the robot's starting state; any other scale or heading can be given directly.

Cells are odd-r offset ``(x, y)``; the ground frame is x east, y north (metres). Rows grow
southwards on a map, so hex direction NE (index 1) is 60° counter-clockwise from E on the ground.
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from satplanner.errors import InputError
from satplanner.robot.kinematics import RobotState, RollingModel
from satplanner.world.hexgrid import Offset, center, point_to_cell


@dataclass(frozen=True)
class HexGroundMap:
    """ground(cell) = origin + scale · rot(heading) · (hex centre of cell − hex centre of anchor), y flipped.

    ``scale`` is the ground distance between neighbouring cell centres (metres); ``heading``
    (radians, counter-clockwise from east) is the ground direction of hex direction E.
    """

    anchor: Offset
    origin: tuple[float, float]
    scale: float
    heading: float

    def __post_init__(self) -> None:
        if not self.scale > 0 or not math.isfinite(self.scale):
            raise InputError(f"cell size must be a positive number of metres, got {self.scale}")

    def ground(self, cell: Offset) -> np.ndarray:
        """Ground (x, y) of the centre of odd-r offset ``cell``."""
        cx, cy = center(cell)
        ax, ay = center(self.anchor)
        v = complex(cx - ax, -(cy - ay)) * self.scale * cmath.exp(1j * self.heading)
        return np.array([self.origin[0] + v.real, self.origin[1] + v.imag])

    def cell(self, xy: np.ndarray) -> Offset:
        """The odd-r offset cell whose ground hexagon contains point ``xy``."""
        v = complex(xy[0] - self.origin[0], xy[1] - self.origin[1]) * cmath.exp(-1j * self.heading) / self.scale
        ax, ay = center(self.anchor)
        return point_to_cell(ax + v.real, ay - v.imag)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description (for reports)."""
        return {
            "anchor": list(self.anchor),
            "origin": [float(self.origin[0]), float(self.origin[1])],
            "cell_size_m": self.scale,
            "heading_deg": math.degrees(self.heading),
        }

    @classmethod
    def aligned(
        cls,
        model: RollingModel,
        state: RobotState,
        anchor: Offset,
        steps: int = 1,
        scale: float | None = None,
        heading: float | None = None,
    ) -> HexGroundMap:
        """The mapping that puts ``anchor`` under the robot and cells on its two-roll lattice.

        The six footprints two non-reversing rolls away are fitted by a regular hexagon: its
        mean radius times ``steps`` is the cell size and its best rotation is the heading
        (the direction closest to east becomes hex E). ``scale`` / ``heading`` override either.
        """
        if steps < 1:
            raise InputError(f"cells must be at least one lattice step apart, got {steps}")
        vectors = two_roll_vectors(model, state)
        angles = sorted(cmath.phase(v) % (2 * math.pi) for v in vectors)
        # circular mean of the angles modulo 60°: multiply by 6, average, divide by 6
        mean = cmath.phase(sum(cmath.exp(6j * a) for a in angles)) / 6.0
        fitted_heading = (mean + math.pi / 6) % (math.pi / 3) - math.pi / 6
        fitted_scale = steps * float(np.mean([abs(v) for v in vectors]))
        return cls(
            anchor=anchor,
            origin=(float(state.footprint[0]), float(state.footprint[1])),
            scale=fitted_scale if scale is None else scale,
            heading=fitted_heading if heading is None else heading,
        )


@dataclass(frozen=True)
class MappingSpec:
    """How to fit a :class:`HexGroundMap` once the robot's starting state is known (see ``aligned``)."""

    steps: int = 1
    scale: float | None = None
    heading: float | None = None

    def fit(self, model: RollingModel, state: RobotState, anchor: Offset) -> HexGroundMap:
        """The mapping for a robot resting in ``state`` on cell ``anchor``."""
        return HexGroundMap.aligned(model, state, anchor, self.steps, self.scale, self.heading)


def two_roll_vectors(model: RollingModel, state: RobotState) -> list[complex]:
    """Ground displacements (as complex numbers) of the six non-reversing two-roll sequences."""
    out = []
    for first in model.rolls(state.face):
        middle = model.roll(state, first)
        for second in model.rolls(middle.face):
            if second.first.hinge == first.second.hinge:
                continue
            end = model.roll(middle, second).footprint - state.footprint
            out.append(complex(end[0], end[1]))
    return out
