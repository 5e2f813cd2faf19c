"""The six-strut tensegrity's topology and geometry (paper, Section III)."""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest

from satplanner.errors import InputError
from satplanner.robot.model import RobotParams, Tensegrity, edge, face_edges

ROBOT = Tensegrity()


def test_counts() -> None:
    assert ROBOT.nodes.shape == (12, 3)
    assert len(ROBOT.struts) == 6
    assert len(ROBOT.cables) == 24
    assert len(ROBOT.gaps) == 6
    assert len(ROBOT.faces) == 20
    assert len(ROBOT.equilateral_faces) == 8
    assert len(ROBOT.isosceles_faces) == 12


def test_struts_come_in_three_parallel_pairs() -> None:
    directions = [ROBOT.nodes[b] - ROBOT.nodes[a] for a, b in ROBOT.struts]
    for k in range(0, 6, 2):
        assert np.allclose(np.cross(directions[k], directions[k + 1]), 0.0)
        assert abs(float(np.dot(directions[k], directions[(k + 2) % 6]))) < 1e-12


def test_every_node_has_four_cables_and_lies_on_one_sphere() -> None:
    degree = Counter(n for c in ROBOT.cables for n in c)
    assert set(degree.values()) == {4}
    radii = np.linalg.norm(ROBOT.nodes, axis=1)
    assert np.allclose(radii, radii[0])
    assert radii[0] == pytest.approx(0.559, abs=1e-3)
    assert ROBOT.cable_length == pytest.approx(math.sqrt(6) / 4)


def test_faces_are_the_convex_hull() -> None:
    from scipy.spatial import ConvexHull

    hull = sorted(tuple(sorted(int(i) for i in s)) for s in ConvexHull(ROBOT.nodes).simplices)
    assert hull == sorted(ROBOT.faces)


def test_equilateral_faces_are_equilateral_and_isosceles_are_isosceles() -> None:
    for f in ROBOT.equilateral_faces:
        sides = [ROBOT.distance(*e) for e in face_edges(f)]
        assert np.allclose(sides, ROBOT.cable_length)
    for f in ROBOT.isosceles_faces:
        sides = sorted(ROBOT.distance(*e) for e in face_edges(f))
        assert sides[0] == pytest.approx(0.5)
        assert sides[1] == pytest.approx(sides[2]) == pytest.approx(ROBOT.cable_length)


def test_every_cable_borders_one_equilateral_and_one_isosceles_face() -> None:
    for cable in ROBOT.cables:
        around = [f for f in ROBOT.faces if cable in face_edges(f)]
        assert len(around) == 2
        assert sorted(ROBOT.is_equilateral(f) for f in around) == [False, True]


def test_every_gap_borders_two_isosceles_faces() -> None:
    for gap in ROBOT.gaps:
        around = [f for f in ROBOT.faces if gap in face_edges(f)]
        assert len(around) == 2
        assert not any(ROBOT.is_equilateral(f) for f in around)


def test_face_adjacency() -> None:
    for f in ROBOT.faces:
        neighbours = [ROBOT.neighbour_face(f, e) for e in face_edges(f)]
        assert len(set(neighbours)) == 3
        kinds = sorted(ROBOT.is_equilateral(n) for n in neighbours)
        assert kinds == ([False, False, False] if ROBOT.is_equilateral(f) else [False, True, True])
        for n, e in zip(neighbours, face_edges(f), strict=True):
            assert ROBOT.neighbour_face(n, e) == f


def test_known_faces_from_the_notes() -> None:
    assert ROBOT.equilateral_faces == (
        (0, 4, 10),
        (0, 5, 8),
        (1, 6, 10),
        (1, 7, 8),
        (2, 4, 11),
        (2, 5, 9),
        (3, 6, 11),
        (3, 7, 9),
    )
    assert (0, 2, 4) in ROBOT.isosceles_faces and (5, 7, 9) in ROBOT.isosceles_faces


def test_outward_normals_point_away_from_the_centre() -> None:
    for f in ROBOT.faces:
        n = ROBOT.outward_normal(f)
        assert np.dot(n, ROBOT.nodes[list(f)].mean(axis=0)) > 0
        assert np.linalg.norm(n) == pytest.approx(1.0)


def test_cable_index_and_bad_input() -> None:
    assert ROBOT.cables[ROBOT.cable_index((10, 4))] == edge(4, 10)
    with pytest.raises(InputError, match="not a cable"):
        ROBOT.cable_index((0, 1))
    with pytest.raises(InputError, match="strut_length"):
        RobotParams(strut_length=0)
    with pytest.raises(InputError, match="rest_ratio"):
        RobotParams(rest_ratio=1.5)


def test_geometry_scales_with_strut_length() -> None:
    big = Tensegrity(RobotParams(strut_length=2.0))
    assert np.allclose(big.nodes, 2.0 * ROBOT.nodes)
    assert big.cables == ROBOT.cables and big.faces == ROBOT.faces
