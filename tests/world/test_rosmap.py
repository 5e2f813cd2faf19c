"""ROS map_server maps in: images read with Pillow, map_server's occupancy rule per mode, and the hex map in metres."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image
from rosmap_files import write_ros_map

from satplanner.errors import InputError
from satplanner.world import rosmap
from satplanner.world.metric import MetricFrame, frame_for_map, frame_path, read_frame, write_frame
from satplanner.world.rosmap import (
    FREE,
    OCCUPIED,
    UNKNOWN,
    OccupancyGrid,
    hex_from_occupancy,
    occupancy_of,
    read_ros_map,
)


def test_trinary_scale_and_raw_modes_follow_map_server(tmp_path: Path) -> None:
    pixels = np.array([[0, 100, 205, 254]])  # dark = occupied, light = free
    yaml = write_ros_map(tmp_path, pixels)
    assert read_ros_map(yaml).data.tolist() == [[OCCUPIED, UNKNOWN, UNKNOWN, FREE]]
    # p = (255 - v) / 255: 100 -> 0.61 (between the thresholds), 205 -> 0.196.. (just above free_thresh)
    scaled = occupancy_of(pixels, "scale", 0.65, 0.196, negate=False)
    assert scaled[0, 0] == OCCUPIED and scaled[0, 3] == FREE and 0 < scaled[0, 1] < 100 and scaled[0, 2] == 0
    negated = read_ros_map(write_ros_map(tmp_path, pixels, negate=1)).data.tolist()
    assert negated == [[FREE, UNKNOWN, OCCUPIED, OCCUPIED]]  # p = v / 255: 0.39 between, 0.80 occupied
    raw = occupancy_of(np.array([[0, 42, 100, 255]]), "raw", 0.65, 0.196, negate=False)
    assert raw.tolist() == [[0, 42, 100, UNKNOWN]]


def test_text_pgm_and_16_bit_pgm_read_like_the_binary_one(tmp_path: Path) -> None:
    (tmp_path / "a.pgm").write_text("P2\n3 1\n15\n0 15 8\n")
    (tmp_path / "a.yaml").write_text("image: a.pgm\nresolution: 1\norigin: [0, 0, 0]\n")
    assert read_ros_map(tmp_path / "a.yaml").data.tolist() == [[OCCUPIED, FREE, UNKNOWN]]
    (tmp_path / "b.pgm").write_bytes(b"P5 2 1 65535\n" + np.array([0, 65535], dtype=">u2").tobytes())
    (tmp_path / "b.yaml").write_text("image: b.pgm\nresolution: 1\norigin: [0, 0, 0]\n")
    assert read_ros_map(tmp_path / "b.yaml").data.tolist() == [[OCCUPIED, FREE]]


@pytest.mark.parametrize(
    ("yaml", "message"),
    [
        ("image: map.pgm\nresolution: -1\norigin: [0, 0, 0]\n", "'resolution' must be metres per pixel from 1 µm"),
        ("image: map.pgm\nresolution: 0.1\norigin: [0, 0]\n", "'origin' must be [x, y, yaw]"),
        ("image: map.pgm\nresolution: 0.1\norigin: [0, 0, 0.5]\n", "rotated map"),
        ("image: map.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nmode: fancy\n", "unknown mode 'fancy'"),
        ("image: map.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nfree_thresh: 0.9\n", "free_thresh < occupied_thresh"),
        ("image: gone.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n", "map image not found"),
        ("resolution: 0.1\n", "needs 'image'"),
    ],
)
def test_bad_map_yaml_names_the_cause(tmp_path: Path, yaml: str, message: str) -> None:
    write_ros_map(tmp_path, np.zeros((2, 2)))
    (tmp_path / "map.yaml").write_text(yaml)
    with pytest.raises(InputError, match=message.replace("[", r"\[").replace("]", r"\]")):
        read_ros_map(tmp_path / "map.yaml")


def test_a_bad_image_is_refused_and_a_colour_one_averaged(tmp_path: Path) -> None:
    (tmp_path / "map.yaml").write_text("image: map.pgm\nresolution: 1\norigin: [0, 0, 0]\n")
    (tmp_path / "map.pgm").write_bytes(b"P7\n2 2\n255\n" + bytes(12))
    with pytest.raises(InputError, match="not a map image"):
        read_ros_map(tmp_path / "map.yaml")
    (tmp_path / "map.pgm").write_bytes(b"P5\n4 4\n255\n" + bytes(3))
    with pytest.raises(InputError, match="cannot decode the map image"):
        read_ros_map(tmp_path / "map.yaml")
    (tmp_path / "map.pgm").write_bytes(b"P6\n2 1\n255\n" + bytes([0, 0, 0, 255, 255, 252]))  # map_server averages
    assert read_ros_map(tmp_path / "map.yaml").data.tolist() == [[OCCUPIED, FREE]]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.12, 0.6), st.sampled_from(["blocked", "free"]))
def test_hex_cells_are_blocked_exactly_where_their_metres_hold_an_obstacle(
    seed: int, cell: float, unknown: str
) -> None:
    """Oracle: every occupied pixel centre lies in a blocked cell; a cell whose centre pixel is free and that
    holds no bad pixel centre is free; cell centres map back to their own cell."""
    rng = np.random.default_rng(seed)
    data = rng.choice([FREE, OCCUPIED, UNKNOWN], size=(30, 40), p=[0.9, 0.07, 0.03]).astype(np.int8)
    grid = OccupancyGrid(data, 0.05, (2.0, -3.0))
    hexmap, frame = hex_from_occupancy(grid, cell, unknown)
    rows, cols = data.shape
    r, c = np.nonzero(data == OCCUPIED)
    points = np.stack([2.0 + (c + 0.5) * 0.05, -3.0 + (rows - r - 0.5) * 0.05], axis=1)
    for x, y in frame.to_cells(points):
        if hexmap.in_bounds((int(x), int(y))):
            assert hexmap.blocked[y, x]
    assert hexmap.width * cell >= cols * 0.05 > (hexmap.width - 1) * cell
    cells = [(x, y) for y in range(hexmap.height) for x in range(hexmap.width)]
    assert (frame.to_cells(frame.to_metres(cells)) == np.array(cells)).all()
    if unknown == "free":
        bad = data == OCCUPIED
        pix = frame.to_cells(
            np.stack(
                [
                    2.0 + (np.arange(cols * rows) % cols + 0.5) * 0.05,
                    -3.0 + (rows - np.arange(cols * rows) // cols - 0.5) * 0.05,
                ],
                axis=1,
            )
        )
        bad_cells = {tuple(p) for p in pix[bad.ravel()]}
        centres = frame.to_metres(cells)
        for (x, y), (mx, my) in zip(cells, centres, strict=True):
            pc, pr = int((mx - 2.0) // 0.05), rows - 1 - int((my + 3.0) // 0.05)
            if 0 <= pc < cols and 0 <= pr < rows and not bad[pr, pc] and (x, y) not in bad_cells:
                assert not hexmap.blocked[y, x]


def test_the_frame_side_file_round_trips(tmp_path: Path) -> None:
    frame = MetricFrame(0.25, (-9.875, 9.875), "odom", "warehouse.yaml")
    side = write_frame(frame, tmp_path / "hex.map")
    assert side == frame_path(tmp_path / "hex.map") == tmp_path / "hex.frame.yaml"
    back = read_frame(side)
    assert (back.cell_size, back.origin, back.frame_id) == (0.25, (-9.875, 9.875), "odom")
    assert frame_for_map(tmp_path / "none.map") == MetricFrame()
    side.write_text("cell_size: -2\n")
    with pytest.raises(InputError, match="cell size must be metres from 1 µm"):
        read_frame(side)
    np.testing.assert_allclose(back.to_metres([(0, 0), (1, 1)]), [[-9.875, 9.875], [-9.5, 9.875 - 0.25 * 3**0.5 / 2]])


def test_pixels_handled_in_blocks_give_the_map_of_one_block(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Blocks of one row, or of a few rows with a short last block, make the occupancy and hex map of one block."""
    rng = np.random.default_rng(7)
    pixels = rng.choice([0, 128, 254], size=(23, 17), p=[0.2, 0.1, 0.7])
    yaml = write_ros_map(tmp_path, pixels)
    whole = read_ros_map(yaml)
    one_block = hex_from_occupancy(whole, 0.07)
    for block in (7, 40):  # 17 pixels (13 cells) a row: 1 row per block, or 2 (3) rows
        monkeypatch.setattr(rosmap, "BLOCK", block)
        blocks = read_ros_map(yaml)
        assert (blocks.data == whole.data).all()
        assert hex_from_occupancy(blocks, 0.07) == one_block


def test_every_image_mode_becomes_grey_levels_or_is_refused(tmp_path: Path) -> None:
    """16-bit grey scales down, colour and palette average their channels (alpha left out), PFM is refused."""
    (tmp_path / "map.yaml").write_text("image: map.png\nresolution: 1\norigin: [0, 0, 0]\n")
    images = {
        "I;16": Image.fromarray(np.array([[0, 65535]], dtype=np.uint16)),
        "RGBA": Image.fromarray(np.array([[[0, 0, 0, 0], [255, 255, 252, 0]]], dtype=np.uint8), "RGBA"),
        "P": Image.fromarray(np.array([[0, 255]], dtype=np.uint8), "L").convert("P"),
        "1": Image.fromarray(np.array([[0, 255]], dtype=np.uint8), "L").convert("1"),
    }
    for mode, image in images.items():
        image.save(tmp_path / "map.png")
        assert read_ros_map(tmp_path / "map.yaml").data.tolist() == [[OCCUPIED, FREE]], mode
    (tmp_path / "map.yaml").write_text("image: map.pfm\nresolution: 1\norigin: [0, 0, 0]\n")
    (tmp_path / "map.pfm").write_bytes(b"Pf\n2 1\n-1.0\n" + np.array([0.0, 1.0], dtype="<f4").tobytes())
    with pytest.raises(InputError, match="floating-point pixels"):
        read_ros_map(tmp_path / "map.yaml")
