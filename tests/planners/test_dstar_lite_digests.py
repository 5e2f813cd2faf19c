"""D* Lite's decisions on the default set and the hard maps, pinned: a speed change may not alter one unnoticed.

Each digest is one SHA-256 over every trial's outcome, path, search space and generated count, expanded cells in
order, failure kind, repairs, moves and observed cells, trial by trial. The pins were computed with the
pure-Python D* Lite before it was compiled; the compiled search must reproduce them bit for bit.
"""

from __future__ import annotations

import hashlib
import json

import pytest

from pinned_problems import problems
from satplanner.planners.registry import make_planner

PINNED = {
    # spec, first N trials of the default dataset: (dataset digest, hard-maps digest)
    ("dstar-lite", 200): (
        "4cf2b17eac6d89197799072a5162344eb978796ccf6605a8fb5b7352e5e86279",
        "919a6d550c5161c55d7ea751ea2a617c60c095c1f0cccd1050b5d6f3b1854224",
    ),
    ("dstar-lite:first_direction=2", 200): (
        "d67bec322fbda20136509d6f2399a06f323b66d8e98c7ea19772ba37d5708de4",
        "10772e24141a0912e648d75b9c8df702474270501bfa8724583b4755413ffce3",
    ),
}


def digests(spec: str, limit: int) -> tuple[str, str]:
    """The (dataset, hard maps) digests of ``spec``'s runs (see the module docstring)."""
    planner = make_planner(spec)
    parts = {"dataset": hashlib.sha256(), "hard": hashlib.sha256()}
    for trial_id, problem in problems(limit):
        r = planner.plan(problem)
        record = [
            trial_id, r.success, [[int(x), int(y)] for x, y in r.path], r.search_space, r.nodes_generated,
            [[int(x), int(y)] for x, y in r.explored], r.failure_kind.value if r.failure_kind else None,
            r.details["repairs"], r.details["moves"], r.details["observed_cells"],
        ]  # fmt: skip
        parts["hard" if trial_id.startswith("hard:") else "dataset"].update(
            json.dumps(record, separators=(",", ":")).encode()
        )
    return parts["dataset"].hexdigest(), parts["hard"].hexdigest()


@pytest.mark.parametrize(("spec", "limit"), list(PINNED))
def test_decisions_are_the_pinned_ones(spec: str, limit: int) -> None:
    assert digests(spec, limit) == PINNED[spec, limit]
