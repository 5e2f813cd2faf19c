"""``satplanner map import`` and ``satplanner path export``: maps in from robots, paths out in metres.

The map and export modules are imported inside the commands: the CLI's start-up pays only for typer.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from satplanner.cli.outputs import in_existing_folder
from satplanner.errors import InputError, read_text_file

Cell = tuple[int, int]

map_app = typer.Typer(no_args_is_help=True, help="Bring occupancy maps in as hex maps with a metric frame.")
path_app = typer.Typer(no_args_is_help=True, help="Write planned or driven paths in metres.")


def _origin(text: str | None) -> tuple[float, float] | None:
    if text is None:
        return None
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError(f"bad --origin {text!r}: expected X,Y in metres, e.g. -10.5,4") from None
    return x, y


@map_app.command("import")
def import_map(
    source: Annotated[Path, typer.Argument(metavar="SOURCE", help="A ROS map_server map.yaml, or a MovingAI .map.")],
    out: Annotated[
        Path,
        typer.Option(
            callback=in_existing_folder, help="The hex .map to write (its frame goes to NAME.frame.yaml beside it)."
        ),
    ],
    cell_size: Annotated[
        float | None,
        typer.Option(help="Metres between neighbouring hex centres (needed for map.yaml; a MovingAI cell: 1)."),
    ] = None,
    unknown: Annotated[
        str, typer.Option(help="map.yaml: unknown or in-between pixels make a cell 'blocked' or 'free'.")
    ] = "blocked",
    origin: Annotated[
        str | None, typer.Option(help="MovingAI: metres X,Y of cell (0, 0)'s centre (default 0,0).")
    ] = None,
    frame_id: Annotated[str, typer.Option(help="The frame name written with the map (ROS's frame_id).")] = "map",
) -> None:
    """Turn SOURCE into a hex map of --cell-size metres and write it with its metric frame."""
    from satplanner.world.mapio import parse_map, write_map
    from satplanner.world.metric import MetricFrame, write_frame
    from satplanner.world.rosmap import UNKNOWN_POLICIES, hex_from_occupancy, read_ros_map

    if unknown not in UNKNOWN_POLICIES:
        raise InputError(f"bad --unknown {unknown!r}: choose {' or '.join(UNKNOWN_POLICIES)}")
    if source.suffix.lower() in (".yaml", ".yml"):
        if cell_size is None:
            raise InputError("a map.yaml needs --cell-size M (metres between neighbouring hex centres)")
        if origin is not None:
            raise InputError("--origin is for MovingAI maps: a map.yaml states its own origin")
        grid = read_ros_map(source)
        hexmap, frame = hex_from_occupancy(grid, _cell_size(cell_size), unknown)
        frame = MetricFrame(frame.cell_size, frame.origin, frame_id, source.name)
    else:
        hexmap = parse_map(read_text_file(source, "map file"), source, reinterpret_octile=True)
        frame = MetricFrame(_cell_size(cell_size or 1.0), _origin(origin) or (0.0, 0.0), frame_id, source.name)
    write_map(hexmap, out)
    side = write_frame(frame, out)
    share = float(hexmap.blocked.mean())
    typer.echo(
        f"wrote {out} ({hexmap.width}x{hexmap.height} cells of {frame.cell_size:g} m, {share:.0%} blocked) "
        f"and {side} (cell (0, 0) at {frame.origin[0]:g}, {frame.origin[1]:g} m)"
    )


def _cell_size(value: float) -> float:
    from satplanner.world.metric import SIZES, sensible_size

    if not sensible_size(value):
        raise InputError(f"bad --cell-size {value:g}: must be metres {SIZES}")
    return value


def read_path_source(source: Path) -> tuple[list[Cell], str]:
    """The path and map name in a ``plan --json`` output, a JSON object with ``path``, or a trace (JSONL).

    In JSON lines (a trace), the last record with a ``path`` counts (the trace's result) and the
    map name comes from its ``trial`` record.
    """
    text = read_text_file(source, "path source")
    records: list[Any]
    try:
        records = [json.loads(text)]
    except json.JSONDecodeError:
        try:
            records = [json.loads(line) for line in text.splitlines() if line.strip()]
        except json.JSONDecodeError as exc:
            raise InputError(f"neither JSON nor JSON lines: {exc.msg}", source, exc.lineno) from None
    with_path = [r for r in records if isinstance(r, dict) and isinstance(r.get("path"), list)]
    if not with_path:
        raise InputError("no 'path' in this file (give plan --json output or a trace)", source)
    raw = with_path[-1]["path"]
    try:
        path = [(int(x), int(y)) for x, y in raw]
    except (TypeError, ValueError):
        raise InputError("'path' must be a list of [x, y] cells", source) from None
    names = [r["map"].get("name", "") for r in records if isinstance(r, dict) and isinstance(r.get("map"), dict)]
    return path, names[0] if names else ""


@path_app.command("export")
def export(
    out: Annotated[
        Path,
        typer.Option(
            callback=in_existing_folder, help="Output: .csv, .geojson, .path (MovingAI cells), else a ROS 2 bag dir."
        ),
    ],
    source: Annotated[
        Path | None, typer.Argument(metavar="[SOURCE]", help="plan --json output, or a trace (JSONL).")
    ] = None,
    map_file: Annotated[
        Path | None, typer.Option("--map", help="The map planned on: its NAME.frame.yaml gives the metres.")
    ] = None,
    fmt: Annotated[
        str | None, typer.Option("--format", help="csv, geojson, rosbag or movingai (default: from --out).")
    ] = None,
    path: Annotated[str | None, typer.Option(help="A path typed in instead of a SOURCE: 'X,Y;X,Y;...'.")] = None,
    seconds_per_move: Annotated[float, typer.Option(help="rosbag: time between pose stamps.")] = 1.0,
) -> None:
    """Write the path in SOURCE in metres through the map's frame (1 m per cell without one)."""
    from satplanner.world.export import export_path
    from satplanner.world.hexgrid import parse_path
    from satplanner.world.metric import frame_for_map

    if (path is None) == (source is None):
        raise InputError("give a SOURCE file or --path, not both")
    if path is not None:
        try:
            cells, name = parse_path(path), ""
        except ValueError as exc:
            raise InputError(f"bad --path: {exc}") from None
    else:
        assert source is not None
        cells, name = read_path_source(source)
    kind = export_path(
        cells, frame_for_map(map_file), out, fmt, (map_file.name if map_file else name), seconds_per_move
    )
    typer.echo(f"wrote {out} ({kind}, {len(cells) - 1} moves)")


def export_plan(path: list[Cell], map_file: Path, out: Path) -> None:
    """``plan --export``: the planned path through ``map_file``'s frame."""
    from satplanner.world.export import export_path
    from satplanner.world.metric import frame_for_map

    kind = export_path(path, frame_for_map(map_file), out, map_name=map_file.name)
    typer.echo(f"wrote {out} ({kind}, {len(path) - 1} moves)", err=True)
