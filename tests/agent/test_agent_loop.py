"""The agent's loop record by record: what the trace holds for the trial, each turn and the result; what Memory
is told of each turn; how a trial ends when the reasoner is unavailable, every answer is rejected, a budget runs
out or a move fails; the per-turn progress lines of a model's trials; the outcome's details."""

from __future__ import annotations

import dataclasses
import itertools
import logging
import statistics

import numpy as np
import pytest

from satplanner.agent import agent as agent_module
from satplanner.agent.agent import Agent, AgentConfig, _Episode, _no_decision
from satplanner.agent.memory import Hypothesis, ObstaclePattern
from satplanner.agent.reasoner import Decision, Reasoner, ReasonerUnavailable, TurnInput
from satplanner.agent.rule import RuleReasoner
from satplanner.agent.selfcheck import Attempt, CheckedDecision, Verdict
from satplanner.agent.trace import TraceWriter, read_trace
from satplanner.agent.window import BOUND, BOUNDARY, NEGATIVE, POSITIVE, Frontier, FrontierTrace, WindowRequest
from satplanner.failure import FailureKind
from satplanner.sim.executor import MoveReport, MoveStatus, NavigationProblem
from satplanner.sim.grid import GridExecutor, on_grid
from satplanner.world.hexmap import HexMap


class Recording(Reasoner):
    """``rule``'s decisions (or ``answer``'s), with every input kept; ``fail_at``: unavailable from that turn on."""

    name = "recording"

    def __init__(self, answer=None, fail_at: int | None = None, is_llm: bool = False, reads: bool = False) -> None:
        self.rule = RuleReasoner()
        self.answer = answer
        self.fail_at = fail_at
        self.is_llm = is_llm
        self.reads_local_memories = reads
        self.inputs: list[TurnInput] = []
        self.decisions: list[Decision] = []

    def begin_trial(self, start, goal, map_size) -> None:
        self.rule.begin_trial(start, goal, map_size)

    def decide(self, turn: TurnInput) -> Decision:
        self.inputs.append(turn)
        if self.fail_at is not None and turn.turn >= self.fail_at:
            raise ReasonerUnavailable(FailureKind.LLM_UNAVAILABLE, "connection refused", "llm-unavailable: down")
        decision = self.answer(turn) if self.answer is not None else self.rule.decide(turn)
        self.decisions.append(decision)
        return decision


def jump(t: TurnInput) -> Decision:
    """A move two cells east: never a neighbour."""
    return Decision(((t.position[0] + 2, t.position[1]),), WindowRequest(1), "jump")


def wall_map() -> HexMap:
    grid = np.zeros((14, 16), dtype=bool)
    grid[6, 3:12] = True
    return HexMap(grid, "wall")


def trial(reasoner: Reasoner, fallback: Reasoner | None, tmp_path=None, start=(7, 10), goal=(7, 2), **config):
    agent = Agent(reasoner, fallback, AgentConfig(**config))
    trace = TraceWriter(tmp_path / "t.jsonl", wall_map()) if tmp_path is not None else None
    out = agent.run(*on_grid(wall_map(), start, goal, agent.config.lidar_range), trace=trace)
    if trace is not None:
        trace.close()
    return out, (read_trace(tmp_path / "t.jsonl") if tmp_path is not None else [])


def test_the_trace_holds_the_trial_each_turn_and_the_result(tmp_path) -> None:
    reasoner = Recording()
    out, records = trial(reasoner, RuleReasoner(), tmp_path, summary_interval=4)
    trial_record, *turns_and_summaries, result = records
    cfg = AgentConfig(summary_interval=4)
    assert trial_record["kind"] == "trial"
    assert (trial_record["start"], trial_record["goal"], trial_record["reasoner"], trial_record["is_llm"]) == (
        [7, 10], [7, 2], "recording", False,
    )  # fmt: skip
    assert trial_record["fallback"] == "rule" and trial_record["config"] == dataclasses.asdict(cfg)
    turns = [r for r in turns_and_summaries if r["kind"] == "turn"]
    summaries = [r for r in turns_and_summaries if r["kind"] == "summary"]
    assert out.success and [t["turn"] for t in turns] == list(range(out.turns)) == [i.turn for i in reasoner.inputs]
    steps = 0
    for t, given, decision in zip(turns, reasoner.inputs, reasoner.decisions, strict=True):
        assert t["position"] == list(given.position) and t["steps"] == given.steps == steps
        assert (t["decided_by"], t["accepted_attempt"], t["fell_back"]) == ("deterministic", 1, False)
        assert len(t["attempts"]) == 1 and t["moves"] == [m for m in t["moves"] if m["ok"]]
        assert [m["target"] for m in t["moves"]] == [list(c) for c in decision.moves]
        assert set(t["timing"]) == {"decide_s", "turn_s"} and 0 <= t["timing"]["decide_s"] <= t["timing"]["turn_s"]
        assert t["memory"]["summary_turn"] == (None if given.memory.summary is None else given.memory.summary.turn)
        assert t["memory"]["recent_turns"] == len(given.memory.recent)
        steps += len(t["moves"])
    assert [t["timing"]["decide_s"] for t in turns] == out.decision_times
    assert any(t["memory"]["retrieved"] for t in turns)  # a traced trial lists the local memories near the robot
    for before, after in itertools.pairwise(turns):
        assert before["next_window"] == {"size": after["window"]["size"], "mode": after["window"]["mode"]}
    assert [s["turn"] for s in summaries] == [3, 7, 11, 15][: len(summaries)] and out.memory["summaries"] == len(
        summaries
    )
    # the key decision points: each window change (the answer's window is not the one asked before), each side
    # chosen at a frontier, at the turn and cell it was made, with the answer's words
    points, asked, changes, sides = summaries[-1]["key_decision_points"], {"size": 1, "mode": "disc"}, [], []
    for t in turns:
        answer = t["attempts"][-1]["decision"]
        if (answer["window"]["size"], answer["window"]["mode"]) != (asked["size"], asked["mode"]):
            changes.append({"turn": t["turn"], "position": t["position"], "kind": "window",
                            "text": answer["window"]["reason"]})  # fmt: skip
        if answer["side"] is not None:
            sides.append({"turn": t["turn"], "position": t["position"], "kind": "side-choice",
                          "text": answer["rationale"]})  # fmt: skip
        asked = t["next_window"]
    assert sorted(points, key=lambda p: (p["turn"], p["kind"])) == sorted(
        changes + sides, key=lambda p: (p["turn"], p["kind"])
    )
    assert changes and sides
    (pattern,) = summaries[-1]["verified_patterns"]  # the wall, explored to the window's bound both ways
    assert pattern["description"] == "continuous obstacle at (7, 6) (positive bound, negative bound)"
    assert pattern["boundaries"] == [] and [7, 6] in pattern["cells"]
    assert [h["text"] for h in summaries[-1]["hypotheses"]] == [
        "the obstacle may continue positive beyond (2, 6) (cell (2, 5) not seen by the sensors)",
        "the obstacle may continue negative beyond (11, 7) (cell (12, 6) not seen by the sensors)",
    ]
    assert [h["cells"] for h in summaries[-1]["hypotheses"]] == [[[2, 6]], [[11, 7]]]
    assert result["kind"] == "result" and result["success"] and result["failure_kind"] is None
    assert result["path"] == [list(c) for c in out.path] and result["search_space"] == len(out.shown)
    assert {k: result[k] for k in out.details()} == out.details()


def test_memory_is_told_each_turn_as_it_happened() -> None:
    reasoner = Recording(reads=True)
    out, _ = trial(reasoner, RuleReasoner(), summary_interval=100, relevance_threshold=1.0)
    for i, given in enumerate(reasoner.inputs[1:], start=1):
        last = given.memory.recent[-1]
        before = reasoner.inputs[i - 1]
        assert (last.turn, last.position, last.rationale, last.rejections) == (
            i - 1, before.position, reasoner.decisions[i - 1].rationale, (),
        )  # fmt: skip
        assert last.moves == reasoner.decisions[i - 1].moves[: len(last.moves)] and last.window == before.window
        assert all(r.entry.cell == given.position for r in given.memory.retrieved)  # relevance 1: its own cell only
    assert out.success and out.memory == {"enabled": True, "summaries": 0}


def test_a_fallback_turn_is_remembered_as_the_fallback_s_with_the_rejections(tmp_path) -> None:
    seen: list[TurnInput] = []

    class Watching(RuleReasoner):
        """``rule`` as the fallback, keeping what it is shown."""

        def decide(self, turn: TurnInput) -> Decision:
            seen.append(turn)
            return super().decide(turn)

    out, records = trial(Recording(jump), Watching(), tmp_path, max_retries=1, summary_interval=3)
    assert out.success and out.self_check["fallbacks"] == out.turns == len(seen)
    for later in seen[1:]:
        if later.memory.recent:
            last = later.memory.recent[-1]
            assert last.rationale.startswith("[rule fallback] ") and len(last.rejections) == 2  # both answers'
    turns = {r["turn"]: r for r in records if r["kind"] == "turn"}
    (summary, *_) = [r for r in records if r["kind"] == "summary"]
    fallbacks = [p for p in summary["key_decision_points"] if p["kind"] == "fallback"]
    assert [p["turn"] for p in fallbacks] == [0, 1, 2]
    for point in fallbacks:
        t = turns[point["turn"]]
        reasons = [v["reason"] for a in t["attempts"] for v in a["verdicts"]]
        assert point["position"] == t["position"] and point["text"] == "; ".join(reasons) and len(reasons) == 2


def test_a_reasoner_that_becomes_unavailable_ends_the_trial_with_its_kind_and_reason(tmp_path) -> None:
    out, records = trial(Recording(fail_at=2), RuleReasoner(), tmp_path)
    assert (out.success, out.failure_kind, out.failure_reason) == (False, FailureKind.LLM_UNAVAILABLE,
                                                                   "llm-unavailable: down")  # fmt: skip
    last = [r for r in records if r["kind"] == "turn"][-1]
    assert (last["turn"], last["attempts"], last["decided_by"], last["accepted_attempt"], last["moves"]) == (
        2, [], None, None, [],
    )  # fmt: skip
    assert last["fell_back"] is None and last["timing"]["decide_s"] is None and out.turns == 2
    assert records[-1]["failure_kind"] == "llm-unavailable"


def test_every_answer_rejected_without_a_fallback_ends_the_trial_naming_the_turn_and_reasons(tmp_path) -> None:
    bad = Recording(jump)
    out, records = trial(bad, None, tmp_path, max_retries=2)
    assert out.failure_kind is FailureKind.SELF_CHECK_EXHAUSTED and out.turns == 1
    assert out.failure_reason.startswith("self-check-exhausted: all 3 answers of turn 0 rejected, no fallback: ")
    last = [r for r in records if r["kind"] == "turn"][-1]
    assert (last["turn"], last["decided_by"], last["moves"], len(last["attempts"])) == (0, None, [], 3)
    assert last["timing"]["decide_s"] is not None
    # a reasoner given as its own fallback has none: it is not asked again
    again = Recording(jump)
    out, _ = trial(again, again, max_retries=0)
    assert out.failure_reason.startswith("self-check-exhausted: all 1 answers of turn 0") and len(again.inputs) == 1


def test_the_reason_for_no_decision_names_two_reasons_and_counts_the_rest() -> None:
    def attempts(*reasons: str) -> CheckedDecision:
        verdicts = tuple(Verdict("topology", r) for r in reasons)
        return CheckedDecision(None, (Attempt("x", None, verdicts),), fell_back=False)

    long = "r" * 130
    assert _no_decision(4, attempts("a", "b", "a")) == (
        "self-check-exhausted: all 1 answers of turn 4 rejected, no fallback: a; b"
    )
    assert _no_decision(4, attempts("a", "b", "c", "d")).endswith(": a; b (+2 more)")
    assert _no_decision(4, attempts("a", "b", "c")).endswith(": a; b (+1 more)")
    assert _no_decision(0, attempts(long, "b")).endswith(": " + "r" * 120 + "; b")
    fell = dataclasses.replace(attempts("a"), fell_back=True)
    assert _no_decision(0, fell) == "self-check: no valid decision (reasoner and fallback rejected)"


def test_budgets_end_a_trial_saying_which() -> None:
    assert AgentConfig().move_budget((5, 7)) == 140 and AgentConfig(max_steps=1).move_budget((5, 7)) == 1
    assert AgentConfig(max_steps=3).move_budget((5, 7)) == 3
    out, _ = trial(Recording(), RuleReasoner(), max_steps=3)
    assert (out.failure_kind, out.failure_reason, len(out.path)) == (
        FailureKind.BUDGET, "budget: 3 moves without reaching the goal", 4,
    )  # fmt: skip

    def wait(t: TurnInput) -> Decision:
        return Decision((), WindowRequest(1), "wait")

    out, _ = trial(Recording(wait), None, self_check=False, max_steps=5, max_window=2)
    assert (out.failure_kind, out.failure_reason, out.turns) == (FailureKind.BUDGET, "budget: 37 turns", 37)


def test_a_move_into_a_known_obstacle_without_self_check_is_a_collision_naming_the_cell() -> None:
    def into_wall(t: TurnInput) -> Decision:
        return Decision(((7, 7), (7, 6)), WindowRequest(1), "through")

    out, _ = trial(Recording(into_wall), None, start=(7, 8), self_check=False)
    assert (out.failure_kind, out.failure_reason) == (
        FailureKind.COLLISION, "collision: move to (7, 6) refused (collision with an obstacle)",
    )  # fmt: skip
    assert out.path == [(7, 8), (7, 7)]


class Stopping(GridExecutor):
    """A grid robot that stops (its link lost) at its second move."""

    def move(self, target):
        if self.moves == 1:
            return MoveReport(target, MoveStatus.STOPPED, self.position, "link lost")
        return super().move(target)


def test_a_robot_that_stops_ends_the_trial_as_stopped() -> None:
    executor = Stopping(wall_map())
    executor.start((7, 10))
    out = Agent(RuleReasoner(), None).run(executor, NavigationProblem((7, 10), (7, 2), (16, 14)))
    assert (out.failure_kind, out.failure_reason, len(out.path)) == (FailureKind.STOPPED, "stopped: link lost", 2)


def test_a_turn_runs_all_its_moves_and_stops_at_the_goal() -> None:
    def three(t: TurnInput) -> Decision:
        x, y = t.position
        return Decision(((x + 1, y), (x + 2, y), (x + 3, y), (x + 4, y)), WindowRequest(1), "east")

    reasoner = Recording(three)
    out, _ = trial(reasoner, None, start=(1, 12), goal=(4, 12), self_check=False)  # the fourth move is past the goal
    assert out.success and out.path == [(1, 12), (2, 12), (3, 12), (4, 12)] and out.turns == 1


def test_a_model_s_trial_reports_each_turn_on_the_progress_logger(caplog: pytest.LogCaptureFixture) -> None:
    with caplog.at_level(logging.INFO, logger="satplanner.progress"):
        out, _ = trial(Recording(is_llm=True), RuleReasoner(), start=(7, 10), goal=(7, 8))
    lines = [r.getMessage() for r in caplog.records if r.name == "satplanner.progress"]
    assert out.success and len(lines) == out.turns
    assert lines[0].startswith("(7, 10)->(7, 8) turn 0: window disc 1, ")
    assert lines[-1].startswith(f"(7, 10)->(7, 8) turn {out.turns - 1}: window ")
    assert f"{len(out.path) - 1} move" in lines[-1] and ", 0 model calls, turn " in lines[-1]
    caplog.clear()
    trial(Recording(), RuleReasoner(), start=(7, 10), goal=(7, 8))
    assert not [r for r in caplog.records if r.name == "satplanner.progress"]  # rule's trials say nothing


def test_the_outcome_s_details() -> None:
    out, _ = trial(Recording(), RuleReasoner())
    details = out.details()
    assert details == {
        "turns": out.turns,
        "moves": len(out.path) - 1,
        "decision_time_median_s": statistics.median(out.decision_times),
        "decision_time_max_s": max(out.decision_times),
        "window": out.window,
        "self_check": out.self_check,
        "memory": out.memory,
        "attribution": out.attribution.to_dict(),
        "reasoner_stats": out.reasoner,
    }
    empty = dataclasses.replace(out, decision_times=[], path=[(7, 10)])
    assert (empty.details()["decision_time_median_s"], empty.details()["decision_time_max_s"]) == (0.0, 0.0)
    assert empty.details()["moves"] == 0


def test_a_kernel_s_first_load_during_a_decision_is_not_the_decision_s_time(monkeypatch: pytest.MonkeyPatch) -> None:
    """Seconds booked as one-off loading while the reasoner decided are taken off that decision's time."""
    booked = iter(range(0, 10_000, 5))  # every call 5 s more: each decision loads for 5 s

    monkeypatch.setattr(agent_module, "one_off_seconds", lambda: float(next(booked)))
    out, _ = trial(Recording(), RuleReasoner(), start=(7, 10), goal=(7, 8))
    assert out.success and out.decision_times and all(-5.0 < d < -4.0 for d in out.decision_times)


def test_an_explored_obstacle_is_remembered_with_its_ends_and_hypotheses_where_no_end_was_found() -> None:
    """A frontier's obstacle becomes a verified pattern with the ends its traces found; each trace that found no
    end (and went somewhere) becomes a hypothesis that the obstacle continues beyond its last cell."""
    executor, problem = on_grid(wall_map(), (7, 10), (7, 2))
    episode = _Episode(Agent(RuleReasoner(), None), executor, problem, None)
    frontier = Frontier(
        (7, 6),
        ((7, 6), (6, 6)),
        (
            FrontierTrace(POSITIVE, ((6, 7), (5, 6)), BOUNDARY, (5, 6), "round the obstacle's end"),
            FrontierTrace(NEGATIVE, ((8, 7), (9, 7)), BOUND, None, "cell (10, 6) not seen by the sensors"),
        ),
    )
    episode._remember_frontier(frontier)
    (pattern,) = episode.memory.patterns.values()
    assert pattern == ObstaclePattern(((7, 6), (6, 6)), ((5, 6),), "continuous obstacle at (7, 6) (positive boundary, "
                                      "negative bound)")  # fmt: skip
    assert list(episode.memory.hypotheses.values()) == [
        Hypothesis(((9, 7),), "the obstacle may continue negative beyond (9, 7) (cell (10, 6) not seen by the sensors)")
    ]
    stuck = Frontier((7, 6), ((7, 6),), (FrontierTrace(NEGATIVE, (), BOUND, None, "no free neighbour: enclosed"),))
    episode._remember_frontier(stuck)
    assert len(episode.memory.hypotheses) == 1  # a trace that went nowhere says nothing of where the obstacle goes


def test_the_reasoners_are_told_the_trial_asked_for_summaries_and_their_statistics_kept() -> None:
    """Both reasoners begin the trial with its start, goal and map size; a summary request carries the turn, the
    robot's cell, the goal, Memory's view (with the local memories when the reasoner reads them) and the draft; the
    reasoner's statistics and Self-Check's books end in the outcome."""
    began: list[tuple] = []
    asked = []

    class Telling(Recording):
        def begin_trial(self, start, goal, map_size) -> None:
            began.append((self.name, start, goal, map_size))
            super().begin_trial(start, goal, map_size)

        def summarize(self, request):
            asked.append(request)
            return request.draft

        def end_trial(self) -> dict:
            return {"told": len(asked)}

    class Fallback(RuleReasoner):
        def begin_trial(self, start, goal, map_size) -> None:
            began.append(("fallback", start, goal, map_size))
            super().begin_trial(start, goal, map_size)

    out, _ = trial(Telling(reads=True), Fallback(), summary_interval=3)
    assert began == [("recording", (7, 10), (7, 2), (16, 14)), ("fallback", (7, 10), (7, 2), (16, 14))]
    assert out.success and [r.turn for r in asked] == list(range(2, out.turns, 3))
    for request in asked:
        assert request.goal == (7, 2) and request.draft.turn == request.turn
        assert request.position == request.draft.current_position and request.memory.retrieved
    assert out.reasoner == {"told": len(asked)}
    who = out.attribution.to_dict()  # every executed decision and move, attributed
    assert (who["decisions"]["deterministic"], who["moves"]["deterministic"]) == (out.turns, len(out.path) - 1)
    assert out.self_check == {"enabled": True, "rejections": 0, "by_check": {}, "fallbacks": 0}
