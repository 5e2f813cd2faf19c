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

from satplanner.bench.benchmark import Benchmark, RunReport, default_db, scenario_files
from satplanner.bench.specs import PlannerSpec

__all__ = ["Benchmark", "PlannerSpec", "RunReport", "default_db", "scenario_files"]
