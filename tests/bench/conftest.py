"""Shared fixtures of the benchmark tests: a small generated dataset."""

from __future__ import annotations

from pathlib import Path

import pytest

from satplanner.world.dataset import write_dataset


@pytest.fixture(scope="session")
def small_dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 4-map, 20-trial dataset (seed 1, disjoint from the benchmark's seed 0)."""
    root = tmp_path_factory.mktemp("dataset")
    write_dataset(root, maps=4, pairs=5, seed=1)
    return root
