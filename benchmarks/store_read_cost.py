"""What checking each stored trial's checksum costs a read of the results database.

Stores ``--specs`` configurations x ``--trials`` trials (30-move paths, as the default dataset's
are) in a fresh database, then times reading every configuration's records (what ``satplanner
table`` does) with checksums, and from a copy without the column (read unverified, as a database
from before checksums is). Best of five reads each.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shutil
import sqlite3
import tempfile
import time
from pathlib import Path

from satplanner.bench.specs import PlannerSpec, SpecKey, resolve
from satplanner.bench.store import ResultsDB
from satplanner.bench.trial import TrialOutcome


def fill(path: Path, specs: int, trials: int) -> list[SpecKey]:
    """A database of ``specs`` A*-like configurations with ``trials`` successful trials each; their keys."""
    base = resolve(PlannerSpec("astar"))
    keys = [dataclasses.replace(base, config_hash=f"{i:016x}") for i in range(specs)]
    path_cells = [[i, i] for i in range(31)]
    with ResultsDB(path) as db:
        for key in keys:
            db.add(key, "d", [TrialOutcome(f"hex-{t // 10:03d}.map.scen#{t % 10}", True, 30, 300, 0.001,
                                           path=path_cells, details={"turns": 12}) for t in range(trials)])  # fmt: skip
    return keys


def best_read(path: Path, keys: list[SpecKey]) -> float:
    """Seconds for the fastest of five reads of every configuration's records (opening included)."""
    best = float("inf")
    for _ in range(5):
        start = time.perf_counter()
        with ResultsDB(path, create=False) as db:
            for key in keys:
                db.records(key, "d")
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--specs", type=int, default=11, help="configurations stored (default 11, a Table I)")
    parser.add_argument("--trials", type=int, default=1000, help="trials per configuration (default 1000)")
    args = parser.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="store-cost-"))
    try:
        checked = folder / "checked.sqlite"
        keys = fill(checked, args.specs, args.trials)
        unverified = folder / "unverified.sqlite"
        shutil.copy(checked, unverified)
        with sqlite3.connect(unverified) as conn:
            conn.execute("ALTER TABLE trials DROP COLUMN checksum")
        rows = args.specs * args.trials
        with_sums, without = best_read(checked, keys), best_read(unverified, keys)
        per_row = (with_sums - without) / rows * 1e6
        load = os.getloadavg()[0]
        print(f"{rows:,} stored trials read: {with_sums:.2f} s with checksums, {without:.2f} s unverified "
              f"({per_row:.0f} µs a row; load average {load:.1f})")  # fmt: skip
    finally:
        shutil.rmtree(folder)


if __name__ == "__main__":
    main()
