"""Hostile ROS maps given to ``satplanner map import``: special files as the image, values that overflow or
explode, YAML alias bombs and nesting, and origins that are not finite or not sensible.

Each is refused with one line naming the cause (exit 2) in bounded time, and no map is written.
"""

from __future__ import annotations

import os
from pathlib import Path

from fault_cli import assert_one_line_error, satplanner
from fault_table import record
from PIL import Image

PGM = "P2\n2 2\n255\n0 255\n255 0\n"


def ros_map(folder: Path, name: str = "map", image: str = "map.pgm", **keys: str) -> Path:
    """``folder/NAME.yaml`` naming ``image``; ``keys`` replace or add lines (values as YAML text)."""
    fields = {"image": f'"{image}"', "resolution": "0.5", "origin": "[0, 0, 0]", **keys}
    path = folder / f"{name}.yaml"
    path.write_text("".join(f"{k}: {v}\n" for k, v in fields.items()))
    return path


def import_refused(yaml: Path, cause: str, *options: str) -> None:
    """``map import YAML`` exits 2 with one line naming ``cause`` and writes no map."""
    out = yaml.with_suffix(".map")
    args = options or ("--cell-size", "0.5")
    assert_one_line_error(satplanner("map", "import", str(yaml), "--out", str(out), *args), cause)
    assert not out.exists()


def test_an_image_that_is_a_fifo_a_device_a_folder_or_huge_is_refused_unread(tmp_path: Path) -> None:
    os.mkfifo(tmp_path / "fifo.pgm")
    (tmp_path / "zero.pgm").symlink_to("/dev/zero")
    (tmp_path / "dir.pgm").mkdir()
    with (tmp_path / "big.pgm").open("wb") as f:
        f.truncate(65 * 1024 * 1024)  # sparse: 65 MB of nothing
    cases = [("zero.pgm", "not a regular file"), ("fifo.pgm", "not a regular file"),
             ("dir.pgm", "not a regular file"), ("big.pgm", "too large (over 64 MB)")]  # fmt: skip
    for image, cause in cases:  # without the checks the FIFO hangs until the timeout, /dev/zero never ends
        import_refused(ros_map(tmp_path, image.removesuffix(".pgm"), image), cause)
    record("import-special-image", len(cases), "refused with one line, exit 2; nothing read (64 MB bound), no map")


def test_values_that_overflow_recurse_or_explode_are_refused(tmp_path: Path) -> None:
    (tmp_path / "map.pgm").write_text(PGM)
    (tmp_path / "wide.pgm").write_text("P2\n2 2\n255\n99999999999999999999999 255\n255 0\n")
    Image.new("1", (20000, 10000), 1).save(tmp_path / "bomb.png", optimize=True)  # 200 M pixels in a small file
    Image.new("1", (10000, 10000), 1).save(tmp_path / "warn.png", optimize=True)  # where Pillow only warns
    assert (tmp_path / "bomb.png").stat().st_size < 100_000
    cases = [
        (ros_map(tmp_path, "deep", mode="[" * 5000 + "]" * 5000), "nested deeper than 2 levels", ()),
        (ros_map(tmp_path, "pixel", "wide.pgm"), "cannot decode the map image", ()),
        (ros_map(tmp_path, "huge", resolution="1.0e+308"), "'resolution' must be metres per pixel from 1 µm", ()),
        (ros_map(tmp_path, "mega", resolution="1000000.0"), "larger than a .map file holds", ()),
        (ros_map(tmp_path, "fine"), "bad --cell-size 1e-09", ("--cell-size", "1e-9")),
        (ros_map(tmp_path, "nul", "a\\0.pgm"), "'image' must be a file name", ()),
        (ros_map(tmp_path, "png", "bomb.png"), "decompression-bomb limit", ()),
        (ros_map(tmp_path, "warn", "warn.png"), "decompression-bomb limit", ()),
        (ros_map(tmp_path, "digits", resolution="9" * 5000), "not YAML", ()),
    ]
    for yaml, cause, options in cases:
        import_refused(yaml, cause, *options)
    record("import-hostile-values", len(cases), "refused with one line each, exit 2 (no RecursionError, "
           "OverflowError, MemoryError, DecompressionBombError); no map")  # fmt: skip


def test_a_yaml_alias_bomb_is_refused_before_anything_is_built(tmp_path: Path) -> None:
    (tmp_path / "map.pgm").write_text(PGM)
    levels = ["a0: &a0 [x, x, x, x, x, x, x, x, x]"]
    levels += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]" for i in range(1, 10)]
    bomb = ros_map(tmp_path, "bomb", mode="*a9")
    bomb.write_text("\n".join(levels) + "\n" + bomb.read_text())  # 9 levels x 9 aliases: 9^10 values
    one_alias = ros_map(tmp_path, "alias", mode="*m")
    one_alias.write_text("m: &m trinary\n" + one_alias.read_text())
    for yaml in (one_alias, bomb):
        import_refused(yaml, "YAML aliases (*name) are not accepted")
    record("import-alias-bomb", 2, "refused from the event stream, before a value is built: one line, exit 2")


def test_origins_that_are_not_finite_or_not_sensible_are_refused(tmp_path: Path) -> None:
    (tmp_path / "map.pgm").write_text(PGM)
    cases = [
        (ros_map(tmp_path, "inf", origin="[.inf, 0, 0]"), "'origin' must be a finite number"),
        (ros_map(tmp_path, "nan", origin="[0, .nan, 0]"), "'origin' must be a finite number"),
        (ros_map(tmp_path, "far", origin="[1.0e+300, 0, 0]"), "'origin' must be metres within ±10,000 km"),
        (ros_map(tmp_path, "edge", origin="[9999999, 0, 0]", resolution="10"), "the map must lie within ±10,000 km"),
    ]
    for yaml, cause in cases:
        import_refused(yaml, cause)
    frame = tmp_path / "hex.frame.yaml"  # a frame side file read back for an export: the same rule
    (tmp_path / "hex.map").write_text("type hex-odd-r\nheight 1\nwidth 2\nmap\n..\n")
    frame.write_text("cell_size: 1\norigin: [.inf, 0]\n")
    out = satplanner("path", "export", "--path", "0,0;1,0", "--map", str(tmp_path / "hex.map"), "--out",
                     str(tmp_path / "p.csv"))  # fmt: skip
    assert_one_line_error(out, "'origin' must be [x, y] in metres within ±10,000 km")
    assert not (tmp_path / "p.csv").exists()
    record("import-origin", len(cases) + 1, "refused with one line, exit 2 (it was a 100%-blocked map); no file")
