"""The remote robot as an Executor: the agent's moves rolled by the Controller over the authenticated link.

The robot holds the world and the LiDAR (:mod:`satplanner.robot.onboard`); this side holds the
Controller. :class:`RemoteExecutor` connects (a :class:`~satplanner.robot.client.RobotClient`
session), tips the robot back onto an equilateral face if an interrupted move left it between
cells (:mod:`satplanner.robot.recovery`), asks the robot ``where`` it is (its cell from its
measured centre, and the ground mapping it fitted when it started, so both sides speak of the
same cells), and then:

* :meth:`~RemoteExecutor.observe` asks for the robot's ``scan`` from the cell it occupies;
* :meth:`~RemoteExecutor.move` refuses a non-neighbour, reports a neighbour the last scan saw
  blocked (or off the map) ``COLLIDED`` without rolling, else re-anchors the Controller on the
  robot's measured pose (closed loop), rolls the move, and asks ``where`` the robot arrived.

Faults. When the link breaks during a move (the robot restarted, or went silent), the executor
reconnects (retrying for ``reconnect_for`` seconds) and asks where the robot is: if it is in the
target cell the move is done, if it is still where it was the move is rolled again, anywhere else
it is reported ``OFF_TARGET`` — the agent goes on from there with its belief. If the robot cannot
be reached again in that time, the move is ``STOPPED`` with the last cell the robot reported (the
robot stops safely on its own after the link timeout). A link that breaks between moves (while
asking for a scan or where the robot is) is reconnected the same way, and the question asked again.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from satplanner.errors import InputError
from satplanner.robot.calibration import gait_model
from satplanner.robot.client import RobotClient
from satplanner.robot.controller import Controller
from satplanner.robot.groundmap import HexGroundMap
from satplanner.robot.kinematics import Pose, RobotState, RollingModel
from satplanner.robot.protocol import LinkError, Timings
from satplanner.robot.recovery import recover
from satplanner.sim.executor import Executor, MoveReport, MoveStatus, refusal
from satplanner.sim.sensors import Lidar, Scan, scan_from_codes
from satplanner.world.hexgrid import Offset


class RemoteExecutor(Executor):
    """The robot at ``address`` (host, port), reached with the shared ``key`` (see the module docstring)."""

    def __init__(
        self,
        address: tuple[str, int],
        key: bytes,
        timings: Timings | None = None,
        model: RollingModel | None = None,
        reconnect_for: float = 10.0,
    ) -> None:
        self.address = address
        self.reconnect_for = reconnect_for
        """Seconds to keep trying to reach the robot again after the link broke during a move."""
        self.key = key
        self.timings = timings
        self.model = model or gait_model()
        self.client: RobotClient | None = None
        self.controller: Controller | None = None
        self.mapping: HexGroundMap | None = None
        self.lidar: Lidar | None = None
        self.lidar_range = 0
        self.map_size: tuple[int, int] = (0, 0)
        self._cell: Offset | None = None
        self._pose: RobotState | None = None
        self._scan: tuple[Scan, np.ndarray] | None = None
        self.reports: list[MoveReport] = []
        self.reconnects = 0
        self.recoveries = 0
        """Half rolls finished or undone (:mod:`satplanner.robot.recovery`) before a session began."""
        self.commands = 0
        """Cable commands the robot carried out for us, over every session and client, by the robot's own count
        where it could tell (:meth:`RobotClient.commands_completed`), recovery tips included."""
        self.retransmissions = 0
        self.rejected = 0

    # --- the link --------------------------------------------------------------------------------

    def connect(self) -> Offset:
        """Open a session, ask where the robot is and anchor a fresh Controller there; returns its cell."""
        self._retire_client()
        client = RobotClient(self.address, self.key, self.timings)
        try:
            client.connect()
            if recover(client, self.model) is not None:  # an interrupted move left it between cells
                self.recoveries += 1
            here = client.request("where", reply="here")
        except BaseException:
            client.sock.close()
            raise
        m = here["mapping"]
        self.mapping = HexGroundMap(
            tuple(m["anchor"]), tuple(m["origin"]), float(m["cell_size_m"]), math.radians(float(m["heading_deg"]))
        )
        self.lidar_range = int(here["range"])
        self.lidar = Lidar(self.lidar_range)
        self.map_size = (int(here["size"][0]), int(here["size"][1]))
        self.client = client
        self.controller = Controller(client, self.model, self.mapping)
        cell = (int(here["cell"][0]), int(here["cell"][1]))
        self.controller.start(cell)
        self._pose = _pose(here)
        self._cell, self._scan = cell, None
        return cell

    def _reconnect(self) -> Offset:
        """:meth:`connect` again, retried for :attr:`reconnect_for` seconds (a restarting robot takes a while)."""
        deadline = time.monotonic() + self.reconnect_for
        while True:
            try:
                return self.connect()
            except LinkError:
                if time.monotonic() >= deadline:
                    raise
                time.sleep(0.2)

    def _retire_client(self) -> None:
        """Count what the current session did and drop it."""
        if self.client is None:
            return
        self.retransmissions += self.client.retransmissions
        self.rejected += self.client.rejected
        self.client.abandon()
        self.commands += self.client.commands_completed()
        self.client = self.controller = None

    def _ask(self, request: str, reply: str) -> dict[str, Any]:
        """The robot's ``reply`` to ``request``; if the link broke (the robot restarted between moves),
        reconnect as after a broken move and ask again (LinkError if the robot cannot be reached again)."""
        assert self.client is not None
        try:
            return self.client.request(request, reply=reply)
        except LinkError:
            self._reconnect()
            self.reconnects += 1
        assert self.client is not None
        return self.client.request(request, reply=reply)

    def _where(self) -> Offset:
        assert self.client is not None
        here = self._ask("where", "here")
        self._pose = _pose(here)
        self._cell, self._scan = (int(here["cell"][0]), int(here["cell"][1])), None
        return self._cell

    # --- Executor --------------------------------------------------------------------------------

    def start(self, start: Offset) -> None:
        cell = self._cell if self.client is not None else self.connect()
        if cell != tuple(start):
            raise InputError(f"the robot is in cell {cell}, not at the start {tuple(start)}")
        self.reports = []

    @property
    def position(self) -> Offset:
        if self._cell is None:
            raise RuntimeError("RemoteExecutor.start() must come before use")
        return self._cell

    def observe(self) -> Scan:
        return self._observe()[0]

    def _observe(self) -> tuple[Scan, np.ndarray]:
        if self._scan is None:
            assert self.client is not None and self.lidar is not None
            reply = self._ask("scan", "scan")
            origin = (int(reply["cell"][0]), int(reply["cell"][1]))
            codes = np.array([int(c) for c in reply["codes"]], dtype=np.int8)
            xs, ys = self.lidar.slots(origin)
            if len(codes) != len(xs):
                raise LinkError("bad-scan", f"the robot sent {len(codes)} scan slots, its range has {len(xs)}")
            self._scan = (scan_from_codes(origin, xs, ys, codes), codes)
        return self._scan

    def move(self, target: Offset) -> MoveReport:
        target = (int(target[0]), int(target[1]))
        report = self._move(self.position, target)
        self.reports.append(report)
        return report

    def _move(self, cell: Offset, target: Offset) -> MoveReport:
        refused = refusal(cell, target)
        if refused is not None:
            return refused
        w, h = self.map_size
        scan, _ = self._observe()
        if not (0 <= target[0] < w and 0 <= target[1] < h) or target in set(scan.blocked):
            return MoveReport(target, MoveStatus.COLLIDED, cell, "the cell is blocked")
        rolled = self._roll(cell, target)
        if rolled.status is MoveStatus.STOPPED:
            try:
                reached = self._reconnect()
            except LinkError as exc:
                return MoveReport(target, MoveStatus.STOPPED, cell, f"{rolled.reason}; reconnecting: {exc}")
            self.reconnects += 1
            if reached == cell:  # the roll never happened: roll it now
                rolled = self._roll(cell, target)
                if rolled.status is MoveStatus.STOPPED:
                    return MoveReport(target, MoveStatus.STOPPED, self.position, rolled.reason)
            else:
                rolled = MoveReport(target, MoveStatus.REACHED, reached, rolls=rolled.rolls)
        reached = self._where() if rolled.status is not MoveStatus.STOPPED else self.position
        status = MoveStatus.REACHED if reached == target else MoveStatus.OFF_TARGET
        reason = "" if reached == target else f"the robot arrived in {reached}"
        info = dict(rolled.info)
        if self._pose is not None and self.mapping is not None:
            gap = (
                np.linalg.norm(self._pose.footprint - self.mapping.ground(target))
                / self.model.robot.params.strut_length
            )
            info["arrival_deviation"] = float(gap)
        return MoveReport(target, status, reached, reason, rolled.rolls, info)

    def _roll(self, cell: Offset, target: Offset) -> MoveReport:
        assert self.controller is not None
        if self._pose is not None:
            self.controller.reanchor(self._pose, cell)
        try:
            return self.controller.execute(target)
        except LinkError as exc:  # a request after the roll failed: the Controller has not noticed
            return MoveReport(target, MoveStatus.STOPPED, cell, str(exc))

    def finish(self) -> dict[str, Any]:
        """Execution and link statistics (JSON-safe); ends the session."""
        done = [r for r in self.reports if r.status in (MoveStatus.REACHED, MoveStatus.OFF_TARGET)]
        rolls = sum(r.rolls for r in done)
        client = self.client
        if client is not None:
            client.close()  # first: the robot's answer to bye carries its final count
            self.commands += client.commands_completed()
            self.retransmissions += client.retransmissions
            self.rejected += client.rejected
            self.client = self.controller = None
        gaps = [float(r.info["arrival_deviation"]) for r in done if "arrival_deviation" in r.info]
        stopped = next((r for r in self.reports if r.status is MoveStatus.STOPPED), None)
        return {
            "backend": "remote",
            "robot": f"{self.address[0]}:{self.address[1]}",
            "moves": len(done),
            "rolls": rolls,
            "rolls_per_move": rolls / len(done) if done else None,
            "mean_deviation": float(np.mean(gaps)) if gaps else None,
            "max_deviation": max(gaps, default=None),
            "deviation": "measured centre after each move to the target cell's centre",
            "off_target": [list(r.position) for r in done if r.status is MoveStatus.OFF_TARGET],
            "collided": sum(r.status is MoveStatus.COLLIDED for r in self.reports),
            "stopped": stopped.reason if stopped else None,
            "interrupted_move": list(stopped.target) if stopped else None,
            "position": None if self._cell is None else list(self._cell),
            "link": {
                "cable_commands": self.commands,
                "retransmissions": self.retransmissions,
                "rejected_datagrams": self.rejected,
                "reconnects": self.reconnects,
                "recoveries": self.recoveries,
            },
        }


def _pose(here: dict[str, Any]) -> RobotState:
    pose = here["pose"]
    return RobotState(
        tuple(int(n) for n in here["face"]),  # type: ignore[arg-type]
        Pose(np.array(pose["rotation"], dtype=float).reshape(3, 3), np.array(pose["translation"], dtype=float)),
    )
