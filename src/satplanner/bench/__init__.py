"""The benchmark: Table I and II over stored, resumable results, the experiments and figures.

:class:`Benchmark` (after OMPL's ``Benchmark``) is the entry point for Python and the CLI alike:
planner specs on a set of trials, a results database, ``run()``, ``table()`` and ``rows()``.
Modules: :mod:`~satplanner.bench.benchmark` (the object, resume, the run log),
:mod:`~satplanner.bench.specs` (planner specs and keys), :mod:`~satplanner.bench.trial` (one
checked trial), :mod:`~satplanner.bench.store` (the SQLite results database),
:mod:`~satplanner.bench.runner` (process pool, Dask, LLM threads), :mod:`~satplanner.bench.display`,
:mod:`~satplanner.bench.tables`, :mod:`~satplanner.bench.paper` (the paper's published numbers)
and :mod:`~satplanner.bench.ablation`.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from satplanner.bench.benchmark import Benchmark, RunReport, scenario_files
    from satplanner.bench.specs import PlannerSpec
    from satplanner.bench.store import default_db

_EXPORTS = {
    "Benchmark": "satplanner.bench.benchmark",
    "RunReport": "satplanner.bench.benchmark",
    "default_db": "satplanner.bench.store",
    "scenario_files": "satplanner.bench.benchmark",
    "PlannerSpec": "satplanner.bench.specs",
}
__all__ = ["Benchmark", "PlannerSpec", "RunReport", "default_db", "scenario_files"]


def __getattr__(name: str) -> Any:
    """The exports, imported on first use (PEP 562): importing one light submodule, such as the specs the
    command line's help needs, does not import the benchmark machinery with it."""
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(_EXPORTS[name]), name)
