"""Write the held-out set of maps unlike the generated ones (mazes, rooms, spirals, U-traps, combs, city blocks).

Seeded (default :data:`satplanner.world.problemsets.STRUCTURED_SEED`, not the benchmark's seed 0): the
same arguments write byte-identical files. Evaluate it like any scenario folder, e.g.

    PYTHONPATH=src python scripts/structured_maps.py --out structured
    satplanner experiment tradeoff --scen structured --out structured-figures \\
        --planner satplanner --planner 'satplanner:reasoner=rule(lookahead=4)' --planner dstar-lite
"""

from __future__ import annotations

import argparse
from pathlib import Path

from satplanner.world.problemsets import STRUCTURED_SEED
from satplanner.world.structured import KINDS, write_structured


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="folder for the .map and .scen files")
    ap.add_argument("--seed", type=int, default=STRUCTURED_SEED)
    ap.add_argument("--maps", type=int, default=6, help="maps of every kind")
    ap.add_argument("--pairs", type=int, default=5, help="start-goal pairs per map")
    args = ap.parse_args()
    try:
        scens = write_structured(args.out, args.seed, args.maps, args.pairs)
    except ValueError as exc:
        raise SystemExit(f"error: {exc}") from None
    print(f"wrote {len(scens)} maps ({', '.join(KINDS)}) and {len(scens) * args.pairs} trials to {args.out}")


if __name__ == "__main__":
    main()
