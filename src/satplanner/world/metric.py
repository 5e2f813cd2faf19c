"""A hex map's metric frame: where its cells are in metres, kept in a side file beside the ``.map``.

The ``.map`` file stays a plain MovingAI map (its four-line header is what every MovingAI reader
expects), so the mapping lives in ``NAME.frame.yaml`` next to ``NAME.map``::

    # the centre of cell (x, y) in metres:
    #   X = origin[0] + cell_size * (x + 0.5 * (y % 2))
    #   Y = origin[1] - cell_size * y * sqrt(3) / 2
    map: hex.map
    frame_id: map
    cell_size: 0.25
    origin: [-9.875, 9.875]
    source: warehouse.yaml

``cell_size`` is the distance between neighbouring cell centres (one move), ``origin`` the centre of
cell (0, 0), the top-left cell. Columns grow toward +X (east) and rows toward −Y (south), so a map
drawn with row 0 at the top looks like the ROS map image it came from (ROS's frame: X right, Y up).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from satplanner.errors import InputError
from satplanner.world.flatyaml import load_flat_yaml, shown
from satplanner.world.hexgrid import SQRT3, Offset, points_to_cells

FRAME_SUFFIX = ".frame.yaml"

MIN_METRES = 1e-6
"""The smallest sensible size of a cell or a pixel (1 µm): below it a value is a mistake (``1e-9``)."""
MAX_METRES = 1e7
"""The largest sensible size and the farthest coordinate from the frame's zero (10,000 km). Beyond it a
value is a mistake (``1.0e+308``, ``.inf``), and the float arithmetic of cells stops being exact enough
to tell neighbouring cells apart."""
SIZES = "from 1 µm to 10,000 km"
COORDINATES = "within ±10,000 km"


def sensible_size(value: object) -> bool:
    """A real number of metres in ``[MIN_METRES, MAX_METRES]``."""
    return isinstance(value, int | float) and not isinstance(value, bool) and MIN_METRES <= value <= MAX_METRES


def sensible_coordinate(value: object) -> bool:
    """A real number of metres within ``MAX_METRES`` of zero (never inf or nan)."""
    return isinstance(value, int | float) and not isinstance(value, bool) and abs(value) <= MAX_METRES


@dataclass(frozen=True)
class MetricFrame:
    """Cell ↔ metres for one hex map (see the module docstring for the formula)."""

    cell_size: float = 1.0
    origin: tuple[float, float] = (0.0, 0.0)
    frame_id: str = "map"
    source: str = ""

    def __post_init__(self) -> None:
        if not sensible_size(self.cell_size):
            raise InputError(f"the cell size must be metres {SIZES}, got {shown(self.cell_size)}")
        if not all(sensible_coordinate(v) for v in self.origin):
            raise InputError(f"the origin must be metres {COORDINATES}, got {shown(self.origin)}")

    def to_metres(self, cells: Sequence[Offset]) -> npt.NDArray[np.float64]:
        """``(n, 2)`` metric centres ``(X, Y)`` of odd-r offset ``cells``."""
        c = np.asarray(cells, dtype=np.float64).reshape(-1, 2)
        x = self.origin[0] + self.cell_size * (c[:, 0] + 0.5 * (c[:, 1].astype(np.int64) & 1))
        y = self.origin[1] - self.cell_size * c[:, 1] * (SQRT3 / 2)
        out: npt.NDArray[np.float64] = np.stack([x, y], axis=1)
        return out

    def to_cells(self, points: npt.ArrayLike) -> npt.NDArray[np.int64]:
        """``(n, 2)`` odd-r offset cells containing the metric ``points`` (inverse of :meth:`to_metres`)."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        grid = np.stack([(p[:, 0] - self.origin[0]) / self.cell_size, (self.origin[1] - p[:, 1]) / self.cell_size], 1)
        return points_to_cells(grid)

    def to_text(self, map_name: str) -> str:
        """The side file's YAML text."""
        return (
            "# satplanner metric frame of a hex map: the centre of cell (x, y) in metres is\n"
            "#   X = origin[0] + cell_size * (x + 0.5 * (y % 2))\n"
            "#   Y = origin[1] - cell_size * y * sqrt(3) / 2\n"
            f"map: {map_name}\nframe_id: {self.frame_id}\ncell_size: {self.cell_size!r}\n"
            f"origin: [{self.origin[0]!r}, {self.origin[1]!r}]\n" + (f"source: {self.source}\n" if self.source else "")
        )


def frame_path(map_path: str | Path) -> Path:
    """The side file of ``map_path``: ``hex.map`` → ``hex.frame.yaml``."""
    p = Path(map_path)
    return p.with_name(p.stem + FRAME_SUFFIX)


def write_frame(frame: MetricFrame, map_path: str | Path) -> Path:
    """Write ``frame`` beside ``map_path``; returns the side file's path."""
    out = frame_path(map_path)
    out.write_text(frame.to_text(Path(map_path).name), encoding="utf-8")
    return out


def read_frame(path: str | Path) -> MetricFrame:
    """Read a ``.frame.yaml`` side file; errors name the file and the bad key."""
    data = load_flat_yaml(path, "frame file")
    origin, frame_id = data.get("origin", [0.0, 0.0]), data.get("frame_id", "map")
    if not (isinstance(origin, list) and len(origin) in (2, 3) and all(sensible_coordinate(v) for v in origin)):
        raise InputError(f"'origin' must be [x, y] in metres {COORDINATES}, got {shown(origin)}", path)
    if not isinstance(frame_id, str):
        raise InputError(f"'frame_id' must be a name, got {shown(frame_id)}", path)
    try:
        return MetricFrame(data.get("cell_size", 1.0), (float(origin[0]), float(origin[1])), frame_id)
    except InputError as exc:
        raise InputError(exc.cause, path) from None


def frame_for_map(map_path: str | Path | None) -> MetricFrame:
    """The frame of ``map_path`` from its side file; one metre per cell at the origin when it has none."""
    if map_path is None or not frame_path(map_path).exists():
        return MetricFrame()
    return read_frame(frame_path(map_path))
