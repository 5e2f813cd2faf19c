"""The Controller (paper, Section IV-B and Fig. 3): hex path → rolls → cable commands.

For each hex move the gait planner searches the sequences of two-step rolls (never rolling
straight back) up to a depth, predicts each one's centre track with the rolling kinematics,
and picks the one that ends nearest the target cell's ground position, then the fewest rolls,
then the smallest mean deviation from the straight line between the two cells. Each tip
becomes one :class:`~satplanner.robot.commands.CableCommand`; the actuators report the face
on the ground after it, and a tip that lands elsewhere stops the run.

Each move is answered with the Executor port's :class:`~satplanner.sim.executor.MoveReport`, under
its rules (a target that is not a neighbour is refused, never raised); the executors of
:mod:`satplanner.robot.executors` put a world and a LiDAR around it. :meth:`Controller.reanchor`
closes the loop: the next move is planned from a measured pose instead of the prediction.
Metrics (:meth:`Controller.finish`): rolls per hex move, the mean / maximum deviation of the
predicted centre track from the hex path and, when the robot reports where it is, the mean /
maximum distance between its centre and the prediction after each tip; all in strut lengths.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from satplanner.errors import InputError
from satplanner.robot.actuators import Actuators
from satplanner.robot.commands import CableCommand
from satplanner.robot.groundmap import HexGroundMap, MappingSpec
from satplanner.robot.kinematics import PlanarFrame, RobotState, Roll, RollingModel
from satplanner.robot.model import Face
from satplanner.sim.executor import MoveReport, MoveStatus, refusal
from satplanner.spec import Checked
from satplanner.world.hexgrid import Offset, direction_between


@dataclass(frozen=True)
class ControllerOptions(Checked):
    """Gait planner settings (ranges declared beside the fields, checked on construction: :class:`Checked`).

    ``depth``: most two-step rolls tried per hex move; ``samples``: centre-track points per tip;
    ``near``: candidates ending within this many strut lengths of the best reachable end count
    as arriving (the tie is broken by fewer rolls, then smaller deviation).
    """

    depth: int = field(default=4, metadata={"min": 1, "max": 8})
    samples: int = field(default=12, metadata={"min": 1})
    near: float = 0.05


@dataclass
class MovePlan:
    """The rolls chosen for one hex move and their kinematic prediction (ground frame, metres)."""

    rolls: list[Roll]
    end: RobotState
    track: np.ndarray
    """Predicted centre positions (n, 3) along the rolls, the start included."""
    arrival_error: float
    """Ground distance from the predicted end footprint to the target cell's centre (metres)."""


def segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of each 2-D point (n, 2) to the segment from ``a`` to ``b``."""
    ab = b - a
    t = np.minimum(np.maximum(((points - a) @ ab) / max(float(ab @ ab), 1e-12), 0.0), 1.0)  # np.clip, cheaper
    gap = points - (a + t[:, None] * ab)
    out: np.ndarray = np.sqrt((gap * gap).sum(axis=1))  # np.linalg.norm(gap, axis=1), the same sums, cheaper
    return out


def polyline_distance(points: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Distance of each 2-D point (n, 2) to the polyline through ``vertices`` (m, 2)."""
    if len(vertices) == 1:
        return np.linalg.norm(points - vertices[0], axis=1)
    return np.min([segment_distance(points, vertices[i], vertices[i + 1]) for i in range(len(vertices) - 1)], axis=0)


@dataclass
class _Candidate:
    rolls: list[Roll]
    state: RobotState


@dataclass
class _RestPlans:
    """The candidate roll sequences from ``rest(face)`` and their predicted tracks, per face (see ``plan_move``)."""

    candidates: dict[Face, tuple[list[_Candidate], np.ndarray]] = field(default_factory=dict)
    tracks: dict[tuple[Face, int], np.ndarray] = field(default_factory=dict)


@lru_cache(maxsize=16)
def _rest_plans(model: RollingModel, options: ControllerOptions) -> _RestPlans:
    """One :class:`_RestPlans` per model and options in the process, shared by every Controller using them.

    They depend on nothing else, and a benchmark builds a fresh Controller (a fresh robot) for every
    trial: computed once, they cost a trial's first moves nothing.
    """
    return _RestPlans()


class Controller:
    """Rolls the tensegrity along a hex path through ``actuators``.

    ``mapping`` fixes where cells lie on the ground, or says how to fit it to the robot's two-roll
    lattice at :meth:`start` (a :class:`MappingSpec`; by default the plain fit, see
    :meth:`HexGroundMap.aligned`). The controller predicts with ``model``; it starts from the
    robot's measured state when the actuators can observe it.
    """

    def __init__(
        self,
        actuators: Actuators,
        model: RollingModel,
        mapping: HexGroundMap | MappingSpec | None = None,
        options: ControllerOptions | None = None,
    ) -> None:
        self.actuators = actuators
        self.model = model
        self.spec = mapping if isinstance(mapping, MappingSpec) else MappingSpec()
        self.mapping = mapping if isinstance(mapping, HexGroundMap) else None
        self.options = options or ControllerOptions()
        self.state: RobotState | None = None
        self.cell: Offset | None = None
        self.path: list[Offset] = []
        self.moves: list[MoveReport] = []
        self.track: list[np.ndarray] = []
        self.track_moves: list[int] = []
        self.sent: list[CableCommand] = []
        """Every command of a move whose completion the actuators reported (or the robot confirmed), in order.

        A command whose answer was lost is missing here; the robot's own count is
        :meth:`Actuators.commands_completed`.
        """
        self.stopped: str | None = None
        self._rest = _rest_plans(model, self.options)
        self.reported: list[tuple[np.ndarray, np.ndarray]] = []
        """(reported, predicted) ground centre (x, y) after each tip whose outcome carried a centre."""

    # --- moves -----------------------------------------------------------------------------

    def start(self, start: Offset) -> None:
        """Anchor the controller on the robot as it rests now, standing on cell ``start``."""
        observed = self.actuators.observe()
        self.state = observed if observed is not None else self.model.rest(self.actuators.face())
        if not self.model.robot.is_equilateral(self.state.face):
            raise InputError(f"the robot must start on an equilateral face, it rests on {self.state.face}")
        if self.mapping is None:
            self.mapping = self.spec.fit(self.model, self.state, start)
        self.cell = start
        self.path = [start]
        self.track = [self.state.pose.centre.copy()]
        self.track_moves = [0]

    def reanchor(self, state: RobotState, cell: Offset) -> None:
        """Closed loop: the robot was measured at ``state`` in ``cell``; plan the next move from there."""
        if self.state is None:
            raise RuntimeError("Controller.start() must come before reanchor()")
        self.state = state
        if cell != self.cell:
            self.path.append(cell)
        self.cell = cell

    def execute(self, target: Offset) -> MoveReport:
        """Roll from the current cell to the neighbouring cell ``target``."""
        if self.state is None or self.cell is None or self.mapping is None:
            raise RuntimeError("Controller.start() must come before execute()")
        if self.stopped is not None:
            return self._report(target, MoveStatus.STOPPED, f"stopped: {self.stopped}")
        refused = refusal(self.cell, target)
        if refused is not None:
            return refused
        move = len(self.moves)
        plan = self.plan_move(self.state, self.cell, target)
        tips = [tip for roll in plan.rolls for tip in roll.tips]
        state = self.state
        for step, tip in enumerate(tips):
            command = CableCommand.for_tip(
                self.model.robot.params,
                tip.cable,
                self.model.robot.is_equilateral(tip.face),
                move=move,
                step=step,
                last=step == len(tips) - 1,
            )
            try:
                outcome = self.actuators.execute(command)
            except Exception as exc:  # the link to the robot broke: nothing more can be done
                self.stopped = f"{type(exc).__name__}: {exc}"
                if command.last and self._robot_finished(move):  # only the answer was lost: believe the robot
                    self.sent.append(command)
                    self._arrive(self.model.tip(state, tip.hinge), target, plan)
                    info = {"confirmed_by_robot": True, "arrival_error": plan.arrival_error / self.length}
                    return self._report(target, MoveStatus.REACHED, "", info, len(plan.rolls))
                return self._report(target, MoveStatus.STOPPED, self.stopped, {"tips_done": step})
            self.sent.append(command)
            if outcome.face != tip.onto:
                self.stopped = f"tip {step} of move {move} landed on {outcome.face} instead of {tip.onto}"
                return self._report(target, MoveStatus.STOPPED, self.stopped, {"tips_done": step})
            state = self.model.tip(state, tip.hinge)
            if outcome.centre is not None:
                self.reported.append((np.array(outcome.centre[:2]), state.footprint))
        self._arrive(state, target, plan)
        info = {"arrival_error": plan.arrival_error / self.length}
        return self._report(target, MoveStatus.REACHED, "", info, len(plan.rolls))

    def _robot_finished(self, move: int) -> bool:
        """Whether the robot says it completed ``move`` (its own count, asked after a failure)."""
        try:
            count = self.actuators.moves_completed()
        except Exception:  # the robot cannot be asked either: keep our own account
            return False
        return count is not None and count > move

    def _arrive(self, state: RobotState, target: Offset, plan: MovePlan) -> None:
        move = len(self.moves)
        self.state = state
        self.cell = target
        self.path.append(target)
        self.track.extend(plan.track[1:])
        self.track_moves.extend([move + 1] * (len(plan.track) - 1))

    def finish(self) -> dict[str, Any]:
        """Execution metrics (strut lengths): rolls per move, deviation of the predicted track."""
        done = [m for m in self.moves if m.ok]
        rolls = sum(m.rolls for m in done)
        deviation = self.deviation()
        tracking = self.tracking_errors()
        return {
            "moves_requested": len(self.moves),
            "moves_done": len(done),
            "rolls": rolls,
            "rolls_per_move": rolls / len(done) if done else None,
            "mean_deviation": float(deviation.mean()) if len(deviation) else None,
            "max_deviation": float(deviation.max()) if len(deviation) else None,
            "max_arrival_error": max((float(m.info["arrival_error"]) for m in done), default=None),
            "commands": len(self.sent),
            "mean_tracking_error": float(tracking.mean()) if len(tracking) else None,
            "max_tracking_error": float(tracking.max()) if len(tracking) else None,
            "stopped": self.stopped,
            "mapping": self.mapping.to_dict() if self.mapping else None,
            "units": "strut lengths",
        }

    # --- the gait planner ------------------------------------------------------------------

    @property
    def length(self) -> float:
        """One strut length in metres (the unit of every reported deviation)."""
        return self.model.robot.params.strut_length

    def plan_move(self, state: RobotState, source: Offset, target: Offset) -> MovePlan:
        """The roll sequence for the hex move ``source`` → ``target`` from ``state`` (module docstring).

        The candidates are computed once per face from ``rest(face)`` and moved to the robot's pose
        (:class:`PlanarFrame`, as the model's tips are), so planning a move costs a few array
        products, not 45 roll predictions.
        """
        assert self.mapping is not None
        a, b = self.mapping.ground(source), self.mapping.ground(target)
        frame = PlanarFrame.of(self.model, state)
        if frame is None:  # not a resting pose: predict every candidate from it
            candidates = self._enumerate(state)
            ends = np.array([c.state.footprint for c in candidates])
        else:
            candidates, ends = self._from_rest(state.face)
            ends = frame.points(ends)
        errors = np.linalg.norm(ends - b, axis=1)
        best = float(errors.min())
        limit = best + self.options.near * self.length
        near = [i for i, e in enumerate(errors.tolist()) if e <= limit]
        fewest = min(len(candidates[i].rolls) for i in near)
        plans = []
        for i in (i for i in near if len(candidates[i].rolls) == fewest):
            if frame is None:
                track = self.predict(state, candidates[i].rolls)
            else:
                track = frame.points(self._track(state.face, i))
            plans.append((float(segment_distance(track[:, :2], a, b).mean()), i, track))
        _, chosen, track = min(plans, key=lambda p: p[0])
        c = candidates[chosen]
        end = c.state if frame is None else frame.state(c.state)
        return MovePlan(c.rolls, end, track, float(errors[chosen]))

    def _from_rest(self, face: Face) -> tuple[list[_Candidate], np.ndarray]:
        """The candidates from ``rest(face)`` and their end footprints (n, 2), computed once per face."""
        candidates = self._rest.candidates
        if face not in candidates:
            found = self._enumerate(self.model.rest(face))
            candidates[face] = (found, np.array([c.state.footprint for c in found]))
        return candidates[face]

    def _track(self, face: Face, index: int) -> np.ndarray:
        """The predicted centre track of candidate ``index`` from ``rest(face)`` (cached)."""
        key, tracks = (face, index), self._rest.tracks
        if key not in tracks:
            tracks[key] = self.predict(self.model.rest(face), self._from_rest(face)[0][index].rolls)
        return tracks[key]

    def _enumerate(self, state: RobotState) -> list[_Candidate]:
        """Every non-reversing roll sequence of 1..depth rolls from ``state``, with its end state."""
        out: list[_Candidate] = []
        frontier = [_Candidate([], state)]
        for _ in range(self.options.depth):
            grown = []
            for c in frontier:
                back = c.rolls[-1].second.hinge if c.rolls else None
                for roll in self.model.rolls(c.state.face):
                    if roll.first.hinge != back:
                        grown.append(_Candidate([*c.rolls, roll], self.model.roll(c.state, roll)))
            out.extend(grown)
            frontier = grown
        return out

    def predict(self, state: RobotState, rolls: list[Roll]) -> np.ndarray:
        """Predicted centre positions (n, 3) along ``rolls`` from ``state``, the start included."""
        points = [state.pose.centre.copy()]
        for roll in rolls:
            for tip in roll.tips:
                points.extend(self.model.tip_arc(state, tip.hinge, self.options.samples)[1:])
                state = self.model.tip(state, tip.hinge)
        return np.array(points)

    # --- metrics ---------------------------------------------------------------------------

    def predicted_track(self) -> np.ndarray:
        """The predicted centre track of the completed moves, (n, 3), metres."""
        return np.array(self.track)

    def deviation(self) -> np.ndarray:
        """Ground distance of every predicted track point from the hex path, in strut lengths."""
        if self.mapping is None or len(self.track) < 2:
            return np.zeros(0)
        vertices = np.array([self.mapping.ground(c) for c in self.path])
        return polyline_distance(self.predicted_track()[:, :2], vertices) / self.length

    def tracking_errors(self) -> np.ndarray:
        """Distance between the reported and the predicted centre after each tip, in strut lengths."""
        return np.array([np.linalg.norm(r - p) for r, p in self.reported]) / self.length

    def _report(
        self, target: Offset, status: MoveStatus, reason: str, info: dict[str, Any] | None = None, rolls: int = 0
    ) -> MoveReport:
        assert self.cell is not None
        report = MoveReport(target, status, self.cell, reason, rolls, info or {})
        self.moves.append(report)
        return report


def check_path(path: list[Offset]) -> None:
    """InputError unless ``path`` is a non-empty chain of neighbouring odd-r offset cells."""
    if not path:
        raise InputError("empty path")
    for a, b in itertools.pairwise(path):
        if direction_between(a, b) is None:
            raise InputError(f"path is broken: {a} -> {b} are not neighbouring cells")


def roll_path(controller: Controller, path: list[Offset]) -> list[MoveReport]:
    """Start ``controller`` on ``path[0]`` and execute every move; stop at the first failure."""
    check_path(path)
    controller.start(path[0])
    reports = []
    for cell in path[1:]:
        report = controller.execute(cell)
        reports.append(report)
        if not report.ok:
            break
    return reports
