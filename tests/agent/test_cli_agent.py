"""``satplanner plan --planner satplanner`` and ``satplanner render --trace`` end to end."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from figure_checks import assert_real_figure
from satplanner.world.hardmaps import HARD_MAPS
from satplanner.world.mapio import write_map

ROOT = Path(__file__).resolve().parents[2]


def cli(*args: str) -> subprocess.CompletedProcess[str]:
    env = {"PYTHONPATH": str(ROOT / "src"), "PATH": "/usr/bin:/bin"}
    return subprocess.run([sys.executable, "-m", "satplanner", *args], capture_output=True, text=True, env=env)


def test_plan_json_has_the_common_and_the_agent_fields_and_render_draws_the_trace(tmp_path) -> None:
    mp = HARD_MAPS["u_trap"]()
    write_map(mp.hexmap, tmp_path / "u.map")
    trace = tmp_path / "u.jsonl"
    where = ["--start", "{},{}".format(*mp.start), "--goal", "{},{}".format(*mp.goal)]
    out = cli("plan", str(tmp_path / "u.map"), *where, "--planner", "satplanner", "--trace", str(trace), "--json")
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    for key in ("planner", "success", "path", "path_length", "search_space", "wall_time_s", "failure_reason"):
        assert key in res
    assert res["success"] and res["reasoner"] == "rule" and res["reasoner_is_llm"] is False
    assert {"mean_size", "max_size", "changes", "cells_shown"} <= set(res["window"])
    assert res["self_check"]["rejections"] == 0
    assert trace.exists()
    png = tmp_path / "u.png"
    drawn = cli("render", "--trace", str(trace), "--out", str(png))
    assert drawn.returncode == 0, drawn.stderr
    assert_real_figure(png)


def test_agent_options_are_planner_options(tmp_path) -> None:
    mp = HARD_MAPS["unreachable"]()
    write_map(mp.hexmap, tmp_path / "x.map")
    where = ["--start", "{},{}".format(*mp.start), "--goal", "{},{}".format(*mp.goal)]
    out = cli("plan", str(tmp_path / "x.map"), *where, "--planner", "satplanner:aow=false", "--json")
    res = json.loads(out.stdout)
    assert out.returncode == 1 and not res["success"] and res["failure_reason"].startswith("unreachable")
    assert res["window"]["max_size"] == 1
    bad = cli("plan", str(tmp_path / "x.map"), *where, "--planner", "astar:memory=false")
    assert bad.returncode == 2 and "planner 'astar' has no option 'memory'" in bad.stderr
    unknown = cli("plan", str(tmp_path / "x.map"), *where, "--planner", "satplanner:reasoner=gpt")
    assert unknown.returncode == 2 and "unknown reasoner 'gpt'" in unknown.stderr
