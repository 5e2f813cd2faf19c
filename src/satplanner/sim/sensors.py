"""Sensors: the LiDAR model and the agent's belief map (paper, Section IV-B, "Sensors").

The LiDAR sees every cell within hex distance ``range`` of the robot whose line of sight
is clear: a cell is visible when all cells strictly between the robot and it, on a hex
line, are on the map and free. A blocked cell is seen but hides what lies behind it.
Because a hex line is ambiguous where it runs exactly along cell edges, a cell counts as
visible when *either* of the two oppositely nudged lines (``hexgrid.LINE_NUDGE`` and its
negation, Red Blob Games' epsilon trick) is clear; this makes visibility symmetric
between two free cells.

Ray casting uses tables: the lines from the origin to every cell of the disc are
precomputed once per range as index tables into the disc, so a scan is one gather of the
disc's occupancy and one ``any`` over the table, done by one compiled kernel (a scan is a few
hundred array elements: numpy's per-call overhead would cost more than the work;
``benchmarks/bench_lidar.py`` times it).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import numpy.typing as npt

from satplanner.world.graphsearch import compiled_kernel
from satplanner.world.hexgrid import LINE_NUDGE, Offset, axial_distance, axial_line, iter_disc_axial
from satplanner.world.hexmap import HexMap

UNKNOWN, FREE, BLOCKED = 0, 1, 2
"""Belief-map cell states (also the codes of the environment's scan observation)."""


@dataclass(frozen=True)
class RayTable:
    """Precomputed lines of sight for one range, in axial deltas from the robot."""

    deltas: npt.NDArray[np.int64]
    """``(n, 2)`` axial ``(dq, dr)`` of every disc cell, ordered by distance then angle; row 0 is the origin."""
    between: tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]
    """Per nudge, ``(n, range)`` disc indices of the cells strictly between origin and target (padding: ``n``)."""


@lru_cache(maxsize=16)
def ray_table(rng: int) -> RayTable:
    """The :class:`RayTable` for LiDAR range ``rng`` (cached: computed once per range)."""
    cells = sorted(iter_disc_axial(rng), key=lambda a: (axial_distance((0, 0), a), np.arctan2(a[1], a[0] + a[1] / 2)))
    index = {a: i for i, a in enumerate(cells)}
    n = len(cells)
    tables = []
    for nudge in (LINE_NUDGE, (-LINE_NUDGE[0], -LINE_NUDGE[1])):
        table = np.full((n, max(rng, 1)), n, dtype=np.int64)
        for i, a in enumerate(cells):
            for j, b in enumerate(axial_line((0, 0), a, nudge)[1:-1]):
                table[i, j] = index[b]
        tables.append(table)
    return RayTable(np.array(cells, dtype=np.int64).reshape(-1, 2), (tables[0], tables[1]))


class Scan:
    """One LiDAR scan: which cells (odd-r offset) were seen free and seen blocked.

    Built either from the two cell lists, or from the per-slot output of :meth:`Lidar.cast`
    (``codes`` and ``slots``, see :func:`scan_from_codes`); then the lists are made on first
    use, because the agent's belief learns a scan from the slots and most scans are never
    listed. Equal scans have the same origin and the same lists.
    """

    __slots__ = ("_blocked", "_free", "codes", "origin", "slots")

    def __init__(
        self,
        origin: Offset,
        free: tuple[Offset, ...] | None = None,
        blocked: tuple[Offset, ...] | None = None,
        codes: npt.NDArray[np.int8] | None = None,
        slots: tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]] | None = None,
    ) -> None:
        if (free is None or blocked is None) and (codes is None or slots is None):
            raise ValueError("a scan needs its free and blocked cells, or its codes and slots")
        self.origin = origin
        self._free, self._blocked = free, blocked
        self.codes = codes
        """The per-slot codes it was built from (:meth:`Lidar.cast`), when it was: saves rebuilding them."""
        self.slots = slots
        """The cells ``(xs, ys)`` of those slots, when it was built from codes."""

    @property
    def free(self) -> tuple[Offset, ...]:
        """Cells seen free, in slot order."""
        if self._free is None:
            self._free = self._listed(FREE)
        return self._free

    @property
    def blocked(self) -> tuple[Offset, ...]:
        """Cells seen blocked, in slot order."""
        if self._blocked is None:
            self._blocked = self._listed(BLOCKED)
        return self._blocked

    def _listed(self, code: int) -> tuple[Offset, ...]:
        assert self.codes is not None and self.slots is not None  # the constructor checked it
        xs, ys = self.slots
        where = np.flatnonzero(self.codes == code)
        return tuple(zip(xs[where].tolist(), ys[where].tolist(), strict=True))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Scan):
            return NotImplemented
        return (self.origin, self.free, self.blocked) == (other.origin, other.free, other.blocked)

    def __hash__(self) -> int:
        return hash((self.origin, self.free, self.blocked))

    def __repr__(self) -> str:
        return f"Scan(origin={self.origin!r}, free={self.free!r}, blocked={self.blocked!r})"


DEFAULT_LIDAR_RANGE = 6
"""LiDAR range in cells shared by every unknown-map planner (SATPlanner, D* Lite, DWA, APF, RL)."""


class Lidar:
    """A hex-grid LiDAR with range ``range`` (in cells) and occlusion."""

    def __init__(self, range: int = 6) -> None:
        if range < 1:
            raise ValueError("LiDAR range must be at least 1")
        self.range = range
        self.table = ray_table(range)

    def cast(
        self, hexmap: HexMap, origin: Offset
    ) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64], npt.NDArray[np.int8]]:
        """Vectorised core, per disc slot: offset ``xs``, ``ys`` and the code UNKNOWN/FREE/BLOCKED.

        Slots are in :attr:`RayTable.deltas` order around ``origin`` (odd-r offset); off-map
        slots read UNKNOWN (the map edge is known to the agent anyway).

        In a process that has numba loaded (every searching planner, the SATPlanner agent) one
        compiled kernel does it; elsewhere (a robot's server, a run of a local planner alone) numpy
        does, so that sensing never pays numba's import and first call (a second or more). Both give
        the same codes (a test compares them).
        """
        t = self.table
        if "numba" in sys.modules:
            xs, ys, codes = compiled_kernel(_cast_kernel)(origin[0], origin[1], t.deltas, *t.between, hexmap.blocked)
            return xs, ys, codes
        return self.cast_numpy(hexmap, origin)

    def cast_numpy(
        self, hexmap: HexMap, origin: Offset
    ) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64], npt.NDArray[np.int8]]:
        """:meth:`cast` with numpy's whole-array operations (a dozen of them: fine once, slow every move)."""
        xs, r = self.slots(origin)
        inside = (xs >= 0) & (xs < hexmap.width) & (r >= 0) & (r < hexmap.height)
        # Opaque = blocked or off the map; the extra last slot is the table's "no cell" padding.
        opaque = np.ones(len(xs) + 1, dtype=bool)
        opaque[:-1][inside] = hexmap.blocked[r[inside], xs[inside]]
        opaque[-1] = False
        clear_a = ~opaque[self.table.between[0]].any(axis=1)
        clear_b = ~opaque[self.table.between[1]].any(axis=1)
        seen = inside & (clear_a | clear_b)
        codes = np.where(seen, np.where(opaque[:-1], BLOCKED, FREE), UNKNOWN).astype(np.int8)
        return xs, r, codes

    def slots(self, origin: Offset) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
        """Odd-r offset ``xs``, ``ys`` of every disc slot around ``origin`` (:attr:`RayTable.deltas` order)."""
        x0, y0 = origin
        q0 = x0 - (y0 - (y0 & 1)) // 2
        q = q0 + self.table.deltas[:, 0]
        r = y0 + self.table.deltas[:, 1]
        return q + (r - (r & 1)) // 2, r

    def codes(self, scan: Scan) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64], npt.NDArray[np.int8]]:
        """The per-slot output of :meth:`cast` rebuilt from a :class:`Scan` (its exact inverse).

        Agents that need the disc as an array (the RL policy's input, the local planners' map
        edge) get it this way from a scan that came through an executor.
        """
        xs, ys = self.slots(scan.origin)
        if scan.codes is not None and len(scan.codes) == len(xs):
            return xs, ys, scan.codes
        index = {(x, y): i for i, (x, y) in enumerate(zip(xs.tolist(), ys.tolist(), strict=True))}
        codes = np.zeros(len(xs), dtype=np.int8)
        codes[[index[c] for c in scan.free]] = FREE
        codes[[index[c] for c in scan.blocked]] = BLOCKED
        return xs, ys, codes

    def scan(self, hexmap: HexMap, origin: Offset) -> Scan:
        """Scan the true map from ``origin``: the cells seen free and seen blocked."""
        return scan_from_codes(origin, *self.cast(hexmap, origin))


def scan_from_codes(
    origin: Offset, xs: npt.NDArray[np.int64], ys: npt.NDArray[np.int64], codes: npt.NDArray[np.int8]
) -> Scan:
    """Build a :class:`Scan` (absolute odd-r offset cells) from the per-slot output of :meth:`Lidar.cast`."""
    return Scan(origin, codes=codes, slots=(xs, ys))


def _cast_kernel(x0, y0, deltas, between_a, between_b, blocked):  # type: ignore[no-untyped-def]
    """:meth:`Lidar.cast` over the slots of the disc around odd-r offset ``(x0, y0)``: ``(xs, ys, codes)``.

    A slot is seen when it is on the map and either nudged line to it is clear (no opaque cell
    strictly between: blocked or off the map; index ``n`` of the tables is padding, never opaque).
    """
    n = deltas.shape[0]
    h, w = blocked.shape
    q0 = x0 - (y0 - (y0 & 1)) // 2
    xs = np.empty(n, np.int64)
    ys = np.empty(n, np.int64)
    opaque = np.empty(n + 1, np.bool_)
    for i in range(n):
        r = y0 + deltas[i, 1]
        x = q0 + deltas[i, 0] + (r - (r & 1)) // 2
        xs[i], ys[i] = x, r
        opaque[i] = not (0 <= x < w and 0 <= r < h) or blocked[r, x]
    opaque[n] = False
    codes = np.zeros(n, np.int8)
    for i in range(n):
        if not (0 <= xs[i] < w and 0 <= ys[i] < h):
            continue  # off the map: UNKNOWN
        for between in (between_a, between_b):
            clear = True
            for j in range(between.shape[1]):
                if opaque[between[i, j]]:
                    clear = False
                    break
            if clear:
                codes[i] = BLOCKED if opaque[i] else FREE
                break
    return xs, ys, codes


class BeliefMap:
    """What the agent knows: every cell free, blocked or unknown (``state[y, x]``).

    The map's size is known in advance (its bounds), its contents are not. A cell the robot
    bumped into (:meth:`mark_blocked`) stays blocked whatever later scans say: the sensor missed it.
    """

    def __init__(self, width: int, height: int) -> None:
        self.state: npt.NDArray[np.int8] = np.zeros((height, width), dtype=np.int8)
        self.width, self.height = int(width), int(height)
        """The map's size (the shape of :attr:`state`, kept as numbers: agents read it for every cell they look at)."""
        self.bumped: set[Offset] = set()
        """Cells found blocked by moving into them, not by the LiDAR."""

    def update(self, scan: Scan) -> int:
        """Record a scan; returns how many cells were newly learnt.

        Touches only the scanned cells (no whole-map count), so a move costs the same on any map size.
        Cells the robot bumped into stay blocked. Compiled where numba is loaded, as :meth:`Lidar.cast`.
        """
        xs, ys, codes = _scan_arrays(scan)
        learn: Callable[..., int] = compiled_kernel(_learn_kernel) if "numba" in sys.modules else _learn_kernel
        learnt = int(learn(self.state, xs, ys, codes))
        for x, y in self.bumped:
            self.state[y, x] = BLOCKED
        return learnt

    def mark_blocked(self, cell: Offset) -> None:
        """The robot found ``cell`` blocked by trying to enter it: blocked from now on."""
        self.bumped.add(cell)
        self.state[cell[1], cell[0]] = BLOCKED

    def get(self, cell: Offset) -> int:
        """State of odd-r offset ``cell``; off-map cells read as BLOCKED."""
        x, y = cell
        if 0 <= x < self.width and 0 <= y < self.height:
            return int(self.state.item(y, x))
        return BLOCKED

    def known_blocked(self) -> npt.NDArray[np.bool_]:
        """Grid of cells known to be blocked."""
        blocked: npt.NDArray[np.bool_] = self.state == BLOCKED
        return blocked

    def optimistic_map(self) -> HexMap:
        """The free-space assumption: unknown cells treated as free (for D* Lite-style planning)."""
        return HexMap(self.state == BLOCKED)


def _scan_arrays(scan: Scan) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64], npt.NDArray[np.int8]]:
    """``(xs, ys, codes)`` of a scan's seen cells (its slots when it has them, else its free and blocked cells)."""
    if scan.codes is not None and scan.slots is not None:
        return scan.slots[0], scan.slots[1], scan.codes
    cells = scan.free + scan.blocked
    xy = np.array(cells, dtype=np.int64).reshape(-1, 2)
    codes = np.array([FREE] * len(scan.free) + [BLOCKED] * len(scan.blocked), dtype=np.int8)
    return xy[:, 0].copy(), xy[:, 1].copy(), codes


def _learn_kernel(state, xs, ys, codes):  # type: ignore[no-untyped-def]
    """Write every seen slot's code into ``state``; returns how many of those cells were UNKNOWN."""
    learnt = 0
    for i in range(codes.shape[0]):
        if codes[i] != UNKNOWN:
            if state[ys[i], xs[i]] == UNKNOWN:
                learnt += 1
            state[ys[i], xs[i]] = codes[i]
    return learnt
