"""Answer parsing: what models really send (fences, prose, trailing commas, spelled-out directions)."""

from __future__ import annotations

import json

import pytest
from hypothesis import given
from hypothesis import strategies as st

from satplanner.llm.parsing import (
    DECISION_SCHEMA,
    SUMMARY_FIELDS,
    Answer,
    ParseFailure,
    WindowAsk,
    parse_decision,
    parse_summary,
)
from satplanner.testing.llm_server import decision_json


def test_a_well_formed_answer() -> None:
    answer = parse_decision(decision_json([(5, 3)], obstacles=[(6, 3)], rationale="east is open"))
    assert isinstance(answer, Answer)
    assert answer.moves == ((5, 3),)
    assert answer.window == WindowAsk(1, "disc", None, "both")
    assert answer.obstacles == ((6, 3),) and answer.rationale == "east is open"
    assert answer.side is None and answer.unreachable is None


@pytest.mark.parametrize(
    "wrap",
    [
        "```json\n{}\n```",
        "Sure! Here is my move:\n```\n{}\n```\nGood luck.",
        "I will go east. {} That is my answer.",
        "<think>the wall is east, so...</think>\n{}",
    ],
)
def test_fences_prose_and_thinking_around_the_json(wrap: str) -> None:
    answer = parse_decision(wrap.replace("{}", decision_json([(5, 3)])))
    assert isinstance(answer, Answer) and answer.moves == ((5, 3),)


def test_trailing_commas_are_tolerated() -> None:
    answer = parse_decision('{"moves": [[5, 3],], "window": {"size": 2, "mode": "disc",}, "rationale": "x",}')
    assert isinstance(answer, Answer) and answer.moves == ((5, 3),) and answer.window.size == 2  # type: ignore[union-attr]


def test_directions_and_cell_spellings() -> None:
    answer = parse_decision('{"moves": ["E", "north-east", "3,4", {"move": "SW"}], "window": 1}')
    assert isinstance(answer, Answer)
    assert answer.moves == (0, 1, (3, 4), 4)
    answer = parse_decision('{"moves": [{"x": 1, "y": 2}, {"move": "E", "to": [2, 2]}]}')
    assert isinstance(answer, Answer) and answer.moves == ((1, 2), (2, 2))
    assert parse_decision('{"move": "W"}') == parse_decision('{"moves": ["W"]}')
    single = parse_decision('{"moves": [4, 7]}')
    assert isinstance(single, Answer) and single.moves == ((4, 7),)


def test_a_truncated_answer_is_not_mistaken_for_its_nested_window() -> None:
    text = decision_json([(5, 3)], obstacles=[(6, 3), (7, 3)])
    cut = text[: text.index('"obstacles"') + 20]  # the window object is complete, the answer is not
    result = parse_decision(cut)
    assert isinstance(result, ParseFailure) and "malformed" in result.reason


def test_frontier_window_request() -> None:
    window = '{"size": 3, "mode": "frontier", "contact": [6, 3], "side": "positive"}'
    text = '{"moves": [], "window": ' + window + ', "side": "none"}'
    answer = parse_decision(text)
    assert isinstance(answer, Answer) and answer.window == WindowAsk(3, "frontier", (6, 3), "positive")


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("", "empty answer"),
        ("   \n", "empty answer"),
        ("I think I should go east.", "no JSON object"),
        ('{"moves": [[5, 3]', "malformed"),
        ("{'moves': [[5, 3]]}", "malformed"),
        ('{"window": 1}', "no 'moves'"),
        ('{"moves": ["N"]}', "neither an [x, y] cell nor a direction"),
        ('{"moves": [[1, 2, 3]]}', "neither an [x, y] cell"),
        ('{"moves": [], "window": {"size": 9}}', "window size must be an integer 1..6"),
        ('{"moves": [], "window": {"size": 2, "mode": "frontier", "contact": []}}', "needs 'contact'"),
        ('{"moves": [], "side": "left"}', "side must be one of"),
        ('{"moves": [], "obstacles": "all of them"}', "'obstacles' must be a list"),
        ('{"moves": [[0, 0], [0, 0], [0, 0], [0, 0], [0, 0], [0, 0], [0, 0], [0, 0], [0, 0]]}', "too many moves"),
    ],
)
def test_failures_are_labelled(text: str, reason: str) -> None:
    result = parse_decision(text)
    assert isinstance(result, ParseFailure)
    assert reason in result.reason


@given(st.text(max_size=300))
def test_any_text_gives_an_answer_or_a_labelled_failure(text: str) -> None:
    result = parse_decision(text)
    assert isinstance(result, Answer | ParseFailure)
    if isinstance(result, ParseFailure):
        assert result.reason


def test_the_schema_lists_every_property_as_required() -> None:
    """Strict structured output (OpenAI) needs every property required and no extra ones."""
    for schema in (DECISION_SCHEMA, DECISION_SCHEMA["properties"]["window"]):
        assert sorted(schema["required"]) == sorted(schema["properties"])
        assert schema["additionalProperties"] is False


def test_summary_needs_every_field_the_model_writes() -> None:
    full = {f: [] for f in SUMMARY_FIELDS}
    parsed = parse_summary("```json\n" + json.dumps(full) + "\n```")
    assert not isinstance(parsed, ParseFailure) and set(parsed.fields) == set(SUMMARY_FIELDS)
    partial = parse_summary(json.dumps({"verified_patterns": "a wall at y=3"}))
    assert isinstance(partial, ParseFailure) and "hypotheses" in partial.reason
