"""Self-Check's reject table, check by check, and its retry loop: on hand-built turns, without an agent around them.

Each check is pinned by the verdict it returns (the check and the exact words fed back to the reasoner), so a
check that lets a bad decision through, or names the wrong check (a map edge reported as an obstacle), fails.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable

import pytest

from satplanner.agent.attribution import DETERMINISTIC, MODEL_FEEDBACK, MODEL_FIRST, RULE_FALLBACK, RULE_FAST
from satplanner.agent.reasoner import (
    Decision,
    ObstacleClaim,
    Reasoner,
    ReasonerError,
    ReasonerUnavailable,
    TurnInput,
)
from satplanner.agent.selfcheck import (
    CLAIM,
    DECLARATION,
    OBSTACLE,
    PARSE,
    REASONER_ERROR,
    STALL,
    TOPOLOGY,
    Attempt,
    SelfCheck,
    Verdict,
    verify,
)
from satplanner.agent.window import DISC, FRONTIER, Frontier, ObservationWindow, WindowRequest
from satplanner.failure import FailureKind
from satplanner.sim.sensors import BLOCKED, FREE, UNKNOWN
from satplanner.world.hexgrid import Offset, neighbor, neighbors

W, H = 6, 5
"""The map's bounds in every turn here."""
ROBOT = (2, 2)
EAST, WEST = neighbor(ROBOT, 0), neighbor(ROBOT, 3)


def turn(
    position: Offset = ROBOT,
    blocked: Iterable[Offset] = (),
    unknown: Iterable[Offset] = (),
    hidden: Iterable[Offset] = (),
    goal: Offset = (5, 4),
    **fields,
) -> TurnInput:
    """A first turn whose size-1 window shows the robot's neighbours on the map: free, except those ``blocked``,
    ``unknown`` (in the window, state unknown) or ``hidden`` (not in the window)."""
    blocked, unknown, hidden = set(blocked), set(unknown), set(hidden)
    around = [c for c in neighbors(position) if 0 <= c[0] < W and 0 <= c[1] < H and c not in hidden]
    cells = (position, *around)
    states = tuple(BLOCKED if c in blocked else UNKNOWN if c in unknown else FREE for c in cells)
    window = ObservationWindow(position, 1, DISC, cells, states)
    return TurnInput(0, 0, position, position, goal, (W, H), window, None, 50, **fields)


def move(*moves: Offset, claims: tuple[ObstacleClaim, ...] = (), unreachable: str | None = None) -> Decision:
    return Decision(tuple(moves), WindowRequest(1), "test", claims=claims, unreachable=unreachable)


def test_a_move_to_a_neighbour_shown_free_passes() -> None:
    assert verify(move(EAST), turn()) == ()
    assert verify(move(EAST, neighbor(EAST, 2)), turn()) == ()  # the east neighbour's north-west one is shown too
    unseen = Verdict(OBSTACLE, f"move 2 to {neighbor(EAST, 0)} enters a cell not shown free in the window")
    assert verify(move(EAST, neighbor(EAST, 0)), turn()) == (unseen,)  # every move, not only the first


@pytest.mark.parametrize(
    ("position", "direction", "target"),
    [((0, 2), 3, (-1, 2)), ((2, 0), 1, (2, -1)), ((W - 1, 2), 0, (W, 2)), ((2, H - 1), 5, (2, H))],
    ids=["west", "north", "east", "south"],
)
def test_a_move_off_each_map_edge_is_a_topology_rejection(position: Offset, direction: int, target: Offset) -> None:
    """Off the east and south edges too: the reason is the map's bounds, not an unseen cell."""
    assert neighbor(position, direction) == target
    assert verify(move(target), turn(position)) == (Verdict(TOPOLOGY, f"move 1 to {target} leaves the map (6x5)"),)


def test_a_move_to_the_first_or_last_column_or_row_stays_on_the_map() -> None:
    for position, direction in [((1, 2), 3), ((2, 1), 2), ((W - 2, 2), 0), ((2, H - 2), 5)]:
        assert verify(move(neighbor(position, direction)), turn(position)) == ()


def test_a_move_that_is_not_a_neighbour_breaks_the_path() -> None:
    far = (4, 2)
    reason = f"move 1 to {far} is not a neighbour of {ROBOT}: the path would break"
    assert verify(move(far), turn()) == (Verdict(TOPOLOGY, reason),)
    assert verify(move(ROBOT), turn())[0].check == TOPOLOGY  # staying put is no move either


def test_only_the_first_bad_move_is_reported_and_later_moves_are_checked_from_the_previous() -> None:
    jump = (EAST[0] + 2, EAST[1])
    reason = f"move 2 to {jump} is not a neighbour of {EAST}: the path would break"
    assert verify(move(EAST, jump, (9, 9)), turn()) == (Verdict(TOPOLOGY, reason),)


def test_a_move_into_a_known_obstacle_or_a_cell_not_shown_free_is_an_obstacle_rejection() -> None:
    assert verify(move(EAST), turn(blocked=[EAST])) == (Verdict(OBSTACLE, f"move 1 to {EAST} enters a known obstacle"),)
    unseen = Verdict(OBSTACLE, f"move 1 to {EAST} enters a cell not shown free in the window")
    assert verify(move(EAST), turn(unknown=[EAST])) == (unseen,)  # shown, but the sensors did not see it
    assert verify(move(EAST), turn(hidden=[EAST])) == (unseen,)  # not in the window at all


def test_an_obstacle_claim_must_match_what_was_shown() -> None:
    t = turn(blocked=[WEST], unknown=[EAST])
    nowhere = (5, 0)
    claims = {
        ObstacleClaim(WEST, True): None,
        ObstacleClaim(ROBOT, False): None,
        ObstacleClaim(ROBOT, True): f"claimed obstacle at {ROBOT} is shown free",
        ObstacleClaim(nowhere, True): f"claimed obstacle at {nowhere} is never shown blocked",
        ObstacleClaim(WEST, False): f"claimed free cell {WEST} is a known obstacle",
        ObstacleClaim(EAST, False): f"claimed free cell {EAST} is not shown in the window",
        ObstacleClaim(nowhere, False): f"claimed free cell {nowhere} is not shown in the window",
    }
    for claim, reason in claims.items():
        expected = () if reason is None else (Verdict(CLAIM, reason),)
        assert verify(move(neighbor(ROBOT, 1), claims=(claim,)), t) == expected, claim
    every = verify(move(neighbor(ROBOT, 1), claims=tuple(claims)), t)
    assert [v.reason for v in every] == [r for r in claims.values() if r is not None]  # one verdict per bad claim


def test_a_bad_move_and_a_bad_claim_are_both_reported() -> None:
    verdicts = verify(move((4, 2), claims=(ObstacleClaim(EAST, True),)), turn())
    assert [v.check for v in verdicts] == [TOPOLOGY, CLAIM]


def test_unreachable_must_not_move_even_when_the_goal_is_walled_off() -> None:
    walled = turn(blocked=neighbors(ROBOT))
    declared = move(EAST, unreachable="walled in")
    assert verify(declared, walled) == (
        Verdict(DECLARATION, "a decision that declares the goal unreachable must not move"),
    )
    assert verify(move(unreachable="walled in"), walled) == ()


def test_unreachable_is_refused_while_a_path_exists_around_every_obstacle_shown() -> None:
    reason = "the goal is not unreachable: a path exists around every obstacle shown"
    assert verify(move(unreachable="no way"), turn(blocked=[EAST])) == (Verdict(DECLARATION, reason),)


def test_a_decision_that_neither_moves_nor_changes_the_window_is_a_stall() -> None:
    same = Verdict(STALL, "the decision neither moves nor changes the observation window")
    assert verify(move(), turn()) == (same,)
    look = Decision((), WindowRequest(2), "look further")
    assert verify(look, turn()) == ()
    assert verify(look, turn(max_window=1)) == (same,)  # clamped to the bound: the same window
    fixed = Verdict(STALL, "the decision does not move, and the window is fixed at a size-1 disc here")
    assert verify(look, turn(window_fixed=True)) == (fixed,)
    assert verify(move(EAST), turn(window_fixed=True)) == ()


def at_a_wall(plan: tuple[Offset, ...] = ()) -> TurnInput:
    """A turn whose size-2 frontier window explores the obstacle at the robot's east, looking along ``plan``."""
    t = turn(blocked=[EAST])
    frontier = Frontier(EAST, (EAST,), ())
    return dataclasses.replace(
        t, window=dataclasses.replace(t.window, size=2, mode=FRONTIER, frontier=frontier, plan=plan)
    )


def stalls(request: WindowRequest, t: TurnInput) -> bool:
    return STALL in {v.check for v in verify(Decision((), request, "look"), t)}


def test_asking_for_the_frontier_window_already_shown_is_a_stall_and_any_other_is_a_change() -> None:
    t = at_a_wall()
    assert stalls(WindowRequest(2, FRONTIER, EAST), t)
    assert not stalls(WindowRequest(2, FRONTIER, WEST), t)  # another obstacle
    assert not stalls(WindowRequest(3, FRONTIER, EAST), t)  # further along it
    assert not stalls(WindowRequest(2, DISC), t)
    assert not stalls(WindowRequest(2, FRONTIER), t)  # no contact: the agent builds a disc
    assert not stalls(WindowRequest(2, "spiral", EAST), t)  # an unknown mode: a disc too
    assert stalls(WindowRequest(1, FRONTIER), turn()) and stalls(WindowRequest(1, "spiral", EAST), turn())
    assert stalls(WindowRequest(1, DISC, EAST), turn())  # a disc has no contact to change


def test_looking_along_a_new_plan_is_a_change_and_the_same_look_or_none_is_not() -> None:
    t = at_a_wall(plan=(WEST,))
    assert stalls(WindowRequest(2, FRONTIER, EAST, plan=(WEST,)), t)
    assert stalls(WindowRequest(2, FRONTIER, EAST), t)  # dropping the look changes nothing the agent shows
    assert not stalls(WindowRequest(2, FRONTIER, EAST, plan=(neighbor(ROBOT, 1),)), t)


def test_attempts_and_verdicts_are_written_to_the_trace_as_they_are() -> None:
    verdict = Verdict(TOPOLOGY, "move 1 breaks the path")
    assert verdict.to_dict() == {"check": TOPOLOGY, "reason": "move 1 breaks the path"}
    assert Attempt("rule", GOOD, ()).to_dict() == {"reasoner": "rule", "decision": GOOD.to_dict(), "verdicts": []}
    raised = Attempt("llm", None, (verdict,), {"answer": "north?"})
    assert raised.to_dict() == {
        "reasoner": "llm",
        "decision": None,
        "verdicts": [verdict.to_dict()],
        "extra": {"answer": "north?"},
    }


class Scripted(Reasoner):
    """Answers with ``answers`` in turn (the last one from then on), keeping every turn it was given."""

    name = "scripted"

    def __init__(self, *answers: Decision | Exception) -> None:
        self.answers = list(answers)
        self.inputs: list[TurnInput] = []

    def decide(self, turn: TurnInput) -> Decision:
        self.inputs.append(turn)
        answer = self.answers.pop(0) if len(self.answers) > 1 else self.answers[0]
        if isinstance(answer, Exception):
            raise answer
        return answer


class Model(Scripted):
    """A scripted language model: its accepted decisions are attributed to the model."""

    is_llm = True


GOOD, JUMP, BUMP = move(EAST), move((4, 2)), move(WEST)
"""With :func:`turn` ``(blocked=[WEST])``: a good move, a topology rejection, an obstacle rejection."""


def reasons(*decisions: Decision) -> list[str]:
    t = turn(blocked=[WEST])
    return [v.reason for d in decisions for v in verify(d, t)]


def test_the_first_attempt_is_the_turn_itself_and_an_accepted_one_is_returned_as_is() -> None:
    t, r = turn(), Scripted(GOOD)
    check = SelfCheck()
    out = check.decide(r, t, Scripted(GOOD))
    assert r.inputs == [t] and r.inputs[0] is t
    assert out.decision is GOOD and out.attempt == 1 and out.fell_back is False and out.rejections == 0
    assert out.source == DETERMINISTIC and check.rejections == 0 and check.fallbacks == 0


def test_each_retry_is_told_why_with_its_number_and_the_first_moves_rejected() -> None:
    t, r = turn(blocked=[WEST]), Model(JUMP, BUMP, GOOD)
    check = SelfCheck(max_retries=2)
    out = check.decide(r, t, Scripted(GOOD))
    assert [i.attempt for i in r.inputs] == [1, 2, 3]
    assert [i.feedback for i in r.inputs] == [(), tuple(reasons(JUMP)), tuple(reasons(JUMP, BUMP))]
    assert [i.rejected_moves for i in r.inputs] == [(), ((4, 2),), ((4, 2), WEST)]
    assert out.decision is GOOD and out.attempt == 3 and out.source == MODEL_FEEDBACK and not out.fell_back
    assert out.rejections == 2 and check.rejections == 2 and check.by_check == {TOPOLOGY: 1, OBSTACLE: 1}
    assert [a.accepted for a in out.attempts] == [False, False, True]
    assert [a.reasoner for a in out.attempts] == ["scripted"] * 3


def test_an_accepted_first_answer_of_a_model_is_its_own() -> None:
    assert SelfCheck().decide(Model(GOOD), turn(), None).source == MODEL_FIRST
    delegated = Decision(GOOD.moves, GOOD.window, "fast", delegated=True)
    assert SelfCheck().decide(Model(delegated), turn(), None).source == RULE_FAST


def test_a_repeated_mistake_is_fed_back_once() -> None:
    r = Scripted(JUMP, JUMP, GOOD)
    SelfCheck(max_retries=2).decide(r, turn(blocked=[WEST]), None)
    assert r.inputs[2].feedback == tuple(reasons(JUMP)) and r.inputs[2].rejected_moves == ((4, 2),)


def test_after_the_retries_the_fallback_decides_told_every_reason() -> None:
    r, fallback = Scripted(JUMP, BUMP), Scripted(GOOD)
    check = SelfCheck(max_retries=1)
    out = check.decide(r, turn(blocked=[WEST]), fallback)
    assert len(r.inputs) == 2 and len(fallback.inputs) == 1
    (told,) = fallback.inputs
    assert told.attempt == 1 and told.feedback == tuple(reasons(JUMP, BUMP)) and told.rejected_moves == ((4, 2), WEST)
    assert out.decision is GOOD and out.fell_back and out.source == RULE_FALLBACK and out.attempt == 0
    assert check.fallbacks == 1 and check.rejections == 2 and out.rejections == 2


def test_every_fallback_is_counted() -> None:
    check = SelfCheck(max_retries=0)
    for _ in range(3):
        check.decide(Scripted(JUMP), turn(blocked=[WEST]), Scripted(GOOD))
    assert check.fallbacks == 3 and check.rejections == 3 and check.by_check == {TOPOLOGY: 3}


def test_a_rejected_fallback_leaves_the_turn_without_a_decision() -> None:
    check = SelfCheck(max_retries=0)
    out = check.decide(Scripted(JUMP), turn(blocked=[WEST]), Scripted(BUMP))
    assert out.decision is None and out.fell_back and out.source is None and len(out.attempts) == 2
    assert check.fallbacks == 1 and check.rejections == 2


@pytest.mark.parametrize("fallback", ["none", "itself"])
def test_without_a_fallback_or_with_the_reasoner_as_its_own_the_turn_has_no_decision(fallback: str) -> None:
    r = Scripted(JUMP)
    check = SelfCheck(max_retries=2)
    out = check.decide(r, turn(blocked=[WEST]), None if fallback == "none" else r)
    assert out.decision is None and out.fell_back is False and len(out.attempts) == 3 and len(r.inputs) == 3
    assert check.fallbacks == 0 and check.rejections == 3


def answer_of(raised: Exception) -> tuple[tuple[Verdict, ...], dict[str, object]]:
    """The verdicts and the extra Self-Check records for a reasoner that raised ``raised``."""
    out = SelfCheck(max_retries=0).decide(Scripted(raised), turn(), None)
    (attempt,) = out.attempts
    assert attempt.decision is None and not attempt.accepted and attempt.reasoner == "scripted"
    return attempt.verdicts, attempt.extra


def test_an_answer_that_does_not_parse_is_rejected_with_its_check_reason_and_extra() -> None:
    assert answer_of(ReasonerError("no JSON", extra={"answer": "north?"})) == (
        (Verdict(PARSE, "no JSON"),),
        {"answer": "north?"},
    )
    assert answer_of(ReasonerError("bad cell", check=CLAIM)) == ((Verdict(CLAIM, "bad cell"),), {})


def test_a_reasoner_that_crashes_is_rejected_with_the_exception_named() -> None:
    boom = RuntimeError("boom")
    assert answer_of(boom) == ((Verdict(REASONER_ERROR, "RuntimeError: boom"),), {})
    boom.extra = {"prompt": "p"}  # type: ignore[attr-defined]
    assert answer_of(boom)[1] == {"prompt": "p"}


def test_an_unavailable_endpoint_ends_the_turn_instead_of_being_rejected() -> None:
    check = SelfCheck()
    with pytest.raises(ReasonerUnavailable):
        check.decide(Scripted(ReasonerUnavailable(FailureKind.LLM_UNAVAILABLE)), turn(), Scripted(GOOD))
    assert check.rejections == 0 and check.fallbacks == 0


def test_switched_off_the_first_proposal_is_executed_unverified() -> None:
    check, t, r = SelfCheck(enabled=False), turn(), Scripted(JUMP)
    out = check.decide(r, t, Scripted(GOOD))
    assert r.inputs == [t] and out.decision is JUMP and out.attempts[0].verdicts == () and check.rejections == 0
    assert (out.attempt, out.source, out.fell_back) == (1, DETERMINISTIC, False)
    raised = check.decide(Scripted(RuntimeError("boom")), t, Scripted(GOOD))
    assert raised.decision is None and raised.fell_back is False and len(raised.attempts) == 1
    assert check.rejections == 1 and check.fallbacks == 0
