"""The paper's evaluation metrics (Section V-A), computed the same way for every planner.

* **Success rate** — fraction of trials in which a valid path was found (a returned path
  that fails :func:`satplanner.world.pathcheck.path_problem` counts as a failure).
* **Path length** — mean number of moves over the successful trials.
* **Search space** — mean over the successful trials of what the planner explored:
  - graph search (A*, Dijkstra): expanded nodes, i.e. the closed set;
  - D* Lite: vertex expansions summed over the initial search and every repair;
  - RRT*: vertices in OMPL's planner data; BIT*: the samples it drew plus start and goal
    (its graph before pruning; see :mod:`satplanner.planners.bitstar` for why);
  - SATPlanner: distinct cells put in front of the reasoner (the union of all
    observation windows); the RL agent: distinct cells its LiDAR observed;
  - DWA, APF: not applicable (None), as in the paper.
* **Weighted search space** — mean search space × mean path length. This reproduces
  Table I's arithmetic (e.g. A*: 101.33 × 25.97 ≈ 2631), not a per-trial product.

For an honest comparison we also report each planner's mean path length on the trials
that *all* compared planners solved (``common_path_length``), a 95% confidence interval
for every mean (Student's t) and for the success rate (Wilson score), and the mean wall
time per trial.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from statistics import NormalDist
from typing import Any

from satplanner.failure import FailureKind


@dataclass(frozen=True)
class TrialRecord:
    """One planner's outcome on one trial: what the metrics need."""

    planner: str
    trial_id: str
    success: bool
    path_length: int | None
    search_space: int | None
    wall_time_s: float
    failure_kind: FailureKind | None = None
    """Why a failed trial failed (None for a success; a failure without one counts as ``unknown``)."""


@dataclass(frozen=True)
class MeanCI:
    """A sample mean with its 95% confidence interval (Student's t)."""

    mean: float
    low: float
    high: float
    n: int

    @classmethod
    def of(cls, values: Sequence[float]) -> MeanCI | None:
        """Mean and 95% CI of ``values``; None when there are none."""
        n = len(values)
        if n == 0:
            return None
        mean = math.fsum(values) / n
        if n == 1:
            return cls(mean, mean, mean, 1)
        var = math.fsum((v - mean) ** 2 for v in values) / (n - 1)
        half = student_t_quantile(0.975, n - 1) * math.sqrt(var / n)
        return cls(mean, mean - half, mean + half, n)


def student_t_quantile(p: float, df: int) -> float:
    """The ``p``-quantile (``0.5 <= p < 1``) of Student's t distribution with ``df`` (a whole number) degrees
    of freedom, within a relative 1e-12 (tests check it against ``scipy.stats.t.ppf``).

    Written out rather than taken from scipy: ``scipy.stats`` costs about 0.25 s of CPU to import, more than
    a whole ``satplanner bench`` run of a fast planner spends on its trials, all for one number per mean.
    (Measured again with scipy 1.17: importing ``scipy.stats`` costs 5 to 7 times what numpy's import does,
    1.3-1.9 s against 0.25 s of CPU at a load average of 11, and ``scipy.special``, whose ``stdtrit`` would do,
    2.5 times; the command around one trial, ``bench --limit 1``, costs 0.37-0.50 s in all.)
    From :data:`T_SERIES_DF` degrees of freedom on, the Cornish-Fisher expansion of ``t`` in the normal
    quantile (Abramowitz & Stegun 26.7.5, four terms) is within 3e-14 of it. Below, the central
    probability ``P(|T| <= t)`` is a finite sum (A&S 26.7.3-4: positive terms, no cancellation) solved for
    ``t`` by Newton's method from the expansion: the sum is concave in ``t >= 0``, so the iterates rise
    monotonically to the root.
    """
    if not 0.5 <= p < 1 or df < 1:
        raise ValueError(f"need 0.5 <= p < 1 and df >= 1, got p={p}, df={df}")
    z = NormalDist().inv_cdf(p)
    z2 = z * z
    t = z * (
        1
        + (z2 + 1) / (4 * df)
        + ((5 * z2 + 16) * z2 + 3) / (96 * df**2)
        + (((3 * z2 + 19) * z2 + 17) * z2 - 15) / (384 * df**3)
        + ((((79 * z2 + 776) * z2 + 1482) * z2 - 1920) * z2 - 945) / (92160 * df**4)
    )
    if df >= T_SERIES_DF:
        return t
    t = min(t, z)  # below the root (the expansion overshoots for few degrees of freedom)
    target = 2 * p - 1
    log_norm = math.lgamma((df + 1) / 2) - math.lgamma(df / 2) - 0.5 * math.log(df * math.pi)
    for _ in range(100):
        density = math.exp(log_norm - (df + 1) / 2 * math.log1p(t * t / df))
        step = (target - _t_central(t, df)) / (2 * density)
        if step <= 4e-16 * t:  # converged: what is left is the sum's rounding
            break
        t += step
    return t


T_SERIES_DF = 1000
"""Degrees of freedom from which :func:`student_t_quantile` uses the Cornish-Fisher expansion."""


def _t_central(t: float, df: int) -> float:
    """``P(|T| <= t)`` for Student's t with whole ``df`` (Abramowitz & Stegun 26.7.3 and 26.7.4), ``t >= 0``."""
    theta = math.atan(t / math.sqrt(df))
    c2 = math.cos(theta) ** 2
    total = term = 1.0
    for k in range(2 + df % 2, df, 2):
        term *= c2 * (k - 1) / k
        total += term
    if df % 2 == 0:
        return math.sin(theta) * total
    if df == 1:
        return 2 * theta / math.pi
    return 2 / math.pi * (theta + math.sin(theta) * math.cos(theta) * total)


def wilson_interval(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """95% Wilson score interval of a success proportion; ``(0, 0)`` without trials.

    Written out for the reason :func:`student_t_quantile` is (scipy's is ``binomtest(k, n).proportion_ci(method=
    "wilson")``, in ``scipy.stats``); the tests check it against scipy's to 1e-12. The bounds are clamped to
    ``[0, 1]``, which rounding can leave by 2e-16 at ``0`` or ``n`` successes.
    """
    if n == 0:
        return 0.0, 0.0
    p = successes / n
    denom = 1 + z * z / n
    mid = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, mid - half), min(1.0, mid + half)


@dataclass
class PlannerMetrics:
    """Table I's row for one planner, with confidence intervals and extras."""

    planner: str
    trials: int
    successes: int
    success_rate: float
    success_ci: tuple[float, float]
    path_length: MeanCI | None
    search_space: MeanCI | None
    weighted_search_space: float | None
    common_path_length: MeanCI | None
    wall_time_s: MeanCI | None
    failure_kinds: dict[str, int] = field(default_factory=dict)
    """Failed trials counted by :class:`~satplanner.failure.FailureKind` value, sorted by kind."""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready row: headline numbers as plain floats, intervals alongside."""

        def mean(m: MeanCI | None) -> float | None:
            return None if m is None else m.mean

        def ci(m: MeanCI | None) -> list[float] | None:
            return None if m is None else [m.low, m.high]

        return {
            "planner": self.planner,
            "trials": self.trials,
            "successes": self.successes,
            "success_rate": self.success_rate,
            "success_rate_ci95": list(self.success_ci),
            "path_length": mean(self.path_length),
            "path_length_ci95": ci(self.path_length),
            "search_space": mean(self.search_space),
            "search_space_ci95": ci(self.search_space),
            "weighted_search_space": self.weighted_search_space,
            "common_path_length": mean(self.common_path_length),
            "common_trials": None if self.common_path_length is None else self.common_path_length.n,
            "wall_time_s": mean(self.wall_time_s),
            "failure_kinds": dict(self.failure_kinds),
        }


def summarize(records: Iterable[TrialRecord]) -> list[PlannerMetrics]:
    """Per-planner metrics, planners in first-seen order; common-success over all planners given."""
    by_planner: dict[str, list[TrialRecord]] = {}
    for r in records:
        by_planner.setdefault(r.planner, []).append(r)
    solved = [{r.trial_id for r in rs if r.success} for rs in by_planner.values()]
    common = set.intersection(*solved) if solved else set()
    return [_row(name, rs, common) for name, rs in by_planner.items()]


def _row(name: str, rs: list[TrialRecord], common: set[str]) -> PlannerMetrics:
    ok = [r for r in rs if r.success]
    lengths = [float(r.path_length) for r in ok if r.path_length is not None]
    spaces = [float(r.search_space) for r in ok if r.search_space is not None]
    path_ci, space_ci = MeanCI.of(lengths), MeanCI.of(spaces)
    weighted = path_ci.mean * space_ci.mean if path_ci and space_ci else None
    common_ci = MeanCI.of([float(r.path_length) for r in ok if r.trial_id in common and r.path_length is not None])
    kinds = Counter((r.failure_kind or FailureKind.UNKNOWN).value for r in rs if not r.success)
    return PlannerMetrics(
        planner=name,
        trials=len(rs),
        successes=len(ok),
        success_rate=len(ok) / len(rs) if rs else 0.0,
        success_ci=wilson_interval(len(ok), len(rs)),
        path_length=path_ci,
        search_space=space_ci,
        weighted_search_space=weighted,
        common_path_length=common_ci,
        wall_time_s=MeanCI.of([r.wall_time_s for r in rs]),
        failure_kinds=dict(sorted(kinds.items())),
    )


def as_dicts(rows: list[PlannerMetrics]) -> list[dict[str, Any]]:
    """JSON-ready list (the output of ``satplanner bench --json``)."""
    return [row.to_dict() for row in rows]


__all__ = ["MeanCI", "PlannerMetrics", "TrialRecord", "as_dicts", "summarize", "wilson_interval"]
