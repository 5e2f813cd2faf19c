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

Images: PGM (P5 binary and P2 text, 8 or 16 bit, the format map_saver writes) is parsed here with
numpy — the format is a short text header and a raw array, not worth a dependency; other formats
(PNG, ...) are read with Pillow when it is installed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from satplanner.errors import InputError, read_text_file
from satplanner.world.hexgrid import SQRT3
from satplanner.world.hexmap import HexMap
from satplanner.world.metric import MetricFrame

OCCUPIED, FREE, UNKNOWN = 100, 0, -1
MODES = ("trinary", "scale", "raw")
UNKNOWN_POLICIES = ("blocked", "free")


@dataclass(frozen=True)
class OccupancyGrid:
    """A map_server map: ``data[row, col]`` occupancy (0–100, −1 unknown), row 0 at the image's top."""

    data: npt.NDArray[np.int8]
    resolution: float
    origin: tuple[float, float]
    """Map-frame metres of the lower-left corner of the lower-left pixel."""
    source: str = ""


def read_pgm(path: Path) -> npt.NDArray[np.int64]:
    """Pixel values of a binary (P5) or text (P2) PGM image, scaled to 0–255, row 0 at the top."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot read the map image: {exc.strerror}", path) from None
    fields: list[bytes] = []
    pos = 0
    while len(fields) < 4:  # magic, width, height, maxval; '#' starts a comment up to the line's end
        while pos < len(raw) and raw[pos : pos + 1].isspace():
            pos += 1
        if raw[pos : pos + 1] == b"#":
            pos = raw.find(b"\n", pos) + 1 or len(raw)
            continue
        end = pos
        while end < len(raw) and not raw[end : end + 1].isspace():
            end += 1
        if end == pos:
            raise InputError("truncated PGM header", path)
        fields.append(raw[pos:end])
        pos = end
    magic = fields[0]
    if magic not in (b"P5", b"P2"):
        raise InputError(f"not a PGM image (magic {magic.decode(errors='replace')!r}, expected P5 or P2)", path)
    try:
        width, height, maxval = (int(f) for f in fields[1:])
    except ValueError:
        raise InputError("bad PGM header: width, height and maxval must be integers", path) from None
    if width < 1 or height < 1 or not 0 < maxval < 65536:
        raise InputError(f"bad PGM header: {width}x{height}, maxval {maxval}", path)
    if magic == b"P5":
        dtype = np.dtype(np.uint8) if maxval < 256 else np.dtype(">u2")
        body = raw[pos + 1 : pos + 1 + width * height * dtype.itemsize]  # one whitespace byte ends the header
        if len(body) < width * height * dtype.itemsize:
            raise InputError(f"PGM data too short for {width}x{height} pixels", path)
        values = np.frombuffer(body, dtype=dtype).astype(np.int64)
    else:
        try:
            values = np.array(raw[pos:].split(), dtype=np.int64)
        except ValueError:
            raise InputError("P2 PGM data must be integers", path) from None
        if values.size < width * height:
            raise InputError(f"PGM data too short for {width}x{height} pixels", path)
        values = values[: width * height]
    scaled: npt.NDArray[np.int64] = (values.reshape(height, width) * 255 + maxval // 2) // maxval
    return scaled


def _read_image(path: Path) -> npt.NDArray[np.int64]:
    """Grey values 0–255 of the map image (channels averaged, as map_server does)."""
    if path.suffix.lower() == ".pgm":
        return read_pgm(path)
    try:
        from PIL import Image
    except ImportError:
        raise InputError(f"reading {path.suffix} map images needs Pillow (pip install pillow)", path) from None
    try:
        with Image.open(path) as image:
            pixels = np.asarray(image.convert("RGB"), dtype=np.int64)
    except OSError as exc:
        raise InputError(f"cannot read the map image: {exc}", path) from None
    grey: npt.NDArray[np.int64] = pixels.mean(axis=2).round().astype(np.int64)
    return grey


def _number(data: dict[str, Any], key: str, path: Path, default: float | None = None) -> float:
    value = data.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InputError(f"'{key}' must be a number, got {value!r}", path)
    return float(value)


def read_ros_map(yaml_path: str | Path) -> OccupancyGrid:
    """Read a map_server ``map.yaml`` and its image into an :class:`OccupancyGrid`."""
    import yaml  # a dependency only this reader and the metric frame need; imported when used

    path = Path(yaml_path)
    try:
        data = yaml.safe_load(read_text_file(path, "map yaml"))
    except yaml.YAMLError as exc:
        raise InputError(f"not YAML: {exc}", path) from None
    if not isinstance(data, dict) or "image" not in data:
        raise InputError("a map_server yaml needs 'image', 'resolution' and 'origin'", path)
    resolution = _number(data, "resolution", path)
    if resolution <= 0:
        raise InputError(f"'resolution' must be positive, got {resolution}", path)
    origin = data.get("origin")
    if not (isinstance(origin, list) and len(origin) == 3 and all(isinstance(v, int | float) for v in origin)):
        raise InputError(f"'origin' must be [x, y, yaw], got {origin!r}", path)
    if origin[2] != 0:
        raise InputError(f"a rotated map (origin yaw {origin[2]}) is not supported: hex rows follow image rows", path)
    occupied_thresh = _number(data, "occupied_thresh", path, 0.65)
    free_thresh = _number(data, "free_thresh", path, 0.196)
    if not 0 <= free_thresh < occupied_thresh <= 1:
        raise InputError(f"need 0 <= free_thresh < occupied_thresh <= 1, got {free_thresh}, {occupied_thresh}", path)
    negate = data.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise InputError(f"'negate' must be 0 or 1, got {negate!r}", path)
    mode = str(data.get("mode", "trinary"))
    if mode not in MODES:
        raise InputError(f"unknown mode {mode!r} (map_server's modes: {', '.join(MODES)})", path)
    pixels = _read_image(path.parent / str(data["image"]))
    occupancy = occupancy_of(pixels, mode, occupied_thresh, free_thresh, bool(negate))
    return OccupancyGrid(occupancy, resolution, (float(origin[0]), float(origin[1])), path.name)


def occupancy_of(
    pixels: npt.NDArray[np.int64], mode: str, occupied_thresh: float, free_thresh: float, negate: bool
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
    bad = grid.data == OCCUPIED
    if unknown == "blocked":
        bad |= grid.data != FREE
    # Every pixel votes for the cell under its centre ...
    r, c = np.mgrid[0:rows, 0:cols]
    xs = grid.origin[0] + (c + 0.5) * grid.resolution
    ys = grid.origin[1] + (rows - r - 0.5) * grid.resolution
    cells = frame.to_cells(np.stack([xs.ravel(), ys.ravel()], axis=1))
    blocked = np.zeros((height, width), dtype=bool)
    on = (cells[:, 0] >= 0) & (cells[:, 0] < width) & (cells[:, 1] >= 0) & (cells[:, 1] < height)
    hits = cells[on & bad.ravel()]
    blocked[hits[:, 1], hits[:, 0]] = True
    # ... and every cell reads the pixel under its own centre (cells smaller than a pixel get none).
    hy, hx = np.mgrid[0:height, 0:width]
    centres = frame.to_metres(np.stack([hx.ravel(), hy.ravel()], axis=1))
    pc = np.floor((centres[:, 0] - grid.origin[0]) / grid.resolution).astype(np.int64)
    pr = rows - 1 - np.floor((centres[:, 1] - grid.origin[1]) / grid.resolution).astype(np.int64)
    inside = (pc >= 0) & (pc < cols) & (pr >= 0) & (pr < rows)
    centre_bad = np.full(centres.shape[0], unknown == "blocked")
    centre_bad[inside] = bad[pr[inside], pc[inside]]
    blocked |= centre_bad.reshape(height, width)
    return HexMap(blocked, name=grid.source), frame
