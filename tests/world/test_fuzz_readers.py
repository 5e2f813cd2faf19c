"""Property-based fuzzing of the readers that take files from outside: ROS maps, metric frames, ``.scen`` files.

Whatever the bytes, a reader returns what it promises or raises :class:`InputError`: never another
exception, never a hang. Each test is seeded (``derandomize``: the same examples on every run, no
example database written) and bounded in time: a fixed number of examples, each small (a few hundred
bytes of YAML, an image of at most 24 x 24 pixels), each under a deadline.
"""

from __future__ import annotations

import io
from datetime import timedelta
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image

from satplanner.errors import InputError
from satplanner.world.hexmap import HexMap
from satplanner.world.mapio import format_map
from satplanner.world.metric import read_frame, sensible_coordinate, sensible_size
from satplanner.world.rosmap import hex_from_occupancy, read_ros_map
from satplanner.world.scenario import load_trials

FUZZ = settings(
    max_examples=300,
    derandomize=True,
    database=None,
    deadline=timedelta(seconds=5),
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**30), 10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(st.characters(codec="utf-8", exclude_categories=["Cc", "Cs"]), max_size=12),
    st.sampled_from(["trinary", "scale", "raw", "map.pgm", "map.png", ".inf", "-.inf", ".nan", "1e999", "*a", "&a x"]),
)
VALUES = st.one_of(SCALARS, st.lists(SCALARS, max_size=4), st.lists(st.lists(SCALARS, max_size=2), max_size=2))
KEYS = st.sampled_from(["image", "resolution", "origin", "occupied_thresh", "free_thresh", "negate", "mode", "x"])


def yaml_text(fields: dict[str, object]) -> str:
    """A map.yaml of ``fields``, each value in YAML's flow style (``repr`` of a float is valid YAML)."""

    def flow(v: object) -> str:
        if isinstance(v, list):
            return "[" + ", ".join(flow(x) for x in v) + "]"
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"' if v[:1] not in "*&" else v
        if isinstance(v, float):
            return ".nan" if v != v else ".inf" if v == float("inf") else "-.inf" if v == -float("inf") else repr(v)
        return "null" if v is None else str(v).lower() if isinstance(v, bool) else str(v)

    return "".join(f"{k}: {flow(v)}\n" for k, v in fields.items())


@st.composite
def images(draw: st.DrawFn) -> bytes:
    """A small PGM (P2 or P5, 8 or 16 bit) or PNG, then perhaps cut short or with bytes overwritten."""
    h, w = draw(st.integers(1, 24)), draw(st.integers(1, 24))
    pixels = np.array(draw(st.lists(st.integers(0, 255), min_size=h * w, max_size=h * w)), dtype=np.uint8).reshape(h, w)
    kind = draw(st.sampled_from(["P5", "P2", "P5-16", "PNG"]))
    if kind == "P5":
        data = b"P5\n# CREATOR: fuzz\n%d %d\n255\n" % (w, h) + pixels.tobytes()
    elif kind == "P5-16":
        data = b"P5 %d %d 65535\n" % (w, h) + (pixels.astype(">u2") * 257).tobytes()
    elif kind == "P2":
        data = b"P2\n%d %d\n255\n" % (w, h) + b" ".join(b"%d" % v for v in pixels.ravel())
    else:
        out = io.BytesIO()
        Image.fromarray(pixels, "L").save(out, "PNG")
        data = out.getvalue()
    if draw(st.sampled_from([False, False, True])):  # damage: cut short, a few bytes overwritten
        data = bytearray(data[: draw(st.integers(0, len(data)))])
        for _ in range(draw(st.integers(0, 4))):
            if data:
                data[draw(st.integers(0, len(data) - 1))] = draw(st.sampled_from(b"0123456789 #\n\x00\xffP"))
        data = bytes(data)
    return data


@FUZZ
@given(
    fields=st.dictionaries(KEYS, VALUES, max_size=3),
    base=st.sampled_from([True, True, True, False]),
    image=images(),
    cell=st.floats(1e-7, 1e8) | st.sampled_from([0.05, 0.2, 1.0]),
)
def test_the_ros_map_reader_returns_a_map_or_refuses(
    tmp_path: Path, fields: dict[str, object], base: bool, image: bytes, cell: float
) -> None:
    valid: dict[str, object] = {"image": "map.pgm", "resolution": 0.05, "origin": [-1.0, -1.0, 0.0]}
    (tmp_path / "map.pgm").write_bytes(image)
    (tmp_path / "map.yaml").write_text(yaml_text({**valid, **fields} if base else fields))
    try:
        grid = read_ros_map(tmp_path / "map.yaml")
    except InputError:
        return
    assert grid.data.ndim == 2 and grid.data.size > 0
    assert ((grid.data >= -1) & (grid.data <= 100)).all()
    try:
        hexmap, frame = hex_from_occupancy(grid, cell)
    except InputError:
        return
    assert hexmap.blocked.shape == (hexmap.height, hexmap.width) and frame.cell_size == cell


@FUZZ
@given(fields=st.dictionaries(st.sampled_from(["cell_size", "origin", "frame_id", "map", "x"]), VALUES, max_size=4))
def test_the_frame_reader_returns_a_sensible_frame_or_refuses(tmp_path: Path, fields: dict[str, object]) -> None:
    (tmp_path / "hex.frame.yaml").write_text(yaml_text(fields))
    try:
        frame = read_frame(tmp_path / "hex.frame.yaml")
    except InputError:
        return
    assert sensible_size(frame.cell_size) and all(sensible_coordinate(v) for v in frame.origin)


MAP = HexMap(np.array([[False, False, False], [False, True, False]]), name="m.map")
ELSEWHERE = HexMap(np.zeros((2, 3), dtype=bool), name="m.map")
"""A map of the same size one folder above the ``.scen``: a trial on it would mean the reader left the folder."""
NAMES = st.sampled_from(["m.map", "./m.map", "sub/../m.map", "../m.map", "../../etc/passwd", "/etc/passwd", "sub"])
FIELDS = st.one_of(st.integers(-3, 5).map(str), st.sampled_from(["", "x", "1e999", "nan", "-0", " 1", "9" * 30]))


@st.composite
def scen_lines(draw: st.DrawFn) -> str:
    """A ``.scen`` line: nine tab-separated fields, mostly well formed, sometimes one more or one fewer."""
    name = draw(NAMES | NAMES | st.text(max_size=10))
    if draw(st.sampled_from([True, True, False])):
        cells = [str(draw(st.integers(-1, 3))), "0", str(draw(st.integers(-1, 3))), "0"]
        fields = ["0", name, "3", "2", *cells, draw(st.sampled_from(["2", "2", "-1", "2.0", "nan"]))]
    else:
        fields = [draw(FIELDS), name, *(draw(FIELDS) for _ in range(7))]
    cut = draw(st.sampled_from([9] * 10 + [8, 10]))
    return "\t".join([*fields, "1"][:cut])


@FUZZ
@given(
    header=st.sampled_from(["version 1"] * 6 + ["version 2", ""]),
    lines=st.lists(scen_lines(), max_size=2),
)
def test_the_scenario_reader_returns_trials_inside_its_folder_or_refuses(
    tmp_path: Path, header: str, lines: list[str]
) -> None:
    folder = tmp_path / "scens"
    (folder / "sub").mkdir(parents=True, exist_ok=True)
    (folder / "m.map").write_text(format_map(MAP))
    (tmp_path / "m.map").write_text(format_map(ELSEWHERE))
    scen = folder / "s.scen"
    scen.write_text("\n".join([header, *lines]) + "\n")
    try:
        trials = load_trials(scen)
    except InputError:
        return
    assert trials and all(t.hexmap == MAP for t in trials)
    for t in trials:
        assert MAP.in_bounds(t.start) and MAP.in_bounds(t.goal) and MAP.is_free(t.start) and MAP.is_free(t.goal)
