"""The seeded dataset: determinism, both obstacle kinds, connected pairs, calibrated length."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from satplanner.errors import InputError
from satplanner.world.dataset import dataset_hash, generator_config, write_dataset, write_pairs_for_map
from satplanner.world.graphsearch import bfs_distances
from satplanner.world.hexgrid import neighbors
from satplanner.world.scenario import load_trials


def _bytes(root: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(root.iterdir())}


def test_same_seed_same_bytes_different_seed_different_maps(tmp_path: Path) -> None:
    a, b, c = (write_dataset(tmp_path / n, maps=5, pairs=4, seed=s) for n, s in (("a", 3), ("b", 3), ("c", 4)))
    assert _bytes(tmp_path / "a") == _bytes(tmp_path / "b")
    assert dataset_hash(a) == dataset_hash(b) != dataset_hash(c)
    maps_a = [p.read_bytes() for p in sorted((tmp_path / "a").glob("*.map"))]
    maps_c = [p.read_bytes() for p in sorted((tmp_path / "c").glob("*.map"))]
    assert all(x != y for x, y in zip(maps_a, maps_c, strict=True))


def test_pairs_are_free_connected_and_lengths_are_optimal(tmp_path: Path) -> None:
    trials = [t for s in write_dataset(tmp_path, maps=10, pairs=10, seed=0) for t in load_trials(s)]
    assert len(trials) == 100
    for t in trials:
        d = bfs_distances(t.hexmap, t.start)
        assert d[t.goal[1], t.goal[0]] == t.optimal_length > 0


def test_maps_mix_discrete_and_continuous_obstacles(tmp_path: Path) -> None:
    trials = load_trials(write_dataset(tmp_path, maps=1, pairs=1, seed=0)[0])
    m = trials[0].hexmap
    isolated = continuous = 0
    for y, x in np.argwhere(m.blocked):
        on_map = [n for n in neighbors((int(x), int(y))) if m.in_bounds(n)]
        blocked_nbrs = sum(not m.is_free(n) for n in on_map)
        isolated += blocked_nbrs == 0
        continuous += blocked_nbrs >= 2
    assert isolated >= 20 and continuous >= 40


def test_default_calibration_is_close_to_the_paper(tmp_path: Path) -> None:
    # The full default set's mean is 26.13 (benchmarks/calibrate_dataset.py); a 30-map sample stays near it.
    lengths = [t.optimal_length for s in write_dataset(tmp_path, maps=30, pairs=10, seed=0) for t in load_trials(s)]
    assert 23.0 < float(np.mean(lengths)) < 29.0


def test_generator_settings_override_the_defaults() -> None:
    from satplanner.world.dataset import DEFAULT_CONFIG, generator_config

    cfg = generator_config(["width=22", "wall_length=4-9", "scatter-density=0.2"])
    assert (cfg.width, cfg.wall_length, cfg.scatter_density) == (22, (4, 9), 0.2)
    assert cfg.height == DEFAULT_CONFIG.height


def test_impossible_settings_are_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no map in 20 draws holds 10 connected start-goal pairs at least 30 moves"):
        write_dataset(tmp_path, maps=1, cfg=generator_config(["width=5", "min_distance=30"]))
    with pytest.raises(InputError, match="expects int"):
        generator_config(["walls=many"])


def test_pairs_for_any_map_are_seeded_and_far_enough_apart(tmp_path: Path) -> None:
    write_dataset(tmp_path / "src", maps=1, pairs=1, seed=4)
    source = tmp_path / "src" / "hex-4-000.map"
    cfg = generator_config(["min_distance=12"])
    a = write_pairs_for_map(source, tmp_path / "a", pairs=7, seed=2, cfg=cfg)
    b = write_pairs_for_map(source, tmp_path / "b", pairs=7, seed=2, cfg=cfg)
    assert a.read_text() == b.read_text()  # seeded: byte-identical
    trials = load_trials(a)
    assert len(trials) == 7 and all(t.optimal_length >= 12 for t in trials)
    assert (tmp_path / "a" / "hex-4-000.map").read_text() == source.read_text()
    (tmp_path / "lone").mkdir()
    lone = tmp_path / "lone" / "hex-4-000.map"
    lone.write_text(source.read_text())
    in_place = write_pairs_for_map(lone, tmp_path / "lone", pairs=3, seed=2)  # beside the map: the map is kept
    assert in_place == tmp_path / "lone" / "hex-4-000.map.scen" and len(load_trials(in_place)) == 3
    assert lone.read_text() == source.read_text()


def test_pairs_for_a_map_never_replace_a_scenario_or_another_map_unless_forced(tmp_path: Path) -> None:
    write_dataset(tmp_path / "src", maps=1, pairs=2, seed=4)
    source = tmp_path / "src" / "hex-4-000.map"
    scen = tmp_path / "src" / "hex-4-000.map.scen"
    dataset_scen = scen.read_text()
    with pytest.raises(InputError, match="already exists; not overwritten"):
        write_pairs_for_map(source, tmp_path / "src", pairs=3, seed=2)  # the dataset's own scenario file
    assert scen.read_text() == dataset_scen
    assert len(load_trials(write_pairs_for_map(source, tmp_path / "src", pairs=3, seed=2, force=True))) == 3
    other = tmp_path / "other"
    other.mkdir()
    (other / "hex-4-000.map").write_text("type hex-odd-r\nheight 2\nwidth 2\nmap\n..\n..\n")
    with pytest.raises(InputError, match="another map of that name"):
        write_pairs_for_map(source, other, pairs=3, seed=2)
    assert not (other / "hex-4-000.map.scen").exists()
    write_pairs_for_map(source, other, pairs=3, seed=2, force=True)
    assert (other / "hex-4-000.map").read_text() == source.read_text()
