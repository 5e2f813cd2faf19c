"""satplanner experiment search-speed's parts: a figure says whether its target is met; D* Lite's ratio is measured."""

from __future__ import annotations

from pinned_problems import problems
from satplanner.bench import search_speed as ss


def test_a_figure_is_met_on_the_right_side_of_its_bound() -> None:
    assert ss.Figure("x", 1.2, None, "", 1.3, at_most=True).met
    assert not ss.Figure("x", 1.4, None, "", 1.3, at_most=True).met
    assert ss.Figure("x", 6.0, 2.0, "", 5.0, at_most=False).met


def test_the_compiled_d_star_lite_is_timed_against_the_plain_python_one_on_the_same_trials() -> None:
    figure = ss._ratio("D* Lite", [p for _, p in problems(3)], rounds=1)
    assert figure.value > 1 and "ms" in figure.unit and not figure.at_most
