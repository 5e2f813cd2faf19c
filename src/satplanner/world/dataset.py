"""The seeded evaluation dataset (paper, Section V-A): random hex maps with start–goal pairs.

Each map mixes the two kinds of obstacle the Adaptive Observation Window is about:

* **discrete** obstacles: single blocked cells scattered at random;
* **continuous** obstacles: straight walls, L shapes, U shapes (open to a random side)
  and compact clusters (filled hex discs with ragged edges).

Start–goal pairs are drawn uniformly from the map's largest free connected component,
at least ``min_distance`` moves apart, so every pair is free and connected; the optimal
length (BFS, in moves) is written to the ``.scen`` file. Everything is driven by
``numpy.random.default_rng((seed, map_index))``, so the same seed and arguments give
byte-identical files, and maps are independent of how many are generated.

The defaults were calibrated (``benchmarks/calibrate_dataset.py``) so the mean optimal
path length is close to the 25.97 moves of the paper's Table I (A*).
"""

from __future__ import annotations

import hashlib
import os
from collections import deque
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from satplanner.errors import InputError
from satplanner.spec import make_options, parse_assignments
from satplanner.world.graphsearch import bfs_distances
from satplanner.world.hexgrid import AXIAL_DIRECTIONS, Axial, Offset, axial_to_offset, iter_disc_axial, offset_to_axial
from satplanner.world.hexmap import HexMap
from satplanner.world.mapio import format_map, read_map
from satplanner.world.scenario import ScenarioEntry, format_scen


@dataclass(frozen=True)
class GeneratorConfig:
    """Parameters of the map generator (all documented in the README)."""

    width: int = 39
    height: int = 39
    scatter_density: float = 0.06
    """Fraction of cells blocked as single scattered obstacles."""
    walls: int = 6
    """Straight walls per map."""
    wall_length: tuple[int, int] = (6, 16)
    """Inclusive range of a wall's length in cells."""
    l_shapes: int = 3
    u_shapes: int = 2
    shape_arm: tuple[int, int] = (4, 10)
    """Inclusive range of the arm length of L and U shapes."""
    clusters: int = 4
    cluster_radius: tuple[int, int] = (1, 3)
    min_distance: int = 8
    """Minimum hex distance between a start and its goal."""


DEFAULT_CONFIG = GeneratorConfig()


def generator_config(pairs: list[str]) -> GeneratorConfig:
    """The default configuration with ``KEY=VALUE`` overrides (ranges as ``LOW-HIGH``, e.g. ``wall_length=4-9``)."""
    config: GeneratorConfig = make_options(GeneratorConfig, parse_assignments(pairs, "generator setting"), "generator")
    return config


def _segment(origin: Axial, direction: int, length: int) -> list[Axial]:
    dq, dr = AXIAL_DIRECTIONS[direction % 6]
    return [(origin[0] + dq * i, origin[1] + dr * i) for i in range(length)]


def _random_origin(rng: np.random.Generator, cfg: GeneratorConfig) -> Axial:
    return offset_to_axial((int(rng.integers(cfg.width)), int(rng.integers(cfg.height))))


def _continuous_obstacles(rng: np.random.Generator, cfg: GeneratorConfig) -> list[Axial]:
    """Axial cells of the walls, L and U shapes and clusters of one map."""
    cells: list[Axial] = []
    for _ in range(cfg.walls):
        cells += _segment(
            _random_origin(rng, cfg), int(rng.integers(6)), int(rng.integers(*cfg.wall_length, endpoint=True))
        )
    for _ in range(cfg.l_shapes):
        d, arm = int(rng.integers(6)), int(rng.integers(*cfg.shape_arm, endpoint=True))
        first = _segment(_random_origin(rng, cfg), d, arm)
        turn = d + (2 if rng.random() < 0.5 else -2)  # 120° corner: an L on a hex grid
        cells += first + _segment(first[-1], turn, int(rng.integers(*cfg.shape_arm, endpoint=True)))
    for _ in range(cfg.u_shapes):
        d, arm = int(rng.integers(6)), int(rng.integers(*cfg.shape_arm, endpoint=True))
        side = _segment(_random_origin(rng, cfg), d, arm)
        base = _segment(side[-1], d + 2, arm)
        cells += side + base + _segment(base[-1], d + 3, arm)
    for _ in range(cfg.clusters):
        cq, cr = _random_origin(rng, cfg)
        radius = int(rng.integers(*cfg.cluster_radius, endpoint=True))
        for dq, dr in iter_disc_axial(radius):
            ring = (abs(dq) + abs(dr) + abs(dq + dr)) // 2
            if ring < radius or rng.random() < 0.6:
                cells.append((cq + dq, cr + dr))
    return cells


def generate_map(rng: np.random.Generator, cfg: GeneratorConfig = DEFAULT_CONFIG, name: str = "") -> HexMap:
    """One random map with scattered and continuous obstacles."""
    grid = rng.random((cfg.height, cfg.width)) < cfg.scatter_density
    for a in _continuous_obstacles(rng, cfg):
        x, y = axial_to_offset(a)
        if 0 <= x < cfg.width and 0 <= y < cfg.height:
            grid[y, x] = True
    return HexMap(grid, name)


def largest_component(hexmap: HexMap) -> np.ndarray:
    """Flat indices of the largest free connected component (ties: lowest first index)."""
    nbrs = hexmap.neighbor_lists
    label = np.full(hexmap.width * hexmap.height, -1, dtype=np.int64)
    best: list[int] = []
    for s in np.flatnonzero(~hexmap.blocked.ravel()):
        if label[s] >= 0:
            continue
        comp, queue = [int(s)], deque([int(s)])
        label[s] = s
        while queue:
            for v in nbrs[queue.popleft()]:
                if label[v] < 0:
                    label[v] = s
                    comp.append(v)
                    queue.append(v)
        if len(comp) > len(best):
            best = comp
    return np.sort(np.array(best, dtype=np.int64))


def sample_pairs(
    rng: np.random.Generator, hexmap: HexMap, pairs: int, cfg: GeneratorConfig
) -> list[tuple[Offset, Offset, int]]:
    """``pairs`` (start, goal, optimal length) drawn from the largest component."""
    comp = largest_component(hexmap)
    out: list[tuple[Offset, Offset, int]] = []
    for _ in range(100 * pairs):
        if len(out) == pairs:
            break
        s, t = (hexmap.cell(int(i)) for i in rng.choice(comp, size=2, replace=False))
        sq, tq = offset_to_axial(s), offset_to_axial(t)
        dq, dr = sq[0] - tq[0], sq[1] - tq[1]
        if (abs(dq) + abs(dr) + abs(dq + dr)) // 2 < cfg.min_distance:
            continue
        out.append((s, t, int(bfs_distances(hexmap, s)[t[1], t[0]])))
    if len(out) < pairs:
        raise ValueError("map too small or too cluttered for the requested pairs")
    return out


MAP_ATTEMPTS = 20
"""Draws per map index before giving up when a map cannot hold the requested pairs."""


def generate_problems(
    rng: np.random.Generator, cfg: GeneratorConfig, pairs: int, name: str = ""
) -> tuple[HexMap, list[tuple[Offset, Offset, int]]]:
    """A random map and ``pairs`` (start, goal, optimal length) on it.

    A map too cluttered (or too small for ``min_distance``) to hold the pairs is redrawn from
    the same stream, so results stay deterministic; after :data:`MAP_ATTEMPTS` draws the
    settings are reported as impossible.
    """
    for _ in range(MAP_ATTEMPTS):
        hexmap = generate_map(rng, cfg, name)
        try:
            return hexmap, sample_pairs(rng, hexmap, pairs, cfg)
        except ValueError:
            continue
    raise InputError(
        f"{name or 'map'}: no map in {MAP_ATTEMPTS} draws holds {pairs} connected start-goal pairs at least "
        f"{cfg.min_distance} moves apart on {cfg.width}x{cfg.height}; lower the minimum distance or the obstacles"
    )


def write_dataset(
    out: str | Path, maps: int = 100, pairs: int = 10, seed: int = 0, cfg: GeneratorConfig = DEFAULT_CONFIG
) -> list[Path]:
    """Write ``maps`` ``.map`` files and one ``.scen`` per map into ``out``; returns the ``.scen`` paths."""
    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    scens = []
    for m in range(maps):
        rng = np.random.default_rng((seed, m))
        name = f"hex-{seed}-{m:03d}"
        hexmap, problems = generate_problems(rng, cfg, pairs, name + ".map")
        (root / f"{name}.map").write_text(format_map(hexmap), encoding="utf-8")
        entries = [ScenarioEntry(0, f"{name}.map", hexmap.width, hexmap.height, s, t, n) for s, t, n in problems]
        scen = root / f"{name}.map.scen"
        scen.write_text(format_scen(entries), encoding="utf-8")
        scens.append(scen)
    (root / "GENERATOR").write_text(describe(maps, pairs, seed, cfg), encoding="utf-8")
    return scens


def write_pairs_for_map(
    map_path: str | Path,
    out: str | Path,
    pairs: int = 10,
    seed: int = 0,
    cfg: GeneratorConfig = DEFAULT_CONFIG,
    force: bool = False,
) -> Path:
    """Seeded start–goal pairs on any ``.map``, drawn like the dataset's (:func:`sample_pairs`: largest free
    component, at least ``cfg.min_distance`` apart). Writes ``out/<map name>.scen`` (and a copy of the map into
    ``out`` when it lives elsewhere, so the scenario file finds it); returns the scenario file.

    An existing scenario file, or another map of the same name in ``out``, is an :class:`InputError` unless
    ``force``: a second draw with other arguments would otherwise replace trials that results may refer to."""
    source, root = Path(map_path), Path(out)
    hexmap = read_map(source)
    name = source.name
    scen, copy = root / f"{name}.scen", root / name
    if not force:
        if scen.exists():
            raise InputError("already exists; not overwritten (--force overwrites it)", scen)
        if copy.exists() and copy.resolve() != source.resolve() and copy.read_bytes() != format_map(hexmap).encode():
            raise InputError("another map of that name is already there; not overwritten (--force overwrites it)", copy)
    root.mkdir(parents=True, exist_ok=True)
    try:
        problems = sample_pairs(np.random.default_rng(seed), hexmap, pairs, cfg)
    except ValueError:
        raise InputError(
            f"cannot draw {pairs} pairs at least {cfg.min_distance} moves apart in the largest free component", source
        ) from None
    if copy.resolve() != source.resolve():
        copy.write_text(format_map(hexmap), encoding="utf-8")
    entries = [ScenarioEntry(0, name, hexmap.width, hexmap.height, s, t, n) for s, t, n in problems]
    scen.write_text(format_scen(entries), encoding="utf-8")
    return scen


def describe(maps: int, pairs: int, seed: int, cfg: GeneratorConfig) -> str:
    """The generator's arguments as text, stored beside the dataset."""
    items = {"maps": maps, "pairs": pairs, "seed": seed, **asdict(cfg)}
    return "".join(f"{k} = {v}\n" for k, v in items.items())


def dataset_hash(scen_files: list[Path]) -> str:
    """SHA-256 over the scenario files and the maps they name: identifies a dataset's content."""
    h = hashlib.sha256()
    for scen in sorted(scen_files, key=lambda p: p.name):
        h.update(scen.name.encode())
        h.update(scen.read_bytes())
    maps = sorted({line.split("\t")[1] for s in scen_files for line in s.read_text().splitlines()[1:] if line.strip()})
    for name in maps:
        for scen in scen_files:
            if (scen.parent / name).exists():
                h.update((scen.parent / name).read_bytes())
                break
    return h.hexdigest()


DATA_ENV = "SATPLANNER_DATA"
"""Environment variable naming the data folder (default dataset, results database)."""


def data_dir() -> Path:
    """``$SATPLANNER_DATA``, default ``./satplanner-data``: the default dataset and results database live here."""
    return Path(os.environ.get(DATA_ENV, "satplanner-data"))


def default_dataset_dir() -> Path:
    """Where the default dataset lives: ``$SATPLANNER_DATA/default`` (default ``./satplanner-data/default``)."""
    return data_dir() / "default"


def ensure_default_dataset() -> list[Path]:
    """The default 1,000-trial dataset's ``.scen`` files, generating them if absent or stale."""
    root = default_dataset_dir()
    stamp = root / "GENERATOR"
    expected = describe(100, 10, 0, DEFAULT_CONFIG)
    if stamp.exists() and stamp.read_text(encoding="utf-8") == expected:
        return sorted(root.glob("*.scen"))
    return write_dataset(root, 100, 10, 0, DEFAULT_CONFIG)
