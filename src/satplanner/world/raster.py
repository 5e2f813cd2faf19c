"""A hex map as a numpy RGB image: one colour per cell, pointy-top hexagons, no plotting library.

Drawing a frame with matplotlib costs tens of milliseconds; a Gymnasium ``rgb_array`` frame is
requested every step, so it is a raster instead. :class:`HexRaster` works out once, for every
pixel, which cell's hexagon it lies in (the inverse of :func:`~satplanner.world.hexgrid.center`,
vectorised by :func:`~satplanner.world.hexgrid.points_to_cells`); a frame is then one ``np.take`` of
a per-cell colour array (outlines and background are two more palette entries), about 0.3 ms on a 24×24
map at 12 pixels a cell (``benchmarks/env_step_cost.py``; boolean-mask painting the outlines after a
fancy-index gather took six times as long).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from satplanner.world.hexgrid import SQRT3, points_to_cells

BACKGROUND = np.array([255, 255, 255], dtype=np.uint8)
OUTLINE = np.array([170, 170, 170], dtype=np.uint8)


class HexRaster:
    """Pixel-to-cell lookup for a ``width`` × ``height`` odd-r map drawn at ``scale`` pixels per cell step."""

    def __init__(self, width: int, height: int, scale: int = 12) -> None:
        if scale < 2:
            raise ValueError(f"scale must be at least 2 pixels, got {scale}")
        self.width, self.height, self.scale = width, height, scale
        # Cell centres run from (0, 0) to (width - 0.5, (height - 1) * sqrt3/2); one half-cell of margin.
        px_w = int(np.ceil((width + 0.5) * scale))
        px_h = int(np.ceil(((height - 1) * SQRT3 / 2 + 2 / SQRT3) * scale))
        ys, xs = np.mgrid[0:px_h, 0:px_w]
        points = np.stack([(xs + 0.5) / scale - 0.5, (ys + 0.5) / scale - 1 / SQRT3], axis=-1)
        cells = points_to_cells(points.reshape(-1, 2))
        inside = (cells[:, 0] >= 0) & (cells[:, 0] < width) & (cells[:, 1] >= 0) & (cells[:, 1] < height)
        index = np.where(inside, cells[:, 1] * width + cells[:, 0], width * height)
        self.index: npt.NDArray[np.int64] = index.reshape(px_h, px_w)
        """Flat cell index per pixel; ``width * height`` (the background slot) outside the map."""
        edge = np.zeros(self.index.shape, dtype=bool)
        edge[:, 1:] |= self.index[:, 1:] != self.index[:, :-1]
        edge[1:, :] |= self.index[1:, :] != self.index[:-1, :]
        self.edge: npt.NDArray[np.bool_] = edge
        """Pixels on a hexagon's outline, drawn in :data:`OUTLINE`."""
        self.lookup: npt.NDArray[np.int64] = np.where(edge, width * height + 1, self.index)
        """Palette slot per pixel: its cell's, the background's (``width * height``) or the outline's (one more)."""

    @property
    def shape(self) -> tuple[int, int]:
        """Image ``(rows, columns)`` in pixels."""
        return int(self.index.shape[0]), int(self.index.shape[1])

    def draw(self, colors: npt.NDArray[np.uint8]) -> npt.NDArray[np.uint8]:
        """The ``(rows, columns, 3)`` uint8 image of per-cell ``colors`` (shape ``(height, width, 3)``)."""
        if colors.shape != (self.height, self.width, 3):
            raise ValueError(f"colors must have shape {(self.height, self.width, 3)}, got {colors.shape}")
        palette = np.concatenate([colors.reshape(-1, 3).astype(np.uint8), BACKGROUND[None], OUTLINE[None]], axis=0)
        image: npt.NDArray[np.uint8] = np.take(palette, self.lookup, axis=0)
        return image
