"""The committed open-model leaderboard replays bit for bit from its response caches, without the model."""

from __future__ import annotations

import json
from pathlib import Path

from benchutil import invoke

LLM = Path(__file__).resolve().parents[2] / "benchmarks" / "llm"
COMPARED = (
    "trials", "success", "spl", "optimal", "feasible", "fail_distance", "model_share", "illegal", "rejections",
    "identical", "calls", "prompt_tokens", "completion_tokens", "latency_median_s", "latency_p95_s",
    "agrees_with_rule", "first_label", "first_label_blind",
)  # fmt: skip
"""Every figure of a row that the model decides (the wall times of this run are not the recording's)."""


def replay_row(trials: int, size: str, reasoner: str, cache: str, options: str, tmp_path) -> tuple[dict, list, list]:
    """Replay the ``size`` model's ``reasoner`` row of the first ``trials`` default trials from ``cache``
    (``options``: the recording's) and check it equals the committed one; the row, the committed and replayed boards."""
    title = f"default ({trials} trials)"
    board = json.loads((LLM / f"leaderboard-{trials}-0.json").read_text(encoding="utf-8"))[title]
    row = next(r for r in board if r["source"] == "model" and size in r["model"] and r["reasoner"] == reasoner)
    spec = f"satplanner:reasoner=replay(fallback=none,llm_cache={LLM}/{cache},{options})"
    args = ["--limit", str(trials), "--structured", "0", "--no-bounds", "--db", str(tmp_path / "r.sqlite"), "--json"]
    replayed = json.loads(invoke("experiment", "llm", *args, "-q", "--planner", spec))[title]
    again = next(r for r in replayed if r["source"] == "model")
    assert {k: again[k] for k in COMPARED} == {k: row[k] for k in COMPARED}
    return row, board, replayed


def test_the_small_models_hybrid_choice_row_replays_exactly(tmp_path) -> None:
    _, board, replayed = replay_row(20, "0.5b", "hybrid", "q05-hybrid-choice.sqlite", "of=hybrid,mode=choice", tmp_path)
    classical = {r["label"]: r["spl"] for r in board if r["source"] == "classical"}
    assert {r["label"]: r["spl"] for r in replayed if r["source"] == "classical"} == classical


def test_the_larger_models_llm_choice_row_replays_exactly(tmp_path) -> None:
    row, _, _ = replay_row(20, "1.5b", "llm", "q15-llm-choice.sqlite", "max_calls=120,mode=choice", tmp_path)
    assert row["success"] >= 0.8 and row["model_share"] > 0.5  # the target mode: the model drives, 80% reach
