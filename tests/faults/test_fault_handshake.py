"""Recorded hellos replayed to the robot, across a restart and after ``busy``: they open nothing.

Before the robot's challenge, a hello recorded earlier opened a session on a restarted robot (it
had forgotten the nonces it had seen), as did a hello once answered ``busy``; each such session
kept the legitimate Controllers out (``busy``) until its link timeout. And the limit of the
``unknown-session`` answer, which no robot can bind to a session it forgot: another robot sharing
the key can stop a Controller with it (moves exact); with one key per robot it is refused.
"""

from __future__ import annotations

import socket
import time

import pytest
from fault_robot import FAST, KEY, MODEL, free_port
from fault_table import record

from satplanner.robot.client import RobotClient
from satplanner.robot.controller import Controller
from satplanner.robot.keys import new_key
from satplanner.robot.protocol import (
    HELLO,
    NOTE,
    TO_ROBOT,
    HandshakeKeys,
    LinkError,
    ProtocolError,
    Timings,
    read_frame,
    seal_handshake,
)
from satplanner.world.hexgrid import neighbor

SESSIONS = 6
PATH = [(0, 0)]
for _d in (0, 0, 1, 2):
    PATH.append(neighbor(PATH[-1], _d))


def hellos(datagrams) -> list[bytes]:
    """The hello datagrams among ``datagrams`` (with and without the robot's cookie)."""
    out = []
    for data in datagrams:
        try:
            if read_frame(data).kind == HELLO:
                out.append(data)
        except ProtocolError:  # not a protocol datagram
            continue
    return out


def replay(datagrams: list[bytes], target: tuple[str, int], rounds: int = 3) -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        for _ in range(rounds):
            for data in datagrams:
                s.sendto(data, target)
            time.sleep(0.05)
    return rounds * len(datagrams)


def connect_in(address: tuple[str, int]) -> float:
    """Seconds a legitimate Controller takes to open a session (and it closes it)."""
    client = RobotClient(address, KEY, FAST)
    start = time.monotonic()
    client.connect()
    took = time.monotonic() - start
    client.close()
    return took


def test_recorded_hellos_open_nothing_after_a_restart_or_a_busy(servers, links) -> None:
    port = free_port()
    first = servers(bind=("127.0.0.1", port))
    link = links(first.address)
    for _ in range(SESSIONS):  # six sessions, their hellos recorded on the path
        connect_in(link.address)
    holder = RobotClient(first.address, KEY, FAST)
    holder.connect()
    waiting = RobotClient(link.address, KEY, Timings(**{**FAST.__dict__, "connect_timeout": 0.5}))
    with pytest.raises(LinkError, match="busy"):
        waiting.connect()  # refused busy: its hellos are recorded too
    waiting.close()
    holder.close()
    recorded = hellos(link.recorded["up"])
    assert len(recorded) >= 2 * SESSIONS + 2 and first.refusals["busy"] >= 1

    tried = replay(recorded, first.address)  # the same robot, free now: the busy hellos included
    assert first.session is None and first.refusals["replay"] > 0
    first.stop()
    restarted = servers(bind=("127.0.0.1", port))  # a new run of the robot, on the same address
    tried += replay(recorded, restarted.address)
    time.sleep(0.1)
    assert restarted.session is None and restarted.previous is None  # nothing opened
    waits = [connect_in(restarted.address) for _ in range(3)]  # and nobody is kept out
    assert max(waits) < 0.5 and restarted.refusals["busy"] == 0, waits
    outcome = f"{len(recorded)} recorded hellos (of {SESSIONS} sessions and a busy one), replayed to the free robot"
    record("replayed-hellos", tried, outcome + " and to it restarted: 0 sessions opened; 3 of 3 drivers got in at once")


FORGED = 20


def forged_unknown_session(key: bytes, link) -> None:
    """Answer the Controller's next :data:`FORGED` datagrams with ``unknown-session`` notes sealed under ``key``'s
    handshake key, as another robot holding that key, having seen them, could."""
    forged = 0

    def forge(direction: str, data: bytes) -> list[tuple[str, bytes]]:
        nonlocal forged
        if direction != "up" or forged >= FORGED or (frame := read_frame(data)).kind != TO_ROBOT:
            return [(direction, data)]
        forged += 1
        note = {"t": "error", "re": frame.seq, "reason": "unknown-session"}
        return [(direction, data), ("down", seal_handshake(HandshakeKeys.derive(key).note, NOTE, frame.sid, note))]

    link.tamper = forge


@pytest.mark.parametrize("shared", [True, False], ids=["one-key-shared", "one-key-per-robot"])
def test_unknown_session_notes_from_another_robot(servers, links, shared: bool) -> None:
    server = servers()
    link = links(server.address)
    client = RobotClient(link.address, KEY, FAST)
    controller = Controller(client, MODEL)
    client.connect()
    controller.start(PATH[0])
    assert controller.execute(PATH[1]).ok
    forged_unknown_session(KEY if shared else bytes.fromhex(new_key()), link)
    for cell in PATH[2:]:
        controller.execute(cell)
    link.tamper = None
    client.close()
    metrics = controller.finish()
    done = sum(e.step == 3 and not e.aborted for e in server.executed)
    assert metrics["moves_done"] == done  # moves exact either way: a note moves nothing
    if shared:
        assert controller.stopped and "no longer knows our session" in controller.stopped
    else:
        assert metrics["moves_done"] == len(PATH) - 1 and client.rejected > 0
    record(f"notice-{'shared' if shared else 'own'}-key", FORGED, "the Controller stopped (robot-restarted), its moves "
           "the robot's" if shared else "refused (other key): the drive completed")  # fmt: skip
