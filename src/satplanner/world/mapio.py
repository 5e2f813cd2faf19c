"""MovingAI ``.map`` files for hexagonal grids.

Format (the MovingAI grid benchmark's, with ``type hex-odd-r``)::

    type hex-odd-r
    height H
    width W
    map
    <H rows of exactly W characters>

On write, '.' is free and '@' blocked. On read, '.', 'G', 'S' are free and '@', 'O',
'T', 'W' blocked, as in MovingAI's own maps. A MovingAI ``type octile`` map is read
only when ``reinterpret_octile=True``: its square grid is then taken as hex-odd-r.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from satplanner.errors import InputError, read_text_file
from satplanner.world.hexmap import HexMap

MAP_TYPE = "hex-odd-r"
FREE_CHARS = frozenset(".GS")
BLOCKED_CHARS = frozenset("@OTW")


def parse_map(text: str, path: str | Path = "<string>", reinterpret_octile: bool = False) -> HexMap:
    """Parse the text of a ``.map`` file; errors name ``path``, the line and the cause."""
    lines = text.splitlines()
    header = _parse_header(lines, path, reinterpret_octile)
    height, width = header
    rows = lines[4:]
    if len(rows) < height:
        raise InputError(f"expected {height} map rows, found {len(rows)}", path, len(lines) + 1)
    extra = [i for i, row in enumerate(rows[height:]) if row.strip()]
    if extra:
        raise InputError(f"unexpected text after the {height} map rows", path, 5 + height + extra[0])
    for y, row in enumerate(rows[:height]):  # every row's length before the grid is made: a header cannot
        if len(row) != width:  # ask for more memory than the rows it comes with
            kind = "short" if len(row) < width else "long"
            raise InputError(f"row {y} is too {kind}: {len(row)} characters, expected {width}", path, 5 + y)
    grid = np.zeros((height, width), dtype=bool)
    for y, row in enumerate(rows[:height]):
        lineno = 5 + y
        for x, ch in enumerate(row):
            if ch in BLOCKED_CHARS:
                grid[y, x] = True
            elif ch not in FREE_CHARS:
                raise InputError(f"unknown map character {ch!r} at column {x}", path, lineno)
    return HexMap(grid, name=Path(str(path)).name)


def _parse_header(lines: list[str], path: str | Path, reinterpret_octile: bool) -> tuple[int, int]:
    """Check the four header lines; returns (height, width)."""
    kind = lines[0].split() if lines else []
    if len(kind) != 2 or kind[0] != "type":  # not a map: echo nothing of the file
        raise InputError(f"bad header: the first line must be 'type {MAP_TYPE}' (is this a map file?)", path, 1)
    if len(lines) < 4:
        raise InputError("incomplete header: expected 'type', 'height', 'width' and 'map' lines", path, len(lines) + 1)
    if kind[1] == "octile" and not reinterpret_octile:
        raise InputError("this is a MovingAI 'type octile' map; pass --octile to read it as hex-odd-r", path, 1)
    if kind[1] not in (MAP_TYPE, "octile"):
        raise InputError(f"unsupported map type {kind[1][:40]!r} (expected {MAP_TYPE!r})", path, 1)
    height = _header_int(lines[1], "height", path, 2)
    width = _header_int(lines[2], "width", path, 3)
    if lines[3].strip() != "map":
        raise InputError(f"bad header: expected 'map', got {lines[3][:40]!r}", path, 4)
    return height, width


def _header_int(line: str, key: str, path: str | Path, lineno: int) -> int:
    parts = line.split()
    if len(parts) != 2 or parts[0] != key:
        raise InputError(f"bad header: expected '{key} N', got {line[:40]!r}", path, lineno)
    try:
        value = int(parts[1])
    except ValueError:
        raise InputError(f"bad header: {key} must be an integer, got {parts[1][:20]!r}", path, lineno) from None
    if value < 1:
        raise InputError(f"bad header: {key} must be positive, got {value}", path, lineno)
    return value


def read_map(path: str | Path, reinterpret_octile: bool = False) -> HexMap:
    """Read a ``.map`` file; raises :class:`InputError` naming the file, line and cause."""
    return parse_map(read_text_file(path, "map file"), Path(path), reinterpret_octile)


def format_map(hexmap: HexMap) -> str:
    """The ``.map`` text of a map ('.' free, '@' blocked)."""
    rows = ["".join("@" if b else "." for b in row) for row in hexmap.blocked]
    header = [f"type {MAP_TYPE}", f"height {hexmap.height}", f"width {hexmap.width}", "map"]
    return "\n".join(header + rows) + "\n"


def write_map(hexmap: HexMap, path: str | Path) -> None:
    """Write a ``.map`` file."""
    Path(path).write_text(format_map(hexmap), encoding="utf-8")
