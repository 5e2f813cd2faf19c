"""Success rate of an RL policy on held-out generated maps (seed disjoint from training and benchmark).

    python scripts/eval_rl.py                 # the shipped policy
    python scripts/eval_rl.py --policy /tmp/p.npz --maps 20

Held-out maps: generator seed ``problemsets.HELDOUT_SEED`` (2000); the policy was trained on seed
1000 (``TrainConfig.map_seed``) and the benchmark is seed 0.
"""

from __future__ import annotations

import argparse
import json

from satplanner.bench.evaluate import evaluate
from satplanner.planners import make_planner
from satplanner.planners.rl import load_policy
from satplanner.world.problemsets import HELDOUT_SEED, generated_trials


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policy", default="", help="policy .npz (default: the shipped one)")
    parser.add_argument("--maps", type=int, default=50)
    parser.add_argument("--pairs", type=int, default=10)
    parser.add_argument("--seed", type=int, default=HELDOUT_SEED)
    parser.add_argument("--patience", type=int, default=None, help="override the planner's stuck rule")
    parser.add_argument("--max-steps", type=int, default=None, help="override the planner's move budget")
    args = parser.parse_args()
    meta = load_policy(args.policy).meta
    if args.seed == meta["config"]["map_seed"]:
        raise SystemExit(f"seed {args.seed} is the policy's training seed: not held out")
    trials = generated_trials(args.seed, args.maps, args.pairs)
    limits = {k: v for k, v in (("patience", args.patience), ("max_steps", args.max_steps)) if v is not None}
    row, _ = evaluate(make_planner("rl", policy=args.policy, **limits), trials)
    d = row.to_dict()
    low, high = d["success_rate_ci95"]
    print(f"policy trained in {meta.get('train_seconds')} s on seed {meta['config']['map_seed']}")
    print(f"held-out seed {args.seed}: {len(trials)} trials")
    print(f"success rate {d['success_rate']:.3f} (95% CI {low:.3f}-{high:.3f})")
    print(f"path length {d['path_length']:.2f}  search space {d['search_space']:.1f}")
    print(f"mean wall time {d['wall_time_s'] * 1000:.1f} ms per trial")
    print(f"failures {json.dumps(d['failure_kinds'])}")


if __name__ == "__main__":
    main()
