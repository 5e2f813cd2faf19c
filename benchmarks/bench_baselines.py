"""Time the RRT*, BIT* and D* Lite baselines on the default 1,000-trial dataset (or a prefix of it).

    PYTHONPATH=src python benchmarks/bench_baselines.py [SPEC ...] [--trials N]

A SPEC is a registered planner name, optionally with options: ``rrtstar`` or
``rrtstar:iterations=500,first_solution=true``. Without SPECs the three baselines run with
their defaults. For each SPEC it prints success rate, mean path length and search space
over the successful trials (the paper's definitions, :mod:`satplanner.bench.metrics`), the
weighted search space, the mean wall time per trial and the failure reasons; every
returned path is checked with :func:`satplanner.world.pathcheck.path_problem`. Trial ``i`` of the
dataset is solved with ``Problem.seed = i``.

``--hard-maps`` runs the SPECs on :data:`satplanner.world.hardmaps.HARD_MAPS` instead and prints
each one's move count (or failure kind) beside the optimum. ``--check-bitstar`` also
counts, for BIT*, the vertices of OMPL's planner data (which leaks memory in OMPL, see
:mod:`satplanner.planners.bitstar`) beside the search space we report, and prints both means.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from typing import Any

from satplanner.bench.metrics import TrialRecord, summarize
from satplanner.failure import FailureKind
from satplanner.planners import Planner, Problem, make_planner
from satplanner.planners.bitstar import BITstar
from satplanner.planners.ompl_common import HexPlane, planner_data_vertices
from satplanner.world.dataset import ensure_default_dataset
from satplanner.world.graphsearch import best_first
from satplanner.world.hardmaps import HARD_MAPS
from satplanner.world.pathcheck import path_problem
from satplanner.world.scenario import load_trials

DEFAULT_SPECS = ("rrtstar", "bitstar", "dstar-lite")
PAPER = {"rrtstar": "100% / 36.52 / 142.42", "bitstar": "81.9% / 28.33 / 412.31", "dstar-lite": "not in the paper"}
"""Table I's success rate / path length / search space, where the paper has the planner."""


class _CheckedBITstar(BITstar):
    """BIT* that also records the vertex count of OMPL's planner data (leaks; measurement only)."""

    def __init__(self, **options: Any) -> None:
        super().__init__(**options)
        self.counts: list[tuple[int, int]] = []
        """Per trial: (OMPL planner-data vertices, the search space we report)."""

    def _search_space(self, ss: Any, si: Any, plane: HexPlane) -> tuple[int, list[tuple[int, int]]]:
        ours = super()._search_space(ss, si, plane)
        self.counts.append((planner_data_vertices(ss, si, plane)[0], ours[0]))
        return ours


DETAILS = {
    "ompl_cost": "continuous (OMPL) path length before conversion to moves",
    "observed_cells": "cells observed by the LiDAR",
    "repairs": "repairs (searches after new obstacles were seen)",
}
"""Planner-specific figures averaged over the successful trials, where a planner reports them."""


def run(planner: Planner, label: str, trials: list[Any]) -> tuple[list[TrialRecord], dict[str, list[float]]]:
    """Solve every trial, checking each returned path; invalid paths count as failures.

    Also returns the :data:`DETAILS` figures of the successful trials.
    """
    records: list[TrialRecord] = []
    details: dict[str, list[float]] = {key: [] for key in DETAILS}
    for i, t in enumerate(trials):
        result = planner.plan(Problem(t.hexmap, t.start, t.goal, seed=i))
        ok, kind = result.success, result.failure_kind
        if ok and path_problem(t.hexmap, result.path, t.start, t.goal):
            ok, kind = False, FailureKind.INVALID_PATH
        records.append(
            TrialRecord(
                label,
                t.trial_id,
                ok,
                result.path_length if ok else None,
                result.search_space,
                result.wall_time_s,
                kind,
            )
        )
        for key, values in details.items():
            if ok and result.details.get(key) is not None:
                values.append(result.details[key])
    return records, details


def hard_map_table(specs: list[str]) -> None:
    """Per hard map: the optimal move count and each SPEC's moves (or its failure kind), seed 1."""
    planners = [make_planner(spec) for spec in specs]
    print(f"{'hard map':14} {'optimal':>8} " + " ".join(f"{spec:>14}" for spec in specs))
    for name, make in HARD_MAPS.items():
        mp = make()
        best = best_first(mp.hexmap, mp.start, mp.goal, None).path
        cells = []
        for planner in planners:
            r = planner.plan(Problem(mp.hexmap, mp.start, mp.goal, seed=1))
            valid = r.success and path_problem(mp.hexmap, r.path, mp.start, mp.goal) is None
            kind = FailureKind.INVALID_PATH if r.success else (r.failure_kind or FailureKind.UNKNOWN)
            cells.append(str(r.path_length) if valid else kind.value)
        print(f"{name:14} {'-' if best is None else len(best) - 1:>8} " + " ".join(f"{c:>14}" for c in cells))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("specs", nargs="*", default=list(DEFAULT_SPECS), help="planner[:key=value,...]")
    ap.add_argument("--trials", type=int, default=1000, help="first N trials of the default dataset")
    ap.add_argument("--check-bitstar", action="store_true", help="also count BIT*'s OMPL planner-data vertices")
    ap.add_argument("--hard-maps", action="store_true", help="run the SPECs on the hand-made hard maps instead")
    args = ap.parse_args()
    if args.hard_maps:
        hard_map_table(args.specs)
        return
    trials = [t for scen in ensure_default_dataset() for t in load_trials(scen)][: args.trials]
    optimal = sum(t.optimal_length for t in trials) / len(trials)
    print(f"{len(trials)} trials of the default dataset, mean optimal length {optimal:.2f} moves")
    width = max(12, *(len(spec) for spec in args.specs))
    columns = f"{'success':>8} {'length':>7} {'search':>8} {'weighted':>9} {'s/trial':>8} {'total s':>8}"
    header = f"{'planner':{width}} {columns}"
    print(header + "   paper (success / length / search)   failures")
    grand = 0.0
    for spec in args.specs:
        planner = make_planner(spec)
        if args.check_bitstar and planner.name == "bitstar":
            planner = _CheckedBITstar(**dataclasses.asdict(planner.options))
        t0 = time.perf_counter()
        records, details = run(planner, spec, trials)
        row = summarize(records)[0]
        total = time.perf_counter() - t0
        grand += total
        length = f"{row.path_length.mean:7.2f}" if row.path_length else f"{'-':>7}"
        space = f"{row.search_space.mean:8.1f}" if row.search_space else f"{'-':>8}"
        weighted = f"{row.weighted_search_space:9.1f}" if row.weighted_search_space else f"{'-':>9}"
        wall = row.wall_time_s.mean if row.wall_time_s else 0.0
        print(
            f"{spec:{width}} {row.success_rate:8.1%} {length} {space} {weighted} {wall:8.4f} {total:8.1f}"
            f"   {PAPER.get(planner.name, '-'):34}  {row.failure_kinds or ''}"
        )
        for key, values in details.items():
            if values:
                print(f"    {DETAILS[key]}: {sum(values) / len(values):.2f}")
        if isinstance(planner, _CheckedBITstar):
            n = len(planner.counts)
            pd, ours = (sum(c[k] for c in planner.counts) / n for k in (0, 1))
            print(f"    BIT* over all {n} trials: OMPL planner-data vertices {pd:.1f}, reported (samples) {ours:.1f}")
    print(f"total wall time: {grand:.1f} s")


if __name__ == "__main__":
    main()
