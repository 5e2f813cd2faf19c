"""The LiDAR's compiled cast and belief update give what their numpy and plain-Python forms give."""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from satplanner.sim import sensors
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


@pytest.fixture
def compiled_calls(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """The names of the kernels the sensors ask to be compiled, recorded."""
    calls: list[str] = []

    def recording(fn: Callable[..., Any]) -> Callable[..., Any]:
        calls.append(fn.__name__)
        return compiled_kernel(fn)

    monkeypatch.setattr(sensors, "compiled_kernel", recording)
    return calls


def test_with_numba_loaded_a_scan_and_its_learning_run_compiled(compiled_calls: list[str]) -> None:
    import numba  # noqa: F401

    hexmap = HexMap(np.random.default_rng(7).random((12, 14)) < 0.3)
    BeliefMap(14, 12).update(Lidar(4).scan(hexmap, (6, 5)))
    assert compiled_calls == ["_cast_kernel", "_learn_kernel"]


def test_without_numba_a_scan_and_its_learning_run_in_numpy_and_agree(
    compiled_calls: list[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """A process without numba (a robot's server) senses with numpy and plain Python, never importing numba."""
    import numba  # noqa: F401

    rng = np.random.default_rng(8)
    hexmap, lidar = HexMap(rng.random((12, 14)) < 0.3), Lidar(4)
    origins = [(int(rng.integers(0, 14)), int(rng.integers(0, 12))) for _ in range(10)]
    compiled, compiled_belief = [lidar.cast(hexmap, o) for o in origins], BeliefMap(14, 12)
    learnt = [compiled_belief.update(lidar.scan(hexmap, o)) for o in origins]
    compiled_calls.clear()
    monkeypatch.delitem(sys.modules, "numba")
    plain, plain_belief = [lidar.cast(hexmap, o) for o in origins], BeliefMap(14, 12)
    assert [plain_belief.update(lidar.scan(hexmap, o)) for o in origins] == learnt
    assert compiled_calls == [] and "numba" not in sys.modules
    for a, b in zip(compiled, plain, strict=True):
        assert all(np.array_equal(x, y) and x.dtype == y.dtype for x, y in zip(a, b, strict=True))
    assert np.array_equal(plain_belief.state, compiled_belief.state)
