"""The robot side of the LAN protocol: an actuator board (simulated here) serving one Controller.

:class:`RobotServer` owns a UDP socket and an :class:`~satplanner.robot.actuators.Actuators`.
It accepts one session at a time, executes each command id once and in order (a duplicate or
retransmission is answered from the record, never executed again), answers heartbeats with
its state, and stops safely (running command aborted, all cables to rest) when the session's
link goes silent for ``link_timeout``, when the Controller says ``bye``, and when it shuts down.
Every refused datagram is counted in :attr:`RobotServer.refusals` and logged, never executed.
"""

from __future__ import annotations

import contextlib
import logging
import socket
import threading
import time
from collections import Counter, deque
from dataclasses import dataclass, field
from typing import Any

from satplanner.errors import InputError
from satplanner.robot.actuators import Actuators
from satplanner.robot.commands import CableCommand
from satplanner.robot.protocol import (
    CLIENT_TYPES,
    MAX_DATAGRAM,
    NOTICE_MAGIC,
    ProtocolError,
    ReplayWindow,
    Timings,
    decode,
    encode,
    new_nonce,
    notice,
)

log = logging.getLogger("satplanner.robot.server")

Address = tuple[str, int]


@dataclass
class Session:
    """One Controller's session: its replay window, its commands and their results."""

    sid: str
    nonce: str
    address: Address
    last_heard: float
    window: ReplayWindow = field(default_factory=ReplayWindow)
    seq: int = 0
    next_id: int = 1
    commands: dict[int, dict[str, Any]] = field(default_factory=dict)
    results: dict[int, dict[str, Any]] = field(default_factory=dict)
    running: int | None = None
    moves_done: list[int] = field(default_factory=list)


@dataclass(frozen=True)
class SessionSummary:
    """What a finished session did; told to the next Controller in its welcome.

    ``commands_done`` counts commands carried out to the end; ``aborted`` is the id of the one a
    safe stop interrupted (its tip may or may not have happened: ``face`` says where the robot is).
    """

    sid: str
    commands_done: int
    moves_done: list[int]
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
    ) -> None:
        if not key:
            raise InputError("the robot server refuses to start without a key")
        self.actuators = actuators
        self.key = key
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
        self.previous: SessionSummary | None = None
        self.executed: list[Executed] = []
        self.refusals: Counter[str] = Counter()
        self.recent_nonces: deque[str] = deque(maxlen=1024)
        self._abort = threading.Event()
        self._worker: threading.Thread | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._notice_times: deque[float] = deque(maxlen=max(1, int(notices_per_second)))

    @property
    def address(self) -> Address:
        """The bound (host, port)."""
        host, port = self.sock.getsockname()[:2]
        return host, port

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
        finally:
            self._shutdown()

    def _shutdown(self) -> None:
        self._end_session("server-stop")
        self.actuators.safe_stop()
        self.sock.close()
        log.info("robot stopped, cables at rest")

    # --- datagrams ------------------------------------------------------------------------------

    def _handle(self, data: bytes, address: Address) -> None:
        if data.startswith(NOTICE_MAGIC):
            return self._refuse("notice", address, "notice from a peer")
        try:
            message = decode(self.key, data, CLIENT_TYPES)
        except ProtocolError as exc:
            self._refuse(exc.reason, address, str(exc))
            if exc.reason == "bad-signature":
                self._send_notice("bad-signature", address)
            return None
        if message["t"] == "hello":
            return self._hello(message, address)
        with self.lock:
            session = self.session
            if session is None or message["sid"] != session.sid:
                self._refuse("unknown-session", address, f"session {message['sid']!r}")
                return self._reply_error(message, address, "unknown-session")
            if not session.window.accept(message["seq"]):
                return self._refuse("replay", address, f"seq {message['seq']} seen or too old")
            session.last_heard = time.monotonic()
            session.address = address
            if message["t"] == "cmd":
                return self._command(session, message)
            if message["t"] == "hb":
                return self._send(session, {"t": "hb", "re": message["seq"], **self._status(session)})
        # bye
        self._end_session("bye")
        self._send_raw({"t": "bye", "sid": message["sid"], "seq": 0, "re": message["seq"]}, address)
        return None

    def _hello(self, message: dict[str, Any], address: Address) -> None:
        nonce = message.get("nonce")
        if not isinstance(nonce, str) or len(nonce) != 32:
            return self._refuse("malformed", address, "hello without a 128-bit nonce")
        with self.lock:
            session = self.session
            if session is not None and session.nonce == nonce and session.address == address:  # welcome lost
                session.last_heard = time.monotonic()
                return self._welcome(session)
            if nonce in self.recent_nonces:
                return self._refuse("replay", address, "hello nonce used before")
            self.recent_nonces.append(nonce)
            if session is not None:
                self._refuse("busy", address, f"session {session.sid} is active")
                return self._send_raw({"t": "error", "sid": "-", "seq": 0, "nonce": nonce, "reason": "busy"}, address)
            self.session = Session(new_nonce(), nonce, address, time.monotonic())
            log.info("session %s opened by %s:%d", self.session.sid, *address)
            return self._welcome(self.session)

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
            return self._reply_error(message, session.address, "bad-command")
        if cid in session.commands:
            if session.commands[cid] != body:
                return self._reply_error(message, session.address, "id-reuse")
            return self._ack(session, cid, message["seq"])  # duplicate or retransmission: never run twice
        if cid != session.next_id or session.running is not None:
            return self._reply_error(message, session.address, "out-of-order")
        try:
            command = CableCommand.from_dict(body)
        except InputError as exc:
            log.warning("refused command %d: %s", cid, exc)
            self.refusals["bad-command"] += 1
            return self._reply_error(message, session.address, "bad-command")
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
            result = {"error": f"{type(exc).__name__}: {exc}"}
            outcome = None
        with self.lock:
            aborted = outcome is None or outcome.aborted
            self.executed.append(Executed(session.sid, cid, command.move, command.step, aborted))
            session.results[cid] = result
            session.running = None
            if command.last and not aborted:
                session.moves_done.append(command.move)
            if self.session is session:
                self._ack(session, cid, None)

    def _ack(self, session: Session, cid: int, re: int | None) -> None:
        if cid in session.results:
            result = session.results[cid]
            state = "failed" if "error" in result else "done"
            self._send(session, {"t": "ack", "re": re, "id": cid, "state": state, "result": result})
        else:
            self._send(session, {"t": "ack", "re": re, "id": cid, "state": "running", "result": None})

    def _status(self, session: Session) -> dict[str, Any]:
        last = session.next_id - 1
        done = {"id": last, "result": session.results[last]} if last in session.results else None
        return {"running": session.running, "done": done, "next": session.next_id, "face": list(self.actuators.face())}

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
            done = [e for e in self.executed if e.sid == session.sid]
            aborted = next((e.id for e in done if e.aborted), None)
            self.previous = SessionSummary(
                session.sid, sum(not e.aborted for e in done), list(session.moves_done), aborted, reason,
                list(self.actuators.face()),
            )  # fmt: skip
            self.session = None
        log.info("session %s ended (%s): %s", session.sid, reason, self.previous.to_dict())

    # --- sending --------------------------------------------------------------------------------

    def _send(self, session: Session, message: dict[str, Any]) -> None:
        session.seq += 1
        self._send_raw({**message, "sid": session.sid, "seq": session.seq}, session.address)

    def _send_raw(self, message: dict[str, Any], address: Address) -> None:
        try:
            self.sock.sendto(encode(self.key, message), address)
        except OSError as exc:
            log.warning("send to %s:%d failed: %s", *address, exc)

    def _reply_error(self, message: dict[str, Any], address: Address, reason: str) -> None:
        if reason != "unknown-session":
            self.refusals[reason] += 1
            log.warning("refused %s from %s:%d: %s", message["t"], *address, reason)
        with self.lock:
            session = self.session
        reply = {"t": "error", "re": message["seq"], "id": message.get("id"), "reason": reason}
        if session is not None and message["sid"] == session.sid:
            self._send(session, reply)
        else:
            self._send_raw({**reply, "sid": message["sid"], "seq": 0}, address)

    def _refuse(self, reason: str, address: Address, detail: str) -> None:
        self.refusals[reason] += 1
        log.warning("refused datagram from %s:%d (%s): %s", *address, reason, detail)

    def _send_notice(self, reason: str, address: Address) -> None:
        """Rate-limited: at most ``notices_per_second`` notices per second in total."""
        now = time.monotonic()
        if len(self._notice_times) == self._notice_times.maxlen and now - self._notice_times[0] < 1.0:
            return
        self._notice_times.append(now)
        with contextlib.suppress(OSError):
            self.sock.sendto(notice(reason), address)
