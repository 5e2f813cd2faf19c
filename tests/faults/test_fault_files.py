"""Bad files given as maps and scenarios, and user text that looks like markup.

Each is refused with one line naming the cause (exit 2) in bounded time, or read as meant; no
error echoes a line of a file that is not a map; file names are printed literally.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from fault_cli import assert_one_line_error, satplanner
from fault_table import record

from satplanner.errors import InputError
from satplanner.world.mapio import read_map
from satplanner.world.scenario import load_trials

MAP = "type hex-odd-r\nheight 2\nwidth 3\nmap\n...\n.@.\n"


def scen(path: Path, *lines: str, bom: bool = False) -> Path:
    path.write_bytes((b"\xef\xbb\xbf" if bom else b"") + ("version 1\n" + "".join(f"{x}\n" for x in lines)).encode())
    return path


def line(map_file: str = "m.map", length: str = "3") -> str:
    return "\t".join(["0", map_file, "3", "2", "0", "0", "2", "0", length])


def test_special_files_are_refused_without_reading_them(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe.map"
    os.mkfifo(fifo)
    fifo_scen = tmp_path / "pipe.scen"
    os.mkfifo(fifo_scen)
    cases = [  # /dev/zero first: without the check it fails fast (the FIFOs would hang until the timeout)
        (["plan", "/dev/zero", "--start", "0,0", "--goal", "1,0"], "not a regular file"),
        (["plan", str(tmp_path), "--start", "0,0", "--goal", "1,0"], "not a regular file"),
        (["plan", str(fifo), "--start", "0,0", "--goal", "1,0"], "not a regular file"),
        (["bench", "--scen", str(fifo_scen), "--planner", "astar", "--db", str(tmp_path / "r.sqlite")], "regular"),
    ]
    for args, cause in cases:
        assert_one_line_error(satplanner(*args), cause)  # within the 60 s timeout: a FIFO used to hang forever
    big = tmp_path / "big.map"
    with big.open("wb") as f:
        f.truncate(65 * 1024 * 1024)  # sparse: 65 MB of nothing
    with pytest.raises(InputError, match="too large"):
        read_map(big)
    record("file-special", len(cases) + 1, "refused with one line, nothing read (size bound 64 MB)")


@pytest.mark.parametrize("length", ["inf", "1e999", "-inf", "nan", "NaN"])
def test_non_finite_optimal_lengths_are_refused(tmp_path: Path, length: str) -> None:
    (tmp_path / "m.map").write_text(MAP)
    path = scen(tmp_path / "s.scen", line(length=length))
    with pytest.raises(InputError, match="finite") as info:
        load_trials(path)
    assert info.value.line == 2


def test_non_finite_lengths_through_the_cli(tmp_path: Path) -> None:
    (tmp_path / "m.map").write_text(MAP)
    for length in ("inf", "1e999", "nan"):
        path = scen(tmp_path / f"{length}.scen", line(length=length))
        assert_one_line_error(satplanner("bench", "--scen", str(path), "--db", str(tmp_path / "r.sqlite")), "finite")
    record("file-numbers", 8, "refused with one line naming the line (no OverflowError)")


def test_a_byte_order_mark_is_accepted(tmp_path: Path) -> None:
    (tmp_path / "m.map").write_bytes(b"\xef\xbb\xbf" + MAP.encode())
    assert read_map(tmp_path / "m.map").is_free((0, 0))
    trials = load_trials(scen(tmp_path / "s.scen", line(), bom=True))
    assert len(trials) == 1 and trials[0].goal == (2, 0)
    out = satplanner("plan", str(tmp_path / "m.map"), "--start", "0,0", "--goal", "2,0")
    assert out.returncode == 0, out.stderr
    record("file-bom", 3, "read as without the mark")


def test_a_scenario_with_only_its_header_is_an_empty_benchmark(tmp_path: Path) -> None:
    path = scen(tmp_path / "empty.scen")
    with pytest.raises(InputError, match="no problems"):
        load_trials(path)
    assert_one_line_error(satplanner("bench", "--scen", str(path), "--db", str(tmp_path / "r.sqlite")), "empty")
    record("file-empty-scen", 2, "refused: 'an empty benchmark', exit 2")


def test_map_paths_are_relative_to_the_scenario_and_non_maps_are_not_echoed(tmp_path: Path) -> None:
    secret = tmp_path / "secret.txt"
    secret.write_text("hunter2-the-password\nsecond line\n")
    inner = tmp_path / "scens"
    inner.mkdir()
    (inner / "m.map").write_text(MAP)
    with pytest.raises(InputError, match="absolute"):
        load_trials(scen(inner / "abs.scen", line(str(secret))))
    with pytest.raises(InputError, match="absolute"):
        load_trials(scen(inner / "etc.scen", line("/etc/passwd")))
    with pytest.raises(InputError, match="outside"):  # relative, but out of the .scen's folder: not opened
        load_trials(scen(inner / "up.scen", line("../secret.txt")))
    (inner / "notes.txt").write_text(secret.read_text())
    with pytest.raises(InputError) as info:  # beside the .scen, but not a map: nothing of it is echoed
        load_trials(scen(inner / "rel.scen", line("notes.txt")))
    assert "hunter2" not in str(info.value) and "map file" in str(info.value)
    out = satplanner("bench", "--scen", str(inner / "rel.scen"), "--db", str(tmp_path / "r.sqlite"))
    assert_one_line_error(out, "is this a map file")
    assert "hunter2" not in out.stderr + out.stdout
    out = satplanner("plan", str(secret), "--start", "0,0", "--goal", "1,0")
    assert_one_line_error(out, "is this a map file")
    assert "hunter2" not in out.stderr
    assert len(load_trials(scen(inner / "ok.scen", line()))) == 1  # a map beside the .scen still loads
    record("file-map-path", 6, "absolute paths refused; a non-map named: nothing of it echoed")


def test_file_names_are_printed_literally(tmp_path: Path) -> None:
    name = "my:x:map:smile:[red]x[dim].map"
    (tmp_path / name).write_text(MAP)
    ok = satplanner("plan", name, "--start", "0,0", "--goal", "2,0", cwd=tmp_path)
    missing = satplanner("plan", "gone:x:[bold].map", "--start", "0,0", "--goal", "2,0", cwd=tmp_path)
    off = satplanner("plan", name, "--start", "9,9", "--goal", "2,0", cwd=tmp_path)
    assert ok.returncode == 0, ok.stderr
    assert_one_line_error(missing, "gone:x:[bold].map: map file not found")
    assert_one_line_error(off, f"{name}: start")
    (tmp_path / "s.scen").write_text("version 1\n" + line(name) + "\n")
    db = tmp_path / "r:x:[b].sqlite"
    bench = satplanner("bench", "--scen", "s.scen", "--planner", "astar", "--db", db.name, cwd=tmp_path)
    assert bench.returncode == 0, bench.stderr
    assert f"results: {db.name}" in bench.stderr
    shown = [missing.stderr, off.stderr, bench.stderr]
    assert not any("❌" in s or "😄" in s for s in shown)
    record("file-markup", 4, "printed literally (no emoji, no styles)")
