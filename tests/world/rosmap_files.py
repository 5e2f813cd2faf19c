"""A ROS map_server map written for tests: a binary PGM and its map.yaml."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def write_ros_map(folder: Path, pixels: np.ndarray, **keys: object) -> Path:
    """A map_server map: ``map.pgm`` (binary, with a comment) and ``map.yaml``."""
    h, w = pixels.shape
    (folder / "map.pgm").write_bytes(
        b"P5\n# CREATOR: map_saver\n%d %d\n255\n" % (w, h) + pixels.astype(np.uint8).tobytes()
    )
    fields = {"image": "map.pgm", "resolution": 0.05, "origin": [-1.5, -1.0, 0.0], **keys}
    text = "".join(f"{k}: {v}\n" for k, v in fields.items())
    (folder / "map.yaml").write_text(text)
    return folder / "map.yaml"
