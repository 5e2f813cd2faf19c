"""A digest of every decision SATPlanner makes on the default dataset and the hard maps.

Runs a ``satplanner`` spec (default: the ``rule`` reasoner) in-process on the default
1,000-trial dataset (``--limit N``: its first N trials) and on every hand-made hard map, and
prints one SHA-256 over each trial's executed path and search space (the cells shown to the
reasoner), cell by cell. Two versions of the code make identical decisions exactly when they
print the same digests, so a speed-up of the agent is checked by running this before and after:

    PYTHONPATH=src python scripts/decisions_digest.py
    PYTHONPATH=src python scripts/decisions_digest.py --spec satplanner:memory=false --limit 200

It also prints the CPU seconds and moves of the run, i.e. the agent's cost per move on the
default set (``--json`` writes the per-trial records for a diff).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import time
from typing import Any

from satplanner.planners.base import OnlinePlanner, Problem
from satplanner.planners.registry import make_planner
from satplanner.world.dataset import ensure_default_dataset
from satplanner.world.hardmaps import HARD_MAPS
from satplanner.world.scenario import load_trials


def _problems(limit: int) -> list[tuple[str, Problem]]:
    """The default dataset's first ``limit`` trials (0: all) and the hard maps, by id."""
    trials = [t for scen in ensure_default_dataset() for t in load_trials(scen)]
    if limit > 0:
        trials = trials[:limit]
    problems = [(t.trial_id, Problem(t.hexmap, t.start, t.goal)) for t in trials]
    for name, build in HARD_MAPS.items():
        hard = build()
        problems.append((f"hard:{name}", Problem(hard.hexmap, hard.start, hard.goal)))
    return problems


def _record(planner: OnlinePlanner, problem: Problem) -> dict[str, Any]:
    """One trial's decisions: the executed path (also on failure) and the sorted cells shown."""
    result = planner.plan(problem)
    executed = result.details.get("executed_path") or [list(c) for c in result.path]
    return {
        "success": result.success,
        "path": [[int(x), int(y)] for x, y in executed],
        "shown": [[int(x), int(y)] for x, y in result.explored],
        "failure": result.failure_kind.value if result.failure_kind is not None else None,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spec", default="satplanner", help="the satplanner spec (default: satplanner, rule)")
    parser.add_argument("--limit", type=int, default=0, help="only the dataset's first N trials (0: all 1,000)")
    parser.add_argument("--json", default=None, help="also write every trial's record to this file")
    args = parser.parse_args()
    planner = make_planner(args.spec)
    assert isinstance(planner, OnlinePlanner), f"{args.spec} is not an agent planner"
    problems = _problems(args.limit)
    records: dict[str, dict[str, Any]] = {}
    digests = {"dataset": hashlib.sha256(), "hard": hashlib.sha256()}
    moves = 0
    cpu0 = time.process_time()
    for trial_id, problem in problems:
        record = _record(planner, problem)
        records[trial_id] = record
        moves += len(record["path"]) - 1
        part = "hard" if trial_id.startswith("hard:") else "dataset"
        digests[part].update(json.dumps([trial_id, record], separators=(",", ":")).encode())
    cpu = time.process_time() - cpu0
    planner.close()
    solved = sum(r["success"] for r in records.values())
    print(f"spec {args.spec}: {len(problems)} trials ({len(problems) - len(HARD_MAPS)} dataset + hard maps)")
    print(f"solved {solved}, moves {moves}, CPU {cpu:.2f} s, {cpu / max(moves, 1) * 1e3:.4f} ms per move")
    for part, digest in digests.items():
        print(f"{part} digest {digest.hexdigest()}")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(records, f)


if __name__ == "__main__":
    main()
