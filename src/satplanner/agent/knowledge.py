"""What the reasoner knows, and the optimistic path on it: helpers shared by the ``rule`` reasoner and Self-Check.

The knowledge of a turn is what has been *shown* to the reasoner (the memory's obstacles and the
current window); everything else is assumed free (the free-space assumption of D* Lite-style
navigation). Both the ``rule`` reasoner, which plans on it, and Self-Check, which verifies that an
answer is consistent with it, need the same view, so it lives here rather than in either.

The optimistic path is computed here rather than with :func:`satplanner.world.graphsearch.best_first`
because it runs on a set of shown obstacles (everything else assumed free) and breaks ties between
equally short paths toward the straight line to the goal, which keeps the most alternatives open in
an unknown map.
"""

from __future__ import annotations

import heapq
import math

from satplanner.agent.reasoner import TurnInput
from satplanner.sim.sensors import BLOCKED
from satplanner.world.hexgrid import SQRT3, Offset, distance, neighbors


def known_obstacles(turn: TurnInput) -> set[Offset]:
    """Every obstacle cell the reasoner has been shown: memory plus the current window."""
    blocked = turn.memory.known_blocked() if turn.memory is not None else set()
    blocked.update(turn.window.cells_in(BLOCKED))
    return blocked


def explored_obstacles(turn: TurnInput) -> set[Offset]:
    """Obstacle cells already explored by a frontier window (summary patterns and recent frontier windows)."""
    out: set[Offset] = set()
    memory = turn.memory
    if memory is None:
        return out
    if memory.summary is not None:
        for pattern in memory.summary.verified_patterns:
            out.update(pattern.cells)
    for rec in memory.recent:
        if rec.window.frontier is not None:
            out.update(rec.window.frontier.obstacle)
    return out


def euclid(a: Offset, b: Offset) -> float:
    ax, ay = a[0] + 0.5 * (a[1] & 1), a[1] * (SQRT3 / 2.0)
    bx, by = b[0] + 0.5 * (b[1] & 1), b[1] * (SQRT3 / 2.0)
    return math.hypot(ax - bx, ay - by)


def optimistic_astar(
    start: Offset, goal: Offset, blocked: set[Offset], map_size: tuple[int, int]
) -> list[Offset] | None:
    """A* from ``start`` to ``goal`` (odd-r offset) on the map's bounds with ``blocked`` cells removed.

    Heap key ``(g + h, h, e)``: hex distance ``h`` is exact in open space, and among equally
    short paths the node whose centre is closest to the goal in straight line (``e``) goes first.
    """
    w, hgt = map_size
    if start in blocked or goal in blocked:
        return None
    gx, gy = goal
    g: dict[Offset, int] = {start: 0}
    parent: dict[Offset, Offset] = {}
    closed: set[Offset] = set()
    h0 = distance(start, goal)
    heap: list[tuple[int, int, float, Offset]] = [(h0, h0, 0.0, start)]
    while heap:
        _, _, _, u = heapq.heappop(heap)
        if u in closed:
            continue
        if u == goal:
            return _walk_back(parent, goal)
        closed.add(u)
        gu = g[u] + 1
        for v in neighbors(u):
            x, y = v
            if not (0 <= x < w and 0 <= y < hgt) or v in blocked or v in closed:
                continue
            if gu < g.get(v, 1 << 60):
                g[v] = gu
                parent[v] = u
                hv = distance(v, goal)
                heapq.heappush(heap, (gu + hv, hv, euclid(v, (gx, gy)), v))
    return None


def _walk_back(parent: dict[Offset, Offset], goal: Offset) -> list[Offset]:
    out = [goal]
    while out[-1] in parent:
        out.append(parent[out[-1]])
    out.reverse()
    return out
