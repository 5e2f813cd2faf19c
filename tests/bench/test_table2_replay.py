"""Table II with a real model (Qwen2.5-Coder-0.5B, hybrid choice mode) replays from its committed cache, bit for bit."""

from __future__ import annotations

import json
from pathlib import Path

from benchutil import bench_json

LLM = Path(__file__).resolve().parents[2] / "benchmarks" / "llm"


def test_table_ii_with_the_small_model_replays_exactly(tmp_path) -> None:
    recorded = json.loads((LLM / "table2-5.json").read_text(encoding="utf-8"))
    reasoner = f"replay(of=hybrid,mode=choice,llm_cache={LLM}/table2-q05-hybrid-choice.sqlite)"
    rows = bench_json("--table2", "--limit", "5", "--reasoner", reasoner, "--db", str(tmp_path / "r.sqlite"))
    replayed = [
        {**{k: r[k] for k in recorded[0] if k != "llm"}, "llm": {k: r["llm"][k] for k in recorded[0]["llm"]}}
        for r in rows
    ]
    assert replayed == recorded
    assert [r["ablation"] for r in recorded] == ["full", "no-memory", "no-aow", "no-self-check"]
