"""Answers legal by construction, retries that change, and the ``choice`` mode, over real HTTP to a scripted model."""

from __future__ import annotations

import json
import queue
from pathlib import Path

import numpy as np
import pytest

from satplanner.agent.agent import Agent, AgentConfig
from satplanner.agent.reasoner import make_reasoner
from satplanner.agent.trace import read_trace
from satplanner.llm.choice import parse_choice
from satplanner.llm.grammar import legal_moves, turn_schema
from satplanner.planners import Problem, make_planner
from satplanner.sim.grid import on_grid
from satplanner.spec import Spec
from satplanner.testing.llm_server import Reply, Request, decision_json, queued, rule_oracle, uniform
from satplanner.world.hexmap import HexMap

START, GOAL = (1, 3), (10, 3)


def wall_map() -> HexMap:
    """A long wall between start and goal: the agent must expand its window and pick a side."""
    grid = np.zeros((15, 17), dtype=bool)
    grid[7, 2:13] = True
    return HexMap(grid, "wall")


def small_map() -> HexMap:
    grid = np.zeros((7, 12), dtype=bool)
    grid[3, 2] = True
    grid[2:5, 6] = True
    return HexMap(grid, "small")


def options(url: str, **extra: str) -> tuple[tuple[str, str], ...]:
    values = {"model": "fake-model", "base_url": url, "max_retries": "1", "timeout": "2.0", **extra}
    return tuple(values.items())


ACROSS = ((8, 12), (8, 2))
"""Start and goal on either side of :func:`wall_map`'s wall."""


def run(url: str, reasoner: str = "llm", hexmap: HexMap | None = None, trace: Path | None = None, **extra: str):
    planner = make_planner("satplanner", reasoner=Spec(reasoner, options(url, **extra)))
    planner.trace_to(trace)
    start, goal = ACROSS if hexmap is not None else (START, GOAL)
    try:
        return planner.plan(Problem(hexmap or small_map(), start, goal))
    finally:
        planner.close()


def test_the_turn_schema_allows_exactly_the_free_neighbours_not_yet_rejected(serve) -> None:
    server = serve(uniform(3))
    out = run(server.url, fallback="none", max_calls="40")
    decisions = [r for r in server.requests if r.kind == "decision"]
    assert decisions
    for request in decisions:
        allowed = request.schema["properties"]["moves"]["items"]["enum"]
        facts_free = [
            list(cell) for cell, state in _neighbours(request.user) if state == "free"
        ]  # what the prompt says is free, independently of the schema builder
        assert sorted(allowed) == sorted(facts_free)
    # A uniformly random legal answer is never refused as an illegal move.
    by_check = out.details["self_check"]["by_check"]
    assert by_check.get("topology", 0) == 0 and by_check.get("obstacle", 0) == 0


def _neighbours(text: str) -> list[tuple[tuple[int, int], str]]:
    import re

    rows = re.findall(r"^\s*(?:E|NE|NW|W|SW|SE) -> \((\d+), (\d+)\) (free|blocked|unknown)", text, re.M)
    return [((int(x), int(y)), state) for x, y, state in rows]


def test_a_rejected_first_move_leaves_the_enum_and_no_request_of_a_turn_repeats(serve) -> None:
    # The model answers its own cell, then the same illegal move again: the static schema cannot stop it.
    def stubborn(request: Request) -> Reply:
        return Reply(decision_json([START], rationale="the robot is already at the goal"))

    server = serve(stubborn)
    out = run(server.url, grammar="static", fallback="rule", max_calls="6")
    stats = out.details["reasoner_stats"]
    first_turn = [r for r in server.requests if r.kind == "decision"][:3]
    assert len({json.dumps(r.body, sort_keys=True) for r in first_turn}) == 3  # three different requests
    assert "this is attempt 2" in first_turn[1].user and "this is attempt 3" in first_turn[2].user
    assert stats["identical_requests"] == 0 and stats["cached"] == 0
    # Per-turn grammar: a move the model proposed and Self-Check rejected is no longer allowed on the retry.
    blocked_east = (2, 3)

    def into_the_obstacle(request: Request) -> Reply:
        return Reply(decision_json([blocked_east]))

    server2 = serve(into_the_obstacle)
    run(server2.url, grammar="turn", fallback="rule", max_calls="3")
    first = server2.requests[0].schema["properties"]["moves"]["items"]["enum"]
    assert list(blocked_east) not in first  # shown blocked: never offered


def test_turn_schema_of_a_fixed_window_requires_one_move(serve) -> None:
    answers: queue.Queue[str] = queue.Queue()
    server = serve(queued(answers))
    reasoner = rule_oracle("llm", answers, **dict(options(server.url)))
    agent = Agent(reasoner, None, AgentConfig(aow=False))
    seen: list[dict] = []
    original = reasoner._ask_model

    def spy(turn):
        seen.append(turn_schema(turn))
        assert [c for _, c in legal_moves(turn)]  # a free neighbour exists on this open map
        return original(turn)

    reasoner._ask_model = spy
    out = agent.run(*on_grid(small_map(), START, GOAL))
    reasoner.close()
    assert out.success
    assert all(s["properties"]["moves"]["minItems"] == 1 for s in seen)
    assert all(s["properties"]["window"]["properties"]["size"]["maximum"] == 1 for s in seen)


def test_the_choice_oracle_drives_exactly_rules_path_without_the_look(serve) -> None:
    answers: queue.Queue[str] = queue.Queue()
    server = serve(queued(answers))
    reasoner = rule_oracle("llm", answers, **dict(options(server.url, mode="choice")))
    out = Agent(reasoner, None, AgentConfig()).run(*on_grid(wall_map(), (8, 12), (8, 2)))
    stats = reasoner.end_trial()
    reasoner.close()
    rule = make_reasoner("rule", lookahead=0)
    alone = Agent(rule, rule, AgentConfig()).run(*on_grid(wall_map(), (8, 12), (8, 2)))
    assert out.success and out.path == alone.path and out.shown == alone.shown
    assert stats["choices"] > 0 and stats["choice_agrees"] == stats["choices"] == stats["choice_offered"]
    assert out.attribution.decisions["model_first"] == stats["choices"]  # every choice executed as the model's
    assert stats["identical_requests"] == 0


def test_choice_prompts_are_short_shuffled_and_traced(serve, tmp_path: Path) -> None:
    server = serve(uniform(1))
    out = run(server.url, mode="choice", hexmap=wall_map(), trace=tmp_path / "t.jsonl", fallback="none")
    choices = [r for r in server.requests if r.schema and "choice" in r.schema["properties"]]
    assert choices and all(len(r.prompt) < 1500 for r in choices)  # a few hundred tokens, not thousands
    assert all("moves to the goal" in r.user for r in choices)
    stats = out.details["reasoner_stats"]
    assert stats["choices"] == len(choices) and sum(stats["chosen_at"]) == len(choices)
    turns = [r for r in read_trace(tmp_path / "t.jsonl") if r["kind"] == "turn"]
    asked = [
        t for t in turns if t["attempts"][0]["decision"] and "llm" in t["attempts"][0]["decision"].get("extra", {})
    ]
    assert asked and all("offered" in t["attempts"][0]["decision"]["extra"]["llm"] for t in asked)


def test_choice_answers_are_read_or_refused_with_the_reason() -> None:
    assert parse_choice('{"choice": "B"}', ["A", "B"]) == "B"
    assert parse_choice("B", ["A", "B"]) == "B"
    refused = parse_choice('{"choice": "Z"}', ["A", "B"])
    assert not isinstance(refused, str) and "must be one of A, B" in refused.reason


def test_a_choice_trial_replays_from_its_cache_without_the_model(serve, tmp_path: Path) -> None:
    cache = str(tmp_path / "c.sqlite")
    server = serve(uniform(5))
    live = run(server.url, "hybrid", hexmap=wall_map(), mode="choice", llm_cache=cache)
    assert live.details["reasoner_stats"]["choices"] > 0
    server.stop()
    planner = make_planner(
        "satplanner", reasoner=Spec("replay", (("llm_cache", cache), ("of", "hybrid"), ("mode", "choice")))
    )
    again = planner.plan(Problem(wall_map(), *ACROSS))
    planner.close()
    assert again.path == live.path and again.search_space == live.search_space
    assert again.details["reasoner_stats"]["cached"] == again.details["reasoner_stats"]["calls"]


@pytest.mark.parametrize("moves_as", ["cells", "directions"])
def test_directions_are_offered_and_read_as_moves(serve, moves_as: str) -> None:
    server = serve(uniform(2))
    out = run(server.url, moves_as=moves_as, fallback="none", max_calls="20")
    enum = server.requests[0].schema["properties"]["moves"]["items"]["enum"]
    assert all(isinstance(v, str) for v in enum) == (moves_as == "directions")
    assert out.details["self_check"]["by_check"].get("topology", 0) == 0


def test_the_short_prompt_is_shorter(serve) -> None:
    server = serve(uniform(4))
    run(server.url, hexmap=wall_map(), fallback="none", max_calls="6")
    full = sum(len(r.prompt) for r in server.requests[:6])
    server2 = serve(uniform(4))
    run(server2.url, hexmap=wall_map(), prompt="short", fallback="none", max_calls="6")
    short = sum(len(r.prompt) for r in server2.requests[:6])
    assert short < full and all("y=" not in r.user.split("Drawing")[-1] for r in server2.requests[:6])
