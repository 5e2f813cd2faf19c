"""``satplanner robot``: roll a hex path on a simulated robot, serve a simulated robot, drive a robot.

Paths are odd-r offset cells ``'x,y;x,y;…'``.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from satplanner.cli.outputs import in_existing_folder
from satplanner.errors import InputError, check_choice

if TYPE_CHECKING:
    from satplanner.world.hexgrid import Offset

app = typer.Typer(add_completion=False, no_args_is_help=True, help="The tensegrity robot: simulate, serve, drive.")

PathOption = Annotated[str, typer.Option("--path", help="Hex cells 'x,y;x,y;...' (odd-r offset), neighbours in turn.")]


KeyOption = Annotated[str | None, typer.Option(help="Shared robot key (visible to other users: prefer --key-file).")]
KeyFileOption = Annotated[Path | None, typer.Option(help="File holding the shared robot key.")]


def address_arg(text: str, option: str) -> tuple[str, int]:
    """Parse ``HOST:PORT`` (port 0..65535), naming the option on failure."""
    host, sep, port = text.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 <= int(port) <= 65535:
        raise InputError(f"bad {option}: expected HOST:PORT, got {text!r}")
    return host, int(port)


def path_arg(text: str) -> list[Offset]:
    """Parse --path, naming the cause on failure."""
    from satplanner.world.hexgrid import parse_path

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
    out: Annotated[Path, typer.Option(callback=in_existing_folder, help="Trajectory CSV to write.")],
    backend: Annotated[str, typer.Option(help="Simulated robot: kinematic or mujoco.")] = "kinematic",
    plot: Annotated[Path | None, typer.Option(help="Also draw the hex path, prediction and trace (.png/.svg).")] = None,
    video: Annotated[Path | None, typer.Option(help="Mujoco backend: also write an animated .gif.")] = None,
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
    check_choice(backend, BACKENDS, "--backend")
    if plot is not None and plot.suffix.lower() not in (".png", ".svg"):
        raise InputError(f"--plot must end in .png or .svg, got {plot.name!r}")
    if video is not None and (video.suffix.lower() != ".gif" or backend != "mujoco"):
        raise InputError("--video needs --backend mujoco and a .gif file name")
    heading = None if cell_heading is None else math.radians(cell_heading)
    mapping = MappingSpec(scale=cell_size, heading=heading)
    result = simulate(cells, backend, gait_model(rigid=rigid), mapping, video=video)
    result.write_csv(out)
    if plot is not None:
        from satplanner.robot.plot import plot_simulation

        m = result.metrics["mapping"]
        plot_simulation(result, plot, m["cell_size_m"], math.radians(m["heading_deg"]))
    if as_json:
        typer.echo(json.dumps(result.metrics))
        return
    typer.echo(execution_summary(result.metrics))
    typer.echo("wrote " + ", ".join(str(p) for p in (out, plot, video) if p is not None))


def read_key(key: str | None, key_file: Path | None) -> bytes:
    """The robot key from --key, --key-file or the environment; a readable-by-others key file is warned about."""
    from satplanner.robot.keys import load_key

    return load_key(key, key_file, warn=lambda text: typer.echo(f"warning: {text}", err=True))


@app.command("new-key")
def new_key(
    out: Annotated[Path | None, typer.Option(help="Write the key to this new file (mode 600), not stdout.")] = None,
) -> None:
    """Make a robot key: 128 random bits as 32 hex digits (give the same key to the robot and its Controller)."""
    from satplanner.robot.keys import new_key as make_key

    key = make_key()
    if out is None:
        typer.echo(key)
        return
    try:
        fd = os.open(out, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        raise InputError("the key file exists already (a key is never overwritten)", out) from None
    except OSError as exc:
        raise InputError(f"cannot write the key file: {exc.strerror}", out) from None
    with os.fdopen(fd, "w") as f:
        f.write(key + "\n")
    typer.echo(f"wrote a new robot key to {out} (mode 600)")


@app.command()
def serve(
    bind: Annotated[str, typer.Option(help="HOST:PORT to listen on (UDP), e.g. 127.0.0.1:9750.")],
    backend: Annotated[str, typer.Option(help="Simulated robot: kinematic or mujoco.")] = "kinematic",
    key_file: KeyFileOption = None,
    step_time: Annotated[float, typer.Option(help="Kinematic backend: wall seconds each command takes.")] = 0.0,
    link_timeout: Annotated[float, typer.Option(help="Seconds of silence before the robot stops safely.")] = 2.0,
    world: Annotated[Path | None, typer.Option(help="A .map the robot stands in: it answers where and scan.")] = None,
    start: Annotated[str | None, typer.Option(help="With --world: the robot's cell X,Y.")] = None,
) -> None:
    """Serve a simulated robot on the LAN protocol (key: --key-file or $SATPLANNER_ROBOT_KEY).

    With --world and --start the robot carries the world and its LiDAR, for ``satplanner navigate``.
    """
    import logging
    import signal

    from satplanner.robot.actuators import Actuators, KinematicActuators
    from satplanner.robot.calibration import gait_model
    from satplanner.robot.protocol import Timings
    from satplanner.robot.server import RobotServer
    from satplanner.robot.simulation import BACKENDS, make_robot

    key = read_key(None, key_file)
    check_choice(backend, BACKENDS, "--backend")
    if step_time < 0:
        raise InputError("--step-time must be >= 0")
    if not link_timeout > Timings.heartbeat or not math.isfinite(link_timeout):
        raise InputError(f"--link-timeout must be above the heartbeat interval ({Timings.heartbeat} s)")
    model = gait_model()
    robot: Actuators
    if backend == "kinematic":
        robot = KinematicActuators(model, model.rest(model.robot.equilateral_faces[0]), step_time=step_time)
    else:
        robot = make_robot(backend, model)
    if (world is None) != (start is None):
        raise InputError("--world and --start go together")
    onboard = None
    if world is not None and start is not None:
        from satplanner.robot.onboard import Onboard
        from satplanner.world.hexgrid import parse_cell
        from satplanner.world.mapio import read_map

        try:
            cell = parse_cell(start)
        except ValueError as exc:
            raise InputError(f"bad --start: {exc}") from None
        onboard = Onboard(read_map(world), cell, robot, model)
    timings = Timings(link_timeout=link_timeout)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    server = RobotServer(robot, key, address_arg(bind, "--bind"), timings)
    if onboard is not None:
        onboard.attach(server)
    signal.signal(signal.SIGTERM, lambda *_: server.stop())
    signal.signal(signal.SIGINT, lambda *_: server.stop())
    host, port = server.address
    typer.echo(f"serving {backend} robot on {host}:{port}", err=True)
    server.serve_forever()


RobotOption = Annotated[str, typer.Option(help="HOST:PORT of the robot.")]


@app.command()
def recover(
    robot: RobotOption,
    key: KeyOption = None,
    key_file: KeyFileOption = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the report as one JSON object.")] = False,
) -> None:
    """Bring a robot an interrupted drive left between cells (on an isosceles face) back onto an equilateral face."""
    from satplanner.robot.calibration import gait_model
    from satplanner.robot.client import RobotClient
    from satplanner.robot.recovery import recover as recover_robot

    client = RobotClient(address_arg(robot, "--robot"), read_key(key, key_file))
    try:
        welcome = client.connect()
        before = client.face()
        outcome = recover_robot(client, gait_model())
    finally:
        client.close()
    report = {"face_before": list(before), "face": list(outcome.face if outcome else before),
              "recovered": outcome is not None, "previous_session": welcome.get("previous")}  # fmt: skip
    if as_json:
        typer.echo(json.dumps(report))
    elif outcome is None:
        typer.echo(f"the robot rests on equilateral face {before}: nothing to recover")
    else:
        typer.echo(f"recovered: tipped from face {before} onto equilateral face {outcome.face}")


@app.command()
def drive(
    robot: RobotOption,
    path: PathOption,
    key: KeyOption = None,
    key_file: KeyFileOption = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the drive report as one JSON object.")] = False,
) -> None:
    """Drive the robot at --robot along --path over the LAN (exit 1 if it stopped before the end).

    A robot an interrupted drive left between cells is first tipped back onto an equilateral
    face (as ``robot recover`` does); the path starts where it then rests.
    """
    from satplanner.robot.calibration import gait_model
    from satplanner.robot.client import RobotClient
    from satplanner.robot.controller import Controller, check_path, roll_path
    from satplanner.robot.recovery import recover as recover_robot

    cells = path_arg(path)
    check_path(cells)
    client = RobotClient(address_arg(robot, "--robot"), read_key(key, key_file))
    model = gait_model()
    try:
        welcome = client.connect()
        rtt = client.ping()
        recovered = recover_robot(client, model)
        controller = Controller(client, model)
        roll_path(controller, cells)
        report = {**controller.finish(), "rtt_ms": rtt * 1000, "previous_session": welcome.get("previous"),
                  "recovered": recovered is not None, "retransmissions": client.retransmissions}  # fmt: skip
    finally:
        client.close()
    report["commands_heard"] = report["commands"]  # whose completion the Controller heard (moves only)
    report["commands"] = client.commands_completed()  # the robot's count: a recovery tip, lost answers included
    done = [list(c) for c in controller.path[1:]]
    report["cells_reached"] = done
    if as_json:
        typer.echo(json.dumps(report))
    else:
        if recovered is not None:
            typer.echo(f"recovered first: the robot was between cells, now on face {recovered.face}")
        typer.echo(f"drove {report['moves_done']}/{len(cells) - 1} moves ({report['rolls']} rolls, "
                   f"{report['commands']} cable commands, {report['retransmissions']} retransmissions, "
                   f"round trip {rtt * 1000:.2f} ms)")  # fmt: skip
    if report["stopped"]:
        typer.echo(f"stopped after move {report['moves_done']}: {report['stopped']}", err=True)
        raise typer.Exit(1)
