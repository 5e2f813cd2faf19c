"""The Controller's side of the LAN protocol: a robot on the network as :class:`Actuators`.

:class:`RobotClient` opens a session (``hello`` → ``welcome``, which fixes the session's keys),
then carries out one command at a time, stop-and-wait: it sends the command, retransmits it
(with a fresh sequence number, the same command id) until the robot acknowledges it, then polls
with heartbeats until the robot reports it done. Everything it sends is retransmitted until
answered, within the link timeout: the ``hello`` (with a fresh nonce after a ``busy``), every
request (:meth:`RobotClient.request`: heartbeats, and any request type a robot adds), the
commands and the ``bye``. Silence for the link timeout, a robot that no longer knows the
session (it restarted) or a refused key end in a :class:`~satplanner.robot.protocol.LinkError`,
which the Controller turns into a stop with the list of moves done — after asking the robot
for its own count (:meth:`RobotClient.moves_completed`).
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
    HELLO,
    MAX_DATAGRAM,
    NOTE,
    ROBOT_TYPES,
    TO_CONTROLLER,
    TO_ROBOT,
    HandshakeKeys,
    LinkError,
    ProtocolError,
    ReplayWindow,
    SessionKeys,
    Timings,
    new_nonce,
    open_frame,
    read_frame,
    read_notice,
    seal_handshake,
    seal_session,
)

log = logging.getLogger("satplanner.robot.client")

_ERRORS = frozenset({"error"})
_HANDSHAKE_NOTES = frozenset({"challenge", "error"})
_WELCOME = frozenset({"welcome"})


class RobotClient(Actuators):
    """A robot at ``address`` (host, port), driven over UDP with the shared ``key``."""

    def __init__(self, address: tuple[str, int], key: bytes, timings: Timings | None = None) -> None:
        try:
            self.address = (socket.gethostbyname(address[0]), int(address[1]))
        except OSError:
            raise InputError(f"unknown robot host {address[0]!r}") from None
        self.key = key
        self.handshake = HandshakeKeys.derive(key)
        self.timings = timings or Timings()
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sid: str | None = None
        self.keys: SessionKeys | None = None
        self.last_sid: str | None = None
        """The session of the latest welcome (kept after the session ends, to match its summary)."""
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
        self.said: dict[str, int] = {}
        """Per session of ours: the cable commands carried out, as the robot last told us."""
        self.heard: dict[str, int] = {}
        """Per session of ours: the cable commands whose completion we heard."""

    @property
    def where(self) -> str:
        """``host:port`` of the robot, for messages."""
        return f"{self.address[0]}:{self.address[1]}"

    # --- session --------------------------------------------------------------------------------

    def connect(self) -> dict[str, Any]:
        """Open a session; returns the robot's welcome (face, timings, what the previous session did).

        The ``hello`` is answered by the robot's challenge, and sent again with its cookie; that
        one is retransmitted (same nonce and cookie, so the robot can answer a lost welcome again)
        until the connect timeout. After a ``busy`` the next ``hello`` has a fresh nonce (and needs
        a fresh challenge), so a Controller that waited for the robot to be free gets in. A refusal
        notice is only a hint (anyone can send one): the handshake goes on, and the notice is
        reported only if no authenticated answer came.
        """
        t = self.timings
        nonce, cookie = new_nonce(), None
        deadline = time.monotonic() + t.connect_timeout
        wait, busy, refused = t.retransmit, False, False
        while time.monotonic() < deadline:
            hello = {"t": "hello", "nonce": nonce} | ({"cookie": cookie} if cookie else {})
            self._sendto(seal_handshake(self.handshake.hello, HELLO, None, hello))
            end = min(deadline, time.monotonic() + wait)
            challenged = False
            while not challenged and (left := end - time.monotonic()) > 0:
                data = self._recv(left)
                if data is None:
                    break
                if read_notice(data) == "bad-signature":
                    refused = True
                    continue
                message = self._handshake_answer(data, nonce)
                if message is None:
                    continue
                if message["t"] == "challenge":  # answer it at once (a duplicate of it changes nothing)
                    challenged = isinstance(message.get("cookie"), str) and message["cookie"] != cookie
                    cookie = message["cookie"] if challenged else cookie
                elif message["t"] == "error":  # busy: wait, then try again as a new Controller
                    busy, nonce, cookie = message.get("reason") == "busy", new_nonce(), None
                else:
                    return self._open(message, nonce)
            wait = t.retransmit if challenged else min(2 * wait, t.retransmit_max)
        if busy:
            raise LinkError("busy", f"the robot at {self.where} is busy with another controller")
        if refused:
            raise LinkError(
                "bad-key",
                f"no authenticated answer from the robot at {self.where}, and the robot (or someone on the "
                "network) refused our signature: is it the robot's key (wrong key)?",
            )
        raise LinkError(
            "no-answer",
            f"no authenticated answer from the robot at {self.where} within {t.connect_timeout:g} s "
            "(is it serving, and is the key right?)",
        )

    def _handshake_answer(self, data: bytes, nonce: str) -> dict[str, Any] | None:
        """A welcome for ``nonce`` (sealed under the keys it implies), or a challenge or ``busy`` for it; else None."""
        try:
            frame = read_frame(data)
            if frame.kind == TO_CONTROLLER:
                keys = SessionKeys.derive(self.key, nonce, frame.sid)
                message = open_frame(keys.to_controller, frame, _WELCOME)
                message["keys"] = keys
            elif frame.kind == NOTE:
                message = open_frame(self.handshake.note, frame, _HANDSHAKE_NOTES)
            else:
                raise ProtocolError("wrong-direction", f"frame kind {frame.kind}")
        except ProtocolError as exc:
            self.rejected += 1
            log.debug("dropped datagram during the handshake: %s", exc)
            return None
        return message if message.get("nonce") == nonce else None

    def _open(self, message: dict[str, Any], nonce: str) -> dict[str, Any]:
        if not self.timings.heartbeat < float(message["link_timeout"]):
            raise LinkError("timings", f"the robot's link timeout ({message['link_timeout']} s) is not "
                            f"above our heartbeat interval ({self.timings.heartbeat} s)")  # fmt: skip
        self.keys = message.pop("keys")
        previous = message.get("previous")
        if isinstance(previous, dict) and isinstance(previous.get("commands_done"), int):
            self._robot_said(str(previous.get("sid")), previous["commands_done"])
        self.sid = self.last_sid = message["sid"]
        self.said.setdefault(self.sid, 0)
        self.seq, self.sent, self.window, self.next_id = 0, set(), ReplayWindow(), 1
        self.window.accept(message["seq"])
        self.welcome = message
        self._face = tuple(message["face"])  # type: ignore[assignment]
        log.info("session %s with %s", self.sid, self.where)
        self._start_keepalive()
        return message

    def observe(self) -> RobotState | None:
        """The pose the robot reported in its welcome, if it can measure itself (a simulation can).

        Only until the first command of the session: after it the welcome's pose is stale.
        """
        pose = self.welcome.get("pose")
        if self._face is None or not isinstance(pose, dict) or self.next_id > 1:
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

    def request(self, kind: str, fields: dict[str, Any] | None = None, reply: str = "status") -> dict[str, Any]:
        """Send request ``kind`` and return the robot's ``reply`` to it, retransmitting within the link timeout.

        Each retransmission has a fresh sequence number; an answer to any of them counts. A
        refusal (``error``) of it raises LinkError, as does silence for the link timeout.
        """
        if self.sid is None:
            self.connect()
        t = self.timings
        deadline = time.monotonic() + t.link_timeout
        wait, mine, types = t.retransmit, set(), ROBOT_TYPES | {reply}
        while (now := time.monotonic()) < deadline:
            self._send({"t": kind, **(fields or {})})
            mine.add(self.seq)
            end = min(deadline, now + wait)
            while (left := end - time.monotonic()) > 0:
                data = self._recv(left)
                message = None if data is None else self._verify(data, types)
                if message is None or message.get("re") not in mine:
                    continue
                if message["t"] == "error":
                    self._refused(message, f"request {kind}")
                if message["t"] == reply:
                    return message
            wait = min(2 * wait, t.retransmit_max)
            self.retransmissions += 1
        raise LinkError("link-lost", f"no answer to {kind} from the robot at {self.where} within {t.link_timeout:g} s")

    def ping(self) -> float:
        """Round-trip time (seconds) of a heartbeat, retransmitted until answered; LinkError after the link timeout."""
        if self.sid is None:
            self.connect()
        start = time.monotonic()
        self.request("hb")
        return time.monotonic() - start

    def status(self) -> dict[str, Any]:
        """The robot's heartbeat answer: running, done, next id, face, its own ``moves_done`` count."""
        return self.request("hb")

    def moves_completed(self) -> int | None:
        """The robot's own count of the moves completed in our latest session; None if it cannot say.

        Asked in the session if it still works; else from a new session's welcome, whose
        ``previous`` summary is ours if the robot did not restart meanwhile.
        """
        if self.last_sid is None:
            return None
        ours = self.last_sid
        if self.sid == ours:
            try:
                return int(self.status()["moves_done"])
            except (LinkError, KeyError, TypeError, ValueError):
                pass
        self._stop_keepalive()
        self.sid = None
        try:
            previous = self.connect().get("previous")
        except LinkError:
            return None
        if isinstance(previous, dict) and previous.get("sid") == ours and isinstance(previous.get("moves_done"), int):
            return int(previous["moves_done"])
        return None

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
                outcome = self._outcome(result, cid)
                if self.sid is not None:
                    self.heard[self.sid] = self.heard.get(self.sid, 0) + 1
                return outcome
            if message["t"] == "ack" and message.get("id") == cid:
                running, wait = True, t.retransmit
                due = time.monotonic() + wait
            elif message["t"] == "status" and message.get("running") != cid and message.get("next") == cid:
                running = False  # the robot never got the command: send it again now
                due = time.monotonic()

    def _poll(self, cid: int, body: dict[str, Any], running: bool) -> None:
        """Retransmit the command (not yet acknowledged) or ask how it is going (running)."""
        if running:
            self._send({"t": "hb"})
        else:
            self._send({"t": "cmd", "id": cid, "cmd": body})
            self.retransmissions += 1

    def _refused(self, message: dict[str, Any], what: str) -> None:
        reason = message.get("reason")
        if reason == "unknown-session":
            raise LinkError("robot-restarted", f"the robot at {self.where} no longer knows our session (restarted?)")
        raise LinkError(str(reason), f"the robot at {self.where} refused {what}: {reason}")

    def _result_for(self, message: dict[str, Any], cid: int) -> dict[str, Any] | None:
        """The result of command ``cid`` if ``message`` reports it done; LinkError on a refusal."""
        if message["t"] == "error":
            self._refused(message, f"command {cid}")
        if message["t"] == "ack" and message.get("id") == cid and message.get("state") in ("done", "failed"):
            result = message.get("result")
        elif message["t"] == "status" and isinstance(message.get("done"), dict) and message["done"].get("id") == cid:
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

    def _robot_said(self, sid: str, commands: int) -> None:
        """The robot counts ``commands`` carried out in our session ``sid`` (its counts only grow)."""
        if sid in self.said:
            self.said[sid] = max(self.said[sid], commands)

    def commands_completed(self) -> int:
        """The cable commands the robot carried out for us, over every session we opened.

        Per session, the robot's own count as it last told us (a status, the answer to ``bye``, or
        the next welcome's summary of it), or the commands whose completion we heard if more: a
        command whose answer was lost counts once the robot has said so. A session the robot
        forgot (it restarted) counts what we heard of it.
        """
        return sum(max(said, self.heard.get(sid, 0)) for sid, said in self.said.items())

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
        """Ask the robot to stop safely and end the session (``bye``, retransmitted within the link timeout).

        Best effort: the robot stops anyway when the link goes silent.
        """
        self._stop_keepalive()
        if self.sid is None:
            return
        try:
            self.request("bye", reply="closed")
        except LinkError as exc:
            log.info("bye not answered: %s", exc)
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
            if self.sid is None or self.keys is None:
                raise LinkError("no-session", f"no session with the robot at {self.where}")
            self.seq += 1
            self.sent.add(self.seq)
            if len(self.sent) > 4096:  # only recent numbers can still be answered
                self.sent = {n for n in self.sent if n > self.seq - 1024}
            self._last_send = time.monotonic()
            self._sendto(seal_session(self.keys.to_robot, TO_ROBOT, self.sid, self.seq, message))

    def _sendto(self, data: bytes) -> None:
        try:
            self.sock.sendto(data, self.address)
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

    def _verify(self, data: bytes, types: frozenset[str] = ROBOT_TYPES) -> dict[str, Any] | None:
        """The message if it is authentic, of this session, from the robot and fresh; None (counted) otherwise.

        Session messages must pass the session's robot-to-controller key and the replay window;
        the robot's session-less answers (``unknown-session``) its handshake key, our session id
        and one of our recent sequence numbers in ``re``.
        """
        try:
            frame = read_frame(data)
            if frame.sid != self.sid or self.keys is None:
                raise ProtocolError("unknown-session", "not our session")
            if frame.kind == TO_CONTROLLER:
                message = open_frame(self.keys.to_controller, frame, types)
                if not self.window.accept(message["seq"]):
                    raise ProtocolError("replay", f"seq {message['seq']} seen or too old")
            elif frame.kind == NOTE:
                message = open_frame(self.handshake.note, frame, _ERRORS)
                if message.get("re") not in self.sent:
                    raise ProtocolError("replay", "answers none of our datagrams")
            else:
                raise ProtocolError("wrong-direction", f"frame kind {frame.kind}")
        except ProtocolError as exc:
            self.rejected += 1
            log.debug("dropped datagram from the robot: %s", exc)
            return None
        if message["t"] in ("status", "closed") and isinstance(message.get("commands_done"), int):
            self._robot_said(message["sid"], message["commands_done"])
        return message
