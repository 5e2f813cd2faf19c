"""The LAN protocol between the Controller and the robot's actuator board (spec: docs/protocol.md).

UDP datagrams. Every message is a JSON object authenticated with HMAC-SHA256 over a shared key::

    b"SATR" | version (1 byte) | tag (32 bytes) | payload (compact, key-sorted UTF-8 JSON)

with ``tag = HMAC(key, b"SATR" | version | payload)``. A session starts with a ``hello``
carrying a fresh client nonce and the robot's ``welcome`` echoing it with a fresh session id;
every later message names the session and carries a sequence number that is new for its
sender, checked against a sliding :class:`ReplayWindow`. Commands have ids executed once, in
order. The only unauthenticated datagram is the robot's short ``SATN`` notice telling a
sender that its signature was refused (so a wrong key fails fast instead of timing out).
"""

from __future__ import annotations

import hashlib
import hmac
import json
import os
import secrets
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from satplanner.errors import InputError, SatplannerError

MAGIC = b"SATR"
NOTICE_MAGIC = b"SATN"
VERSION = 1
TAG_BYTES = 32
MAX_DATAGRAM = 1400
KEY_ENV = "SATPLANNER_ROBOT_KEY"
MIN_KEY_BYTES = 16

CLIENT_TYPES = frozenset({"hello", "cmd", "hb", "bye"})
ROBOT_TYPES = frozenset({"welcome", "ack", "hb", "error", "bye"})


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


def load_key(key: str | None = None, key_file: Path | None = None) -> bytes:
    """The shared key from ``key``, else ``key_file``, else $SATPLANNER_ROBOT_KEY; InputError if none or short."""
    if key is not None and key_file is not None:
        raise InputError("give either a key or a key file, not both")
    if key is not None:
        raw = key.encode()
    elif key_file is not None:
        try:
            raw = Path(key_file).read_bytes().strip()
        except OSError as exc:
            raise InputError(f"cannot read key file: {exc.strerror}", key_file) from None
    elif os.environ.get(KEY_ENV):
        raw = os.environ[KEY_ENV].encode()
    else:
        raise InputError(f"no robot key: give --key-file (or --key) or set {KEY_ENV}")
    if len(raw) < MIN_KEY_BYTES:
        raise InputError(f"robot key too short: {len(raw)} bytes, need at least {MIN_KEY_BYTES}")
    return raw


def new_nonce() -> str:
    """A fresh random 128-bit value as hex (client nonces, session ids)."""
    return secrets.token_hex(16)


def _tag(key: bytes, payload: bytes) -> bytes:
    return hmac.new(key, MAGIC + bytes([VERSION]) + payload, hashlib.sha256).digest()


def encode(key: bytes, message: dict[str, Any]) -> bytes:
    """The signed datagram carrying ``message``."""
    payload = json.dumps(message, sort_keys=True, separators=(",", ":")).encode()
    data = MAGIC + bytes([VERSION]) + _tag(key, payload) + payload
    if len(data) > MAX_DATAGRAM:
        raise ProtocolError("too-large", f"{len(data)} bytes")
    return data


def decode(key: bytes, data: bytes, types: frozenset[str]) -> dict[str, Any]:
    """Verify and parse a datagram whose type must be one of ``types``; ProtocolError otherwise.

    The signature is checked (in constant time) before any byte of the payload is parsed.
    """
    head = len(MAGIC) + 1
    if len(data) < head + TAG_BYTES + 2 or data[: len(MAGIC)] != MAGIC:
        raise ProtocolError("malformed", "not a satplanner robot datagram")
    if data[len(MAGIC)] != VERSION:
        raise ProtocolError("malformed", f"protocol version {data[len(MAGIC)]}, expected {VERSION}")
    tag, payload = data[head : head + TAG_BYTES], data[head + TAG_BYTES :]
    if not hmac.compare_digest(tag, _tag(key, payload)):
        raise ProtocolError("bad-signature", "HMAC does not match")
    try:
        message = json.loads(payload)
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise ProtocolError("malformed", "payload is not JSON") from None
    kind = message.get("t") if isinstance(message, dict) else None
    if kind not in types:
        raise ProtocolError("malformed", f"unexpected message type {kind!r}")
    seq = message.get("seq")
    if not isinstance(seq, int) or isinstance(seq, bool) or seq < 0:
        raise ProtocolError("malformed", "seq must be a non-negative integer")
    if message["t"] != "hello" and not isinstance(message.get("sid"), str):
        raise ProtocolError("malformed", "missing session id")
    return message


def notice(reason: str) -> bytes:
    """The unauthenticated refusal notice (a hint only: never trusted beyond the handshake)."""
    return NOTICE_MAGIC + json.dumps({"t": "refused", "reason": reason}).encode()


def read_notice(data: bytes) -> str | None:
    """The reason of a refusal notice, or None if ``data`` is not one."""
    if not data.startswith(NOTICE_MAGIC):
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
