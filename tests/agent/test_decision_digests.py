"""No speed change may alter a decision unnoticed: SATPlanner's decisions on the default set and the hard maps, pinned.

Each digest is one SHA-256 over every trial's executed path (also on failure), its search space (the cells
shown to the reasoner, sorted) and its failure kind, trial by trial, in order. Two versions of the code make
identical decisions exactly when they give the same digests. A change that alters decisions on purpose updates
the pins here, in the same commit, with the reason.
"""

from __future__ import annotations

import hashlib
import json

import pytest

from pinned_problems import problems
from satplanner.planners.base import OnlinePlanner
from satplanner.planners.registry import make_planner

PINNED = {
    # spec, first N trials of the default dataset: (dataset digest, hard-maps digest)
    ("satplanner", 200): (
        "266c618b109ca7f2195920297bad0011e4e9c13f319420bc7c57625a7bdeaf30",
        "d481f943ada59c3569bfa94b29e2353af1550dcbc794e71f8a22d545901ac290",
    ),
    ("satplanner:reasoner=rule(lookahead=10,wall_cost=2,wall_reach=4)", 60): (
        "b58dd85713b5e246108117ecbf04602993feba2e2519b017dd2168bc48ba65ae",
        "8a94ff10af2e489e2760f77ca199ea93f9e8b44e2fed0a966adc6d3548327b6d",
    ),
    ("satplanner:reasoner=rule(unseen_cost=1.5,look_past_unseen=true)", 60): (
        "9e374091bb92a9df8b5c6f0aefee6107d2286a993479d5049cd6fa2f79528bab",
        "487ba80d95e1338037149c88e94467ca40ac075287fef6f9533320ccd48ce7c9",
    ),
}


def digests(spec: str, limit: int) -> tuple[str, str]:
    """The (dataset, hard maps) digests of ``spec``'s decisions (see the module docstring)."""
    planner = make_planner(spec)
    assert isinstance(planner, OnlinePlanner)
    parts = {"dataset": hashlib.sha256(), "hard": hashlib.sha256()}
    for trial_id, problem in problems(limit):
        result = planner.plan(problem)
        executed = result.details.get("executed_path") or [list(c) for c in result.path]
        record = {
            "success": result.success,
            "path": [[int(x), int(y)] for x, y in executed],
            "shown": [[int(x), int(y)] for x, y in result.explored],
            "failure": result.failure_kind.value if result.failure_kind is not None else None,
        }
        part = "hard" if trial_id.startswith("hard:") else "dataset"
        parts[part].update(json.dumps([trial_id, record], separators=(",", ":")).encode())
    planner.close()
    return parts["dataset"].hexdigest(), parts["hard"].hexdigest()


@pytest.mark.parametrize(("spec", "limit"), list(PINNED))
def test_decisions_are_the_pinned_ones(spec: str, limit: int) -> None:
    assert digests(spec, limit) == PINNED[spec, limit]
