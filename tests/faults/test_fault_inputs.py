"""Hostile command-line input: .map headers that ask for more than their rows, planner specs nested
past any use, outputs into folders that do not exist, scheduler addresses that are none, and ``.scen``
files whose map names climb out of their folder.

Each is refused with one line naming the cause (exit 2) before any work, and nothing is written or lost.
"""

from __future__ import annotations

from pathlib import Path

from fault_cli import assert_one_line_error, satplanner
from fault_table import record

MAP = "type hex-odd-r\nheight 2\nwidth 3\nmap\n...\n.@.\n"


def scen(path: Path, map_file: str) -> Path:
    """A one-problem ``.scen`` at ``path`` naming ``map_file`` (a 3 x 2 map)."""
    path.write_text("version 1\n" + "\t".join(["0", map_file, "3", "2", "0", "0", "2", "0", "2"]) + "\n")
    return path


def test_a_map_header_larger_than_its_rows_is_refused_before_the_grid_is_made(tmp_path: Path) -> None:
    cases = [("width 1000000000000", "height 1", "row 0 is too short"),
             ("width 3", "height 1000000000000", "expected 1000000000000 map rows, found 1"),
             ("width 1000000000000", "height 1000000000000", "expected 1000000000000 map rows")]  # fmt: skip
    for width, height, cause in cases:
        path = tmp_path / "big.map"
        path.write_text(f"type hex-odd-r\n{height}\n{width}\nmap\n...\n")
        assert_one_line_error(satplanner("plan", str(path), "--start", "0,0", "--goal", "1,0"), cause)
    record("map-header-size", len(cases), "refused with one line naming the row, exit 2 (no 931 GiB MemoryError)")


def test_a_planner_spec_nested_500_deep_is_refused(tmp_path: Path) -> None:
    (tmp_path / "m.map").write_text(MAP)
    deep = "satplanner:reasoner=" + "rule(a=" * 500 + "x" + ")" * 500
    plan = satplanner("plan", str(tmp_path / "m.map"), "--start", "0,0", "--goal", "2,0", "--planner", deep)
    assert_one_line_error(plan, "specs nested more than 16 deep")
    db = tmp_path / "r.sqlite"
    bench = satplanner("bench", "--scen", str(scen(tmp_path / "s.scen", "m.map")), "--planner", deep, "--db", str(db))
    assert_one_line_error(bench, "specs nested more than 16 deep")
    assert not db.exists()
    record("spec-depth", 2, "refused with one line, exit 2 (no RecursionError); no database made")


def test_outputs_into_missing_folders_and_bad_scheduler_addresses_are_refused_before_any_work(tmp_path: Path) -> None:
    (tmp_path / "m.map").write_text(MAP)
    s = str(scen(tmp_path / "s.scen", "m.map"))
    db = tmp_path / "r.sqlite"
    ran = satplanner("bench", "--scen", s, "--planner", "astar", "--db", str(db), "-q")
    assert ran.returncode == 0, ran.stderr
    stored = db.read_bytes()
    gone = tmp_path / "missing"
    bench = ("bench", "--scen", s, "--planner", "astar,dijkstra", "--db", str(db), "-q")
    cases = [
        ((*bench, "--csv", f"{gone}/t.csv"), "--csv"),
        ((*bench, "--parquet", f"{gone}/t.parquet"), "--parquet"),
        ((*bench, "--markdown", f"{gone}/t.md"), "--markdown"),
        (("table", str(db), "--csv", f"{gone}/t.csv"), "--csv"),
        (("table", str(db), "--parquet", f"{gone}/t.parquet"), "--parquet"),
        (("map", "import", str(tmp_path / "m.map"), "--out", f"{gone}/x.map"), "--out"),
        (("render", str(tmp_path / "m.map"), "--out", f"{gone}/x.png"), "--out"),
        (("path", "export", "--path", "0,0;1,0", "--out", f"{gone}/p.csv"), "--out"),
    ]
    for args, option in cases:
        out = satplanner(*args)
        assert_one_line_error(out, f"{option} {gone}/")
        assert "does not exist" in out.stderr
    for address in ("not a url", "tcp://10.0.0.5", "10.0.0.5:99999", ""):
        assert_one_line_error(satplanner(*bench, "--dask-scheduler", address), "expected [PROTOCOL://]HOST:PORT")
    assert not gone.exists() and db.read_bytes() == stored  # refused before the run: dijkstra never ran
    record("output-folders", len(cases) + 4, "refused with one line naming the option, exit 2, before any trial "
           "ran; the database unchanged")  # fmt: skip


def test_scenario_map_paths_stay_under_the_scenario_folder_unless_allowed(tmp_path: Path) -> None:
    (tmp_path / "ok.map").write_text(MAP)
    inner = tmp_path / "a" / "b"
    inner.mkdir(parents=True)
    (inner / "out.map").symlink_to(tmp_path / "ok.map")
    db = tmp_path / "r.sqlite"
    names = {
        "up": "../../ok.map",
        "passwd": "../../../../etc/passwd",
        "none": "../../../../etc/none",
        "link": "out.map",
    }
    climbing = [scen(inner / f"{name}.scen", map_file) for name, map_file in names.items()]
    causes = []
    for path in climbing:
        out = satplanner("bench", "--scen", str(path), "--planner", "astar", "--db", str(db), "-q")
        assert_one_line_error(out, "is outside the .scen's folder")
        causes.append(out.stderr.split(": map file ", 1)[1].split(" is outside")[1])
    assert len(set(causes)) == 1  # the same words whether the file exists or not: no existence oracle
    assert not db.exists()
    allowed = satplanner("bench", "--scen", str(climbing[0]), "--planner", "astar", "--db", str(db), "-q",
                         "--maps-root", str(tmp_path), "--json")  # fmt: skip
    assert allowed.returncode == 0, allowed.stderr
    narrower = satplanner("bench", "--scen", str(climbing[0]), "--planner", "astar", "--db", str(db), "-q",
                          "--maps-root", str(tmp_path / "a"))  # fmt: skip
    assert_one_line_error(narrower, f"is outside {str(tmp_path / 'a')!r}")
    record("scen-climbing", len(climbing) + 2, "refused with the same line whether the file exists, exit 2; "
           "--maps-root DIR allows maps under DIR")  # fmt: skip
