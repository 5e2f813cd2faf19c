"""Metrics as the paper defines them (Section V-A)."""

from __future__ import annotations

import math

import pytest

from satplanner.bench.metrics import MeanCI, TrialRecord, student_t_quantile, summarize, wilson_interval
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
    assert ci is not None and ci.low < 2.5 < ci.high
    assert ci.high - 2.5 == pytest.approx(3.182446 * math.sqrt(1.6666667 / 4), rel=1e-5)
    lo, hi = wilson_interval(1000, 1000)
    assert hi == 1.0 and 0.99 < lo < 1.0
    assert MeanCI.of([]) is None


@pytest.mark.parametrize("p", [0.5, 0.6, 0.9, 0.975, 0.995, 0.9995])
def test_the_t_quantile_is_scipys(p: float) -> None:
    """The hand-written Student's t quantile against scipy's, over the sum's range, its switch and the series."""
    stats = pytest.importorskip("scipy.stats")
    for df in [*range(1, 1100), 1999, 5000, 20_000, 10**5, 10**7]:
        ours, theirs = student_t_quantile(p, df), float(stats.t.ppf(p, df))
        assert ours == pytest.approx(theirs, rel=1e-12, abs=1e-15), df


def test_the_t_quantile_refuses_what_it_does_not_compute() -> None:
    for p, df in [(0.4, 3), (1.0, 3), (0.975, 0)]:
        with pytest.raises(ValueError):
            student_t_quantile(p, df)
