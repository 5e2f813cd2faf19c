"""The hexagonal world: an immutable occupancy grid over odd-r offset cells.

The grid is a read-only numpy array ``blocked[y, x]`` (row, column). Cells are
addressed as odd-r offset ``(x, y)``; a flat index ``i = y * width + x`` is used
by the search hot loops, and :attr:`HexMap.neighbor_table` gives, for every flat
index, the flat indices of its six neighbours (or -1 when off the map or blocked).
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterator, Sequence
from functools import cached_property

import numpy as np
import numpy.typing as npt

from satplanner.errors import InputError
from satplanner.world.hexgrid import OFFSET_STEPS, SQRT3, Offset


class HexMap:
    """An immutable hexagonal occupancy grid (pointy-top, odd-r offset)."""

    __slots__ = ("__dict__", "blocked", "height", "name", "width")

    def __init__(self, blocked: npt.ArrayLike, name: str = "") -> None:
        grid = np.array(blocked, dtype=bool)
        if grid.ndim != 2 or grid.shape[0] < 1 or grid.shape[1] < 1:
            raise InputError(f"a map needs a non-empty 2-D grid, got shape {grid.shape}")
        grid.setflags(write=False)
        self.blocked: npt.NDArray[np.bool_] = grid
        self.height, self.width = int(grid.shape[0]), int(grid.shape[1])
        """Rows and columns (kept as numbers: simulators ask for every move)."""
        self.name = name

    def __reduce__(self) -> tuple[type[HexMap], tuple[npt.NDArray[np.bool_], str]]:
        """Pickle the grid and the name only: the caches in ``__dict__`` (neighbour tables, per-thread
        search buffers) are derived, rebuilt on use, and some of them cannot be pickled."""
        return HexMap, (self.blocked, self.name)

    # --- shape and cell queries ------------------------------------------------------------

    def in_bounds(self, cell: Offset) -> bool:
        """True when odd-r offset ``cell`` lies on the map."""
        x, y = cell
        return 0 <= x < self.width and 0 <= y < self.height

    def is_free(self, cell: Offset) -> bool:
        """True when ``cell`` is on the map and not blocked."""
        return self.in_bounds(cell) and not self.blocked[cell[1], cell[0]]

    def check_cell(self, cell: Offset, role: str = "cell") -> None:
        """Raise :class:`InputError` unless ``cell`` is on the map and free."""
        if not self.in_bounds(cell):
            raise InputError(f"{role} {cell} is off the map ({self.width}x{self.height})")
        if self.blocked[cell[1], cell[0]]:
            raise InputError(f"{role} {cell} is blocked")

    def free_neighbors(self, cell: Offset) -> list[Offset]:
        """Free odd-r offset neighbours of ``cell`` in direction order."""
        x, y = cell
        out = []
        for dx, dy in OFFSET_STEPS[y & 1]:
            n = (x + dx, y + dy)
            if self.is_free(n):
                out.append(n)
        return out

    # --- flat indexing for hot loops ----------------------------------------------------------

    def index(self, cell: Offset) -> int:
        """Flat index of odd-r offset ``cell``."""
        return cell[1] * self.width + cell[0]

    def cell(self, index: int) -> Offset:
        """Odd-r offset cell of a flat index."""
        y, x = divmod(index, self.width)
        return x, y

    @cached_property
    def neighbor_table(self) -> npt.NDArray[np.int64]:
        """``(H*W, 6)`` flat indices of each cell's neighbours; -1 if off-map or blocked."""
        return neighbor_table(self.blocked)

    @cached_property
    def neighbor_lists(self) -> list[list[int]]:
        """Per flat index, the list of free neighbour flat indices (empty for blocked cells).

        Plain Python lists: indexing them in a search loop is several times faster than numpy.
        """
        table = self.neighbor_table
        free = ~self.blocked.ravel()
        return [[int(j) for j in row if j >= 0] if free[i] else [] for i, row in enumerate(table)]

    @cached_property
    def center_arrays(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Per flat index, the Euclidean centre ``(x, y)`` of the cell (see ``hexgrid.center``)."""
        ys, xs = np.mgrid[0 : self.height, 0 : self.width]
        return (xs + 0.5 * (ys & 1)).ravel().astype(np.float64), (ys * (SQRT3 / 2.0)).ravel()

    @cached_property
    def axial_q(self) -> npt.NDArray[np.int64]:
        """Per flat index, the axial ``q`` of the cell (``r`` is the row)."""
        ys, xs = np.mgrid[0 : self.height, 0 : self.width]
        q: npt.NDArray[np.int64] = (xs - (ys - (ys & 1)) // 2).ravel().astype(np.int64)
        return q

    def cells(self, indices: list[int] | npt.NDArray[np.int64]) -> CellList:
        """Odd-r offset cells of many flat indices, converted only when first read."""
        return CellList(np.asarray(indices, dtype=np.int64), self.width)

    @cached_property
    def digest(self) -> str:
        """SHA-256 of the grid (shape and cells): identifies a map independent of its file name."""
        h = hashlib.sha256(f"{self.height}x{self.width}".encode())
        h.update(np.packbits(self.blocked).tobytes())
        return h.hexdigest()

    def with_blocked(self, cells: list[Offset], value: bool = True) -> HexMap:
        """A copy with ``cells`` set to blocked (or free with ``value=False``)."""
        grid = self.blocked.copy()
        for x, y in cells:
            grid[y, x] = value
        return HexMap(grid, self.name)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, HexMap) and np.array_equal(self.blocked, other.blocked)

    def __hash__(self) -> int:
        return hash(self.digest)

    def __repr__(self) -> str:
        return f"HexMap({self.name!r}, {self.width}x{self.height}, {int(self.blocked.sum())} blocked)"


class CellList(Sequence[Offset]):
    """A read-only list of odd-r offset cells backed by flat indices, converted on first read.

    Planners report the cells they explored (thousands per trial); most callers only count
    them, so the conversion to tuples is deferred until someone iterates (e.g. a renderer).
    The cells are ``indices[start:stop]``, kept as a range rather than a numpy view: a graph search's
    path and closed cells lie in one array, and a view costs 0.2 µs to make, twice per query (a 15-move
    query's ``plan()`` is 5 µs).
    """

    __slots__ = ("_cells", "_indices", "_start", "_stop", "_width")

    def __init__(self, indices: npt.NDArray[np.int64], width: int, start: int = 0, stop: int | None = None) -> None:
        self._indices = indices
        self._width = width
        self._start = start
        self._stop = len(indices) if stop is None else stop
        self._cells: list[Offset] | None = None

    def __reduce__(self) -> tuple[type[CellList], tuple[npt.NDArray[np.int64], int]]:
        """Pickle the cells alone, not the array they are read from (a search's arena: 256 KB)."""
        return CellList, (self._indices[self._start : self._stop].copy(), self._width)

    def _materialise(self) -> list[Offset]:
        if self._cells is None:
            ys, xs = np.divmod(self._indices[self._start : self._stop], self._width)
            self._cells = list(zip(xs.tolist(), ys.tolist(), strict=True))
        return self._cells

    def __len__(self) -> int:
        return self._stop - self._start

    def __getitem__(self, i):  # type: ignore[no-untyped-def]
        return self._materialise()[i]

    def __iter__(self) -> Iterator[Offset]:
        return iter(self._materialise())

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Sequence) and list(self) == list(other)


def neighbor_table(blocked: npt.NDArray[np.bool_]) -> npt.NDArray[np.int64]:
    """Vectorised odd-r neighbour table for a ``blocked[y, x]`` grid (see :class:`HexMap`)."""
    h, w = blocked.shape
    ys, xs = np.mgrid[0:h, 0:w]
    odd = (ys & 1).astype(bool)
    table = np.empty((h * w, 6), dtype=np.int64)  # every column is written below
    for d in range(6):
        (ex, dy), (ox, _) = OFFSET_STEPS[0][d], OFFSET_STEPS[1][d]  # odd-r: only the column step depends on parity
        nx = xs + np.where(odd, ox, ex)
        ny = ys + dy
        ok = (nx >= 0) & (nx < w) & (ny >= 0) & (ny < h)
        nxc, nyc = np.clip(nx, 0, w - 1), np.clip(ny, 0, h - 1)
        ok &= ~blocked[nyc, nxc]
        table[:, d] = np.where(ok, nyc * w + nxc, -1).ravel()
    return table
