"""The robot link under attack and under faults, on loopback; every loop bounded in count and time.

Invariants checked after every fault: no command ever runs twice or out of order, nothing an
attacker sends moves the robot, the robot ends at rest when its Controller goes silent, and the
Controller's account of the moves done is the robot's.
"""

from __future__ import annotations

import json
import logging
import os
import random
import signal
import socket
import subprocess
import threading
import time
from dataclasses import replace

import pytest
from fault_robot import FAST, KEY, KEY_HEX, MODEL, START, free_port, satplanner
from fault_table import record
from typer.testing import CliRunner

from satplanner.cli.main import app
from satplanner.robot.actuators import Actuators
from satplanner.robot.client import RobotClient
from satplanner.robot.commands import CableCommand, StepOutcome
from satplanner.robot.controller import Controller, roll_path
from satplanner.robot.faultlink import Faults
from satplanner.robot.keys import KEY_ENV
from satplanner.robot.protocol import (
    MAX_DATAGRAM,
    TO_ROBOT,
    LinkError,
    SessionKeys,
    Timings,
    notice,
    seal_session,
)
from satplanner.robot.server import RobotServer
from satplanner.world.hexgrid import neighbor

PATH = [(0, 0)]
for _d in (0, 0, 1, 2):
    PATH.append(neighbor(PATH[-1], _d))
PATIENT = Timings(retransmit=0.02, retransmit_max=0.05, heartbeat=0.1, link_timeout=2.0, connect_timeout=4.0)


def assert_executed_once(server: RobotServer) -> None:
    ids = [(e.sid, e.id) for e in server.executed]
    assert len(set(ids)) == len(ids)
    for sid in {s for s, _ in ids}:
        mine = [i for s, i in ids if s == sid]
        assert mine == list(range(1, len(mine) + 1))  # each command once, in order


def drive(address, path=PATH, timings: Timings = FAST, client: RobotClient | None = None) -> Controller:
    client = client or RobotClient(address, KEY, timings)
    controller = Controller(client, MODEL)
    try:
        client.connect()
        client.ping()
        roll_path(controller, path)
    finally:
        client.close()
    return controller


def wait_for(condition, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.01)
    return condition()


# --- floods ------------------------------------------------------------------------------------


def genuine_datagrams(server: RobotServer, links) -> list[bytes]:
    """A few real Controller datagrams of a finished session, recorded on the path."""
    link = links(server.address)
    drive(link.address, PATH[:2])
    return list(link.recorded["up"])


FLOODS = ["flood-garbage", "flood-bitflip", "flood-truncated", "flood-oversize", "flood-forged"]


@pytest.mark.parametrize("kind", FLOODS)
def test_floods_move_nothing_and_a_drive_completes_through_them(servers, links, kind: str) -> None:
    server = servers()
    genuine = genuine_datagrams(server, links)
    rng = random.Random(kind)
    client = RobotClient(server.address, KEY, FAST)
    client.connect()
    sid = client.sid
    forger = SessionKeys.derive(os.urandom(16), "ab" * 16, sid).to_robot
    count = 200 if kind == "flood-oversize" else 3000

    def datagram(i: int) -> bytes:
        if kind == "flood-garbage":
            return rng.randbytes(rng.randrange(1, 1500))
        g = genuine[i % len(genuine)]
        if kind == "flood-bitflip":
            bad = bytearray(g)
            bad[rng.randrange(len(bad))] ^= 1 << rng.randrange(8)
            return bytes(bad)
        if kind == "flood-truncated":
            return g[: rng.randrange(len(g))]
        if kind == "flood-oversize":
            return g[:30] + rng.randbytes(65000)
        return seal_session(forger, TO_ROBOT, sid, 1000 + i, {"t": "cmd", "id": 2, "cmd": {"cable": [4, 10]}})

    def flood() -> None:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 1 << 20)
            for i in range(count):
                s.sendto(datagram(i), server.address)
                if i % 100 == 0:
                    time.sleep(0.002)  # spread over the drive, without filling the robot's buffer at once

    before = len(server.executed)
    start = time.monotonic()
    attacker = threading.Thread(target=flood)
    attacker.start()
    controller = Controller(client, MODEL)
    try:
        roll_path(controller, PATH)
    finally:
        attacker.join(timeout=60)
        client.close()
    elapsed = time.monotonic() - start
    metrics = controller.finish()
    assert metrics["moves_done"] == len(PATH) - 1, metrics["stopped"]
    assert len(server.executed) - before == metrics["commands"]  # only the Controller's commands ran
    assert_executed_once(server)
    assert sum(server.refusals.values()) > 0 and elapsed < 60
    record(kind, count, f"0 executed; a {len(PATH) - 1}-move drive through the flood completed")


def test_a_flood_costs_a_few_log_lines_not_one_per_datagram(servers, caplog) -> None:
    server = servers(log_interval=3600.0)
    with caplog.at_level(logging.WARNING, logger="satplanner.robot.server"):
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            for i in range(10_000):
                s.sendto(os.urandom(64), server.address)
                if i % 200 == 0:
                    time.sleep(0.002)
        settled = [-1]

        def settled_down() -> bool:  # no more refusals coming (the kernel may drop some of a flood)
            before, settled[0] = settled[0], server.refusals["malformed"]
            time.sleep(0.3)
            return before == settled[0]

        assert wait_for(settled_down, 30)
        assert server.refusals["malformed"] > 1000
        server.stop()
    lines = [r for r in caplog.records if r.name == "satplanner.robot.server" and "refused" in r.getMessage()]
    assert len(lines) == 1 and lines[0].getMessage().startswith(f"refused {server.refusals['malformed']} datagrams")
    record("refusal-log", 10_000, f"{len(lines)} log line (counts per peer per interval)")


# --- replay and reflection ---------------------------------------------------------------------


def test_controller_datagrams_replayed_to_the_robot_run_nothing(servers, links) -> None:
    server = servers()
    link = links(server.address)
    client = RobotClient(link.address, KEY, FAST)
    controller = Controller(client, MODEL)
    client.connect()
    controller.start(PATH[0])
    assert controller.execute(PATH[1]).ok
    recorded = list(link.recorded["up"])[:5]  # the hello and the first commands of the session
    assert len(recorded) == 5
    for data in recorded:  # into the same session
        link.inject("up", data)
    # each one refused as a replay (but the hello, which gets its welcome again and keeps nothing alive)
    assert wait_for(lambda: server.refusals["replay"] >= len(recorded) - 1, 5)
    assert controller.execute(PATH[2]).ok
    client.close()
    for data in recorded:  # after it ended
        link.inject("up", data)
    second = RobotClient(link.address, KEY, FAST)
    second.connect()
    for data in recorded:  # into another session
        link.inject("up", data)
    time.sleep(0.2)
    second.close()
    assert controller.finish()["commands"] == 8 and len(server.executed) == 8
    assert_executed_once(server)
    assert server.refusals["replay"] + server.refusals["unknown-session"] >= 2 * len(recorded)
    record("replay-to-robot", 3 * len(recorded), "0 executed (replay, unknown session or old hello refused)")


def test_robot_datagrams_replayed_to_the_controller_are_refused(servers, links) -> None:
    server = servers()
    link = links(server.address)
    client = RobotClient(link.address, KEY, FAST)
    controller = Controller(client, MODEL)
    client.connect()
    controller.start(PATH[0])
    assert controller.execute(PATH[1]).ok
    recorded = list(link.recorded["down"])[:8]
    assert len(recorded) == 8

    def replay(direction: str, data: bytes) -> list[tuple[str, bytes]]:
        # before every robot datagram, all the old ones: stale acks claiming "done"
        return [*(("down", old) for old in recorded), (direction, data)] if direction == "down" else [(direction, data)]

    link.tamper = replay
    rejected = client.rejected
    for cell in PATH[2:]:
        assert controller.execute(cell).ok
    link.tamper = None
    client.close()
    replayed = client.rejected - rejected
    metrics = controller.finish()
    assert metrics["moves_done"] == len(PATH) - 1 and len(server.executed) == metrics["commands"]
    assert replayed >= len(recorded)
    assert server.previous.moves_done == metrics["moves_done"]
    record("replay-to-controller", len(recorded), "each replayed before every answer: all refused; the drive "
           "completed, its account the robot's")  # fmt: skip


def test_the_robots_own_datagrams_reflected_back_do_not_keep_a_dead_session(servers, links) -> None:
    server = servers()
    link = links(server.address)
    client = RobotClient(link.address, KEY, FAST)
    client.connect()
    client.ping()
    reflected = 0

    def reflect(direction: str, data: bytes) -> list[tuple[str, bytes]]:
        nonlocal reflected
        if direction == "down":
            reflected += 1
            return [("up", data), ("down", data)]  # bounced back to the robot as if from its Controller
        return [(direction, data)]

    link.tamper = reflect
    client.ping()
    client.abandon()  # the Controller dies: only the reflections reach the robot now
    old = list(link.recorded["down"])
    for i in range(200):
        link.inject("up", old[i % len(old)])
    silent_since = time.monotonic()
    assert wait_for(lambda: server.session is None, 3 * FAST.link_timeout)
    assert time.monotonic() - silent_since < FAST.link_timeout + 0.5
    assert server.previous.ended == "link-lost" and server.refusals["wrong-direction"] >= 1
    fresh = RobotClient(server.address, KEY, FAST)
    fresh.connect()  # a legitimate Controller gets in at once
    fresh.close()
    assert reflected > 0
    record("reflect-robot", 200, "refused (wrong direction); safe stop at the link timeout")


def test_the_controllers_own_datagrams_reflected_back_end_the_drive_in_bounded_time(servers, links) -> None:
    server = servers()
    link = links(server.address)
    client = RobotClient(link.address, KEY, FAST)
    controller = Controller(client, MODEL)
    client.connect()
    controller.start(PATH[0])
    assert controller.execute(PATH[1]).ok
    bounced = 0

    def reflect(direction: str, data: bytes) -> list[tuple[str, bytes]]:
        nonlocal bounced
        if direction == "up":
            bounced += 1
            return [("down", data)]  # back to the Controller, nothing reaches the robot
        return []

    link.tamper = reflect
    start = time.monotonic()
    report = controller.execute(PATH[2])
    elapsed = time.monotonic() - start
    client.close()
    assert not report.ok and "LinkError" in controller.stopped
    assert elapsed < FAST.link_timeout * 2 + FAST.connect_timeout + 1.0
    assert client.rejected >= 1
    assert controller.finish()["moves_done"] == 1
    assert bounced > 0
    record("reflect-controller", 1, "every datagram of a drive bounced: refused; link-lost in bounded time")


# --- loss, duplication, reordering from the first datagram -------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize(
    ("key", "faults"),
    [
        ("loss-20", Faults(loss=0.2)),
        ("loss-40", Faults(loss=0.4)),
        ("dup-reorder-20", Faults(duplicate=0.2, reorder=0.2)),
        ("dup-reorder-40", Faults(duplicate=0.4, reorder=0.4)),
    ],
)
def test_lossy_links_from_the_first_datagram(servers, links, key: str, faults: Faults) -> None:
    server = servers(timings=PATIENT)
    drives, path = 3, PATH[:4]
    for seed in range(drives):
        link = links(server.address, faults, seed)
        controller = drive(link.address, path, PATIENT)
        metrics = controller.finish()
        assert metrics["moves_done"] == len(path) - 1, metrics["stopped"]
        assert wait_for(lambda: server.session is None, 5)
        assert server.previous.moves_done == metrics["moves_done"]
    assert_executed_once(server)
    assert link.counts["up:in"] > 0
    tips = drives * 4 * (len(path) - 1)
    record(key, tips, f"{drives} of {drives} drives completed (handshake included), every tip once", "nothing")


def test_connect_and_ping_retry_under_loss(servers, links) -> None:
    """Thirty percent loss from the first datagram: the handshake and the heartbeat still get through."""
    server = servers()
    for seed in range(8):
        link = links(server.address, Faults(loss=0.3), seed)
        client = RobotClient(link.address, KEY, FAST)
        client.connect()
        assert client.ping() < FAST.link_timeout
        client.close()
        link.stop()
    assert not server.executed


def test_the_robots_count_is_believed_when_the_answers_to_a_last_tip_are_lost(servers, links) -> None:
    timings = Timings(retransmit=0.02, retransmit_max=0.08, heartbeat=0.08, link_timeout=1.0, connect_timeout=4.0)
    server = servers(timings=timings)
    link = links(server.address)

    class Blackout(RobotClient):
        def execute(self, command: CableCommand, abort=None) -> StepOutcome:
            if command.last and command.move == 1:  # every answer to it lost, for a while
                link.drop.add("down")
                threading.Timer(2.5, link.drop.discard, ("down",)).start()
            return super().execute(command, abort)

    controller = Controller(Blackout(link.address, KEY, timings), MODEL)
    try:
        roll_path(controller, PATH)
    finally:
        controller.actuators.close()
    metrics = controller.finish()
    assert controller.moves[1].ok and controller.moves[1].info.get("confirmed_by_robot")
    assert metrics["moves_done"] == 2 and controller.path[-1] == PATH[2]
    assert sum(e.step == 3 and not e.aborted for e in server.executed) == 2  # the robot did finish both
    assert link.counts["down:blacked-out"] > 0
    record("lost-last-ack", 1, "the Controller asked the robot and reported 2 of 2 moves done", "nothing")


def test_a_controller_refused_busy_gets_in_once_the_robot_is_free(servers) -> None:
    server = servers()
    first = RobotClient(server.address, KEY, FAST)
    first.connect()
    second = RobotClient(server.address, KEY, Timings(**{**FAST.__dict__, "connect_timeout": 4.0}))
    threading.Timer(0.5, first.close).start()
    welcome = second.connect()  # busy at first, then a fresh nonce gets the free robot
    assert welcome["previous"]["sid"] == first.last_sid and server.refusals["busy"] >= 1
    second.close()
    record("busy-then-free", 1, "the waiting Controller got in once the robot was free")


def test_forged_notices_do_not_fail_a_correct_key_handshake(servers, links) -> None:
    server = servers()
    forged = 0

    def forge(direction: str, data: bytes) -> list[tuple[str, bytes]]:
        nonlocal forged
        if direction == "up":  # answer every hello with forged refusals before the robot can
            forged += 5
            return [("down", notice("bad-signature"))] * 5 + [(direction, data)]
        return [(direction, data)]

    for _ in range(5):
        link = links(server.address, tamper=forge)
        client = RobotClient(link.address, KEY, FAST)
        client.connect()
        client.close()
        link.stop()
    # and with nobody answering but the forger, the message says only what is known
    dead = links(("127.0.0.1", free_port()), tamper=lambda d, data: [("down", notice("bad-signature"))])
    client = RobotClient(dead.address, KEY, FAST)
    with pytest.raises(LinkError, match="or someone on the network"):
        client.connect()
    client.close()
    assert forged >= 25
    record("forged-notice", 5, "5 forged notices per hello: 5 of 5 handshakes succeeded; with no robot the "
           "error says 'the robot, or someone on the network'")  # fmt: skip


# --- kills and recovery ------------------------------------------------------------------------


@pytest.mark.slow
def test_kill_9_of_the_controller_at_every_tip_then_recover_and_drive(servers) -> None:
    """``drive`` killed while tip k+1 runs (k = 1..4 of a move): the robot aborts it at the link timeout.

    Tips take longer than the robot's link timeout then, so the robot rests after exactly k tips;
    the next ``drive`` (tips instant now) recovers first when k is odd, then drives its path.
    """
    timings = Timings(retransmit=0.02, retransmit_max=0.08, heartbeat=0.08, link_timeout=0.5, connect_timeout=1.5)
    server = servers(timings=timings)
    host, port = server.address
    runner = CliRunner()
    faces = []
    for tips in (1, 2, 3, 4):
        server.actuators.step_time = 0.7
        before = len(server.executed)

        def tipped(before: int = before, tips: int = tips) -> bool:
            return len(server.executed) - before >= tips

        drive_proc = satplanner("robot", "drive", "--robot", f"{host}:{port}", "--path", "0,0;1,0;2,0",
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
        try:
            assert wait_for(tipped, 60)
        finally:
            drive_proc.send_signal(signal.SIGKILL)
            drive_proc.wait(timeout=30)
        assert wait_for(lambda: server.session is None, 10 * timings.link_timeout)
        assert server.previous.commands_done == tips and server.previous.ended == "link-lost"
        faces.append(MODEL.robot.is_equilateral(server.actuators.face()))
        server.actuators.step_time = 0.0
        ok = runner.invoke(app, ["robot", "drive", "--robot", f"{host}:{port}", "--path", "0,0;1,0", "--json"],
                           env={KEY_ENV: KEY_HEX})  # fmt: skip
        assert ok.exit_code == 0, ok.output
        report = json.loads(ok.output)
        assert report["moves_done"] == 1 and report["recovered"] == (tips % 2 == 1)
    assert faces == [False, True, False, True]  # odd tips leave it between cells
    assert_executed_once(server)
    record("kill-controller", 4, "4 of 4 recovered (2 needed a recovery tip) and drove", "nothing")


@pytest.mark.slow
def test_kill_9_of_the_robot_mid_drive_then_a_new_robot_drives(tmp_path) -> None:
    port = free_port()

    def serve() -> subprocess.Popen[str]:
        proc = satplanner("robot", "serve", "--bind", f"127.0.0.1:{port}", "--step-time", "0.05",
                          "--link-timeout", "1.0", stderr=subprocess.PIPE)  # fmt: skip
        assert proc.stderr is not None
        deadline = time.monotonic() + 60
        while "serving" not in proc.stderr.readline():
            assert time.monotonic() < deadline and proc.poll() is None
        return proc

    first = serve()
    timings = Timings(retransmit=0.02, retransmit_max=0.08, heartbeat=0.08, link_timeout=1.0, connect_timeout=1.5)
    killed_at = random.Random(7).randrange(3, 12)

    class Killer(RobotClient):
        done = 0

        def execute(self, command, abort=None):
            if self.done == killed_at:
                first.send_signal(signal.SIGKILL)
            self.done += 1
            return super().execute(command, abort)

    start = time.monotonic()
    controller = drive(("127.0.0.1", port), PATH, timings, Killer(("127.0.0.1", port), KEY, timings))
    assert controller.stopped and "LinkError" in controller.stopped
    assert time.monotonic() - start < 20
    first.communicate(timeout=30)
    second = serve()
    try:
        again = drive(("127.0.0.1", port), PATH, timings)
        assert again.finish()["moves_done"] == len(PATH) - 1
    finally:
        second.terminate()
        second.communicate(timeout=30)
    record("kill-robot", 1, "the Controller stopped with link-lost; the restarted robot drove the path")


# --- a long session ----------------------------------------------------------------------------


class Instant(Actuators):
    """A robot whose every command completes at once, on the same face (protocol load only)."""

    def __init__(self) -> None:
        self.trace = []

    def face(self):
        return START

    def execute(self, command, abort=None) -> StepOutcome:
        return StepOutcome(START, True, command.contract_to, 0.0, (0.0, 0.0, 0.4))

    def safe_stop(self) -> None:
        pass


@pytest.mark.slow
def test_a_10000_move_session_and_the_next_hello(servers) -> None:
    # What is tested is the session's length and the welcome's size, not the link's timing: a generous link timeout
    # keeps a pause of a second or more on a loaded machine from ending the session midway.
    patient = replace(FAST, link_timeout=15.0, connect_timeout=15.0)
    server = RobotServer(Instant(), KEY, ("127.0.0.1", 0), patient).start()
    try:
        client = RobotClient(server.address, KEY, patient)
        client.connect()
        cable = MODEL.rolls(START)[0].first.cable
        moves = 10_000
        for move in range(moves):
            client.execute(CableCommand.for_tip(MODEL.robot.params, cable, True, move=move, step=0, last=True))
        assert client.status()["moves_done"] == moves
        client.close()
        welcome = RobotClient(server.address, KEY, patient).connect()  # the welcome that used to outgrow a datagram
        assert welcome["previous"]["moves_done"] == moves and welcome["previous"]["commands_done"] == moves
        assert server.largest_sent <= MAX_DATAGRAM
    finally:
        server.stop()
    record("long-session", moves, f"largest datagram {server.largest_sent} bytes; the next hello welcomed")


def test_a_reply_that_cannot_fit_is_replaced_by_an_error_and_the_server_lives(servers) -> None:
    server = servers()
    server.add_request("big", "blob", lambda session, message: {"data": "x" * 5000})
    client = RobotClient(server.address, KEY, FAST)
    client.connect()
    with pytest.raises(LinkError, match="too-large"):
        client.request("big", reply="blob")
    assert client.ping() < 1  # still serving
    client.close()


def test_new_request_types_are_easy_to_add(servers) -> None:
    server = servers()
    server.add_request("where", "pose", lambda session, message: {"face": list(server.actuators.face())})
    with pytest.raises(ValueError, match="taken"):
        server.add_request("cmd", "x", lambda s, m: {})
    client = RobotClient(server.address, KEY, FAST)
    assert client.request("where", reply="pose")["face"] == list(START)
    client.close()


def test_the_controller_refuses_each_robot_datagram_a_second_time(servers, links) -> None:
    server = servers()
    link = links(server.address)
    client = RobotClient(link.address, KEY, FAST)
    client.connect()
    client.ping()
    for old in list(link.recorded["down"]):  # every answer it already read
        assert client._verify(old) is None
    assert client.rejected >= 2
    client.close()
