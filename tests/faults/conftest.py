"""Shared pieces of the fault suite: robots on loopback, lossy relays, the fault table's recorder."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from satplanner.robot.actuators import KinematicActuators
from satplanner.robot.calibration import gait_model
from satplanner.robot.faultlink import Faults, FaultyLink
from satplanner.robot.protocol import KEY_ENV, Timings
from satplanner.robot.server import RobotServer

ROOT = Path(__file__).resolve().parents[2]
KEY_HEX = "6661756c74732d73756974652d6b6579"
KEY = bytes.fromhex(KEY_HEX)
FAST = Timings(retransmit=0.02, retransmit_max=0.08, heartbeat=0.08, link_timeout=1.0, connect_timeout=1.5)
MODEL = gait_model()
START = MODEL.robot.equilateral_faces[0]


def robot(step_time: float = 0.0) -> KinematicActuators:
    """A kinematic robot resting on its first equilateral face."""
    return KinematicActuators(MODEL, MODEL.rest(START), step_time=step_time)


@pytest.fixture
def servers() -> Iterator[Any]:
    """``servers(step_time=0, bind=..., timings=FAST)`` starts a robot server; all stop after the test."""
    started: list[RobotServer] = []

    def start(step_time: float = 0.0, bind: tuple[str, int] = ("127.0.0.1", 0), timings: Timings = FAST,
              **kw: Any) -> RobotServer:  # fmt: skip
        server = RobotServer(robot(step_time), KEY, bind, timings, **kw).start()
        started.append(server)
        return server

    yield start
    for s in started:
        s.stop()


@pytest.fixture
def links() -> Iterator[Any]:
    """``links(target, faults, seed, tamper=None)`` starts a relay; all stop after the test."""
    made: list[FaultyLink] = []

    def make(target: tuple[str, int], faults: Faults | None = None, seed: int = 0, **kw: Any) -> FaultyLink:
        link = FaultyLink(target, faults or Faults(), seed, **kw)
        made.append(link)
        return link

    yield make
    for link in made:
        link.stop()


def satplanner(*args: str, **kw: Any) -> subprocess.Popen[str]:
    """The CLI in a subprocess with the suite's robot key in its environment."""
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), KEY_ENV: KEY_HEX}
    return subprocess.Popen([sys.executable, "-m", "satplanner", *args], env=env, text=True, **kw)


def free_port() -> int:
    """A UDP port free on 127.0.0.1 now."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])
