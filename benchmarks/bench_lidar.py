"""Cost of one LiDAR scan (vectorised ray tables), per range, on the default dataset's maps.

Prints, for each range: disc cells, microseconds per ``Lidar.cast`` (the vectorised core)
and per ``Lidar.scan`` (cast plus conversion to absolute cells), and the one-off cost of
building the ray table.

    PYTHONPATH=src python benchmarks/bench_lidar.py
"""

from __future__ import annotations

import time

import numpy as np

from satplanner.sim.sensors import Lidar, ray_table
from satplanner.world.dataset import DEFAULT_CONFIG, generate_map


def main() -> None:
    maps = [generate_map(np.random.default_rng((0, m)), DEFAULT_CONFIG) for m in range(10)]
    rng = np.random.default_rng(1)
    origins = []
    for hexmap in maps:
        ys, xs = np.nonzero(~hexmap.blocked)
        pick = rng.choice(len(xs), size=200)
        origins += [(hexmap, (int(xs[i]), int(ys[i]))) for i in pick]
    print(f"{len(origins)} scans from free cells of 10 default maps ({maps[0].width}x{maps[0].height})")
    print(f"{'range':>5} {'cells':>6} {'table ms':>9} {'cast us':>8} {'scan us':>8}")
    for r in (1, 2, 3, 4, 6, 8, 12):
        ray_table.cache_clear()
        t0 = time.perf_counter()
        lidar = Lidar(r)
        table_ms = (time.perf_counter() - t0) * 1e3
        t0 = time.perf_counter()
        for hexmap, origin in origins:
            lidar.cast(hexmap, origin)
        cast_us = (time.perf_counter() - t0) / len(origins) * 1e6
        t0 = time.perf_counter()
        for hexmap, origin in origins:
            lidar.scan(hexmap, origin)
        scan_us = (time.perf_counter() - t0) / len(origins) * 1e6
        print(f"{r:>5} {len(lidar.table.deltas):>6} {table_ms:>9.1f} {cast_us:>8.1f} {scan_us:>8.1f}")


if __name__ == "__main__":
    main()
