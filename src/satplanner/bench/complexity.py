"""Section IV-D's search-space complexity analysis, measured.

Two families of idealised environments, as in the paper:

* **sparse** — open square maps with sparse discrete obstacles (density ``density``),
  start and goal ``L`` apart, for growing ``L`` (about 10 to 420 moves). Two headings:
  ``axis``, along a hex axis (E), where the Euclidean heuristic of Eq. 2 is exact in
  open space (the paper's "ideal case"), and ``30deg``, between two hex axes, where the
  Euclidean distance underestimates the hex distance by up to 2/√3 and A* must widen
  its search (the paper's worst case). The paper claims Θ(L) for SATPlanner against
  Θ(L)…Θ(L²) for A* (Eqs. 3–5).
* **wall** — one continuous wall, ``w`` cells thick and ``h`` cells long (``h = aspect·w``),
  across the straight line from start to goal, on an otherwise empty map; ``w`` and ``h``
  grow together. The paper claims Θ(h+w) for SATPlanner against Θ(h·w) for A* (Eqs. 6–7);
  with ``h ∝ w`` that is an exponent of 1/2 against 1 in ``h·w``.

For each planner we fit ``log S = log c + p·log x`` by least squares (``x`` = optimal path
length L on the sparse maps, h·w for the wall) and report p with its 95% confidence interval (Student's t on the slope).
The x-axis is the problem's optimal length (BFS), the same for every planner.

numpy and the planners are imported inside the functions that use them, so the command line can show
the experiment's defaults (:data:`SPARSE_LENGTHS`, :data:`WALL_WIDTHS`) in its help without them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from satplanner.bench.specs import PlannerSpec
    from satplanner.planners.base import Problem
    from satplanner.world.hexgrid import Offset

SPARSE_LENGTHS: tuple[int, ...] = (10, 16, 25, 40, 64, 100, 160, 250, 420)
WALL_WIDTHS: tuple[int, ...] = (2, 3, 4, 6, 8, 11, 16, 22)


@dataclass(frozen=True)
class Environment:
    """One generated problem of the experiment, with its size measures."""

    scenario: str
    """``sparse-axis``, ``sparse-30deg`` or ``wall``."""
    problem: Problem
    optimal_length: int
    h: int = 0
    w: int = 0
    seed: int = 0


@dataclass(frozen=True)
class Measurement:
    """A planner's result on one environment."""

    scenario: str
    planner: str
    optimal_length: int
    h: int
    w: int
    seed: int
    success: bool
    path_length: int | None
    search_space: int | None
    wall_time_s: float


@dataclass(frozen=True)
class PowerFit:
    """``S ≈ c · x^p`` fitted in log–log space, with the 95% CI of the exponent."""

    scenario: str
    planner: str
    against: str
    """``L`` (optimal path length) or ``h*w``."""
    exponent: float
    low: float
    high: float
    prefactor: float
    r2: float
    n: int

    def to_dict(self) -> dict[str, object]:
        """JSON-ready fields."""
        return asdict(self)


def sparse_environment(length: int, heading: str, density: float, seed: int) -> Environment:
    """An open map with sparse obstacles, start and goal ``length`` moves apart (obstacle-free distance).

    ``heading="axis"`` puts the goal due east; ``"30deg"`` puts it 30° off the E axis
    (``length/2`` moves NE then ``length/2`` E), the worst case of the Euclidean heuristic.
    A margin of ``length/2 + 5`` cells surrounds start and goal, room for A*'s search to spread.
    """
    import numpy as np

    from satplanner.planners.base import Problem
    from satplanner.world.graphsearch import bfs_distances
    from satplanner.world.hexmap import HexMap

    margin = length // 2 + 5
    if heading == "axis":
        dx, dy = length, 0
    elif heading == "30deg":
        k = length // 2
        dx, dy = (3 * k) // 2, -k  # k moves NE then k moves E, in odd-r offset (start row even)
    else:
        raise ValueError(f"unknown heading {heading!r}")
    width, height = abs(dx) + 2 * margin + 1, abs(dy) + 2 * margin + 1
    height += height & 1
    start: Offset = (margin, height - 1 - margin if dy else height // 2)
    start = (start[0], start[1] - (start[1] & 1))  # an even row, so the 30deg offsets above are exact
    goal: Offset = (start[0] + dx, start[1] + dy)
    rng = np.random.default_rng((seed, length, 0 if heading == "axis" else 1))
    for _ in range(100):
        grid = rng.random((height, width)) < density
        for x, y in (start, goal):
            grid[y, x] = False
        hexmap = HexMap(grid, f"sparse-{heading}-{length}-{seed}")
        dist = int(bfs_distances(hexmap, start)[goal[1], goal[0]])
        if dist >= 0:
            return Environment(f"sparse-{heading}", Problem(hexmap, start, goal, seed), dist, seed=seed)
    raise RuntimeError("could not draw a connected sparse map")


def wall_environment(w: int, aspect: int = 3) -> Environment:
    """A ``w``-thick, ``h = aspect·w``-long wall across the start–goal line on an empty map.

    Start and goal sit ``h/2 + 3`` cells in front of and behind the wall, on its centre row;
    the map leaves ``h/2 + 6`` free rows above and below the wall for the detour.
    """
    import numpy as np

    from satplanner.planners.base import Problem
    from satplanner.world.graphsearch import bfs_distances
    from satplanner.world.hexmap import HexMap

    h = aspect * w
    gap = h // 2 + 3
    margin = h // 2 + 6
    width = 2 * gap + w + 2 * 3
    height = h + 2 * margin
    height += height & 1
    grid = np.zeros((height, width), dtype=bool)
    top = (height - h) // 2
    x0 = 3 + gap
    grid[top : top + h, x0 : x0 + w] = True
    row = top + h // 2
    start, goal = (3, row), (x0 + w + gap - 1, row)
    hexmap = HexMap(grid, f"wall-{w}x{h}")
    dist = int(bfs_distances(hexmap, start)[goal[1], goal[0]])
    return Environment("wall", Problem(hexmap, start, goal), dist, h=h, w=w)


def environments(
    lengths: tuple[int, ...] = SPARSE_LENGTHS,
    widths: tuple[int, ...] = WALL_WIDTHS,
    seeds: int = 3,
    density: float = 0.05,
    aspect: int = 3,
) -> list[Environment]:
    """Every environment of the experiment: sparse maps (both headings, ``seeds`` each) and walls."""
    envs = [
        sparse_environment(length, heading, density, seed)
        for heading in ("axis", "30deg")
        for length in lengths
        for seed in range(seeds)
    ]
    return envs + [wall_environment(w, aspect) for w in widths]


def measure(
    specs: list[PlannerSpec], envs: list[Environment], on_step: Callable[[], None] | None = None
) -> list[Measurement]:
    """Run every spec on every environment (in process; one warm-up solve per planner first)."""
    out = []
    for spec in specs:
        planner = spec.build()
        planner.plan(envs[0].problem)
        for env in envs:
            r = planner.plan(env.problem)
            out.append(
                Measurement(
                    env.scenario,
                    spec.label,
                    env.optimal_length,
                    env.h,
                    env.w,
                    env.seed,
                    r.success,
                    r.path_length,
                    r.search_space,
                    r.wall_time_s,
                )
            )
            if on_step:
                on_step()
    return out


def fit_power(xs: list[float], ys: list[float]) -> tuple[float, float, float, float, float]:
    """Least-squares fit of ``log y = a + p log x``: (p, p_low, p_high, e^a, r²) with a 95% CI on p."""
    import numpy as np

    lx, ly = np.log(np.asarray(xs, float)), np.log(np.asarray(ys, float))
    from scipy import stats  # deferred: scipy.stats costs ~1 s of import time for every CLI call

    res = stats.linregress(lx, ly)
    half = float(stats.t.ppf(0.975, len(xs) - 2)) * float(res.stderr) if len(xs) > 2 else math.inf
    return float(res.slope), float(res.slope) - half, float(res.slope) + half, math.exp(res.intercept), res.rvalue**2


def fits(measurements: list[Measurement]) -> list[PowerFit]:
    """Exponents per (scenario, planner): sparse maps against L, the wall against h·w.

    With ``h ∝ w``, Θ(h+w) is an exponent of 1/2 in h·w and Θ(h·w) an exponent of 1, so one
    fit separates the paper's two claims (a fit against h+w would only double the exponent).
    """
    groups: dict[tuple[str, str], list[Measurement]] = {}
    for m in measurements:
        if m.success and m.search_space:
            groups.setdefault((m.scenario, m.planner), []).append(m)
    out = []
    for (scenario, planner), ms in groups.items():
        if len(ms) < 3:
            continue
        against = "h*w" if scenario == "wall" else "L"
        xs = [float(m.h * m.w) if scenario == "wall" else float(m.optimal_length) for m in ms]
        p, lo, hi, c, r2 = fit_power(xs, [float(m.search_space or 0) for m in ms])
        out.append(PowerFit(scenario, planner, against, p, lo, hi, c, r2, len(ms)))
    return out


CLAIMS: dict[tuple[str, str], dict[str, tuple[str, float, float]]] = {
    ("sparse-axis", "L"): {"satplanner": ("Θ(L): p = 1", 1, 1), "astar": ("Θ(L)…Θ(L²): 1 ≤ p ≤ 2", 1, 2)},
    ("sparse-30deg", "L"): {"satplanner": ("Θ(L): p = 1", 1, 1), "astar": ("Θ(L)…Θ(L²): 1 ≤ p ≤ 2", 1, 2)},
    ("wall", "h*w"): {"satplanner": ("Θ(h+w): p = 1/2", 0.5, 0.5), "astar": ("Θ(h·w): p = 1", 1, 1)},
}
"""The paper's claim each fit tests, by planner (A* variants share A*'s claim): text and exponent range."""

TOLERANCE = 0.1
"""How far (in exponent) a fit's 95% CI may sit from the claimed range and still count as agreeing."""


def _claim(fit: PowerFit) -> tuple[str, float, float] | None:
    name = fit.planner.split(":", 1)[0]
    key = "astar" if name.startswith("astar") else name
    return CLAIMS.get((fit.scenario, fit.against), {}).get(key)


def claim_for(fit: PowerFit) -> str:
    """The paper's claim that a fit tests, or "" when the paper makes none for that planner."""
    claim = _claim(fit)
    return claim[0] if claim else ""


def verdict(fit: PowerFit) -> str:
    """``agrees`` when the exponent's 95% CI comes within :data:`TOLERANCE` of the claimed range, else
    ``differs``; "" without a claim."""
    claim = _claim(fit)
    if claim is None:
        return ""
    _, low, high = claim
    return "agrees" if fit.low <= high + TOLERANCE and fit.high >= low - TOLERANCE else "differs"
