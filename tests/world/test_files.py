"""MovingAI .map / .scen files: round trips and every malformed case named by file, line and cause."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from satplanner.errors import InputError
from satplanner.world.hexmap import HexMap
from satplanner.world.mapio import format_map, parse_map, read_map, write_map
from satplanner.world.scenario import ScenarioEntry, load_trials, parse_scen, write_scen

GOOD = "type hex-odd-r\nheight 3\nwidth 4\nmap\n....\n.@@.\nGSTW\n"


def test_map_round_trip(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    m = HexMap(rng.random((7, 9)) < 0.3)
    write_map(m, tmp_path / "a.map")
    back = read_map(tmp_path / "a.map")
    assert back == m and back.width == 9 and back.height == 7
    assert format_map(back) == (tmp_path / "a.map").read_text()


def test_read_accepts_movingai_characters() -> None:
    m = parse_map(GOOD)
    assert m.blocked.tolist() == [[False] * 4, [False, True, True, False], [False, False, True, True]]


def test_map_is_immutable() -> None:
    m = parse_map(GOOD)
    with pytest.raises(ValueError):
        m.blocked[0, 0] = True


@pytest.mark.parametrize(
    ("text", "line", "cause"),
    [
        ("type octile\nheight 1\nwidth 1\nmap\n.\n", 1, "pass --octile to read it"),
        ("type square\nheight 1\nwidth 1\nmap\n.\n", 1, "unsupported map type"),
        ("kind hex-odd-r\nheight 1\nwidth 1\nmap\n.\n", 1, "bad header"),
        ("type hex-odd-r\nheight x\nwidth 1\nmap\n.\n", 2, "integer"),
        ("type hex-odd-r\nheight 1\nwidth 0\nmap\n.\n", 3, "positive"),
        ("type hex-odd-r\nheight 1\nwidth 1\nmop\n.\n", 4, "expected 'map'"),
        ("type hex-odd-r\nheight 2\nwidth 3\nmap\n...\n..\n", 6, "too short"),
        ("type hex-odd-r\nheight 2\nwidth 3\nmap\n....\n...\n", 5, "too long"),
        ("type hex-odd-r\nheight 1\nwidth 3\nmap\n.x.\n", 5, "unknown map character 'x'"),
        ("type hex-odd-r\nheight 3\nwidth 1\nmap\n.\n", 6, "expected 3 map rows"),
        ("type hex-odd-r\nheight\n", 3, "incomplete header"),
        ("type hex-odd-r\nheight 1\nwidth 1\nmap\n.\n\nextra\n", 7, "unexpected text after the 1 map rows"),
        ("type hex-odd-r\nheight 2\nwidth 1\nmap\n.\n.\n@\n", 7, "unexpected text after the 2 map rows"),
    ],
)
def test_malformed_maps_name_file_line_and_cause(text: str, line: int, cause: str) -> None:
    with pytest.raises(InputError) as info:
        parse_map(text, "bad.map")
    assert info.value.path == "bad.map" and info.value.line == line
    assert cause in str(info.value) and str(info.value).startswith(f"bad.map:{line}: ")


def test_trailing_blank_lines_after_the_rows_are_fine() -> None:
    assert parse_map("type hex-odd-r\nheight 1\nwidth 2\nmap\n.@\n\n  \n").blocked.tolist() == [[False, True]]


def test_octile_reinterpreted_on_request() -> None:
    m = parse_map("type octile\nheight 1\nwidth 2\nmap\n.@\n", reinterpret_octile=True)
    assert m.blocked.tolist() == [[False, True]]


def test_missing_map_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="map file not found"):
        read_map(tmp_path / "nope.map")


def _scen(tmp_path: Path, entries: list[ScenarioEntry]) -> Path:
    (tmp_path / "m.map").write_text(GOOD)
    write_scen(entries, tmp_path / "m.scen")
    return tmp_path / "m.scen"


def test_scen_round_trip(tmp_path: Path) -> None:
    e = ScenarioEntry(0, "m.map", 4, 3, (0, 0), (3, 0), 3)
    path = _scen(tmp_path, [e, e])
    assert parse_scen(path.read_text()) == [e, e]
    trials = load_trials(path)
    assert [t.trial_id for t in trials] == ["m.scen#0", "m.scen#1"]
    assert trials[0].hexmap is trials[1].hexmap  # a map is loaded once per file


@pytest.mark.parametrize(
    ("entry", "cause"),
    [
        (ScenarioEntry(0, "m.map", 4, 3, (1, 1), (3, 0), 3), "start (1, 1) is blocked"),
        (ScenarioEntry(0, "m.map", 4, 3, (0, 0), (9, 0), 3), "goal (9, 0) is off the map"),
        (ScenarioEntry(0, "gone.map", 4, 3, (0, 0), (3, 0), 3), "map file 'gone.map' not found"),
        (ScenarioEntry(0, "m.map", 5, 3, (0, 0), (3, 0), 3), "the scenario says 5x3"),
    ],
)
def test_bad_scenarios_name_file_line_and_cause(tmp_path: Path, entry: ScenarioEntry, cause: str) -> None:
    good = ScenarioEntry(0, "m.map", 4, 3, (0, 0), (3, 0), 3)
    path = _scen(tmp_path, [good, entry])
    with pytest.raises(InputError) as info:
        load_trials(path)
    assert info.value.line == 3 and cause in str(info.value) and "m.scen" in str(info.value)


@pytest.mark.parametrize(
    ("text", "line", "cause"),
    [
        ("version 2\n", 1, "version 1"),
        ("version 1\n0\tm.map\t4\n", 2, "9 tab-separated"),
        ("version 1\n0\tm\ta\t3\t0\t0\t3\t0\t3\n", 2, "numbers"),
    ],
)
def test_malformed_scen(text: str, line: int, cause: str) -> None:
    with pytest.raises(InputError) as info:
        parse_scen(text, "x.scen")
    assert info.value.line == line and cause in str(info.value)
