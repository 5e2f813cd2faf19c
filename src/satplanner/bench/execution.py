"""Execution columns of a benchmark row on a simulated robot: rolls per move, deviation, off-target arrivals.

A trial on the ``kinematic`` or ``mujoco`` executor stores the executor's statistics in
``details["execution"]`` (:meth:`satplanner.robot.executors.RobotExecutor.finish`); a table row
sums them over every stored trial of the spec (failed ones included: the robot rolled those
moves too). Deviations are the measured centre's distance from the hex path, in strut lengths.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any


@dataclass(frozen=True)
class ExecutionStats:
    """One spec's execution figures over its stored robot trials."""

    trials: int
    moves: int
    rolls: int
    rolls_per_move: float | None
    mean_deviation: float | None
    """Mean over every carried-out move of its largest deviation from the hex path (strut lengths)."""
    max_deviation: float | None
    off_target: int
    """Moves that ended in another cell than the one intended (counted, never hidden)."""
    executor_cpu_ms_per_move: float | None

    def to_dict(self) -> dict[str, Any]:
        """JSON form (``bench --json``'s ``execution`` field)."""
        return {**asdict(self), "units": "strut lengths"}


def execution_stats(details: list[dict[str, Any]]) -> ExecutionStats | None:
    """The figures of the trials whose ``details`` carry ``execution`` (None when none does)."""
    runs = [d["execution"] for d in details if isinstance(d.get("execution"), dict)]
    if not runs:
        return None
    moves = sum(int(r["moves"]) for r in runs)
    rolls = sum(int(r["rolls"]) for r in runs)
    with_dev = [r for r in runs if r.get("mean_deviation") is not None]
    dev_moves = sum(int(r["moves"]) for r in with_dev)
    mean_dev = sum(float(r["mean_deviation"]) * int(r["moves"]) for r in with_dev) / dev_moves if dev_moves else None
    maxima = [float(r["max_deviation"]) for r in runs if r.get("max_deviation") is not None]
    cpu = [(float(r["executor_cpu_ms_per_move"]), int(r["moves"])) for r in runs if r.get("executor_cpu_ms_per_move")]
    cpu_moves = sum(n for _, n in cpu)
    return ExecutionStats(
        trials=len(runs),
        moves=moves,
        rolls=rolls,
        rolls_per_move=rolls / moves if moves else None,
        mean_deviation=mean_dev,
        max_deviation=max(maxima, default=None),
        off_target=sum(len(r.get("off_target") or []) for r in runs),
        executor_cpu_ms_per_move=sum(ms * n for ms, n in cpu) / cpu_moves if cpu_moves else None,
    )


def execution_headers() -> list[str]:
    """The table's execution columns."""
    return ["Rolls/move", "Deviation mean (L)", "Deviation max (L)", "Off-target"]


def execution_cells(stats: ExecutionStats | None) -> list[str]:
    """A row's execution cells ('—' for a grid row, which rolls nothing)."""
    if stats is None:
        return ["—"] * len(execution_headers())

    def num(x: float | None, digits: int) -> str:
        return "/" if x is None else f"{x:.{digits}f}"

    return [
        num(stats.rolls_per_move, 2),
        num(stats.mean_deviation, 3),
        num(stats.max_deviation, 3),
        f"{stats.off_target} of {stats.moves}",
    ]
