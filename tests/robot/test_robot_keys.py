"""Robot keys: written as hex or base64 of 128 random bits, judged by what they decode to and how they read."""

from __future__ import annotations

import base64
import os
import secrets
import subprocess
import sys
from pathlib import Path

import pytest

from satplanner.errors import InputError
from satplanner.robot.keys import KEY_ENV, decode_key, load_key, new_key

ROOT = Path(__file__).resolve().parents[2]
HEX = "3f9ac1e07b52d8946e0d2ab7c3518f64"


@pytest.mark.parametrize(
    ("text", "key"),
    [
        (HEX, bytes.fromhex(HEX)),
        ("  " + HEX.upper() + "\r\n", bytes.fromhex(HEX)),
        ("P5rB4HtS2JRuDSq3w1GPZA", bytes.fromhex(HEX)),  # urlsafe base64, unpadded
        ("P5rB4HtS2JRuDSq3w1GPZA==", bytes.fromhex(HEX)),  # standard base64
    ],
)
def test_keys_are_hex_or_base64_of_128_bits(text: str, key: bytes) -> None:
    assert decode_key(text) == key


@pytest.mark.parametrize(
    ("text", "cause"),
    [
        ("a-long-enough-looking-passphrase", "hex or base64"),  # 32 characters, but a password
        ("0123456789abcdef0123456789abcd", "too short: 120 bits"),
        ("P5rB4HtS2JRuDSq3w1GP", "too short"),
        ("", "hex or base64"),
        ("0" * 31, "odd number of hex digits"),  # never read as base64
        ("00" * 16, "repeats a few byte values"),
        ("0102" * 8, "repeats a few byte values"),
        ("00112233445566778899aabbccddeeff", "counting or repeating pattern"),
        ("6661756c74732d73756974652d6b6579", "text written as hex"),  # "faults-suite-key"
        ("CorrectHorseBatteryStaples", "reads like words"),
        ("Password1234567890abcd", "reads like words or counting"),
    ],
)
def test_weak_keys_are_refused_saying_how_to_make_one(text: str, cause: str) -> None:
    with pytest.raises(InputError, match=cause) as refused:
        decode_key(text)
    assert "satplanner robot new-key" in str(refused.value) or "no robot key" in str(refused.value)


def test_random_keys_pass_and_made_keys_always_do() -> None:
    """Hex keys of random bytes are never refused; base64 ones about once in 10,000 (this checks 2,000)."""
    for _ in range(2000):
        decode_key(secrets.token_hex(16))
        decode_key(new_key())
    refused = 0
    for _ in range(2000):
        try:
            decode_key(secrets.token_urlsafe(16))
            decode_key(base64.b64encode(os.urandom(16)).decode())
        except InputError:
            refused += 1
    assert refused <= 2


def new_key_cli(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    return subprocess.run([sys.executable, "-m", "satplanner", "robot", "new-key", *args], capture_output=True,
                          text=True, env=env, timeout=120)  # fmt: skip


def test_new_key_makes_a_private_file_once(tmp_path) -> None:
    out = tmp_path / "robot.key"
    made = new_key_cli("--out", str(out))
    assert made.returncode == 0 and out.stat().st_mode & 0o777 == 0o600
    assert len(load_key(key_file=out)) == 16
    again = new_key_cli("--out", str(out))
    assert again.returncode == 2 and "exists already" in again.stderr and "Traceback" not in again.stderr
    printed = new_key_cli()
    assert printed.returncode == 0 and len(decode_key(printed.stdout)) == 16


def test_keys_from_every_source_are_stripped_alike(tmp_path, monkeypatch) -> None:
    monkeypatch.delenv(KEY_ENV, raising=False)
    with pytest.raises(InputError, match="no robot key"):
        load_key()
    f = tmp_path / "k"
    f.write_text(f"\n {HEX} \n")
    f.chmod(0o600)
    warnings: list[str] = []
    assert load_key(key_file=f, warn=warnings.append) == bytes.fromhex(HEX) and not warnings
    monkeypatch.setenv(KEY_ENV, f"\t{HEX}\n")
    assert load_key() == bytes.fromhex(HEX)
    assert load_key(f" {HEX}\n") == bytes.fromhex(HEX)
    monkeypatch.setenv(KEY_ENV, "  ")
    with pytest.raises(InputError, match="no robot key"):
        load_key()
    with pytest.raises(InputError, match="either"):
        load_key(HEX, f)
    with pytest.raises(InputError, match="cannot read"):
        load_key(key_file=tmp_path / "missing")
    with pytest.raises(InputError, match="not a regular file"):
        load_key(key_file=tmp_path)


def test_a_key_file_readable_by_others_is_warned_about(tmp_path) -> None:
    f = tmp_path / "k"
    f.write_text(HEX)
    f.chmod(0o644)
    warnings: list[str] = []
    assert load_key(key_file=f, warn=warnings.append) == bytes.fromhex(HEX)
    assert len(warnings) == 1 and "readable by group or others" in warnings[0] and "644" in warnings[0]
