"""Best-first graph search on the hex grid: the engine under A*, Dijkstra and BFS.

Written by hand rather than taken from networkx because the hot loop must run on flat
integer indices over a precomputed neighbour table (see :class:`~satplanner.world.hexmap.HexMap`),
compiled with numba: the same loop in tight pure Python (neighbour lists, heapq) ran only
1.2-2x faster than networkx on 256x256 maps; compiled it is an order of magnitude faster
(``satplanner experiment scale`` measures it against networkx's ``astar_path``).

Tie-breaking (deterministic, documented): A*'s heap key is ``g + (1 + 1e-9) h``, so f-ties
go to the lower h (the deeper node), then to the lowest flat index. With integer move costs
the tiny weight cannot change the optimal length (weighted A* returns at most
``(1 + 1e-9) C* < C* + 1``). Nodes are never re-opened: both heuristics are consistent.
Dijkstra expands in order of g, then of insertion (first generated, first expanded).
"""

from __future__ import annotations

import sys
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

# compiled_kernel is re-exported: the kernels of other modules (sensors, the agent) import it from here
from satplanner.world.compiled import compiled_entry
from satplanner.world.compiled import compiled_kernel as compiled_kernel
from satplanner.world.hexgrid import OFFSET_STEPS, SQRT3, Offset
from satplanner.world.hexmap import CellList, HexMap

HEURISTICS = ("euclidean", "hex")
"""A*'s heuristics: the paper's Euclidean distance between cell centres (Eq. 2), or the exact
obstacle-free hex distance. Both are admissible and consistent: a move is one unit long."""

SMALL_MAP_CELLS = 2500
"""Maps up to this many cells may be searched by the uncompiled kernels (see :func:`load_kernels`):
a one-off query on a small map (``satplanner plan``) takes milliseconds in Python, importing numba
and loading its compiled code ~0.3-0.4 s."""
INTERPRETED_BUDGET_S = 0.25
"""Seconds of uncompiled small-map searching after which a process loads the compiled kernels."""

_STEPS = np.array(OFFSET_STEPS, dtype=np.int64).reshape(-1)
"""``_STEPS[12 * (y & 1) + 2 * d + i]`` = coordinate ``i`` of the odd-r offset step of direction ``d``
(neighbours computed from coordinates; flat, so the uncompiled kernels can take it as a list)."""


@dataclass
class SearchOutcome:
    """Result of one search: the path (odd-r offset cells), expanded and generated counts."""

    path: CellList | None
    """Start to goal, converted from the kernel's flat indices when first read (most callers only count it)."""
    expanded: int
    generated: int
    closed: np.ndarray
    """Flat indices of the expanded cells, in expansion order (for drawing)."""


ARENA_CELLS = 1 << 15
"""Flat indices per result arena (256 KB): the results of a few thousand short queries, or of one long one."""


class _Buffers:
    """Whole-map work arrays of one map, reused by every query on it (one set per thread).

    A query does not refill them: ``seen[v] == stamp`` says ``g[v]``/``parent[v]``/``pos[v]`` belong
    to the current query, ``seen[v] == -stamp`` that ``v`` is closed; the stamp grows by one per query.
    ``ints`` holds the rows seen, g, parent, pos and the heap's nodes: one argument instead of five cuts
    numba's dispatch by a quarter (a no-op kernel of these types: 4.6 µs with 15 arguments, 3.5 µs with 11,
    at load average 12; a 15-move query on 1024² costs 2.4 µs in all on a lighter load). ``order`` has
    room for the closed cells and, after them, the path (every path cell is closed: at most ``2n``).

    A query's result (those cells) must outlive the buffers' next query, so the kernel copies it into
    ``arena[used:]``, and the result reads it there; once the arena is full, a new one takes its place
    (the old one lives on in the results that read it). Copying in the kernel rather than taking a numpy copy
    from Python (a slice view and ``copy()``) saves 0.4 µs of a 5 µs short query; a result pins at most
    :data:`ARENA_CELLS` indices more than its own. ``kernels`` holds each compiled kernel's entry for these
    arrays' types (:func:`kernel_for`).
    """

    def __init__(self, n: int, as_lists: bool = False) -> None:
        if as_lists:  # the uncompiled kernels index lists faster
            self.ints: Any = [[0] * n for _ in range(5)]
            self.order: Any = [0] * (2 * n)
            self.heap_key: Any = [0.0] * n
            self.arena: Any = []  # nothing fits: the caller copies the result
        else:
            self.ints, self.order, self.heap_key = np.zeros((5, n), np.int64), np.zeros(2 * n, np.int64), np.zeros(n)
            self._new_arena(ARENA_CELLS)
        self.used = 0
        self.stamp = 0
        self.blocked: Any = None
        """The map's flat occupancy, set by :func:`_buffers`."""
        self.kernels: dict[Callable[..., Any], Callable[..., Any]] = {}

    def next_stamp(self) -> int:
        self.stamp += 1
        return self.stamp

    def _new_arena(self, cells: int) -> None:
        self.arena = np.empty(cells, np.int64)
        self.shared = self.arena.view()
        """What the results read: the arena, read-only (the kernel writes it, no reader may)."""
        self.shared.flags.writeable = False

    def overflow(self, cells: int) -> None:
        """The ``cells`` result cells of the query just run did not fit in the arena, so the kernel left them in
        ``order`` only: they go into a new arena, at 0 (:func:`search_flat` then takes them from ``used``)."""
        self._new_arena(max(ARENA_CELLS, cells))
        self.arena[:cells] = self.order[:cells]
        self.used = 0


def kernel_for(buf: _Buffers, fn: Callable[..., Any], args: tuple[Any, ...]) -> Callable[..., Any]:
    """The compiled ``fn`` to call with ``args`` on ``buf``: its typed entry, bypassing numba's dispatch.

    Chosen once per buffers from the types of ``args`` (:func:`~satplanner.world.compiled.compiled_entry`: 0.4-0.5 µs
    less a call); the arrays are ``buf``'s own and the scalars plain integers and booleans, so every later
    call's types are the same.
    """
    kernel = buf.kernels.get(fn)
    if kernel is None:
        kernel = buf.kernels[fn] = compiled_entry(fn, args)
    return kernel


def _buffers(hexmap: HexMap) -> _Buffers:
    """This thread's :class:`_Buffers` for ``hexmap`` (kept on the map, freed with it)."""
    local = hexmap.__dict__.get("_search_buffers")
    if local is None:
        local = hexmap.__dict__.setdefault("_search_buffers", threading.local())
    buf: _Buffers | None = getattr(local, "buffers", None)
    if buf is None:
        buf = local.buffers = _Buffers(hexmap.width * hexmap.height)
        buf.blocked = hexmap.blocked.reshape(-1)  # kept: a new view per query costs 0.2 µs (7% of a short query)
    return buf


_compiled: dict[str, Callable[..., Any]] = {}
"""The kernels loaded for this process's queries, by name (see :func:`load_kernels`)."""
_interpreted_s = 0.0
"""Seconds this process has spent in uncompiled kernels (the rent paid instead of loading numba)."""


def load_kernels(force: bool = False) -> None:
    """Choose the compiled search kernels for this process's queries (numba's import is booked as one-off time).

    A planner's one-off set-up (see :meth:`~satplanner.planners.base.Planner.load`): it chooses them
    when numba is already in the process (cheap) or with ``force``. Otherwise the choice waits for
    the queries: a map above :data:`SMALL_MAP_CELLS` loads them at once, small maps are searched
    uncompiled until that has cost :data:`INTERPRETED_BUDGET_S` (then the loading, a few hundred
    milliseconds, happens in the query that crosses the budget: at most twice the cheaper choice).
    Wherever it happens, the loading is booked on :func:`~satplanner.world.compiled.one_off_seconds`,
    so a query's reported time is its search alone.
    """
    if (force or "numba" in sys.modules) and not _compiled:
        for fn in (_astar, _dijkstra):
            compiled_kernel(fn)
            _compiled[fn.__name__] = fn


def _compiled_wanted(cells: int) -> bool:
    """True when this query should run compiled (see :func:`load_kernels`); loads the kernels if so."""
    if _compiled:
        return True
    if cells <= SMALL_MAP_CELLS and _interpreted_s < INTERPRETED_BUDGET_S:
        return False
    load_kernels(force=True)
    return True


def best_first(hexmap: HexMap, start: Offset, goal: Offset, heuristic: str | None) -> SearchOutcome:
    """A* with ``heuristic`` ("euclidean" or "hex"), or Dijkstra when it is None; unit move costs.

    ``start`` and ``goal`` are odd-r offset cells; search space = ``expanded`` (the closed set).
    """
    cells, off, nclosed, generated, moves = search_flat(hexmap, start, goal, heuristic)
    path = CellList(cells, hexmap.width, off + nclosed, off + nclosed + moves + 1) if moves >= 0 else None
    return SearchOutcome(path, nclosed, generated, cells[off : off + nclosed])


def search_flat(
    hexmap: HexMap, start: Offset, goal: Offset, heuristic: str | None
) -> tuple[np.ndarray, int, int, int, int]:
    """:func:`best_first`'s search, returned as the kernel leaves it: ``(cells, offset, expanded, generated, moves)``.

    From ``cells[offset]`` on, the flat indices of the closed cells, in expansion order, then (``moves`` ≥ 0;
    -1: the goal is unreachable) the path's ``moves + 1`` cells from start to goal; ``cells`` is shared with
    other queries' results (an arena of :class:`_Buffers`), read-only. The planners read it directly: building
    :class:`SearchOutcome` and slicing views of ``cells`` cost 0.7 µs of a 7 µs short query.
    """
    if heuristic is not None and heuristic not in HEURISTICS:
        raise ValueError(f"unknown heuristic {heuristic!r}; known: {HEURISTICS}")
    w, h = hexmap.width, hexmap.height
    s, t = start[1] * w + start[0], goal[1] * w + goal[0]  # hexmap.index inlined: 0.15 µs a call
    if _compiled or _compiled_wanted(w * h):
        buf = _buffers(hexmap)
        buf.stamp += 1
        if heuristic is None:
            args: tuple[Any, ...] = (buf.blocked, w, h, _STEPS, s, t, buf.stamp, buf.ints, buf.order, buf.arena,
                                     buf.used)  # fmt: skip
            nclosed, generated, moves = (buf.kernels.get(_dijkstra) or kernel_for(buf, _dijkstra, args))(*args)
        else:
            args = (buf.blocked, w, h, _STEPS, s, t, heuristic == "hex", buf.stamp, buf.ints, buf.order, buf.heap_key,
                    buf.arena, buf.used)  # fmt: skip
            nclosed, generated, moves = (buf.kernels.get(_astar) or kernel_for(buf, _astar, args))(*args)
        off, cells = buf.used, nclosed + moves + 1
        if off + cells > len(buf.arena):
            buf.overflow(cells)
            off = 0
        buf.used = off + cells
        return buf.shared, off, nclosed, generated, moves
    global _interpreted_s
    lists = _Buffers(w * h, True)
    blocked, steps = hexmap.blocked.reshape(-1).tolist(), _STEPS.tolist()
    kernel: Any = _dijkstra if heuristic is None else _astar  # untyped: numba types it when it compiles it
    t0 = time.perf_counter()
    if heuristic is None:
        nclosed, generated, moves = kernel(blocked, w, h, steps, s, t, 1, lists.ints, lists.order, lists.arena, 0)
    else:
        nclosed, generated, moves = kernel(
            blocked, w, h, steps, s, t, heuristic == "hex", 1, lists.ints, lists.order, lists.heap_key, lists.arena, 0
        )
    _interpreted_s += time.perf_counter() - t0
    return np.array(lists.order[: nclosed + moves + 1]), 0, nclosed, generated, moves


def _astar(blocked, w, h, steps, s, t, use_hex, stamp, ints, order, hkey, out, off):  # type: ignore[no-untyped-def]
    """A* over flat indices; returns (closed count, generated, moves). See :func:`_dijkstra` for ``order``,
    ``out`` and ``off``.

    The open list is an indexed binary heap on ``(g + (1+1e-9) h, index)`` with decrease-key: it
    pops cells in the order a heap of tuples with lazy deletion pops their live entries, so the
    expansion order (and the generated count, one per improvement of ``g``) is unchanged.
    """
    seen, g, parent, pos, hnode = ints[0], ints[1], ints[2], ints[3], ints[4]
    c = SQRT3 / 2.0
    ty = t // w
    tx = t - ty * w
    gx, gy, gq = tx + 0.5 * (ty & 1), ty * c, tx - (ty - (ty & 1)) // 2
    weight = 1.0 + 1e-9
    seen[s] = stamp
    g[s] = 0
    parent[s] = -1
    hkey[0] = 0.0
    hnode[0] = s
    pos[s] = 0
    size = 1
    nclosed = 0
    generated = 1
    moves = -1
    while size > 0:
        u = hnode[0]
        size -= 1
        if size > 0:  # sift the last entry down from the root (inlined: numba compiles one function)
            key, v, i = hkey[size], hnode[size], 0
            while True:
                j = 2 * i + 1
                if j >= size:
                    break
                if j + 1 < size and (hkey[j + 1] < hkey[j] or (hkey[j + 1] == hkey[j] and hnode[j + 1] < hnode[j])):
                    j += 1
                if key < hkey[j] or (key == hkey[j] and v < hnode[j]):
                    break
                hkey[i] = hkey[j]
                hnode[i] = hnode[j]
                pos[hnode[i]] = i
                i = j
            hkey[i] = key
            hnode[i] = v
            pos[v] = i
        seen[u] = -stamp
        order[nclosed] = u
        nclosed += 1
        if u == t:  # walk the path back into order[nclosed:] (inlined: numba compiles one function)
            moves, v = 0, t
            while v != s:
                v = parent[v]
                moves += 1
            v = t
            for i in range(nclosed + moves, nclosed - 1, -1):
                order[i] = v
                v = parent[v]
            break
        gu = g[u] + 1
        uy = u // w
        ux = u - uy * w
        par = uy & 1
        for k in range(6):
            vx = ux + steps[12 * par + 2 * k]
            vy = uy + steps[12 * par + 2 * k + 1]
            if vx < 0 or vx >= w or vy < 0 or vy >= h:
                continue
            v = vy * w + vx
            if blocked[v]:
                continue
            sv = seen[v]
            if sv == -stamp or (sv == stamp and gu >= g[v]):
                continue
            g[v] = gu
            parent[v] = u
            if use_hex:
                dq, dr = vx - (vy - (vy & 1)) // 2 - gq, vy - ty
                hv = ((abs(dq) + abs(dr) + abs(dq + dr)) // 2) * 1.0
            else:
                hv = np.hypot(vx + 0.5 * (vy & 1) - gx, vy * c - gy)
            key = gu + hv * weight
            generated += 1
            if sv == stamp:
                i = pos[v]
            else:
                seen[v] = stamp
                i = size
                size += 1
            while i > 0:  # sift up (the key of v never increases)
                p = (i - 1) >> 1
                if hkey[p] < key or (hkey[p] == key and hnode[p] < v):
                    break
                hkey[i] = hkey[p]
                hnode[i] = hnode[p]
                pos[hnode[i]] = i
                i = p
            hkey[i] = key
            hnode[i] = v
            pos[v] = i
    if off + nclosed + moves + 1 <= len(out):  # the result into the arena (see _Buffers)
        for i in range(nclosed + moves + 1):
            out[off + i] = order[i]
    return nclosed, generated, moves


def _dijkstra(blocked, w, h, steps, s, t, stamp, ints, queue, out, off):  # type: ignore[no-untyped-def]
    """Dijkstra for unit costs with a FIFO bucket queue (Dial's algorithm); stops when the goal is expanded.

    A FIFO queue pops nodes in non-decreasing g and, within equal g, in insertion order:
    the expansion order of a heap Dijkstra keyed by (g, insertion), without the log factor.
    Returns (expanded count, generated, moves): the expanded cells are ``queue[:expanded]``, and when the
    goal was reached (``moves`` ≥ 0; -1: unreachable) the path from start to goal follows them. The path is
    walked back here rather than in Python: on a 128-move maze path that loop cost more than the search.
    Those ``expanded + moves + 1`` cells are then copied to ``out[off:]`` if they fit there (the result
    arena of :class:`_Buffers`; the caller copies them itself when they do not).
    """
    seen, parent = ints[0], ints[2]
    head, tail = 0, 1
    queue[0] = s
    seen[s] = stamp
    parent[s] = -1
    moves = -1
    while head < tail:
        u = queue[head]
        head += 1
        if u == t:  # walk the path back into queue[head:] (inlined: numba compiles one function)
            moves, v = 0, t
            while v != s:
                v = parent[v]
                moves += 1
            v = t
            for i in range(head + moves, head - 1, -1):
                queue[i] = v
                v = parent[v]
            break
        uy = u // w
        ux = u - uy * w
        par = uy & 1
        for k in range(6):
            vx = ux + steps[12 * par + 2 * k]
            vy = uy + steps[12 * par + 2 * k + 1]
            if vx < 0 or vx >= w or vy < 0 or vy >= h:
                continue
            v = vy * w + vx
            if not blocked[v] and seen[v] != stamp:
                seen[v] = stamp
                parent[v] = u
                queue[tail] = v
                tail += 1
    if off + head + moves + 1 <= len(out):  # the result into the arena (see _Buffers)
        for i in range(head + moves + 1):
            out[off + i] = queue[i]
    return head, tail, moves


def bfs_distances(hexmap: HexMap, source: Offset) -> np.ndarray:
    """Move-count distance from ``source`` to every cell, as an ``(H, W)`` int array (-1 unreachable)."""
    nbrs = hexmap.neighbor_lists
    n = hexmap.width * hexmap.height
    dist = [-1] * n
    s = hexmap.index(source)
    dist[s] = 0
    queue = deque([s])
    while queue:
        u = queue.popleft()
        du = dist[u] + 1
        for v in nbrs[u]:
            if dist[v] < 0:
                dist[v] = du
                queue.append(v)
    return np.array(dist, dtype=np.int64).reshape(hexmap.height, hexmap.width)


def bare_kernel(
    hexmap: HexMap, start: Offset, goal: Offset, heuristic: str | None, dispatch: bool = False
) -> Callable[[], object]:
    """A call of the compiled kernel alone on this query, as :func:`search_flat` calls it (its typed entry), with
    everything else it prepares done once: the reference against which ``satplanner experiment overhead``
    measures what the Python around it costs. With ``dispatch``, the call goes through numba's dispatcher instead
    (as a numba function is usually called, and as :func:`search_flat` called it before)."""
    load_kernels(force=True)
    best_first(hexmap, start, goal, heuristic)  # the kernel's first call: loaded, its entry kept on the buffers
    buf, s, t, w, h = _buffers(hexmap), hexmap.index(start), hexmap.index(goal), hexmap.width, hexmap.height
    fn = _dijkstra if heuristic is None else _astar
    kernel = compiled_kernel(fn) if dispatch else buf.kernels[fn]
    if heuristic is None:
        return lambda: kernel(
            buf.blocked, w, h, _STEPS, s, t, buf.next_stamp(), buf.ints, buf.order, buf.arena, buf.used
        )
    use_hex = heuristic == "hex"
    return lambda: kernel(
        buf.blocked,
        w,
        h,
        _STEPS,
        s,
        t,
        use_hex,
        buf.next_stamp(),
        buf.ints,
        buf.order,
        buf.heap_key,
        buf.arena,
        buf.used,
    )


def kernel_arguments(hexmap: HexMap, start: Offset, goal: Offset, heuristic: str) -> tuple[Any, ...]:
    """The arguments :func:`search_flat` passes the compiled A* kernel on this query (the map's buffers made, the
    stamp as it stands): ``satplanner experiment overhead`` calls an empty kernel with them, the floor of a call."""
    load_kernels(force=True)
    buf, w = _buffers(hexmap), hexmap.width
    return (buf.blocked, w, hexmap.height, _STEPS, hexmap.index(start), hexmap.index(goal), heuristic == "hex",
            buf.stamp, buf.ints, buf.order, buf.heap_key, buf.arena, buf.used)  # fmt: skip
