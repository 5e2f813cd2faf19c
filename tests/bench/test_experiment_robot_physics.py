"""``satplanner experiment robot-physics``: MuJoCo against the Controller's prediction (docs/results/robot.md)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from benchutil import invoke

pytest.importorskip("mujoco")


@pytest.mark.slow
def test_every_tip_lands_and_physics_follows_the_calibrated_prediction(tmp_path: Path) -> None:
    s = json.loads(invoke("experiment", "robot-physics", "--moves", "20", "--seed", "0", "--out", str(tmp_path),
                          "--json"))  # fmt: skip
    assert s["moves_ok"] == 20 and s["tips"] == 80  # two rolls of two tips per move, all on their intended faces
    assert s["calibrated_error_max"] < 0.005  # docs: within 0.004 strut lengths of the calibrated prediction
    assert s["rigid_error_max"] > 3.0  # ideal no-slip rolling drifts by 3.4
    assert (tmp_path / "robot-physics.png").stat().st_size > 20_000
