"""The robot side of the LAN protocol: an actuator board (simulated here) serving one Controller.

:class:`RobotServer` owns a UDP socket and an :class:`~satplanner.robot.actuators.Actuators`.
It accepts one session at a time, executes each command id once and in order (a duplicate or
retransmission is answered from the record, never executed again), answers requests
(heartbeats, and any request type added with :meth:`RobotServer.add_request`), and stops
safely (running command aborted, all cables to rest) when the session's link goes silent for
``link_timeout``, when the Controller says ``bye``, and when it shuts down. Every refused
datagram is counted in :attr:`RobotServer.refusals` and logged in aggregate, never executed;
every outgoing message is bounded by construction (counts, not lists), and one that would not
fit a datagram is replaced by an error instead of stopping the server.
"""

from __future__ import annotations

import contextlib
import logging
import socket
import threading
import time
from collections import Counter, deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from satplanner.errors import InputError
from satplanner.robot.actuators import Actuators
from satplanner.robot.commands import CableCommand
from satplanner.robot.protocol import (
    CLIENT_TYPES,
    HELLO,
    MAX_DATAGRAM,
    NOTE,
    NOTICE_MAGIC,
    TO_CONTROLLER,
    TO_ROBOT,
    Challenges,
    Frame,
    HandshakeKeys,
    ProtocolError,
    RateLimit,
    RefusalLog,
    ReplayWindow,
    SessionKeys,
    Timings,
    new_nonce,
    notice,
    open_frame,
    read_frame,
    seal_handshake,
    seal_session,
)

log = logging.getLogger("satplanner.robot.server")

Address = tuple[str, int]


@dataclass
class Session:
    """One Controller's session: its keys, its replay window, its commands and their results."""

    sid: str
    nonce: str
    address: Address
    last_heard: float
    keys: SessionKeys
    window: ReplayWindow = field(default_factory=ReplayWindow)
    seq: int = 0
    next_id: int = 1
    commands: dict[int, dict[str, Any]] = field(default_factory=dict)
    results: dict[int, dict[str, Any]] = field(default_factory=dict)
    running: int | None = None
    commands_done: int = 0
    aborted: int | None = None
    moves_done: int = 0
    last_move: int | None = None


RequestHandler = Callable[[Session, dict[str, Any]], dict[str, Any]]
"""Answers one request of a session: the reply's fields (they must fit one datagram)."""


@dataclass(frozen=True)
class SessionSummary:
    """What a finished session did; told to the next Controller in its welcome (fixed size).

    ``commands_done`` counts commands carried out to the end, ``moves_done`` the moves whose
    last command completed (``last_move`` the index of the latest); ``aborted`` is the id of
    the command a safe stop interrupted (its tip may or may not have happened: ``face`` says
    where the robot is).
    """

    sid: str
    commands_done: int
    moves_done: int
    last_move: int | None
    aborted: int | None
    ended: str
    face: list[int]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return dict(self.__dict__)


@dataclass(frozen=True)
class Executed:
    """One command the actuators carried out (for logs and tests)."""

    sid: str
    id: int
    move: int
    step: int
    aborted: bool


class RobotServer:
    """A robot speaking the protocol on ``bind`` (port 0 picks a free port; see :attr:`address`)."""

    def __init__(
        self,
        actuators: Actuators,
        key: bytes,
        bind: Address = ("127.0.0.1", 0),
        timings: Timings | None = None,
        notices_per_second: float = 20.0,
        log_interval: float = 10.0,
    ) -> None:
        if not key:
            raise InputError("the robot server refuses to start without a key")
        self.actuators = actuators
        self.key = key
        self.handshake = HandshakeKeys.derive(key)
        self.timings = timings or Timings()
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self.sock.bind(bind)
        except OSError as exc:
            self.sock.close()
            raise InputError(f"cannot bind {bind[0]}:{bind[1]}: {exc.strerror}") from None
        self.sock.settimeout(0.02)
        self.lock = threading.RLock()
        self.session: Session | None = None
        self.ended: Session | None = None
        """The session that ended last, kept to answer its Controller's ``bye`` again if the answer was lost."""
        self.previous: SessionSummary | None = None
        self.executed: deque[Executed] = deque(maxlen=65536)
        """The latest commands the actuators carried out (bounded: a robot serves for months)."""
        self.refusals: Counter[str] = Counter()
        self.refusal_log = RefusalLog(log, log_interval)
        self.largest_sent = 0
        """Size of the largest datagram sent so far (bytes), for tests of the bound."""
        self.challenges = Challenges(max(10.0, 2 * self.timings.connect_timeout))
        self.spent: dict[str, tuple[float, str]] = {}
        """Client nonces of hellos whose cookie was good, with when and what came of them (``opened``, ``busy``).

        Kept as long as a cookie lives: after that a replay of their hello fails its cookie anyway.
        """
        self._requests: dict[str, tuple[str, RequestHandler]] = {"hb": ("status", self._status)}
        self._abort = threading.Event()
        self._worker: threading.Thread | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._notices = RateLimit(notices_per_second)

    @property
    def address(self) -> Address:
        """The bound (host, port)."""
        host, port = self.sock.getsockname()[:2]
        return host, port

    def add_request(self, request: str, reply: str, handler: RequestHandler) -> None:
        """Answer Controller messages of type ``request`` with a ``reply`` message built by ``handler``.

        Requests must not change what the robot does (they may be retransmitted and are answered
        every time); ``handler`` runs under the server's lock in the serving thread.
        """
        if request in CLIENT_TYPES - {"hb"} or request in self._requests:
            raise ValueError(f"request type {request!r} is taken")
        self._requests[request] = (reply, handler)

    # --- lifecycle ------------------------------------------------------------------------------

    def start(self) -> RobotServer:
        """Bring the cables to rest and serve in a background thread."""
        self.actuators.safe_stop()
        self._thread = threading.Thread(target=self._loop, name="robot-server", daemon=True)
        self._thread.start()
        log.info("robot serving on %s:%d", *self.address)
        return self

    def serve_forever(self) -> None:
        """Serve in the calling thread until :meth:`stop` (e.g. from a signal handler) or Ctrl-C."""
        self.actuators.safe_stop()
        log.info("robot serving on %s:%d", *self.address)
        self._loop()

    def stop(self) -> None:
        """Stop safely and release the socket (waits for the background thread, if any)."""
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=10)

    def _loop(self) -> None:
        try:
            while not self._stop.is_set():
                try:
                    data, address = self.sock.recvfrom(MAX_DATAGRAM + 1)
                except TimeoutError:
                    data = b""
                except OSError:
                    break
                if data:
                    self._handle(data, address)
                self._watchdog()
                self.refusal_log.tick()
        finally:
            self._shutdown()

    def _shutdown(self) -> None:
        self._end_session("server-stop")
        self.actuators.safe_stop()
        self.sock.close()
        self.refusal_log.flush()
        log.info("robot stopped, cables at rest")

    # --- datagrams ------------------------------------------------------------------------------

    def _handle(self, data: bytes, address: Address) -> None:
        if data.startswith(NOTICE_MAGIC):
            return self._refuse("notice", address)
        try:
            frame = read_frame(data)
        except ProtocolError as exc:
            return self._refuse(exc.reason, address)
        if frame.kind == HELLO:
            try:
                message = open_frame(self.handshake.hello, frame, frozenset({"hello"}))
            except ProtocolError as exc:
                self._refuse(exc.reason, address)
                if exc.reason == "bad-signature":
                    self._send_notice("bad-signature", address)
                return None
            return self._hello(message, address)
        if frame.kind != TO_ROBOT:  # the robot's own kinds: reflected or misdirected
            return self._refuse("wrong-direction", address)
        with self.lock:
            session = self.session
            if session is None or frame.sid != session.sid:
                if self._closed_again(frame, address):
                    return None
                self._refuse("unknown-session", address)
                if self._notices.allow():  # unverifiable, so rate-limited like the notices
                    self._send_note({"t": "error", "re": frame.seq, "reason": "unknown-session"}, frame.sid, address)
                return None
            try:
                message = open_frame(session.keys.to_robot, frame, CLIENT_TYPES | set(self._requests))
            except ProtocolError as exc:
                return self._refuse(exc.reason, address)
            if not session.window.accept(message["seq"]):
                return self._refuse("replay", address)
            session.last_heard = time.monotonic()
            session.address = address
            if message["t"] == "cmd":
                return self._command(session, message)
            if message["t"] in self._requests:
                reply, handler = self._requests[message["t"]]
                return self._send(session, {"t": reply, "re": message["seq"], **handler(session, message)})
        # bye
        self._end_session("bye")
        self._send(session, {"t": "closed", "re": message["seq"], "commands_done": session.commands_done})
        return None

    def _closed_again(self, frame: Frame, address: Address) -> bool:
        """Answer a ``bye`` of the session that ended last with ``closed`` again (its answer was lost); whether it was.

        Verified under that session's keys and window, like any of its messages, so a replay gets
        nothing; it changes nothing either (the session is over, its summary fixed).
        """
        ended = self.ended
        if ended is None or frame.sid != ended.sid:
            return False
        try:
            message = open_frame(ended.keys.to_robot, frame, CLIENT_TYPES | set(self._requests))
        except ProtocolError:
            return False
        if message["t"] != "bye" or not ended.window.accept(message["seq"]):
            return False
        ended.address = address
        self._send(ended, {"t": "closed", "re": message["seq"], "commands_done": ended.commands_done})
        return True

    def _hello(self, message: dict[str, Any], address: Address) -> None:
        """The handshake (docs/protocol.md): a challenge first, a session only for a hello with a fresh cookie.

        A hello without a good cookie (none, forged, expired, or from before a restart) gets a
        challenge and opens nothing; a nonce whose hello carried a good cookie is spent: its
        retransmission gets the same answer (the welcome again from the session's address, or
        ``busy``), a replay of it nothing.
        """
        nonce = message.get("nonce")
        if not isinstance(nonce, str) or len(nonce) != 32 or not _is_hex(nonce):
            return self._refuse("malformed", address)
        with self.lock:
            self._forget_spent()
            session, (_, spent) = self.session, self.spent.get(nonce, (0.0, ""))
            fresh = self.challenges.check(nonce, message.get("cookie"))
            if spent == "opened":
                if fresh and session is not None and session.nonce == nonce and session.address == address:
                    return self._welcome(session)  # its welcome was lost; not a sign of life (it may be a replay)
                return self._refuse("replay", address)
            if not fresh:
                return self._send_note({"t": "challenge", "nonce": nonce, "cookie": self.challenges.issue(nonce)},
                                       None, address)  # fmt: skip
            if session is not None or spent == "busy":  # the Controller tries again with a fresh nonce
                self.spent[nonce] = (time.monotonic(), "busy")
                self._refuse("busy", address)
                return self._send_note({"t": "error", "nonce": nonce, "reason": "busy"}, None, address)
            self.spent[nonce] = (time.monotonic(), "opened")
            sid = new_nonce()
            self.session = Session(sid, nonce, address, time.monotonic(), SessionKeys.derive(self.key, nonce, sid))
            log.info("session %s opened by %s:%d", sid, *address)
            return self._welcome(self.session)

    def _forget_spent(self) -> None:
        """Drop the spent nonces whose cookies have expired (their hellos are refused by the cookie now)."""
        oldest = time.monotonic() - self.challenges.lifetime
        self.spent = {n: v for n, v in self.spent.items() if v[0] >= oldest}

    def _welcome(self, session: Session) -> None:
        state = self.actuators.observe()
        pose = None
        if state is not None:
            pose = {"rotation": state.pose.rotation.tolist(), "translation": state.pose.translation.tolist()}
        self._send(
            session,
            {
                "t": "welcome",
                "nonce": session.nonce,
                "heartbeat": self.timings.heartbeat,
                "link_timeout": self.timings.link_timeout,
                "face": list(self.actuators.face()),
                "pose": pose,
                "previous": self.previous.to_dict() if self.previous else None,
            },
        )

    def _command(self, session: Session, message: dict[str, Any]) -> None:
        cid, body = message.get("id"), message.get("cmd")
        if not isinstance(cid, int) or isinstance(cid, bool) or cid < 1 or not isinstance(body, dict):
            return self._reply_error(session, message, "bad-command")
        if cid in session.commands:
            if session.commands[cid] != body:
                return self._reply_error(session, message, "id-reuse")
            return self._ack(session, cid, message["seq"])  # duplicate or retransmission: never run twice
        if cid != session.next_id or session.running is not None:
            return self._reply_error(session, message, "out-of-order")
        try:
            command = CableCommand.from_dict(body)
        except InputError as exc:
            log.warning("refused command %d: %s", cid, exc)
            return self._reply_error(session, message, "bad-command")
        session.commands[cid] = body
        session.next_id += 1
        session.running = cid
        self._abort.clear()
        self._worker = threading.Thread(target=self._run, args=(session, cid, command), daemon=True)
        self._worker.start()
        return self._ack(session, cid, message["seq"])

    def _run(self, session: Session, cid: int, command: CableCommand) -> None:
        """Worker: execute one command, record it, tell the Controller at once."""
        try:
            outcome = self.actuators.execute(command, self._abort)
            result = outcome.to_dict()
        except Exception as exc:  # an actuator fault must not kill the server
            log.exception("command %d failed", cid)
            self.actuators.safe_stop()
            result = {"error": f"{type(exc).__name__}: {exc}"[:200]}
            outcome = None
        with self.lock:
            aborted = outcome is None or outcome.aborted
            self.executed.append(Executed(session.sid, cid, command.move, command.step, aborted))
            session.results[cid] = result
            session.running = None
            if aborted:
                session.aborted = session.aborted or cid
            else:
                session.commands_done += 1
            if command.last and not aborted:
                session.moves_done += 1
                session.last_move = command.move
            if self.session is session:
                self._ack(session, cid, None)

    def _ack(self, session: Session, cid: int, re: int | None) -> None:
        if cid in session.results:
            result = session.results[cid]
            state = "failed" if "error" in result else "done"
            self._send(session, {"t": "ack", "re": re, "id": cid, "state": state, "result": result})
        else:
            self._send(session, {"t": "ack", "re": re, "id": cid, "state": "running", "result": None})

    def _status(self, session: Session, _message: dict[str, Any]) -> dict[str, Any]:
        """The heartbeat answer: what runs, the last result, the next id, the face, the robot's counts."""
        last = session.next_id - 1
        done = {"id": last, "result": session.results[last]} if last in session.results else None
        return {
            "running": session.running,
            "done": done,
            "next": session.next_id,
            "face": list(self.actuators.face()),
            "moves_done": session.moves_done,
            "last_move": session.last_move,
            "commands_done": session.commands_done,
        }

    # --- safety ---------------------------------------------------------------------------------

    def _watchdog(self) -> None:
        with self.lock:
            session = self.session
            silent = session is not None and time.monotonic() - session.last_heard > self.timings.link_timeout
        if silent:
            log.warning("link lost: no authenticated message for %.1f s, stopping safely", self.timings.link_timeout)
            self._end_session("link-lost")

    def _end_session(self, reason: str) -> None:
        """Abort any running command, bring all cables to rest and close the session.

        Runs in the serving thread only (so no datagram is handled meanwhile); the session is
        cleared after its summary is recorded, so whoever sees no session sees its summary.
        """
        with self.lock:
            session = self.session
        if session is None:
            return
        self._abort.set()
        if self._worker is not None:
            self._worker.join(timeout=60)
        self.actuators.safe_stop()
        with self.lock:
            self.previous = SessionSummary(
                session.sid, session.commands_done, session.moves_done, session.last_move, session.aborted,
                reason, list(self.actuators.face()),
            )  # fmt: skip
            self.session, self.ended = None, session
        log.info("session %s ended (%s): %s", session.sid, reason, self.previous.to_dict())

    # --- sending --------------------------------------------------------------------------------

    def _send(self, session: Session, message: dict[str, Any]) -> None:
        session.seq += 1
        try:
            data = seal_session(session.keys.to_controller, TO_CONTROLLER, session.sid, session.seq, message)
        except ProtocolError as exc:  # a reply that cannot fit: say so, never die on it
            log.error("reply %s not sent: %s", message.get("t"), exc)
            fallback = {"t": "error", "re": message.get("re"), "id": message.get("id"), "reason": "too-large"}
            data = seal_session(session.keys.to_controller, TO_CONTROLLER, session.sid, session.seq, fallback)
        self._sendto(data, session.address)

    def _send_note(self, message: dict[str, Any], sid: str | None, address: Address) -> None:
        self._sendto(seal_handshake(self.handshake.note, NOTE, sid, message), address)

    def _sendto(self, data: bytes, address: Address) -> None:
        self.largest_sent = max(self.largest_sent, len(data))
        try:
            self.sock.sendto(data, address)
        except OSError as exc:
            log.warning("send to %s:%d failed: %s", *address, exc)

    def _reply_error(self, session: Session, message: dict[str, Any], reason: str) -> None:
        self.refusals[reason] += 1
        log.warning("refused %s %s: %s", message["t"], message.get("id"), reason)
        self._send(session, {"t": "error", "re": message["seq"], "id": message.get("id"), "reason": reason})

    def _refuse(self, reason: str, address: Address) -> None:
        self.refusals[reason] += 1
        self.refusal_log.record(f"{address[0]}:{address[1]}", reason)

    def _send_notice(self, reason: str, address: Address) -> None:
        """Rate-limited: at most ``notices_per_second`` notices per second in total."""
        if self._notices.allow():
            with contextlib.suppress(OSError):
                self.sock.sendto(notice(reason), address)


def _is_hex(text: str) -> bool:
    try:
        bytes.fromhex(text)
    except ValueError:
        return False
    return True
