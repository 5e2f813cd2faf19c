"""``satplanner experiment``: the paper's experiments beyond Table I, one command each.

* ``complexity``: Section IV-D's search-space exponents (S ≈ c·L^p on sparse maps, ≈ c·(h·w)^p behind a wall),
  measured, fitted and plotted against the paper's claims;
* ``tradeoff``: path against cells used, relative to A*: SATPlanner's look budget against D* Lite's LiDAR range;
* ``agent``: SATPlanner (rule) and its ablations against A* on the full map, with a free-space navigation reference;
* ``scale``: CPU time against map cells (64² to 1024²) and moves, peak memory, and C / networkx peers;
* ``llm``: the LLM leaderboard (:mod:`satplanner.cli.experiment_llm`);
* ``overhead``: astar-hex's ``plan()`` against its bare kernel, the MuJoCo executor's step against ``mj_step``;
* ``scaleout``: per-task overhead, serial part and start-up measured, the speed-up on N workers projected
  (both in :mod:`satplanner.cli.experiment_speed`);
* ``search-speed``: compiled D* Lite against the plain-Python one, SATPlanner's cost per move against the trial's
  length and its first trial's memory (:mod:`satplanner.cli.experiment_search`);
* ``robot-physics``: a seeded hex path rolled in MuJoCo, against the calibrated and the rigid kinematic predictions;
* ``robot-loop``: a long navigation on the robot executor (closed loop) against the same cells rolled open loop;
* ``robot-link``: navigations over a lossy, duplicating, reordering loopback link, commands counted on both sides.

``tradeoff``, ``agent``, ``scale`` and ``llm`` store their trials in the results database (resumable), which each
opens once. The planners, the benchmark machinery, the robot and matplotlib are imported inside the commands
(``satplanner experiment --help`` pays only for typer).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from satplanner.bench.complexity import SPARSE_LENGTHS, WALL_WIDTHS
from satplanner.bench.specs import DEFAULT_REASONER
from satplanner.cli.bench import MapsRootOpt, ScenArgs, ScenOpt, exit_on_errors, run_benchmark
from satplanner.cli.experiment_llm import llm_leaderboard
from satplanner.cli.experiment_search import search_speed
from satplanner.cli.experiment_speed import overhead, scaleout
from satplanner.errors import InputError, check_choice

if TYPE_CHECKING:
    from satplanner.bench.agent_eval import AgentRow
    from satplanner.bench.specs import PlannerSpec
    from satplanner.bench.tradeoff import Dominance, TradeoffPoint

experiment_app = typer.Typer(no_args_is_help=True, help="Experiments of the paper beyond Table I.")
experiment_app.command("llm")(llm_leaderboard)
experiment_app.command()(overhead)
experiment_app.command()(scaleout)
experiment_app.command("search-speed")(search_speed)


def default_complexity_specs() -> list[PlannerSpec]:
    """SATPlanner with the rule reasoner (when registered), A* (Eq. 2) and A* with the hex heuristic."""
    from satplanner.bench.specs import PlannerSpec
    from satplanner.planners.registry import planner_names

    specs = [PlannerSpec.of("satplanner", reasoner=DEFAULT_REASONER)] if "satplanner" in planner_names() else []
    return [*specs, PlannerSpec.of("astar"), PlannerSpec.of("astar-hex")]


@experiment_app.command()
def complexity(
    planner: Annotated[
        list[str] | None, typer.Option(help="Planner specs (default: satplanner, astar, astar-hex).")
    ] = None,
    seeds: Annotated[int, typer.Option(min=1, help="Random sparse maps per size and heading.")] = 3,
    density: Annotated[float, typer.Option(min=0.0, max=0.3, help="Obstacle density of the sparse maps.")] = 0.05,
    max_length: Annotated[int, typer.Option(min=10, help="Largest sparse path length.")] = max(SPARSE_LENGTHS),
    out: Annotated[Path, typer.Option(help="Folder for complexity.png/.svg/.json.")] = Path("satplanner-figures"),
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print the fitted exponents as JSON.")] = False,
) -> None:
    """Fit search space ~ L^p on sparse maps and ~ (h·w)^p behind a wall; compare with the paper's claims."""
    from rich.console import Console
    from rich.progress import Progress
    from rich.table import Table

    from satplanner.bench.complexity import claim_for, environments, fits, measure, verdict
    from satplanner.bench.specs import parse_spec_list

    specs = parse_spec_list(planner) if planner else default_complexity_specs()
    lengths = tuple(n for n in SPARSE_LENGTHS if n <= max_length) or (max_length,)
    envs = environments(lengths, WALL_WIDTHS, seeds, density)
    err = Console(stderr=True, emoji=False, soft_wrap=True)
    with Progress(console=err, disable=quiet) as bar:
        task = bar.add_task("complexity", total=len(specs) * len(envs))
        measurements = measure(specs, envs, lambda: bar.advance(task))
    results = fits(measurements)
    out.mkdir(parents=True, exist_ok=True)
    from satplanner.bench.complexity_figure import plot_complexity  # matplotlib only when plotting

    figures = plot_complexity(measurements, results, out / "complexity")
    payload = {
        "fits": [{**f.to_dict(), "paper_claim": claim_for(f), "verdict": verdict(f)} for f in results],
        "measurements": [m.__dict__ for m in measurements],
    }
    (out / "complexity.json").write_text(json.dumps(payload, indent=1), encoding="utf-8")
    if as_json:
        typer.echo(json.dumps(payload["fits"], indent=1))
        return
    table = Table(title="Search-space exponents p in S ≈ c·x^p (95% CI), against the paper's Section IV-D")
    for col in ("Scenario", "Planner", "x", "p", "95% CI", "R²", "n", "paper's claim", "verdict"):
        table.add_column(col, justify="right" if col in ("p", "95% CI", "R²", "n") else "left")
    for f in results:
        table.add_row(
            f.scenario, f.planner, f.against, f"{f.exponent:.3f}", f"[{f.low:.3f}, {f.high:.3f}]",
            f"{f.r2:.3f}", str(f.n), claim_for(f), verdict(f),
        )  # fmt: skip
    console = Console(highlight=False, emoji=False, width=None if sys.stdout.isatty() else 160)
    console.print(table)
    console.print("wrote " + ", ".join(str(p) for p in [*figures, out / "complexity.json"]))


@experiment_app.command()
def tradeoff(
    planner: Annotated[
        list[str] | None,
        typer.Option(help="Planner specs (default: SATPlanner over its look budget, D* Lite at LiDAR ranges 1-20)."),
    ] = None,
    scenarios: ScenArgs = None,
    scen: ScenOpt = None,
    maps_root: MapsRootOpt = None,
    db: Annotated[Path | None, typer.Option(help="Results database (SQLite); default beside the dataset.")] = None,
    workers: Annotated[int | None, typer.Option(min=1, help="Local worker processes (default: all cores).")] = None,
    out: Annotated[Path, typer.Option(help="Folder for tradeoff.png/.svg/.json.")] = Path("satplanner-figures"),
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print {window1_floor, points, dominance} as JSON.")] = False,
) -> None:
    """Path against cells used, relative to A*: SATPlanner's look budget against D* Lite's LiDAR range."""
    from rich.console import Console
    from rich.markup import escape

    from satplanner.bench.benchmark import Benchmark
    from satplanner.bench.specs import parse_spec_list
    from satplanner.bench.store import ResultsDB
    from satplanner.bench.tradeoff import (
        REFERENCE,
        default_specs,
        dominance,
        paper_points,
        tradeoff_point,
        window1_floor,
    )
    from satplanner.sim.sensors import DEFAULT_LIDAR_RANGE

    specs = [REFERENCE, *[s for s in (parse_spec_list(planner) if planner else default_specs()) if s != REFERENCE]]
    files = [*(scen or []), *(scenarios or [])]
    bench = Benchmark(specs, files, db, kind="tradeoff", workers=workers, maps_root=maps_root)
    keys, trials, dhash = bench.keys, bench.trials, bench.dataset_hash
    err = Console(stderr=True, highlight=False, emoji=False, soft_wrap=True)
    with ResultsDB(bench.db_path) as store:
        report = run_benchmark(bench, quiet, err, store)
        reference = store.outcomes(keys[0], dhash)
        sizes = {t.trial_id: (t.hexmap.width, t.hexmap.height) for t in trials}
        measured = [tradeoff_point(k, store.outcomes(k, dhash), reference, sizes) for k in keys[1:]]
    for key, point in zip(keys[1:], measured, strict=True):
        if point is None:
            err.print(f"[yellow]warning:[/] {escape(key.label)} reports no search space or observed cells: not placed")
    points = [p for p in measured if p is not None] + paper_points()
    floor = window1_floor(trials, reference)
    out.mkdir(parents=True, exist_ok=True)
    from satplanner.bench.tradeoff_figure import plot_tradeoff  # matplotlib only when plotting

    figures = plot_tradeoff(points, floor, out / "tradeoff")
    rows = dominance(points, DEFAULT_LIDAR_RANGE)
    payload = {
        "window1_floor": floor,
        "points": [p.to_dict() for p in points],
        "dominance": [d.to_dict() for d in rows],
    }
    (out / "tradeoff.json").write_text(json.dumps(payload, indent=1), encoding="utf-8")
    if as_json:
        typer.echo(json.dumps(payload, indent=1))
    else:
        _print_tradeoff(points, floor, rows, [*figures, out / "tradeoff.json"])
    exit_on_errors(report, err)


@experiment_app.command()
def agent(
    scenarios: ScenArgs = None,
    scen: ScenOpt = None,
    maps_root: MapsRootOpt = None,
    db: Annotated[Path | None, typer.Option(help="Results database (SQLite); default beside the dataset.")] = None,
    workers: Annotated[int | None, typer.Option(min=1, help="Local worker processes (default: all cores).")] = None,
    max_steps: Annotated[int, typer.Option(min=0, help="SATPlanner's moves per trial (0: 4 per map cell).")] = 1000,
    ablations: Annotated[bool, typer.Option(help="Also SATPlanner's three Table II ablations.")] = True,
    reference: Annotated[bool, typer.Option(help="Also free-space navigation on the full LiDAR belief.")] = True,
    reference_range: Annotated[int, typer.Option(min=1, help="LiDAR range of the free-space reference.")] = 6,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print the rows as a JSON list.")] = False,
) -> None:
    """SATPlanner (rule) and its ablations against A* on the full map, with a free-space navigation reference."""
    from rich.console import Console

    from satplanner.bench.agent_eval import agent_rows, agent_specs, free_space_reference
    from satplanner.bench.benchmark import Benchmark
    from satplanner.bench.store import ResultsDB

    files = [*(scen or []), *(scenarios or [])]
    specs = agent_specs(max_steps, ablations)
    bench = Benchmark(specs, files, db, kind="agent", workers=workers, maps_root=maps_root)
    err = Console(stderr=True, highlight=False, emoji=False, soft_wrap=True)
    with ResultsDB(bench.db_path) as store:
        report = run_benchmark(bench, quiet, err, store)
        stored = [(k.label, store.outcomes(k, bench.dataset_hash)) for k in bench.keys]
    ref = free_space_reference(bench.trials, reference_range) if reference else None
    rows = agent_rows(stored, ref, bench.trials)
    if as_json:
        typer.echo(json.dumps([r.to_dict() for r in rows], indent=1))
    else:
        _print_agent(rows, len(bench.trials), max_steps)
    exit_on_errors(report, err)


@experiment_app.command("robot-physics")
def robot_physics(
    moves: Annotated[int, typer.Option(min=1, help="Moves of the seeded random hex path.")] = 20,
    seed: Annotated[int, typer.Option(help="Seed of the path.")] = 0,
    out: Annotated[Path, typer.Option(help="Folder for robot-physics.png.")] = Path("satplanner-figures"),
    as_json: Annotated[bool, typer.Option("--json", help="Print the figures as JSON.")] = False,
) -> None:
    """Roll a seeded hex path in MuJoCo; compare the calibrated and the rigid kinematic predictions (physics extra)."""
    typer.echo(f"robot-physics: writing to {out}", err=True)
    try:
        from satplanner.bench.robot_physics import physics_check, plot_physics

        check = physics_check(moves, seed)
    except ImportError as exc:
        raise InputError(f"experiment robot-physics needs MuJoCo: pip install 'satplanner[physics]' ({exc})") from None
    figure = plot_physics(check, out / "robot-physics.png")
    s = check.summary()
    if as_json:
        typer.echo(json.dumps(s, indent=1))
        return
    typer.echo(f"{s['moves_ok']}/{moves} moves, {s['tips']} tips, stopped: {check.stopped}")
    typer.echo("physics centre vs prediction after each tip (strut lengths):")
    typer.echo(f"  calibrated kinematics: mean {s['calibrated_error_mean']:.4f} max {s['calibrated_error_max']:.4f}")
    typer.echo(f"  rigid no-slip kinematics: mean {s['rigid_error_mean']:.3f} max {s['rigid_error_max']:.3f}")
    (pm, px), (fm, fx) = check.predicted_deviation, check.physics_deviation
    typer.echo(
        f"deviation from the hex path: predicted track mean {pm:.3f} max {px:.3f}; physics mean {fm:.3f} max {fx:.3f}"
    )
    typer.echo(f"rolls per hex move {s['rolls_per_move']:.2f}; real-time factor {s['realtime_factor']:.1f}x "
               f"({s['sim_time_s']:.0f} s simulated in {s['wall_time_s']:.1f} s)")  # fmt: skip
    typer.echo(f"wrote {figure}")


def _print_agent(rows: list[AgentRow], trials: int, max_steps: int) -> None:
    """The agent experiment's rows as a rich table on stdout."""
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"SATPlanner against A* on {trials} trials (SATPlanner move budget {max_steps or '4/cell'})")
    columns = ("Planner", "Success", "Path", "Search space", "Weighted", "Path / A*", "Space / A*", "Space / A*-hex",
               ">10% long", "Loop-erased / A*", "Decision ms", "Failures")  # fmt: skip
    for col in columns:
        table.add_column(col, justify="left" if col in ("Planner", "Failures") else "right")

    def num(x: float | None, fmt: str) -> str:
        return "—" if x is None else format(x, fmt)

    for r in rows:
        table.add_row(
            r.label, f"{100 * r.success_rate:.1f}%", num(r.path_length, ".3f"), num(r.search_space, ".2f"),
            num(r.weighted_search_space, ".1f"), num(r.path_over_astar, ".3f"), num(r.space_over_astar, ".3f"),
            num(r.space_over_astar_hex, ".3f"), str(r.over_10_percent), num(r.loop_erased_over_astar, ".3f"),
            num(r.decision_median_ms, ".3f"), ", ".join(f"{k} {v}" for k, v in r.failure_kinds.items()) or "-",
        )  # fmt: skip
    Console(highlight=False, emoji=False, width=None if sys.stdout.isatty() else 220).print(table)


def _print_tradeoff(
    points: list[TradeoffPoint], floor: float | None, rows: list[Dominance], written: list[Path]
) -> None:
    """The trade-off points as a rich table on stdout, then the knob against D* Lite, the floor, the files written."""
    from rich.console import Console
    from rich.table import Table

    table = Table(title="Path against cells used, both / A* on the full map (paired over solved trials)")
    columns = ("Configuration", "Source", "Solved", "Cells used", "Cells / A*", "Path", "Path / A*", "Own trail")
    for col in (*columns, "Target"):
        table.add_column(col, justify="left" if col in ("Configuration", "Source") else "right")
    for p in points:
        table.add_row(
            p.label, p.source, f"{p.solved}/{p.trials}", f"{p.mean_cells:.1f}", f"{p.cells_ratio:.3f}",
            f"{p.mean_path:.2f}", f"{p.path_ratio:.3f}",
            "—" if p.trail_share is None else f"{100 * p.trail_share:.1f}%", "met" if p.in_target else "no",
        )  # fmt: skip
    console = Console(highlight=False, emoji=False, width=None if sys.stdout.isatty() else 160)
    console.print(table)
    if rows:
        knob = Table(title="The look budget against D* Lite: the best setting with at most half D* Lite's cells")
        for col in ("D* Lite range", "D* Lite path / A*", "Half its cells / A*", "Setting", "Path / A*", "Cells / A*"):
            knob.add_column(col, justify="left" if col == "Setting" else "right")
        knob.add_column("Path ≤ D* Lite's")
        for d in rows:
            knob.add_row(
                str(d.lidar_range), f"{d.dstar_path:.3f}", f"{0.5 * d.dstar_cells:.3f}", d.best or "—",
                "—" if d.path is None else f"{d.path:.3f}", "—" if d.cells is None else f"{d.cells:.3f}",
                "met" if d.met else "no",
            )  # fmt: skip
        console.print(knob)
    if floor is not None:
        console.print(f"window-1 footprint of A*'s optimal paths: {floor:.3f} × A*'s search space")
    console.print("wrote " + ", ".join(str(p) for p in written))


@experiment_app.command()
def scale(
    quick: Annotated[bool, typer.Option("--quick", help="Maps 64² and 128² only, short moves series (tests).")] = False,
    db: Annotated[Path | None, typer.Option(help="Results database (SQLite); default beside the dataset.")] = None,
    out: Annotated[Path, typer.Option(help="Folder for scale.png/.svg/.json.")] = Path("satplanner-figures"),
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress lines.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
) -> None:
    """CPU time against map cells (64²-1024²) and moves, peak memory, and C / networkx peers on the same queries."""
    from rich.console import Console

    from satplanner.bench import scale as sc
    from satplanner.bench.scale_figure import plot_scale
    from satplanner.bench.store import ResultsDB, results_path

    sizes, moves = (sc.QUICK_SIZES, sc.QUICK_MOVES_SERIES) if quick else (sc.SIZES, sc.MOVES_SERIES)
    err = Console(stderr=True, highlight=False, soft_wrap=True)
    with ResultsDB(results_path(db)) as store:
        rows = sc.run(sc.default_specs(), sizes, moves, store, progress=(lambda _: None) if quiet else err.print)
    summary = sc.summary(rows)
    out.mkdir(parents=True, exist_ok=True)
    figures = plot_scale(rows, out / "scale")
    payload = {"summary": summary, "rows": [r.__dict__ for r in rows]}
    (out / "scale.json").write_text(json.dumps(payload, indent=1), encoding="utf-8")
    if as_json:
        typer.echo(json.dumps(summary, indent=1))
        return
    console = Console(highlight=False, width=None if sys.stdout.isatty() else 160)
    sc.print_summary(console, rows, summary)
    console.print("wrote " + ", ".join(str(p) for p in [*figures, out / "scale.json"]))


@experiment_app.command("robot-loop")
def robot_loop(
    width: Annotated[int, typer.Option(min=4, help="Serpentine corridor width (cells).")] = 32,
    turns: Annotated[int, typer.Option(min=0, help="Walls the path doubles back around.")] = 9,
    planner: Annotated[str, typer.Option(help="Sensing planner spec.")] = "satplanner",
    backend: Annotated[str, typer.Option(help="Robot executor: kinematic or mujoco.")] = "mujoco",
    out: Annotated[Path, typer.Option(help="Figure (.png/.svg).")] = Path("robot-loop.png"),
    prediction: Annotated[
        str, typer.Option(help="The Controller's rolling model: calibrated, or rigid (no slip: its robot differs).")
    ] = "calibrated",
) -> None:
    """A long navigation on the robot executor (closed loop) against the same cells rolled open loop."""
    from satplanner.bench.specs import PlannerSpec
    from satplanner.planners.base import OnlinePlanner
    from satplanner.robot.loop_experiment import PREDICTIONS, plot_loop, run_loop_experiment, serpentine
    from satplanner.robot.simulation import BACKENDS

    check_choice(backend, BACKENDS, "--backend")
    check_choice(prediction, PREDICTIONS, "--prediction")
    chosen = PlannerSpec.parse(planner).build()
    if not isinstance(chosen, OnlinePlanner):
        raise InputError(f"--planner {chosen.name!r} reads the whole map; robot-loop needs a sensing planner")
    world, start, goal = serpentine(width, turns)
    result, closed, open_run = run_loop_experiment(world, start, goal, chosen, backend, prediction)
    plot_loop(world, closed, open_run, open_run.metrics["mapping"], out, prediction)
    m = closed.metrics
    report = {
        "world": world.name, "start": list(start), "goal": list(goal), "planner": chosen.name, "backend": backend,
        "prediction": prediction, "success": result.success, "failure_reason": result.failure_reason,
        "moves": len(closed.cells) - 1, "rolls": m["rolls"],
        "closed_loop": {"off_target_moves": len(closed.off_target), "max_deviation_L": closed.max_deviation,
                        "mean_deviation_L": closed.mean_deviation, "corrections": m["corrections"],
                        "realtime_factor": m.get("realtime_factor"), "robot_time_s": m.get("robot_time_s"),
                        "executor_cpu_ms_per_move": m["executor_cpu_ms_per_move"],
                        "wall_time_s": m["wall_time_s"]},
        "open_loop": {"off_target_moves": len(open_run.off_target), "max_deviation_L": open_run.max_deviation,
                      "mean_deviation_L": open_run.mean_deviation, "wall_time_s": open_run.metrics["wall_time_s"]},
        "figure": str(out),
    }  # fmt: skip
    typer.echo(json.dumps(report, indent=1))


@experiment_app.command("robot-link")
def robot_link(
    trials: Annotated[int, typer.Option(min=1, help="Navigations, one relay seed each.")] = 20,
    loss: Annotated[float, typer.Option(min=0.0, max=0.9, help="Per-datagram loss (both directions).")] = 0.2,
    duplicate: Annotated[float, typer.Option(min=0.0, max=0.9, help="Per-datagram duplication.")] = 0.2,
    reorder: Annotated[float, typer.Option(min=0.0, max=0.9, help="Per-datagram reordering.")] = 0.2,
    planner: Annotated[str, typer.Option(help="Sensing planner spec.")] = "satplanner",
) -> None:
    """Navigations over a lossy, duplicating, reordering loopback link; commands counted on both sides."""
    import secrets

    from satplanner.bench.specs import PlannerSpec
    from satplanner.robot.faultlink import Faults
    from satplanner.robot.loop_experiment import navigate_over_faulty_link

    chosen = PlannerSpec.parse(planner).build()
    rows = navigate_over_faulty_link(trials, Faults(loss, duplicate, reorder), chosen, secrets.token_bytes(16))  # type: ignore[arg-type]
    ok = [r for r in rows if r["success"] and r["commands_sent"] == r["commands_executed"] == 2 * r["rolls_reported"]
          and r["executed_twice"] == 0]  # fmt: skip
    typer.echo(json.dumps({"completed_exactly_once": f"{len(ok)}/{len(rows)}", "trials": rows}, indent=1))
