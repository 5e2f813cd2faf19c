"""Integration with a real small model: SmolLM2-135M-Instruct through the reasoner option ``local_model`` (xllamacpp).

The model decides about as well as chance, so this checks the plumbing, not planning:
a real llama.cpp HTTP server started and stopped by the run, grammar-constrained JSON
answers (the per-turn schema: only free neighbours, so Self-Check finds no illegal move),
parsing, Self-Check and the ``rule`` fallback (``fallback=rule``) for any answer it rejects, the
attribution reporting those turns as ``rule``'s, a valid executed path (reaching the goal or
not within the move budget) and a clean exit. CI fetches the model with
``scripts/fetch_test_model.sh`` into the user cache (or ``$SATPLANNER_MODELS``), where the test
looks; without the file the test is skipped, saying so.
"""

from __future__ import annotations

import itertools
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from satplanner.agent.trace import read_trace
from satplanner.world.hexmap import HexMap
from satplanner.world.mapio import write_map
from satplanner.world.pathcheck import path_problem

ROOT = Path(__file__).resolve().parents[2]


def models_dir() -> Path:
    """Where ``scripts/fetch_test_model.sh`` puts the model by default: $SATPLANNER_MODELS, else the user cache."""
    if os.environ.get("SATPLANNER_MODELS"):
        return Path(os.environ["SATPLANNER_MODELS"])
    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return cache / "satplanner" / "models"


MODEL = models_dir() / "SmolLM2-135M-Instruct.Q4_1.gguf"

pytestmark = pytest.mark.skipif(
    not MODEL.is_file(), reason=f"real-model test: {MODEL} is absent (run scripts/fetch_test_model.sh)"
)


def local_servers_of(model: Path) -> list[int]:
    """PIDs of running satplanner local model servers serving ``model``."""
    pids = []
    for proc in Path("/proc").iterdir():
        if proc.name.isdigit():
            try:
                cmdline = (proc / "cmdline").read_bytes().decode(errors="replace")
            except OSError:
                continue
            if "satplanner.llm.local_server" in cmdline and str(model) in cmdline:
                pids.append(int(proc.name))
    return pids


@pytest.mark.slow
def test_smollm2_through_the_whole_agent(tmp_path: Path) -> None:
    grid = np.zeros((4, 5), dtype=bool)
    grid[1:3, 2] = True  # an obstacle right in the way, to tempt illegal moves
    map_file, trace = tmp_path / "tiny.map", tmp_path / "t.jsonl"
    write_map(HexMap(grid, "tiny"), map_file)
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    env.pop("OPENAI_API_KEY", None)  # a local server needs no key
    args = [
        "plan", str(map_file), "--start", "1,1", "--goal", "3,1", "--trace", str(trace), "--json", "--planner",
        f'satplanner:max_retries=0,max_steps=8,reasoner=llm(local_model="{MODEL}",timeout=120,max_tokens=256,fallback=rule)',
    ]  # fmt: skip
    out = subprocess.run(
        [sys.executable, "-m", "satplanner", *args], capture_output=True, text=True, env=env, timeout=900
    )
    assert out.returncode in (0, 1), out.stderr  # 1: the model's legal moves did not reach the goal in 8 moves
    result = json.loads(out.stdout)
    assert not local_servers_of(MODEL), "the local model server outlived the run"

    # a valid executed path, whatever the model said: at the goal, or cut by the move budget
    if result["success"]:
        assert path_problem(HexMap(grid), [tuple(c) for c in result["path"]], (1, 1), (3, 1)) is None
    else:
        assert result["failure_kind"] == "budget", result["failure_reason"]
        executed = [tuple(c) for c in result["executed_path"]]
        assert executed[0] == (1, 1) and all(HexMap(grid).is_free(c) for c in executed)
        assert all(b in HexMap(grid).free_neighbors(a) for a, b in itertools.pairwise(executed))
    # the per-turn schema lets the model name only free neighbours: no illegal move to reject
    by_check = result["self_check"]["by_check"]
    assert by_check.get("topology", 0) == 0 and by_check.get("obstacle", 0) == 0, by_check

    stats = result["reasoner_stats"]
    assert stats["model"] == f"local:{MODEL.name}"
    assert stats["calls"] >= 1 and stats["structured"] == stats["calls"]  # grammar-constrained JSON
    assert stats["prompt_tokens"] > 0 and stats["completion_tokens"] > 0  # usage from the real server

    attempts = [a for r in read_trace(trace) if r["kind"] == "turn" for a in r["attempts"]]
    llm = [a for a in attempts if a["reasoner"] == "llm"]
    assert llm and all(a["decision"] is not None or a["verdicts"] for a in llm)
    answers = [a["decision"]["extra"]["llm"]["answer"] for a in llm if a["decision"] is not None]
    assert answers, "no answer of the model could be read"
    assert all(json.loads(text) for text in answers)  # under the grammar, a readable answer is plain JSON
    # each model proposal was either accepted by Self-Check or rejected with a reason (then rule decided)
    rejected = [a for a in llm if a["verdicts"]]
    assert all(v["reason"] for a in rejected for v in a["verdicts"])
    sc = result["self_check"]
    assert sc["rejections"] == len(rejected) and sc["fallbacks"] <= result["turns"]

    # attribution: a turn whose answer Self-Check rejected is reported as rule's fallback, never as the model's
    turns = [r for r in read_trace(trace) if r["kind"] == "turn"]
    for t in turns:
        model_rejected = all(a["verdicts"] for a in t["attempts"] if a["reasoner"] == "llm")
        assert t["decided_by"] == ("rule_fallback" if model_rejected else "model_first"), t["decided_by"]
    decisions = result["attribution"]["decisions"]
    assert decisions["rule_fallback"] == sc["fallbacks"]
    assert decisions["model_first"] == len(llm) - len(rejected)
    assert result["reasoner_is_llm"] is (sc["fallbacks"] == 0)
    if decisions["model_first"] == 0:  # the usual case for a 135M model: every move was rule's, and it says so
        assert result["decided_by"] == "rule" and result["attribution"]["model_move_share"] == 0.0
