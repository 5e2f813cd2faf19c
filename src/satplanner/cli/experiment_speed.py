"""``satplanner experiment overhead`` and ``experiment scaleout``: what surrounds the compiled cores, and what
workers would pay (:mod:`satplanner.bench.overhead`, :mod:`satplanner.bench.scaleout`)."""

from __future__ import annotations

import json
from typing import Annotated, Any

import typer


def overhead(
    rounds: Annotated[int, typer.Option(min=1, help="Interleaved rounds per query (the median is reported).")] = 7,
    physics: Annotated[bool, typer.Option(help="Also the MuJoCo executor's step (needs satplanner[physics]).")] = True,
    as_json: Annotated[bool, typer.Option("--json", help="Print the figures as JSON.")] = False,
) -> None:
    """A fresh process's first plan (search against one-off load), astar-hex plan() against its bare kernel, and
    the MuJoCo executor's step against mj_step, in CPU time."""
    from satplanner.bench import overhead as oh

    figures: dict[str, Any] = {
        "first_plan": [oh.first_plan(p) for p in ("astar-hex", "satplanner")],
        "search": oh.search_wrapper(rounds),
        "floor": oh.call_floor(rounds),
        "mujoco": oh.mujoco_step() if physics else None,
    }
    if as_json:
        typer.echo(json.dumps(figures, indent=1))
        return
    for r in figures["first_plan"]:
        typer.echo(f"fresh process, first plan with {r['planner']}: search {r['wall_time_s'] * 1000:.1f} ms, "
                   f"one-off load {r['load_time_s'] * 1000:.0f} ms")  # fmt: skip
    for r in figures["search"]:
        typer.echo(f"astar-hex {r['query']} ({r['moves']} moves): plan() {r['plan_us']:.1f} us, "
                   f"kernel {r['kernel_us']:.1f} us (through numba's dispatcher {r['kernel_dispatch_us']:.1f} us), "
                   f"ratio {r['ratio']:.2f} ({r['ratio_dispatch']:.2f})")  # fmt: skip
    f = figures["floor"]
    typer.echo(f"floor: a kernel call with the same arguments and an empty body {f['entry_us']:.2f} us (through "
               f"numba's dispatcher {f['dispatch_us']:.2f} us); the result plan() builds and times "
               f"{f['result_us']:.2f} us")  # fmt: skip
    m = figures["mujoco"]
    if m is not None:
        typer.echo(f"MuJoCo executor: {m['step_us']:.1f} us per step, mj_step {m['mj_step_us']:.1f} us, "
                   f"ratio {m['ratio']:.3f} over {m['steps']} steps")  # fmt: skip


def scaleout(
    limit: Annotated[int, typer.Option(min=1, help="Trials of the default dataset in the sample (its first N).")] = 50,
    planner: Annotated[
        list[str] | None, typer.Option(help="Planner specs (repeatable); default: every offline planner.")
    ] = None,
    dask: Annotated[bool, typer.Option(help="Also a Dask worker on loopback (needs satplanner[cluster]).")] = True,
    as_json: Annotated[bool, typer.Option("--json", help="Print the terms and projections as JSON.")] = False,
) -> None:
    """Per-task overhead, serial part and start-up measured on a sample; the whole default dataset's speed-up
    on N workers by Amdahl."""
    from satplanner.bench import scaleout as so
    from satplanner.bench.benchmark import scenario_files
    from satplanner.bench.specs import PlannerSpec, default_planners, parse_spec_list
    from satplanner.world.scenario import load_trials

    specs = parse_spec_list(planner) if planner else [PlannerSpec.of_planner(p) for p in default_planners()[0]]
    every = [t for f in scenario_files([]) for t in load_trials(f)]
    sample = so.measure(specs, every[:limit], dask)
    terms = sample.scaled(len(every))
    projections = {b: so.projection(terms, b) for b in terms.overhead_s}
    if as_json:
        typer.echo(json.dumps({"sample": sample.__dict__, "terms": terms.__dict__, "projections": projections}))
        return
    typer.echo(f"measured on {sample.trials} trials, projected to the whole dataset's {terms.trials}:")
    typer.echo(f"{terms.trials} trials x {len(specs)} planners, {terms.units} units, {terms.tasks} tasks: "
               f"work {terms.work_s:.2f} s CPU, serial {terms.serial_s:.3f} s, start-up {terms.startup_s:.2f} s "
               f"(serial fraction {terms.serial_fraction:.3f})")  # fmt: skip
    for backend, rows in projections.items():
        typer.echo(f"{backend}: a task's round trip {terms.overhead_s[backend] * 1000:.2f} ms "
                   f"(min {terms.overhead_min_s[backend] * 1000:.2f} ms)")  # fmt: skip
        typer.echo("  sized tasks:           " + _speedups(rows))
        typer.echo("  one map unit per task: " + _speedups(so.projection(terms, backend, unit_tasks=True)))
        n = so.stops_paying(rows)
        typer.echo(f"  more workers stop paying at N={n} (efficiency under 50%)" if n else "  pays up to every N shown")


def _speedups(rows: list[dict[str, float]]) -> str:
    return "  ".join(f"N={int(r['workers'])}: {r['speedup']:.2f}x" for r in rows)
