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

from satplanner.learning.train import TrainConfig, train
from satplanner.spec import make_options, parse_assignments


def config_from_overrides(pairs: list[str]) -> TrainConfig:
    """TrainConfig defaults with ``key=value`` overrides (tuples such as net_arch as ``128-128``)."""
    config: TrainConfig = make_options(TrainConfig, parse_assignments(pairs, "TrainConfig override"), "TrainConfig")
    return config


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
