"""The Executor contract as a check, in the spirit of Gymnasium's ``check_env``.

:func:`check_executor` builds an executor on a small fixed world with :data:`CHECK_WORLD` and
drives it through every rule of :mod:`satplanner.sim.executor`; the first rule it breaks raises
:class:`AssertionError` naming it. Every executor of satplanner passes it (the conformance tests
run it over all of them); a new one — another simulator, a real robot — should too.

The scans are compared with the hex LiDAR model (:class:`~satplanner.sim.sensors.Lidar`) from the
cell the executor reports: every executor here simulates that sensor, wherever it runs.
"""

from __future__ import annotations

import json
from collections.abc import Callable

import numpy as np

from satplanner.sim.executor import Executor, MoveReport, MoveStatus
from satplanner.sim.sensors import Lidar, Scan
from satplanner.world.hexgrid import Offset, neighbor
from satplanner.world.hexmap import HexMap

CHECK_WORLD = HexMap(
    np.array(
        [
            [0, 0, 0, 0, 0, 0, 0],
            [0, 0, 0, 0, 1, 0, 0],
            [0, 0, 0, 0, 1, 0, 0],
            [0, 0, 0, 0, 0, 0, 0],
            [0, 0, 0, 0, 0, 0, 0],
        ],
        dtype=bool,
    ),
    "executor-check",
)
"""7 x 5 cells, a two-cell wall at x = 4."""
CHECK_START: Offset = (0, 2)
"""On the west edge, so the W neighbour is off the map."""


def check_executor(make: Callable[[HexMap, Offset], Executor]) -> dict[str, object]:
    """Run the Executor contract on ``make(CHECK_WORLD, CHECK_START)``; returns its ``finish()`` statistics.

    ``make`` builds a fresh, not yet started executor whose world is the given map and whose
    robot stands on the given cell. The checks, in order: the robot starts where it was placed;
    a scan is the LiDAR's view from the robot's cell; a non-neighbour is ``REFUSED`` and an
    off-map or blocked neighbour ``COLLIDED``, both without moving; a free neighbour is reached
    (or, slipping, reported with the cell the robot is really in) and the next scan comes from
    there; ``finish()`` returns JSON-safe statistics.
    """
    executor = make(CHECK_WORLD, CHECK_START)
    try:
        return _check(executor)
    except BaseException:
        executor.finish()
        raise


def _check(executor: Executor) -> dict[str, object]:
    executor.start(CHECK_START)
    lidar = Lidar(executor.lidar_range)
    _expect(executor.position == CHECK_START, f"after start() the robot is at {executor.position}, not {CHECK_START}")
    _check_scan(executor, lidar)
    _check_stays(executor, executor.move((3, 2)), MoveStatus.REFUSED, "a move two cells away")
    _check_stays(executor, executor.move(neighbor(CHECK_START, 3)), MoveStatus.COLLIDED, "a move off the map")
    path = [CHECK_START, (1, 2), (2, 2), (3, 2)]
    for target in path[1:]:
        report = executor.move(target)
        _check_report(report, target)
        _expect(
            report.status in (MoveStatus.REACHED, MoveStatus.OFF_TARGET),
            f"a move to the free neighbour {target} ended {report.status.value}: {report.reason}",
        )
        _expect(report.position == executor.position, "the report's position is not the executor's position")
        _expect((report.status is MoveStatus.REACHED) == (report.position == target), "REACHED means at the target")
        _check_scan(executor, lidar)
        if report.status is MoveStatus.OFF_TARGET:
            break
    else:
        _check_stays(executor, executor.move((4, 2)), MoveStatus.COLLIDED, "a move into the blocked cell (4, 2)")
    stats = executor.finish()
    _expect(isinstance(stats, dict), "finish() must return a dict")
    try:
        json.dumps(stats)
    except TypeError as exc:
        raise AssertionError(f"finish() statistics are not JSON-safe: {exc}") from None
    return stats


def _check_report(report: MoveReport, target: Offset) -> None:
    _expect(isinstance(report, MoveReport), f"move() returned {type(report).__name__}, not a MoveReport")
    _expect(isinstance(report.status, MoveStatus), "MoveReport.status must be a MoveStatus")
    _expect(tuple(report.target) == tuple(target), f"the report's target {report.target} is not {target}")
    x, y = report.position
    _expect(isinstance(x, int) and isinstance(y, int), f"the report's position {report.position} is not two ints")
    _expect(report.ok or bool(report.reason), f"a {report.status.value} move must say why")


def _check_stays(executor: Executor, report: MoveReport, status: MoveStatus, what: str) -> None:
    before = executor.position
    _check_report(report, report.target)
    _expect(report.status is status, f"{what} must be {status.value}, got {report.status.value}")
    _expect(report.position == before == executor.position, f"{what} moved the robot")
    _expect(report.rolls == 0, f"{what} made the robot roll")


def _check_scan(executor: Executor, lidar: Lidar) -> None:
    scan = executor.observe()
    _expect(isinstance(scan, Scan), f"observe() returned {type(scan).__name__}, not a Scan")
    _expect(scan.origin == executor.position, f"the scan comes from {scan.origin}, the robot is at {executor.position}")
    truth = lidar.scan(CHECK_WORLD, executor.position)
    _expect(
        set(scan.free) == set(truth.free) and set(scan.blocked) == set(truth.blocked),
        f"the scan from {scan.origin} is not what the LiDAR sees there",
    )


def _expect(condition: bool, message: str) -> None:
    if not condition:
        raise AssertionError(f"executor contract: {message}")
