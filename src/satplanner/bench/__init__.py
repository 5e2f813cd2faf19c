"""The benchmark: Table I and II over stored, resumable results, the complexity experiment and figures.

Modules: :mod:`~satplanner.bench.specs` (planner specs and keys), :mod:`~satplanner.bench.trial`
(one checked trial), :mod:`~satplanner.bench.store` (the SQLite results database),
:mod:`~satplanner.bench.runner` (process pool, Dask, LLM threads), :mod:`~satplanner.bench.run`
(resume and storing), :mod:`~satplanner.bench.display`, :mod:`~satplanner.bench.tables`,
:mod:`~satplanner.bench.paper` (the paper's published numbers) and :mod:`~satplanner.bench.ablation`.
"""
