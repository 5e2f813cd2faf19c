"""Hex geometry: fixed vectors from the issue and Red Blob Games' conventions, plus properties."""

from __future__ import annotations

import hashlib
import itertools
import math
import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from satplanner.world import hexgrid as hg
from satplanner.world.dataset import DEFAULT_CONFIG, generate_map

coord = st.integers(-200, 200)
cells = st.tuples(coord, coord)


def test_neighbours_match_the_odd_r_tables() -> None:
    # Issue #2's tables, in its order: E, W, NE, NW, SE, SW.
    x, y = 5, 4
    even = {(x + 1, y), (x - 1, y), (x, y - 1), (x - 1, y - 1), (x, y + 1), (x - 1, y + 1)}
    assert set(hg.neighbors((x, y))) == even
    y = 5
    odd = {(x + 1, y), (x - 1, y), (x + 1, y - 1), (x, y - 1), (x + 1, y + 1), (x, y + 1)}
    assert set(hg.neighbors((x, y))) == odd


def test_direction_names_are_stable() -> None:
    assert hg.DIRECTION_NAMES == ("E", "NE", "NW", "W", "SW", "SE")
    assert hg.neighbor((2, 2), 0) == (3, 2)
    assert hg.neighbor((2, 2), 1) == (2, 1)  # NE from an even row
    assert hg.neighbor((2, 3), 1) == (3, 2)  # NE from an odd row
    assert hg.neighbor((2, 3), 4) == (2, 4)  # SW from an odd row


def test_offset_axial_vectors() -> None:
    # Red Blob Games: odd-r (col, row) -> axial (q, r) = (col - (row - (row&1)) / 2, row)
    assert hg.offset_to_axial((0, 0)) == (0, 0)
    assert hg.offset_to_axial((3, 1)) == (3, 1)
    assert hg.offset_to_axial((3, 2)) == (2, 2)
    assert hg.offset_to_axial((0, 5)) == (-2, 5)


@given(cells)
def test_round_trips(c: hg.Offset) -> None:
    assert hg.axial_to_offset(hg.offset_to_axial(c)) == c
    a = hg.offset_to_axial(c)
    assert hg.cube_to_axial(hg.axial_to_cube(a)) == a
    assert sum(hg.axial_to_cube(a)) == 0
    assert hg.point_to_cell(*hg.center(c)) == c


@given(cells, cells, cells)
def test_distance_is_a_metric(a: hg.Offset, b: hg.Offset, c: hg.Offset) -> None:
    assert hg.distance(a, a) == 0 and type(hg.distance(a, b)) is int  # a move count, usable as an index
    assert hg.distance(a, b) == hg.distance(b, a)
    assert (hg.distance(a, b) == 0) == (a == b)
    assert hg.distance(a, c) <= hg.distance(a, b) + hg.distance(b, c)


@given(cells)
def test_neighbours_are_at_distance_one_and_unit_euclidean(c: hg.Offset) -> None:
    ns = hg.neighbors(c)
    assert len(set(ns)) == 6
    for d, n in enumerate(ns):
        assert hg.distance(c, n) == 1
        assert math.isclose(hg.euclidean(c, n), 1.0)
        assert hg.direction_between(c, n) == d
        assert hg.neighbor(n, (d + 3) % 6) == c  # opposite direction leads back


@given(cells, cells)
def test_line_is_contiguous_and_as_long_as_the_distance(a: hg.Offset, b: hg.Offset) -> None:
    ln = hg.line(a, b)
    assert ln[0] == a and ln[-1] == b
    assert len(ln) == hg.distance(a, b) + 1
    assert all(hg.distance(p, q) == 1 for p, q in itertools.pairwise(ln))


@given(cells, st.integers(0, 6))
def test_rings_and_discs(c: hg.Offset, k: int) -> None:
    ring = hg.ring(c, k)
    assert len(ring) == max(1, 6 * k) and len(set(ring)) == len(ring)
    assert all(hg.distance(c, r) == k for r in ring)
    disc = hg.disc(c, k)
    assert len(disc) == 3 * k * (k + 1) + 1 and len(set(disc)) == len(disc)
    assert disc[0] == c


@given(cells)
def test_euclidean_never_exceeds_hex_distance(c: hg.Offset) -> None:
    # Why the paper's Euclidean heuristic is admissible: each move is exactly one unit long.
    for d in hg.disc((0, 0), 5):
        assert hg.euclidean(c, (c[0] + d[0], c[1] + d[1])) <= hg.distance(c, (c[0] + d[0], c[1] + d[1])) + 1e-9


def test_parse_cell_and_path() -> None:
    assert hg.parse_cell(" 3,4 ") == (3, 4)
    assert hg.parse_path("0,0;1,0; 2,0") == [(0, 0), (1, 0), (2, 0)]
    for bad in ("3", "a,b", "1,2,3"):
        try:
            hg.parse_cell(bad)
        except ValueError as exc:
            assert repr(bad) in str(exc)
        else:
            raise AssertionError(bad)


@given(cells, cells, cells)
def test_line_is_translation_invariant(a: hg.Offset, b: hg.Offset, shift: hg.Offset) -> None:
    qa, qb, qs = hg.offset_to_axial(a), hg.offset_to_axial(b), hg.offset_to_axial(shift)
    moved = hg.axial_line((qa[0] + qs[0], qa[1] + qs[1]), (qb[0] + qs[0], qb[1] + qs[1]))
    assert moved == [(q + qs[0], r + qs[1]) for q, r in hg.axial_line(qa, qb)]


@given(
    st.tuples(st.integers(0, 60), st.integers(0, 60)),
    st.tuples(st.integers(0, 60), st.integers(0, 60)),
    st.sets(st.tuples(st.integers(0, 60), st.integers(0, 60)), max_size=30),
)
def test_line_meets_is_the_drawn_line_against_the_cells(a: hg.Offset, b: hg.Offset, cells: set[hg.Offset]) -> None:
    """line_meets answers without drawing the line exactly what intersecting the drawn line answers."""
    on_line = set(hg.line(a, b)[1:])
    cells = cells | set(list(on_line)[:1])  # often include a cell of the line itself
    assert hg.line_meets(a, b, cells) == (not cells.isdisjoint(on_line))
    assert hg.line_meets(a, b, cells - on_line) is False


def test_neighbors_toward_are_the_neighbours_closer_to_the_goal() -> None:
    for cell in [(x, y) for x in range(-2, 5) for y in range(-2, 5)]:
        for goal in [(0, 0), (3, 1), (-2, 4), (4, 4), cell]:
            expected = [n for n in hg.neighbors(cell) if hg.distance(n, goal) < hg.distance(cell, goal)]
            assert hg.neighbors_toward(cell, goal) == expected


@given(cells, cells)
def test_neighbors_toward_far_and_near_goals(cell: hg.Offset, goal: hg.Offset) -> None:
    expected = [n for n in hg.neighbors(cell) if hg.distance(n, goal) < hg.distance(cell, goal)]
    assert hg.neighbors_toward(cell, goal) == expected


@pytest.mark.parametrize("radius", range(8))
def test_the_axial_disc_is_the_disc_around_the_origin(radius: int) -> None:
    """3k(k+1)+1 offsets, each once, the cells of :func:`disc` (the generator's clusters, the LiDAR's tables)."""
    offsets = list(hg.iter_disc_axial(radius))
    assert len(offsets) == len(set(offsets)) == 3 * radius * (radius + 1) + 1
    assert {hg.axial_to_offset(a) for a in offsets} == set(hg.disc((0, 0), radius))


def test_a_ring_needs_a_radius_and_a_cube_coordinate_needs_its_invariant() -> None:
    with pytest.raises(ValueError, match=r"^radius must be >= 0$"):
        hg.axial_ring((0, 0), -1)
    for bad in [(1, 1, 1), (1, 0, 0), (0, 0, -1)]:
        with pytest.raises(ValueError, match=re.escape(f"not a cube coordinate: {bad} (q + r + s must be 0)")):
            hg.cube_to_axial(bad)


points = st.tuples(st.floats(-300, 300), st.floats(-300, 300))


@given(st.lists(points, min_size=1, max_size=40))
def test_points_to_cells_is_point_to_cell_on_every_point(batch: list[tuple[float, float]]) -> None:
    assert hg.points_to_cells(batch).tolist() == [list(hg.point_to_cell(x, y)) for x, y in batch]


def test_points_to_cells_is_point_to_cell_near_every_kind_of_cell_edge() -> None:
    """20,000 points scattered round cell centres of both row parities: every rounding branch, every corner."""
    rng = np.random.default_rng(5)
    centres = np.array([hg.center((int(x), int(y))) for x, y in rng.integers(-50, 50, (20_000, 2))])
    batch = centres + rng.uniform(-0.6, 0.6, centres.shape)
    assert hg.points_to_cells(batch).tolist() == [list(hg.point_to_cell(x, y)) for x, y in batch]
    assert hg.points_to_cells([]).shape == (0, 2)


def test_points_exactly_on_cell_edges_and_corners_go_where_point_to_cell_puts_them() -> None:
    """A lattice of quarter steps holds points where two or three cube roundings tie: the tie rule must agree."""
    batch = [(i / 4, j / 4 * hg.SQRT3 / 2) for i in range(-12, 13) for j in range(-12, 13)]
    cells = hg.points_to_cells(batch)
    assert cells.dtype == np.int64 and cells.tolist() == [list(hg.point_to_cell(x, y)) for x, y in batch]


@given(st.floats(-50, 50), st.floats(-50, 50))
def test_cube_round_keeps_the_invariant_and_finds_the_hexagon_holding_the_point(q: float, r: float) -> None:
    rq, rr, rs = hg.cube_round(q, r, -q - r)
    assert rq + rr + rs == 0
    x, y = hg.center(hg.axial_to_offset((rq, rr)))
    assert math.hypot(q + r / 2 - x, r * math.sqrt(3) / 2 - y) <= 1 / math.sqrt(3) + 1e-9  # the hexagon's radius


def test_a_generated_map_is_the_golden_one() -> None:
    """The default generator's map of seed 7, bit for bit: its clusters are discs of :func:`hg.iter_disc_axial` and
    its shapes axial lines turned into offset cells, so a change in that geometry changes the dataset."""
    hexmap = generate_map(np.random.default_rng(7), DEFAULT_CONFIG)
    assert (hexmap.width, hexmap.height, int(hexmap.blocked.sum())) == (39, 39, 236)
    digest = hashlib.sha256(np.packbits(hexmap.blocked).tobytes()).hexdigest()
    assert digest == "1493e794c8591c585714046f09385b151200e1b65d35625b057ee21d7dd6f7a0"


def test_cells_that_are_not_neighbours_have_no_direction_between_them() -> None:
    for a, b in [((2, 2), (4, 2)), ((2, 2), (2, 2)), ((2, 3), (1, 2)), ((0, 0), (0, 2))]:
        assert hg.direction_between(a, b) is None, (a, b)


def test_a_line_never_meets_its_own_start() -> None:
    assert hg.line_meets((2, 2), (6, 4), {(2, 2)}) is False
    assert hg.line_meets((2, 2), (2, 2), {(2, 2), (3, 2)}) is False  # no line at all
    assert hg.line_meets((2, 2), (6, 4), {(2, 2), (6, 4)}) is True  # the far end counts


def test_an_empty_path_is_refused_by_name() -> None:
    for text in ("", " ; ;"):
        with pytest.raises(ValueError, match=r"^empty path$"):
            hg.parse_path(text)


def test_the_lines_from_a_cell_are_the_golden_ones() -> None:
    """Every line from the origin to a cell within 10, cell for cell: the LiDAR's ray tables are these lines, so
    a change in how a line breaks its ties (the nudge) changes what the robot sees."""
    lines = [hg.axial_line((0, 0), b) for b in hg.iter_disc_axial(10)]
    digest = hashlib.sha256(repr(lines).encode()).hexdigest()
    assert digest == "842f5229964be027d08318804813c5c9bc06f8a869234d110201d9273f88a755"
