"""Progress when nobody watches a terminal: plain bench lines on stderr, and one line per LLM turn."""

from __future__ import annotations

import io
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from rich.console import Console

from satplanner.bench.display import BenchProgress
from satplanner.bench.specs import parse_spec_list, resolve
from satplanner.bench.trial import TrialOutcome
from satplanner.testing.llm_server import SECRET, FakeLLMServer, greedy
from satplanner.world.hexmap import HexMap
from satplanner.world.mapio import write_map

ROOT = Path(__file__).resolve().parents[2]


def cli(*args: str, **env: str) -> subprocess.CompletedProcess[str]:
    environment = {**os.environ, "PYTHONPATH": str(ROOT / "src"), **env}
    return subprocess.run([sys.executable, "-m", "satplanner", *args], capture_output=True, text=True,
                          env=environment, timeout=300)  # fmt: skip


def test_redirected_bench_prints_plain_start_and_end_lines(small_dataset: Path, tmp_path: Path) -> None:
    out = cli("bench", "--scen", str(small_dataset), "--planner", "astar,dijkstra", "--db", str(tmp_path / "r.db"),
              "--workers", "1")  # fmt: skip
    assert out.returncode == 0, out.stderr
    lines = out.stderr.splitlines()
    assert "bench: 40 trials to run (astar 20, dijkstra 20)" in lines
    done = [line for line in lines if line.startswith("bench done:")]
    assert len(done) == 1 and "40/40 trials (100%)" in done[0] and "astar 20/20 100.0%" in done[0]
    assert "\x1b[" not in out.stderr and "━" not in out.stderr  # no bar, no terminal control codes


def test_plain_lines_come_every_interval_with_an_eta() -> None:
    keys = [resolve(spec) for spec in parse_spec_list(["astar,dijkstra"])]
    buffer = io.StringIO()
    with BenchProgress(keys, [(0, 0), (0, 0)], False, Console(file=buffer, width=300), interval_s=0.0) as bar:
        bar.start([2, 2])
        for key in (keys[0], keys[1]):
            bar.unit(key, [TrialOutcome("t", True, 5, 9, 0.001)])
    lines = buffer.getvalue().splitlines()
    assert lines[0] == "bench: 4 trials to run (astar 2, dijkstra 2)"
    assert lines[1].startswith("bench progress: 1/4 trials (25%)") and "ETA" in lines[1]
    assert "astar 1/2 100.0%" in lines[1] and "dijkstra 0/2" in lines[1]
    assert lines[-1].startswith("bench done: 2/4 trials")


def test_an_llm_plan_prints_one_line_per_turn(tmp_path: Path) -> None:
    grid = np.zeros((6, 10), dtype=bool)
    write_map(HexMap(grid, "open"), tmp_path / "open.map")
    with FakeLLMServer(greedy()) as server:
        out = cli("plan", str(tmp_path / "open.map"), "--start", "1,2", "--goal", "6,2", "--json",
                  "--planner", f"satplanner:reasoner=llm(model=M,base_url={server.url})",
                  OPENAI_API_KEY=SECRET)  # fmt: skip
    assert out.returncode == 0, out.stderr
    turns = [line for line in out.stderr.splitlines() if " turn " in line]
    assert turns[0].startswith("(1, 2)->(6, 2) turn 0: window disc 1, 1 move so far, 1 model call, ")
    assert turns[0].endswith(" s") and "s/call" in turns[0]
    assert len(turns) == 5 and "5 moves so far" in turns[-1]  # five moves east, one a turn
    assert out.stdout.startswith("{")  # stdout stays one JSON object
