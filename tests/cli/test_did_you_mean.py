"""A mistyped planner, reasoner or option is answered with the closest known name, through the CLI and make_planner."""

from __future__ import annotations

from pathlib import Path

import pytest
from test_cli import MAP, run

from satplanner.errors import InputError
from satplanner.planners import make_planner


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["plan", "MAP", "--start", "0,0", "--goal", "3,2", "--planner", "astr"], "did you mean 'astar'?"),
        (["plan", "MAP", "--start", "0,0", "--goal", "3,2", "--planner", "dstar_lite"], "did you mean 'dstar-lite'?"),
        (["bench", "--planner", "satplanner:memroy=false"], "has no option 'memroy' (did you mean 'memory'?)"),
        (["bench", "--planner", "satplanner:reasoner=rul"], "unknown reasoner 'rul' (did you mean 'rule'?)"),
        (["bench", "--table2", "--reasoner", "llm(mdoel=o1)"], "has no option 'mdoel' (did you mean 'model'?)"),
    ],
)
def test_a_typo_is_answered_with_the_closest_name(tmp_path: Path, args: list[str], message: str) -> None:
    (tmp_path / "s.map").write_text(MAP)
    out = run(*[str(tmp_path / "s.map") if a == "MAP" else a for a in args], cwd=tmp_path)
    assert out.returncode == 2, out.stderr
    assert message in out.stderr and "Traceback" not in out.stderr
    assert "known: " in out.stderr  # the full list still follows the suggestion


def test_an_unrelated_name_gets_no_suggestion(tmp_path: Path) -> None:
    out = run("bench", "--planner", "teleport", cwd=tmp_path)
    assert out.returncode == 2 and "unknown planner 'teleport'; known: astar" in out.stderr
    assert "did you mean" not in out.stderr


def test_make_planner_suggests_too() -> None:
    with pytest.raises(InputError, match=r"unknown planner 'bitsar' \(did you mean 'bitstar'\?\)"):
        make_planner("bitsar")
    with pytest.raises(InputError, match=r"no option 'iteratons' \(did you mean 'iterations'\?\)"):
        make_planner("rrtstar", iteratons=10)
