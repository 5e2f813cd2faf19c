"""Fixtures of the fault suite: robot servers on loopback and lossy relays (helpers: ``fault_robot``)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest
from fault_robot import FAST, KEY, robot

from satplanner.robot.faultlink import Faults, FaultyLink
from satplanner.robot.protocol import Timings
from satplanner.robot.server import RobotServer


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
