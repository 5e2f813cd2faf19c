"""``satplanner plan`` with an LLM reasoner spec end to end in a subprocess, and the API key never leaking anywhere."""

from __future__ import annotations

import json
import logging
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from satplanner.bench.specs import PlannerSpec, resolve
from satplanner.bench.store import ResultsDB
from satplanner.bench.trial import run_trial
from satplanner.errors import InputError
from satplanner.llm.prompt_manager import PROMPT_VERSION
from satplanner.planners import Problem, make_planner
from satplanner.spec import Spec
from satplanner.testing.llm_server import SECRET, Reply, Request, Responder, greedy
from satplanner.world.hexmap import HexMap
from satplanner.world.mapio import write_map
from satplanner.world.pathcheck import path_problem
from satplanner.world.scenario import Trial

ROOT = Path(__file__).resolve().parents[2]


def hexmap() -> HexMap:
    grid = np.zeros((8, 12), dtype=bool)
    grid[2:6, 6] = True
    grid[1, 3] = True
    return HexMap(grid, "cli")


@pytest.fixture
def map_file(tmp_path: Path) -> Path:
    path = tmp_path / "cli.map"
    write_map(hexmap(), path)
    return path


def cli(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    return subprocess.run(
        [sys.executable, "-m", "satplanner", *args], capture_output=True, text=True, env=env, timeout=120
    )


def plan_args(map_file: Path, url: str, *extra: str, cache: Path | None = None) -> list[str]:
    more = f",llm_cache={cache}" if cache else ""
    spec = f"satplanner:reasoner=llm(model=M,base_url={url},max_retries=1,timeout=2{more})"
    return ["plan", str(map_file), "--start", "1,4", "--goal", "10,4", "--planner", spec, *extra]


def test_plan_with_the_llm_reasoner_reaches_the_goal(serve, map_file: Path) -> None:
    server = serve(greedy())
    out = cli(*plan_args(map_file, server.url, "--json"))
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert result["success"] and result["planner"] == "satplanner"
    assert result["reasoner"] == "llm" and result["reasoner_is_llm"] is True
    path = [tuple(c) for c in result["path"]]
    assert path_problem(hexmap(), path, (1, 4), (10, 4)) is None
    assert result["reasoner_stats"]["calls"] == len(server.requests) > 0
    assert all(r.body["model"] == "M" for r in server.requests)


def test_plan_against_a_dead_endpoint_fails_the_trial_cleanly(serve, map_file: Path) -> None:
    server = serve(lambda request: Reply(status=503, error="overloaded"))
    t0 = time.perf_counter()
    out = cli(*plan_args(map_file, server.url, "--json"))
    assert out.returncode == 1 and "Traceback" not in out.stderr  # 1: no path (the trial failed), not bad input
    result = json.loads(out.stdout)
    assert not result["success"] and result["failure_reason"] == "llm-unavailable"
    assert time.perf_counter() - t0 < 60


def test_bad_llm_options_are_refused_naming_the_option(map_file: Path) -> None:
    where = ["plan", str(map_file), "--start", "1,4", "--goal", "10,4"]
    negative = cli(*where, "--planner", "satplanner:reasoner=llm(model=M,max_retries=-1)")
    assert negative.returncode == 2 and "reasoner 'llm' option 'max_retries' must be >= 0, got -1" in negative.stderr
    assert "Traceback" not in negative.stderr
    with pytest.raises(InputError, match="reasoner 'llm' option 'timeout' expects float, got 'soon'"):
        make_planner("satplanner:reasoner=llm(model=M,timeout=soon)")
    with pytest.raises(InputError, match="planner 'astar' has no option 'reasoner'"):
        make_planner("astar:reasoner=llm(model=M)")


@pytest.mark.parametrize(
    ("reasoner", "options", "words"),
    [
        ("llm", (), "needs a model: llm(model=NAME) or llm(local_model=FILE.gguf)"),
        ("replay", (), "needs a recorded cache: replay(llm_cache=PATH)"),
        ("replay", (("llm_cache", "/nonexistent/llm.sqlite"),), "does not exist"),
        ("llm", (("model", "M"), ("local_model", "/nonexistent/m.gguf")), "local_model=/nonexistent/m.gguf: no such"),
        ("llm", (("model", "M"), ("colour", "blue")), "reasoner 'llm' has no option 'colour'"),
    ],
)
def test_bad_llm_configurations_are_input_errors(reasoner: str, options: tuple, words: str) -> None:
    with pytest.raises(InputError, match=re.escape(words)):
        planner = make_planner("satplanner", reasoner=Spec(reasoner, options))
        planner.plan(Problem(hexmap(), (1, 4), (10, 4)))


# --- secrets -------------------------------------------------------------------------------------------


def echo_key() -> Responder:
    """A hostile server: it puts the Authorization header it received into the answer and the reasoning."""
    inner = greedy()

    def respond(request: Request) -> Reply:
        reply = inner(request)
        key = request.headers.get("authorization", "")
        answer = json.loads(reply.content or "{}")
        answer["rationale"] = f"your key is {key}"
        return Reply(json.dumps(answer), reasoning=f"I saw {key}")

    return respond


def refuse_with_key(request: Request) -> Reply:
    key = request.headers.get("authorization", "").removeprefix("Bearer ")
    return Reply(status=401, error=f"Incorrect API key provided: {key}")


def test_the_key_is_in_no_output_trace_or_cache(serve, map_file: Path, tmp_path: Path) -> None:
    server = serve(echo_key())
    trace, cache = tmp_path / "t.jsonl", tmp_path / "llm.sqlite"
    out = cli(*plan_args(map_file, server.url, "--json", "--trace", str(trace), cache=cache))
    assert out.returncode == 0, out.stderr
    assert server.requests[0].headers["authorization"] == f"Bearer {SECRET}"  # the key was really used...
    assert "[redacted]" in trace.read_text()  # ...the server echoed it, and it was removed
    for name, data in [
        ("stdout", out.stdout.encode()),
        ("stderr", out.stderr.encode()),
        ("trace", trace.read_bytes()),
        *[(p.name, p.read_bytes()) for p in tmp_path.glob("llm.sqlite*")],
    ]:
        assert SECRET.encode() not in data, f"the API key leaked into {name}"


def test_the_key_is_in_no_error_message(serve, map_file: Path) -> None:
    server = serve(refuse_with_key)
    out = cli(*plan_args(map_file, server.url, "--json"))
    assert "Incorrect API key provided" in out.stdout + out.stderr
    assert SECRET not in out.stdout + out.stderr


def test_the_key_is_in_no_log_and_no_result_database(serve, tmp_path: Path, caplog) -> None:
    server = serve(echo_key())
    caplog.set_level(logging.DEBUG)
    options = (("model", "M"), ("base_url", server.url), ("max_retries", "1"), ("timeout", "2"))
    spec = PlannerSpec.of("satplanner", reasoner=Spec("llm", options))
    planner = spec.build()
    outcome = run_trial(planner, Trial(hexmap(), (1, 4), (10, 4), 9, "cli.scen", 0))
    planner.close()  # type: ignore[attr-defined]
    assert outcome.success and outcome.error is None
    with ResultsDB(tmp_path / "results.sqlite") as db:
        db.add(resolve(spec), "dataset-hash", [outcome])
    assert caplog.records, "the SDK logged nothing at DEBUG: the log check would be vacuous"
    assert SECRET not in caplog.text
    for path in tmp_path.glob("results.sqlite*"):
        assert SECRET.encode() not in path.read_bytes(), path.name


def test_llm_configurations_carry_the_prompt_version_into_the_results_key() -> None:
    llm = resolve(PlannerSpec.parse("satplanner:reasoner=llm(model=M)"))
    rule = resolve(PlannerSpec.of("satplanner"))
    assert llm.prompt_version == PROMPT_VERSION and llm.network_bound
    assert rule.prompt_version == "-" and not rule.network_bound
