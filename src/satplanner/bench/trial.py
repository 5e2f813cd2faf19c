"""Running one benchmark trial: plan, check the path independently, record the outcome.

Every returned path goes through :func:`satplanner.world.pathcheck.path_problem`; a path that
fails it counts as a failure of kind ``invalid-path`` and carries a warning. An exception
inside a planner is caught and reported as the trial's ``error``, and so is a result that is not a
well-formed :class:`PlanResult` (a plugin's garbage: :func:`result_problem`) and a transient failure
(an LLM endpoint that stayed down): such a trial is *not* stored, so a rerun retries it.

The robot a trial runs on is its *executor* (:data:`EXECUTORS`): ``grid``, the in-process grid
simulator behind :meth:`~satplanner.planners.base.Planner.plan` (every planner; the default), or a
simulated tensegrity (``kinematic``, ``mujoco``: :func:`satplanner.robot.executors.robot_executor`)
that a planner which senses drives move by move. A robot trial's ``details["execution"]`` holds
the executor's statistics (rolls, deviation from the hex path in strut lengths, off-target
arrivals, CPU time per move).
"""

from __future__ import annotations

import json
import numbers
import time
import traceback
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from satplanner.errors import InputError, check_choice
from satplanner.failure import FailureKind
from satplanner.planners.base import OnlinePlanner, Planner, PlanResult, Problem
from satplanner.sim.executor import NavigationProblem
from satplanner.world.pathcheck import path_problem
from satplanner.world.scenario import Trial


@dataclass(frozen=True)
class TrialOutcome:
    """What the results database stores for one planner on one trial."""

    trial_id: str
    success: bool
    path_length: int | None
    search_space: int | None
    wall_time_s: float
    failure_reason: str | None = None
    failure_kind: FailureKind | None = None
    warning: str | None = None
    path: list[list[int]] = field(default_factory=list)
    details: dict[str, Any] = field(default_factory=dict)
    error: str | None = None
    """Set when the planner raised: the trial is not stored and is retried on the next run."""


def trial_seed(trial_id: str) -> int:
    """A stable per-trial seed (CRC-32 of the trial id), so sampling planners are reproducible."""
    return zlib.crc32(trial_id.encode())


EXECUTORS = ("grid", "kinematic", "mujoco")
"""What a trial's robot can be: the grid simulator (default), the kinematic or the MuJoCo tensegrity."""


def check_executor(planner: Planner, executor: str) -> None:
    """Raise :class:`InputError` when ``planner`` cannot run on ``executor`` (unknown name, a known-map planner).

    A planner that reads the whole map in advance (A*, RRT*, ...) is refused on a robot rather
    than rolling its finished path: the comparison is of planners that sense from where the robot is.
    """
    check_choice(executor, EXECUTORS, "executor")
    if executor != "grid" and (planner.knows_map or not isinstance(planner, OnlinePlanner)):
        raise InputError(
            f"planner {planner.name!r} knows the map in advance; executor {executor!r} runs only planners "
            "that sense (satplanner, dstar-lite, dwa, apf, rl)"
        )


def _solve(planner: Planner, trial: Trial, problem: Problem, executor: str) -> PlanResult:
    """``planner.plan`` on the grid, or the planner driving a fresh simulated robot on the trial's map."""
    if executor == "grid":
        return planner.plan(problem)
    assert isinstance(planner, OnlinePlanner)  # check_executor refused the others before any trial ran
    from satplanner.robot.executors import robot_executor  # the robot's gait model only for robot trials

    robot = robot_executor(trial.hexmap, executor, planner.lidar_range)
    try:
        size = (trial.hexmap.width, trial.hexmap.height)
        result = planner.drive(robot, NavigationProblem(trial.start, trial.goal, size))
    finally:
        stats = robot.finish()
    result.details = {**result.details, "execution": stats}
    return result


def _integer(value: object) -> bool:
    """An integer of any kind (numpy's too), not a bool."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def result_problem(result: object) -> str | None:
    """Why ``result`` is not a well-formed :class:`PlanResult` (None if it is): its type and its fields' types.

    Checked before anything of it is used, so a planner's garbage (a plugin's, say) is one
    trial's error, never the benchmark's traceback; whether the path is a valid path is
    :func:`~satplanner.world.pathcheck.path_problem`'s question, asked after.
    """
    if not isinstance(result, PlanResult):
        return f"a {type(result).__name__}, not a PlanResult"
    if not isinstance(result.success, bool):
        return f"success is a {type(result.success).__name__}"
    space = result.search_space
    if space is not None and (not _integer(space) or space < 0):
        return f"search space {space!r} is not a count"
    path = result.path
    cells = (
        isinstance(path, Sequence)
        and not isinstance(path, str | bytes)
        and all(isinstance(c, Sequence) and len(c) == 2 and _integer(c[0]) and _integer(c[1]) for c in path)
    )
    return None if cells else "the path is not a list of (x, y) integer cells"


def run_trial(planner: Planner, trial: Trial, executor: str = "grid") -> TrialOutcome:
    """Solve ``trial`` with ``planner`` on ``executor`` and check the result; never raises for planner errors."""
    problem = Problem(trial.hexmap, trial.start, trial.goal, seed=trial_seed(trial.trial_id))
    t0 = time.perf_counter()
    try:
        result = _solve(planner, trial, problem, executor)
    except Exception as exc:  # a planner bug or an outage: report, do not store
        return TrialOutcome(
            trial.trial_id,
            False,
            None,
            None,
            time.perf_counter() - t0,
            error=f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=8)}",
        )
    malformed = result_problem(result)
    if malformed is not None:  # a planner bug too (a plugin's, say): reported like an exception
        return TrialOutcome(trial.trial_id, False, None, None, time.perf_counter() - t0,
                            error=f"malformed result from {planner.name}: {malformed}")  # fmt: skip
    if not result.success and result.failure_kind is not None and result.failure_kind.transient:
        # The endpoint was down: not an outcome of the planner, so not stored; the next run retries it.
        return TrialOutcome(
            trial.trial_id, False, None, None, result.wall_time_s, error=f"transient: {result.failure_reason}"
        )
    path = [[int(x), int(y)] for x, y in result.path]
    success, reason, kind, warning = result.success, result.failure_reason, result.failure_kind, None
    if success:
        problem_text = path_problem(trial.hexmap, result.path, trial.start, trial.goal)
        if problem_text is not None:
            success, reason, kind = False, f"invalid path: {problem_text}", FailureKind.INVALID_PATH
            warning = f"{planner.name} returned an invalid path on {trial.trial_id}: {problem_text}"
    return TrialOutcome(
        trial_id=trial.trial_id,
        success=success,
        path_length=len(result.path) - 1 if success else None,
        search_space=result.search_space,
        wall_time_s=result.wall_time_s,
        failure_reason=None if success else (reason or "unknown"),
        failure_kind=None if success else (kind or FailureKind.UNKNOWN),
        warning=warning,
        path=path,
        details=_json_safe(result.details),
    )


def _json_safe(details: dict[str, Any]) -> dict[str, Any]:
    """``details`` round-tripped through JSON (non-JSON values become strings)."""
    safe: dict[str, Any] = json.loads(json.dumps(details, default=str))
    return safe
