"""What the Controller sends to the actuators, and what it hears back.

A :class:`CableCommand` is one gait step (one tip): which cable to contract, how far at most,
how fast, when to release (as soon as a base node lifts, or at the deepest allowed length)
and how long to let the robot settle. The actuators answer with a :class:`StepOutcome`.
These are plain values so that they travel unchanged over the LAN protocol.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from satplanner.errors import InputError
from satplanner.robot.model import Edge, Face, RobotParams, Tensegrity, edge

CABLES = frozenset(Tensegrity().cables)
"""The 24 cables (node pairs); the topology does not depend on the parameters."""


@dataclass(frozen=True)
class CableCommand:
    """Contract one cable to tip the robot over one edge, then release all cables to rest.

    Lengths are fractions of the cable's nominal length, speeds are strut lengths per second.
    ``move`` and ``step`` say which hex move and which tip of it the command belongs to, and
    ``last`` marks the final tip of a move (so the robot can report which moves were completed).
    """

    cable: Edge
    contract_to: float
    speed: float
    release_speed: float
    lift: float
    """Metres: release as soon as a base node has lifted this far off the ground."""
    settle: float
    """Seconds to wait after the release before the next command."""
    move: int = 0
    step: int = 0
    last: bool = False

    def __post_init__(self) -> None:
        if len(self.cable) != 2 or edge(*self.cable) not in CABLES:
            raise InputError(f"cable must be one of the robot's 24 cables, got {self.cable}")
        object.__setattr__(self, "cable", edge(int(self.cable[0]), int(self.cable[1])))
        if not 0.1 <= self.contract_to < 1.0:
            raise InputError(f"contract_to must be in [0.1, 1), got {self.contract_to}")
        for name in ("speed", "release_speed", "lift"):
            if not getattr(self, name) > 0:
                raise InputError(f"{name} must be > 0, got {getattr(self, name)}")
        if not 0 <= self.settle <= 60:
            raise InputError(f"settle must be in [0, 60] s, got {self.settle}")

    @classmethod
    def for_tip(cls, params: RobotParams, cable: Edge, from_equilateral: bool, **where: Any) -> CableCommand:
        """The gait's command for a tip (settings from ``params``); ``where`` = move, step, last."""
        return cls(
            cable=cable,
            contract_to=params.contract_floor[0 if from_equilateral else 1],
            speed=params.contract_speed,
            release_speed=params.release_speed,
            lift=params.lift_threshold,
            settle=params.settle_time,
            **where,
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the body of a protocol ``cmd`` message)."""
        out = asdict(self)
        out["cable"] = list(self.cable)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> CableCommand:
        """Inverse of :meth:`to_dict`; InputError on a missing or mistyped field."""
        try:
            cable = data["cable"]
            if not isinstance(cable, list) or not all(isinstance(n, int) and not isinstance(n, bool) for n in cable):
                raise InputError("cable must be a list of two node numbers")
            return cls(
                cable=(cable[0], cable[1]) if len(cable) == 2 else tuple(cable),  # type: ignore[arg-type]
                contract_to=float(data["contract_to"]),
                speed=float(data["speed"]),
                release_speed=float(data["release_speed"]),
                lift=float(data["lift"]),
                settle=float(data["settle"]),
                move=int(data["move"]),
                step=int(data["step"]),
                last=bool(data["last"]),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"malformed cable command: {exc!r}") from None


@dataclass(frozen=True)
class StepOutcome:
    """What the actuators report after a :class:`CableCommand`.

    ``face`` is the face on the ground afterwards (from the IMU on a real robot, from the
    simulation here); ``lifted`` is False when the cable reached ``contract_to`` without a lift;
    ``aborted`` when a safe stop interrupted the command.
    """

    face: Face
    lifted: bool
    contracted_to: float
    duration: float
    centre: tuple[float, float, float] | None = None
    aborted: bool = False
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the result of a protocol ``ack``)."""
        out = asdict(self)
        out["face"] = list(self.face)
        out["centre"] = None if self.centre is None else list(self.centre)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> StepOutcome:
        """Inverse of :meth:`to_dict`."""
        try:
            face = tuple(int(n) for n in data["face"])
            centre = data.get("centre")
            return cls(
                face=(face[0], face[1], face[2]),
                lifted=bool(data["lifted"]),
                contracted_to=float(data["contracted_to"]),
                duration=float(data["duration"]),
                centre=None if centre is None else (float(centre[0]), float(centre[1]), float(centre[2])),
                aborted=bool(data.get("aborted", False)),
                extra=dict(data.get("extra", {})),
            )
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise InputError(f"malformed step outcome: {exc!r}") from None
