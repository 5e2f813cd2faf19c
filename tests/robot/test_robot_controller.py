"""The hex-cell ↔ ground mapping and the Controller (paper, Section IV-B)."""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from satplanner.errors import InputError
from satplanner.robot.actuators import KinematicActuators
from satplanner.robot.calibration import gait_model
from satplanner.robot.commands import CableCommand, StepOutcome
from satplanner.robot.controller import Controller, ControllerOptions, polyline_distance, roll_path
from satplanner.robot.groundmap import HexGroundMap
from satplanner.sim.executor import MoveStatus
from satplanner.world.hexgrid import neighbor, neighbors

RIGID = gait_model(rigid=True)
CALIBRATED = gait_model()
START = RIGID.robot.equilateral_faces[0]
CELLS = st.tuples(st.integers(-30, 30), st.integers(-30, 30))


def walk(start, directions):
    path = [start]
    for d in directions:
        path.append(neighbor(path[-1], d))
    return path


def controller(model=RIGID, **kw) -> Controller:
    return Controller(KinematicActuators(model, model.rest(START)), model, **kw)


@given(CELLS, CELLS, st.floats(0.1, 5), st.floats(-math.pi, math.pi))
def test_mapping_ground_and_cell_are_inverse(anchor, cell, scale, heading) -> None:
    m = HexGroundMap(anchor, (1.5, -2.0), scale, heading)
    assert m.cell(m.ground(cell)) == cell
    assert m.ground(anchor) == pytest.approx([1.5, -2.0])


@given(CELLS)
def test_mapping_neighbours_are_one_cell_apart_counter_clockwise(cell) -> None:
    m = HexGroundMap((0, 0), (0.0, 0.0), 2.0, 0.3)
    here = m.ground(cell)
    for d, n in enumerate(neighbors(cell)):
        v = m.ground(n) - here
        assert np.linalg.norm(v) == pytest.approx(2.0)
        assert math.atan2(v[1], v[0]) == pytest.approx(math.remainder(0.3 + d * math.pi / 3, 2 * math.pi))


def test_aligned_mapping_sits_on_the_two_roll_lattice() -> None:
    state = RIGID.rest(START)
    m = HexGroundMap.aligned(RIGID, state, (4, 7))
    assert m.ground((4, 7)) == pytest.approx(state.footprint)
    assert m.scale == pytest.approx(RIGID.roll_length * math.sqrt(3))
    assert abs(m.heading) <= math.pi / 6
    assert HexGroundMap.aligned(RIGID, state, (0, 0), steps=2).scale == pytest.approx(2 * m.scale)
    with pytest.raises(InputError):
        HexGroundMap((0, 0), (0, 0), -1.0, 0.0)


@settings(max_examples=20, deadline=None)
@given(CELLS, st.lists(st.integers(0, 5), min_size=1, max_size=12))
def test_every_hex_move_is_two_rolls_and_lands_on_the_cell(start, directions) -> None:
    path = walk(start, directions)
    c = controller()
    reports = roll_path(c, path)
    assert all(r.ok for r in reports) and [r.position for r in reports] == path[1:]
    metrics = c.finish()
    assert metrics["rolls_per_move"] == 2.0
    assert metrics["max_arrival_error"] < 1e-9
    # the intermediate footprint is half a roll off the line: a/2 (0.286 L) bounds the deviation
    assert metrics["max_deviation"] <= RIGID.roll_length / 2 / RIGID.robot.params.strut_length + 1e-9
    assert 0.0 < metrics["mean_deviation"] < metrics["max_deviation"]
    assert metrics["commands"] == 4 * len(directions)
    assert c.actuators.face() == c.state.face


@settings(max_examples=10, deadline=None)
@given(st.lists(st.integers(0, 5), min_size=1, max_size=10))
def test_calibrated_controller_stays_on_the_path(directions) -> None:
    c = controller(CALIBRATED)
    reports = roll_path(c, walk((0, 0), directions))
    assert all(r.ok for r in reports)
    metrics = c.finish()
    assert metrics["rolls_per_move"] == 2.0
    assert metrics["max_arrival_error"] < 0.1
    assert metrics["max_deviation"] < 0.35


def test_coarser_mapping_takes_more_rolls_per_move() -> None:
    state = RIGID.rest(START)
    c = controller(mapping=HexGroundMap.aligned(RIGID, state, (0, 0), steps=2))
    roll_path(c, walk((0, 0), [0, 1, 2, 3, 4, 5]))
    assert c.finish()["rolls_per_move"] == 4.0
    assert c.finish()["max_arrival_error"] < 1e-9


def test_misaligned_mapping_still_reaches_the_nearest_footprint() -> None:
    state = RIGID.rest(START)
    mapping = HexGroundMap.aligned(RIGID, state, (0, 0), heading=math.radians(20.0))
    c = controller(mapping=mapping, options=ControllerOptions(depth=5))
    reports = roll_path(c, walk((0, 0), [0, 0, 0, 1, 1, 1]))
    assert all(r.ok for r in reports)
    assert c.finish()["max_arrival_error"] < 0.5


def test_predicted_track_is_continuous_and_starts_at_the_robot() -> None:
    c = controller()
    roll_path(c, walk((0, 0), [0, 1, 2]))
    track = c.predicted_track()
    assert track[0] == pytest.approx(RIGID.rest(START).pose.centre)
    assert np.linalg.norm(np.diff(track[:, :2], axis=0), axis=1).max() < 0.1


def test_controllers_of_one_model_share_the_planned_candidates_and_roll_alike() -> None:
    # A benchmark builds a fresh robot and Controller per trial: the candidates from rest(face) are
    # computed once per model and options, and a later Controller rolls exactly as the first did.
    path = walk((0, 0), [0, 1, 1, 2, 3, 4, 5, 5, 0])
    first, second = controller(CALIBRATED), controller(CALIBRATED)
    roll_path(first, path)
    roll_path(second, path)
    assert first._rest is second._rest and first._rest.candidates
    assert [c.cable for c in first.sent] == [c.cable for c in second.sent]
    assert np.array_equal(first.predicted_track(), second.predicted_track())
    assert np.array_equal(np.array(first.actuators.trace), np.array(second.actuators.trace))
    assert controller(CALIBRATED, options=ControllerOptions(depth=3))._rest is not first._rest


def test_broken_paths_and_order_are_refused() -> None:
    with pytest.raises(InputError, match="broken"):
        roll_path(controller(), [(0, 0), (2, 0)])
    c = controller()
    with pytest.raises(RuntimeError):
        c.execute((1, 0))
    c.start((0, 0))
    report = c.execute((5, 5))  # the Executor port's rule: refused, not raised, nothing rolled
    assert report.status is MoveStatus.REFUSED and report.position == (0, 0) and not c.sent


class LandsElsewhere(KinematicActuators):
    """Lands the third tip on the wrong face (as a slipping real robot might)."""

    def execute(self, command: CableCommand, abort: threading.Event | None = None) -> StepOutcome:
        outcome = super().execute(command, abort)
        if command.move == 1 and command.step == 2:
            return StepOutcome(RIGID.robot.equilateral_faces[-1], True, 0.5, 1.0)
        return outcome


class LinkDies(KinematicActuators):
    def execute(self, command: CableCommand, abort: threading.Event | None = None) -> StepOutcome:
        if command.move == 2:
            raise ConnectionError("robot gone")
        return super().execute(command, abort)


@pytest.mark.parametrize(("kind", "done"), [(LandsElsewhere, 1), (LinkDies, 2)])
def test_a_failed_tip_stops_the_run_and_says_which_moves_were_done(kind, done) -> None:
    c = Controller(kind(RIGID, RIGID.rest(START)), RIGID)
    reports = roll_path(c, walk((0, 0), [0, 0, 0, 0]))
    assert [r.ok for r in reports] == [True] * done + [False]
    metrics = c.finish()
    assert metrics["moves_done"] == done and metrics["stopped"]
    assert not c.execute(neighbor(c.cell, 0)).ok  # stays stopped


def test_polyline_distance() -> None:
    pts = np.array([[0.5, 1.0], [2.0, 0.0], [-1.0, 0.0]])
    verts = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    assert polyline_distance(pts, verts) == pytest.approx([0.5, 1.0, 1.0])
