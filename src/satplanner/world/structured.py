"""Maps unlike the generated ones: mazes, rooms, spirals, U-traps, combs of dead ends and city blocks.

The default dataset's generator scatters walls, L-shapes and blobs on an open 39 × 39 map. An
unknown-map agent tuned there can still fail on structure it never met: corridors that branch
(mazes), rooms joined by doors, a goal at the end of a winding corridor (spirals), cups open
toward the robot (U-traps), rows of dead ends (combs), street grids with closed streets (cities).
This module draws seeded random instances of each, with start–goal pairs drawn as the dataset
draws them (from the largest free component, seeded), as a held-out set: its seed
(:data:`satplanner.world.problemsets.STRUCTURED_SEED`) is not the benchmark's, and nothing is
tuned on it. MovingAI game and city maps read as hex (``--octile``) belong to the same family;
none is shipped here (no network), so these are generated.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

from satplanner.world.dataset import DEFAULT_CONFIG, sample_pairs
from satplanner.world.hardmaps import comb, maze, rooms, spiral
from satplanner.world.hexmap import HexMap
from satplanner.world.mapio import format_map
from satplanner.world.problemsets import BENCHMARK_SEED
from satplanner.world.scenario import ScenarioEntry, format_scen


def _maze(rng: np.random.Generator) -> np.ndarray:
    return maze(int(rng.integers(8, 14)), seed=int(rng.integers(1 << 31))).hexmap.blocked


def _rooms(rng: np.random.Generator) -> np.ndarray:
    return rooms(int(rng.integers(3, 6)), int(rng.integers(4, 8)), seed=int(rng.integers(1 << 31))).hexmap.blocked


def _spiral(rng: np.random.Generator) -> np.ndarray:
    grid = spiral(int(rng.choice([21, 25, 29, 33]))).hexmap.blocked
    return _flip(rng, grid)


def _comb(rng: np.random.Generator) -> np.ndarray:
    grid = comb(int(rng.integers(25, 36)), int(rng.integers(4, 9))).hexmap.blocked
    return _flip(rng, grid)


def _u_traps(rng: np.random.Generator, size: int = 39) -> np.ndarray:
    """Several U-shaped cups of random size and opening on an open map."""
    grid = np.zeros((size, size), dtype=bool)
    for _ in range(int(rng.integers(4, 8))):
        w, d = int(rng.integers(5, 12)), int(rng.integers(4, 10))
        x0, y0 = int(rng.integers(1, size - w - 1)), int(rng.integers(1, size - d - 1))
        cup = np.zeros((d, w), dtype=bool)
        cup[-1, :] = cup[:, 0] = cup[:, -1] = True  # opening up before the rotation
        cup = np.rot90(cup, int(rng.integers(4)))
        h2, w2 = cup.shape
        grid[y0 : y0 + h2, x0 : x0 + w2] |= cup[: size - y0, : size - x0]
    return grid


def _city(rng: np.random.Generator, size: int = 41) -> np.ndarray:
    """Blocks of buildings between streets 1–3 cells wide; some street crossings are closed."""
    grid = np.ones((size, size), dtype=bool)
    for axis in (0, 1):
        at = 0
        while at < size:
            width = int(rng.integers(1, 4))
            if axis == 0:
                grid[at : at + width, :] = False
            else:
                grid[:, at : at + width] = False
            at += width + int(rng.integers(3, 8))
    free = np.argwhere(~grid)
    for y, x in free[rng.random(len(free)) < 0.03]:  # road works: closed cells on the streets
        grid[y, x] = True
    return grid


def _flip(rng: np.random.Generator, grid: np.ndarray) -> np.ndarray:
    if rng.random() < 0.5:
        grid = grid[:, ::-1]
    if rng.random() < 0.5:
        grid = grid[::-1, :]
    return np.ascontiguousarray(grid)


KINDS: dict[str, Callable[[np.random.Generator], np.ndarray]] = {
    "maze": _maze,
    "rooms": _rooms,
    "spiral": _spiral,
    "u-traps": _u_traps,
    "comb": _comb,
    "city": _city,
}
"""Every kind of structured map, by name: ``rng -> obstacle grid`` (rows × columns, True = blocked)."""


def structured_problems(
    seed: int, maps_per_kind: int = 6, pairs: int = 5
) -> list[tuple[str, HexMap, list[tuple[tuple[int, int], tuple[int, int], int]]]]:
    """``maps_per_kind`` maps of every kind with ``pairs`` start–goal pairs each: ``(name, map, pairs)``.

    Map ``m`` of kind ``k`` is drawn from ``numpy.random.default_rng((seed, k, m))``; pairs are at least a
    quarter of the map's width apart (at least the dataset's minimum distance). The benchmark's seed is refused.
    """
    if seed == BENCHMARK_SEED:
        raise ValueError(f"seed {BENCHMARK_SEED} is the benchmark dataset's: a held-out set needs another seed")
    out = []
    for k, (kind, draw) in enumerate(KINDS.items()):
        for m in range(maps_per_kind):
            rng = np.random.default_rng((seed, k, m))
            name = f"{kind}-{seed}-{m:02d}.map"
            hexmap = HexMap(draw(rng), name)
            cfg = replace(DEFAULT_CONFIG, min_distance=max(DEFAULT_CONFIG.min_distance, hexmap.width // 4))
            out.append((name, hexmap, sample_pairs(rng, hexmap, pairs, cfg)))
    return out


def write_structured(out: str | Path, seed: int, maps_per_kind: int = 6, pairs: int = 5) -> list[Path]:
    """Write the structured set (one ``.map`` and one ``.scen`` per map) into ``out``; returns the ``.scen`` paths."""
    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    scens = []
    for name, hexmap, problems in structured_problems(seed, maps_per_kind, pairs):
        (root / name).write_text(format_map(hexmap), encoding="utf-8")
        entries = [ScenarioEntry(0, name, hexmap.width, hexmap.height, s, t, n) for s, t, n in problems]
        scen = root / f"{name}.scen"
        scen.write_text(format_scen(entries), encoding="utf-8")
        scens.append(scen)
    return scens
