"""The hex map: its refusals, cell queries, flat indexing and neighbour tables against the hex geometry's own
neighbours, the digest that keys stored results, copies, equality, pickling and the lazy cell lists."""

from __future__ import annotations

import hashlib
import pickle
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from satplanner.errors import InputError
from satplanner.world.hexgrid import center, neighbor, offset_to_axial
from satplanner.world.hexmap import CellList, HexMap, neighbor_table


@st.composite
def maps(draw: st.DrawFn) -> HexMap:
    """A random map of 1 to 9 rows and columns, up to half blocked."""
    h, w = draw(st.integers(1, 9)), draw(st.integers(1, 9))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    return HexMap(rng.random((h, w)) < draw(st.floats(0.0, 0.5)), draw(st.sampled_from(["", "m"])))


def on_map(m: HexMap) -> list[tuple[int, int]]:
    return [(x, y) for y in range(m.height) for x in range(m.width)]


@pytest.mark.parametrize(
    "grid", [np.zeros((0, 3), bool), np.zeros((3, 0), bool), np.zeros(4, bool), np.zeros((2, 2, 2))]
)
def test_a_map_needs_a_non_empty_2d_grid(grid: np.ndarray) -> None:
    with pytest.raises(
        InputError, match="^" + re.escape(f"a map needs a non-empty 2-D grid, got shape {grid.shape}") + "$"
    ):
        HexMap(grid)


def test_the_grid_is_read_only_and_its_size_is_kept_as_numbers() -> None:
    m = HexMap([[0, 1, 0], [0, 0, 0]], "two rows")
    assert (m.width, m.height, type(m.width), type(m.height), m.name) == (3, 2, int, int, "two rows")
    assert m.blocked.dtype == bool and not m.blocked.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        m.blocked[0, 0] = True
    assert repr(m) == "HexMap('two rows', 3x2, 1 blocked)" and HexMap([[0]]).name == ""


@settings(max_examples=60, deadline=None)
@given(maps())
def test_cell_queries_and_neighbours_agree_with_the_hex_geometry(m: HexMap) -> None:
    cells = set(on_map(m))
    for x in range(-2, m.width + 2):
        for y in range(-2, m.height + 2):
            cell = (x, y)
            assert m.in_bounds(cell) is (cell in cells)
            assert m.is_free(cell) is (cell in cells and not bool(m.blocked[y, x]))
    table, lists = m.neighbor_table, m.neighbor_lists
    assert table.shape == (m.width * m.height, 6) and table.dtype == np.int64
    assert np.array_equal(table, neighbor_table(m.blocked))
    for cell in on_map(m):
        i = m.index(cell)
        assert i == cell[1] * m.width + cell[0] and m.cell(i) == cell
        expected = [neighbor(cell, d) for d in range(6)]
        assert m.free_neighbors(cell) == [n for n in expected if m.is_free(n)]
        assert table[i].tolist() == [m.index(n) if m.is_free(n) else -1 for n in expected]
        assert lists[i] == ([] if m.blocked[cell[1], cell[0]] else [m.index(n) for n in expected if m.is_free(n)])
        xs, ys = m.center_arrays
        assert (xs[i], ys[i]) == pytest.approx(center(cell))
        assert m.axial_q[i] == offset_to_axial(cell)[0]
    assert m.center_arrays[0].dtype == m.center_arrays[1].dtype == np.float64 and m.axial_q.dtype == np.int64


def test_a_cell_off_the_map_or_blocked_is_refused_naming_its_role() -> None:
    m = HexMap([[0, 1, 0], [0, 0, 0]])
    m.check_cell((2, 1), "goal")
    for cell, said in (((3, 0), r"^start \(3, 0\) is off the map \(3x2\)$"), ((0, -1), r"^start \(0, -1\) is off"),
                       ((1, 0), r"^start \(1, 0\) is blocked$")):  # fmt: skip
        with pytest.raises(InputError, match=said):
            m.check_cell(cell, "start")
    with pytest.raises(InputError, match=r"^cell \(1, 0\) is blocked$"):
        m.check_cell((1, 0))


def test_the_digest_is_the_grid_s_sha256_whatever_the_name() -> None:
    grid = np.array([[0, 1, 0, 0], [1, 0, 0, 1], [0, 0, 1, 0]], dtype=bool)
    expected = hashlib.sha256(b"3x4" + np.packbits(grid).tobytes()).hexdigest()
    assert HexMap(grid, "a").digest == HexMap(grid, "b").digest == expected
    assert HexMap(grid.T).digest != expected and HexMap(grid.reshape(4, 3)).digest != expected  # shape counts
    assert hash(HexMap(grid, "a")) == hash(HexMap(grid, "b")) == hash(expected)


def test_with_blocked_copies_and_equality_is_the_grid_s() -> None:
    m = HexMap(np.zeros((3, 4), dtype=bool), "m")
    walled = m.with_blocked([(1, 0), (3, 2)])
    assert walled.blocked.tolist() == [[0, 1, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1]] and walled.name == "m"
    assert not m.blocked.any()  # the original is untouched
    opened = walled.with_blocked([(1, 0)], value=False)
    assert opened.blocked.tolist() == [[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1]]
    assert m == HexMap(np.zeros((3, 4), dtype=bool), "another name") and m != walled and m != "m"


def test_a_map_pickles_to_its_grid_and_name() -> None:
    m = HexMap([[0, 1], [1, 0]], "p")
    _ = m.neighbor_table  # a derived cache, rebuilt after unpickling
    back = pickle.loads(pickle.dumps(m))
    assert back == m and back.name == "p" and "neighbor_table" not in back.__dict__
    assert np.array_equal(back.neighbor_table, m.neighbor_table)


def test_a_cell_list_reads_its_range_of_flat_indices_as_cells() -> None:
    indices = np.array([0, 5, 7, 11, 2], dtype=np.int64)
    whole = HexMap(np.zeros((3, 4), dtype=bool)).cells(indices)
    assert list(whole) == [(0, 0), (1, 1), (3, 1), (3, 2), (2, 0)] and len(whole) == 5 and whole[2] == (3, 1)
    part = CellList(indices, 4, 1, 4)
    assert len(part) == 3 and list(part) == [(1, 1), (3, 1), (3, 2)] and part[-1] == (3, 2)
    assert part == [(1, 1), (3, 1), (3, 2)] and part != [(1, 1)] and part != "abc"
    back = pickle.loads(pickle.dumps(part))
    assert list(back) == list(part) and len(back._indices) == 3  # only its own cells travel
