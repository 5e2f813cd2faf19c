"""The held-out maps unlike the generated ones: every kind, seeded, solvable pairs, never the benchmark's seed."""

from __future__ import annotations

from pathlib import Path

import pytest

from satplanner.world.graphsearch import bfs_distances
from satplanner.world.problemsets import STRUCTURED_SEED
from satplanner.world.scenario import load_trials
from satplanner.world.structured import KINDS, structured_problems, write_structured


def test_every_kind_has_maps_with_connected_pairs_at_their_optimal_length() -> None:
    problems = structured_problems(STRUCTURED_SEED, maps_per_kind=1, pairs=3)
    assert [name.split(f"-{STRUCTURED_SEED}-")[0] for name, _, _ in problems] == list(KINDS)
    for _, hexmap, pairs in problems:
        assert len(pairs) == 3
        for start, goal, n in pairs:
            assert not hexmap.blocked[start[1], start[0]] and not hexmap.blocked[goal[1], goal[0]]
            assert bfs_distances(hexmap, start)[goal[1], goal[0]] == n >= 8


def test_written_set_is_byte_identical_per_seed_and_loads(tmp_path: Path) -> None:
    a = write_structured(tmp_path / "a", STRUCTURED_SEED, maps_per_kind=1, pairs=2)
    b = write_structured(tmp_path / "b", STRUCTURED_SEED, maps_per_kind=1, pairs=2)
    assert [p.read_bytes() for p in a] == [p.read_bytes() for p in b]
    assert sum(len(load_trials(p)) for p in a) == 2 * len(KINDS)
    other = write_structured(tmp_path / "c", STRUCTURED_SEED + 1, maps_per_kind=1, pairs=2)
    assert [p.read_bytes() for p in other] != [p.read_bytes() for p in a]


def test_the_benchmark_seed_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="benchmark"):
        write_structured(tmp_path, 0)
