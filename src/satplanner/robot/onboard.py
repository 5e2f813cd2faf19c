"""What the robot carries on board for the closed loop: its world, its LiDAR and where it is.

``satplanner robot serve --world MAP --start X,Y`` runs a :class:`~satplanner.robot.server.RobotServer`
whose robot stands on cell ``start`` of ``MAP``. :class:`Onboard` adds two requests to the link
(:meth:`~satplanner.robot.server.RobotServer.add_request`; requests never move the robot):

* ``where`` → ``here``: the cell the robot occupies, from its *measured* centre and the ground
  mapping fitted when it started (sent along, so the Controller plans in the same cells), and
  the robot's face and pose;
* ``scan`` → ``scan``: the LiDAR scan from that cell, as one code per disc slot (``0`` unseen,
  ``1`` free, ``2`` blocked, in :attr:`satplanner.sim.sensors.RayTable.deltas` order): bounded
  by the range, 127 characters at range 6.

The Controller on the other side (:mod:`satplanner.robot.remote`) asks ``where`` after every move
and ``scan`` after every arrival, so the agent decides from where the robot really is.
"""

from __future__ import annotations

from typing import Any

from satplanner.robot.actuators import Actuators
from satplanner.robot.groundmap import HexGroundMap, MappingSpec
from satplanner.robot.kinematics import RollingModel
from satplanner.robot.server import RobotServer, Session
from satplanner.sim.sensors import Lidar
from satplanner.world.hexgrid import Offset
from satplanner.world.hexmap import HexMap

DEFAULT_RANGE = 6


class Onboard:
    """The world ``world`` around a robot that started on cell ``start``, answering ``where`` and ``scan``."""

    def __init__(
        self, world: HexMap, start: Offset, actuators: Actuators, model: RollingModel, lidar_range: int = DEFAULT_RANGE
    ) -> None:
        world.check_cell(start, "--start")
        self.world = world
        self.actuators = actuators
        self.lidar = Lidar(lidar_range)
        state = actuators.observe()
        if state is None:
            raise ValueError("an on-board world needs a robot that can measure its pose")
        self.mapping: HexGroundMap = MappingSpec().fit(model, state, start)

    def attach(self, server: RobotServer) -> None:
        """Answer ``where`` and ``scan`` on ``server``'s link."""
        server.add_request("where", "here", self._where)
        server.add_request("scan", "scan", self._scan)

    def cell(self) -> Offset:
        """The cell of the mapping nearest the robot's measured centre."""
        state = self.actuators.observe()
        assert state is not None
        x, y = self.mapping.cell(state.footprint)
        return int(x), int(y)

    def _where(self, _session: Session, _message: dict[str, Any]) -> dict[str, Any]:
        state = self.actuators.observe()
        assert state is not None
        return {
            "cell": list(self.cell()),
            "face": list(state.face),
            "pose": {"rotation": state.pose.rotation.tolist(), "translation": state.pose.translation.tolist()},
            "mapping": self.mapping.to_dict(),
            "range": self.lidar.range,
            "size": [self.world.width, self.world.height],
        }

    def _scan(self, _session: Session, _message: dict[str, Any]) -> dict[str, Any]:
        cell = self.cell()
        _, _, codes = self.lidar.cast(self.world, cell)
        return {"cell": list(cell), "codes": "".join(map(str, codes.tolist()))}
