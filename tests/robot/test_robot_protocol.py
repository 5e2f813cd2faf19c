"""The LAN protocol: framing, authentication, replay protection (unit level)."""

from __future__ import annotations

import pytest

from satplanner.errors import InputError
from satplanner.robot.commands import CableCommand
from satplanner.robot.protocol import (
    CLIENT_TYPES,
    KEY_ENV,
    ProtocolError,
    ReplayWindow,
    Timings,
    decode,
    encode,
    load_key,
    notice,
    read_notice,
)

KEY = b"0123456789abcdef0123"
HELLO = {"t": "hello", "seq": 0, "nonce": "ab" * 16}
CMD = {"t": "cmd", "sid": "s" * 32, "seq": 3, "id": 1, "cmd": {"cable": [4, 10]}}


def test_round_trip() -> None:
    for message in (HELLO, CMD):
        assert decode(KEY, encode(KEY, message), CLIENT_TYPES) == message


@pytest.mark.parametrize(
    ("data", "reason"),
    [
        (encode(b"another key of 16+ bytes", HELLO), "bad-signature"),
        (encode(KEY, HELLO)[:-1], "bad-signature"),
        (b"SATR\x01" + b"\0" * 40, "bad-signature"),
        (b"garbage", "malformed"),
        (b"", "malformed"),
        (b"SATR\x02" + encode(KEY, HELLO)[5:], "malformed"),
        (encode(KEY, {"t": "welcome", "seq": 1, "sid": "x"}), "malformed"),  # a robot message sent to the robot
        (encode(KEY, {"t": "cmd", "seq": 1}), "malformed"),  # no session
        (encode(KEY, {"t": "hb", "sid": "x", "seq": -1}), "malformed"),
        (encode(KEY, {"t": "hb", "sid": "x", "seq": True}), "malformed"),
    ],
)
def test_bad_datagrams_are_refused(data: bytes, reason: str) -> None:
    with pytest.raises(ProtocolError) as info:
        decode(KEY, data, CLIENT_TYPES)
    assert info.value.reason == reason


def test_every_flipped_bit_breaks_the_signature() -> None:
    data = bytearray(encode(KEY, CMD))
    for i in range(5, len(data)):
        for bit in (0, 7):
            bad = bytearray(data)
            bad[i] ^= 1 << bit
            with pytest.raises(ProtocolError):
                decode(KEY, bytes(bad), CLIENT_TYPES)


def test_replay_window_accepts_each_number_once_and_tolerates_reordering() -> None:
    w = ReplayWindow(size=8)
    assert [w.accept(s) for s in (1, 3, 2, 3, 1, 10)] == [True, True, True, False, False, True]
    assert w.accept(4) and not w.accept(2)  # 2 is too old now (10 - 8)
    assert not w.accept(10)


def test_notices() -> None:
    assert read_notice(notice("bad-signature")) == "bad-signature"
    assert read_notice(b"SATNnot json") is None
    assert read_notice(encode(KEY, HELLO)) is None


def test_keys(tmp_path, monkeypatch) -> None:
    monkeypatch.delenv(KEY_ENV, raising=False)
    with pytest.raises(InputError, match="no robot key"):
        load_key()
    f = tmp_path / "k"
    f.write_text("a-long-enough-secret\n")
    assert load_key(key_file=f) == b"a-long-enough-secret"
    monkeypatch.setenv(KEY_ENV, "from-the-environment")
    assert load_key() == b"from-the-environment"
    assert load_key("given-on-the-line!") == b"given-on-the-line!"
    with pytest.raises(InputError, match="too short"):
        load_key("short")
    with pytest.raises(InputError, match="either"):
        load_key("given-on-the-line!", f)
    with pytest.raises(InputError, match="cannot read"):
        load_key(key_file=tmp_path / "missing")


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
