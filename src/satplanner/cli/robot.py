"""``satplanner robot``: roll a hex path on a simulated robot, serve a simulated robot, drive a robot.

Paths are odd-r offset cells ``'x,y;x,y;…'``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated, Any

import typer

from satplanner.errors import InputError
from satplanner.hexgrid import Offset, parse_path

app = typer.Typer(add_completion=False, no_args_is_help=True, help="The tensegrity robot: simulate, serve, drive.")

PathOption = Annotated[str, typer.Option("--path", help="Hex cells 'x,y;x,y;...' (odd-r offset), neighbours in turn.")]


def path_arg(text: str) -> list[Offset]:
    """Parse --path, naming the cause on failure."""
    try:
        return parse_path(text)
    except ValueError as exc:
        raise InputError(f"bad --path: {exc}") from None


def execution_summary(m: dict[str, Any]) -> str:
    """One line on a rolled path's metrics (deviations in strut lengths)."""
    line = (
        f"{m['backend']} robot: {m['moves_done']}/{m['moves_requested']} moves, {m['rolls']} rolls "
        f"({m['rolls_per_move'] or 0:.2f} per move), predicted deviation mean {m['mean_deviation'] or 0:.3f} "
        f"max {m['max_deviation'] or 0:.3f} L"
    )
    if m.get("robot_mean_deviation") is not None:
        line += f"; robot deviation mean {m['robot_mean_deviation']:.3f} max {m['robot_max_deviation']:.3f} L"
    if m.get("realtime_factor") is not None:
        line += f"; {m['realtime_factor']:.0f}x real time"
    return line + (f"; stopped: {m['stopped']}" if m["stopped"] else "")


@app.command()
def simulate(
    path: PathOption,
    out: Annotated[Path, typer.Option(help="Trajectory CSV to write.")],
    backend: Annotated[str, typer.Option(help="Simulated robot: kinematic or mujoco.")] = "kinematic",
    plot: Annotated[Path | None, typer.Option(help="Also draw the hex path, prediction and trace (.png/.svg).")] = None,
    rigid: Annotated[
        bool, typer.Option(help="Predict with ideal no-slip rolling instead of the calibrated gait.")
    ] = False,
    cell_size: Annotated[float | None, typer.Option(help="Metres between cell centres (default: fitted).")] = None,
    cell_heading: Annotated[
        float | None, typer.Option(help="Ground direction of hex E, degrees (default: fitted).")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the metrics as one JSON object.")] = False,
) -> None:
    """Run the Controller along --path on a simulated robot (no network) and write its trajectory."""
    from satplanner.robot.calibration import gait_model
    from satplanner.robot.groundmap import MappingSpec
    from satplanner.robot.simulation import BACKENDS, simulate

    cells = path_arg(path)
    if backend not in BACKENDS:
        raise InputError(f"unknown --backend {backend!r} (choose from {', '.join(BACKENDS)})")
    if plot is not None and plot.suffix.lower() not in (".png", ".svg"):
        raise InputError(f"--plot must end in .png or .svg, got {plot.name!r}")
    heading = None if cell_heading is None else math.radians(cell_heading)
    result = simulate(cells, backend, gait_model(rigid=rigid), MappingSpec(scale=cell_size, heading=heading))
    result.write_csv(out)
    if plot is not None:
        from satplanner.robot.plot import plot_simulation

        m = result.metrics["mapping"]
        plot_simulation(result, plot, m["cell_size_m"], math.radians(m["heading_deg"]))
    if as_json:
        typer.echo(json.dumps(result.metrics))
        return
    typer.echo(execution_summary(result.metrics))
    typer.echo(f"wrote {out}" + (f" and {plot}" if plot else ""))
