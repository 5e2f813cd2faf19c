"""The unknown-map planners' speed targets, each measured beside the previous code in the same run.

* D* Lite, compiled, against the plain-Python search it replaced (``dstar-lite:reference=true``, the same
  decisions): CPU per trial on the default set's first trials and on a 512² map with a wall across it
  (:func:`~satplanner.world.hardmaps.far_gap_wall`), and a 12-move query on the scale experiment's 1024² random
  map against the same on its 128² one.
* SATPlanner (``rule``): CPU per move of the scale experiment's 1,500-move trial against its 100-move trial
  (1024² random map, from the corner; warm, same process), with the plan horizon and without it
  (``plan_horizon=0``, every re-plan to the goal as before); and the peak memory (``tracemalloc``) of its first
  trial on a 1024² map.

Times are CPU seconds of this process (``time.process_time``), interleaved rounds, medians: on a loaded machine
ratios hold better than absolute times, but a busy core still slows one round more than another.
"""

from __future__ import annotations

import statistics
import time
import tracemalloc
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import numpy as np

from satplanner.bench.scale import make_map, pair_at
from satplanner.planners.base import Planner, Problem
from satplanner.planners.registry import make_planner
from satplanner.world.dataset import ensure_default_dataset
from satplanner.world.hardmaps import far_gap_wall
from satplanner.world.hexmap import HexMap
from satplanner.world.scenario import load_trials

DSTAR, DSTAR_REFERENCE = "dstar-lite", "dstar-lite:reference=true"
SATPLANNER, SATPLANNER_FULL_REPLAN = "satplanner", "satplanner:reasoner=rule(plan_horizon=0)"


@dataclass(frozen=True)
class Figure:
    """One target: what was measured, the previous code's figure on the same work, and the bound it must meet."""

    name: str
    value: float
    previous: float | None
    unit: str
    bound: float
    at_most: bool
    """True: ``value`` must be at most ``bound``; False: at least."""

    @property
    def met(self) -> bool:
        return self.value <= self.bound if self.at_most else self.value >= self.bound


def measure(trials: int = 200, rounds: int = 3, progress: Callable[[str], None] = lambda _: None) -> list[Figure]:
    """Every target's figure (module docstring); ``trials`` of the default set, ``rounds`` interleaved rounds."""
    progress("satplanner: first trial on a 1024² map, tracemalloc")
    big = make_map("random", 1024, 0)
    figures = [_first_trial_memory(big)]
    progress(f"dstar-lite: {trials} default trials, {rounds} rounds")
    default = [Problem(t.hexmap, t.start, t.goal) for scen in ensure_default_dataset() for t in load_trials(scen)]
    figures.append(_ratio("D* Lite, CPU per default trial: previous / compiled", default[:trials], rounds))
    progress("dstar-lite: a wall across a 512² map")
    wall = far_gap_wall(512, 512)
    figures.append(_ratio("D* Lite, CPU on a 512² map with a wall across: previous / compiled",
                          [Problem(wall.hexmap, wall.start, wall.goal)], 1))  # fmt: skip
    progress("dstar-lite: 12-move queries on 128² and 1024²")
    figures.append(_area_ratio(big, rounds))
    progress("satplanner: 100- and 1,500-move trials on 1024²")
    figures.append(_per_move_ratio(big, rounds))
    return figures


def _cpu(planner: Planner, problems: list[Problem]) -> float:
    """CPU seconds ``planner`` takes to solve ``problems``, one after the other."""
    t0 = time.process_time()
    for problem in problems:
        planner.plan(problem)
    return time.process_time() - t0


def _warm(spec: str) -> Planner:
    """``spec``'s planner with its compiled code loaded (one tiny trial solved)."""
    planner = make_planner(spec)
    planner.plan(Problem(HexMap(np.zeros((8, 8), dtype=bool)), (1, 1), (6, 6)))
    return planner


def _interleaved(runs: list[Callable[[], float]], rounds: int) -> list[float]:
    """The median of each run's CPU seconds over ``rounds`` rounds, the runs interleaved within a round."""
    times: list[list[float]] = [[] for _ in runs]
    for _ in range(rounds):
        for i, run in enumerate(runs):
            times[i].append(run())
    return [statistics.median(t) for t in times]


def _ratio(name: str, problems: list[Problem], rounds: int) -> Figure:
    """The previous D* Lite's CPU on ``problems`` over the compiled one's (interleaved medians)."""
    planners = [_warm(s) for s in (DSTAR, DSTAR_REFERENCE)]
    compiled, previous = _interleaved([partial(_cpu, p, problems) for p in planners], rounds)
    n = len(problems)
    return Figure(name, previous / compiled, None, f"× ({1000 * previous / n:.2f} → {1000 * compiled / n:.2f} ms)",
                  5.0, at_most=False)  # fmt: skip


def _area_ratio(big: HexMap, rounds: int) -> Figure:
    """D* Lite's 12-move query on the 1024² map over the same on the 128² map (medians of ``5 * rounds`` runs)."""
    small = make_map("random", 128, 0)
    queries = [Problem(m, *pair_at(m, 12)[:2]) for m in (small, big)]
    ratios = []
    for spec in (DSTAR, DSTAR_REFERENCE):
        planner = _warm(spec)
        t_small, t_big = _interleaved([partial(_cpu, planner, [q]) for q in queries], 5 * rounds)
        ratios.append((t_big / t_small, t_small, t_big))
    (ratio, t_small, t_big), previous = ratios[0], ratios[1][0]
    return Figure("D* Lite, 12-move query: CPU on 1024² / on 128²", ratio, previous,
                  f"× ({1000 * t_small:.2f} → {1000 * t_big:.2f} ms)", 1.5, at_most=True)  # fmt: skip


def _per_move_ratio(big: HexMap, rounds: int) -> Figure:
    """SATPlanner's CPU per move at 1,500 optimal moves over that at 100 (the horizon's and the full re-plan's)."""
    pairs = [Problem(big, *pair_at(big, length, corner=True)[:2]) for length in (100, 1500)]
    ratios = []
    for spec in (SATPLANNER, SATPLANNER_FULL_REPLAN):
        planner = _warm(spec)
        moves = [planner.plan(p).details["moves"] for p in pairs]  # warm on the map, and the moves made
        short, long = _interleaved([partial(_cpu, planner, [p]) for p in pairs], rounds)
        short, long = short / moves[0], long / moves[1]
        ratios.append((long / short, short, long))
    (ratio, short, long), previous = ratios[0], ratios[1][0]
    return Figure("SATPlanner, CPU per move: 1,500-move trial / 100-move trial", ratio, previous,
                  f"× ({1000 * short:.3f} → {1000 * long:.3f} ms/move)", 1.3, at_most=True)  # fmt: skip


def _first_trial_memory(big: HexMap) -> Figure:
    """Peak traced memory of SATPlanner's first trial on ``big`` (a 15-move pair), its compiled code loaded."""
    planner = _warm(SATPLANNER)
    problem = Problem(big, *pair_at(big, 15)[:2])
    tracemalloc.start()
    planner.plan(problem)
    peak = tracemalloc.get_traced_memory()[1] / 1e6
    tracemalloc.stop()
    return Figure("SATPlanner, first trial on a 1024² map: peak traced memory", peak, None, "MB", 16.0, at_most=True)
