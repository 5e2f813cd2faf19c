"""``map import`` and ``path export`` from the command line: a ROS map in, a path out, bad input exits 2."""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from satplanner.world.mapio import read_map
from satplanner.world.metric import read_frame

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "world"))  # the map_server writer of the reader's tests
from rosmap_files import write_ros_map
from test_cli import run


@pytest.fixture
def ros_map(tmp_path: Path) -> Path:
    pixels = np.full((40, 60), 254)
    pixels[10:30, 25:28] = 0  # a wall 0.15 m thick
    return write_ros_map(tmp_path, pixels)


def test_a_ros_map_imports_plans_and_exports_in_metres(ros_map: Path, tmp_path: Path) -> None:
    out = run("map", "import", str(ros_map), "--cell-size", "0.2", "--out", str(tmp_path / "hex.map"))
    assert out.returncode == 0, out.stderr
    assert "cells of 0.2 m" in out.stdout and "hex.frame.yaml" in out.stdout
    hexmap, frame = read_map(tmp_path / "hex.map"), read_frame(tmp_path / "hex.frame.yaml")
    assert (hexmap.width, frame.cell_size, frame.origin) == (15, 0.2, pytest.approx((-1.4, 0.9)))
    wall = frame.to_cells([[-0.175, 0.0]])[0]  # a metric point inside the wall
    assert hexmap.blocked[wall[1], wall[0]]
    plan = run("plan", str(tmp_path / "hex.map"), "--start", "1,5", "--goal", "12,5", "--planner", "astar-hex",
               "--json", "--export", str(tmp_path / "plan.csv"))  # fmt: skip
    assert plan.returncode == 0, plan.stderr
    (tmp_path / "plan.json").write_text(plan.stdout)
    rows = list(csv.DictReader((tmp_path / "plan.csv").read_text().splitlines()))
    cells = [[int(r["cell_x"]), int(r["cell_y"])] for r in rows]
    assert cells == json.loads(plan.stdout)["path"]
    assert float(rows[0]["x_m"]) == pytest.approx(-1.4 + 0.2 * 1.5)  # (1, 5): odd row, half a cell right
    geo = run("path", "export", str(tmp_path / "plan.json"), "--map", str(tmp_path / "hex.map"),
              "--out", str(tmp_path / "plan.geojson"))  # fmt: skip
    assert geo.returncode == 0, geo.stderr
    line = json.loads((tmp_path / "plan.geojson").read_text())["features"][0]["geometry"]["coordinates"]
    np.testing.assert_allclose(line, [[float(r["x_m"]), float(r["y_m"])] for r in rows], atol=1e-6)


def test_an_octile_map_imports_and_a_trace_exports(tmp_path: Path) -> None:
    (tmp_path / "o.map").write_text("type octile\nheight 3\nwidth 4\nmap\n....\n.@@.\n....\n")
    out = run("map", "import", str(tmp_path / "o.map"), "--cell-size", "0.5", "--origin", "1,2",
              "--out", str(tmp_path / "h.map"))  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert read_map(tmp_path / "h.map").blocked.tolist() == [[False] * 4, [False, True, True, False], [False] * 4]
    assert read_frame(tmp_path / "h.frame.yaml").origin == (1.0, 2.0)
    trace = tmp_path / "t.jsonl"
    plan = run("plan", str(tmp_path / "h.map"), "--start", "0,0", "--goal", "3,2", "--planner", "satplanner",
               "--trace", str(trace))  # fmt: skip
    assert plan.returncode == 0, plan.stderr
    got = run("path", "export", str(trace), "--map", str(tmp_path / "h.map"), "--out", str(tmp_path / "t.path"))
    assert got.returncode == 0, got.stderr
    lines = (tmp_path / "t.path").read_text().splitlines()
    assert lines[0] == "type hex-odd-r" and lines[1] == "map h.map" and lines[3] == "0 0" and lines[-1] == "3 2"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["map", "import", "{ros}", "--out", "{tmp}/x.map"], "needs --cell-size"),
        (["map", "import", "{ros}", "--out", "{tmp}/x.map", "--cell-size", "-1"], "bad --cell-size -1:"),
        (["map", "import", "{ros}", "--out", "{tmp}/x.map", "--cell-size", "1", "--unknown", "maybe"], "--unknown"),
        (["map", "import", "{tmp}/missing.map", "--out", "{tmp}/x.map"], "map file not found"),
        (["path", "export", "{ros}", "--out", "{tmp}/x.csv"], "neither JSON nor JSON lines"),
        (["path", "export", "--path", "0,0;1", "--out", "{tmp}/x.csv"], "bad --path"),
        (["path", "export", "--out", "{tmp}/x.csv"], "give a SOURCE file or --path"),
        (["path", "export", "--path", "0,0", "--out", "{tmp}/x.kml", "--format", "kml"], "unknown path format"),
    ],
)
def test_bad_input_exits_2_with_the_cause(ros_map: Path, tmp_path: Path, args: list[str], message: str) -> None:
    out = run(*[a.format(ros=ros_map, tmp=tmp_path) for a in args])
    assert out.returncode == 2, out.stdout + out.stderr
    assert message in out.stderr and "Traceback" not in out.stderr
