"""The LiDAR's compiled cast and belief update give what their numpy and plain-Python forms give."""

from __future__ import annotations

import numpy as np

from satplanner.sim.sensors import BeliefMap, Lidar, _learn_kernel, scan_from_codes
from satplanner.world.graphsearch import compiled_kernel
from satplanner.world.hexmap import HexMap


def test_the_compiled_cast_equals_numpy_s_on_random_maps_and_off_map_origins() -> None:
    import numba  # noqa: F401  (the compiled path is taken when numba is loaded)

    rng = np.random.default_rng(5)
    for trial in range(20):
        hexmap = HexMap(rng.random((rng.integers(3, 30), rng.integers(3, 30))) < 0.3)
        lidar = Lidar(int(rng.integers(1, 8)))
        for _ in range(15):
            origin = (int(rng.integers(-2, hexmap.width + 2)), int(rng.integers(-2, hexmap.height + 2)))
            compiled, plain = lidar.cast(hexmap, origin), lidar.cast_numpy(hexmap, origin)
            for a, b in zip(compiled, plain, strict=True):
                assert np.array_equal(a, b), (trial, origin)


def test_the_compiled_belief_update_equals_the_plain_one() -> None:
    rng = np.random.default_rng(6)
    hexmap = HexMap(rng.random((20, 25)) < 0.3)
    lidar = Lidar(6)
    a, b = BeliefMap(25, 20), BeliefMap(25, 20)
    for _ in range(30):
        origin = (int(rng.integers(0, 25)), int(rng.integers(0, 20)))
        xs, ys, codes = lidar.cast_numpy(hexmap, origin)
        assert scan_from_codes(origin, xs, ys, codes) == lidar.scan(hexmap, origin)
        learnt = int(compiled_kernel(_learn_kernel)(a.state, xs, ys, codes))
        assert learnt == int(_learn_kernel(b.state, xs, ys, codes))
        assert np.array_equal(a.state, b.state)
