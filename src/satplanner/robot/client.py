"""The Controller's side of the LAN protocol: a robot on the network as :class:`Actuators`.

:class:`RobotClient` opens a session (``hello`` → ``welcome``), then carries out one command
at a time, stop-and-wait: it sends the command, retransmits it (with a fresh sequence number,
the same command id) until the robot acknowledges it, then polls with heartbeats until the
robot reports it done. Silence for the link timeout, a robot that no longer knows the session
(it restarted) or a refused key end in a :class:`~satplanner.robot.protocol.LinkError`, which
the Controller turns into a stop with the list of moves done.
"""

from __future__ import annotations

import logging
import socket
import threading
import time
from typing import Any

import numpy as np

from satplanner.errors import InputError
from satplanner.robot.actuators import Actuators, TraceSample
from satplanner.robot.commands import CableCommand, StepOutcome
from satplanner.robot.kinematics import Pose, RobotState
from satplanner.robot.model import Face
from satplanner.robot.protocol import (
    MAX_DATAGRAM,
    ROBOT_TYPES,
    LinkError,
    ProtocolError,
    ReplayWindow,
    Timings,
    decode,
    encode,
    new_nonce,
    read_notice,
)

log = logging.getLogger("satplanner.robot.client")


class RobotClient(Actuators):
    """A robot at ``address`` (host, port), driven over UDP with the shared ``key``."""

    def __init__(self, address: tuple[str, int], key: bytes, timings: Timings | None = None) -> None:
        try:
            self.address = (socket.gethostbyname(address[0]), int(address[1]))
        except OSError:
            raise InputError(f"unknown robot host {address[0]!r}") from None
        self.key = key
        self.timings = timings or Timings()
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sid: str | None = None
        self.seq = 0
        self.sent: set[int] = set()
        self.window = ReplayWindow()
        self.next_id = 1
        self.welcome: dict[str, Any] = {}
        self._face: Face | None = None
        self.trace: list[TraceSample] = []
        self.clock = 0.0
        self.retransmissions = 0
        self._send_lock = threading.Lock()
        self._last_send = 0.0
        self._keepalive_stop = threading.Event()
        self._keepalive: threading.Thread | None = None
        self.rejected = 0
        """Datagrams dropped because they failed verification (bad tag, replay, other session)."""

    @property
    def where(self) -> str:
        """``host:port`` of the robot, for messages."""
        return f"{self.address[0]}:{self.address[1]}"

    # --- session --------------------------------------------------------------------------------

    def connect(self) -> dict[str, Any]:
        """Open a session; returns the robot's welcome (face, timings, what the previous session did)."""
        nonce = new_nonce()
        deadline = time.monotonic() + self.timings.connect_timeout
        wait, busy = self.timings.retransmit, False
        while time.monotonic() < deadline:
            self._send_raw({"t": "hello", "seq": 0, "nonce": nonce})
            end = min(deadline, time.monotonic() + wait)
            while (left := end - time.monotonic()) > 0:
                data = self._recv(left)
                if data is None:
                    break
                reason = read_notice(data)
                if reason == "bad-signature":
                    raise LinkError("bad-key", f"the robot at {self.where} refused our signature: wrong key")
                message = self._verify(data, handshake=True)
                if message is None or message.get("nonce") != nonce:
                    continue
                if message["t"] == "error":
                    busy = message.get("reason") == "busy"
                    continue
                if message["t"] == "welcome":
                    if not self.timings.heartbeat < float(message["link_timeout"]):
                        raise LinkError("timings", f"the robot's link timeout ({message['link_timeout']} s) is not "
                                        f"above our heartbeat interval ({self.timings.heartbeat} s)")  # fmt: skip
                    self.sid = message["sid"]
                    self.window.accept(message["seq"])
                    self.welcome = message
                    self._face = tuple(message["face"])  # type: ignore[assignment]
                    log.info("session %s with %s", self.sid, self.where)
                    self._start_keepalive()
                    return message
            wait = min(2 * wait, self.timings.retransmit_max)
        if busy:
            raise LinkError("busy", f"the robot at {self.where} is busy with another controller")
        raise LinkError(
            "no-answer",
            f"no authenticated answer from the robot at {self.where} within {self.timings.connect_timeout:g} s "
            "(is it serving, and is the key right?)",
        )

    def observe(self) -> RobotState | None:
        """The pose the robot reported in its welcome, if it can measure itself (a simulation can)."""
        pose = self.welcome.get("pose")
        if self._face is None or not isinstance(pose, dict):
            return None
        try:
            rotation = np.array(pose["rotation"], dtype=float).reshape(3, 3)
            translation = np.array(pose["translation"], dtype=float).reshape(3)
        except (KeyError, TypeError, ValueError):
            return None
        return RobotState(self._face, Pose(rotation, translation))

    def face(self) -> Face:
        if self._face is None:
            self.connect()
        assert self._face is not None
        return self._face

    def execute(self, command: CableCommand, abort: threading.Event | None = None) -> StepOutcome:
        """Have the robot carry out ``command`` exactly once; LinkError if the link fails.

        Until the robot acknowledges the command it is retransmitted; once it runs, heartbeats
        poll for its end. Both wait the retransmission timeout, doubling on silence.
        """
        if self.sid is None:
            self.connect()
        cid, body = self.next_id, command.to_dict()
        t = self.timings
        self._send({"t": "cmd", "id": cid, "cmd": body})
        last_heard = time.monotonic()
        due, wait, running = last_heard + t.retransmit, t.retransmit, False
        while True:
            now = time.monotonic()
            if now - last_heard > t.link_timeout:
                raise LinkError("link-lost", f"no authenticated answer from the robot at {self.where} "
                                f"for {t.link_timeout:g} s during command {cid}")  # fmt: skip
            data = self._recv(max(0.0, min(due, last_heard + t.link_timeout) - now))
            message = None if data is None else self._verify(data)
            if message is None:
                if time.monotonic() >= due:
                    self._poll(cid, body, running)
                    wait = min(2 * wait, t.retransmit_max)
                    due = time.monotonic() + wait
                continue
            last_heard = time.monotonic()
            result = self._result_for(message, cid)
            if result is not None:
                self.next_id += 1
                return self._outcome(result, cid)
            if message["t"] == "ack" and message.get("id") == cid:
                running, wait = True, t.retransmit
                due = time.monotonic() + wait
            elif message["t"] == "hb" and message.get("running") != cid and message.get("next") == cid:
                running = False  # the robot never got the command: send it again now
                due = time.monotonic()

    def _poll(self, cid: int, body: dict[str, Any], running: bool) -> None:
        """Retransmit the command (not yet acknowledged) or ask how it is going (running)."""
        if running:
            self._send({"t": "hb"})
        else:
            self._send({"t": "cmd", "id": cid, "cmd": body})
            self.retransmissions += 1

    def ping(self) -> float:
        """Round-trip time (seconds) of one heartbeat; LinkError after the link timeout."""
        if self.sid is None:
            self.connect()
        start = time.monotonic()
        self._send({"t": "hb"})
        sent = self.seq
        while (left := start + self.timings.link_timeout - time.monotonic()) > 0:
            data = self._recv(left)
            message = None if data is None else self._verify(data)
            if message is not None and message["t"] == "hb" and message.get("re") == sent:
                return time.monotonic() - start
        raise LinkError("link-lost", f"no heartbeat answer from the robot at {self.where}")

    def _result_for(self, message: dict[str, Any], cid: int) -> dict[str, Any] | None:
        """The result of command ``cid`` if ``message`` reports it done; LinkError on a refusal."""
        if message["t"] == "error":
            reason = message.get("reason")
            if reason == "unknown-session":
                raise LinkError(
                    "robot-restarted", f"the robot at {self.where} no longer knows our session (restarted?)"
                )
            raise LinkError(str(reason), f"the robot at {self.where} refused command {cid}: {reason}")
        if message["t"] == "ack" and message.get("id") == cid and message.get("state") in ("done", "failed"):
            result = message.get("result")
        elif message["t"] == "hb" and isinstance(message.get("done"), dict) and message["done"].get("id") == cid:
            result = message["done"].get("result")
        else:
            return None
        if not isinstance(result, dict) or "error" in result:
            raise LinkError("actuator-fault", f"the robot could not carry out command {cid}: {result}")
        if result.get("aborted"):
            raise LinkError("safe-stop", f"the robot at {self.where} stopped safely during command {cid}")
        return result

    def _outcome(self, result: dict[str, Any], cid: int) -> StepOutcome:
        try:
            outcome = StepOutcome.from_dict(result)
        except Exception as exc:
            raise LinkError("malformed", f"the robot's result for command {cid} is malformed: {exc}") from None
        self._face = outcome.face
        self.clock += outcome.duration
        if outcome.centre is not None:
            self.trace.append(TraceSample(self.clock, *outcome.centre))
        return outcome

    def _start_keepalive(self) -> None:
        """Heartbeats while the Controller is busy elsewhere (e.g. planning), so the robot keeps the session."""
        if self._keepalive is not None:
            return
        self._keepalive_stop.clear()

        def beat() -> None:
            while not self._keepalive_stop.wait(self.timings.heartbeat / 2):
                if self.sid is not None and time.monotonic() - self._last_send >= self.timings.heartbeat:
                    try:
                        self._send({"t": "hb"})
                    except LinkError:
                        return

        self._keepalive = threading.Thread(target=beat, name="robot-heartbeat", daemon=True)
        self._keepalive.start()

    def _stop_keepalive(self) -> None:
        self._keepalive_stop.set()
        if self._keepalive is not None:
            self._keepalive.join(timeout=2)
            self._keepalive = None

    def safe_stop(self) -> None:
        """Ask the robot to stop safely and end the session (best effort: the robot stops anyway on silence)."""
        self._stop_keepalive()
        if self.sid is None:
            return
        self._send({"t": "bye"})
        end = time.monotonic() + 4 * self.timings.retransmit
        while (left := end - time.monotonic()) > 0:
            data = self._recv(left)
            message = None if data is None else self._verify(data, handshake=True)
            if message is not None and message["t"] == "bye":
                break
        self.sid = None

    def close(self) -> None:
        """End the session (bye) and release the socket."""
        try:
            self.safe_stop()
        finally:
            self.sock.close()

    def abandon(self) -> None:
        """Drop the socket without a word, as a crashed Controller would (for fault tests)."""
        self._stop_keepalive()
        self.sid = None
        self.sock.close()

    # --- datagrams ------------------------------------------------------------------------------

    def _send(self, message: dict[str, Any]) -> None:
        with self._send_lock:
            self.seq += 1
            self.sent.add(self.seq)
            if len(self.sent) > 4096:  # only recent numbers can still be answered
                self.sent = {n for n in self.sent if n > self.seq - 1024}
            self._last_send = time.monotonic()
            self._send_raw({**message, "sid": self.sid, "seq": self.seq})

    def _send_raw(self, message: dict[str, Any]) -> None:
        try:
            self.sock.sendto(encode(self.key, message), self.address)
        except OSError as exc:
            raise LinkError("send-failed", f"cannot send to the robot at {self.where}: {exc.strerror}") from None

    def _recv(self, timeout: float) -> bytes | None:
        self.sock.settimeout(max(timeout, 1e-4))
        try:
            data, source = self.sock.recvfrom(MAX_DATAGRAM + 1)
        except TimeoutError:
            return None
        except ConnectionError:  # ICMP port unreachable on some systems: same as silence
            return None
        return data if source[:2] == self.address else None

    def _verify(self, data: bytes, handshake: bool = False) -> dict[str, Any] | None:
        """The message if it is authentic, of this session and fresh; None (counted) otherwise.

        Outside a session (``handshake``) only messages tied to our nonce are expected; the
        robot's session-less errors carry seq 0 and must answer one of our sequence numbers.
        """
        try:
            message = decode(self.key, data, ROBOT_TYPES)
        except ProtocolError as exc:
            self.rejected += 1
            log.warning("dropped datagram from the robot: %s", exc)
            return None
        if handshake:
            return message
        if message.get("sid") != self.sid:
            self.rejected += 1
            return None
        re = message.get("re")
        if message["seq"] == 0 and re not in self.sent:
            self.rejected += 1
            return None
        if message["seq"] != 0 and not self.window.accept(message["seq"]):
            self.rejected += 1
            return None
        return message
