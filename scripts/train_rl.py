"""Train the ``rl`` planner's policy with PPO and write it as a numpy ``.npz`` file.

Reproduces the shipped policy (``src/satplanner/learning/data/rl_policy.npz``) with the defaults of
:class:`satplanner.learning.train.TrainConfig`:

    PYTHONPATH=src python scripts/train_rl.py --out src/satplanner/learning/data/rl_policy.npz

Training maps: generator seed 1000 (the benchmark is seed 0; held-out evaluation uses seed 2000).
Any ``TrainConfig`` field can be overridden, e.g. ``--set total_timesteps=20000``.
"""

from __future__ import annotations

import argparse
import dataclasses
from typing import get_type_hints

from satplanner.learning.train import TrainConfig, train


def config_from_overrides(pairs: list[str]) -> TrainConfig:
    """TrainConfig defaults with ``key=value`` overrides (net_arch as ``128,128``)."""
    hints = get_type_hints(TrainConfig)
    values = {}
    for pair in pairs:
        key, _, raw = pair.partition("=")
        if key not in hints:
            raise SystemExit(f"unknown TrainConfig field {key!r}; known: {sorted(hints)}")
        if key == "net_arch":
            values[key] = tuple(int(v) for v in raw.split(","))
        else:
            values[key] = hints[key](raw)
    return dataclasses.replace(TrainConfig(), **values)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="src/satplanner/learning/data/rl_policy.npz", help="policy file to write")
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="TrainConfig overrides")
    args = parser.parse_args()
    cfg = config_from_overrides(args.set)
    print(f"config: {dataclasses.asdict(cfg)}", flush=True)
    train(cfg, args.out, log=lambda line: print(line, flush=True))


if __name__ == "__main__":
    main()
