"""Whole trials with the ``llm``, ``hybrid`` and ``replay`` reasoners against a scripted server over real HTTP.

In every case the executed path stays valid, Self-Check rejections, retries and fallbacks
happen as specified, the trace records them, and nothing is left running.
"""

from __future__ import annotations

import itertools
import json
import queue
import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from figure_checks import assert_real_figure
from satplanner.agent.agent import Agent, AgentConfig
from satplanner.agent.reasoner import make_reasoner
from satplanner.agent.trace import TraceView, TraceWriter, read_trace
from satplanner.agent.trace_render import _title
from satplanner.errors import InputError
from satplanner.failure import FailureKind
from satplanner.llm.turn_view import render_llm_turn, turn_text
from satplanner.planners import PlanResult, Problem, make_planner
from satplanner.sim.grid import on_grid
from satplanner.spec import Spec
from satplanner.testing.llm_server import (
    Reply,
    Request,
    decision_json,
    fenced,
    greedy,
    greedy_move,
    queued,
    read_prompt,
    rule_oracle,
    scripted,
)
from satplanner.world.hexgrid import direction_between
from satplanner.world.hexmap import HexMap
from satplanner.world.pathcheck import path_problem

START, GOAL = (1, 3), (10, 3)


def small_map() -> HexMap:
    """12x7, with an obstacle right east of the start and a short wall further on."""
    grid = np.zeros((7, 12), dtype=bool)
    grid[3, 2] = True
    grid[2:5, 6] = True
    return HexMap(grid, "small")


def wall_map() -> HexMap:
    """A long wall between start and goal: the agent must expand its window and pick a side."""
    grid = np.zeros((15, 17), dtype=bool)
    grid[7, 2:13] = True
    return HexMap(grid, "wall")


def options(url: str, **extra: str) -> tuple[tuple[str, str], ...]:
    values = {"model": "fake-model", "base_url": url, "max_retries": "1", "timeout": "1.0", **extra}
    return tuple(values.items())


def plan(
    url: str,
    reasoner: str = "llm",
    hexmap: HexMap | None = None,
    start: tuple[int, int] = START,
    goal: tuple[int, int] = GOAL,
    trace: Path | None = None,
    **extra: str,
) -> PlanResult:
    planner = make_planner("satplanner", reasoner=Spec(reasoner, options(url, **extra)))
    planner.trace_to(trace)  # type: ignore[attr-defined]
    try:
        return planner.plan(Problem(hexmap or small_map(), start, goal))
    finally:
        planner.close()  # type: ignore[attr-defined]


def assert_valid_execution(result: PlanResult, hexmap: HexMap, start: tuple[int, int]) -> None:
    """The executed path never breaks and never enters an obstacle, whatever the outcome."""
    executed = result.path if result.success else [tuple(c) for c in result.details["executed_path"]]
    assert executed[0] == start
    for a, b in itertools.pairwise(executed):
        assert direction_between(a, b) is not None, f"broken path {a} -> {b}"
        assert hexmap.is_free(b), f"entered obstacle {b}"
    if result.success:
        assert path_problem(hexmap, result.path, start, GOAL if hexmap.name == "small" else result.path[-1]) is None


def turns(trace: Path) -> list[dict[str, Any]]:
    return [r for r in read_trace(trace) if r["kind"] == "turn"]


def no_leftover_threads() -> None:
    alive = [t.name for t in threading.enumerate() if t is not threading.main_thread() and not t.daemon]
    assert not alive, alive


# --- answers that work -------------------------------------------------------------------------------


def test_a_correct_answer_reaches_the_goal_and_the_trace_has_the_llm_fields(serve, tmp_path: Path) -> None:
    server = serve(greedy())
    result = plan(server.url, trace=tmp_path / "t.jsonl")
    assert result.success and result.failure_reason is None
    assert_valid_execution(result, small_map(), START)
    stats = result.details["reasoner_stats"]
    assert stats["calls"] == len(server.requests) and stats["parse_failures"] == 0
    assert stats["prompt_tokens"] > 0 and stats["latency_s"] > 0 and stats["prompt_version"]
    first = turns(tmp_path / "t.jsonl")[0]["attempts"][0]
    llm = first["decision"]["extra"]["llm"]
    assert "YOU ARE AT (1, 3)" in llm["prompt"] and llm["answer"].startswith("{")
    assert llm["parsed"]["moves"] and llm["latency_s"] > 0 and llm["prompt_tokens"] > 0
    assert first["verdicts"] == []
    no_leftover_threads()


def test_an_answer_in_a_code_fence_is_read(serve) -> None:
    server = serve(fenced(greedy()))
    result = plan(server.url)
    assert result.success and result.details["self_check"]["rejections"] == 0


def test_reasoning_content_is_recorded(serve, tmp_path: Path) -> None:
    inner = greedy()

    def with_thoughts(request: Request) -> Reply:
        reply = inner(request)
        reply.reasoning = "The goal is east; the east neighbour is blocked, so I go round."
        return reply

    server = serve(with_thoughts)
    plan(server.url, trace=tmp_path / "t.jsonl")
    llm = turns(tmp_path / "t.jsonl")[0]["attempts"][0]["decision"]["extra"]["llm"]
    assert llm["reasoning"].startswith("The goal is east")


def test_a_local_r1_distill_thinks_before_its_json_and_the_thinking_is_kept(serve, tmp_path: Path) -> None:
    inner = greedy()

    def thinker(request: Request) -> Reply:
        reply = inner(request)
        reply.content = "<think>East is blocked; I step round it.</think>\n" + (reply.content or "")
        return reply

    server = serve(thinker)
    result = plan(server.url, model="deepseek-r1:7b", trace=tmp_path / "t.jsonl")
    assert result.success and result.details["attribution"]["decided_by"] == "model"
    assert all("response_format" not in r.body for r in server.requests)  # no grammar that forbids thinking
    llm = turns(tmp_path / "t.jsonl")[0]["attempts"][0]["decision"]["extra"]["llm"]
    assert llm["reasoning"] == "East is blocked; I step round it." and llm["answer"].startswith("{")


# --- answers Self-Check must reject ----------------------------------------------------------------


def move_to(pick: Any) -> Any:
    """A responder answering with the cell ``pick(facts)``."""

    def respond(request: Request) -> Reply:
        facts = read_prompt(request.user)
        return Reply(decision_json([pick(facts)]))

    return respond


def blocked_neighbour(facts: Any) -> tuple[int, int]:
    return next(c for c, s in facts.neighbours.values() if s == "blocked")


def off_map_neighbour(facts: Any) -> tuple[int, int]:
    return next(c for c, s in facts.neighbours.values() if s == "off the map")


def two_away(facts: Any) -> tuple[int, int]:
    return facts.position[0], facts.position[1] + 2


def hallucinated_claim(request: Request) -> Reply:
    facts = read_prompt(request.user)
    free = [c for c, s in facts.neighbours.values() if s == "free"]
    return Reply(decision_json([greedy_move(facts, set())], obstacles=[free[-1]]))


@pytest.mark.parametrize(
    ("bad", "start", "check", "words"),
    [
        (move_to(blocked_neighbour), START, "obstacle", "enters a known obstacle"),
        (move_to(off_map_neighbour), (0, 3), "topology", "leaves the map"),
        (move_to(two_away), START, "topology", "is not a neighbour"),
        (hallucinated_claim, START, "claim", "claimed obstacle"),
        (lambda r: Reply("{'moves': [[2, 3]"), START, "parse", "could not be read"),
        (lambda r: Reply(""), START, "parse", "empty answer"),
        (
            lambda r: Reply('{"moves": [[2, 2]], "window": {', finish_reason="length"),
            START,
            "parse",
            "cut off at the token limit",
        ),
    ],
    ids=[
        "into-obstacle",
        "off-the-map",
        "not-a-neighbour",
        "hallucinated-obstacle",
        "malformed-json",
        "empty",
        "cut-off",
    ],
)
def test_bad_answers_are_rejected_fed_back_and_retried(serve, tmp_path: Path, bad, start, check, words) -> None:
    server = serve(scripted(bad))
    result = plan(server.url, start=start, trace=tmp_path / "t.jsonl")
    assert result.success
    assert_valid_execution(result, small_map(), start)
    assert result.details["self_check"]["by_check"] == {check: 1}
    assert result.details["self_check"]["fallbacks"] == 0
    first = turns(tmp_path / "t.jsonl")[0]["attempts"]
    assert len(first) == 2 and first[0]["verdicts"][0]["check"] == check
    assert words in first[0]["verdicts"][0]["reason"]
    rejected = first[0]["decision"]["extra"] if first[0]["decision"] else first[0]["extra"]
    assert "YOU ARE AT" in rejected["llm"]["prompt"] and "answer" in rejected["llm"]  # the trace keeps both
    retry_prompt = first[1]["decision"]["extra"]["llm"]["prompt"]
    assert "SELF-CHECK rejected" in retry_prompt and words in retry_prompt


# --- attribution: who decided -------------------------------------------------------------------


def rejected_then_accepted() -> object:
    """Every turn: first a move two cells away (a broken path), then, after the feedback, a good one."""
    good = greedy()

    def respond(request: Request) -> Reply:
        if request.kind == "decision" and "SELF-CHECK rejected" not in request.user:
            x, y = read_prompt(request.user).position
            return Reply(f'{{"moves": [[{x}, {y + 2}]], "rationale": "jump"}}')
        return good(request)

    return respond


def always_wrong(request: Request) -> Reply:
    return Reply("I am not sure where to go.")


def attribution(result) -> dict:
    return result.details["attribution"]


def test_accepted_answers_are_the_model_s_decisions(serve) -> None:
    result = plan(serve(greedy()).url)
    a = attribution(result)
    turns = result.details["turns"]
    assert result.success and a["decided_by"] == "model" and result.details["reasoner_is_llm"] is True
    assert a["decisions"]["model_first"] == turns and a["decisions"]["model_feedback"] == 0
    assert a["moves"]["model_first"] == len(result.path) - 1
    assert a["model_decision_share"] == 1.0 and a["model_move_share"] == 1.0


def test_answers_accepted_after_feedback_are_counted_by_attempt(serve, tmp_path: Path) -> None:
    result = plan(serve(rejected_then_accepted()).url, trace=tmp_path / "t.jsonl")
    a = attribution(result)
    turns = result.details["turns"]
    assert result.success and a["decided_by"] == "model"
    assert a["decisions"]["model_feedback"] == turns and a["decisions"]["model_first"] == 0
    assert a["feedback_attempts"] == {"2": turns}
    traced = [r for r in read_trace(tmp_path / "t.jsonl") if r["kind"] == "turn"]
    assert {(t["decided_by"], t["accepted_attempt"]) for t in traced} == {("model_feedback", 2)}


def test_always_rejected_answers_with_fallback_rule_are_reported_as_rule(serve, tmp_path: Path) -> None:
    result = plan(serve(always_wrong).url, trace=tmp_path / "t.jsonl", fallback="rule")
    assert result.success  # rule finishes the trial ...
    assert_valid_execution(result, small_map(), START)
    a = attribution(result)
    turns = result.details["turns"]
    assert a["decisions"]["rule_fallback"] == turns and a["model_decision_share"] == 0.0  # ... and says so
    assert a["decided_by"] == "rule" and result.details["reasoner_is_llm"] is False
    assert result.details["fallback"] == "rule"
    sc = result.details["self_check"]
    assert sc["fallbacks"] == turns and sc["rejections"] == 3 * turns  # 1 try + 2 retries per turn
    assert result.details["reasoner_stats"]["parse_failures"] == 3 * turns
    title = _title(TraceView(tmp_path / "t.jsonl"))
    assert "rule fallback 100% of decisions" in title and "(LLM)" not in title


def test_fallback_none_ends_the_trial_as_self_check_exhausted(serve, tmp_path: Path) -> None:
    server = serve(always_wrong)
    result = plan(server.url, trace=tmp_path / "t.jsonl")  # the default: no hidden rule
    assert not result.success and result.details["fallback"] is None
    assert result.failure_kind is FailureKind.SELF_CHECK_EXHAUSTED
    assert "all 3 answers of turn 0 rejected" in result.failure_reason
    assert len(server.requests) == 3 and attribution(result)["decided_by"] == "none"
    assert read_trace(tmp_path / "t.jsonl")[-1]["failure_reason"] == result.failure_reason


def test_repeated_reasons_are_fed_back_once(serve) -> None:
    server = serve(always_wrong)
    plan(server.url)
    last = server.requests[-1].user
    assert last.count("no JSON object in the answer") == 1


def test_hybrid_fast_turns_are_rule_s_and_a_replan_asks_the_model(serve, tmp_path: Path) -> None:
    """Turn 0 is a (first) plan whose move does not get closer to the goal — the obstacle east of the
    start forces a sideways step — so hybrid must ask the model, not take rule's move silently."""
    server = serve(greedy())
    result = plan(server.url, reasoner="hybrid", trace=tmp_path / "t.jsonl")
    traced = [r for r in read_trace(tmp_path / "t.jsonl") if r["kind"] == "turn"]
    assert traced[0]["decided_by"] == "model_first" and server.requests[0].kind == "decision"
    a = attribution(result)
    assert a["decisions"]["rule_fast"] == result.details["reasoner_stats"]["rule_turns"] > 0
    assert a["decisions"]["model_first"] > 0 and a["decided_by"] == "model+rule"
    assert result.details["reasoner_is_llm"] is False
    assert result.success and result.path[-1] == GOAL


def frontier_asker(request: Request) -> Reply:
    """A model doing what an adaptive-window prompt says at a wall: ask for a frontier window, do not move."""
    facts = read_prompt(request.user)
    blocked = [c for c, state in facts.neighbours.values() if state == "blocked"]
    contact = list(blocked[0]) if blocked else list(facts.position)
    window = {"size": 2, "mode": "frontier", "contact": contact, "side": "both"}
    return Reply(json.dumps({"moves": [], "window": window, "rationale": "explore the wall"}))


def test_without_aow_the_prompt_says_so_and_a_window_request_without_a_move_is_a_stall(serve) -> None:
    server = serve(frontier_asker)
    planner = make_planner("satplanner", reasoner=Spec("llm", options(server.url)), aow=False)
    result = planner.plan(Problem(small_map(), START, GOAL))
    planner.close()  # type: ignore[attr-defined]
    system = server.requests[0].messages[0]["content"]
    assert "Your window is fixed" in system and "contact = the blocked neighbour" not in system
    assert result.failure_kind is FailureKind.SELF_CHECK_EXHAUSTED
    assert "window is fixed" in result.failure_reason and len(server.requests) == 3  # not 56 calls and 0 moves


def test_model_calls_per_trial_are_bounded(serve) -> None:
    server = serve(greedy())
    result = plan(server.url, max_calls="3")
    assert not result.success and result.failure_kind is FailureKind.LLM_CALL_LIMIT
    assert result.failure_reason.startswith("llm-call-limit: 3 model calls")
    assert len(server.requests) == 3 and result.details["reasoner_stats"]["calls"] == 3


def test_per_trial_usage_latency_and_cost(serve) -> None:
    server = serve(greedy())
    result = plan(server.url, price_in="2.5", price_out="10")
    stats = result.details["reasoner_stats"]
    assert len(stats["call_latencies_s"]) == stats["calls"] == len(server.requests)
    assert 0 < stats["latency_median_s"] <= stats["latency_p95_s"] <= max(stats["call_latencies_s"])
    expected = (stats["prompt_tokens"] * 2.5 + stats["completion_tokens"] * 10) / 1e6
    assert stats["cost_usd"] == pytest.approx(expected) and stats["wall_s"] > 0
    assert plan(server.url).details["reasoner_stats"]["cost_usd"] is None  # no price given: no cost figure


def test_prices_do_not_change_the_stored_configuration() -> None:
    with_prices = make_planner("satplanner:reasoner=replay(llm_cache=c,price_in=3,price_out=12)")
    without = make_planner("satplanner:reasoner=replay(llm_cache=c)")
    assert with_prices.config() == without.config()


def test_template_text_is_never_stored_as_a_fact(serve, tmp_path: Path) -> None:
    echo = json.dumps(
        {
            "verified_patterns": "text, at most 200 characters: the obstacle shapes you have confirmed",
            "hypotheses": "a wall runs north of (6, 2)",
            "key_decision_points": [],
        }
    )
    server = serve(scripted(then=greedy()))
    server.responder = lambda r: Reply(echo) if r.kind == "summary" else greedy()(r)
    planner = make_planner("satplanner", reasoner=Spec("llm", options(server.url)), summary_interval=3)
    planner.trace_to(tmp_path / "t.jsonl")  # type: ignore[attr-defined]
    planner.plan(Problem(small_map(), START, GOAL))
    planner.close()  # type: ignore[attr-defined]
    summary = next(r for r in read_trace(tmp_path / "t.jsonl") if r["kind"] == "summary")
    texts = [p["description"] for p in summary["verified_patterns"]] + [h["text"] for h in summary["hypotheses"]]
    assert "model: a wall runs north of (6, 2)" in texts
    assert not any("obstacle shapes you have confirmed" in t for t in texts)


# --- the endpoint misbehaves ---------------------------------------------------------------------------


def test_rate_limit_then_success(serve, tmp_path: Path) -> None:
    server = serve(scripted(Reply(status=429, headers={"retry-after-ms": "10"})))
    result = plan(server.url, trace=tmp_path / "t.jsonl")
    assert result.success and result.details["reasoner_stats"]["retries"] == 1
    assert turns(tmp_path / "t.jsonl")[0]["attempts"][0]["decision"]["extra"]["llm"]["retries"] == 1


@pytest.mark.parametrize(
    ("responder", "kwargs"),
    [
        (lambda r: Reply(status=500, error="internal error"), {}),
        (lambda r: Reply("{}", delay_s=2.0), {"timeout": "0.3", "max_retries": "0"}),
    ],
    ids=["500-forever", "timeout"],
)
def test_an_endpoint_that_stays_down_ends_the_trial_as_llm_unavailable(serve, tmp_path, responder, kwargs) -> None:
    server = serve(responder)
    result = plan(server.url, trace=tmp_path / "t.jsonl", **kwargs)
    assert not result.success and result.failure_reason == "llm-unavailable"
    assert result.failure_kind is FailureKind.LLM_UNAVAILABLE
    assert_valid_execution(result, small_map(), START)
    assert read_trace(tmp_path / "t.jsonl")[-1]["failure_kind"] == "llm-unavailable"
    no_leftover_threads()


def test_a_server_that_dies_mid_trial(serve) -> None:
    server = serve(greedy(), die_after=4)
    result = plan(server.url)
    assert not result.success and result.failure_reason == "llm-unavailable"
    executed = result.details["executed_path"]
    assert len(executed) >= 4  # it moved while the server was up
    assert_valid_execution(result, small_map(), START)


def test_a_server_without_structured_output_still_works(serve) -> None:
    server = serve(greedy(), reject_schema=True)
    result = plan(server.url)
    assert result.success
    assert result.details["reasoner_stats"]["structured"] == 0
    assert sum("response_format" in r.body for r in server.requests) == 1


# --- model-side memory -----------------------------------------------------------------------------


def test_the_model_writes_the_state_summary(serve, tmp_path: Path) -> None:
    server = serve(greedy())
    planner = make_planner("satplanner", reasoner=Spec("llm", options(server.url)), summary_interval=3)
    planner.trace_to(tmp_path / "t.jsonl")  # type: ignore[attr-defined]
    result = planner.plan(Problem(small_map(), START, GOAL))
    planner.close()  # type: ignore[attr-defined]
    summaries = [r for r in read_trace(tmp_path / "t.jsonl") if r["kind"] == "summary"]
    assert summaries and all(s["author"] == "llm" for s in summaries)
    assert any("model: open space ahead" in h["text"] for h in summaries[0]["hypotheses"])
    assert result.details["reasoner_stats"]["summaries"] == len(summaries)
    summary_requests = [r for r in server.requests if r.kind == "summary"]
    assert len(summary_requests) == len(summaries)
    assert summary_requests[0].schema_name == "summary"


# --- replay and hybrid ------------------------------------------------------------------------------


def test_replay_reproduces_a_recorded_trial_exactly(serve, tmp_path: Path) -> None:
    server = serve(greedy())
    cache = str(tmp_path / "llm.sqlite")
    recorded = plan(server.url, trace=tmp_path / "rec.jsonl", llm_cache=cache)
    n_requests = len(server.requests)
    server.stop()
    planner = make_planner("satplanner", reasoner=Spec("replay", (("llm_cache", cache),)))
    planner.trace_to(tmp_path / "rep.jsonl")  # type: ignore[attr-defined]
    replayed = planner.plan(Problem(small_map(), START, GOAL))
    planner.close()  # type: ignore[attr-defined]
    assert replayed.success and replayed.path == recorded.path
    assert len(server.requests) == n_requests  # nothing was sent
    rec, rep = turns(tmp_path / "rec.jsonl"), turns(tmp_path / "rep.jsonl")
    decisions = [[t["attempts"][-1]["decision"]["moves"] for t in trace] for trace in (rec, rep)]
    assert decisions[0] == decisions[1]
    assert [t["window"] for t in rec] == [t["window"] for t in rep]
    assert all(t["attempts"][-1]["decision"]["extra"]["llm"]["cached"] for t in rep)


def test_replay_miss_names_the_turn(serve, tmp_path: Path) -> None:
    server = serve(greedy())
    cache = str(tmp_path / "llm.sqlite")
    plan(server.url, llm_cache=cache)
    planner = make_planner("satplanner", reasoner=Spec("replay", (("llm_cache", cache),)))
    result = planner.plan(Problem(small_map(), START, (10, 5)))  # another goal: the first prompt differs
    planner.close()  # type: ignore[attr-defined]
    assert not result.success and result.failure_kind is FailureKind.REPLAY_MISS
    assert result.failure_reason.startswith("replay-miss") and "turn 0 attempt 1" in result.failure_reason
    assert f"the cache {cache} holds no answer" in result.failure_reason  # names the cache the user gave
    assert "record it first with reasoner=llm(llm_cache=PATH" in result.failure_reason


def test_hybrid_makes_fewer_calls_than_llm_on_the_same_trial(serve) -> None:
    counts = {}
    for kind in ("llm", "hybrid"):
        answers: queue.Queue[str] = queue.Queue()
        server = serve(queued(answers))
        reasoner = rule_oracle(kind, answers, **dict(options(server.url)))
        agent = Agent(reasoner, make_reasoner("rule"), AgentConfig())
        out = agent.run(*on_grid(wall_map(), (8, 12), (8, 2)))
        reasoner.close()
        assert out.success and out.self_check["rejections"] == 0
        counts[kind] = (out.reasoner["calls"], out.path)
    assert counts["hybrid"][0] < counts["llm"][0] / 2
    assert counts["hybrid"][1] == counts["llm"][1]  # the same decisions, from rule, either way


def test_rule_oracle_answers_make_the_llm_path_equal_to_rule(serve) -> None:
    answers: queue.Queue[str] = queue.Queue()
    server = serve(queued(answers))
    reasoner = rule_oracle("llm", answers, **dict(options(server.url)))
    llm_out = Agent(reasoner, make_reasoner("rule"), AgentConfig()).run(*on_grid(wall_map(), (8, 12), (8, 2)))
    reasoner.close()
    # An LLM's answer cannot ask for the look budget, so the model's path is rule's without it.
    rule = make_reasoner("rule", lookahead=0)
    rule_out = Agent(rule, rule, AgentConfig()).run(*on_grid(wall_map(), (8, 12), (8, 2)))
    assert llm_out.path == rule_out.path and llm_out.shown == rule_out.shown
    assert llm_out.window["frontier_turns"] > 0  # the frontier decisions went through the model path too


def test_trace_writer_is_closed_and_reusable(serve, tmp_path: Path) -> None:
    server = serve(greedy())
    trace = TraceWriter(tmp_path / "t.jsonl")
    reasoner = make_reasoner("llm", **dict(options(server.url)))
    Agent(reasoner, make_reasoner("rule"), AgentConfig()).run(*on_grid(small_map(), START, GOAL), trace=trace)
    reasoner.close()
    trace.close()
    assert read_trace(tmp_path / "t.jsonl")[-1]["kind"] == "result"


def test_a_traced_turn_is_drawn_beside_its_prompt_and_answer(serve, tmp_path: Path) -> None:
    server = serve(scripted(lambda r: Reply("")))
    plan(server.url, trace=tmp_path / "t.jsonl")
    lines = turn_text(turns(tmp_path / "t.jsonl")[0])
    text = "\n".join(lines)
    assert "proposal 1 by llm: parse" in text and "empty answer" in text
    assert "YOU ARE AT (1, 3)" in text and '"moves": [[' in text and "proposal 2 by llm: accepted" in text
    out = render_llm_turn(tmp_path / "t.jsonl", 0, tmp_path / "turn.png")
    assert_real_figure(out)
    with pytest.raises(InputError, match="--turn 999"):
        render_llm_turn(tmp_path / "t.jsonl", 999, tmp_path / "x.png")


def test_one_reasoner_serves_parallel_trials(serve) -> None:
    """The benchmark runs LLM trials in threads that share one planner: per-trial state must not mix."""
    server = serve(greedy())
    planner = make_planner("satplanner", reasoner=Spec("hybrid", options(server.url)))
    goals = [(10, 3), (10, 5), (9, 1), (11, 6)]
    alone = {g: planner.plan(Problem(small_map(), START, g)) for g in goals}
    with ThreadPoolExecutor(4) as pool:
        results = pool.map(lambda g: planner.plan(Problem(small_map(), START, g)), goals)
        together = dict(zip(goals, results, strict=True))
    planner.close()  # type: ignore[attr-defined]
    for g in goals:
        a, b = alone[g], together[g]
        assert b.success and b.path == a.path
        sa, sb = a.details["reasoner_stats"], b.details["reasoner_stats"]
        assert (sb["llm_turns"], sb["rule_turns"], sb["calls"]) == (sa["llm_turns"], sa["rule_turns"], sa["calls"])
