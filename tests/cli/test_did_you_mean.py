"""A mistyped planner, reasoner, option or choice (--executor, --backend) is answered with the closest known name,
through the CLI and make_planner."""

from __future__ import annotations

import secrets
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
        (["bench", "--executor", "mujco"], "unknown --executor 'mujco' (did you mean 'mujoco'?)"),
        (["bench", "--planner", "dstar-lite", "--executor", "kinematc"], "did you mean 'kinematic'?"),
        (["robot", "simulate", "--path", "0,0;1,0", "--out", "t.csv", "--backend", "mujcoo"], "did you mean 'mujoco'?"),
        (
            ["robot", "serve", "--bind", "127.0.0.1:0", "--key-file", "KEY", "--backend", "kinematik"],
            "unknown --backend 'kinematik' (did you mean 'kinematic'?)",
        ),
        (["experiment", "robot-loop", "--backend", "mujco"], "unknown --backend 'mujco' (did you mean 'mujoco'?)"),
        (["experiment", "robot-loop", "--prediction", "rigd"], "unknown --prediction 'rigd' (did you mean 'rigid'?)"),
    ],
)
def test_a_typo_is_answered_with_the_closest_name(tmp_path: Path, args: list[str], message: str) -> None:
    (tmp_path / "s.map").write_text(MAP)
    (tmp_path / "key").write_text(secrets.token_hex(16) + "\n")
    (tmp_path / "key").chmod(0o600)
    files = {"MAP": str(tmp_path / "s.map"), "KEY": str(tmp_path / "key")}
    out = run(*[files.get(a, a) for a in args], cwd=tmp_path)
    assert out.returncode == 2, out.stderr
    assert message in out.stderr and "Traceback" not in out.stderr
    assert "known: " in out.stderr  # the full list still follows the suggestion


def test_an_unrelated_name_gets_no_suggestion(tmp_path: Path) -> None:
    out = run("bench", "--planner", "teleport", cwd=tmp_path)
    assert out.returncode == 2 and "unknown planner 'teleport'; known: astar" in out.stderr
    assert "did you mean" not in out.stderr
    out = run("bench", "--executor", "wheels", cwd=tmp_path)
    assert out.returncode == 2 and "unknown --executor 'wheels'; known: grid, kinematic, mujoco" in out.stderr
    assert "did you mean" not in out.stderr and "Traceback" not in out.stderr


def test_make_planner_suggests_too() -> None:
    with pytest.raises(InputError, match=r"unknown planner 'bitsar' \(did you mean 'bitstar'\?\)"):
        make_planner("bitsar")
    with pytest.raises(InputError, match=r"no option 'iteratons' \(did you mean 'iterations'\?\)"):
        make_planner("rrtstar", iteratons=10)


def test_the_python_checks_of_an_executor_and_a_backend_suggest_too() -> None:
    from satplanner.bench.trial import check_executor
    from satplanner.robot.executors import robot_executor
    from satplanner.world.mapio import parse_map

    with pytest.raises(InputError, match=r"unknown executor 'mujocco' \(did you mean 'mujoco'\?\); known: grid"):
        check_executor(make_planner("dstar-lite"), "mujocco")
    world = parse_map(MAP)
    with pytest.raises(InputError, match=r"unknown backend 'kinematics' \(did you mean 'kinematic'\?\)"):
        robot_executor(world, "kinematics")
