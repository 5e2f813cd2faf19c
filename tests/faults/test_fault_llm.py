"""The LLM endpoint misbehaving: every bad response shape, huge answers, hangs, long retry-after.

Each ends as a defined outcome, never a traceback: a malformed response or a dead endpoint ends
the trial ``llm-unavailable``, a huge answer is refused by the parser (and stored capped), and
every wait is bounded by the client's timeout.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest
from fault_table import record

from satplanner.llm.cache import ResponseCache
from satplanner.llm.client import LLMBadResponseError, LLMClient, LLMUnavailableError
from satplanner.llm.parsing import MAX_ANSWER_CHARS, ParseFailure, parse_decision, parse_summary
from satplanner.planners import Problem, make_planner
from satplanner.spec import Spec
from satplanner.testing.llm_server import SECRET, Reply, Request, fast_options, greedy
from satplanner.world.hexmap import HexMap

GOOD = {"id": "x", "object": "chat.completion", "created": 1, "model": "m"}


def completion(**choice: object) -> bytes:
    return json.dumps({**GOOD, "choices": [{"index": 0, "finish_reason": "stop", **choice}]}).encode()


BAD_SHAPES: dict[str, bytes] = {
    "not JSON": b"<html>502 bad gateway</html>",
    "truncated JSON": completion(message={"role": "assistant", "content": "{}"})[:50],
    "empty body": b"",
    "JSON array": b"[]",
    "JSON string": b'"hello"',
    "JSON number": b"42",
    "JSON null": b"null",
    "no choices": json.dumps(GOOD).encode(),
    "empty choices": json.dumps({**GOOD, "choices": []}).encode(),
    "choices an object": json.dumps({**GOOD, "choices": {"0": {}}}).encode(),
    "choice a string": json.dumps({**GOOD, "choices": ["hi"]}).encode(),
    "no message": completion(),
    "message a string": completion(message="hi"),
    "content a number": completion(message={"role": "assistant", "content": 42}),
    "content an object": completion(message={"role": "assistant", "content": {"moves": [[1, 3]]}}),
    "content parts not text": completion(message={"role": "assistant", "content": [{"type": "image"}]}),
}


@pytest.fixture(autouse=True)
def _api_key(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("OPENAI_API_KEY", SECRET)
    monkeypatch.delenv("OPENAI_BASE_URL", raising=False)


def open_map(width: int = 12) -> HexMap:
    return HexMap(np.zeros((7, width), dtype=bool), f"open{width}")


def plan(url: str, width: int = 12, **extra: str):
    values = {"model": "fake-model", "base_url": url, "max_retries": "0", "timeout": "1.0", **extra}
    planner = make_planner("satplanner", reasoner=Spec("llm", tuple(values.items())))
    try:
        return planner.plan(Problem(open_map(width), (1, 3), (width - 2, 3)))
    finally:
        planner.close()  # type: ignore[attr-defined]


@pytest.mark.parametrize("shape", list(BAD_SHAPES))
def test_every_bad_response_shape_is_a_defined_error(serve, shape: str) -> None:
    server = serve(lambda request: Reply(body=BAD_SHAPES[shape]))
    client = LLMClient(fast_options(server.url, max_retries=0))
    with pytest.raises(LLMBadResponseError, match="malformed response") as info:
        client.chat([{"role": "user", "content": "x"}], None, "turn 1")
    assert isinstance(info.value, LLMUnavailableError) and SECRET not in str(info.value)
    client.close()


def test_bad_responses_at_the_summary_and_at_every_turn_are_defined_outcomes(serve) -> None:
    """Good decisions but a body that is no completion for the state summary: the draft summary is kept.

    (This is where a bad body used to crash ``plan``.) Bad from the first turn: ``llm-unavailable``.
    """
    answer = greedy()
    shapes = iter(BAD_SHAPES.values())
    outcomes = []
    for _ in range(3):
        body = next(shapes)

        def respond(request: Request, body: bytes = body) -> Reply:
            return Reply(body=body) if request.kind == "summary" else answer(request)

        server = serve(respond)
        result = plan(server.url, width=30)  # long enough for the first state summary
        outcomes.append((result.success, result.details["reasoner_stats"]["summary_failures"] > 0))
        assert any(r.kind == "summary" for r in server.requests)
    assert outcomes == [(True, True)] * 3
    tried = 0
    for body in BAD_SHAPES.values():  # and from the first turn, for every shape
        server = serve(lambda request, body=body: Reply(body=body))
        result = plan(server.url)
        assert not result.success and result.failure_reason == "llm-unavailable"
        tried += 1
    record("llm-bad-shapes", tried + 3, "at a turn: trial ends llm-unavailable; at the summary: draft kept")


def test_content_parts_and_junk_fields_are_read_leniently(serve) -> None:
    body = json.dumps({**GOOD, "choices": [{"index": 0, "finish_reason": 7, "message": {
        "role": "assistant", "content": [{"type": "text", "text": "he"}, {"type": "text", "text": "llo"}],
        "reasoning_content": 5}}], "usage": {"prompt_tokens": "many", "completion_tokens": -1}}).encode()  # fmt: skip
    server = serve(lambda request: Reply(body=body))
    client = LLMClient(fast_options(server.url, max_retries=0))
    reply = client.chat([{"role": "user", "content": "x"}], None, "turn 1")
    assert (reply.content, reply.finish_reason, reply.reasoning, reply.prompt_tokens) == ("hello", None, None, None)
    client.close()


def test_huge_answers_are_refused_fast_and_stored_capped(serve, tmp_path: Path) -> None:
    huge = {
        "braces": "{" * 5_000_000,
        "nested": '{"a":' * 1_000_000,
        "prose": "think " * 900_000,
        "think": "<think>" * 700_000,
    }
    cache = ResponseCache(tmp_path / "cache.sqlite")
    texts = iter(huge.values())
    server = serve(lambda request: Reply(next(texts)))
    client = LLMClient(fast_options(server.url, max_retries=0, timeout_s=20.0), cache=cache)
    for i, _ in enumerate(huge):
        t0 = time.perf_counter()
        reply = client.chat([{"role": "user", "content": f"turn {i}"}], None, f"turn {i}")
        failure = parse_decision(reply.content)
        assert isinstance(failure, ParseFailure) and "too long" in failure.reason
        assert len(reply.content) == MAX_ANSWER_CHARS + 1
        assert time.perf_counter() - t0 < 10
    client.close()
    assert (tmp_path / "cache.sqlite").stat().st_size < 3 * len(huge) * MAX_ANSWER_CHARS
    record("llm-huge", len(huge), "refused by the parser ('too long'); stored cut to the cap", "nothing")


@pytest.mark.parametrize(
    "text",
    ["{" * 199_999, '{"moves":' * 20_000, "<think>" * 28_000, '"' * 199_999, "{" + "[" * 100_000, "}{" * 99_999],
    ids=["braces", "nested", "think", "quotes", "brackets", "closing-first"],
)
def test_the_parser_is_linear_under_the_cap(text: str) -> None:
    t0 = time.perf_counter()
    assert isinstance(parse_decision(text), ParseFailure)
    assert isinstance(parse_summary(text), ParseFailure)
    assert time.perf_counter() - t0 < 3  # 7 s for the first of these when it was quadratic


def test_a_hanging_endpoint_is_bounded_by_the_timeout(serve) -> None:
    server = serve(lambda request: Reply("{}", delay_s=5.0))
    t0 = time.perf_counter()
    result = plan(server.url, timeout="0.4")
    assert not result.success and result.failure_reason == "llm-unavailable"
    assert time.perf_counter() - t0 < 4
    record("llm-hang", len(server.requests), "llm-unavailable after the timeout (0.4 s per attempt)")


def test_a_retry_after_beyond_the_limit_is_reported_as_no_retry(serve) -> None:
    server = serve(lambda request: Reply(status=429, headers={"retry-after": "3600"}))
    client = LLMClient(fast_options(server.url, max_retries=2))
    with pytest.raises(LLMUnavailableError, match=r"with no retry \(the server asked to wait 3600 s") as info:
        client.chat([{"role": "user", "content": "x"}], None, "turn 1")
    assert "2 retries" not in str(info.value) and len(server.requests) == 1
    client.close()
    flaky = serve(lambda request: Reply(status=503, error="overloaded"))
    client = LLMClient(fast_options(flaky.url, max_retries=1))
    with pytest.raises(LLMUnavailableError, match="after 1 retry:"):
        client.chat([{"role": "user", "content": "x"}], None, "turn 1")
    assert len(flaky.requests) == 2
    client.close()
    record("llm-retry-after", 2, "reported as it happened: 'with no retry' / 'after 1 retry'")
