"""What the walls-continue prior costs: the tuned setting's CPU time per trial against the default's, two revisions.

The tuned setting is ``satplanner:reasoner=rule(lookahead=10,wall_cost=2,wall_reach=4)`` (the held-out maps'
setting: a priced plan and the prior's predicted walls every turn), the default ``satplanner``. Both run on the
same first ``--trials`` trials of the default dataset, in fresh processes, one per revision and round, the
revisions interleaved (``--previous`` first, then ``--rev``); each process loads the compiled code on a trial
first (not timed), then times each setting over the trials (``time.process_time``). Printed: per revision the
medians over ``--rounds`` rounds, in ms per trial, and the tuned ÷ default ratio; and whether both revisions made
the same decisions (a digest of every trial's executed path and shown cells, as in
``tests/agent/test_decision_digests.py``).

Usage: ``.venv/bin/python benchmarks/wall_prior_speed.py --previous REV [--rev REV] [--trials 200] [--rounds 3]
[--json]``. Each revision's ``src`` is taken from ``git archive`` (``--rev`` left out: the working tree's ``src``).
"""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import os
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT, TUNED = "satplanner", "satplanner:reasoner=rule(lookahead=10,wall_cost=2,wall_reach=4)"


def measure(trials: int) -> dict[str, dict[str, float | str]]:
    """In this process: each setting's CPU seconds per trial over the first ``trials`` default trials, and a
    digest of its decisions."""
    from satplanner.planners.base import Problem
    from satplanner.planners.registry import make_planner
    from satplanner.world.dataset import ensure_default_dataset
    from satplanner.world.scenario import load_trials

    chosen = [t for scen in ensure_default_dataset() for t in load_trials(scen)][:trials]
    problems = [(t.trial_id, Problem(t.hexmap, t.start, t.goal)) for t in chosen]
    out: dict[str, dict[str, float | str]] = {}
    for spec in (DEFAULT, TUNED):
        planner = make_planner(spec)
        planner.plan(problems[0][1])  # the compiled code loaded (or compiled into this tree's cache)
        digest = hashlib.sha256()
        t0 = time.process_time()
        results = [(trial_id, planner.plan(problem)) for trial_id, problem in problems]
        seconds = time.process_time() - t0
        for trial_id, r in results:
            executed = r.details.get("executed_path") or [list(c) for c in r.path]
            record = [trial_id, [[int(x), int(y)] for x, y in executed], [[int(x), int(y)] for x, y in r.explored]]
            digest.update(json.dumps(record, separators=(",", ":")).encode())
        out[spec] = {"s_per_trial": seconds / len(problems), "digest": digest.hexdigest()}
    return out


def export(rev: str | None, dest: Path) -> Path:
    """The ``src`` folder of ``rev`` (or of the working tree) under ``dest``."""
    if rev is None:
        return ROOT / "src"
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", rev, "src"], capture_output=True,
                             check=True).stdout  # fmt: skip
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(dest, filter="data")
    return dest / "src"


def run_worker(src: Path, trials: int) -> dict[str, dict[str, float | str]]:
    """:func:`measure` in a fresh interpreter importing the package from ``src``."""
    env = {**os.environ, "PYTHONPATH": str(src)}
    done = subprocess.run([sys.executable, __file__, "--worker", "--trials", str(trials)], env=env,
                          capture_output=True, text=True, check=True)  # fmt: skip
    return json.loads(done.stdout.splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--previous", required="--worker" not in sys.argv, help="the revision to compare with")
    ap.add_argument("--rev", help="the revision measured (default: the working tree)")
    ap.add_argument("--trials", type=int, default=200, help="first default trials (default 200)")
    ap.add_argument("--rounds", type=int, default=3, help="interleaved rounds (medians reported; default 3)")
    ap.add_argument("--json", action="store_true", help="print the figures as JSON")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        print(json.dumps(measure(args.trials)))
        return
    tmp = Path(tempfile.mkdtemp(prefix="wall-prior-speed-"))
    try:
        revisions = {"previous": args.previous, "now": args.rev or "working tree"}
        sources = {"previous": export(args.previous, tmp / "previous"), "now": export(args.rev, tmp / "now")}
        runs: dict[str, list[dict[str, dict[str, float | str]]]] = {name: [] for name in sources}
        for round_ in range(args.rounds):
            for name, src in sources.items():
                print(f"round {round_ + 1}/{args.rounds}: {name} ({revisions[name]})", file=sys.stderr, flush=True)
                runs[name].append(run_worker(src, args.trials))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    figures = {name: summary(revisions[name], rounds) for name, rounds in runs.items()}
    same = figures["previous"].digests == figures["now"].digests
    if args.json:
        rows = {name: asdict(f) for name, f in figures.items()}
        print(json.dumps({"trials": args.trials, "rounds": args.rounds, "same_decisions": same, **rows}, indent=1))
        return
    print(f"first {args.trials} default trials, CPU ms per trial, medians of {args.rounds} interleaved rounds")
    print(f"{'code':<28} {'default':>9} {'tuned':>9} {'tuned / default':>16}")
    for name, f in figures.items():
        label = f"{name} ({f.revision})"
        print(f"{label:<28} {f.default_ms:>9.2f} {f.tuned_ms:>9.2f} {f.tuned_ms / f.default_ms:>15.2f}x")
    print(f"tuned, previous / now: {figures['previous'].tuned_ms / figures['now'].tuned_ms:.2f}x; "
          f"same decisions: {'yes' if same else 'NO'}")  # fmt: skip


@dataclass(frozen=True)
class Summary:
    """One revision's medians (ms per trial) and its decisions' digests (the first round's)."""

    revision: str
    default_ms: float
    tuned_ms: float
    digests: dict[str, str]


def summary(revision: str, rounds: list[dict[str, dict[str, float | str]]]) -> Summary:
    ms = {s: 1000 * statistics.median(float(r[s]["s_per_trial"]) for r in rounds) for s in (DEFAULT, TUNED)}
    return Summary(revision, ms[DEFAULT], ms[TUNED], {s: str(rounds[0][s]["digest"]) for s in ms})


if __name__ == "__main__":
    main()
