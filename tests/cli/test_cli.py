"""The CLI end to end, in a real subprocess: outputs, exit codes, and no tracebacks on bad input."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from figure_checks import assert_real_figure

ROOT = Path(__file__).resolve().parents[2]
MAP = "type hex-odd-r\nheight 3\nwidth 4\nmap\n....\n.@@.\n....\n"


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    return subprocess.run([sys.executable, "-m", "satplanner", *args], capture_output=True, text=True, env=env, cwd=cwd)


@pytest.fixture
def small_map(tmp_path: Path) -> Path:
    p = tmp_path / "s.map"
    p.write_text(MAP)
    return p


def test_plan_json_fields(small_map: Path) -> None:
    out = run("plan", str(small_map), "--start", "0,0", "--goal", "3,2", "--planner", "astar-hex", "--json")
    assert out.returncode == 0, out.stderr
    obj = json.loads(out.stdout)
    assert {"planner", "success", "path", "path_length", "search_space", "wall_time_s", "load_time_s"} <= set(obj)
    assert obj["planner"] == "astar-hex" and obj["success"] and obj["path_length"] == 4
    assert obj["path"][0] == [0, 0] and obj["path"][-1] == [3, 2]


def test_an_ompl_planner_exits_without_a_leak_report_on_stderr(small_map: Path) -> None:
    out = run("plan", str(small_map), "--start", "0,0", "--goal", "3,2", "--planner", "rrtstar")
    assert out.returncode == 0, out.stderr
    assert "leaked" not in out.stderr  # OMPL's bindings report objects left unfinalised at exit


def test_plan_without_a_path_exits_one_and_says_why(tmp_path: Path) -> None:
    p = tmp_path / "w.map"
    p.write_text("type hex-odd-r\nheight 3\nwidth 3\nmap\n.@.\n.@.\n.@.\n")
    out = run("plan", str(p), "--start", "0,0", "--goal", "2,2", "--json")
    assert out.returncode == 1
    obj = json.loads(out.stdout)
    assert obj["success"] is False and obj["path"] == [] and obj["path_length"] is None
    text = run("plan", str(p), "--start", "0,0", "--goal", "2,2")
    assert text.returncode == 1 and "no path" in text.stdout and "unreachable" in text.stdout


def test_plan_reports_the_warm_search_time_and_the_one_off_load_apart(small_map: Path) -> None:
    obj = json.loads(run("plan", str(small_map), "--start", "0,0", "--goal", "3,2", "--json").stdout)
    assert obj["load_time_s"] > 0 and obj["wall_time_s"] > 0
    from satplanner.planners import Problem, make_planner
    from satplanner.world.mapio import read_map

    planner = make_planner("dijkstra")
    problem = Problem(read_map(small_map), (0, 0), (3, 2))
    first, second = planner.plan(problem), planner.plan(problem)
    assert second.load_time_s == 0.0 and first.load_time_s >= 0.0 and second.success


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--start", "1,1", "--goal", "3,2"], "start (1, 1) is blocked"),
        (["--start", "0,0", "--goal", "9,9"], "goal (9, 9) is off the map"),
        (["--start", "0;0", "--goal", "3,2"], "bad --start"),
        (["--start", "0,0", "--goal", "3,2", "--planner", "warp"], "unknown planner 'warp'"),
        (["--start", "0,0", "--goal", "3,2", "--planner", "astar:x=1"], "planner 'astar' has no option 'x'"),
        (["--start", "0,0", "--goal", "3,2", "--planner", "rrtstar:iterations=many"], "expects int, got 'many'"),
        (["--start", "0,0", "--goal", "3,2", "--planner", "satplanner:reasoner=llm("], "expected KEY=VALUE"),
        (["--start", "0,0", "--goal", "3,2", "--trace", "t.jsonl"], "--trace applies to the satplanner planner"),
        (
            ["--start", "0,0", "--goal", "3,2", "--planner", "satplanner:reasoner=rule(lookahead=-1)"],
            "lookahead' must be >= 0",
        ),
        (
            ["--start", "0,0", "--goal", "3,2", "--planner", "satplanner:reasoner=rule(unseen_cost=0.5)"],
            "unseen_cost' must be >= 1",
        ),
        (
            ["--start", "0,0", "--goal", "3,2", "--planner", "satplanner:reasoner=rule(wall_cost=0)"],
            "wall_cost' must be >= 1",
        ),
        (
            ["--start", "0,0", "--goal", "3,2", "--planner", "satplanner:wall_reach=0"],
            "write reasoner=rule(wall_reach=0)",
        ),
    ],
)
def test_bad_plan_input_exits_2_without_traceback(small_map: Path, args: list[str], message: str) -> None:
    out = run("plan", str(small_map), *args)
    assert out.returncode == 2
    assert message in out.stderr and "Traceback" not in out.stderr


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("type hex-odd-r\nheight 2\nwidth 3\nmap\n...\n..\n", ":6: row 1 is too short"),
        ("type hex-odd-r\nheight 1\nwidth 3\nmap\n.?.\n", ":5: unknown map character '?'"),
        ("type hexagon\nheight 1\nwidth 1\nmap\n.\n", ":1: unsupported map type"),
    ],
)
def test_malformed_map_exits_2(tmp_path: Path, text: str, message: str) -> None:
    p = tmp_path / "bad.map"
    p.write_text(text)
    out = run("plan", str(p), "--start", "0,0", "--goal", "0,0")
    assert out.returncode == 2 and "bad.map" in out.stderr and message in out.stderr
    assert "Traceback" not in out.stderr


def test_missing_map_exits_2(tmp_path: Path) -> None:
    out = run("plan", str(tmp_path / "none.map"), "--start", "0,0", "--goal", "1,1")
    assert out.returncode == 2 and "map file not found" in out.stderr and "none.map" in out.stderr


def test_dataset_then_render(tmp_path: Path) -> None:
    out = run("dataset", "--out", str(tmp_path / "d"), "--maps", "2", "--pairs", "3", "--seed", "5")
    assert out.returncode == 0, out.stderr
    scen = tmp_path / "d" / "hex-5-001.map.scen"
    assert len(scen.read_text().splitlines()) == 4
    png = tmp_path / "r.png"
    out = run(
        "render", str(tmp_path / "d" / "hex-5-001.map"), "--scen", str(scen), "--index", "1",
        "--planner", "astar,dijkstra", "--shade", "astar", "--out", str(png),
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert_real_figure(png)


def test_render_rejects_unknown_format(small_map: Path, tmp_path: Path) -> None:
    out = run("render", str(small_map), "--out", str(tmp_path / "x.jpg"))
    assert out.returncode == 2 and "must end in .png or .svg" in out.stderr


@pytest.mark.parametrize(
    ("setting", "message"), [("bogus=1", "generator has no option 'bogus'"), ("min_distance=99", "no map in 20 draws")]
)
def test_bad_generator_settings_exit_2(tmp_path: Path, setting: str, message: str) -> None:
    out = run("dataset", "--out", str(tmp_path / "d"), "--maps", "1", "-g", setting)
    assert out.returncode == 2 and message in out.stderr and "Traceback" not in out.stderr


def test_dataset_for_map_writes_a_loadable_scenario_and_refuses_an_impossible_one(tmp_path: Path) -> None:
    (tmp_path / "open.map").write_text("type hex-odd-r\nheight 6\nwidth 6\nmap\n" + "......\n" * 6)
    out = run("dataset", "--for-map", str(tmp_path / "open.map"), "--out", str(tmp_path / "s"), "--pairs", "4",
              "-g", "min_distance=3")  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "wrote 4 trials on open.map" in out.stdout
    assert len((tmp_path / "s" / "open.map.scen").read_text().splitlines()) == 1 + 4
    far = run("dataset", "--for-map", str(tmp_path / "open.map"), "--out", str(tmp_path / "t"), "-g", "min_distance=50")
    assert far.returncode == 2 and "at least 50 moves apart" in far.stderr and "Traceback" not in far.stderr


def test_dataset_for_map_refuses_to_overwrite_a_scenario_unless_forced(tmp_path: Path) -> None:
    (tmp_path / "open.map").write_text("type hex-odd-r\nheight 6\nwidth 6\nmap\n" + "......\n" * 6)
    args = ("dataset", "--for-map", str(tmp_path / "open.map"), "--out", str(tmp_path / "s"), "-g", "min_distance=3")
    assert run(*args, "--pairs", "4").returncode == 0
    scen = tmp_path / "s" / "open.map.scen"
    first = scen.read_text()
    again = run(*args, "--pairs", "2", "--seed", "1")
    assert again.returncode == 2 and "Traceback" not in again.stderr
    assert again.stderr.strip().splitlines() == [
        f"error: {scen}: already exists; not overwritten (--force overwrites it)"
    ]
    assert scen.read_text() == first
    forced = run(*args, "--pairs", "2", "--seed", "1", "--force")
    assert forced.returncode == 0, forced.stderr
    assert len(scen.read_text().splitlines()) == 1 + 2
