"""Measure how the MuJoCo robot's tips slip, and compare with the stored calibration.

    PYTHONPATH=src python benchmarks/robot_calibrate.py [--rolls 40 --seed 0]

Prints each kind of tip's mean centre displacement (along / out, strut lengths) and yaw
(degrees) in the hinge's frame, their spread, and the stored ``PHYSICS_SLIP``; the stored
values in ``satplanner/robot/calibration.py`` come from the defaults of this script.
"""

from __future__ import annotations

import argparse
import time

from satplanner.robot.calibration import PHYSICS_SLIP, gait_model, measure_slip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rolls", type=int, default=40)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    t = time.perf_counter()
    m = measure_slip(gait_model(rigid=True), rolls=args.rolls, seed=args.seed)
    print(f"{m.tips} tips, {m.landed} landed on the intended face, {time.perf_counter() - t:.1f} s wall")
    for kind, name in enumerate(("equilateral -> isosceles", "isosceles -> equilateral")):
        s, d, stored = m.slip[kind], m.spread[kind], PHYSICS_SLIP[kind]
        print(
            f"{name}: along {s.along:+.4f} (sd {d.along:.4f})  out {s.out:+.4f} (sd {d.out:.4f})  "
            f"yaw {s.yaw:+.4f} deg (sd {d.yaw:.4f});  stored {stored}"
        )
    print(f"roll length {gait_model().roll_length:.4f} L calibrated, {gait_model(rigid=True).roll_length:.4f} L rigid")


if __name__ == "__main__":
    main()
