"""The problems whose decisions the digest tests pin: the default dataset's first trials and every hard map."""

from __future__ import annotations

from functools import cache

from satplanner.planners.base import Problem
from satplanner.world.dataset import ensure_default_dataset
from satplanner.world.hardmaps import HARD_MAPS
from satplanner.world.scenario import load_trials


@cache
def problems(limit: int) -> tuple[tuple[str, Problem], ...]:
    """The default dataset's first ``limit`` trials and every hand-made hard map (``hard:<name>``), by id."""
    trials = [t for scen in ensure_default_dataset() for t in load_trials(scen)][:limit]
    out = [(t.trial_id, Problem(t.hexmap, t.start, t.goal)) for t in trials]
    for name, build in HARD_MAPS.items():
        hard = build()
        out.append((f"hard:{name}", Problem(hard.hexmap, hard.start, hard.goal)))
    return tuple(out)
