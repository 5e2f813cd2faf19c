"""What the code around a compiled core costs, against the core alone (``satplanner experiment overhead``).

Two cores, each measured against itself in the same run, in CPU seconds (a ratio, so a loaded machine
distorts it less than a wall-clock figure):

* ``plan()`` of ``astar-hex`` against its compiled kernel called directly on the same query (buffers,
  start and goal prepared once: :func:`~satplanner.world.graphsearch.bare_kernel`), on the scale
  experiment's 15-move query of the 1024² random map and on the long query of the 128² and 1024² mazes;
  the two are interleaved, round by round, and each figure is the median of the rounds;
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

from satplanner.bench.scale import make_map, pair_at
from satplanner.planners.base import Problem
from satplanner.planners.registry import make_planner
from satplanner.world.graphsearch import bare_kernel

QUERIES: tuple[tuple[str, int, int], ...] = (("random", 1024, 15), ("maze", 128, 0), ("maze", 1024, 0))
"""Map kind, size and path length (0: the long pair, about the map's width) of the measured queries."""
ROUNDS = 7


def _cpu_per_call(fn: Callable[[], object], calls: int) -> float:
    t0 = time.process_time()
    for _ in range(calls):
        fn()
    return (time.process_time() - t0) / calls


def search_wrapper(rounds: int = ROUNDS) -> list[dict[str, Any]]:
    """Per query: CPU seconds of ``plan()`` and of the bare kernel, medians of interleaved rounds, and their ratio."""
    planner = make_planner("astar-hex")
    rows = []
    for kind, n, length in QUERIES:
        hexmap = make_map(kind, n, 0)
        start, goal, moves = pair_at(hexmap, length or n)
        problem = Problem(hexmap, start, goal)
        kernel = bare_kernel(hexmap, start, goal, "hex")
        planner.plan(problem)
        calls = max(20, 20_000 // moves)
        plan_s, kernel_s = [], []
        for _ in range(rounds):
            plan_s.append(_cpu_per_call(lambda p=problem: planner.plan(p), calls))
            kernel_s.append(_cpu_per_call(kernel, calls))
        p, k = statistics.median(plan_s), statistics.median(kernel_s)
        rows.append({"query": f"{kind}-{n}", "moves": moves, "plan_us": p * 1e6, "kernel_us": k * 1e6, "ratio": p / k})
    return rows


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
