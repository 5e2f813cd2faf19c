"""What a figure test checks beyond "the file is big": a real image with content, and the right words."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def assert_real_figure(path: Path, words: tuple[str, ...] = (), min_size: tuple[int, int] = (300, 200)) -> None:
    """``path`` is a PNG of at least ``min_size`` pixels that is not one flat colour, or an SVG naming ``words``.

    For an SVG every one of ``words`` (legend entries, axis labels, titles) must appear in its text.
    """
    if path.suffix == ".svg":
        text = path.read_text(encoding="utf-8")
        assert text.lstrip().startswith("<?xml") and "<svg" in text, path
        missing = [w for w in words if w not in text]
        assert not missing, f"{path.name} lacks {missing}"
        return
    import matplotlib.image as mpimg

    pixels = np.asarray(mpimg.imread(path))
    height, width = pixels.shape[:2]
    assert width >= min_size[0] and height >= min_size[1], (path.name, width, height)
    rgb = pixels[..., :3].reshape(-1, 3)
    assert len(np.unique(np.round(rgb * 255).astype(int), axis=0)) >= 8, f"{path.name} is nearly blank"
