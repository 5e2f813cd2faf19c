"""``--maps-root`` on the commands that read ``.scen`` files besides bench: a scenario whose maps live beside it, not
below it, is read with the option and refused with one line (exit 2, no traceback, nothing written) without it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from test_cli import MAP, run

from figure_checks import assert_real_figure
from satplanner.testing.llm_server import SECRET, FakeLLMServer, greedy


@pytest.fixture
def collection(tmp_path: Path) -> Path:
    """``collection/scen/s.scen`` naming ``../maps/m.map``: its map one folder up, outside the ``.scen``'s folder."""
    root = tmp_path / "collection"
    (root / "maps").mkdir(parents=True)
    (root / "scen").mkdir()
    (root / "maps" / "m.map").write_text(MAP)
    line = "\t".join(["0", "../maps/m.map", "4", "3", "0", "0", "3", "2", "4"])
    (root / "scen" / "s.scen").write_text(f"version 1\n{line}\n")
    return root


def assert_refused_outside(stderr: str) -> None:
    """One ``error:`` line naming the climbing map and the option that allows it, and no traceback."""
    errors = [line for line in stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and "Traceback" not in stderr, stderr
    assert "'../maps/m.map' is outside the .scen's folder (--maps-root DIR allows" in errors[0], stderr


def test_render_scen_reads_its_maps_under_maps_root(collection: Path, tmp_path: Path) -> None:
    png = tmp_path / "r.png"
    args = ["render", str(collection / "maps" / "m.map"), "--scen", str(collection / "scen" / "s.scen")]
    args += ["--planner", "astar", "--out", str(png)]
    refused = run(*args)
    assert refused.returncode == 2 and not png.exists()
    assert_refused_outside(refused.stderr)
    assert len(refused.stderr.strip().splitlines()) == 1, refused.stderr
    drawn = run(*args, "--maps-root", str(collection))
    assert drawn.returncode == 0, drawn.stderr
    assert_real_figure(png)


def test_figures_scen_reads_its_maps_under_maps_root(collection: Path, tmp_path: Path) -> None:
    out, db = tmp_path / "figs", tmp_path / "none.sqlite"  # no database: the panel only, no scatter
    args = ["figures", "--scen", str(collection / "scen"), "--planner", "astar", "--db", str(db), "--out", str(out)]
    refused = run(*args)
    assert refused.returncode == 2 and not (out / "fig4-panel.png").exists()
    assert_refused_outside(refused.stderr)
    drawn = run(*args, "--maps-root", str(collection))
    assert drawn.returncode == 0, drawn.stderr
    assert_real_figure(out / "fig4-panel.png")
    assert not db.exists()


def assert_refused_alone(stderr: str) -> None:
    """:func:`assert_refused_outside`, and that line is all stderr holds (no database named, no progress)."""
    assert_refused_outside(stderr)
    assert len(stderr.strip().splitlines()) == 1, stderr


def test_experiment_tradeoff_scen_reads_its_maps_under_maps_root(collection: Path, tmp_path: Path) -> None:
    out, db = tmp_path / "figs", tmp_path / "t.sqlite"
    args = ["experiment", "tradeoff", "--scen", str(collection / "scen"), "--planner", "satplanner", "--db", str(db)]
    args += ["--workers", "1", "--out", str(out), "-q", "--json"]
    refused = run(*args)
    assert refused.returncode == 2 and refused.stdout == "" and not out.exists() and not db.exists()
    assert_refused_alone(refused.stderr)
    drawn = run(*args, "--maps-root", str(collection))
    assert drawn.returncode == 0, drawn.stderr
    ours = [p for p in json.loads(drawn.stdout)["points"] if p["source"] == "ours"]
    assert [(p["label"], p["trials"], p["solved"]) for p in ours] == [("satplanner", 1, 1)]
    assert_real_figure(out / "tradeoff.png")


def test_experiment_agent_scen_reads_its_maps_under_maps_root(collection: Path, tmp_path: Path) -> None:
    db = tmp_path / "a.sqlite"
    args = ["experiment", "agent", "--scen", str(collection / "scen"), "--db", str(db), "--no-ablations"]
    args += ["--workers", "1", "-q", "--json"]
    refused = run(*args)
    assert refused.returncode == 2 and refused.stdout == "" and not db.exists()
    assert_refused_alone(refused.stderr)
    ran = run(*args, "--maps-root", str(collection))
    assert ran.returncode == 0, ran.stderr
    rows = {r["label"]: r for r in json.loads(ran.stdout)}
    assert rows["astar"]["trials"] == 1 and rows["astar"]["path_length"] == 4.0  # the .scen's optimal length
    assert rows["satplanner:max_steps=1000"]["success_rate"] == 1.0


def test_report_scen_reads_its_maps_under_maps_root(collection: Path, tmp_path: Path) -> None:
    db, page = tmp_path / "r.sqlite", tmp_path / "report.html"
    llm = "satplanner:reasoner=llm(model=M,base_url={url},max_calls=60)"
    with pytest.MonkeyPatch.context() as env, FakeLLMServer(greedy()) as server:
        env.setenv("OPENAI_API_KEY", SECRET)
        bench = run("bench", "--scen", str(collection / "scen"), "--maps-root", str(collection), "--planner", "astar",
                    "--planner", llm.format(url=server.url), "--db", str(db), "--workers", "1", "-q")  # fmt: skip
    assert bench.returncode == 0, bench.stderr
    args = ["report", str(db), "--out", str(page), "--scen", str(collection / "scen")]
    refused = run(*args)
    assert refused.returncode == 2 and refused.stdout == "" and not page.exists()
    assert_refused_alone(refused.stderr)
    written = run(*args, "--maps-root", str(collection))
    assert written.returncode == 0, written.stderr
    board = page.read_text()[page.read_text().index("LLM leaderboard on dataset") :]  # drawn from the .scen's maps
    assert "1 trials" in board and "satplanner:reasoner=llm(model=M," in board
