"""The closed loop over the LAN: ``satplanner robot serve --world`` and ``satplanner navigate``, end to end,
and the remote robot through the executor contract."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from satplanner.robot.faultlink import Faults, FaultyLink
from satplanner.robot.keys import KEY_ENV
from satplanner.world.hexgrid import neighbors
from satplanner.world.hexmap import HexMap
from satplanner.world.mapio import write_map

ROOT = Path(__file__).resolve().parents[2]
KEY = "e4c1207e275ca8d5590560708401bcc1"
START, GOAL = "1,6", "18,6"


def world_file(tmp_path: Path) -> Path:
    grid = np.zeros((12, 20), dtype=bool)
    grid[2:10, 9] = True
    path = tmp_path / "wall.map"
    write_map(HexMap(grid, "wall"), path)
    return path


def satplanner(*args: str, **kw) -> subprocess.Popen:
    env = {**os.environ, KEY_ENV: KEY, "PYTHONPATH": str(ROOT / "src")}
    return subprocess.Popen([sys.executable, "-m", "satplanner", *args], env=env, text=True, **kw)


def serve(world: Path, bind: str = "127.0.0.1:0", *extra: str) -> tuple[subprocess.Popen, tuple[str, int]]:
    """A ``robot serve --world`` process and the address it serves on."""
    p = satplanner("robot", "serve", "--world", str(world), "--start", START, "--bind", bind, *extra,
                   stderr=subprocess.PIPE, stdout=subprocess.DEVNULL)  # fmt: skip
    assert p.stderr is not None
    deadline = time.monotonic() + 60
    while True:
        line = p.stderr.readline()
        assert line and time.monotonic() < deadline, "robot serve did not start"
        if line.startswith("serving"):
            host, port = line.split()[-1].rsplit(":", 1)
            drain = threading.Thread(target=_drain, args=(p,), daemon=True)  # keep the pipe from filling
            drain.start()
            p.drain = drain  # type: ignore[attr-defined]
            return p, (host, int(port))


def test_the_robot_answers_its_first_scan_without_loading_numba() -> None:
    # Loading a compiled LiDAR kernel on the first scan request took longer than the link timeout
    # on a loaded machine ("no answer to scan"): a robot's process senses with numpy, never numba.
    code = (
        "import sys\n"
        "import numpy as np\n"
        "from satplanner.robot.calibration import gait_model\n"
        "from satplanner.robot.actuators import KinematicActuators\n"
        "from satplanner.robot.onboard import Onboard\n"
        "from satplanner.world.hexmap import HexMap\n"
        "m = gait_model()\n"
        "robot = KinematicActuators(m, m.rest(m.robot.equilateral_faces[0]))\n"
        "board = Onboard(HexMap(np.zeros((5, 5), bool)), (1, 1), robot, m)\n"
        "board.lidar.scan(board.world, (1, 1))\n"
        "print('numba' in sys.modules)\n"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


def _drain(p: subprocess.Popen) -> None:
    assert p.stderr is not None
    p.log = []  # type: ignore[attr-defined]
    for line in p.stderr:
        p.log.append(line)  # type: ignore[attr-defined]
    p.stderr.close()


def wait_for_session(server: subprocess.Popen) -> None:
    """Until the robot's log says a Controller opened a session."""
    deadline = time.monotonic() + 120
    while not any("opened" in line for line in getattr(server, "log", [])):
        assert time.monotonic() < deadline and server.poll() is None
        time.sleep(0.05)


def navigate(address: tuple[str, int], *extra: str) -> subprocess.CompletedProcess[str]:
    p = satplanner("navigate", "--robot", f"{address[0]}:{address[1]}", "--goal", GOAL, "--json", *extra,
                   stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
    out, err = p.communicate(timeout=300)
    return subprocess.CompletedProcess(p.args, p.returncode, out, err)


def stop(p: subprocess.Popen) -> None:
    if p.poll() is None:
        p.send_signal(signal.SIGTERM)
    p.wait(timeout=30)
    p.drain.join(timeout=10)  # type: ignore[attr-defined]


@pytest.mark.parametrize("planner", ["satplanner", "dstar-lite"])
def test_navigate_reaches_the_goal_on_a_robot_that_holds_the_world(tmp_path: Path, planner: str) -> None:
    server, address = serve(world_file(tmp_path))
    try:
        done = navigate(address, "--planner", planner)
    finally:
        stop(server)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["success"] and report["path"][0] == [1, 6] and report["path"][-1] == [18, 6]
    execution = report["execution"]
    assert execution["moves"] == report["path_length"] and execution["off_target"] == []
    assert execution["rolls"] == 2 * execution["moves"]  # the calibrated gait: two rolls per cell
    assert execution["link"]["cable_commands"] == 2 * execution["rolls"]  # two tips per roll, none twice


def test_a_robot_that_restarts_mid_navigation_is_found_again(tmp_path: Path) -> None:
    world = world_file(tmp_path)
    server, address = serve(world, "127.0.0.1:0", "--step-time", "0.1")
    bind = f"{address[0]}:{address[1]}"
    p = satplanner(
        "navigate", "--robot", bind, "--goal", GOAL, "--json", stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    try:
        wait_for_session(server)
        time.sleep(2)  # a few moves under way
        server.kill()  # a crash: no goodbye
        stop(server)
        server, _ = serve(world, bind, "--step-time", "0.1")  # back, standing where a fresh robot stands
        out, err = p.communicate(timeout=300)
    finally:
        stop(server)
    assert p.returncode == 0, err
    report = json.loads(out)
    assert report["success"] and report["execution"]["link"]["reconnects"] >= 1


def test_link_loss_stops_navigate_and_a_rerun_continues_from_where_the_robot_is(tmp_path: Path) -> None:
    server, address = serve(world_file(tmp_path), "127.0.0.1:0", "--step-time", "0.1", "--link-timeout", "1")
    link = FaultyLink(address, Faults())
    try:
        p = satplanner("navigate", "--robot", f"{link.address[0]}:{link.address[1]}", "--goal", GOAL, "--json",
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
        deadline = time.monotonic() + 120
        while link.counts["up:in"] < 150:  # a few moves under way (each move is four commands and their polls)
            assert time.monotonic() < deadline and p.poll() is None
            time.sleep(0.05)
        link.drop.update({"up", "down"})  # the network is gone for good
        out, err = p.communicate(timeout=300)
        assert p.returncode == 1
        execution = json.loads(out)["execution"]
        stopped_at, interrupted = execution["position"], execution["interrupted_move"]
        assert f"the robot was last in cell {tuple(stopped_at)}" in err
        again = navigate(address)
    finally:
        link.stop()
        stop(server)
    assert again.returncode == 0, again.stderr
    rerun = json.loads(again.stdout)
    # The link died during the interrupted move: the robot rests where it was, where it was going or,
    # when it safe-stopped after the first of the move's two rolls, beside the line between the two
    # (in a cell next to both).
    here = {tuple(stopped_at)}
    if interrupted is not None:
        here |= {tuple(interrupted)} | (set(neighbors(tuple(stopped_at))) & set(neighbors(tuple(interrupted))))
    assert rerun["success"] and tuple(rerun["start"]) in here, (rerun["start"], stopped_at, interrupted)


def test_navigate_bad_input(tmp_path: Path) -> None:
    server, address = serve(world_file(tmp_path))
    try:
        off_map = satplanner("navigate", "--robot", f"{address[0]}:{address[1]}", "--goal", "40,40",
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
        _, err = off_map.communicate(timeout=120)
        known = satplanner("navigate", "--robot", f"{address[0]}:{address[1]}", "--goal", GOAL, "--planner", "astar",
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
        _, err2 = known.communicate(timeout=120)
    finally:
        stop(server)
    assert off_map.returncode == 2 and "off the robot's 20x12 world" in err
    assert known.returncode == 2 and "sensing planner" in err2


@pytest.mark.slow
def test_navigate_a_mujoco_robot(tmp_path: Path) -> None:
    """A short navigation on the physics robot: the cells come from its measured centre."""
    server, address = serve(world_file(tmp_path), "127.0.0.1:0", "--backend", "mujoco")
    try:
        p = satplanner("navigate", "--robot", f"{address[0]}:{address[1]}", "--goal", "4,6", "--json",
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
        out, err = p.communicate(timeout=600)
    finally:
        stop(server)
    assert p.returncode == 0, err
    report = json.loads(out)
    assert report["success"] and report["path"][-1] == [4, 6] and report["execution"]["off_target"] == []
