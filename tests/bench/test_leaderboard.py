"""The LLM leaderboard: its metrics against hand-computed values, its bounds, and the command end to end."""

from __future__ import annotations

import json

import numpy as np
import pytest
from benchutil import invoke

from satplanner.bench.leaderboard import Outcome, board_row, bound_outcomes, feasible, shortest_lengths
from satplanner.testing.llm_server import SECRET, FakeLLMServer, uniform
from satplanner.world.hexmap import HexMap
from satplanner.world.scenario import Trial


def trial(name: str, grid: np.ndarray, start, goal) -> Trial:
    return Trial(HexMap(grid, name), start, goal, 0, f"{name}.scen", 0)


OPEN = np.zeros((5, 8), dtype=bool)
CUT = np.zeros((5, 8), dtype=bool)
CUT[:, 4] = True  # a wall across the whole map: the east half cannot be reached


def test_the_metrics_are_the_hand_computed_ones() -> None:
    a = trial("a", OPEN, (0, 2), (4, 2))
    b = trial("b", OPEN, (0, 0), (3, 0))
    c = trial("c", CUT, (0, 2), (6, 2))
    trials = {t.trial_id: t for t in (a, b, c)}
    astar = [
        Outcome(a.trial_id, True, [(x, 2) for x in range(5)], None),
        Outcome(b.trial_id, True, [(x, 0) for x in range(4)], None),
        Outcome(c.trial_id, False, [], "unreachable"),
    ]
    shortest = shortest_lengths(astar)
    assert shortest == {a.trial_id: 4, b.trial_id: 3, c.trial_id: None}
    detour = [(0, 2), (1, 2), (1, 1), (2, 1), (3, 1), (3, 2), (4, 2)]  # 6 moves against 4
    stopped = [(0, 0), (1, 0)]  # failed one move in: 2 from the goal
    runs = [
        Outcome(a.trial_id, True, detour, None),
        Outcome(b.trial_id, False, stopped, "self-check-exhausted"),
        Outcome(c.trial_id, False, [(0, 2), (1, 2)], "unreachable"),
    ]
    row = board_row("x", runs, trials, shortest, "model")
    assert row.success == pytest.approx(1 / 3)
    assert row.spl == pytest.approx((4 / 6 + 0) / 2)  # over the two reachable trials
    assert row.optimal == 0 and row.feasible == 1.0
    assert row.fail_distance == pytest.approx((2 + 5) / 2)  # (1, 0)->(3, 0) and (1, 2)->(6, 2)
    assert row.unreachable_accuracy == 1.0
    assert board_row("A*", astar, trials, shortest, "classical").spl == 1.0


def test_a_path_through_a_wall_or_with_a_jump_is_not_feasible() -> None:
    c = trial("c", CUT, (3, 2), (6, 2))
    assert feasible([(3, 2), (2, 2)], c)
    assert not feasible([(3, 2), (4, 2)], c)  # into the wall
    assert not feasible([(3, 2), (5, 2)], c)  # not a neighbour
    assert not feasible([(2, 2), (3, 2)], c)  # not from the start


def test_the_random_bound_answers_only_legal_moves_and_the_oracle_is_rule(monkeypatch) -> None:
    monkeypatch.setenv("OPENAI_API_KEY", SECRET)
    grid = np.zeros((15, 17), dtype=bool)
    grid[7, 2:13] = True
    t = trial("wall", grid, (8, 12), (8, 2))
    trials = {t.trial_id: t}
    oracle = bound_outcomes("oracle", "llm", "choice", [t])
    rand = bound_outcomes("random", "hybrid", "free", [t])
    shortest = {t.trial_id: 12}
    rows = [board_row(n, o, trials, shortest, "bound") for n, o in (("oracle", oracle), ("random", rand))]
    assert rows[0].success == 1.0 and rows[0].agrees_with_rule == 1.0 and rows[0].illegal == 0
    assert rows[1].illegal == 0 and rows[1].identical == 0 and rows[1].feasible == 1.0


def test_experiment_llm_runs_a_model_row_beside_the_classical_ones(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("OPENAI_API_KEY", SECRET)
    with FakeLLMServer(uniform(7)) as server:
        spec = f"satplanner:reasoner=llm(model=fake,base_url={server.url},mode=choice,llm_cache={tmp_path}/c.sqlite)"
        out = invoke(
            "experiment", "llm", "--limit", "2", "--structured", "0", "--no-bounds", "--db", str(tmp_path / "r.sqlite"),
            "--planner", spec, "--json", "--csv", str(tmp_path / "rows.csv"), "-q",
        )  # fmt: skip
        # A shorter run on the same database reads only its own trials (the database holds both).
        fewer = invoke(
            "experiment", "llm", "--limit", "1", "--structured", "0", "--no-bounds", "--db", str(tmp_path / "r.sqlite"),
            "--planner", spec, "--json", "-q",
        )  # fmt: skip
        assert all(r["trials"] == 1 for r in json.loads(fewer)["default (1 trial)"])
    boards = json.loads(out)
    rows = boards["default (2 trials)"]
    assert [r["source"] for r in rows] == ["classical"] * 4 + ["model"]
    model = rows[-1]
    assert model["model"] == "fake" and model["reasoner"] == "llm" and model["mode"] == "choice"
    assert model["identical"] == 0 and model["calls"] > 0 and model["model_share"] > 0.5
    assert (tmp_path / "rows.csv").read_text().count("\n") == 6
    # The same row from the cache alone, without the server: the same figures.
    replay = f"satplanner:reasoner=replay(llm_cache={tmp_path}/c.sqlite,mode=choice)"
    args = ["--limit", "2", "--structured", "0", "--no-bounds", "--db", str(tmp_path / "r2.sqlite"), "--json", "-q"]
    replayed = json.loads(invoke("experiment", "llm", *args, "--planner", replay))["default (2 trials)"][-1]
    for key in ("success", "spl", "model_share", "calls", "prompt_tokens", "agrees_with_rule", "latency_median_s"):
        assert replayed[key] == model[key], key


def test_a_model_row_must_be_an_llm_reasoner(tmp_path) -> None:
    import subprocess
    import sys

    cmd = [sys.executable, "-m", "satplanner", "experiment", "llm", "--planner", "astar", "--db", str(tmp_path / "r")]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert (
        result.returncode == 2 and "a model row is satplanner with an llm, hybrid or replay reasoner" in result.stderr
    )
    assert "Traceback" not in result.stderr
