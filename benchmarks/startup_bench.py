"""What the command line costs before and around its work: help, one small plan, a fast benchmark.

Each figure is the CPU time (user + sys, this process's children, from ``os.wait4``) of a fresh
``python -m satplanner ...``, the median over ``--rounds`` runs; the benchmark also gives its wall
time. Printed:

* ``satplanner --help`` and the slowest ``satplanner COMMAND --help``, beside two floors: an empty
  interpreter and one that only imports typer and its rich help formatter (what any typer command
  line with rich help pays);
* ``satplanner plan`` with ``astar`` on a 39x39 map of the default dataset;
* ``satplanner bench --planner astar`` on the default 1,000 trials, each round into a fresh results
  database, with ``--workers 1`` and ``--workers 2``, against the same trials run in one thread of an
  already started process (CPU time of the loop over ``run_trial``, including any one-off loading of
  compiled code the trials trigger); and with ``--limit 1`` (one trial: what the command costs around
  its trials). The CPU time of ``--workers 2`` leaves out worker processes (they are the fork server's
  children); its wall time says whether the second worker paid (``benchmarks/bench_workers.py`` measures
  worker scaling in wall time).

The package's bytecode is compiled first and the children may cache theirs (``PYTHONDONTWRITEBYTECODE``
is left out of their environment), as after ``pip install``: otherwise every run would compile the
modules changed since the last one.

Usage: ``python benchmarks/startup_bench.py [--rounds 5] [--json]`` (it writes the dataset and the
databases in a temporary folder). Run it with ``PYTHONPATH=src`` from a clone, or after ``pip install``.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

COMMANDS = (
    ("plan",), ("dataset",), ("render",), ("bench",), ("table",), ("figures",), ("navigate",), ("view",),
    ("planners",), ("experiment",), ("experiment", "complexity"), ("experiment", "tradeoff"), ("experiment", "agent"),
    ("experiment", "scale"), ("robot",), ("robot", "simulate"), ("robot", "serve"), ("map",), ("map", "import"),
    ("path",), ("path", "export"),
)  # fmt: skip

IN_THREAD = """
import sys, time
from satplanner.bench.trial import run_trial
from satplanner.planners import make_planner
from satplanner.world.scenario import load_trials
from pathlib import Path
trials = [t for f in sorted(Path(sys.argv[1]).glob("*.scen")) for t in load_trials(f)]
planner = make_planner("astar")
t0 = time.process_time()
for t in trials:
    run_trial(planner, t)
print(time.process_time() - t0)
"""


CHILD_ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
"""The children's environment: with bytecode caching, as an installed package runs (pip compiles it)."""


def cpu_of(args: list[str]) -> tuple[float, float, str]:
    """(CPU seconds, wall seconds, stdout) of one child process."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=CHILD_ENV)
    out = proc.stdout.read() if proc.stdout else ""
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode:
        raise SystemExit(f"{' '.join(args)} exited with {proc.returncode}")
    return usage.ru_utime + usage.ru_stime, wall, out


def median_cpu(args: list[str], rounds: int) -> float:
    return statistics.median(cpu_of(args)[0] for _ in range(rounds))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5, help="runs per figure (the median is printed)")
    parser.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    opts = parser.parse_args()
    py, cli = sys.executable, [sys.executable, "-m", "satplanner"]
    package = importlib.util.find_spec("satplanner")
    assert package is not None and package.submodule_search_locations is not None
    cpu_of([py, "-m", "compileall", "-q", *package.submodule_search_locations])  # what pip install does
    figures: dict[str, object] = {"load_average": list(os.getloadavg()), "rounds": opts.rounds}
    figures["python_floor_s"] = median_cpu([py, "-c", "pass"], opts.rounds)
    figures["typer_rich_help_floor_s"] = median_cpu([py, "-c", "import typer, typer.rich_utils"], opts.rounds)
    figures["help_s"] = median_cpu([*cli, "--help"], opts.rounds)
    helps = {" ".join(c): median_cpu([*cli, *c, "--help"], opts.rounds) for c in COMMANDS}
    slowest = max(helps, key=lambda c: helps[c])
    figures["slowest_command_help"] = {"command": slowest, "s": helps[slowest]}
    with tempfile.TemporaryDirectory(prefix="satplanner-startup-") as tmp:
        data = Path(tmp) / "data"
        cpu_of([*cli, "dataset", "--out", str(data)])
        scen = next(line.split("\t") for line in (data / "hex-0-000.map.scen").read_text().splitlines()[1:])
        plan = [*cli, "plan", str(data / scen[1]), "--start", f"{scen[4]},{scen[5]}", "--goal", f"{scen[6]},{scen[7]}"]
        figures["plan_astar_39_s"] = median_cpu([*plan, "--planner", "astar"], opts.rounds)
        in_thread = [float(cpu_of([py, "-c", IN_THREAD, str(data)])[2]) for _ in range(opts.rounds)]
        figures["bench_in_thread_s"] = statistics.median(in_thread)
        for name, extra in (("workers1", ["--workers", "1"]), ("workers2", ["--workers", "2"]),
                            ("limit1", ["--workers", "1", "--limit", "1"])):  # fmt: skip
            runs = []
            for r in range(opts.rounds):
                db = Path(tmp) / f"{name}-{r}.sqlite"
                args = [*cli, "bench", "--scen", str(data), "--planner", "astar", "--db", str(db), "-q", "--json"]
                runs.append(cpu_of([*args, *extra])[:2])
            figures[f"bench_{name}"] = {
                "cpu_s": statistics.median(c for c, _ in runs),
                "wall_s": statistics.median(w for _, w in runs),
            }
    if opts.json:
        print(json.dumps(figures, indent=1))
        return
    w1, w2, fixed = figures["bench_workers1"], figures["bench_workers2"], figures["bench_limit1"]
    assert isinstance(w1, dict) and isinstance(w2, dict) and isinstance(fixed, dict)
    ref = figures["bench_in_thread_s"]
    assert isinstance(ref, float)
    print(f"load average {', '.join(f'{x:.2f}' for x in os.getloadavg())}; medians of {opts.rounds} runs, CPU s")
    print(f"python -c pass                       {figures['python_floor_s']:.3f}")
    print(f"import typer + its rich help         {figures['typer_rich_help_floor_s']:.3f}")
    print(f"satplanner --help                    {figures['help_s']:.3f}")
    print(f"slowest COMMAND --help ({slowest}){' ' * max(1, 14 - len(slowest))}{helps[slowest]:.3f}")
    print(f"plan --planner astar, 39x39 map      {figures['plan_astar_39_s']:.3f}")
    print(f"1,000 astar trials in one thread     {ref:.3f}")
    print(f"bench --planner astar --limit 1      {fixed['cpu_s']:.3f} (the command's fixed cost)")
    for name, w in (("--workers 1", w1), ("--workers 2", w2)):
        print(f"bench --planner astar {name}        {w['cpu_s']:.3f} ({w['cpu_s'] / ref:.2f}x in-thread), "
              f"wall {w['wall_s']:.3f}")  # fmt: skip


if __name__ == "__main__":
    main()
