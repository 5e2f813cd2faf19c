"""Table II's ablations of SATPlanner as planner specs: the full agent and one module switched off each.

The ablations are the SATPlanner planner's boolean options (``memory``, ``aow``,
``self_check``); a row's name is recovered from a spec's options, so
a Table II can be rebuilt from stored specs alone.
"""

from __future__ import annotations

from satplanner.bench.specs import PlannerSpec
from satplanner.spec import Spec

AGENT = "satplanner"
"""The registered name of the agent whose modules are ablated."""

ABLATIONS: dict[str, dict[str, bool]] = {
    "full": {},
    "no-memory": {"memory": False},
    "no-aow": {"aow": False},
    "no-self-check": {"self_check": False},
}
"""Row name (as in :data:`satplanner.bench.paper.TABLE_II`) -> the options that switch a module off."""


def ablation_specs(reasoner: str | Spec, agent: str = AGENT) -> list[PlannerSpec]:
    """The four Table II specs of ``agent`` with ``reasoner``, in the paper's row order.

    ``reasoner`` is a reasoner spec, with its options as in a planner spec: ``rule``, or
    ``llm(model=o1,llm_cache=o1.sqlite,fallback=none)``, or ``replay(llm_cache=o1.sqlite)``.
    """
    return [PlannerSpec.of(agent, reasoner=reasoner, **off) for off in ABLATIONS.values()]


def ablation_of(spec: PlannerSpec) -> str | None:
    """The ablation a spec is (ignoring its reasoner and other options), or None."""
    opts = dict(spec.options)
    switches = {k for off in ABLATIONS.values() for k in off}
    switched_off = {k for k in switches if opts.get(k) is False}
    for row, off in ABLATIONS.items():
        if switched_off == set(off):
            return row
    return None
