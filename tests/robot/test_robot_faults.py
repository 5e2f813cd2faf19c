"""The LAN link under faults, on loopback: every test is bounded and stops itself.

After each fault the robot either completes the path with no command (so no roll) executed
twice, or stops safely and the Controller (or the next one, from the robot's welcome) knows
exactly which moves were done.
"""

from __future__ import annotations

import contextlib
import os
import socket
import threading
import time

import pytest

from satplanner.robot.actuators import KinematicActuators
from satplanner.robot.calibration import gait_model
from satplanner.robot.client import RobotClient
from satplanner.robot.commands import CableCommand
from satplanner.robot.controller import Controller, roll_path
from satplanner.robot.faultlink import Faults, FaultyLink
from satplanner.robot.protocol import TO_ROBOT, VERSION, LinkError, SessionKeys, Timings, seal_session
from satplanner.robot.server import RobotServer
from satplanner.world.hexgrid import neighbor

KEY = bytes.fromhex("6661756c742d746573742d6b65792d30")
FAST = Timings(retransmit=0.02, retransmit_max=0.08, heartbeat=0.08, link_timeout=1.0, connect_timeout=1.5)
MODEL = gait_model()
START = MODEL.robot.equilateral_faces[0]
PATH = [(0, 0)]
for _d in (0, 0, 1, 2, 3, 3, 4, 5, 0, 1):
    PATH.append(neighbor(PATH[-1], _d))


def robot(step_time: float = 0.0) -> KinematicActuators:
    return KinematicActuators(MODEL, MODEL.rest(START), step_time=step_time)


@pytest.fixture
def servers():
    started: list[RobotServer] = []

    def start(step_time: float = 0.0, bind=("127.0.0.1", 0)) -> RobotServer:
        server = RobotServer(robot(step_time), KEY, bind, FAST).start()
        started.append(server)
        return server

    yield start
    for s in started:
        s.stop()


@pytest.fixture
def links():
    made: list[FaultyLink] = []

    def make(target, faults: Faults, seed: int = 0) -> FaultyLink:
        link = FaultyLink(target, faults, seed)
        made.append(link)
        return link

    yield make
    for link in made:
        link.stop()


def drive(address, key: bytes = KEY, path=PATH) -> tuple[Controller, RobotClient]:
    client = RobotClient(address, key, FAST)
    controller = Controller(client, MODEL)
    try:
        roll_path(controller, path)
    finally:
        client.close()
    return controller, client


def assert_executed_once(server: RobotServer, commands: int) -> None:
    ids = [e.id for e in server.executed]
    assert ids == list(range(1, commands + 1))  # each command once, in order
    steps = [(e.move, e.step) for e in server.executed]
    assert len(set(steps)) == len(steps)


def test_clean_link_completes_the_path(servers) -> None:
    server = servers()
    controller, _ = drive(server.address)
    metrics = controller.finish()
    assert metrics["moves_done"] == len(PATH) - 1 and metrics["stopped"] is None
    assert_executed_once(server, metrics["commands"])
    assert not server.refusals  # (a slow reply may still cause a retransmission: answered from the record)
    assert metrics["max_tracking_error"] < 1e-9  # the robot reported where the prediction said


@pytest.mark.parametrize("seed", [1, 2])
def test_twenty_percent_loss_completes_without_double_execution(servers, links, seed) -> None:
    server = servers()
    link = links(server.address, Faults(loss=0.2), seed)
    controller, client = drive(link.address)
    metrics = controller.finish()
    assert metrics["moves_done"] == len(PATH) - 1, metrics["stopped"]
    assert_executed_once(server, metrics["commands"])
    assert client.retransmissions > 0
    assert link.counts["up:lost"] > 0 and link.counts["down:lost"] > 0


def test_duplicated_and_reordered_packets_never_run_a_command_twice(servers, links) -> None:
    server = servers()
    link = links(server.address, Faults(duplicate=0.3, reorder=0.3), seed=3)
    controller, _ = drive(link.address)
    metrics = controller.finish()
    assert metrics["moves_done"] == len(PATH) - 1, metrics["stopped"]
    assert_executed_once(server, metrics["commands"])
    assert link.counts["up:duplicated"] > 0 and link.counts["up:reordered"] > 0
    assert server.refusals["replay"] > 0  # the duplicates were refused, not executed


def test_corruption_and_loss_together(servers, links) -> None:
    server = servers()
    link = links(server.address, Faults(loss=0.1, duplicate=0.1, reorder=0.1, corrupt=0.1), seed=4)
    controller, client = drive(link.address)
    metrics = controller.finish()
    assert metrics["moves_done"] == len(PATH) - 1, metrics["stopped"]
    assert_executed_once(server, metrics["commands"])
    assert server.refusals["bad-signature"] + server.refusals["malformed"] > 0
    assert client.rejected > 0


def test_a_wrong_key_is_refused_clearly_and_nothing_runs(servers) -> None:
    server = servers()
    client = RobotClient(server.address, bytes.fromhex("00112233445566778899aabbccddeeff"), FAST)
    with pytest.raises(LinkError, match="wrong key") as info:
        client.connect()
    assert info.value.reason == "bad-key"
    client.close()
    assert server.refusals["bad-signature"] >= 1 and not server.executed and server.session is None


def test_garbage_and_replays_are_refused_and_never_executed(servers) -> None:
    server = servers()
    noise = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    stale = CableCommand.for_tip(MODEL.robot.params, MODEL.rolls(START)[0].first.cable, True).to_dict()
    attacks = [
        os.urandom(3),
        os.urandom(200),
        b"SATR" + bytes([VERSION, TO_ROBOT]) + os.urandom(80),
    ]
    recorded: list[bytes] = []

    class Recording(RobotClient):
        def _sendto(self, data):
            super()._sendto(data)
            recorded.append(data)

    client = Recording(server.address, KEY, FAST)
    controller = Controller(client, MODEL)
    controller.start(PATH[0])
    assert controller.execute(PATH[1]).ok
    replays = list(recorded)
    forger = SessionKeys.derive(os.urandom(16), "ab" * 16, client.sid).to_robot  # the live session, another key
    attacks += [seal_session(forger, TO_ROBOT, client.sid, n, {"t": "cmd", "id": 2, "cmd": stale}) for n in (90, 91)]
    for data in attacks + replays:  # garbage, forged, and exact replays of our own datagrams
        noise.sendto(data, server.address)
    time.sleep(0.1)
    for cell in PATH[2:4]:
        assert controller.execute(cell).ok
    client.close()
    for data in replays:  # replays after the session ended
        noise.sendto(data, server.address)
    time.sleep(0.1)
    noise.close()
    assert_executed_once(server, controller.finish()["commands"])
    assert server.refusals["malformed"] >= 2 and server.refusals["bad-signature"] >= 2
    assert server.refusals["replay"] >= len(replays)
    assert server.refusals["unknown-session"] >= len(replays) - 2  # all but the two hellos, after the session
    assert server.session is None


def test_idempotent_ids_and_order(servers) -> None:
    server = servers()
    client = RobotClient(server.address, KEY, FAST)
    client.connect()
    tip = MODEL.rolls(START)[0].first
    body = CableCommand.for_tip(MODEL.robot.params, tip.cable, True).to_dict()
    for message in ({"t": "cmd", "id": 1, "cmd": body}, {"t": "cmd", "id": 1, "cmd": body}):
        client._send(message)
    time.sleep(0.1)
    client._send({"t": "cmd", "id": 1, "cmd": {**body, "move": 9}})  # same id, other command
    client._send({"t": "cmd", "id": 5, "cmd": body})  # skips ids
    time.sleep(0.1)
    assert [e.id for e in server.executed] == [1]
    assert server.refusals["id-reuse"] == 1 and server.refusals["out-of-order"] == 1
    client.close()


def test_heartbeats_keep_an_idle_session_and_silence_ends_it_safely(servers) -> None:
    server = servers()
    client = RobotClient(server.address, KEY, FAST)
    controller = Controller(client, MODEL)
    controller.start(PATH[0])
    time.sleep(3 * FAST.link_timeout)  # the Controller "thinks" (e.g. an LLM plans); heartbeats flow
    assert controller.execute(PATH[1]).ok
    sid = server.session.sid
    client.abandon()
    deadline = time.monotonic() + 5 * FAST.link_timeout
    while server.session is not None and time.monotonic() < deadline:
        time.sleep(0.02)
    assert server.session is None and server.previous.sid == sid and server.previous.ended == "link-lost"


class Crash(BaseException):
    """A Controller dying (not an error it could handle)."""


@pytest.mark.parametrize(
    ("step_time", "crash", "moves", "done", "aborted"),
    [
        (0.2, (2, 1), 2, 10, None),  # dies after sending a command the robot then finishes
        (3.0, (0, 0), 0, 0, 1),  # dies during a command far longer than the link timeout: aborted
    ],
)
def test_controller_dying_mid_path_stops_the_robot_and_the_next_controller_learns_what_was_done(
    servers, step_time, crash, moves, done, aborted
) -> None:
    server = servers(step_time=step_time)

    class Dies(RobotClient):
        def execute(self, command, abort=None):
            if (command.move, command.step) == crash:
                self._send({"t": "cmd", "id": self.next_id, "cmd": command.to_dict()})
                self.abandon()
                raise Crash
            return super().execute(command, abort)

    def run() -> None:
        controller = Controller(Dies(server.address, KEY, FAST), MODEL)
        with contextlib.suppress(Crash):
            roll_path(controller, PATH)

    thread = threading.Thread(target=run)
    thread.start()
    thread.join(timeout=30)
    assert not thread.is_alive()
    deadline = time.monotonic() + 5 * FAST.link_timeout
    while server.session is not None and time.monotonic() < deadline:
        time.sleep(0.02)
    summary = server.previous
    assert summary is not None and summary.ended == "link-lost"
    assert summary.moves_done == moves
    assert summary.commands_done == done and summary.aborted == aborted
    assert_executed_once(server, len(server.executed))
    # a new Controller is told exactly what was done, and finds the robot at rest on a known face
    client = RobotClient(server.address, KEY, FAST)
    welcome = client.connect()
    assert welcome["previous"]["moves_done"] == moves
    assert tuple(welcome["face"]) == server.actuators.face()
    client.close()


def test_robot_restarting_mid_path_stops_the_controller_with_the_moves_done(servers) -> None:
    first = servers(step_time=0.05)
    address = first.address
    result: dict = {}

    def run() -> None:
        client = RobotClient(address, KEY, FAST)
        controller = Controller(client, MODEL)
        roll_path(controller, PATH)
        client.close()
        result["controller"] = controller

    thread = threading.Thread(target=run)
    thread.start()
    deadline = time.monotonic() + 20
    while len(first.executed) < 10 and time.monotonic() < deadline:
        time.sleep(0.01)
    first.stop()  # the board reboots: safe stop, state lost
    second = servers(step_time=0.05, bind=address)
    thread.join(timeout=30)
    assert not thread.is_alive()
    controller = result["controller"]
    metrics = controller.finish()
    assert metrics["stopped"] and "LinkError" in metrics["stopped"]
    done = [i for i, r in enumerate(controller.moves) if r.ok]
    assert len(done) == first.previous.moves_done  # the Controller's account matches the robot's
    assert first.previous.ended == "server-stop"
    assert not second.executed
    assert_executed_once(first, len(first.executed))
