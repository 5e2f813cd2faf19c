"""Paths out in metres: CSV, GeoJSON, MovingAI cells, and a ROS 2 bag read back with rosbags."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from satplanner.errors import InputError
from satplanner.world.export import PATH_TOPIC, POSE_TOPIC, export_path, format_for, headings
from satplanner.world.metric import MetricFrame

PATH = [(0, 0), (1, 0), (1, 1), (1, 2)]
FRAME = MetricFrame(0.5, (10.0, 20.0), "map")
EXPECTED = FRAME.to_metres(PATH)


def test_cells_become_metres_through_the_frame() -> None:
    np.testing.assert_allclose(EXPECTED[:2], [[10.0, 20.0], [10.5, 20.0]])
    # (1, 1) is an odd row: shoved right by half a cell, sqrt(3)/2 cells down
    np.testing.assert_allclose(EXPECTED[2], [10.75, 20.0 - 0.5 * 3**0.5 / 2])
    # every step of a hex path is one cell size long
    np.testing.assert_allclose(np.linalg.norm(np.diff(EXPECTED, axis=0), axis=1), 0.5)
    np.testing.assert_allclose(headings(EXPECTED)[:2], [0.0, -np.pi / 3])


def test_csv_geojson_and_movingai_files(tmp_path: Path) -> None:
    assert export_path(PATH, FRAME, tmp_path / "p.csv") == "csv"
    rows = list(csv.DictReader((tmp_path / "p.csv").read_text().splitlines()))
    assert [(int(r["cell_x"]), int(r["cell_y"])) for r in rows] == PATH
    np.testing.assert_allclose([[float(r["x_m"]), float(r["y_m"])] for r in rows], EXPECTED, atol=1e-6)
    assert export_path(PATH, FRAME, tmp_path / "p.geojson", map_name="m.map") == "geojson"
    feature = json.loads((tmp_path / "p.geojson").read_text())["features"][0]
    assert feature["geometry"]["type"] == "LineString" and feature["properties"]["moves"] == 3
    np.testing.assert_allclose(feature["geometry"]["coordinates"], EXPECTED, atol=1e-6)
    assert export_path(PATH, FRAME, tmp_path / "p.path", map_name="m.map") == "movingai"
    lines = (tmp_path / "p.path").read_text().splitlines()
    assert lines[:3] == ["type hex-odd-r", "map m.map", "length 3"] and lines[3:] == ["0 0", "1 0", "1 1", "1 2"]


def test_a_ros2_bag_holds_the_path_and_its_poses(tmp_path: Path) -> None:
    pytest.importorskip("rosbags")
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    bag = tmp_path / "plan_bag"
    assert export_path(PATH, FRAME, bag, seconds_per_move=0.5) == "rosbag"
    store = get_typestore(Stores.ROS2_HUMBLE)
    with Reader(bag) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        assert types == {PATH_TOPIC: "nav_msgs/msg/Path", POSE_TOPIC: "geometry_msgs/msg/PoseStamped"}
        messages = [(c.topic, t, store.deserialize_cdr(raw, c.msgtype)) for c, t, raw in reader.messages()]
    plans = [m for topic, _, m in messages if topic == PATH_TOPIC]
    poses = [(t, m) for topic, t, m in messages if topic == POSE_TOPIC]
    assert len(plans) == 1 and plans[0].header.frame_id == "map"
    got = [[p.pose.position.x, p.pose.position.y] for p in plans[0].poses]
    np.testing.assert_allclose(got, EXPECTED)
    assert [t for t, _ in poses] == [0, 500_000_000, 1_000_000_000, 1_500_000_000]
    q = poses[0][1].pose.orientation
    assert q.z == pytest.approx(0.0) and q.w == pytest.approx(1.0)  # facing +X: toward (1, 0)
    with pytest.raises(InputError, match="exists already"):
        export_path(PATH, FRAME, bag)


def test_an_empty_path_or_unknown_format_is_refused(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="empty"):
        export_path([], FRAME, tmp_path / "x.csv")
    with pytest.raises(InputError, match="unknown path format 'kml'"):
        format_for(tmp_path / "x", "kml")
