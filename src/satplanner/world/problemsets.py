"""Generated problem sets for training, tuning and held-out evaluation, disjoint from the benchmark.

The benchmark dataset is generator seed 0 (:func:`satplanner.world.dataset.ensure_default_dataset`).
Anything fitted to data — the RL policy, the DWA/APF parameters — must be fitted on other seeds,
and the learnt policy evaluated on yet another. The seeds in use:

* :data:`TRAIN_SEED` (1000) — RL training maps;
* :data:`HELDOUT_SEED` (2000) — held-out evaluation of the RL policy;
* :data:`TUNE_SEED` (3000) — the DWA/APF parameter sweep;
* :data:`STRUCTURED_SEED` (4000) — the held-out maps unlike the generator's (:mod:`satplanner.world.structured`).

Problems are drawn exactly as the dataset draws them (same generator, same start–goal sampling,
``numpy.random.default_rng((seed, map_index))``), only from a different seed.
"""

from __future__ import annotations

import numpy as np

from satplanner.world.dataset import DEFAULT_CONFIG, GeneratorConfig, generate_problems
from satplanner.world.scenario import Trial

BENCHMARK_SEED = 0
TRAIN_SEED = 1000
HELDOUT_SEED = 2000
TUNE_SEED = 3000
STRUCTURED_SEED = 4000


def generated_trials(seed: int, maps: int, pairs: int, cfg: GeneratorConfig = DEFAULT_CONFIG) -> list[Trial]:
    """``maps`` x ``pairs`` trials from generator ``seed``; refuses the benchmark's seed."""
    if seed == BENCHMARK_SEED:
        raise ValueError(f"seed {BENCHMARK_SEED} is the benchmark dataset's: use a disjoint seed (e.g. >= 1000)")
    out = []
    for m in range(maps):
        rng = np.random.default_rng((seed, m))
        name = f"hex-{seed}-{m:03d}.map"
        hexmap, problems = generate_problems(rng, cfg, pairs, name)
        for k, (s, t, n) in enumerate(problems):
            out.append(Trial(hexmap, s, t, n, name + ".scen", k))
    return out
