"""MovingAI ``.scen`` scenario files: start–goal problems on ``.map`` files.

Format: a first line ``version 1``, then one tab-separated line per problem::

    bucket  map-file  width  height  start-x  start-y  goal-x  goal-y  optimal-length

Coordinates are odd-r offset ``(x, y)``; the optimal length is in moves (-1 when the
goal is unreachable). The map file name is resolved relative to the ``.scen`` file, and the map
must lie in the ``.scen``'s folder or below it once ``..`` and symbolic links are followed (an
absolute path is refused): a scenario names maps beside it, not any file on the machine. A wider
folder is allowed only when the caller passes it (``maps_root``; ``--maps-root`` of the commands that read them).
Nothing is opened outside that folder, so an error never tells whether a file exists there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path, PurePosixPath, PureWindowsPath

from satplanner.errors import InputError, read_text_file
from satplanner.world.hexgrid import Offset
from satplanner.world.hexmap import HexMap
from satplanner.world.mapio import read_map


@dataclass(frozen=True)
class ScenarioEntry:
    """One problem line of a ``.scen`` file."""

    bucket: int
    map_file: str
    width: int
    height: int
    start: Offset
    goal: Offset
    optimal_length: int


@dataclass(frozen=True)
class Trial:
    """A loaded problem: the map itself, start, goal, and where it came from."""

    hexmap: HexMap
    start: Offset
    goal: Offset
    optimal_length: int
    scen_file: str
    index: int
    """0-based line index of the problem within its ``.scen`` file."""

    @property
    def trial_id(self) -> str:
        """Stable identifier: scenario file name and problem index."""
        return f"{Path(self.scen_file).name}#{self.index}"


def format_scen(entries: list[ScenarioEntry]) -> str:
    """The text of a ``.scen`` file."""
    lines = ["version 1"]
    for e in entries:
        fields = (e.bucket, e.map_file, e.width, e.height, *e.start, *e.goal, e.optimal_length)
        lines.append("\t".join(str(f) for f in fields))
    return "\n".join(lines) + "\n"


def parse_scen(text: str, path: str | Path = "<string>") -> list[ScenarioEntry]:
    """Parse ``.scen`` text; errors name the file, line and cause."""
    lines = text.splitlines()
    if not lines or lines[0].split() != ["version", "1"]:
        raise InputError("bad header: expected 'version 1'", path, 1)
    entries = []
    for lineno, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        fields = line.split("\t")
        if len(fields) != 9:
            raise InputError(f"expected 9 tab-separated fields, found {len(fields)}", path, lineno)
        try:
            nums = [int(f) for f in fields[2:8]]
            bucket, length = int(fields[0]), float(fields[8])
        except ValueError:
            raise InputError("bucket, sizes, coordinates and optimal length must be numbers", path, lineno) from None
        if not math.isfinite(length):
            raise InputError(f"optimal length must be a finite number, got {fields[8].strip()[:20]!r}", path, lineno)
        optimal = int(length)
        if PurePosixPath(fields[1]).is_absolute() or PureWindowsPath(fields[1]).is_absolute():
            raise InputError("map file must be named relative to the .scen file, not by an absolute path", path, lineno)
        entries.append(
            ScenarioEntry(bucket, fields[1], nums[0], nums[1], (nums[2], nums[3]), (nums[4], nums[5]), optimal)
        )
    return entries


def write_scen(entries: list[ScenarioEntry], path: str | Path) -> None:
    """Write a ``.scen`` file."""
    Path(path).write_text(format_scen(entries), encoding="utf-8")


def load_trials(path: str | Path, reinterpret_octile: bool = False, maps_root: str | Path | None = None) -> list[Trial]:
    """Read a ``.scen`` file and its maps, checking every start and goal.

    ``maps_root``: the folder the maps must lie in (default: the ``.scen``'s own). Raises
    :class:`InputError` naming the ``.scen`` file and line when a map is outside it, missing or
    malformed, its size disagrees, or a start or goal is off the map or blocked.
    """
    p = Path(path)
    root = p.parent if maps_root is None else Path(maps_root)
    text = read_text_file(p, "scenario file")
    entries = parse_scen(text, p)
    if not entries:
        raise InputError("the scenario file holds no problems (only its header): an empty benchmark", p)
    maps: dict[str, HexMap] = {}
    trials = []
    lines = text.splitlines()
    line_of = [i + 1 for i, line in enumerate(lines) if i > 0 and line.strip()]
    for index, entry in enumerate(entries):
        lineno = line_of[index]
        if entry.map_file not in maps:
            map_path = map_file_path(p, entry.map_file, root, lineno)
            if not map_path.exists():
                raise InputError(f"map file {entry.map_file!r} not found (looked in {p.parent})", p, lineno)
            maps[entry.map_file] = read_map(map_path, reinterpret_octile)
        hexmap = maps[entry.map_file]
        if (hexmap.width, hexmap.height) != (entry.width, entry.height):
            raise InputError(
                f"map {entry.map_file!r} is {hexmap.width}x{hexmap.height}, "
                f"the scenario says {entry.width}x{entry.height}",
                p,
                lineno,
            )
        for role, cell in (("start", entry.start), ("goal", entry.goal)):
            try:
                hexmap.check_cell(cell, role)
            except InputError as exc:
                raise InputError(exc.cause, p, lineno) from None
        trials.append(Trial(hexmap, entry.start, entry.goal, entry.optimal_length, str(p), index))
    return trials


def map_file_path(scen: Path, name: str, root: Path, lineno: int) -> Path:
    """Where map ``name`` (line ``lineno`` of ``scen``) is: beside the ``.scen``, and inside ``root``.

    Both are compared with ``..`` and symbolic links resolved, before anything of the map is opened;
    a map outside is an :class:`InputError`.
    """
    candidate = scen.parent / name
    try:
        inside = candidate.resolve().is_relative_to(root.resolve())
    except (OSError, RuntimeError, ValueError):  # a link loop, a NUL byte in the name
        inside = False
    if not inside:
        folder = "the .scen's folder" if root == scen.parent else repr(str(root))
        widen = "--maps-root DIR allows maps anywhere under DIR"
        raise InputError(f"map file {name[:60]!r} is outside {folder} ({widen})", scen, lineno)
    return candidate
