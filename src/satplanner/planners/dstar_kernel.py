"""D* Lite's search as one compiled kernel: flat arrays, an indexed heap, integer keys.

:class:`~satplanner.planners.dstar_lite.DStarLite` keeps its state here and calls :func:`dstar_kernel`
with an operation code. The kernel makes exactly the decisions of the pure-Python search
(:mod:`satplanner.planners.dstar_lite_reference`): the same cells expanded in the same order, the same
``rhs`` values, the same next moves (``tests/planners/test_dstar_lite_digests.py`` pins them).

* **Integer keys.** A cell's key ``[min(g, rhs) + h + km, min(g, rhs)]`` is one int64, ``k1 << 32 | k2``,
  and the heap orders ``(key, cell)``: the order of the reference's heap of ``(k1, k2, cell)`` tuples.
  Goal distances are int32 with :data:`INF` for "infinite" (sums saturate at it, as ``inf + 1`` does).
* **An indexed heap.** Each open cell is in the heap once, at ``pos[cell]``, with its current key
  (decrease and increase in place, removal by swapping in the last entry). The reference's lazy
  heap pops the smallest *live* entry, which is the same cell: the order is total.
* **Map-sized arrays, stamped.** ``g``, ``rhs``, ``pos`` and the flags of a cell belong to the current
  search only where ``mark[cell] == stamp``; a cell is set up (infinite, closed, free) when a search
  first touches it. The arrays are allocated once per map size and thread and never refilled, so a
  search costs the cells it touches, not the map's area. The heap and the expansion order are the
  search's own arrays and grow by doubling: when one might overflow the kernel returns :data:`GROW`
  before changing anything, the caller grows it and calls again.
"""

from __future__ import annotations

import threading
import weakref
from typing import Any

import numpy as np

from satplanner.sim.sensors import BLOCKED as SCAN_BLOCKED
from satplanner.world.hexgrid import OFFSET_STEPS

INF = 1 << 30
"""An infinite goal distance (int32); finite ones are below the map's cell count."""
KEY_MAX = 1 << 62
"""Larger than any cell's key: the start's key when both its distances are infinite."""
GROW = -2
"""Returned when the heap or the expansion order might overflow: grow them and call again."""
OP_INIT, OP_SEARCH, OP_BLOCK, OP_SUCCESSOR, OP_NEXT = range(5)
"""Operations: put the goal in the queue; compute the shortest path; block ``cells``; the best successor of ``arg``;
the robot's next cell (the start's best successor, -1 when the start's ``rhs`` is infinite)."""
SIZE, EXPANSIONS, PUSHES, EXPANDED, KM, LAST, START = range(7)
"""Slots of the search's scalar state array ``st`` (heap size, counters, key modifier, robot cells)."""
BLOCKED, WAS_EXPANDED, FRESH = 1, 2, 4
"""Bits of a cell's flags."""
HEAP_PER_CELL = 7
"""A block or an expansion updates at most a cell and its six neighbours: at most this many heap insertions."""

_STEPS = OFFSET_STEPS
"""Offset steps per row parity, a global tuple the kernel reads as a compile-time constant."""


def dstar_kernel(op, arg, cells, w, hgt, goal, first, stamp, mark, g, rhs, pos, flags, hk, hn, order, st):  # type: ignore[no-untyped-def]
    """Run operation ``op`` (``OP_*``) on the search whose state is the arrays; see the module docstring.

    ``first`` is the direction the next-move ties start from. Returns :data:`GROW`, or: the number of newly
    blocked cells (``OP_BLOCK``), a cell (``OP_SUCCESSOR``, ``OP_NEXT``; -1 for none), else 0. The inner
    functions are inlined by numba (one compiled function; they share the arrays they close over).
    """

    def touch(u):  # type: ignore[no-untyped-def]
        if mark[u] != stamp:
            mark[u] = stamp
            g[u] = INF
            rhs[u] = INF
            pos[u] = -1
            flags[u] = 0

    def nbr(u, k):  # type: ignore[no-untyped-def]
        """The neighbour of ``u`` in direction ``k`` (0 E, 1 NE, 2 NW, 3 W, 4 SW, 5 SE), touched; -1 if off the map."""
        uy = u // w
        vx = u - uy * w + _STEPS[uy & 1][k][0]
        vy = uy + _STEPS[uy & 1][k][1]
        if vx < 0 or vx >= w or vy < 0 or vy >= hgt:
            return -1
        v = vy * w + vx
        touch(v)
        return v

    def hexd(a, b):  # type: ignore[no-untyped-def]
        ay = a // w
        by = b // w
        dq = (a - ay * w - (ay - (ay & 1)) // 2) - (b - by * w - (by - (by & 1)) // 2)
        dr = ay - by
        return (abs(dq) + abs(dr) + abs(dq + dr)) // 2

    def key(u):  # type: ignore[no-untyped-def]
        m = np.int64(min(g[u], rhs[u]))
        return ((m + hexd(st[START], u) + st[KM]) << 32) | m

    def place(i, k, v):  # type: ignore[no-untyped-def]
        hk[i] = k
        hn[i] = v
        pos[v] = i

    def sift_up(i, k, v):  # type: ignore[no-untyped-def]
        while i > 0:
            p = (i - 1) >> 1
            if hk[p] < k or (hk[p] == k and hn[p] < v):
                break
            place(i, hk[p], hn[p])
            i = p
        place(i, k, v)

    def sift_down(i, k, v):  # type: ignore[no-untyped-def]
        size = st[SIZE]
        while True:
            j = 2 * i + 1
            if j >= size:
                break
            if j + 1 < size and (hk[j + 1] < hk[j] or (hk[j + 1] == hk[j] and hn[j + 1] < hn[j])):
                j += 1
            if k < hk[j] or (k == hk[j] and v < hn[j]):
                break
            place(i, hk[j], hn[j])
            i = j
        place(i, k, v)

    def push(u, k):  # type: ignore[no-untyped-def]
        """Queue ``u`` with key ``k`` (counted as a push unless it is queued with that key already)."""
        i = pos[u]
        if i < 0:
            st[SIZE] += 1
            st[PUSHES] += 1
            sift_up(st[SIZE] - 1, k, u)
        elif hk[i] != k:
            st[PUSHES] += 1
            if k < hk[i]:
                sift_up(i, k, u)
            else:
                sift_down(i, k, u)

    def remove(u):  # type: ignore[no-untyped-def]
        i = pos[u]
        if i >= 0:
            pos[u] = -1
            st[SIZE] -= 1
            last = st[SIZE]
            if i < last:
                k, v = hk[last], hn[last]
                p = (i - 1) >> 1
                if i > 0 and (k < hk[p] or (k == hk[p] and v < hn[p])):
                    sift_up(i, k, v)
                else:
                    sift_down(i, k, v)

    def update_vertex(u):  # type: ignore[no-untyped-def]
        if g[u] != rhs[u]:
            push(u, key(u))
        else:
            remove(u)

    def best_successor(u):  # type: ignore[no-untyped-def]
        """``min over s of c(u, s) + g(s)`` and the first ``s`` attaining it, directions from ``first``."""
        best, arg_best = INF, -1
        if flags[u] & BLOCKED:
            return best, arg_best
        for k in range(6):
            s = nbr(u, (first + k) % 6)
            if s >= 0 and not flags[s] & BLOCKED and g[s] < INF and g[s] + 1 < best:
                best, arg_best = g[s] + 1, s
        return best, arg_best

    def edge_plus(u, v, gv):  # type: ignore[no-untyped-def]
        """``c(u, v) + gv``: infinite when either cell is blocked or ``gv`` is."""
        if flags[u] & BLOCKED or flags[v] & BLOCKED or gv >= INF:
            return INF
        return gv + 1

    if op == OP_INIT:
        touch(goal)
        rhs[goal] = 0
        push(goal, np.int64(hexd(st[START], goal)) << 32)
        return 0
    if op >= OP_SUCCESSOR:  # OP_SUCCESSOR or OP_NEXT
        u = st[START] if op == OP_NEXT else arg
        touch(u)
        return -1 if op == OP_NEXT and rhs[u] >= INF else best_successor(u)[1]
    if op == OP_BLOCK:
        fresh = 0
        for i in range(cells.shape[0]):  # the cells not blocked before (a repeated one stays repeated)
            touch(cells[i])
            if not flags[cells[i]] & BLOCKED:
                cells[fresh] = cells[i]
                fresh += 1
        if fresh == 0:
            return 0
        st[KM] += hexd(st[LAST], st[START])
        st[LAST] = st[START]
        for i in range(fresh):
            flags[cells[i]] |= BLOCKED | FRESH
        for i in range(fresh):
            b = cells[i]
            for k in range(6):
                u = nbr(b, k)
                if u < 0 or (flags[u] & BLOCKED and not flags[u] & FRESH):
                    continue
                # Edge u -> b rose from 1 to infinity.
                if u != goal and rhs[u] == (INF if g[b] >= INF else g[b] + 1):
                    rhs[u] = best_successor(u)[0]
                update_vertex(u)
            if b != goal:  # every edge b -> * is now infinite
                rhs[b] = INF
            update_vertex(b)
        for i in range(fresh):
            flags[cells[i]] &= ~FRESH
        return fresh
    # OP_SEARCH: process inconsistent cells until the start's goal distance is settled.
    while True:
        if st[SIZE] + HEAP_PER_CELL > hk.shape[0] or st[EXPANDED] >= order.shape[0]:
            return GROW
        start = st[START]
        touch(start)
        ms = np.int64(min(g[start], rhs[start]))
        start_key = KEY_MAX if ms >= INF else ((ms + st[KM]) << 32) | ms
        if st[SIZE] == 0 or not (hk[0] < start_key or rhs[start] > g[start]):
            return 0
        u, k_old = hn[0], hk[0]
        k_new = key(u)
        if k_old < k_new:
            push(u, k_new)
            continue
        st[EXPANSIONS] += 1
        if not flags[u] & WAS_EXPANDED:
            flags[u] |= WAS_EXPANDED
            order[st[EXPANDED]] = u
            st[EXPANDED] += 1
        if g[u] > rhs[u]:
            g[u] = rhs[u]
            remove(u)
            for k in range(6):
                s = nbr(u, k)
                if s >= 0 and s != goal:
                    rhs[s] = min(rhs[s], edge_plus(s, u, g[u]))
                    update_vertex(s)
        else:
            g_old = g[u]
            g[u] = INF
            for k in range(6):
                s = nbr(u, k)
                if s < 0:
                    continue
                if s != goal and rhs[s] == edge_plus(s, u, g_old):
                    rhs[s] = best_successor(s)[0]
                update_vertex(s)
            update_vertex(u)


def fresh_obstacles(xs, ys, codes, state, w):  # type: ignore[no-untyped-def]
    """Flat indices of the scan's cells coded ``blocked`` that ``state`` (the belief) does not hold blocked yet.

    In slot order, as the scan lists them. Compiled, it saves listing the scan's cells as tuples and testing them
    one by one in Python (a quarter of a compiled D* Lite move on the default set).
    """
    out = np.empty(codes.shape[0], np.int64)
    n = 0
    for i in range(codes.shape[0]):
        if codes[i] == SCAN_BLOCKED and state[ys[i], xs[i]] != SCAN_BLOCKED:
            out[n] = ys[i] * w + xs[i]
            n += 1
    return out[:n]


class Workspace:
    """The map-indexed arrays of D* Lite for one map size (see the module docstring), lent to one search at a time."""

    def __init__(self, cells: int) -> None:
        self.cells = cells
        self.mark = np.zeros(cells, np.int32)
        self.g, self.rhs, self.pos = (np.empty(cells, np.int32) for _ in range(3))
        self.flags = np.empty(cells, np.uint8)
        self.stamp = 0
        self.owner: weakref.ref[Any] | None = None

    def lend(self, search: object) -> int:
        """Lend the arrays to ``search``; returns its stamp (every cell reads as untouched under it)."""
        if self.stamp == np.iinfo(np.int32).max:
            self.mark[:] = 0
            self.stamp = 0
        self.stamp += 1
        self.owner = weakref.ref(search)
        return self.stamp

    def busy(self) -> bool:
        return self.owner is not None and self.owner() is not None


KEPT_SIZES = 4
"""Map sizes whose workspace a thread keeps (the least recently used is dropped): searches that alternate between
a few maps (a benchmark over several sizes, the scale experiment) do not allocate one per search."""

_local = threading.local()


def workspace(cells: int) -> Workspace:
    """This thread's workspace for a map of ``cells`` cells, or a new one while that one is still in use.

    Kept, it saves allocating and zeroing map-sized arrays for every search: a 12-move trial on a 1024² map then
    costs about what it costs on a 128² map (``satplanner experiment search-speed`` measures both).
    """
    kept: dict[int, Workspace] = _local.__dict__.setdefault("kept", {})
    ws = kept.pop(cells, None)
    if ws is None or ws.busy():
        if ws is not None:  # still lent: keep it for later, lend a new one this time
            kept[cells] = ws
            return Workspace(cells)
        ws = Workspace(cells)
    kept[cells] = ws  # most recently used last
    while len(kept) > KEPT_SIZES:
        del kept[next(iter(kept))]
    return ws
