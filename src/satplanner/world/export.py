"""A hex path written in the robot's units: CSV, GeoJSON, a ROS 2 bag, or MovingAI-style grid cells.

Every format but the grid one goes through the map's :class:`~satplanner.world.metric.MetricFrame`
(cell centres in metres). The formats, chosen by :func:`export_path`'s ``fmt`` or the file's suffix:

* ``csv`` (``.csv``): ``step,cell_x,cell_y,x_m,y_m,yaw_rad``, one row per cell;
* ``geojson`` (``.geojson``): a ``Feature`` whose geometry is a ``LineString`` of ``[x, y]`` in metres
  in the map's local frame (not WGS84 longitude/latitude), with the cells and the frame as properties;
* ``rosbag`` (a directory, any other name): a ROS 2 bag (sqlite3 storage) written with the pure-Python
  ``rosbags`` library (``pip install 'satplanner[ros]'``): one ``nav_msgs/msg/Path`` on ``/plan`` and one
  ``geometry_msgs/msg/PoseStamped`` per cell on ``/plan_poses``, ``seconds_per_move`` apart;
* ``movingai`` (``.path``): the grid path, MovingAI's ``x y`` (column, row) one cell a line, after a
  header of ``type``, ``map`` (when known) and ``length`` (moves).

Yaw points along the path (toward the next cell; the last pose keeps the previous yaw).
"""

from __future__ import annotations

import csv
import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from satplanner.errors import InputError
from satplanner.world.hexgrid import Offset
from satplanner.world.mapio import MAP_TYPE
from satplanner.world.metric import MetricFrame

FORMATS = ("csv", "geojson", "rosbag", "movingai")
_SUFFIXES = {".csv": "csv", ".geojson": "geojson", ".path": "movingai"}
PATH_TOPIC, POSE_TOPIC = "/plan", "/plan_poses"


def format_for(out: Path, fmt: str | None) -> str:
    """The export format: ``fmt`` when given, else from the suffix of ``out`` (no known suffix: a bag)."""
    if fmt is None:
        return _SUFFIXES.get(out.suffix.lower(), "rosbag")
    if fmt not in FORMATS:
        raise InputError(f"unknown path format {fmt!r} (choose {', '.join(FORMATS)})")
    return fmt


def headings(points: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Yaw (radians, counter-clockwise from +X) of each pose: toward the next point, the last one repeated."""
    if len(points) < 2:
        return np.zeros(len(points))
    d = np.diff(points, axis=0)
    yaw = np.arctan2(d[:, 1], d[:, 0])
    out: npt.NDArray[np.float64] = np.append(yaw, yaw[-1])
    return out


def export_path(
    path: Sequence[Offset],
    frame: MetricFrame,
    out: str | Path,
    fmt: str | None = None,
    map_name: str = "",
    seconds_per_move: float = 1.0,
) -> str:
    """Write ``path`` (odd-r offset cells) to ``out`` in ``fmt``; returns the format written."""
    target = Path(out)
    kind = format_for(target, fmt)
    if not path:
        raise InputError("the path is empty: nothing to export (the planner found no path?)")
    cells = [(int(x), int(y)) for x, y in path]
    metres = frame.to_metres(cells)
    yaw = headings(metres)
    try:
        if kind == "csv":
            _write_csv(target, cells, metres, yaw)
        elif kind == "geojson":
            _write_geojson(target, cells, metres, frame, map_name)
        elif kind == "movingai":
            body = "".join(f"{x} {y}\n" for x, y in cells)
            header = f"type {MAP_TYPE}\n" + (f"map {map_name}\n" if map_name else "") + f"length {len(cells) - 1}\n"
            target.write_text(header + body, encoding="utf-8")
        else:
            write_rosbag(target, metres, yaw, frame.frame_id, seconds_per_move)
    except OSError as exc:
        raise InputError(f"cannot write the path: {exc.strerror}", target) from None
    return kind


def _write_csv(
    target: Path, cells: list[Offset], metres: npt.NDArray[np.float64], yaw: npt.NDArray[np.float64]
) -> None:
    with target.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(["step", "cell_x", "cell_y", "x_m", "y_m", "yaw_rad"])
        for i, ((cx, cy), (x, y), a) in enumerate(zip(cells, metres, yaw, strict=True)):
            writer.writerow([i, cx, cy, f"{x:.6f}", f"{y:.6f}", f"{a:.6f}"])


def _write_geojson(
    target: Path, cells: list[Offset], metres: npt.NDArray[np.float64], frame: MetricFrame, map_name: str
) -> None:
    feature = {
        "type": "Feature",
        "geometry": {"type": "LineString", "coordinates": [[round(x, 6), round(y, 6)] for x, y in metres]},
        "properties": {
            "map": map_name,
            "frame_id": frame.frame_id,
            "units": "m",
            "cell_size_m": frame.cell_size,
            "cells": [list(c) for c in cells],
            "moves": len(cells) - 1,
        },
    }
    target.write_text(json.dumps({"type": "FeatureCollection", "features": [feature]}) + "\n", "utf-8")


def write_rosbag(
    target: Path, metres: npt.NDArray[np.float64], yaw: npt.NDArray[np.float64], frame_id: str, seconds_per_move: float
) -> None:
    """A ROS 2 bag with the path as ``nav_msgs/msg/Path`` and each pose as ``geometry_msgs/msg/PoseStamped``."""
    try:
        from rosbags.rosbag2 import Writer
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise InputError("writing a ROS 2 bag needs rosbags: pip install 'satplanner[ros]'") from None
    if target.exists():
        raise InputError("a bag is a new directory: this path exists already", target)
    store = get_typestore(Stores.ROS2_HUMBLE)
    t = store.types
    header_t, pose_t, stamped_t, path_t = (
        t["std_msgs/msg/Header"],
        t["geometry_msgs/msg/Pose"],
        t["geometry_msgs/msg/PoseStamped"],
        t["nav_msgs/msg/Path"],
    )
    point_t, quat_t, time_t = (
        t["geometry_msgs/msg/Point"],
        t["geometry_msgs/msg/Quaternion"],
        t["builtin_interfaces/msg/Time"],
    )

    def stamp(ns: int) -> object:
        return time_t(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    step_ns = round(seconds_per_move * 1e9)
    poses = [
        stamped_t(
            header=header_t(stamp=stamp(i * step_ns), frame_id=frame_id),
            pose=pose_t(
                position=point_t(x=float(x), y=float(y), z=0.0),
                orientation=quat_t(x=0.0, y=0.0, z=float(np.sin(a / 2)), w=float(np.cos(a / 2))),
            ),
        )
        for i, ((x, y), a) in enumerate(zip(metres, yaw, strict=True))
    ]
    with Writer(target, version=9) as writer:
        plan = writer.add_connection(PATH_TOPIC, path_t.__msgtype__, typestore=store)
        pose_conn = writer.add_connection(POSE_TOPIC, stamped_t.__msgtype__, typestore=store)
        message = path_t(header=header_t(stamp=stamp(0), frame_id=frame_id), poses=poses)
        writer.write(plan, 0, store.serialize_cdr(message, path_t.__msgtype__))
        for i, pose in enumerate(poses):
            writer.write(pose_conn, i * step_ns, store.serialize_cdr(pose, stamped_t.__msgtype__))
