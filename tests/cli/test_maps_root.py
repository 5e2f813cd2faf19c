"""``--maps-root`` on the commands that read ``.scen`` files besides bench: a scenario whose maps live beside it, not
below it, is drawn with the option and refused with one line (exit 2, no traceback) without it."""

from __future__ import annotations

from pathlib import Path

import pytest
from test_cli import MAP, run

from figure_checks import assert_real_figure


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
