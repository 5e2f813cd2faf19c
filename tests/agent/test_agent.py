"""The agent end to end: AOW on a wall, Memory in a trial, Self-Check against bad reasoners, ablations,
completeness on hard maps and unreachable goals, the trace."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from satplanner.agent.agent import Agent, AgentConfig
from satplanner.agent.reasoner import Decision, ObstacleClaim, Reasoner, TurnInput, make_reasoner
from satplanner.agent.rule import RuleOptions, RuleReasoner
from satplanner.agent.selfcheck import CLAIM, DECLARATION, OBSTACLE, STALL, TOPOLOGY, verify
from satplanner.agent.trace import TraceWriter, read_trace
from satplanner.agent.window import FRONTIER, WindowRequest
from satplanner.errors import InputError
from satplanner.failure import FailureKind
from satplanner.planners import Problem, make_planner
from satplanner.sim.grid import on_grid
from satplanner.sim.sensors import FREE
from satplanner.world.dataset import DEFAULT_CONFIG, generate_map
from satplanner.world.graphsearch import bfs_distances
from satplanner.world.hardmaps import HARD_MAPS, REACHABLE_HARD_MAPS
from satplanner.world.hexgrid import neighbor
from satplanner.world.hexmap import HexMap
from satplanner.world.pathcheck import path_problem

RULE_OPTIONS = {f.name for f in dataclasses.fields(RuleOptions)}


def run(hexmap: HexMap, start, goal, reasoner: Reasoner | None = None, trace=None, **config):
    """One trial; the rule reasoner's options (``lookahead``, ``wall_cost``, ...) go to it, the rest to the agent."""
    rule = RuleReasoner(**{k: v for k, v in config.items() if k in RULE_OPTIONS})
    agent = Agent(reasoner or rule, rule, AgentConfig(**{k: v for k, v in config.items() if k not in RULE_OPTIONS}))
    return agent.run(*on_grid(hexmap, start, goal, agent.config.lidar_range), trace=trace)


def wall_map(x0: int = 2, x1: int = 16) -> HexMap:
    """A wall on row 9 from column ``x0`` to ``x1``; by default its east end is much nearer the robot's approach."""
    grid = np.zeros((21, 25), dtype=bool)
    grid[9, x0 : x1 + 1] = True
    return HexMap(grid, "wall")


def frontier_turns(trace_file) -> tuple[list[dict], list[dict]]:
    turns = [r for r in read_trace(trace_file) if r["kind"] == "turn"]
    return turns, [t for t in turns if t["window"]["mode"] == FRONTIER]


# --- Adaptive Observation Window -----------------------------------------------------------


def test_aow_on_a_wall_expands_finds_both_ends_takes_the_shorter_side_and_shrinks(tmp_path) -> None:
    trace = TraceWriter(tmp_path / "t.jsonl")
    out = run(wall_map(), (13, 16), (13, 2), trace=trace, lookahead=0)  # the frontier alone, without the look budget
    trace.close()
    assert out.success
    turns, frontier = frontier_turns(tmp_path / "t.jsonl")
    sizes = [t["window"]["size"] for t in frontier]
    assert sizes == sorted(sizes) and sizes[0] == 2 and len(sizes) >= 2  # expands over several turns
    last = {t["direction"]: t for t in frontier[-1]["window"]["frontier"]["traces"]}
    assert set(last) == {"positive", "negative"}
    # The east trace follows the wall past its end (x = 16) until the wall's far side, hidden from the LiDAR, stops it.
    assert last["negative"]["status"] == "bound" and max(x for x, _ in last["negative"]["cells"]) >= 17
    assert last["positive"]["status"] in ("bound", "exploring")  # the far west end: a bound is hit
    # The decision after the exploration names a side and goes round the nearer (east) end.
    choice = turns[turns.index(frontier[-1])]["attempts"][-1]["decision"]
    assert choice["side"] in ("positive", "negative") and choice["moves"]
    assert max(x for x, y in out.path if y == 9) > 16  # crossed row 9 east of the wall
    # ... and the window shrinks back to size 1 right after, with the reason recorded.
    after = turns[turns.index(frontier[-1]) + 1]["window"]
    assert after["size"] == 1 and after["mode"] == "disc"
    reasons = [c["reason"] for c in out.window["changes_log"]]
    assert any("blocks the way" in r for r in reasons) and any("side chosen" in r for r in reasons)
    assert len(out.path) - 1 <= 1.25 * bfs_distances(wall_map(), (13, 16))[2, 13]


def test_aow_on_a_short_wall_finds_both_boundaries_and_goes_round_the_nearer(tmp_path) -> None:
    trace = TraceWriter(tmp_path / "t.jsonl")
    out = run(wall_map(9, 15), (13, 16), (13, 2), trace=trace, lookahead=0)
    trace.close()
    turns, frontier = frontier_turns(tmp_path / "t.jsonl")
    traces = {t["direction"]: t for t in frontier[-1]["window"]["frontier"]["traces"]}
    # Both traces pass the wall's ends (x = 9 and x = 15); what lies behind the wall stops them.
    assert min(x for x, _ in traces["positive"]["cells"]) <= 8 and max(x for x, _ in traces["negative"]["cells"]) >= 16
    assert out.success and max(x for x, y in out.path if y == 9) == 16  # east: 2 cells from the robot, west 4
    assert turns[turns.index(frontier[-1]) + 1]["window"]["size"] == 1


def test_look_budget_checks_the_plan_before_committing_and_shortens_the_way_round(tmp_path) -> None:
    trace = TraceWriter(tmp_path / "t.jsonl")
    out = run(wall_map(), (13, 16), (13, 2), trace=trace, lookahead=6)
    trace.close()
    assert out.success
    turns = [r for r in read_trace(tmp_path / "t.jsonl") if r["kind"] == "turn"]
    looks = [t for t in turns if "look along the plan" in t["attempts"][-1]["decision"]["rationale"]]
    assert looks and all(not t["moves"] for t in looks)  # looking is thinking: it moves nothing
    for t in turns:  # what was looked at is in the window, in plan order, ending at the first cell not known free
        cells = {(x, y): s for x, y, s in t["window"]["cells"]}
        shown = [tuple(c) for c in t["window"]["lookahead"]]
        assert all(cells[c] == 1 for c in shown[:-1])
    without = run(wall_map(), (13, 16), (13, 2), lookahead=0)
    assert len(out.path) < len(without.path)  # it sees the wall on its plan and turns for the east end earlier
    assert out.self_check["rejections"] == 0


def test_window_stays_at_size_one_in_open_space() -> None:
    hexmap = HexMap(np.zeros((15, 15), dtype=bool))
    out = run(hexmap, (1, 1), (13, 13))
    assert out.success and out.window["max_size"] == 1 and out.window["changes"] == 0
    assert len(out.shown) <= 7 + 3 * (len(out.path) - 1)


# --- Memory in a trial -----------------------------------------------------------------------


def test_memory_summaries_fill_the_seven_fields_and_drop_older_turns(tmp_path) -> None:
    trace = TraceWriter(tmp_path / "t.jsonl")
    out = run(wall_map(), (13, 16), (13, 2), trace=trace, summary_interval=4)
    trace.close()
    records = read_trace(tmp_path / "t.jsonl")
    summaries = [r for r in records if r["kind"] == "summary"]
    assert out.success and out.memory["summaries"] == len(summaries) >= 3
    last = summaries[-1]
    assert last["destination"] == [13, 2] and last["current_position"] in [list(c) for c in out.path]
    assert last["global_obstacles"] and len(last["path_history"]) > 4
    assert last["verified_patterns"] and last["key_decision_points"]
    assert "hypotheses" in last
    recent = [r["memory"]["recent_turns"] for r in records if r["kind"] == "turn"]
    assert max(recent) <= 4 and recent.count(0) >= 3  # turns are replaced by each summary


# --- Self-Check ----------------------------------------------------------------------------


class Scripted(Reasoner):
    """A fake reasoner that proposes ``bad`` first, every turn, then defers to rule on retries."""

    name = "scripted"

    def __init__(self, bad) -> None:
        self.bad = bad
        self.rule = RuleReasoner()
        self.inputs: list[TurnInput] = []

    def begin_trial(self, start, goal, map_size) -> None:
        self.rule.begin_trial(start, goal, map_size)

    def decide(self, turn: TurnInput) -> Decision:
        self.inputs.append(turn)
        if turn.feedback:
            return self.rule.decide(turn)
        return self.bad(turn)


def far_move(t: TurnInput) -> Decision:
    x, y = t.position
    return Decision(((x + 2, y),), WindowRequest(1), "jump")


def into_obstacle(t: TurnInput) -> Decision:
    blocked = [c for c in t.window.cells_in(2)]
    target = blocked[0] if blocked else (-1, t.position[1])
    return Decision((target,), WindowRequest(1), "bump")


def off_map(t: TurnInput) -> Decision:
    return Decision(((-1, t.position[1]),) if t.position[0] == 0 else ((t.position[0] - 1, -1),), WindowRequest(1), "x")


def hallucinated_claim(t: TurnInput) -> Decision:
    good = RuleReasoner().decide(t)
    free = t.window.cells_in(1)
    return Decision(good.moves, good.window, "a wall here", claims=(ObstacleClaim(free[-1], True),))


def false_unreachable(t: TurnInput) -> Decision:
    return Decision((), WindowRequest(1), "give up", unreachable="no way")


def stall(t: TurnInput) -> Decision:
    return Decision((), WindowRequest(t.window.size, t.window.mode), "thinking")


def test_verify_names_each_kind_of_bad_decision() -> None:
    hexmap = wall_map()
    seen: dict[str, set[str]] = {}
    for bad, check in [
        (far_move, TOPOLOGY),
        (into_obstacle, OBSTACLE),
        (off_map, TOPOLOGY),
        (hallucinated_claim, CLAIM),
        (false_unreachable, DECLARATION),
        (stall, STALL),
    ]:
        fake = Scripted(bad)
        start = (0, 8) if bad is off_map else (13, 10)
        run(hexmap, start, (13, 2), reasoner=fake, max_steps=1)
        first = fake.inputs[0]
        seen[bad.__name__] = {v.check for v in verify(bad(first), first)}
        assert check in seen[bad.__name__], (bad.__name__, seen)


def test_verify_checks_the_topology_of_every_move_not_only_the_first() -> None:
    """A good first move followed by a jump, or by a stay and a jump: the later move is refused."""
    hexmap = wall_map()
    fake = Scripted(stall)
    run(hexmap, (13, 10), (13, 2), reasoner=fake, max_steps=1)
    turn = fake.inputs[0]
    first = next(c for d in range(6) if turn.window.state(c := neighbor(turn.position, d)) == FREE)
    x, y = first
    for moves in (((first), (x + 2, y)), ((first), (x, y), (x + 3, y))):
        verdicts = verify(Decision(tuple(moves), WindowRequest(1), "then jump"), turn)
        assert [v.check for v in verdicts][:1] == [TOPOLOGY], verdicts
        assert "not a neighbour" in verdicts[0].reason and verdicts[0].reason.startswith("move 2 ")


@pytest.mark.parametrize("bad", [far_move, into_obstacle, off_map, hallucinated_claim, false_unreachable, stall])
def test_self_check_feeds_back_retries_and_the_executed_path_stays_valid(bad) -> None:
    hexmap = wall_map()
    start, goal = (1, 8), (13, 2)
    fake = Scripted(bad)
    out = run(hexmap, start, goal, reasoner=fake)
    assert out.success and path_problem(hexmap, out.path, start, goal) is None
    assert out.self_check["rejections"] >= out.turns  # the bad proposal is rejected every turn
    assert any(t.feedback for t in fake.inputs)  # and the reason was fed back


def ask_for_a_frontier(t: TurnInput) -> Decision:
    """What a model that follows the adaptive-window instructions does at a wall: explore, do not move."""
    contact = next((c for c in t.window.cells_in(2)), t.position)
    return Decision((), WindowRequest(2, "frontier", contact), "explore the wall")


def test_without_aow_a_decision_that_does_not_move_is_a_stall() -> None:
    hexmap = wall_map()
    fixed = Scripted(ask_for_a_frontier)
    out = run(hexmap, (13, 10), (13, 2), reasoner=fixed, aow=False)
    first = fixed.inputs[0]
    assert first.window_fixed and first.max_window == 1
    assert [v.check for v in verify(ask_for_a_frontier(first), first)] == [STALL]
    assert out.success and out.self_check["by_check"].get("stall", 0) >= 1  # rejected, then rule moved
    adaptive = Scripted(ask_for_a_frontier)
    run(hexmap, (13, 10), (13, 2), reasoner=adaptive, max_steps=1)
    assert not verify(ask_for_a_frontier(adaptive.inputs[0]), adaptive.inputs[0])  # a real change with AOW


def test_a_window_request_past_the_bound_changes_nothing_and_is_a_stall() -> None:
    fake = Scripted(stall)
    run(wall_map(), (13, 10), (13, 2), reasoner=fake, max_steps=1, max_window=1)
    first = fake.inputs[0]
    too_big = Decision((), WindowRequest(5), "look further")  # clamped to the bound 1: the same window
    assert [v.check for v in verify(too_big, first)] == [STALL]


def test_self_check_falls_back_to_rule_after_bounded_retries() -> None:
    class AlwaysBad(Reasoner):
        name = "always-bad"

        def decide(self, turn: TurnInput) -> Decision:
            return far_move(turn)

    hexmap = wall_map()
    out = run(hexmap, (13, 16), (13, 2), reasoner=AlwaysBad(), max_retries=2)
    assert out.success and path_problem(hexmap, out.path, (13, 16), (13, 2)) is None
    assert out.self_check["rejections"] == 3 * out.turns and out.self_check["fallbacks"] == out.turns


def test_a_reasoner_that_raises_is_rejected_not_fatal() -> None:
    class Broken(Reasoner):
        name = "broken"

        def decide(self, turn: TurnInput) -> Decision:
            raise RuntimeError("model returned nonsense")

    out = run(wall_map(), (13, 16), (13, 2), reasoner=Broken())
    assert out.success and out.self_check["by_check"]["reasoner-error"] == 3 * out.turns


# --- ablations -----------------------------------------------------------------------------


def test_no_self_check_executes_a_bad_move_and_the_trial_fails() -> None:
    out = run(wall_map(), (13, 16), (13, 2), reasoner=Scripted(far_move), self_check=False)
    assert not out.success and out.failure_reason.startswith("collision")
    assert out.failure_kind is FailureKind.COLLISION
    assert out.self_check["rejections"] == 0


def test_no_aow_fixes_the_window_at_one() -> None:
    out = run(wall_map(), (13, 16), (13, 2), aow=False)
    assert out.success and out.window["max_size"] == 1 and out.window["frontier_turns"] == 0


def test_no_memory_gives_the_reasoner_no_memory_and_it_loops_in_a_trap() -> None:
    fake = Scripted(lambda t: RuleReasoner().decide(t))
    u = HARD_MAPS["u_trap"]()
    out = run(u.hexmap, u.start, u.goal, reasoner=fake, memory=False, max_steps=300)
    assert all(t.memory is None for t in fake.inputs)
    assert not out.success and out.failure_reason.startswith("budget")
    assert out.failure_kind is FailureKind.BUDGET
    assert run(u.hexmap, u.start, u.goal).success


# --- completeness --------------------------------------------------------------------------


@pytest.mark.parametrize("name", REACHABLE_HARD_MAPS)
def test_reaches_the_goal_of_every_hard_map(name: str) -> None:
    mp = HARD_MAPS[name]()
    result = make_planner("satplanner").plan(Problem(mp.hexmap, mp.start, mp.goal))
    assert result.success, result.failure_reason
    assert path_problem(mp.hexmap, result.path, mp.start, mp.goal) is None
    assert result.details["reasoner"] == "rule" and result.details["reasoner_is_llm"] is False


def test_unreachable_goal_is_declared_with_a_reason_without_looping() -> None:
    mp = HARD_MAPS["unreachable"]()
    result = make_planner("satplanner").plan(Problem(mp.hexmap, mp.start, mp.goal))
    assert not result.success and result.failure_reason.startswith("unreachable:")
    assert result.failure_kind is FailureKind.UNREACHABLE
    assert result.details["turns"] < 200


@pytest.mark.parametrize("reasoner", ["rule", "rule(unseen_cost=1.5,look_past_unseen=true)"])
def test_complete_on_random_maps_success_iff_reachable(reasoner: str) -> None:
    """On random cluttered maps (often with walled-off goals) success equals BFS reachability.

    Also with plans that price cells shown unseen and looks that go on past them: the price is finite,
    so no real way is ruled out, and the unreachable proof is unchanged."""
    planner = make_planner("satplanner", reasoner=reasoner)
    rng = np.random.default_rng(11)
    for k in range(30):
        grid = rng.random((14, 16)) < 0.33
        hexmap = HexMap(grid)
        free = np.argwhere(~grid)
        (sy, sx), (gy, gx) = free[rng.choice(len(free), size=2, replace=False)]
        start, goal = (int(sx), int(sy)), (int(gx), int(gy))
        reachable = bfs_distances(hexmap, start)[goal[1], goal[0]] >= 0
        result = planner.plan(Problem(hexmap, start, goal))
        assert result.success == reachable, (k, result.failure_reason)
        if reachable:
            assert path_problem(hexmap, result.path, start, goal) is None
        else:
            assert result.failure_reason.startswith("unreachable:")


def test_unseen_cost_below_one_is_refused() -> None:
    with pytest.raises(InputError, match="unseen_cost' must be >= 1"):
        RuleReasoner(unseen_cost=0.5)


def test_unseen_cost_goes_round_a_wall_no_longer_than_the_free_space_plan(tmp_path) -> None:
    trace = TraceWriter(tmp_path / "t.jsonl")
    out = run(wall_map(), (13, 16), (13, 2), trace=trace, unseen_cost=1.5)
    trace.close()
    assert out.success and out.self_check["rejections"] == 0
    plain = run(wall_map(), (13, 16), (13, 2))
    assert len(out.path) <= len(plain.path)


def test_wall_cost_below_one_is_refused() -> None:
    with pytest.raises(InputError, match="wall_cost' must be >= 1"):
        RuleReasoner(wall_cost=0.5)


def comb_from_above() -> HexMap:
    """Dead-end teeth hanging from an open top over a bottom wall whose way round is at the far east end."""
    grid = np.zeros((35, 35), dtype=bool)
    grid[2:17, 2:24:3] = True
    grid[17, :33] = True
    return HexMap(grid, "comb")


def test_wall_cost_keeps_out_of_the_teeth_whose_walls_it_saw_continue() -> None:
    # From one tooth's pocket to the bottom of another: the free-space plan tries every pocket on the way
    # (each looks open below, under the teeth), the walls-continue prior only the ones its tips do not rule out.
    plain = run(comb_from_above(), (21, 6), (4, 16))
    prior = run(comb_from_above(), (21, 6), (4, 16), wall_cost=2.0)
    assert plain.success and prior.success and prior.self_check["rejections"] == 0
    assert len(prior.path) < len(plain.path)


def test_deterministic() -> None:
    hexmap = generate_map(np.random.default_rng(5), DEFAULT_CONFIG)
    free = np.argwhere(~hexmap.blocked)
    start, goal = (int(free[0][1]), int(free[0][0])), (int(free[-1][1]), int(free[-1][0]))
    if bfs_distances(hexmap, start)[goal[1], goal[0]] < 0:
        pytest.skip("corner cells not connected on this map")
    a = make_planner("satplanner").plan(Problem(hexmap, start, goal))
    b = make_planner("satplanner").plan(Problem(hexmap, start, goal))
    assert a.path == b.path and a.search_space == b.search_space


# --- the trace -----------------------------------------------------------------------------


def test_trace_has_one_record_per_turn_with_window_decision_verdicts_moves_timing(tmp_path) -> None:
    planner = make_planner("satplanner")
    planner.trace_to(tmp_path / "t.jsonl")
    result = planner.plan(Problem(wall_map(), (13, 16), (13, 2)))
    records = read_trace(tmp_path / "t.jsonl")
    assert records[0]["kind"] == "trial" and records[0]["reasoner"] == "rule" and records[0]["is_llm"] is False
    assert records[-1]["kind"] == "result" and records[-1]["search_space"] == result.search_space
    turns = [r for r in records if r["kind"] == "turn"]
    assert len(turns) == result.details["turns"]
    for t in turns:
        assert {"window", "attempts", "moves", "timing", "next_window", "position"} <= set(t)
        assert t["attempts"][-1]["verdicts"] == []
    shown = {(x, y) for t in turns for x, y, _ in t["window"]["cells"]}
    assert len(shown) == result.search_space  # the search space is the union of the windows shown


def test_search_space_counts_only_window_cells() -> None:
    result = make_planner("satplanner").plan(Problem(wall_map(), (13, 16), (13, 2)))
    assert result.search_space == len(result.explored)
    assert set(result.path) <= set(result.explored)


def test_unknown_reasoner_option_is_rejected() -> None:
    with pytest.raises(InputError, match="reasoner 'rule' has no option 'temperature'"):
        make_reasoner("rule", temperature="0")


def test_an_unparseable_answer_is_a_parse_rejection_with_its_extra_kept(tmp_path) -> None:
    from satplanner.agent.reasoner import ReasonerError

    class Garbled(Reasoner):
        name = "garbled"

        def decide(self, turn: TurnInput) -> Decision:
            raise ReasonerError("no JSON object in the answer", extra={"answer": "I think north?"})

    trace = TraceWriter(tmp_path / "t.jsonl")
    out = run(wall_map(), (13, 16), (13, 2), reasoner=Garbled(), trace=trace)
    trace.close()
    assert out.success and out.self_check["by_check"]["parse"] == 3 * out.turns
    first = next(r for r in read_trace(tmp_path / "t.jsonl") if r["kind"] == "turn")["attempts"][0]
    assert first["verdicts"] == [{"check": "parse", "reason": "no JSON object in the answer"}]
    assert first["extra"] == {"answer": "I think north?"}


def test_reasoner_options_are_checked_against_the_reasoner_when_the_planner_is_built() -> None:
    with pytest.raises(InputError, match="reasoner 'rule' has no option 'temperature'; known: lookahead,"):
        make_planner("satplanner:reasoner=rule(temperature=0)")
    with pytest.raises(InputError, match=r"write reasoner=rule\(temperature=0\)"):
        make_planner("satplanner", reasoner_options="temperature=0")


def test_one_planner_shared_by_threads_gives_the_sequential_results() -> None:
    from concurrent.futures import ThreadPoolExecutor

    problems = [Problem(HARD_MAPS[n]().hexmap, HARD_MAPS[n]().start, HARD_MAPS[n]().goal) for n in REACHABLE_HARD_MAPS]
    planner = make_planner("satplanner")
    alone = [(r.path, r.search_space) for r in map(planner.plan, problems)]
    with ThreadPoolExecutor(3) as pool:
        shared = [(r.path, r.search_space) for r in pool.map(planner.plan, problems)]
    assert shared == alone


def test_asking_to_look_along_a_new_plan_is_progress_but_dropping_the_look_is_a_stall() -> None:
    rule = RuleReasoner()
    fake = Scripted(stall)
    run(wall_map(), (13, 16), (13, 2), reasoner=fake, max_steps=1)
    first = fake.inputs[0]
    looked = dataclasses.replace(first, window=dataclasses.replace(first.window, plan=((13, 15),)))
    drop = Decision((), WindowRequest(looked.window.size, looked.window.mode), "thinking")
    again = Decision((), WindowRequest(looked.window.size, looked.window.mode, plan=((13, 15),)), "same look")
    new = Decision((), WindowRequest(looked.window.size, looked.window.mode, plan=((12, 15), (12, 14))), "new plan")
    assert STALL in {v.check for v in verify(drop, looked)}
    assert STALL in {v.check for v in verify(again, looked)}
    assert STALL not in {v.check for v in verify(new, looked)}
    assert rule.look() == (6, False) and Scripted(stall).look() == (0, False)  # only reasoners that plan get a budget
