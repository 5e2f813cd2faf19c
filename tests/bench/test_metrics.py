"""Metrics as the paper defines them (Section V-A)."""

from __future__ import annotations

import dataclasses
import math

import pytest

from satplanner.bench.metrics import (
    T_SERIES_DF,
    MeanCI,
    TrialRecord,
    student_t_quantile,
    summarize,
    wilson_interval,
)
from satplanner.bench.paper import TABLE_I
from satplanner.failure import FailureKind


def rec(planner: str, trial: str, ok: bool, length: int | None = None, space: int | None = None) -> TrialRecord:
    return TrialRecord(
        planner, trial, ok, length if ok else None, space if ok else None, 0.01, None if ok else FailureKind.STUCK
    )


def test_weighted_search_space_is_the_product_of_means() -> None:
    rows = summarize([rec("a", "1", True, 10, 100), rec("a", "2", True, 30, 50), rec("a", "3", False)])
    (a,) = rows
    assert a.success_rate == pytest.approx(2 / 3)
    assert a.path_length is not None and a.path_length.mean == 20
    assert a.search_space is not None and a.search_space.mean == 75
    assert a.weighted_search_space == pytest.approx(20 * 75)  # not mean(10*100, 30*50) = 1250
    assert a.failure_kinds == {"stuck": 1}


def test_the_papers_weighted_search_spaces_are_the_product_of_their_means() -> None:
    """Our definition of Weighted SS reproduces every one of the paper's Table I values from its own means."""
    rows = [r for r in TABLE_I.values() if r.weighted_search_space is not None]
    assert len(rows) >= 2
    for r in rows:
        assert r.path_length is not None and r.search_space is not None
        assert r.weighted_search_space == pytest.approx(r.path_length * r.search_space, rel=2e-3), r.method


def test_common_success_uses_trials_all_planners_solved() -> None:
    rows = summarize(
        [rec("a", "1", True, 10, 1), rec("a", "2", True, 20, 1), rec("b", "1", True, 12, None), rec("b", "2", False)]
    )
    a, b = rows
    assert a.common_path_length is not None and a.common_path_length.mean == 10 and a.common_path_length.n == 1
    assert b.common_path_length is not None and b.common_path_length.mean == 12
    assert b.search_space is None and b.weighted_search_space is None  # not applicable stays None
    assert a.to_dict()["common_trials"] == 1


def test_confidence_intervals() -> None:
    ci = MeanCI.of([1.0, 2.0, 3.0, 4.0])
    assert ci is not None and ci.low < 2.5 < ci.high and ci.n == 4
    assert ci.high - 2.5 == pytest.approx(3.182446 * math.sqrt(1.6666667 / 4), rel=1e-5)
    assert 2.5 - ci.low == pytest.approx(ci.high - 2.5)
    lo, hi = wilson_interval(1000, 1000)
    assert hi == 1.0 and 0.99 < lo < 1.0
    assert MeanCI.of([]) is None
    assert MeanCI.of([3.0]) == MeanCI(3.0, 3.0, 3.0, 1)  # one value: no spread to estimate


def test_the_wilson_interval_of_reference_proportions() -> None:
    assert wilson_interval(5, 10) == pytest.approx((0.236593, 0.763407), abs=1e-6)
    assert wilson_interval(0, 10) == (0.0, pytest.approx(0.277533, abs=1e-6))
    assert wilson_interval(0, 0) == (0.0, 0.0)  # no trials: no proportion, an empty interval
    for n in range(1, 200):  # the bounds stay in [0, 1] where rounding would push them past it
        assert wilson_interval(n, n)[1] <= 1.0 and wilson_interval(0, n)[0] >= 0.0
    assert wilson_interval(16, 16)[1] == 1.0  # 1 + 2e-16 before the clamp


def test_the_wilson_interval_is_scipys() -> None:
    """The hand-written Wilson score interval against scipy's, for every count of a few trial numbers."""
    stats = pytest.importorskip("scipy.stats")
    for n in (1, 2, 3, 10, 16, 101, 1000):
        for k in sorted({*range(0, n + 1, max(1, n // 8)), n}):
            theirs = stats.binomtest(k, n).proportion_ci(method="wilson")
            assert wilson_interval(k, n) == pytest.approx((theirs.low, theirs.high), rel=1e-12, abs=1e-15), (k, n)


def test_the_summary_interval_and_wall_time_are_over_every_trial() -> None:
    """The success interval counts every trial, and the wall time averages failures too (they take time)."""
    records = [rec("a", str(i), i < 3, 10 + i, 100) for i in range(7)]
    records = [dataclasses.replace(r, wall_time_s=1.0 if r.success else 5.0) for r in records]
    (a,) = summarize(records)
    assert (a.trials, a.successes, a.success_rate) == (7, 3, 3 / 7)
    assert a.success_ci == wilson_interval(3, 7)
    assert a.wall_time_s == MeanCI.of([1.0] * 3 + [5.0] * 4)


def test_every_field_of_the_json_row() -> None:
    records = [rec("a", "1", True, 10, 100), rec("a", "2", True, 14, 40), rec("a", "3", False), rec("b", "1", True, 9)]
    a = summarize(records)[0]
    lengths, spaces = MeanCI.of([10.0, 14.0]), MeanCI.of([100.0, 40.0])
    assert lengths is not None and spaces is not None
    assert a.to_dict() == {
        "planner": "a",
        "trials": 3,
        "successes": 2,
        "success_rate": 2 / 3,
        "success_rate_ci95": list(wilson_interval(2, 3)),
        "path_length": 12.0,
        "path_length_ci95": [lengths.low, lengths.high],
        "search_space": 70.0,
        "search_space_ci95": [spaces.low, spaces.high],
        "weighted_search_space": 12.0 * 70.0,
        "common_path_length": 10.0,
        "common_trials": 1,
        "wall_time_s": pytest.approx(0.01),
        "failure_kinds": {"stuck": 1},
    }
    assert summarize([]) == []


def test_the_json_row_leaves_what_does_not_apply_empty() -> None:
    """No search space (a real-time planner), no trial solved by all, no success at all: those fields are None."""
    no_space, failed = (row.to_dict() for row in summarize([rec("b", "1", True, 9), rec("c", "1", False)]))
    for key in ("search_space", "search_space_ci95", "weighted_search_space", "common_trials"):
        assert no_space[key] is None, key
    for key in ("path_length", "path_length_ci95", "common_path_length", "common_trials"):
        assert failed[key] is None, key
    assert failed["success_rate_ci95"] == list(wilson_interval(0, 1)) and failed["failure_kinds"] == {"stuck": 1}


@pytest.mark.parametrize("p", [0.5, 0.6, 0.9, 0.975, 0.995, 0.9995])
def test_the_t_quantile_is_scipys(p: float) -> None:
    """The hand-written Student's t quantile against scipy's, over the sum's range, its switch and the series."""
    stats = pytest.importorskip("scipy.stats")
    dfs = [*range(1, 1100), 1999, 5000, 20_000, 10**5, 10**7]
    for df, theirs in zip(dfs, stats.t.ppf(p, dfs), strict=True):  # scipy's in one call: a third of the time
        assert student_t_quantile(p, df) == pytest.approx(float(theirs), rel=1e-12, abs=1e-15), df
        if df >= T_SERIES_DF:  # the series' own error is below 3e-14: every one of its terms shows
            assert student_t_quantile(p, df) == pytest.approx(float(theirs), rel=5e-14, abs=1e-15), df


def test_the_t_quantile_refuses_what_it_does_not_compute() -> None:
    for p, df in [(0.4, 3), (1.0, 3), (1.5, 3), (0.975, 0)]:
        with pytest.raises(ValueError, match=rf"need 0.5 <= p < 1 and df >= 1, got p={p}, df={df}"):
            student_t_quantile(p, df)
