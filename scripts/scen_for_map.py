"""Write a ``.scen`` of random start–goal pairs for any ``.map`` (e.g. a MovingAI game or city map).

Pairs are drawn like the dataset's (:func:`satplanner.world.dataset.sample_pairs`): from the
largest free component, at least ``min_distance`` apart, seeded. With ``--octile`` a
MovingAI ``type octile`` map is read as hex-odd-r and written beside it as a hex map, so
``scripts/eval_agent.py --scen`` and ``satplanner bench`` can load the pair.

    PYTHONPATH=src python scripts/scen_for_map.py MAP [--pairs 20] [--seed 0] [--octile]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from satplanner.world.dataset import DEFAULT_CONFIG, sample_pairs
from satplanner.world.mapio import read_map, write_map
from satplanner.world.scenario import ScenarioEntry, write_scen


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("map", type=Path)
    ap.add_argument("--pairs", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--octile", action="store_true", help="read a MovingAI 'type octile' map as hex-odd-r")
    args = ap.parse_args()
    hexmap = read_map(args.map, reinterpret_octile=args.octile)
    target = args.map.with_name(args.map.stem + "-hex.map") if args.octile else args.map
    if args.octile:
        write_map(hexmap, target)
    pairs = sample_pairs(np.random.default_rng(args.seed), hexmap, args.pairs, DEFAULT_CONFIG)
    entries = [ScenarioEntry(0, target.name, hexmap.width, hexmap.height, s, g, n) for s, g, n in pairs]
    scen = target.with_suffix(".map.scen")
    write_scen(entries, scen)
    print(f"wrote {scen} ({len(entries)} pairs on {target.name}, {hexmap.width}x{hexmap.height})")


if __name__ == "__main__":
    main()
