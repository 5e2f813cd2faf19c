"""The fault suite's robot on loopback: the key, the fast link timings, the model, the CLI in a subprocess.

A plain helper module (not a conftest), so the tests import it by its own name: ``from conftest
import ...`` resolves to whichever conftest pytest loaded last, which depends on the order of the
paths on the command line.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from pathlib import Path
from typing import Any

from satplanner.robot.actuators import KinematicActuators
from satplanner.robot.calibration import gait_model
from satplanner.robot.keys import KEY_ENV
from satplanner.robot.protocol import Timings

ROOT = Path(__file__).resolve().parents[2]
KEY_HEX = "4a0b7b0968b8aa83358f756bb713a083"
KEY = bytes.fromhex(KEY_HEX)
FAST = Timings(retransmit=0.02, retransmit_max=0.08, heartbeat=0.08, link_timeout=1.0, connect_timeout=1.5)
MODEL = gait_model()
START = MODEL.robot.equilateral_faces[0]


def robot(step_time: float = 0.0) -> KinematicActuators:
    """A kinematic robot resting on its first equilateral face."""
    return KinematicActuators(MODEL, MODEL.rest(START), step_time=step_time)


def satplanner(*args: str, **kw: Any) -> subprocess.Popen[str]:
    """The CLI in a subprocess with the suite's robot key in its environment."""
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), KEY_ENV: KEY_HEX}
    return subprocess.Popen([sys.executable, "-m", "satplanner", *args], env=env, text=True, **kw)


def free_port() -> int:
    """A UDP port free on 127.0.0.1 now."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])
