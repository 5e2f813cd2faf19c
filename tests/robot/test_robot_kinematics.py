"""Rigid rolling, the two-step gait and its footprint lattice (paper, Section III, Fig. 2)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from satplanner.robot.calibration import PHYSICS_SLIP
from satplanner.robot.kinematics import RobotState, RollingModel
from satplanner.robot.model import edge, face_edges

RIGID = RollingModel()
SLIPPING = RollingModel(slip=PHYSICS_SLIP)
L = RIGID.robot.params.strut_length
FACES = st.sampled_from(RIGID.robot.faces)
EQUILATERAL = st.sampled_from(RIGID.robot.equilateral_faces)
HEADINGS = st.floats(-math.pi, math.pi)


def assert_resting(model: RollingModel, state: RobotState) -> None:
    ground = state.pose.apply(model.robot.nodes)
    on_ground = list(state.face)
    assert np.allclose(ground[on_ground, 2], 0.0, atol=1e-9)
    others = [i for i in range(12) if i not in state.face]
    assert (ground[others, 2] > 1e-6).all()
    assert np.allclose(state.pose.rotation @ state.pose.rotation.T, np.eye(3), atol=1e-9)
    assert np.linalg.det(state.pose.rotation) == pytest.approx(1.0)


@given(FACES, HEADINGS, st.floats(-5, 5), st.floats(-5, 5))
def test_resting_pose_puts_the_face_on_the_ground(face, heading, x, y) -> None:
    state = RIGID.rest(face, (x, y), heading)
    assert_resting(RIGID, state)
    assert state.footprint == pytest.approx([x, y])


def test_centre_heights() -> None:
    for f in RIGID.robot.equilateral_faces:
        assert RIGID.rest(f).pose.centre[2] == pytest.approx(0.433, abs=1e-3)
    for f in RIGID.robot.isosceles_faces:
        assert RIGID.rest(f).pose.centre[2] == pytest.approx(0.447, abs=1e-3)


@given(FACES, HEADINGS, st.integers(0, 2))
def test_a_tip_is_a_rigid_rotation_about_the_hinge(face, heading, which) -> None:
    state = RIGID.rest(face, (0.3, -0.2), heading)
    hinge = face_edges(face)[which]
    after = RIGID.tip(state, hinge)
    assert after.face == RIGID.robot.neighbour_face(face, hinge)
    assert_resting(RIGID, after)
    before_nodes, after_nodes = state.pose.apply(RIGID.robot.nodes), after.pose.apply(RIGID.robot.nodes)
    assert np.allclose(before_nodes[list(hinge)], after_nodes[list(hinge)], atol=1e-9)
    arc = RIGID.tip_arc(state, hinge, 8)
    assert np.allclose(arc[0], state.pose.centre) and np.allclose(arc[-1], after.pose.centre)
    pivot = before_nodes[hinge[0]]
    radius = np.linalg.norm(np.cross(arc - pivot, before_nodes[hinge[1]] - pivot), axis=1)
    assert np.allclose(radius, radius[0])  # the centre moves on a circle about the hinge
    assert RIGID.tip(after, hinge).pose.centre == pytest.approx(state.pose.centre)


def test_step_lengths_match_rigid_rolling() -> None:
    start = RIGID.rest((0, 4, 10))
    for roll in RIGID.rolls(start.face):
        middle = RIGID.tip(start, roll.first.hinge)
        end = RIGID.roll(start, roll)
        assert np.linalg.norm(middle.footprint - start.footprint) == pytest.approx(0.314 * L, abs=1e-3)
        assert np.linalg.norm(end.footprint - start.footprint) == pytest.approx(0.573 * L, abs=1e-3)
    assert RIGID.roll_length == pytest.approx(0.5727, abs=1e-4)


def test_cable_to_contract_matches_the_physics_facts() -> None:
    # Step 1 (notes): base (0,4,10): contract (4,10) -> (0,2,4); (0,10) -> (4,6,10); (0,4) -> (0,8,10)
    for cable, onto in (((4, 10), (0, 2, 4)), ((0, 10), (4, 6, 10)), ((0, 4), (0, 8, 10))):
        hinge = RIGID.tip_for_cable((0, 4, 10), cable)
        assert hinge is not None and RIGID.robot.neighbour_face((0, 4, 10), hinge) == onto
    # Step 2: (0,2,4) contract (2,5) -> (2,4,11); (0,8,10) contract (1,8) -> (0,5,8)
    assert RIGID.make_tip((0, 2, 4), (2, 4)).cable == (2, 5)
    assert RIGID.make_tip((0, 8, 10), (0, 8)).cable == (1, 8)


@given(FACES, st.integers(0, 2))
def test_cable_choice_is_invertible(face, which) -> None:
    hinge = face_edges(face)[which]
    if not RIGID.robot.is_equilateral(face) and hinge in RIGID.robot.gaps:
        with pytest.raises(ValueError):
            RIGID.contraction_cable(face, hinge)
        return
    cable = RIGID.contraction_cable(face, hinge)
    assert cable in RIGID.robot.cables
    assert RIGID.tip_for_cable(face, cable) == hinge


def test_a_cable_off_the_gait_tips_nothing() -> None:
    assert RIGID.tip_for_cable((0, 4, 10), (3, 9)) is None


@given(EQUILATERAL)
def test_two_step_rolls_go_equilateral_isosceles_equilateral(face) -> None:
    rolls = RIGID.rolls(face)
    assert len({r.second.onto for r in rolls}) == 3
    for r in rolls:
        assert not RIGID.robot.is_equilateral(r.first.onto)
        assert RIGID.robot.is_equilateral(r.second.onto)
        assert r.second.face == r.first.onto


@given(EQUILATERAL, HEADINGS)
def test_three_directions_120_degrees_apart_one_leads_back(face, heading) -> None:
    start = RIGID.rest(face, (0.0, 0.0), heading)
    ends = [RIGID.roll(start, r) for r in RIGID.rolls(face)]
    angles = sorted(math.degrees(math.atan2(e.footprint[1], e.footprint[0])) % 360 for e in ends)
    assert np.allclose(np.diff(angles), 120.0)
    for roll, end in zip(RIGID.rolls(face), ends, strict=True):
        back = RIGID.two_step_roll(end.face, roll.second.hinge)
        returned = RIGID.roll(end, back)
        assert returned.face == face and returned.footprint == pytest.approx(start.footprint, abs=1e-9)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.integers(0, 2), min_size=1, max_size=30), HEADINGS)
def test_footprints_form_a_honeycomb(choices, heading) -> None:
    """Every footprint of a random walk sits on the honeycomb spanned by the first rolls."""
    start = RIGID.rest((0, 4, 10), (0.0, 0.0), heading)
    a = RIGID.roll_length
    first = [RIGID.roll(start, r).footprint for r in RIGID.rolls(start.face)]
    # Sublattice vectors (A to A) and the A->B offset define the honeycomb.
    u, v = first[0] - first[1], first[0] - first[2]
    basis = np.column_stack([u, v])
    state = start
    for i, c in enumerate(choices):
        state = RIGID.roll(state, RIGID.rolls(state.face)[c])
        p = state.footprint - (first[0] if i % 2 == 0 else 0.0)
        coords = np.linalg.solve(basis, p)
        assert np.allclose(coords, np.round(coords), atol=1e-6), (i, coords)
    assert np.linalg.norm(u) == pytest.approx(a * math.sqrt(3))


def test_slipping_rolls_are_shorter_and_close_a_hexagon() -> None:
    start = SLIPPING.rest((0, 4, 10))
    assert SLIPPING.roll_length == pytest.approx(0.407, abs=2e-3)
    # six consecutive left turns return to the start
    state, heading_in = start, None
    for _ in range(6):
        options = []
        for r in SLIPPING.rolls(state.face):
            end = SLIPPING.roll(state, r)
            d = end.footprint - state.footprint
            turn = (
                0.0 if heading_in is None else math.atan2(heading_in[0] * d[1] - heading_in[1] * d[0], heading_in @ d)
            )
            options.append((turn, end, d))
        turn, state, heading_in = max(options, key=lambda o: o[0]) if heading_in is not None else options[0]
    assert np.linalg.norm(state.footprint - start.footprint) < 1e-9


@given(FACES, HEADINGS, st.integers(0, 2))
def test_slipping_tip_stays_a_resting_state_and_the_arc_ends_there(face, heading, which) -> None:
    hinge = face_edges(face)[which]
    if not RIGID.robot.is_equilateral(face) and hinge in RIGID.robot.gaps:
        return
    state = SLIPPING.rest(face, (0.0, 0.0), heading)
    after = SLIPPING.tip(state, hinge)
    assert_resting(SLIPPING, after)
    assert SLIPPING.tip_arc(state, hinge, 6)[-1] == pytest.approx(after.pose.centre)


@given(FACES, HEADINGS, st.floats(-3, 3), st.floats(-3, 3), st.integers(0, 2))
def test_tips_placed_from_the_cache_are_the_tips_computed_from_the_state(face, heading, x, y, which) -> None:
    # The cached tips of rest(face) moved onto the robot's pose (how the executors plan and roll
    # cheaply) against the tip computed from the state itself; tip_with_arc is tip and tip_arc.
    hinge = face_edges(face)[which]
    if not SLIPPING.robot.is_equilateral(face) and hinge in SLIPPING.robot.gaps:
        return
    state = SLIPPING.rest(face, (x, y), heading)
    tipped, arc = SLIPPING.tip_with_arc(state, hinge, 12)
    direct = SLIPPING._tip(state, hinge)
    assert tipped.face == direct.face
    assert np.allclose(tipped.pose.rotation, direct.pose.rotation, atol=1e-12)
    assert np.allclose(tipped.pose.translation, direct.pose.translation, atol=1e-12)
    assert np.allclose(arc, SLIPPING._tip_arc(state, hinge, 12), atol=1e-12)
    again = SLIPPING.tip(state, hinge)  # the remembered tip: the same values
    assert np.array_equal(again.pose.rotation, tipped.pose.rotation) and again.face == tipped.face
    assert np.array_equal(SLIPPING.tip_arc(state, hinge, 12), arc)


def test_the_remembered_tip_answers_only_its_own_state_and_hinge() -> None:
    face = SLIPPING.robot.equilateral_faces[0]
    state = SLIPPING.rest(face, (0.5, -0.2), 0.3)
    first, second = face_edges(face)[:2]
    SLIPPING.tip(state, first)
    other = SLIPPING.tip(state, second)  # same state, other hinge
    assert np.allclose(other.pose.translation, SLIPPING._tip(state, second).pose.translation, atol=1e-12)
    moved = SLIPPING.rest(face, (1.5, -0.2), 0.3)  # equal face, other pose
    assert np.allclose(SLIPPING.tip(moved, second).pose.translation, SLIPPING._tip(moved, second).pose.translation)
    assert not np.allclose(SLIPPING.tip(moved, second).pose.translation, other.pose.translation)


@given(FACES, HEADINGS, st.floats(-3, 3), st.floats(-3, 3))
def test_match_reads_a_resting_state_back(face, heading, x, y) -> None:
    state = RIGID.rest(face, (x, y), heading)
    back = RIGID.match(face, state.pose.apply(RIGID.robot.nodes))
    assert np.allclose(back.pose.rotation, state.pose.rotation, atol=1e-9)
    assert np.allclose(back.pose.translation, state.pose.translation, atol=1e-9)


def test_edge_is_canonical() -> None:
    assert edge(5, 2) == (2, 5)
