"""Weak robot keys, given every way a key is given: refused with one line saying how to make one (exit 2)."""

from __future__ import annotations

import os
import subprocess
import sys

from fault_robot import ROOT
from fault_table import record

from satplanner.robot.keys import KEY_ENV

WEAK = {
    "0" * 31: "odd number of hex digits",
    "0" * 32: "repeats a few byte values",
    "CorrectHorseBatteryStaples": "reads like words",
    "Password1234567890abcd": "reads like words or counting",
    "0102" * 8: "repeats a few byte values",
    "00112233445566778899aabbccddeeff": "counting or repeating pattern",
    "6661756c74732d73756974652d6b6579": "text written as hex",
}


def refused(args: list[str], key: str | None) -> str:
    """The one-line refusal of ``satplanner robot ARGS`` with ``key`` in the environment (exit 2 asserted)."""
    env = {k: v for k, v in os.environ.items() if k != KEY_ENV} | {"PYTHONPATH": str(ROOT / "src")}
    if key is not None:
        env[KEY_ENV] = key
    out = subprocess.run([sys.executable, "-m", "satplanner", "robot", *args], capture_output=True, text=True,
                         env=env, timeout=120)  # fmt: skip
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 2 and len(lines) == 1 and "Traceback" not in out.stderr, out.stderr
    assert "satplanner robot new-key" in lines[0], lines[0]
    return lines[0]


def test_weak_keys_are_refused_by_the_robot_and_the_controller(tmp_path) -> None:
    tried = 0
    for key, cause in WEAK.items():
        assert cause in refused(["serve", "--bind", "127.0.0.1:0"], key)  # the robot never starts
        key_file = tmp_path / "robot.key"
        key_file.write_text(key + "\n")
        key_file.chmod(0o600)
        drive = ["drive", "--robot", "127.0.0.1:9", "--path", "0,0;1,0"]
        assert cause in refused([*drive, "--key-file", str(key_file)], None)  # nor connects
        tried += 2
    assert "no robot key" in refused(["serve", "--bind", "127.0.0.1:0"], None)
    outcome = f"{len(WEAK)} weak keys, from the environment and a key file, and no key: refused with one line"
    record("weak-keys", tried + 1, outcome + " saying how to make a key, exit 2")
