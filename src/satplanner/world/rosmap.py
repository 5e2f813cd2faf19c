"""ROS ``map_server`` occupancy grids (``map.yaml`` + image) read and turned into hex maps in metres.

The YAML keys are map_server's (ROS 1 and Nav2 alike): ``image`` (relative to the YAML file),
``resolution`` (metres per pixel), ``origin`` ``[x, y, yaw]`` (the lower-left pixel's corner in the
map frame), ``occupied_thresh``, ``free_thresh``, ``negate`` and ``mode`` (``trinary``, the default,
``scale`` or ``raw``). Each pixel becomes an occupancy the way map_server computes it: with
``p = (255 - v) / 255`` (``v / 255`` when negated), ``p > occupied_thresh`` is occupied (100),
``p < free_thresh`` free (0), and in between unknown (−1, trinary) or a scaled 1–99 (scale); in
``raw`` mode the pixel value is the occupancy (0–100, anything else unknown).

A hex cell of the chosen size is blocked when any pixel inside it (or the pixel under its centre)
is occupied — the map's own thresholds decide, so a robot never plans through a wall pixel — and,
by default, when any is unknown or in between (``unknown="free"`` treats those as free instead).

The yaml is read without trusting it (:mod:`satplanner.world.flatyaml`: no aliases, no deep nesting),
every value is checked for its kind before it is converted, lengths must be sensible (from
:data:`~satplanner.world.metric.MIN_METRES` to :data:`~satplanner.world.metric.MAX_METRES`), and the
image is read with Pillow within its decompression-bomb limit (:mod:`satplanner.world.mapimage`).
The hex map's size is checked before it is made: it must fit a ``.map`` file the map reader accepts.
Pixels are handled in blocks, so memory stays bounded by the image and the hex map themselves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from satplanner.errors import MAX_TEXT_BYTES, InputError
from satplanner.world.flatyaml import load_flat_yaml, shown
from satplanner.world.hexgrid import SQRT3
from satplanner.world.hexmap import HexMap
from satplanner.world.mapimage import read_grey
from satplanner.world.metric import COORDINATES, SIZES, MetricFrame, sensible_coordinate, sensible_size

OCCUPIED, FREE, UNKNOWN = 100, 0, -1
MODES = ("trinary", "scale", "raw")
UNKNOWN_POLICIES = ("blocked", "free")
BLOCK = 1 << 20
"""Pixels (or hex cells) handled at once: the arrays of one block take tens of MB, whatever the map's size."""


@dataclass(frozen=True)
class OccupancyGrid:
    """A map_server map: ``data[row, col]`` occupancy (0–100, −1 unknown), row 0 at the image's top."""

    data: npt.NDArray[np.int8]
    resolution: float
    origin: tuple[float, float]
    """Map-frame metres of the lower-left corner of the lower-left pixel."""
    source: str = ""


def read_ros_map(yaml_path: str | Path) -> OccupancyGrid:
    """Read a map_server ``map.yaml`` and its image into an :class:`OccupancyGrid`."""
    path = Path(yaml_path)
    data = load_flat_yaml(path, "map yaml")
    if "image" not in data:
        raise InputError("a map_server yaml needs 'image', 'resolution' and 'origin'", path)
    image = data["image"]
    if not isinstance(image, str) or not image or "\0" in image:
        raise InputError(f"'image' must be a file name, got {shown(image)}", path)
    resolution = _number(data, "resolution", path)
    if not sensible_size(resolution):
        raise InputError(f"'resolution' must be metres per pixel {SIZES}, got {resolution:g}", path)
    origin = _origin(data.get("origin"), path)
    occupied_thresh = _number(data, "occupied_thresh", path, 0.65)
    free_thresh = _number(data, "free_thresh", path, 0.196)
    if not 0 <= free_thresh < occupied_thresh <= 1:
        raise InputError(f"need 0 <= free_thresh < occupied_thresh <= 1, got {free_thresh}, {occupied_thresh}", path)
    negate = data.get("negate", 0)
    if isinstance(negate, float) or negate not in (0, 1):
        raise InputError(f"'negate' must be 0 or 1, got {shown(negate)}", path)
    mode = data.get("mode", "trinary")
    if mode not in MODES:
        raise InputError(f"unknown mode {shown(mode)} (map_server's modes: {', '.join(MODES)})", path)
    pixels = read_grey(path.parent / image)
    rows, cols = pixels.shape
    for corner, extent in ((origin[0], cols * resolution), (origin[1], rows * resolution)):
        if not sensible_coordinate(corner + extent):
            reach = f"{cols}x{rows} pixels of {resolution:g} m reach beyond"
            raise InputError(f"the map must lie {COORDINATES}: {reach}", path)
    occupancy = np.concatenate(
        [occupancy_of(pixels[r], mode, occupied_thresh, free_thresh, bool(negate)) for r in _row_blocks(rows, cols)]
    )
    return OccupancyGrid(occupancy, resolution, origin, path.name)


def _number(data: dict[Any, Any], key: str, path: Path, default: float | None = None) -> float:
    """``data[key]`` as a float: a finite real number (a bool, text, a list or an overflowing int is refused)."""
    value = data.get(key, default)
    if isinstance(value, int | float) and not isinstance(value, bool):
        try:
            if math.isfinite(value):
                return float(value)
        except OverflowError:  # an int too large for a float
            pass
    raise InputError(f"'{key}' must be a finite number, got {shown(value)}", path)


def _origin(origin: Any, path: Path) -> tuple[float, float]:
    """map_server's ``origin`` ``[x, y, yaw]``: sensible metres and no rotation."""
    if not (isinstance(origin, list) and len(origin) == 3):
        raise InputError(f"'origin' must be [x, y, yaw], got {shown(origin)}", path)
    x, y, yaw = (_number({"origin": v}, "origin", path) for v in origin)
    if not (sensible_coordinate(x) and sensible_coordinate(y)):
        raise InputError(f"'origin' must be metres {COORDINATES}, got [{x:g}, {y:g}]", path)
    if yaw != 0:
        raise InputError(f"a rotated map (origin yaw {yaw:g}) is not supported: hex rows follow image rows", path)
    return x, y


def _row_blocks(rows: int, cols: int) -> list[slice]:
    """Consecutive row ranges of a ``rows`` x ``cols`` array, about :data:`BLOCK` items each."""
    step = max(1, BLOCK // max(1, cols))
    return [slice(r, min(r + step, rows)) for r in range(0, rows, step)]


def occupancy_of(
    pixels: npt.NDArray[np.integer[Any]], mode: str, occupied_thresh: float, free_thresh: float, negate: bool
) -> npt.NDArray[np.int8]:
    """map_server's pixel → occupancy rule (see the module docstring)."""
    if mode == "raw":
        raw = np.where((pixels >= 0) & (pixels <= 100), pixels, UNKNOWN)
        return raw.astype(np.int8)
    p = (pixels if negate else 255 - pixels) / 255.0
    between = UNKNOWN if mode == "trinary" else np.rint(99 * (p - free_thresh) / (occupied_thresh - free_thresh))
    out = np.where(p > occupied_thresh, OCCUPIED, np.where(p < free_thresh, FREE, between))
    return out.astype(np.int8)


def hex_from_occupancy(grid: OccupancyGrid, cell_size: float, unknown: str = "blocked") -> tuple[HexMap, MetricFrame]:
    """The hex map of cells ``cell_size`` metres apart covering ``grid``, and its metric frame."""
    if unknown not in UNKNOWN_POLICIES:
        raise InputError(f"unknown-cell policy must be one of {', '.join(UNKNOWN_POLICIES)}, got {unknown!r}")
    rows, cols = grid.data.shape
    extent_x, extent_y = cols * grid.resolution, rows * grid.resolution
    frame = MetricFrame(
        cell_size, (grid.origin[0] + cell_size / 2, grid.origin[1] + extent_y - cell_size / 2), source=grid.source
    )
    width = max(1, math.ceil(extent_x / cell_size))
    height = max(1, math.floor(max(0.0, extent_y - cell_size) / (cell_size * SQRT3 / 2)) + 1)
    if (width + 1) * height > MAX_TEXT_BYTES:
        raise InputError(
            f"cells of {cell_size:g} m make a {width}x{height} hex map, larger than a .map file holds "
            f"({MAX_TEXT_BYTES // (1024 * 1024)} MB): choose a larger cell size"
        )
    bad = grid.data == OCCUPIED
    if unknown == "blocked":
        bad |= grid.data != FREE
    blocked = np.zeros((height, width), dtype=bool)
    for block in _row_blocks(rows, cols):  # every bad pixel votes for the cell under its centre ...
        r, c = np.nonzero(bad[block])
        xs = grid.origin[0] + (c + 0.5) * grid.resolution
        ys = grid.origin[1] + (rows - (r + block.start) - 0.5) * grid.resolution
        cells = frame.to_cells(np.stack([xs, ys], axis=1))
        on = (cells[:, 0] >= 0) & (cells[:, 0] < width) & (cells[:, 1] >= 0) & (cells[:, 1] < height)
        blocked[cells[on, 1], cells[on, 0]] = True
    for block in _row_blocks(height, width):  # ... and every cell reads the pixel under its own centre
        blocked[block] |= _centre_bad(grid, frame, bad, block, width, unknown == "blocked")
    return HexMap(blocked, name=grid.source), frame


def _centre_bad(
    grid: OccupancyGrid, frame: MetricFrame, bad: npt.NDArray[np.bool_], block: slice, width: int, outside: bool
) -> npt.NDArray[np.bool_]:
    """Whether the pixel under each centre of hex rows ``block`` is bad (``outside`` off the image)."""
    rows, cols = bad.shape
    hy, hx = np.mgrid[block, 0:width]
    centres = frame.to_metres(np.stack([hx.ravel(), hy.ravel()], axis=1))
    pc = np.floor((centres[:, 0] - grid.origin[0]) / grid.resolution).astype(np.int64)
    pr = rows - 1 - np.floor((centres[:, 1] - grid.origin[1]) / grid.resolution).astype(np.int64)
    inside = (pc >= 0) & (pc < cols) & (pr >= 0) & (pr < rows)
    centre_bad = np.full(centres.shape[0], outside)
    centre_bad[inside] = bad[pr[inside], pc[inside]]
    return centre_bad.reshape(-1, width)
