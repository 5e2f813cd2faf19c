"""What the code around a compiled core costs, against the core alone (``satplanner experiment overhead``).

Two cores, each measured against itself in the same run, in CPU seconds (a ratio, so a loaded machine
distorts it less than a wall-clock figure):

* ``plan()`` of ``astar-hex`` against its compiled kernel called directly on the same query (buffers,
  start and goal prepared once: :func:`~satplanner.world.graphsearch.bare_kernel`), on the scale
  experiment's 15-move query of the 1024² random map and on the long query of the 128² and 1024² mazes;
  the kernel is called as ``plan()`` calls it (its typed entry) and through numba's dispatcher (as a numba
  function usually is); the three are interleaved, round by round, and each figure is the median of the rounds;
* the floor under a short query: a kernel with the A* kernel's arguments and an empty body, called both ways
  (what converting the arguments costs, and what numba's dispatch adds to it), and the result ``plan()`` must
  build and time whatever it calls;
* a fresh process's first ``satplanner plan`` on a map too large to search uncompiled (100 × 115): the
  search time it reports against the one-off load it reports apart (numba's import, the kernels' loading);
* the MuJoCo executor's step (a command's ramp, lift test, release and settling, over two rolls) against
  the ``mj_step`` calls inside it: the same rolls run timed as a whole and with each ``mj_step`` timed,
  alternately, after an untimed run (the trajectories are identical, so are the steps).
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from satplanner.bench.scale import make_map, pair_at
from satplanner.planners.base import PlanResult, Problem
from satplanner.planners.registry import make_planner
from satplanner.world.compiled import compiled_entry, compiled_kernel, one_off_seconds
from satplanner.world.graphsearch import bare_kernel, kernel_arguments
from satplanner.world.hexmap import CellList

QUERIES: tuple[tuple[str, int, int], ...] = (("random", 1024, 15), ("maze", 128, 0), ("maze", 1024, 0))
"""Map kind, size and path length (0: the long pair, about the map's width) of the measured queries."""
ROUNDS = 7


def _cpu_per_call(fn: Callable[[], object], calls: int) -> float:
    t0 = time.process_time()
    for _ in range(calls):
        fn()
    return (time.process_time() - t0) / calls


def search_wrapper(rounds: int = ROUNDS) -> list[dict[str, Any]]:
    """Per query: CPU microseconds of ``plan()``, of the bare kernel as ``plan()`` calls it and through numba's
    dispatcher (medians of interleaved rounds), and ``plan()``'s ratio to each."""
    planner = make_planner("astar-hex")
    rows = []
    for kind, n, length in QUERIES:
        hexmap = make_map(kind, n, 0)
        start, goal, moves = pair_at(hexmap, length or n)
        problem = Problem(hexmap, start, goal)
        runs = [lambda p=problem: planner.plan(p), bare_kernel(hexmap, start, goal, "hex"),
                bare_kernel(hexmap, start, goal, "hex", dispatch=True)]  # fmt: skip
        planner.plan(problem)
        calls = max(20, 20_000 // moves)
        times: list[list[float]] = [[] for _ in runs]
        for _ in range(rounds):
            for run, t in zip(runs, times, strict=True):
                t.append(_cpu_per_call(run, calls))
        p, k, d = (statistics.median(t) * 1e6 for t in times)
        rows.append({"query": f"{kind}-{n}", "moves": moves, "plan_us": p, "kernel_us": k, "kernel_dispatch_us": d,
                     "ratio": p / k, "ratio_dispatch": p / d})  # fmt: skip
    return rows


def _empty_search(blocked, w, h, steps, s, t, use_hex, stamp, ints, order, hkey, out, off):  # type: ignore[no-untyped-def]
    """The A* kernel's arguments and result, no search: what any call of it costs."""
    return 0, 0, -1


def _bare_result(cells: np.ndarray, w: int, expanded: int, end: int) -> PlanResult:
    """What any ``plan()`` of a graph search builds and times around its kernel, and nothing else: the two clock
    and the two one-off-ledger reads, the result with its path and explored cells."""
    booked, t0 = one_off_seconds(), time.perf_counter()
    path, explored = CellList(cells, w, expanded, end), CellList(cells, w, 0, expanded)
    result = PlanResult("astar-hex", True, path, expanded, expanded, 0.0, 0.0, None, {}, explored)
    result.wall_time_s, result.load_time_s = time.perf_counter() - t0, one_off_seconds() - booked
    return result


def call_floor(rounds: int = ROUNDS, calls: int = 20_000) -> dict[str, float]:
    """The floor under the 15-move query, in CPU microseconds per call (medians of interleaved rounds): a kernel with
    the A* kernel's arguments and an empty body through its typed entry (as ``plan()`` calls the kernel) and
    through numba's dispatcher, and the result ``plan()`` must build and time (:func:`_bare_result`). The arguments
    are a 15-move query's on the 128² random map: any map's are of the same types, and cost the same to convert."""
    hexmap = make_map("random", 128, 0)
    start, goal, _ = pair_at(hexmap, 15)
    args = kernel_arguments(hexmap, start, goal, "hex")
    entry, dispatcher = compiled_entry(_empty_search, args), compiled_kernel(_empty_search)
    cells = np.arange(40, dtype=np.int64)
    runs = [lambda: entry(*args), lambda: dispatcher(*args), lambda: _bare_result(cells, 1024, 24, 40)]
    times: list[list[float]] = [[] for _ in runs]
    for _ in range(rounds):
        for run, t in zip(runs, times, strict=True):
            t.append(_cpu_per_call(run, calls))
    e, d, r = (statistics.median(t) * 1e6 for t in times)
    return {"entry_us": e, "dispatch_us": d, "result_us": r}


def first_plan(planner: str) -> dict[str, Any]:
    """``satplanner plan --json`` in a fresh process on a 100 × 115 random map: its reported times."""
    import json
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    from satplanner.world.hexmap import HexMap
    from satplanner.world.mapio import write_map

    hexmap = HexMap(make_map("random", 128, 0).blocked[:115, :100])
    start, goal, _ = pair_at(hexmap, 150)
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "m.map"
        write_map(hexmap, path)
        args = ["plan", str(path), "--start", "{},{}".format(*start), "--goal", "{},{}".format(*goal)]
        cmd = [sys.executable, "-m", "satplanner", *args, "--planner", planner, "--json"]
        out = json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)
    return {k: out.get(k) for k in ("planner", "wall_time_s", "load_time_s", "decision_time_max_s")}


def mujoco_step(rolls: int = 2, rounds: int = 3) -> dict[str, Any] | None:
    """CPU microseconds per executor step and per ``mj_step`` inside it, and their ratio (None without MuJoCo).

    One untimed run first (a process's first rolls ran 1.5x slower than the next ones), then ``rounds``
    plain and timed runs alternately; each figure is the median of its runs. The timers around each
    ``mj_step`` (a CPU-clock read is a system call) count into its figure, so the ratio reads low by their
    cost; callgrind's instruction count (``benchmarks/mujoco_rolls.py``) has no such bias.
    """
    try:
        import mujoco
    except ImportError:
        return None
    _rolls(rolls, None)
    plain, timed = [], []
    for _ in range(rounds):
        plain.append(_rolls(rolls, None))
        timed.append(_rolls(rolls, mujoco.mj_step))
    if len({r["digest"] for r in plain + timed}) != 1:
        raise RuntimeError("the timed runs rolled differently from the plain ones")
    steps = plain[0]["steps"]
    step_us = statistics.median(r["cpu_s"] for r in plain) / steps * 1e6
    mj_us = statistics.median(r["mj_step_s"] for r in timed) / steps * 1e6
    return {"steps": steps, "step_us": step_us, "mj_step_us": mj_us, "ratio": step_us / mj_us}


def _rolls(rolls: int, mj_step: Any) -> dict[str, Any]:
    """The executor rolls ``rolls`` rolls off its start face; with ``mj_step`` given, each step is timed."""
    import hashlib

    from satplanner.robot.calibration import gait_model
    from satplanner.robot.commands import CableCommand
    from satplanner.robot.physics import MujocoActuators

    model = gait_model()
    robot = MujocoActuators(model, model.rest(model.robot.equilateral_faces[0]))
    inner = [0.0]
    if mj_step is not None:

        def timed_step(m: Any, d: Any) -> None:
            t0 = time.process_time()
            mj_step(m, d)
            inner[0] += time.process_time() - t0

        robot.mujoco_module = type("TimedMujoco", (), {"mj_step": staticmethod(timed_step)})
    params = robot.robot.params
    commands = [
        CableCommand.for_tip(params, tip.cable, robot.robot.is_equilateral(tip.face))
        for roll in model.rolls(robot.observe().face)[:rolls]
        for tip in roll.tips
    ]
    sim0, t0 = robot.data.time, time.process_time()
    outcomes = [robot.execute(c) for c in commands]
    cpu_s = time.process_time() - t0
    digest = hashlib.sha256(robot.data.qpos.tobytes() + repr(outcomes).encode()).hexdigest()
    steps = round((robot.data.time - sim0) / params.timestep)
    return {"steps": steps, "cpu_s": cpu_s, "mj_step_s": inner[0], "digest": digest}
