"""The LAN protocol: framing, per-direction keys, replay protection, keys, refusal logs (unit level)."""

from __future__ import annotations

import logging
import os

import pytest

from satplanner.errors import InputError
from satplanner.robot.commands import CableCommand
from satplanner.robot.protocol import (
    CLIENT_TYPES,
    HELLO,
    NOTE,
    ROBOT_TYPES,
    TO_CONTROLLER,
    TO_ROBOT,
    VERSION,
    Challenges,
    HandshakeKeys,
    ProtocolError,
    RateLimit,
    RefusalLog,
    ReplayWindow,
    SessionKeys,
    Timings,
    notice,
    open_frame,
    read_frame,
    read_notice,
    seal_handshake,
    seal_session,
)

KEY = bytes(range(16, 32))
NONCE, SID = "ab" * 16, "cd" * 16
KEYS = SessionKeys.derive(KEY, NONCE, SID)
HS = HandshakeKeys.derive(KEY)
CMD = {"t": "cmd", "id": 1, "cmd": {"cable": [4, 10]}}


def opened(aead, data: bytes, types=CLIENT_TYPES) -> dict:
    return open_frame(aead, read_frame(data), types)


def test_round_trip_fills_sid_and_seq_from_the_authenticated_header() -> None:
    data = seal_session(KEYS.to_robot, TO_ROBOT, SID, 7, CMD)
    assert opened(KEYS.to_robot, data) == {**CMD, "sid": SID, "seq": 7}
    hello = seal_handshake(HS.hello, HELLO, None, {"t": "hello", "nonce": NONCE})
    assert opened(HS.hello, hello)["nonce"] == NONCE
    assert CMD["cmd"] != data  # payloads are encrypted: the command is not in the clear
    assert b"cable" not in data


def test_each_direction_and_each_session_has_its_own_key() -> None:
    """A datagram reflected to its sender, or replayed into another session, fails its tag."""
    data = seal_session(KEYS.to_robot, TO_ROBOT, SID, 1, {"t": "hb"})
    with pytest.raises(ProtocolError, match="bad-signature"):
        opened(KEYS.to_controller, data, ROBOT_TYPES)  # reflected back to the Controller
    other = SessionKeys.derive(KEY, "ef" * 16, SID)  # same sid, another client nonce
    with pytest.raises(ProtocolError, match="bad-signature"):
        opened(other.to_robot, data)
    as_robot = bytearray(data)
    as_robot[5] = TO_CONTROLLER  # the direction is in the header, under the tag
    with pytest.raises(ProtocolError, match="bad-signature"):
        opened(KEYS.to_robot, bytes(as_robot))
    note = seal_handshake(HS.note, NOTE, SID, {"t": "error", "reason": "busy"})
    with pytest.raises(ProtocolError, match="bad-signature"):
        opened(HS.hello, note, frozenset({"error"}))
    assert HS.hello is not HS.note and KEYS.to_robot is not KEYS.to_controller


def test_types_are_distinct_per_direction() -> None:
    assert not CLIENT_TYPES & ROBOT_TYPES
    data = seal_session(KEYS.to_robot, TO_ROBOT, SID, 1, {"t": "status"})
    with pytest.raises(ProtocolError, match="malformed"):
        opened(KEYS.to_robot, data)


@pytest.mark.parametrize(
    ("data", "reason"),
    [
        (seal_session(SessionKeys.derive(os.urandom(16), NONCE, SID).to_robot, TO_ROBOT, SID, 1, CMD), "bad-signature"),
        (seal_session(KEYS.to_robot, TO_ROBOT, SID, 1, CMD)[:-1], "bad-signature"),
        (b"SATR" + bytes([VERSION, TO_ROBOT]) + b"\0" * 60, "bad-signature"),
        (b"garbage", "malformed"),
        (b"", "malformed"),
        (b"SATR\x01" + seal_session(KEYS.to_robot, TO_ROBOT, SID, 1, CMD)[5:], "malformed"),
        (b"SATR\x02" + seal_session(KEYS.to_robot, TO_ROBOT, SID, 1, CMD)[5:], "malformed"),
        (b"SATR" + bytes([VERSION, 9]) + seal_session(KEYS.to_robot, TO_ROBOT, SID, 1, CMD)[6:], "malformed"),
        (seal_session(KEYS.to_robot, TO_ROBOT, SID, 1, {"t": "welcome"}), "malformed"),
        (seal_session(KEYS.to_robot, TO_ROBOT, SID, 1, {"no": "type"}), "malformed"),
    ],
    ids=[
        "other-key",
        "truncated",
        "zero-tag",
        "garbage",
        "empty",
        "version-1",
        "version-2",
        "bad-kind",
        "robot-type",
        "no-type",
    ],
)
def test_bad_datagrams_are_refused(data: bytes, reason: str) -> None:
    with pytest.raises(ProtocolError) as info:
        opened(KEYS.to_robot, data)
    assert info.value.reason == reason


def test_every_flipped_bit_breaks_the_tag() -> None:
    data = bytearray(seal_session(KEYS.to_robot, TO_ROBOT, SID, 3, CMD))
    for i in range(len(data)):
        for bit in (0, 7):
            bad = bytearray(data)
            bad[i] ^= 1 << bit
            with pytest.raises(ProtocolError):
                opened(KEYS.to_robot, bytes(bad))


def test_an_oversized_message_is_refused_before_sending() -> None:
    with pytest.raises(ProtocolError, match="too-large"):
        seal_session(KEYS.to_controller, TO_CONTROLLER, SID, 1, {"t": "status", "pad": "x" * 2000})


def test_replay_window_accepts_each_number_once_and_tolerates_reordering() -> None:
    w = ReplayWindow(size=8)
    assert [w.accept(s) for s in (1, 3, 2, 3, 1, 10)] == [True, True, True, False, False, True]
    assert w.accept(4) and not w.accept(2)  # 2 is too old now (10 - 8)
    assert not w.accept(10)


def test_notices() -> None:
    assert read_notice(notice("bad-signature")) == "bad-signature"
    assert read_notice(b"SATNnot json") is None
    assert read_notice(b"SATN" + b"x" * 500) is None
    assert read_notice(seal_session(KEYS.to_robot, TO_ROBOT, SID, 1, CMD)) is None


def test_refusals_are_logged_per_peer_per_interval(caplog) -> None:
    logger = logging.getLogger("test.refusals")
    refusals = RefusalLog(logger, interval=3600.0, max_peers=2)
    with caplog.at_level(logging.WARNING, logger="test.refusals"):
        for i in range(5000):
            refusals.record("10.0.0.1:5", "bad-signature" if i % 2 else "malformed")
        for peer in ("10.0.0.2:5", "10.0.0.3:5", "10.0.0.4:5"):
            refusals.record(peer, "replay")
        assert not caplog.records  # nothing logged within the interval
        refusals.flush()
    lines = [r.getMessage() for r in caplog.records]
    assert len(lines) == 3  # one per peer, the peers past max_peers counted together
    assert lines[0].startswith("refused 5000 datagrams from 10.0.0.1:5") and "bad-signature 2500" in lines[0]
    assert lines[2].startswith("refused 2 datagrams from others")


def test_rate_limit() -> None:
    limit = RateLimit(3)
    assert [limit.allow(0.0) for _ in range(5)] == [True, True, True, False, False]
    assert limit.allow(1.5)


def test_timings_and_commands_are_validated() -> None:
    with pytest.raises(InputError):
        Timings(retransmit=1.0, link_timeout=0.5)
    with pytest.raises(InputError, match="24 cables"):
        CableCommand((0, 1), 0.5, 0.1, 0.5, 0.005, 1.0)
    with pytest.raises(InputError, match="malformed"):
        CableCommand.from_dict({"cable": [4, 10]})
    good = CableCommand((10, 4), 0.45, 0.1, 0.5, 0.005, 1.0, move=3, step=1, last=True)
    assert good.cable == (4, 10)
    assert CableCommand.from_dict(good.to_dict()) == good


def test_a_challenge_cookie_binds_the_nonce_this_run_of_the_robot_and_the_time() -> None:
    challenges = Challenges(lifetime=10.0)
    cookie = challenges.issue(NONCE, now=100.0)
    assert challenges.check(NONCE, cookie, now=105.0)
    assert not challenges.check(NONCE, cookie, now=110.5)  # expired
    assert not challenges.check("ef" * 16, cookie, now=105.0)  # another nonce
    assert not Challenges(lifetime=10.0).check(NONCE, cookie, now=105.0)  # the robot restarted
    altered = cookie[:-1] + ("1" if cookie[-1] == "0" else "0")
    for bad in (None, 7, "", "zz" * 24, altered, cookie + "00"):
        assert not challenges.check(NONCE, bad, now=105.0)
