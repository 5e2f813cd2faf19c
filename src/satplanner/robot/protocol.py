"""The LAN protocol between the Controller and the robot's actuator board (spec: docs/protocol.md).

UDP datagrams, each one JSON message sealed with ChaCha20-Poly1305 (an AEAD, from the
``cryptography`` package) under a key of its **direction**::

    b"SATR" | version (1) | kind (1) | sid (16) | seq (8) | [nonce (12)] | ciphertext + tag (16)

The 30-byte header is the AEAD's associated data, so the direction (``kind``), the session
(``sid``) and the sequence number are bound into every tag. Keys come from the pre-shared key
with HKDF-SHA256 (RFC 5869): two long-lived *handshake* keys (one per direction) seal ``hello``
and the robot's session-less answers (with a random nonce carried in the frame), and each
session derives two fresh *session* keys from both sides' nonces (``salt = client nonce |
robot nonce``), one per direction, used with the sequence number as the AEAD nonce. A datagram
reflected back to its sender, replayed into another session or moved to the other direction
fails the tag before any byte of it is parsed. The only unauthenticated datagram is the
robot's short ``SATN`` notice telling a sender that its signature was refused (a hint only).
"""

from __future__ import annotations

import hashlib
import hmac
import json
import logging
import os
import secrets
import time
from collections import Counter
from dataclasses import dataclass
from typing import Any

from cryptography.exceptions import InvalidTag
from cryptography.hazmat.primitives import hashes
from cryptography.hazmat.primitives.ciphers.aead import ChaCha20Poly1305
from cryptography.hazmat.primitives.kdf.hkdf import HKDF

from satplanner.errors import InputError, SatplannerError

MAGIC = b"SATR"
NOTICE_MAGIC = b"SATN"
VERSION = 3
"""Version 3 added the robot's challenge to the handshake (version 2 robots and Controllers are refused)."""
SID_BYTES = 16
NONCE_BYTES = 12
TAG_BYTES = 16
HEADER_BYTES = len(MAGIC) + 1 + 1 + SID_BYTES + 8
MAX_DATAGRAM = 1400

# Frame kinds: who sends it and under which key. Each direction has its own kinds and keys.
HELLO = 1
"""Controller → robot, handshake key: ``hello``."""
NOTE = 2
"""Robot → Controller, handshake key: session-less answers (``challenge``, ``busy``, ``unknown-session``)."""
TO_ROBOT = 3
"""Controller → robot, the session's controller-to-robot key."""
TO_CONTROLLER = 4
"""Robot → Controller, the session's robot-to-controller key."""

CLIENT_TYPES = frozenset({"hello", "cmd", "hb", "bye"})
"""Message types the Controller sends (the robot may accept more: :meth:`RobotServer.add_request`)."""
ROBOT_TYPES = frozenset({"challenge", "welcome", "ack", "status", "error", "closed"})
"""Message types the robot sends (disjoint from :data:`CLIENT_TYPES`)."""

_LABEL = b"satplanner robot link v3 "


class ProtocolError(SatplannerError):
    """A datagram that must be refused: malformed, badly signed, replayed or out of session."""

    def __init__(self, reason: str, detail: str = "") -> None:
        self.reason = reason
        super().__init__(f"{reason}: {detail}" if detail else reason)


class LinkError(SatplannerError):
    """The link to the robot is unusable; ``reason`` is one of the names in docs/protocol.md."""

    def __init__(self, reason: str, message: str) -> None:
        self.reason = reason
        super().__init__(message)


@dataclass(frozen=True)
class Timings:
    """Protocol timing (seconds). The robot announces ``heartbeat`` and ``link_timeout`` in its welcome."""

    retransmit: float = 0.05
    """First retransmission timeout; doubles up to ``retransmit_max``."""
    retransmit_max: float = 0.2
    heartbeat: float = 0.25
    """Longest the Controller stays silent in a session (it sends heartbeats while idle)."""
    link_timeout: float = 2.0
    """Silence after which either side declares the link lost (the robot then stops safely)."""
    connect_timeout: float = 3.0

    def __post_init__(self) -> None:
        if not 0 < self.retransmit <= self.retransmit_max < self.link_timeout:
            raise InputError("timings need 0 < retransmit <= retransmit_max < link_timeout")
        if not 0 < self.heartbeat < self.link_timeout:
            raise InputError("timings need 0 < heartbeat < link_timeout")


def new_nonce() -> str:
    """A fresh random 128-bit value as hex (client nonces, session ids)."""
    return secrets.token_hex(SID_BYTES)


class Challenges:
    """The robot's challenges: stateless cookies that bind a ``hello`` to this run of the robot, and to now.

    A cookie is ``issued (ms, 8 bytes) | HMAC-SHA256(secret, issued | client nonce)[:16]`` under a
    secret drawn when the robot starts, so it proves that this robot, since it started and within
    :attr:`lifetime` seconds, challenged this nonce; a hello recorded earlier (before a restart, or
    whose cookie expired) gets a new challenge and opens nothing. Nothing is stored per challenge:
    a flood of hellos costs no memory.
    """

    def __init__(self, lifetime: float = 10.0) -> None:
        self.lifetime = lifetime
        self._secret = secrets.token_bytes(32)

    def issue(self, nonce: str, now: float | None = None) -> str:
        """A cookie for client ``nonce`` (hex)."""
        issued = int(1000 * (time.monotonic() if now is None else now)).to_bytes(8, "big")
        return (issued + self._mac(issued, nonce)).hex()

    def check(self, nonce: str, cookie: object, now: float | None = None) -> bool:
        """Whether ``cookie`` is one this robot issued for ``nonce`` less than :attr:`lifetime` ago."""
        if not isinstance(cookie, str) or len(cookie) != 48:
            return False
        try:
            raw = bytes.fromhex(cookie)
        except ValueError:
            return False
        age = (time.monotonic() if now is None else now) - int.from_bytes(raw[:8], "big") / 1000
        return 0 <= age <= self.lifetime and hmac.compare_digest(raw[8:], self._mac(raw[:8], nonce))

    def _mac(self, issued: bytes, nonce: str) -> bytes:
        return hmac.new(self._secret, issued + nonce.encode(), hashlib.sha256).digest()[:16]


def _hkdf(psk: bytes, salt: bytes | None, label: str) -> bytes:
    return HKDF(algorithm=hashes.SHA256(), length=32, salt=salt, info=_LABEL + label.encode()).derive(psk)


@dataclass(frozen=True)
class HandshakeKeys:
    """The two long-lived keys derived from the pre-shared key: one per direction."""

    hello: ChaCha20Poly1305
    note: ChaCha20Poly1305

    @classmethod
    def derive(cls, psk: bytes) -> HandshakeKeys:
        """HKDF(psk, no salt, info = label | direction)."""
        return cls(
            ChaCha20Poly1305(_hkdf(psk, None, "handshake controller->robot")),
            ChaCha20Poly1305(_hkdf(psk, None, "handshake robot->controller")),
        )


@dataclass(frozen=True)
class SessionKeys:
    """One session's two keys, derived from the pre-shared key and both sides' nonces."""

    to_robot: ChaCha20Poly1305
    to_controller: ChaCha20Poly1305

    @classmethod
    def derive(cls, psk: bytes, client_nonce: str, sid: str) -> SessionKeys:
        """HKDF(psk, salt = client nonce | robot nonce (the sid), info = label | direction)."""
        salt = bytes.fromhex(client_nonce) + bytes.fromhex(sid)
        return cls(
            ChaCha20Poly1305(_hkdf(psk, salt, "session controller->robot")),
            ChaCha20Poly1305(_hkdf(psk, salt, "session robot->controller")),
        )


def _header(kind: int, sid: str | None, seq: int) -> bytes:
    sid_bytes = bytes.fromhex(sid) if sid else bytes(SID_BYTES)
    return MAGIC + bytes([VERSION, kind]) + sid_bytes + seq.to_bytes(8, "big")


def _payload(message: dict[str, Any]) -> bytes:
    return json.dumps(message, sort_keys=True, separators=(",", ":")).encode()


def _checked(data: bytes) -> bytes:
    if len(data) > MAX_DATAGRAM:
        raise ProtocolError("too-large", f"{len(data)} bytes")
    return data


def seal_session(aead: ChaCha20Poly1305, kind: int, sid: str, seq: int, message: dict[str, Any]) -> bytes:
    """A session datagram (kind TO_ROBOT / TO_CONTROLLER) sealed under that direction's session key.

    The AEAD nonce is the sequence number, new for every datagram a sender sends under a key.
    """
    header = _header(kind, sid, seq)
    return _checked(header + aead.encrypt(bytes(4) + header[-8:], _payload(message), header))


def seal_handshake(aead: ChaCha20Poly1305, kind: int, sid: str | None, message: dict[str, Any]) -> bytes:
    """A handshake datagram (kind HELLO / NOTE) under a long-lived key, so with a random nonce."""
    header = _header(kind, sid, 0)
    nonce = os.urandom(NONCE_BYTES)
    return _checked(header + nonce + aead.encrypt(nonce, _payload(message), header))


@dataclass(frozen=True)
class Frame:
    """A datagram's clear header, read (not yet trusted) before its tag is checked."""

    kind: int
    sid: str
    seq: int
    data: bytes


def read_frame(data: bytes) -> Frame:
    """The header of a protocol datagram; ProtocolError ``malformed`` if it is not one."""
    if len(data) < HEADER_BYTES + TAG_BYTES or data[: len(MAGIC)] != MAGIC:
        raise ProtocolError("malformed", "not a satplanner robot datagram")
    if data[len(MAGIC)] != VERSION:
        raise ProtocolError("malformed", f"protocol version {data[len(MAGIC)]}, expected {VERSION}")
    kind = data[len(MAGIC) + 1]
    if kind not in (HELLO, NOTE, TO_ROBOT, TO_CONTROLLER):
        raise ProtocolError("malformed", f"unknown frame kind {kind}")
    sid = data[len(MAGIC) + 2 : len(MAGIC) + 2 + SID_BYTES].hex()
    seq = int.from_bytes(data[HEADER_BYTES - 8 : HEADER_BYTES], "big")
    return Frame(kind, sid, seq, data)


def open_frame(aead: ChaCha20Poly1305, frame: Frame, types: frozenset[str]) -> dict[str, Any]:
    """Verify and parse ``frame`` under ``aead``; the message with ``sid`` and ``seq`` from the header.

    The tag is checked before any byte of the payload is parsed; ProtocolError otherwise.
    """
    header, body = frame.data[:HEADER_BYTES], frame.data[HEADER_BYTES:]
    if frame.kind in (HELLO, NOTE):
        if len(body) < NONCE_BYTES + TAG_BYTES:
            raise ProtocolError("malformed", "handshake datagram too short")
        nonce, body = body[:NONCE_BYTES], body[NONCE_BYTES:]
    else:
        nonce = bytes(4) + header[-8:]
    try:
        payload = aead.decrypt(nonce, body, header)
    except InvalidTag:
        raise ProtocolError("bad-signature", "authentication tag does not match") from None
    try:
        message = json.loads(payload)
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise ProtocolError("malformed", "payload is not JSON") from None
    kind = message.get("t") if isinstance(message, dict) else None
    if kind not in types:
        raise ProtocolError("malformed", f"unexpected message type {kind!r}")
    message["sid"], message["seq"] = frame.sid, frame.seq
    return message


def notice(reason: str) -> bytes:
    """The unauthenticated refusal notice (a hint only: never trusted beyond the handshake)."""
    return NOTICE_MAGIC + json.dumps({"t": "refused", "reason": reason}).encode()


def read_notice(data: bytes) -> str | None:
    """The reason of a refusal notice, or None if ``data`` is not one."""
    if not data.startswith(NOTICE_MAGIC) or len(data) > 128:
        return None
    try:
        message = json.loads(data[len(NOTICE_MAGIC) :])
        reason = message.get("reason") if isinstance(message, dict) else None
    except (UnicodeDecodeError, json.JSONDecodeError):
        return None
    return reason if isinstance(reason, str) and len(reason) < 64 else None


class ReplayWindow:
    """Sliding anti-replay window over sequence numbers (as in IPsec): each number is accepted once.

    Numbers more than ``size`` below the highest seen are too old and refused, so reordering
    within the window is tolerated and memory stays bounded.
    """

    def __init__(self, size: int = 64) -> None:
        self.size = size
        self.highest = -1
        self.seen: set[int] = set()

    def accept(self, seq: int) -> bool:
        """Record ``seq``; False if it was seen before or is too old."""
        if seq <= self.highest - self.size or seq in self.seen:
            return False
        self.seen.add(seq)
        if seq > self.highest:
            self.highest = seq
            self.seen = {s for s in self.seen if s > self.highest - self.size}
        return True


class RateLimit:
    """At most ``per_second`` events per second (a sliding one-second window)."""

    def __init__(self, per_second: float) -> None:
        self.limit = max(1, int(per_second))
        self.times: list[float] = []

    def allow(self, now: float | None = None) -> bool:
        """Count one event now if the limit allows it."""
        now = time.monotonic() if now is None else now
        self.times = [t for t in self.times[-self.limit :] if now - t < 1.0]
        if len(self.times) >= self.limit:
            return False
        self.times.append(now)
        return True


class RefusalLog:
    """Refused datagrams logged as counts per peer and reason, one line per peer per ``interval``.

    A flood of bad datagrams costs a few log lines a minute, not one line each; at most
    ``max_peers`` peers are told apart in an interval (the rest are counted as ``others``).
    """

    def __init__(self, logger: logging.Logger, interval: float = 10.0, max_peers: int = 64) -> None:
        self.logger = logger
        self.interval = interval
        self.max_peers = max_peers
        self.counts: dict[str, Counter[str]] = {}
        self.started = time.monotonic()

    def record(self, peer: str, reason: str) -> None:
        """Count one refusal from ``peer``; logs the interval's counts when it is over."""
        if peer not in self.counts and len(self.counts) >= self.max_peers:
            peer = "others"
        self.counts.setdefault(peer, Counter())[reason] += 1
        self.tick()

    def tick(self) -> None:
        """Flush if the interval is over."""
        if time.monotonic() - self.started >= self.interval:
            self.flush()

    def flush(self) -> None:
        """Log the counts so far (one line per peer) and start a new interval."""
        elapsed = time.monotonic() - self.started
        for peer, counts in self.counts.items():
            reasons = ", ".join(f"{reason} {n}" for reason, n in counts.most_common())
            self.logger.warning(
                "refused %d datagrams from %s in %.1f s: %s", sum(counts.values()), peer, elapsed, reasons
            )
        self.counts = {}
        self.started = time.monotonic()
