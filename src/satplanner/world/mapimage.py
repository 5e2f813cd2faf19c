"""The image of a ROS map read as grey values 0–255 with Pillow, bounded in bytes and in pixels.

map_server reads any image SDL_image can; these are the formats ROS maps come in that Pillow reads:
PGM (map_saver's format: binary P5 or text P2, 8 or 16 bit) and the other netpbm images, PNG, BMP,
GIF and JPEG. The file is read like every input (a regular file, at most 64 MB), and Pillow's
decompression-bomb limit holds: an image of more than ``PIL.Image.MAX_IMAGE_PIXELS`` pixels (about
89 million; Pillow itself only warns below twice that) is refused from its header, before it is
decoded. Colour channels are averaged as map_server does (alpha left out); 16-bit grey is scaled to 0–255.
"""

from __future__ import annotations

import io
import struct
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from satplanner.errors import InputError, first_words, read_file_bytes

if TYPE_CHECKING:
    from PIL import Image

FORMATS = ("PPM", "PNG", "BMP", "GIF", "JPEG")
"""Pillow's names of the formats read (``PPM`` covers PGM and the other netpbm images)."""

DECODE_ERRORS = (OSError, ValueError, SyntaxError, EOFError, struct.error)
"""What Pillow raises on a malformed image (a bad header, truncated data, a token too long)."""

WIDE_GREY = ("I", "I;16", "I;16B", "I;16L", "I;16N")
"""Pillow's modes of 16-bit grey (a PGM with maxval over 255 or a 16-bit PNG), values 0–65535."""


def read_grey(path: Path) -> npt.NDArray[np.uint8]:
    """Grey values 0–255 of the map image, row 0 at the top; a bad or oversized image is an :class:`InputError`."""
    from PIL import Image, UnidentifiedImageError

    data = read_file_bytes(path, "map image")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            with Image.open(io.BytesIO(data), formats=FORMATS) as image:
                image.load()
                return _grey(image)
    except (Image.DecompressionBombError, Image.DecompressionBombWarning):
        limit = f"{Image.MAX_IMAGE_PIXELS:,}"
        raise InputError(f"the map image has over {limit} pixels (Pillow's decompression-bomb limit)", path) from None
    except UnidentifiedImageError:
        raise InputError("not a map image (expected PGM, PNG, BMP, GIF or JPEG)", path) from None
    except DECODE_ERRORS as exc:
        raise InputError(f"cannot decode the map image: {first_words(exc)}", path) from None


def _grey(image: Image.Image) -> npt.NDArray[np.uint8]:
    """The decoded image as 8-bit grey: 16-bit scaled down with rounding, colour channels averaged; ValueError on
    floating-point pixels."""
    if image.mode == "L":
        return np.asarray(image, dtype=np.uint8)
    if image.mode == "F":  # a PFM: real numbers, not grey levels map_server could have read
        raise ValueError("floating-point pixels (PFM) are not grey levels")
    if image.mode in WIDE_GREY:
        wide = np.clip(np.asarray(image), 0, 65535).astype(np.uint32)
        scaled: npt.NDArray[np.uint8] = ((wide * 255 + 32767) // 65535).astype(np.uint8)
        return scaled
    total = np.asarray(image.convert("RGB"), dtype=np.uint8).sum(axis=2, dtype=np.uint16)
    mean: npt.NDArray[np.uint8] = ((total + 1) // 3).astype(np.uint8)  # rounded: a third is never half-way
    return mean
