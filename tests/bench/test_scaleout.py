"""Amdahl's projection of ``experiment scaleout`` from measured terms."""

from __future__ import annotations

import pytest

from satplanner.bench.scaleout import Terms, projection, stops_paying


def terms(overhead_s: float = 0.0) -> Terms:
    return Terms(trials=100, units=10, work_s=9.0, serial_s=0.5, startup_s=0.5, tasks=4, overhead_s={"x": overhead_s})


def test_the_speed_up_is_bounded_by_the_serial_part() -> None:
    rows = projection(terms(), "x", workers=(1, 2, 10_000))
    assert [r["speedup"] for r in rows[:2]] == [1.0, pytest.approx(10.0 / 5.5)]
    assert rows[-1]["speedup"] == pytest.approx(10.0, rel=1e-3)  # T(1) / (serial + start-up)
    assert terms().serial_fraction == pytest.approx(0.1)


def test_dispatch_counts_per_task_and_one_unit_per_task_costs_more() -> None:
    sized, per_unit = projection(terms(0.1), "x", (2,)), projection(terms(0.1), "x", (2,), unit_tasks=True)
    assert sized[0]["seconds"] == pytest.approx(1.0 + (9.0 + 4 * 0.1) / 2)
    assert per_unit[0]["seconds"] == pytest.approx(1.0 + (9.0 + 10 * 0.1) / 2)


def test_more_workers_stop_paying_where_efficiency_falls_under_a_half() -> None:
    assert stops_paying(projection(terms(), "x")) == 16  # 10 / (1 + 9 / 16) = 6.4 of 16
    assert stops_paying(projection(terms(), "x", workers=(1, 2))) is None


def test_a_larger_run_scales_the_work_not_the_start_up() -> None:
    big = terms().scaled(1000)
    assert (big.work_s, big.serial_s, big.startup_s, big.tasks, big.units) == (90.0, 5.0, 0.5, 40, 100)
