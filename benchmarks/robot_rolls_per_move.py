"""Rolls per hex move and deviation from the path, for several hex-cell ↔ ground mappings.

    PYTHONPATH=src python benchmarks/robot_rolls_per_move.py [--paths 5 --moves 20 --out docs/img/robot-rolls.png]

The Controller rolls seeded random 20-move paths on the kinematic robot (calibrated gait) with
the fitted mapping (cells one two-roll lattice step apart), a coarser one (two steps), and the
fitted mapping turned by 0-30°. Prints rolls per move, the mean / maximum deviation of the
predicted centre track from the hex path and the largest arrival error, in strut lengths.
"""

from __future__ import annotations

import argparse
import math
import random

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from satplanner.robot.actuators import KinematicActuators
from satplanner.robot.calibration import gait_model
from satplanner.robot.controller import Controller, ControllerOptions, roll_path
from satplanner.robot.groundmap import HexGroundMap, MappingSpec
from satplanner.world.hexgrid import neighbor


def random_path(moves: int, rng: random.Random) -> list[tuple[int, int]]:
    path = [(0, 0)]
    for _ in range(moves):
        path.append(neighbor(path[-1], rng.randrange(6)))
    return path


def run(model, spec: MappingSpec, paths: list[list[tuple[int, int]]]) -> dict[str, float]:
    rolls, mean_dev, max_dev, arrival = [], [], [], []
    for path in paths:
        c = Controller(KinematicActuators(model, model.rest(model.robot.equilateral_faces[0])), model, spec,
                       ControllerOptions(depth=6))  # fmt: skip
        roll_path(c, path)
        m = c.finish()
        assert m["moves_done"] == len(path) - 1, m["stopped"]
        rolls.append(m["rolls_per_move"])
        mean_dev.append(m["mean_deviation"])
        max_dev.append(m["max_deviation"])
        arrival.append(m["max_arrival_error"])
    return {"rolls": float(np.mean(rolls)), "mean_dev": float(np.mean(mean_dev)), "max_dev": float(np.max(max_dev)),
            "arrival": float(np.max(arrival))}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--paths", type=int, default=5)
    ap.add_argument("--moves", type=int, default=20)
    ap.add_argument("--out", default="docs/img/robot-rolls.png")
    args = ap.parse_args()
    rng = random.Random(0)
    paths = [random_path(args.moves, rng) for _ in range(args.paths)]
    model = gait_model()
    fitted = HexGroundMap.aligned(model, model.rest(model.robot.equilateral_faces[0]), (0, 0))
    offsets = [0, 5, 10, 15, 20, 25, 30]
    results: dict[int, list[dict[str, float]]] = {}
    for steps in (1, 2):
        results[steps] = []
        for off in offsets:
            r = run(model, MappingSpec(steps=steps, heading=fitted.heading + math.radians(off)), paths)
            results[steps].append(r)
            print(f"steps {steps}, heading +{off:2d} deg: {r['rolls']:.2f} rolls/move, deviation mean "
                  f"{r['mean_dev']:.3f} max {r['max_dev']:.3f} L, max arrival error {r['arrival']:.3f} L")  # fmt: skip
    rigid = gait_model(rigid=True)
    r = run(rigid, MappingSpec(), paths)
    print(f"rigid no-slip gait, fitted mapping: {r['rolls']:.2f} rolls/move, deviation mean {r['mean_dev']:.3f} "
          f"max {r['max_dev']:.3f} L, max arrival error {r['arrival']:.3f} L")  # fmt: skip

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4))
    for steps, style in ((1, "o-"), (2, "s--")):
        ax.plot(offsets, [r["rolls"] for r in results[steps]], style, label=f"cells {steps} lattice step(s) apart")
        bx.plot(offsets, [r["mean_dev"] for r in results[steps]], style, label=f"mean, {steps} step(s)")
        bx.plot(offsets, [r["max_dev"] for r in results[steps]], style, alpha=0.5, label=f"max, {steps} step(s)")
    ax.set_xlabel("mapping heading off the fitted lattice (deg)")
    ax.set_ylabel("two-step rolls per hex move")
    ax.legend(fontsize=8)
    bx.set_xlabel("mapping heading off the fitted lattice (deg)")
    bx.set_ylabel("deviation from the hex path (strut lengths)")
    bx.legend(fontsize=8)
    fig.suptitle(f"{args.paths} random {args.moves}-move paths, calibrated gait", fontsize=10)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
