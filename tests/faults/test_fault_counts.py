"""The cable commands a drive reports are the robot's count, through a blackout and a robot restart.

``robot drive`` used to report only the commands whose answers it heard during its moves: a
recovery tip, and tips whose answers a blackout swallowed, were missing (1 or 2 below the robot).
It now reports the robot's own count (``commands``) beside what it heard (``commands_heard``), and
``navigate`` adds each session's count once, by the robot's word where it could tell.
"""

from __future__ import annotations

import json
import threading
import time

import numpy as np
from fault_robot import FAST, KEY, KEY_HEX, MODEL, START, free_port
from fault_table import record
from typer.testing import CliRunner

from satplanner.cli.main import app
from satplanner.planners.registry import PLANNER_REGISTRY
from satplanner.robot.actuators import KinematicActuators
from satplanner.robot.keys import KEY_ENV
from satplanner.robot.kinematics import RobotState
from satplanner.robot.onboard import Onboard
from satplanner.robot.remote import RemoteExecutor
from satplanner.robot.server import RobotServer
from satplanner.sim.executor import NavigationProblem
from satplanner.world.hexmap import HexMap

BLACKOUT = 2.6
"""Seconds the robot's answers are lost: past the Controller's link timeout (2 s), not the robot's."""


def between_cells() -> RobotState:
    """The robot resting on an isosceles face, as an interrupted drive leaves it (the drive recovers first)."""
    return MODEL.rest(MODEL.rolls(START)[0].first.onto)  # half a roll from the start


def test_a_drive_through_a_blackout_reports_the_robots_count(servers, links) -> None:
    server = servers(step_time=0.05)
    server.actuators = KinematicActuators(MODEL, between_cells(), step_time=0.05)
    link = links(server.address)
    host, port = link.address

    def blackout_mid_drive() -> None:
        deadline = time.monotonic() + 60
        while len(server.executed) < 6 and time.monotonic() < deadline:
            time.sleep(0.01)
        link.drop.add("down")
        time.sleep(BLACKOUT)
        link.drop.discard("down")

    cutter = threading.Thread(target=blackout_mid_drive)
    cutter.start()
    out = CliRunner().invoke(app, ["robot", "drive", "--robot", f"{host}:{port}", "--path", "0,0;1,0;2,0;3,0",
                                   "--json"], env={KEY_ENV: KEY_HEX})  # fmt: skip
    cutter.join(timeout=60)
    assert out.output.strip(), out
    report = json.loads(next(line for line in out.output.splitlines() if line.startswith("{")))
    done = [e for e in server.executed if not e.aborted]
    assert report["recovered"] and link.counts["down:blacked-out"] > 0
    assert report["commands"] == len(done), (report, done)
    assert report["moves_done"] == sum(e.move >= 0 and e.step == 3 for e in done)  # four tips a move
    assert report["commands_heard"] < report["commands"]  # the recovery tip, and what the blackout swallowed
    record("blackout-counts", 1, f"a {BLACKOUT} s blackout mid-drive after a recovery tip: {report['commands']} "
           f"cable commands reported, the robot's {len(done)}; moves exact")  # fmt: skip


def onboard_robot(world: HexMap, bind: tuple[str, int]) -> RobotServer:
    """A robot standing on cell (1, 1) of ``world``, answering where and scan (as ``robot serve --world``)."""
    actuators = KinematicActuators(MODEL, MODEL.rest(START), step_time=0.05)
    server = RobotServer(actuators, KEY, bind, FAST)
    Onboard(world, (1, 1), actuators, MODEL).attach(server)
    return server.start()


def test_navigate_through_a_robot_restart_counts_each_command_once() -> None:
    world = HexMap(np.zeros((6, 10), dtype=bool), "open")
    port = free_port()
    first = onboard_robot(world, ("127.0.0.1", port))
    robots = [first]

    def restart_mid_move() -> None:
        deadline = time.monotonic() + 60
        while len(first.executed) < 6 and time.monotonic() < deadline:  # in the second move
            time.sleep(0.01)
        first.stop()  # its session ends with the running tip aborted
        robots.append(onboard_robot(world, ("127.0.0.1", port)))  # back where a fresh robot stands

    killer = threading.Thread(target=restart_mid_move)
    killer.start()
    executor = RemoteExecutor(("127.0.0.1", port), KEY, FAST)
    planner = PLANNER_REGISTRY.make("dstar-lite")
    try:
        result = planner.drive(executor, NavigationProblem((1, 1), (8, 1), (world.width, world.height)))
        stats = executor.finish()
    finally:
        killer.join(timeout=60)
        for robot in robots:
            robot.stop()
    carried_out = [e for robot in robots for e in robot.executed if not e.aborted]
    assert result.success and stats["link"]["reconnects"] >= 1
    assert stats["link"]["cable_commands"] == len(carried_out), (stats["link"], carried_out)
    record("restart-counts", 1, f"a robot restarted mid-move under navigate: {stats['link']['cable_commands']} cable "
           f"commands reported, the robots carried out {len(carried_out)}")  # fmt: skip
