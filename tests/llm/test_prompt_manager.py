"""The Prompt Manager: o = o_system + o_memory + o_sensor says exactly what the agent knows."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from satplanner.agent.memory import Memory, TurnRecord
from satplanner.agent.reasoner import SummaryRequest, TurnInput
from satplanner.agent.window import disc_window, frontier_window
from satplanner.llm import prompt_manager
from satplanner.llm.prompt_manager import decision_prompt, draw, summary_prompt, system_text
from satplanner.sim.sensors import BLOCKED, FREE, BeliefMap
from satplanner.testing.llm_server import read_prompt
from satplanner.world.hexgrid import DIRECTION_NAMES, neighbor

GOAL = (10, 5)


def belief_with_wall() -> BeliefMap:
    """A 12x10 belief: everything seen free except a wall at x = 6, rows 2..7, and an unseen top row."""
    b = BeliefMap(12, 10)
    b.state[:, :] = FREE
    b.state[2:8, 6] = BLOCKED
    b.state[0, :] = 0
    return b


def turn_at(position: tuple[int, int], size: int = 1, memory: Memory | None = None, **kw: object) -> TurnInput:
    window = disc_window(belief_with_wall(), position, size)
    view = memory.view(position) if memory is not None else None
    return TurnInput(
        turn=3, steps=2, position=position, start=(2, 5), goal=GOAL, map_size=(12, 10), window=window,
        memory=view, max_steps=480, **kw,  # type: ignore[arg-type]
    )  # fmt: skip


@pytest.mark.parametrize("row", [4, 5])
def test_the_action_table_agrees_with_the_geometry(row: int) -> None:
    text = system_text((2, 5), GOAL, (12, 10))
    line = next(ln for ln in text.splitlines() if ln.strip().startswith(f"on an {'odd' if row & 1 else 'even'} row"))
    x = 7
    for name in DIRECTION_NAMES:
        dx, dy = re.search(rf"\b{name} \(x([+-]\d)?, y([+-]\d)?\)", line).groups()  # type: ignore[union-attr]
        assert (x + int(dx or 0), row + int(dy or 0)) == neighbor((x, row), DIRECTION_NAMES.index(name))


def test_the_system_prompt_names_task_start_goal_and_format() -> None:
    text = system_text((2, 5), GOAL, (12, 10))
    assert "(2, 5)" in text and "(10, 5)" in text and "12 x 10" in text
    assert "odd-r" in text and '"moves"' in text and '"window"' in text


def test_the_sensor_text_lists_the_window_exactly() -> None:
    turn = turn_at((5, 5), size=2)
    prompt = decision_prompt(turn)
    facts = read_prompt(prompt.user)
    assert facts.position == (5, 5) and facts.goal == GOAL
    for name, (cell, state) in facts.neighbours.items():
        assert cell == neighbor((5, 5), DIRECTION_NAMES.index(name))
        assert state == {FREE: "free", BLOCKED: "blocked"}[turn.window.state(cell)]  # type: ignore[index]
    listed = re.findall(r"\((\d+), (\d+)\)", prompt.sensor.split("Window:")[1].split("Drawing")[0])
    assert {(int(x), int(y)) for x, y in listed} == set(turn.window.cells)
    assert "19 cells (14 free, 5 blocked, 0 unknown)" in prompt.sensor


def test_the_drawing_shows_each_cell_once() -> None:
    window = disc_window(belief_with_wall(), (5, 5), 2)
    picture = draw(window, GOAL)
    body = "".join(line.split(maxsplit=1)[1] if " " in line.strip() else "" for line in picture.splitlines()[1:])
    assert body.count("@") == 1
    assert body.count("#") == len(window.cells_in(BLOCKED))
    assert body.count(".") == len(window.cells_in(FREE)) - 1  # the robot's own cell is '@'
    rows = {int(line.split("=")[1].split()[0]): line for line in picture.splitlines()[1:]}
    margin = len("  y=5  ")  # x = 3 is the first column; each cell takes two characters
    assert rows[5][margin + 1 + 2 * (5 - 3)] == "@"  # an odd row is shifted by half a cell (one character)
    assert rows[4][margin + 2 * (6 - 3)] == "#"  # (6, 4) on an even row is not


def test_frontier_traces_are_shown() -> None:
    b = belief_with_wall()
    window = frontier_window(b, (5, 5), 3, (6, 5))
    turn = TurnInput(3, 2, (5, 5), (2, 5), GOAL, (12, 10), window, None, 480)
    text = decision_prompt(turn).sensor
    assert "Frontier of the obstacle at (6, 5)" in text
    assert "positive:" in text and "negative:" in text


def test_memory_renders_summary_recent_turns_and_local_memories() -> None:
    memory = Memory(GOAL, summary_interval=2)
    memory.record_position((4, 5))
    memory.record_turn(TurnRecord(1, (4, 5), disc_window(belief_with_wall(), (4, 5), 1), ((5, 5),), "east"))
    memory.record_position((5, 5))
    memory.context.replace_with(memory.draft_summary(1, (5, 5)))
    memory.record_turn(TurnRecord(2, (5, 5), disc_window(belief_with_wall(), (5, 5), 1), (), "look", ("bad move",)))
    text = decision_prompt(turn_at((5, 5), memory=memory)).memory
    for field in ("current position", "destination", "global obstacle list", "path history",
                  "verified obstacle patterns", "hypotheses", "key decision points"):  # fmt: skip
        assert field in text
    assert "turn 2 at (5, 5)" in text and "rejected: bad move" in text
    assert "Local memories near (5, 5)" in text and "(4, 5) relevance 0.50" in text
    assert decision_prompt(turn_at((5, 5))).memory == ""  # --no-memory: no memory section


def test_self_check_feedback_is_in_the_retry_prompt() -> None:
    prompt = decision_prompt(turn_at((5, 5), feedback=("move 1 to (6, 5) enters a known obstacle",)))
    assert "SELF-CHECK rejected" in prompt.user and "enters a known obstacle" in prompt.user
    assert "SELF-CHECK" not in decision_prompt(turn_at((5, 5))).user


def test_prompts_are_deterministic_and_grow_with_the_window() -> None:
    sizes = [len(decision_prompt(turn_at((5, 5), size=k)).text) for k in (1, 2, 3)]
    assert decision_prompt(turn_at((5, 5), size=2)) == decision_prompt(turn_at((5, 5), size=2))
    assert sizes[0] < sizes[1] < sizes[2]


def test_summary_prompt_asks_only_for_the_model_s_own_fields() -> None:
    memory = Memory(GOAL)
    memory.record_position((5, 5))
    request = SummaryRequest(9, (5, 5), GOAL, memory.view((5, 5)), memory.draft_summary(9, (5, 5)))
    prompt = summary_prompt(request, (2, 5), (12, 10))
    assert "STATE SUMMARY" in prompt.user and "end of turn 9" in prompt.user
    assert all(f in prompt.user for f in ("verified_patterns", "key_decision_points", "hypotheses"))
    assert "global_obstacles" not in prompt.user and "path_history" not in prompt.user  # Memory keeps the facts


def test_the_prompt_version_changes_with_any_template(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    copy = tmp_path / "prompts"
    shutil.copytree(Path(prompt_manager.__file__).parent / "prompts", copy)
    monkeypatch.setattr(prompt_manager, "_prompt_dir", lambda: copy)
    assert prompt_manager._prompt_version() == prompt_manager.PROMPT_VERSION
    (copy / "sensor.txt").write_text((copy / "sensor.txt").read_text() + "\nBe careful.\n")
    changed = prompt_manager._prompt_version()
    assert (
        changed != prompt_manager.PROMPT_VERSION
        and changed.split("-")[0] == prompt_manager.PROMPT_VERSION.split("-")[0]
    )


# --- what the model is told, compared with what rule sees ----------------------------------------------


def test_without_aow_the_prompt_says_the_window_is_fixed() -> None:
    fixed = decision_prompt(turn_at((5, 5), max_window=1, window_fixed=True)).system
    assert "fixed" in fixed and '"frontier"' not in fixed and "contact = the blocked neighbour" not in fixed
    adaptive = decision_prompt(turn_at((5, 5), max_window=4)).system
    assert "size is 1 to 4" in adaptive and "counter-clockwise" in adaptive  # the bound, the sides explained


def test_the_map_bounds_are_stated() -> None:
    assert "x = 0..11" in system_text((2, 5), GOAL, (12, 10)) and "y = 0..9" in system_text((2, 5), GOAL, (12, 10))


def test_every_obstacle_rule_knows_is_in_the_prompt_as_runs() -> None:
    memory = Memory(GOAL)
    old = disc_window(belief_with_wall(), (5, 3), 2)
    for turn in range(6):  # the wall was seen in a turn long before this one
        memory.record_turn(TurnRecord(turn, (5, 3), old, (), "looking", ()))
    prompt = decision_prompt(turn_at((2, 8), memory=memory))
    seen = {c for c in old.cells_in(BLOCKED)}
    assert seen and "Known obstacles" in prompt.memory
    rows = {y for _, y in seen}
    for y in rows:
        xs = sorted(x for x, yy in seen if yy == y)
        assert f"y={y}: x {prompt_manager.runs(xs)}" in prompt.memory


def test_runs_are_compact() -> None:
    assert prompt_manager.runs([2, 3, 4, 5, 8, 10, 11]) == "2-5, 8, 10-11"


def test_rule_s_rationales_are_labelled_and_reasons_given_once() -> None:
    memory = Memory(GOAL)
    window = disc_window(belief_with_wall(), (5, 5), 1)
    memory.record_turn(TurnRecord(0, (5, 5), window, (), "[rule fallback] fast thinking: move E", ("bad", "bad")))
    memory.record_turn(TurnRecord(1, (5, 5), window, (), "I go east", ()))
    text = decision_prompt(turn_at((5, 5), memory=memory, feedback=("x is wrong", "x is wrong"))).user
    assert "([rule fallback] fast thinking" in text and "(your rationale: I go east)" in text
    assert "rejected: bad" in text and "bad; bad" not in text
    assert text.count("x is wrong") == 1


def test_a_prompt_over_its_budget_is_trimmed_least_useful_first_not_refused() -> None:
    memory = Memory(GOAL)
    window = disc_window(belief_with_wall(), (5, 5), 3)
    for turn in range(10):
        memory.record_turn(TurnRecord(turn, (5, 5), window, (), f"thinking about turn {turn}", ()))
    turn = turn_at((5, 5), size=3, memory=memory)
    full = decision_prompt(turn)
    roomy = decision_prompt(turn, prompt_manager.PromptBudget(10_000, len))
    assert roomy == full and full.trimmed == 0
    budget = len(full.text) - 200
    tight = decision_prompt(turn, prompt_manager.PromptBudget(budget, len))
    assert tight.trimmed > 0 and len(tight.text) <= budget
    assert "Drawing" in tight.sensor and "left out: prompt budget" in tight.sensor  # the drawing went first
    assert "YOU ARE AT (5, 5)" in tight.user and "Neighbours" in tight.user  # the observation stays
    hopeless = decision_prompt(turn, prompt_manager.PromptBudget(10, len))
    assert hopeless.trimmed == len(prompt_manager._TRIM_STEPS) and "YOU ARE AT" in hopeless.user  # sent anyway
