"""D* Lite's search in plain Python: the reference the compiled search reproduces, decision for decision.

:class:`ReferenceDStarLite` is the search as it was written before it was compiled (Koenig & Likhachev 2002,
the optimized version of their Fig. 4): a binary heap of ``(k1, k2, cell)`` tuples with lazy deletion
(a cell's current key lives in a dict; stale entries are skipped when they surface), goal distances in
flat arrays of doubles, ``inf`` for infinite. :class:`~satplanner.planners.dstar_lite.DStarLite` has
the same interface; ``dstar-lite:reference=true`` drives the robot with this one, so ``satplanner
experiment scale`` measures both in one run and the tests compare them.
"""

from __future__ import annotations

import heapq
import math
from array import array

from satplanner.world.hexgrid import OFFSET_STEPS, Offset

INF = math.inf
Key = tuple[float, float]


class ReferenceDStarLite:
    """The incremental search state of D* Lite in plain Python, on a ``width`` x ``height`` hex grid (flat cells).

    Cells start unknown, hence free; :meth:`block` reports newly seen obstacles,
    :meth:`compute_shortest_path` repairs, :meth:`next_cell` and :meth:`move_to` move the robot.
    """

    def __init__(self, width: int, height: int, start: Offset, goal: Offset, first_direction: int = 0) -> None:
        self.width, self.height = width, height
        self.first_direction = first_direction
        """Next-move ties break in direction order starting here (0: E, NE, NW, W, SW, SE)."""
        self.blocked: set[int] = set()
        # g and rhs are flat arrays of doubles (8 bytes a cell, filled by one memset, no Python object per
        # cell) and neighbours are computed from coordinates: setting up costs no per-cell Python work.
        self.g = array("d", [INF]) * (width * height)
        self.rhs = array("d", [INF]) * (width * height)
        self.start = start[1] * width + start[0]
        self.goal = goal[1] * width + goal[0]
        self.last = self.start
        self.km = 0
        self.heap: list[tuple[float, float, int]] = []
        self.key_of: dict[int, Key] = {}
        """The open list: cell -> its current key; heap entries that disagree are stale."""
        self.expansions = 0
        self.pushes = 0
        self.expanded = array("q")
        """Distinct expanded cells, in first-expansion order (for drawing): 8 bytes each, no Python objects."""
        self._was_expanded = bytearray(width * height)
        self.rhs[self.goal] = 0
        self._push(self.goal, (self.h(self.start, self.goal), 0))

    # --- the priority queue (heap with lazy deletion) -------------------------------------

    def _push(self, u: int, key: Key) -> None:
        if self.key_of.get(u) != key:
            self.key_of[u] = key
            heapq.heappush(self.heap, (key[0], key[1], u))
            self.pushes += 1

    def _top(self) -> tuple[Key, int] | None:
        """The smallest current entry, dropping stale ones; None when the queue is empty."""
        heap, key_of = self.heap, self.key_of
        while heap:
            k1, k2, u = heap[0]
            if key_of.get(u) == (k1, k2):
                return (k1, k2), u
            heapq.heappop(heap)
        return None

    # --- D* Lite proper ---------------------------------------------------------------------

    def h(self, a: int, b: int) -> int:
        """Hex distance between flat cells ``a`` and ``b`` (the consistent heuristic)."""
        ra, xa = divmod(a, self.width)
        rb, xb = divmod(b, self.width)
        dq, dr = (xa - (ra - (ra & 1)) // 2) - (xb - (rb - (rb & 1)) // 2), ra - rb
        return (abs(dq) + abs(dr) + abs(dq + dr)) // 2

    def nbrs(self, u: int, first: int = 0) -> list[int]:
        """The on-map neighbours of flat cell ``u`` in direction order (E, NE, NW, W, SW, SE) from ``first``."""
        w, hgt = self.width, self.height
        y, x = divmod(u, w)
        out = []
        steps = OFFSET_STEPS[y & 1]
        for dx, dy in steps[first:] + steps[:first] if first else steps:
            nx, ny = x + dx, y + dy
            if 0 <= nx < w and 0 <= ny < hgt:
                out.append(ny * w + nx)
        return out

    def cost(self, u: int, v: int) -> float:
        """Edge cost between neighbours: 1 when both are believed free, else infinite."""
        blocked = self.blocked
        return INF if u in blocked or v in blocked else 1

    def key(self, u: int) -> Key:
        m = min(self.g[u], self.rhs[u])
        return m + self.h(self.start, u) + self.km, m

    def update_vertex(self, u: int) -> None:
        if self.g[u] != self.rhs[u]:
            self._push(u, self.key(u))
        else:
            self.key_of.pop(u, None)

    def best_successor(self, u: int) -> tuple[float, int]:
        """``min over s' of c(u, s') + g(s')`` and the first ``s'`` attaining it (direction order).

        The order starts at :attr:`first_direction`; the minimum does not depend on it, only the tie-break.
        """
        best, arg = INF, -1
        g = self.g
        nbrs = self.nbrs(u, self.first_direction)
        for s in nbrs:
            c = self.cost(u, s) + g[s]
            if c < best:
                best, arg = c, s
        return best, arg

    def compute_shortest_path(self) -> None:
        """Process inconsistent cells until the start's goal distance is settled."""
        g, rhs, goal = self.g, self.rhs, self.goal
        while True:
            top = self._top()
            start_key = self.key(self.start)
            if top is None or not (top[0] < start_key or rhs[self.start] > g[self.start]):
                return
            k_old, u = top
            k_new = self.key(u)
            if k_old < k_new:
                self._push(u, k_new)
                continue
            self.expansions += 1
            if not self._was_expanded[u]:
                self._was_expanded[u] = 1
                self.expanded.append(u)
            if g[u] > rhs[u]:
                g[u] = rhs[u]
                del self.key_of[u]
                for s in self.nbrs(u):
                    if s != goal:
                        rhs[s] = min(rhs[s], self.cost(s, u) + g[u])
                        self.update_vertex(s)
            else:
                g_old = g[u]
                g[u] = INF
                for s in self.nbrs(u):
                    if s != goal and rhs[s] == self.cost(s, u) + g_old:
                        rhs[s] = self.best_successor(s)[0]
                    self.update_vertex(s)
                self.update_vertex(u)

    def block(self, cells: list[int]) -> None:
        """Newly seen obstacles: every edge touching them goes from cost 1 to infinity; repair ``rhs``.

        Edges that were already infinite (towards cells known blocked before) are unchanged.
        """
        new = [c for c in cells if c not in self.blocked]
        if not new:
            return
        self.km += self.h(self.last, self.start)
        self.last = self.start
        fresh = set(new)
        self.blocked.update(new)
        rhs, g = self.rhs, self.g
        for b in new:
            for u in self.nbrs(b):
                if u in self.blocked and u not in fresh:
                    continue
                # Edge u -> b rose from 1 to infinity.
                if u != self.goal and rhs[u] == 1 + g[b]:
                    rhs[u] = self.best_successor(u)[0]
                self.update_vertex(u)
            # Every edge b -> * is now infinite.
            if b != self.goal:
                rhs[b] = INF
            self.update_vertex(b)

    def next_cell(self) -> int | None:
        """The robot's next cell on its current shortest path, or None if the goal is cut off."""
        if self.rhs[self.start] == INF:
            return None
        return self.best_successor(self.start)[1]

    def move_to(self, cell: int) -> None:
        self.start = cell

    def planned_path(self) -> list[int] | None:
        """The current shortest path from the robot to the goal (flat cells), following ``g``; None if none."""
        if self.rhs[self.start] == INF:
            return None
        path, u = [self.start], self.start
        while u != self.goal and len(path) <= self.width * self.height:
            u = self.best_successor(u)[1]
            path.append(u)
        return path
