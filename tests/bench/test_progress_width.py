"""Progress bars in a terminal fit its width: a narrow one drops the least useful fields first, then shortens labels."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from test_progress import cli

from satplanner.bench.display import LABEL_MIN, fit_fields, shorten

LONG = "rrtstar:iterations=200,first_solution=true"
"""A 42-character label: longer than a bar line's label column (40) ever is."""


def _last_frame(stderr: str, rows: int) -> list[str]:
    """The bar lines as last drawn: the final ``rows`` lines between cursor moves, without colours or the cursor."""
    text = re.sub(r"\x1b\[[0-9;]*m|\x1b\[\?25[hl]", "", stderr)
    return [line for line in re.split(r"\x1b\[[0-9]*[AK]|\r|\n", text) if line.strip()][-rows:]


@pytest.mark.parametrize(
    ("width", "shown", "dropped"),
    [
        (40, ["20/20", "ETA 0:00:00", "rrtstar:it"], ["success", "━", LONG]),
        (80, ["20/20", "ETA 0:00:00", "success 100.0%", "rrtstar:iterations=2…first_solution=true"], ["━"]),
        (120, ["20/20", "ETA 0:00:00", "success 100.0%", "━", "rrtstar:iterations=2…first_solution=true"], []),
    ],
)
def test_bar_lines_fit_the_terminal(
    small_dataset: Path, tmp_path: Path, width: int, shown: list[str], dropped: list[str]
) -> None:
    out = cli("bench", "--scen", str(small_dataset), "--planner", f"astar,{LONG}", "--db", str(tmp_path / "r.db"),
              "--workers", "1", TTY_COMPATIBLE="1", COLUMNS=str(width))  # fmt: skip
    assert out.returncode == 0, out.stderr
    frame = _last_frame(out.stderr, 3)  # all planners, astar, rrtstar
    assert [line.split()[0] for line in frame[:2]] == ["all", "astar"]
    assert all(len(line) <= width for line in frame), frame
    text = "\n".join(frame)
    assert all(s in text for s in shown) and not any(s in text for s in dropped), frame


def test_fields_go_least_useful_first_and_labels_shrink_last() -> None:
    assert fit_fields(200, 30, 9) == (30, ["count", "eta", "rate", "bar", "elapsed"])
    assert fit_fields(30 + 10 + 13 + 15 + 17, 30, 9) == (30, ["count", "eta", "rate", "bar"])  # elapsed goes first
    assert fit_fields(30 + 10 + 13, 30, 9) == (30, ["count", "eta"])
    assert fit_fields(LABEL_MIN + 10 + 13 + 4, 30, 9) == (LABEL_MIN + 4, ["count", "eta"])  # then the label shrinks
    assert fit_fields(LABEL_MIN + 5, 30, 9) == (LABEL_MIN + 5, [])
    assert shorten(LONG, 21) == "rrtstar:it…ution=true" and shorten("astar", 21) == "astar"
