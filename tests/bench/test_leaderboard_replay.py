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


def test_the_small_models_hybrid_choice_row_replays_exactly(tmp_path) -> None:
    committed = json.loads((LLM / "leaderboard-20-0.json").read_text(encoding="utf-8"))
    board = committed["default (20 trials)"]
    row = next(r for r in board if r["source"] == "model" and "0.5b" in r["model"] and r["reasoner"] == "hybrid")
    spec = f"satplanner:reasoner=replay(of=hybrid,fallback=none,llm_cache={LLM}/q05-hybrid-choice.sqlite,mode=choice)"
    args = ["--limit", "20", "--structured", "0", "--no-bounds", "--db", str(tmp_path / "r.sqlite"), "--json", "-q"]
    replayed = json.loads(invoke("experiment", "llm", *args, "--planner", spec))["default (20 trials)"]
    again = next(r for r in replayed if r["source"] == "model")
    assert {k: again[k] for k in COMPARED} == {k: row[k] for k in COMPARED}
    classical = {r["label"]: r["spl"] for r in board if r["source"] == "classical"}
    assert {r["label"]: r["spl"] for r in replayed if r["source"] == "classical"} == classical


def test_the_larger_models_llm_choice_row_replays_exactly(tmp_path) -> None:
    committed = json.loads((LLM / "leaderboard-5-0.json").read_text(encoding="utf-8"))
    board = committed["default (5 trials)"]
    row = next(r for r in board if r["source"] == "model" and "1.5b" in r["model"] and r["reasoner"] == "llm")
    spec = f"satplanner:reasoner=replay(fallback=none,llm_cache={LLM}/q15-llm-choice.sqlite,max_calls=120,mode=choice)"
    args = ["--limit", "5", "--structured", "0", "--no-bounds", "--db", str(tmp_path / "r.sqlite"), "--json", "-q"]
    replayed = json.loads(invoke("experiment", "llm", *args, "--planner", spec))["default (5 trials)"]
    again = next(r for r in replayed if r["source"] == "model")
    assert {k: again[k] for k in COMPARED} == {k: row[k] for k in COMPARED}
    assert row["success"] == 1.0 and row["model_share"] > 0.5
