"""The embedded ``rule`` reasoner: a deterministic policy, not a language model.

It makes the decisions the paper asks the LLM to make, from the :class:`TurnInput` alone
(the window and the memory; it keeps no knowledge of its own between turns):

* **Fast thinking** (window size 1): follow the shortest path to the goal on what it has
  been shown, treating cells it has not been shown as free (the free-space assumption of
  D* Lite-style navigation). The known obstacles are the memory's global obstacle list,
  the recent turns' windows and the current window.
* **Window size and frontier exploration**: when every move that brings the robot closer
  to the goal is blocked by a *continuous* obstacle (a blocked cell with a blocked
  neighbour) that has not been explored yet, it stops and asks for a ``frontier`` window of
  size 2 on that obstacle, then one size larger per turn while a trace is still
  ``exploring`` and the size bound is not reached.
* **Side choice**: once both traces have ended (boundary found, or bound hit), it takes the
  first move of the shortest path on everything it has now been shown — which goes round
  the side whose boundary gives the shorter way to the goal — names that side, and shrinks
  the window back to 1.
* **Backtracking and loops**: because the known obstacles only grow, the shortest-path
  length under the free-space assumption never decreases, and each re-plan is caused by a
  newly shown obstacle; backing out of a dead end is simply what the re-plan says. On a
  finite map this reaches every reachable goal (each surprise adds an obstacle, and there
  are finitely many), and when no path exists even with every unseen cell free, the goal
  is provably unreachable and is declared so, with the reason.
* **Plan horizon**: a plan searches at most ``plan_horizon`` moves ahead (:data:`PLAN_HORIZON` by default):
  the first moves of a shortest path when nothing known lies beyond them (known obstacles in the way make it
  search to the goal). It is renewed when half of it is walked, so a re-plan costs the horizon, not the path
  left: a move costs the same at the start of a 1,500-move trial as at its end. A goal nearer than the horizon
  (every trial of the default set and the hard maps) gets the full search's plan. Priced plans (``unseen_cost``,
  ``wall_cost``) stop at the horizon too, counted in moves: they re-plan nearly every turn (the prices change as
  walls are seen), and searching to the goal each time made a re-plan cost the path left (1.58 against 1.23 ms
  a move of ``rule(lookahead=10,wall_cost=2,wall_reach=4)`` on the scale experiment's 1,573-move trial); on every
  trial of the default set and the hard maps their decisions are the full search's. The argument above covers
  plans to the goal; a trial whose plans stop at the horizon is bounded by the move budget.

The known obstacles and the optimistic path are :mod:`satplanner.agent.knowledge`'s (Self-Check uses them too).

Options (:class:`RuleOptions`, written ``rule(lookahead=10,wall_cost=2,wall_reach=4)``): the look along its
plan and the prices its plan pays. They are this reasoner's, not the agent's: no other reasoner plans, so
no other reads them (the agent asks the reasoner for its look, :meth:`Reasoner.look`).
"""

from __future__ import annotations

import threading
from collections.abc import Iterator, Set
from dataclasses import dataclass, field
from typing import Any, ClassVar

from satplanner.agent.knowledge import (
    WALL_REACH,
    Prices,
    euclid,
    explored_obstacles,
    flat_cells,
    known_obstacles,
    optimistic_astar,
    wall_continuation_cells,
)
from satplanner.agent.obstacles import KnownObstacles, ObstacleLog, added_obstacles, membership
from satplanner.agent.reasoner import Decision, ObstacleClaim, Reasoner, TurnInput
from satplanner.agent.window import (
    DEFAULT_LOOKAHEAD,
    DISC,
    FRONTIER,
    Frontier,
    ObservationWindow,
    WindowRequest,
)
from satplanner.sim.sensors import BLOCKED, UNKNOWN
from satplanner.spec import Checked
from satplanner.world.hexgrid import (
    DIRECTION_NAMES,
    OFFSET_STEPS,
    Offset,
    direction_between,
    neighbors,
    neighbors_toward,
)

PLAN_HORIZON = 128
"""Moves a plan of the free-space assumption searches ahead (see the module docstring). Longer than every plan on
the default set and the hard maps (73 at most), so their decisions are the full search's; on the scale
experiment's 1,540-move trial a re-plan searched 750 cells on average without it."""


@dataclass(frozen=True)
class RuleOptions(Checked):
    """The ``rule`` reasoner's options: the look along its plan and what its plan pays for guesses."""

    lookahead: int = field(default=DEFAULT_LOOKAHEAD, metadata={"min": 0})
    """Look budget: cells of its planned path it may have shown each turn, besides its window (0: none)."""
    look_past_unseen: bool = False
    """The look along the plan goes on past cells the LiDAR has not seen (shown as unseen), up to a blocked one."""
    unseen_cost: float = field(default=1.0, metadata={"min": 1.0})
    """What its plan pays for a move into a cell shown as not seen by the LiDAR (1: the free-space
    assumption; more: walls' shadows are assumed to hide more wall, so plans prefer seen free cells)."""
    wall_cost: float = field(default=1.0, metadata={"min": 1.0})
    """What its plan pays for a move into a cell not shown free that continues a shown straight wall (a prior:
    walls go on, so a plan through a wall's hidden continuation is a guess against it); 1: no such prior."""
    wall_reach: int = field(default=WALL_REACH, metadata={"min": 1})
    """How many cells past a shown wall ``wall_cost``'s prior predicts it to go on."""
    plan_horizon: int = field(default=PLAN_HORIZON, metadata={"min": 0, "keyed_if_set": True})
    """Moves a plan searches ahead at most (0: to the goal, every time); see the module docstring."""


class RuleReasoner(Reasoner):
    """Deterministic reasoner (see the module docstring). Never presented as an LLM."""

    name = "rule"
    is_llm = False
    reads_local_memories = False
    Options: ClassVar[type] = RuleOptions

    def __init__(self, **options: Any) -> None:
        super().__init__(**options)
        self._local = threading.local()

    @property
    def _cache(self) -> _PlanCache:
        """This thread's plan cache (the benchmark may run trials of one planner in parallel threads)."""
        cache: _PlanCache | None = getattr(self._local, "cache", None)
        if cache is None:
            cache = self._local.cache = _PlanCache()
        return cache

    def look(self) -> tuple[int, bool]:
        """The look budget and whether the look goes on past unseen cells (its options)."""
        return self.options.lookahead, self.options.look_past_unseen

    def begin_trial(self, start: Offset, goal: Offset, map_size: tuple[int, int]) -> None:
        self._local.cache = _PlanCache()

    def end_trial(self) -> dict[str, Any]:
        return {"replans": self.replans}

    @property
    def replans(self) -> int:
        """Optimistic plans computed in this thread's current trial (``hybrid`` reads it to see a re-plan)."""
        return self._cache.replans

    # --- the decision --------------------------------------------------------------------

    def decide(self, turn: TurnInput) -> Decision:
        window = turn.window
        frontier = window.frontier
        if frontier is not None and not frontier.done and window.size < turn.max_window:
            return _explore_further(window, frontier)
        blocked = known_obstacles(turn)
        path = self.optimistic_path(turn.position, turn.goal, blocked, turn.map_size, self._prices(turn, blocked))
        if path is None:
            return Decision(
                (),
                WindowRequest(1, DISC, reason="goal unreachable"),
                "no path to the goal even with every unseen cell free",
                unreachable=f"no path avoiding the {len(blocked)} obstacle cells seen: the goal is cut off",
            )
        if frontier is None and turn.max_window > 1:
            contact = blocking_contact(turn, blocked)
            if contact is not None:
                return Decision(
                    (),
                    WindowRequest(2, FRONTIER, contact, reason=f"continuous obstacle at {contact} blocks the way"),
                    f"slow thinking: every move toward the goal is blocked by the obstacle at {contact}; "
                    "explore its frontier in both directions",
                    claims=(ObstacleClaim(contact, True),),
                )
        if frontier is None and turn.lookahead > 0:
            want = tuple(path[1 : 1 + turn.lookahead])
            if not looked_along(window, want):
                return Decision(
                    (),
                    WindowRequest(window.size, window.mode, reason="look along the plan", plan=want),
                    f"look along the plan: its next {len(want)} cells were not all shown since it changed",
                )
        return _move(turn, path, frontier)

    # --- planning on the knowledge -------------------------------------------------------

    def _prices(self, turn: TurnInput, blocked: Set[Offset]) -> Prices | None:
        """What a planned move into a cell costs where it is not one move (``unseen_cost``, ``wall_cost``)."""
        o: RuleOptions = self.options
        parts = []
        if o.unseen_cost > 1.0:
            parts.append((flat_cells(self._shown_unseen(turn.window), turn.map_size), o.unseen_cost))
        if o.wall_cost > 1.0:
            walls = wall_continuation_cells(blocked, self._shown_free(turn), turn.map_size, o.wall_reach)
            parts.append((walls, o.wall_cost))
        return Prices.of(parts)

    def _shown_free(self, turn: TurnInput) -> KnownObstacles:
        """Every cell shown free (or stood on) in this trial: where a predicted wall continuation stops.

        A log and its snapshots, so a turn costs the cells it shows, not all the trial showed (a set copied
        on each change, and compared in full by the prior's grid, cost 0.19 ms a turn under cProfile late in the
        scale experiment's 1,500-move trial).
        """
        cache = self._cache
        window = turn.window
        log = cache.free
        order = log.order
        new = [c for c, s in zip(window.cells, window.states, strict=True) if s not in (BLOCKED, UNKNOWN)]
        new.append(turn.position)
        if cache.shown_free is None or any(c not in order for c in new):
            log.add(new)
            cache.shown_free = log.snapshot()
        return cache.shown_free

    def _shown_unseen(self, window: ObservationWindow) -> frozenset[Offset]:
        """The cells last shown as not seen by the LiDAR in this trial (for ``unseen_cost``).

        Kept by the reasoner across turns (Memory keeps obstacles, not unseen cells, and forgets the
        recent windows at each summary): a cell leaves it only when a window shows it seen, so the set
        changes only as the LiDAR learns, and the looks it causes end like the obstacle-caused ones.
        """
        cache = self._cache
        unseen = set(cache.unseen)
        for cell, state in zip(window.cells, window.states, strict=True):
            if state == UNKNOWN:
                unseen.add(cell)
            else:
                unseen.discard(cell)
        cache.unseen = frozenset(unseen)
        return cache.unseen

    def optimistic_path(
        self,
        start: Offset,
        goal: Offset,
        blocked: Set[Offset],
        map_size: tuple[int, int],
        prices: Prices | None = None,
    ) -> list[Offset] | None:
        """Shortest path treating unshown cells as free; reuses the last plan while it stays valid.

        The last plan is still a shortest path when the obstacles it was planned with are a
        subset of ``blocked`` and none of the new ones lies on its remaining cells (it avoided
        the old ones), so the check costs the obstacles shown since, not all of them. With ``prices`` (cells a
        move into costs more than 1: shown unseen, or a predicted wall; the same compiled search prices them), it
        is reused only while the prices are the same. Searching every turn instead makes the same decisions and 14%
        more instructions per move of the default ``satplanner`` (0.667 M against 0.583 M, callgrind over the
        trials of ``benchmarks/agent_cost_breakdown.py --trials 200``).
        """
        cache = self._cache
        at = cache.index.get(start)
        if cache.goal == goal and cache.map_size == map_size and at is not None and cache.prices == prices:
            new = added_obstacles(cache.planned_with, blocked)
            ahead = cache.plan[-1] == goal or len(cache.plan) - 1 - at > self.options.plan_horizon // 2
            if ahead and new is not None and all(cache.index.get(c, -1) < at for c in new):
                return cache.plan[at:]
        cache.replans += 1
        if prices is not None:
            path = optimistic_astar(start, goal, blocked, map_size, self.options.plan_horizon, prices)
        else:
            path = cache.recall(start, goal, blocked, map_size, self.options.plan_horizon)
        cache.plan, cache.planned_with, cache.goal, cache.map_size = (path or []), blocked, goal, map_size
        cache.index = dict(zip(cache.plan, range(len(cache.plan)), strict=True))
        cache.prices = prices
        return path


RECALLED_PLANS = 64
"""How many plans on small obstacle sets :meth:`_PlanCache.recall` keeps (oldest dropped first)."""


@dataclass
class _PlanCache:
    """The last optimistic plan and what it was computed with (reused only while it is still a shortest path)."""

    plan: list[Offset] = field(default_factory=list)
    index: dict[Offset, int] = field(default_factory=dict)
    """Position of each cell on :attr:`plan`."""
    planned_with: Set[Offset] = frozenset()
    """The (immutable) obstacle set the plan was computed with."""
    prices: Prices | None = None
    """The cells priced above one move when the plan was computed (``unseen_cost``, ``wall_cost``; None: none)."""
    free: ObstacleLog = field(default_factory=lambda: ObstacleLog(sort=False))
    """The cells shown free or stood on (kept only with ``wall_cost`` above 1)."""
    shown_free: KnownObstacles | None = None
    """The last snapshot of :attr:`free`."""
    unseen: frozenset[Offset] = frozenset()
    """The cells last shown as not seen by the LiDAR (kept only with ``unseen_cost`` above 1)."""
    goal: Offset | None = None
    map_size: tuple[int, int] | None = None
    replans: int = 0
    recent: dict[tuple[Offset, Offset, tuple[int, int], frozenset[Offset], int], list[Offset] | None] = field(
        default_factory=dict
    )
    """The last plans computed on small obstacle sets, by what they were computed with (see :meth:`recall`)."""

    def recall(
        self, start: Offset, goal: Offset, blocked: Set[Offset], map_size: tuple[int, int], horizon: int = PLAN_HORIZON
    ) -> list[Offset] | None:
        """:func:`optimistic_astar`'s path to the horizon, recalled when computed on the same obstacles and cell.

        The search is a function of its inputs, so this changes nothing but its cost. Without Memory the
        obstacles are the window's, and an agent that keeps re-deciding in place sees the same few sets
        again and again; Memory's sets grow and never repeat, so they are not kept. Searching every time instead
        costs ``satplanner:memory=false`` 14% more instructions per move (3.64 M against 3.18 M, callgrind over
        the first 40 default trials) and about 20% more CPU time.
        """
        if not isinstance(blocked, frozenset):
            return optimistic_astar(start, goal, blocked, map_size, horizon)
        key = (start, goal, map_size, blocked, horizon)
        if key in self.recent:
            path = self.recent[key]
            return None if path is None else list(path)
        path = optimistic_astar(start, goal, blocked, map_size, horizon)
        if len(self.recent) >= RECALLED_PLANS:
            del self.recent[next(iter(self.recent))]
        self.recent[key] = None if path is None else list(path)
        return path


def blocking_contact(turn: TurnInput, blocked: Set[Offset]) -> Offset | None:
    """The blocked neighbour to explore, when every move closer to the goal is blocked by a continuous obstacle.

    Continuous = the blocked cell has a blocked neighbour (in the window or in memory).
    Obstacles already explored are not explored again. Odd-r offset cells.
    """
    goal = turn.goal
    w, h = turn.map_size
    toward = []
    for n in neighbors_toward(turn.position, goal):
        if 0 <= n[0] < w and 0 <= n[1] < h:
            if turn.window.state(n) != BLOCKED:
                return None  # a move toward the goal is open
            toward.append(n)
    if not toward:
        return None
    explored = explored_obstacles(turn)
    toward.sort(key=lambda n: euclid(n, goal))
    for n in toward:
        if any(m in blocked for m in neighbors(n)) and not any(c in explored for c in component(n, blocked)):
            return n
    return None


def component(cell: Offset, blocked: Set[Offset]) -> Iterator[Offset]:
    """The obstacle ``cell`` belongs to, as far as it has been shown: its connected component in ``blocked``.

    An obstacle is remembered as this shape, not as the cells a trace passed, so touching it again
    anywhere along it (walking along a wall) is recognised as the same obstacle. The cells come as they
    are found, so a caller looking for one explored cell stops at the first (a wall can be long).
    """
    found, todo = {cell}, [cell]
    yield cell
    order, n, extra = membership(blocked)  # a wall can be hundreds of cells, each asked about six times
    while todo:
        x, y = todo.pop()
        for dx, dy in OFFSET_STEPS[y & 1]:
            m = (x + dx, y + dy)
            if m not in found and (order.get(m, n) < n or m in extra):
                found.add(m)
                todo.append(m)
                yield m


def _explore_further(window: ObservationWindow, frontier: Frontier) -> Decision:
    status = ", ".join(f"{t.direction} {t.status}" for t in frontier.traces)
    return Decision(
        (),
        WindowRequest(window.size + 1, FRONTIER, frontier.contact, reason=f"frontier not done ({status})"),
        f"slow thinking: follow the obstacle at {frontier.contact} further ({status})",
        claims=(ObstacleClaim(frontier.contact, True),),
    )


def _move(turn: TurnInput, path: list[Offset], frontier: Frontier | None) -> Decision:
    """Take the first move of ``path``; after a frontier exploration, name the side and shrink."""
    nxt = path[1]
    d = direction_between(turn.position, nxt)
    name = DIRECTION_NAMES[d] if d is not None else "?"
    planned = (
        f"{len(path) - 1} moves to the goal" if path[-1] == turn.goal else f"the first {len(path) - 1} moves planned"
    )
    rationale = f"fast thinking: move {name} to {nxt}, {planned} on what has been shown"
    side = None
    ahead = tuple(path[2 : 2 + turn.lookahead])
    request = WindowRequest(1, DISC, reason="open space", plan=ahead)
    if frontier is not None:
        side = chosen_side(frontier, path)
        ends = ", ".join(
            f"{t.direction}: {t.status}{'' if t.boundary is None else f' at {t.boundary}'}" for t in frontier.traces
        )
        rationale = f"side choice: go {side} round the obstacle at {frontier.contact} ({ends}); " + rationale
        request = WindowRequest(1, DISC, reason=f"side chosen ({side}); back to the open-space window", plan=ahead)
    claims = (ObstacleClaim(nxt, False),)
    return Decision((nxt,), request, rationale, claims=claims, side=side)


def looked_along(window: ObservationWindow, want: tuple[Offset, ...]) -> bool:
    """True when ``window`` showed the planned cells ``want`` in order, as far as the sensors know them.

    That is: its look-ahead is a prefix of ``want`` that covers all of it, or stops at a cell the
    sensors have not seen (beyond which nothing is known). A blocked cell on the plan never passes:
    the plan computed with it avoids it.
    """
    shown = window.lookahead
    n = min(len(shown), len(want))
    if shown[:n] != want[:n]:
        return False
    return n == len(want) or (n > 0 and window.state(shown[-1]) == UNKNOWN)


def chosen_side(frontier: Frontier, path: list[Offset]) -> str:
    """The trace the path follows most (``positive`` on a tie), or ``neither`` when it follows none."""
    on_path = set(path)
    shared, side = max((len(on_path.intersection(t.cells)), t.direction) for t in reversed(frontier.traces))
    return side if shared > 0 else "neither"
