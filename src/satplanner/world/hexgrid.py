"""Pointy-top hexagon geometry, following Red Blob Games' hexagon guide.

Coordinate systems (each function says which one it takes):

* **Offset, odd-r** ``(x, y)`` = (column, row); odd rows are shoved right by half
  a cell. Used for storage, files, the CLI and every public planner API.
* **Axial** ``(q, r)`` and **cube** ``(q, r, s)`` with ``q + r + s == 0``. Used for
  all arithmetic (distance, lines, rings).

Rows grow downwards (as in a map file), so "N" means a smaller row index.
The Euclidean centre of a cell puts neighbouring centres at unit distance.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import numpy.typing as npt

Offset = tuple[int, int]
"""An odd-r offset coordinate ``(x, y)`` = (column, row)."""
Axial = tuple[int, int]
"""An axial coordinate ``(q, r)``; ``s = -q - r`` is implicit."""
Cube = tuple[int, int, int]
"""A cube coordinate ``(q, r, s)`` with ``q + r + s == 0``."""

DIRECTION_NAMES: tuple[str, ...] = ("E", "NE", "NW", "W", "SW", "SE")
"""Stable direction names; index ``i`` is the action ``i`` everywhere in satplanner."""

AXIAL_DIRECTIONS: tuple[Axial, ...] = ((1, 0), (1, -1), (0, -1), (-1, 0), (-1, 1), (0, 1))
"""Axial steps in the order of :data:`DIRECTION_NAMES` (counter-clockwise on screen)."""

# Offset steps (dx, dy) per row parity, in the order of DIRECTION_NAMES.
_OFFSET_STEPS_EVEN: tuple[Offset, ...] = ((1, 0), (0, -1), (-1, -1), (-1, 0), (-1, 1), (0, 1))
_OFFSET_STEPS_ODD: tuple[Offset, ...] = ((1, 0), (1, -1), (0, -1), (-1, 0), (0, 1), (1, 1))
OFFSET_STEPS: tuple[tuple[Offset, ...], tuple[Offset, ...]] = (_OFFSET_STEPS_EVEN, _OFFSET_STEPS_ODD)
"""``OFFSET_STEPS[y & 1][d]`` is the odd-r offset step of direction ``d`` from row ``y``."""

SQRT3 = math.sqrt(3.0)


# --- conversions ---------------------------------------------------------------------------


def offset_to_axial(cell: Offset) -> Axial:
    """Odd-r offset ``(x, y)`` to axial ``(q, r)``."""
    x, y = cell
    return x - (y - (y & 1)) // 2, y


def axial_to_offset(a: Axial) -> Offset:
    """Axial ``(q, r)`` to odd-r offset ``(x, y)``."""
    q, r = a
    return q + (r - (r & 1)) // 2, r


def axial_to_cube(a: Axial) -> Cube:
    """Axial ``(q, r)`` to cube ``(q, r, s)``."""
    q, r = a
    return q, r, -q - r


def cube_to_axial(c: Cube) -> Axial:
    """Cube ``(q, r, s)`` to axial ``(q, r)``; checks the cube invariant."""
    q, r, s = c
    if q + r + s != 0:
        raise ValueError(f"not a cube coordinate: {c} (q + r + s must be 0)")
    return q, r


def cube_round(q: float, r: float, s: float) -> Cube:
    """Round fractional cube coordinates to the nearest hex (Red Blob Games)."""
    rq, rr, rs = round(q), round(r), round(s)
    dq, dr, ds = abs(rq - q), abs(rr - r), abs(rs - s)
    if dq > dr and dq > ds:
        rq = -rr - rs
    elif dr > ds:
        rr = -rq - rs
    else:
        rs = -rq - rr
    return int(rq), int(rr), int(rs)


# --- neighbours and distance -----------------------------------------------------------------


def neighbor(cell: Offset, direction: int) -> Offset:
    """Odd-r offset neighbour of ``cell`` in direction index ``direction`` (0..5)."""
    x, y = cell
    dx, dy = OFFSET_STEPS[y & 1][direction]
    return x + dx, y + dy


def neighbors(cell: Offset) -> list[Offset]:
    """The six odd-r offset neighbours of ``cell``, in :data:`DIRECTION_NAMES` order."""
    x, y = cell
    return [(x + dx, y + dy) for dx, dy in OFFSET_STEPS[y & 1]]


def neighbors_toward(cell: Offset, goal: Offset) -> list[Offset]:
    """The odd-r offset neighbours of ``cell`` strictly closer to ``goal`` in hex distance, in direction order.

    Equal to filtering :func:`neighbors` by :func:`distance` (agents ask every turn, so it is a table lookup):
    a step brings the robot closer exactly when it raises a cube coordinate of the goal's offset that is
    positive and lowers one that is negative, which only the signs of that offset decide.
    """
    x, y = cell
    dq = goal[0] - (goal[1] - (goal[1] & 1)) // 2 - x + (y - (y & 1)) // 2
    dr = goal[1] - y
    ds = -dq - dr
    key = 9 * ((dq > 0) - (dq < 0) + 1) + 3 * ((dr > 0) - (dr < 0) + 1) + (ds > 0) - (ds < 0) + 1
    return [(x + dx, y + dy) for dx, dy in _TOWARD[y & 1][key]]


def _toward_table(parity: int) -> tuple[tuple[Offset, ...], ...]:
    """For each sign pattern ``9 (sq + 1) + 3 (sr + 1) + ss + 1`` of a goal's cube offset, the offset steps from a
    row of ``parity`` that reduce the hex distance to it (:func:`neighbors_toward`), in direction order."""
    signs = [(sq, sr, ss) for sq in (-1, 0, 1) for sr in (-1, 0, 1) for ss in (-1, 0, 1)]
    return tuple(
        tuple(
            OFFSET_STEPS[parity][d]
            for d, (q, r) in enumerate(AXIAL_DIRECTIONS)
            if all(step == 0 or step == sign for step, sign in zip((q, r, -q - r), sign_of, strict=True))
        )
        for sign_of in signs
    )


_TOWARD = (_toward_table(0), _toward_table(1))


def direction_between(a: Offset, b: Offset) -> int | None:
    """Direction index of the move from offset ``a`` to offset ``b``, or None if not adjacent."""
    x, y = a
    step = (b[0] - x, b[1] - y)
    steps = OFFSET_STEPS[y & 1]
    return steps.index(step) if step in steps else None


def axial_distance(a: Axial, b: Axial) -> int:
    """Hex (move-count) distance between two axial coordinates."""
    dq, dr = a[0] - b[0], a[1] - b[1]
    return (abs(dq) + abs(dr) + abs(dq + dr)) // 2


def distance(a: Offset, b: Offset) -> int:
    """Hex (move-count) distance between two odd-r offset cells (the conversions inlined: agents call it often)."""
    (ax, ay), (bx, by) = a, b
    dq, dr = ax - (ay - (ay & 1)) // 2 - bx + (by - (by & 1)) // 2, ay - by
    return (abs(dq) + abs(dr) + abs(dq + dr)) // 2


# --- lines, rings, discs -------------------------------------------------------------------


LINE_NUDGE: tuple[float, float] = (1e-6, 2e-6)
"""Axial nudge of line endpoints (s gets -3e-6): three different values, so rounding never ties."""


def axial_line(a: Axial, b: Axial, nudge: tuple[float, float] = LINE_NUDGE) -> list[Axial]:
    """Cells of the hex line from axial ``a`` to ``b`` inclusive (lerp and round).

    A tiny nudge (Red Blob Games' epsilon trick) moves points that fall exactly on a cell
    edge off it. The nudge is different on q, r and s (:data:`LINE_NUDGE`), so no two cube
    components tie and the line depends only on the displacement ``b - a``: shifting both
    ends shifts the line.
    """
    n = axial_distance(a, b)
    if n == 0:
        return [a]
    eq, er = nudge
    aq, ar = a[0] + eq, a[1] + er
    bq, br = b[0] + eq, b[1] + er
    out: list[Axial] = []
    for i in range(n + 1):
        t = i / n
        q = aq + (bq - aq) * t
        r = ar + (br - ar) * t
        c = cube_round(q, r, -q - r)
        out.append((c[0], c[1]))
    return out


def line_meets(a: Offset, b: Offset, cells: set[Offset]) -> bool:
    """True when the hex line from odd-r offset ``a`` to ``b`` passes through one of ``cells`` (``a`` excluded).

    Equal to ``not cells.isdisjoint(line(a, b)[1:])`` without drawing the line: the ``i``-th cell
    of a hex line lies at distance ``i`` from ``a``, so each candidate is checked against the one
    sample that could be it (computed exactly as :func:`axial_line` computes it). Costs the
    number of ``cells``, not the length of the line.
    """
    qa, ra = offset_to_axial(a)
    qb, rb = offset_to_axial(b)
    n = axial_distance((qa, ra), (qb, rb))
    eq, er = LINE_NUDGE
    aq, ar = qa + eq, ra + er
    bq, br = qb + eq, rb + er
    for cell in cells:
        c = offset_to_axial(cell)
        i = axial_distance((qa, ra), c)
        if 0 < i <= n:
            t = i / n
            q = aq + (bq - aq) * t
            r = ar + (br - ar) * t
            rq, rr, _ = cube_round(q, r, -q - r)
            if (rq, rr) == c:
                return True
    return False


def line(a: Offset, b: Offset) -> list[Offset]:
    """Cells of the hex line between odd-r offset ``a`` and ``b`` inclusive."""
    return [axial_to_offset(c) for c in axial_line(offset_to_axial(a), offset_to_axial(b))]


def axial_ring(center: Axial, radius: int) -> list[Axial]:
    """Axial cells at exactly hex distance ``radius`` from ``center`` (6·radius cells)."""
    if radius < 0:
        raise ValueError("radius must be >= 0")
    if radius == 0:
        return [center]
    q = center[0] + AXIAL_DIRECTIONS[4][0] * radius
    r = center[1] + AXIAL_DIRECTIONS[4][1] * radius
    out: list[Axial] = []
    for side in range(6):
        dq, dr = AXIAL_DIRECTIONS[side]
        for _ in range(radius):
            out.append((q, r))
            q, r = q + dq, r + dr
    return out


def ring(center: Offset, radius: int) -> list[Offset]:
    """Odd-r offset cells at exactly hex distance ``radius`` from ``center``."""
    return [axial_to_offset(a) for a in axial_ring(offset_to_axial(center), radius)]


def disc(center: Offset, radius: int) -> list[Offset]:
    """Odd-r offset cells within hex distance ``radius`` of ``center`` (3k(k+1)+1 cells).

    Ordered by ring, centre first: this is the order in which observation windows are shown.
    """
    return [cell for k in range(radius + 1) for cell in ring(center, k)]


def iter_disc_axial(radius: int) -> Iterator[Axial]:
    """Axial offsets ``(dq, dr)`` of every cell within ``radius`` of the origin."""
    for dq in range(-radius, radius + 1):
        for dr in range(max(-radius, -dq - radius), min(radius, -dq + radius) + 1):
            yield dq, dr


# --- Euclidean embedding -------------------------------------------------------------------


def center(cell: Offset) -> tuple[float, float]:
    """Euclidean centre of odd-r offset ``cell``; neighbouring centres are 1 apart.

    ``x`` grows to the east, ``y`` grows with the row index (downwards on a map).
    """
    x, y = cell
    return x + 0.5 * (y & 1), y * (SQRT3 / 2.0)


def point_to_cell(px: float, py: float) -> Offset:
    """Odd-r offset cell containing the Euclidean point ``(px, py)`` (inverse of :func:`center`)."""
    r = py / (SQRT3 / 2.0)
    q = px - r / 2.0
    c = cube_round(q, r, -q - r)
    return axial_to_offset((c[0], c[1]))


def points_to_cells(points: npt.ArrayLike) -> npt.NDArray[np.int64]:
    """Vectorised :func:`point_to_cell`: ``(n, 2)`` Euclidean points to ``(n, 2)`` odd-r offset ``(x, y)``."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    r = p[:, 1] / (SQRT3 / 2.0)
    q = p[:, 0] - r / 2.0
    s = -q - r
    rq, rr, rs = np.rint(q), np.rint(r), np.rint(s)
    dq, dr, ds = np.abs(rq - q), np.abs(rr - r), np.abs(rs - s)
    fix_q = (dq > dr) & (dq > ds)
    fix_r = ~fix_q & (dr > ds)
    rq = np.where(fix_q, -rr - rs, rq)
    rr = np.where(fix_r, -rq - rs, rr)
    qi, ri = rq.astype(np.int64), rr.astype(np.int64)
    return np.stack([qi + (ri - (ri & 1)) // 2, ri], axis=1)


def euclidean(a: Offset, b: Offset) -> float:
    """Euclidean distance between the centres of two odd-r offset cells."""
    ax, ay = center(a)
    bx, by = center(b)
    return math.hypot(ax - bx, ay - by)


def parse_cell(text: str) -> Offset:
    """Parse ``"x,y"`` (odd-r offset) into a cell; raises ValueError with the cause."""
    parts = text.strip().split(",")
    if len(parts) != 2:
        raise ValueError(f"expected 'X,Y', got {text!r}")
    try:
        return int(parts[0]), int(parts[1])
    except ValueError:
        raise ValueError(f"expected two integers 'X,Y', got {text!r}") from None


def parse_path(text: str) -> list[Offset]:
    """Parse ``"x,y;x,y;..."`` (odd-r offset cells separated by ';') into a list of cells."""
    cells = [parse_cell(p) for p in text.split(";") if p.strip()]
    if not cells:
        raise ValueError("empty path")
    return cells
