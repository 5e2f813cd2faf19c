"""The OpenAI-compatible client against a real HTTP server: fallbacks, retries, reasoning models, cache."""

from __future__ import annotations

import re
import time
from pathlib import Path

import pytest

from satplanner.errors import InputError
from satplanner.llm.cache import ReplayMissError, ResponseCache
from satplanner.llm.client import PLACEHOLDER_KEY, LLMClient, LLMRequestError, LLMUnavailableError
from satplanner.llm.parsing import DECISION_SCHEMA
from satplanner.testing.llm_server import Reply, decision_json, fast_options, scripted

MESSAGES = [{"role": "system", "content": "You plan."}, {"role": "user", "content": "YOU ARE AT (1, 1)"}]


def test_structured_answer_and_usage(serve) -> None:
    server = serve(scripted(Reply(decision_json([(2, 1)]))))
    client = LLMClient(fast_options(server.url))
    reply = client.chat(MESSAGES, DECISION_SCHEMA, "turn 0")
    client.close()
    assert '"moves": [[2, 1]]' in reply.content
    assert reply.structured and not reply.cached
    assert reply.prompt_tokens and reply.prompt_tokens > 0 and reply.completion_tokens
    assert reply.latency_s > 0
    body = server.requests[0].body
    assert body["response_format"]["type"] == "json_schema"
    assert body["response_format"]["json_schema"]["strict"] is True
    assert body["temperature"] == 0.0 and body["max_tokens"] > 0


def test_server_without_structured_output_gets_plain_instructions(serve) -> None:
    server = serve(scripted(Reply("a"), Reply("b")), reject_schema=True)
    client = LLMClient(fast_options(server.url))
    first = client.chat(MESSAGES, DECISION_SCHEMA, "turn 0")
    second = client.chat([*MESSAGES, {"role": "user", "content": "again"}], DECISION_SCHEMA, "turn 1")
    client.close()
    assert (first.content, second.content) == ("a", "b")
    assert not first.structured and not second.structured
    # one refused request, then plain ones only: the refusal is remembered
    assert ["response_format" in r.body for r in server.requests] == [True, False, False]


@pytest.mark.parametrize(
    ("model", "roles", "token_parameter", "output", "temperature"),
    [
        ("gpt-4o", ["system", "user"], "max_tokens", "json_schema", True),
        ("o1", ["developer", "user"], None, "json_schema", False),
        ("o3-mini", ["developer", "user"], None, "json_schema", False),
        ("o1-mini", ["user"], None, None, False),
        ("deepseek-reasoner", ["system", "user"], None, "json_object", False),
        ("deepseek-chat", ["system", "user"], "max_tokens", "json_object", True),
        ("deepseek-r1:7b", ["system", "user"], "max_tokens", None, True),  # a local R1 distill: thinks inline
    ],
)
def test_each_model_family_is_asked_the_way_it_accepts(serve, model, roles, token_parameter, output, temperature):
    server = serve(scripted(Reply("{}")))
    client = LLMClient(fast_options(server.url, model=model))
    client.chat(MESSAGES, DECISION_SCHEMA, "turn 0")
    client.close()
    body = server.requests[0].body
    assert [m["role"] for m in body["messages"]] == roles
    assert "You plan." in body["messages"][0]["content"]  # o1-mini: the system prompt leads the user turn
    assert {k for k in ("max_tokens", "max_completion_tokens") if k in body} == ({token_parameter} - {None})
    assert (body.get("response_format") or {}).get("type") == output
    assert ("temperature" in body) is temperature
    assert len(server.requests) == 1  # decided up front, not by failing first


def test_o1_s_cap_is_sent_as_max_completion_tokens(serve) -> None:
    server = serve(scripted(Reply("{}")))
    client = LLMClient(fast_options(server.url, model="o1", max_tokens=2000))
    client.chat(MESSAGES, DECISION_SCHEMA, "turn 0")
    client.close()
    assert server.requests[0].body["max_completion_tokens"] == 2000 and "max_tokens" not in server.requests[0].body


def test_r1_reasoning_content_is_kept_in_the_reply_and_the_cache(serve, tmp_path: Path) -> None:
    server = serve(scripted(Reply(decision_json([(2, 1)]), reasoning="Let me think about the hexagons...")))
    client = LLMClient(fast_options(server.url, model="deepseek-reasoner"), cache=ResponseCache(tmp_path / "c.sqlite"))
    reply = client.chat(MESSAGES, DECISION_SCHEMA, "turn 0")
    again = client.chat(MESSAGES, DECISION_SCHEMA, "turn 0")
    client.close()
    assert reply.reasoning == again.reasoning == "Let me think about the hexagons..."
    assert again.cached and len(server.requests) == 1


def test_a_local_reasoning_model_thinks_before_the_json(serve) -> None:
    thought = "<think>The goal is east. (2, 1) is free, so E.</think>\n" + decision_json([(2, 1)])
    server = serve(scripted(Reply(thought)))
    client = LLMClient(fast_options(server.url, model="local:DeepSeek-R1-Distill-Qwen-1.5B-Q4_K_M.gguf"))
    reply = client.chat(MESSAGES, DECISION_SCHEMA, "turn 0")
    client.close()
    assert "response_format" not in server.requests[0].body  # no grammar that would forbid the thinking
    assert reply.reasoning == "The goal is east. (2, 1) is free, so E."
    assert reply.content.startswith('{"moves": [[2, 1]]')


def test_a_400_that_is_not_about_structured_output_does_not_turn_it_off(serve) -> None:
    server = serve(scripted(Reply(status=400, error="this model's maximum context length is 4096 tokens"), Reply("{}")))
    client = LLMClient(fast_options(server.url))
    with pytest.raises(LLMRequestError, match="context length"):
        client.chat(MESSAGES, DECISION_SCHEMA, "turn 0")
    reply = client.chat(MESSAGES, DECISION_SCHEMA, "turn 1")
    client.close()
    assert reply.structured and server.requests[1].body["response_format"]["type"] == "json_schema"


def test_a_provider_without_json_schema_support_gets_json_mode_or_plain(serve) -> None:
    server = serve(scripted(Reply("{}")), reject_schema=True)
    client = LLMClient(fast_options(server.url, model="deepseek-chat"))
    client.chat(MESSAGES, DECISION_SCHEMA, "turn 0")
    client.close()
    kinds = [(r.body.get("response_format") or {}).get("type") for r in server.requests]
    assert kinds == ["json_object", None]  # JSON mode first (the family's), plain after its refusal


def test_per_kind_timeouts_and_no_re_send_to_a_local_server(serve) -> None:
    server = serve(lambda request: Reply("late", delay_s=0.8))
    client = LLMClient(fast_options(server.url, max_retries=2, timeout_s=0.3, summary_timeout_s=2.0, local=True))
    assert client.chat(MESSAGES, None, "summary", kind="summary").content == "late"  # the longer summary timeout
    with pytest.raises(LLMUnavailableError, match="not re-sent"):
        client.chat(MESSAGES, None, "turn 0")
    client.close()
    assert len(server.requests) == 2  # the timed-out decision was sent once


def test_rate_limit_then_success_is_retried_by_the_sdk(serve) -> None:
    server = serve(scripted(Reply(status=429, headers={"retry-after-ms": "20"}), Reply("ok")))
    client = LLMClient(fast_options(server.url))
    reply = client.chat(MESSAGES, None, "turn 0")
    client.close()
    assert reply.content == "ok" and reply.retries == 1
    assert len(server.requests) == 2


def test_server_error_forever_is_unavailable_after_the_retries(serve) -> None:
    server = serve(lambda request: Reply(status=500, error="boom"))
    client = LLMClient(fast_options(server.url, max_retries=2))
    t0 = time.perf_counter()
    with pytest.raises(LLMUnavailableError, match="unavailable after 2 retries"):
        client.chat(MESSAGES, None, "turn 0")
    client.close()
    assert len(server.requests) == 3  # the first attempt and two retries
    assert time.perf_counter() - t0 < 10


def test_timeout_is_unavailable(serve) -> None:
    server = serve(lambda request: Reply("late", delay_s=1.5))
    client = LLMClient(fast_options(server.url, max_retries=0, timeout_s=0.3))
    with pytest.raises(LLMUnavailableError, match=r"no answer within 0\.3 s"):
        client.chat(MESSAGES, None, "turn 0")
    client.close()


def test_nothing_listening_is_unavailable(serve) -> None:
    server = serve(scripted())
    url = server.url
    server.stop()
    client = LLMClient(fast_options(url, max_retries=0))
    with pytest.raises(LLMUnavailableError):
        client.chat(MESSAGES, None, "turn 0")
    client.close()


def test_a_refused_request_is_a_request_error(serve) -> None:
    server = serve(lambda request: Reply(status=404, error="model 'nope' not found"))
    client = LLMClient(fast_options(server.url))
    with pytest.raises(LLMRequestError, match="not found"):
        client.chat(MESSAGES, None, "turn 0")
    client.close()


def test_remote_endpoint_without_key_is_an_input_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("OPENAI_API_KEY")
    with pytest.raises(InputError, match="OPENAI_API_KEY"):
        LLMClient(fast_options("https://api.example.com/v1"))


def test_local_endpoint_without_key_uses_a_placeholder(serve, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("OPENAI_API_KEY")
    server = serve(scripted(Reply("ok")))
    client = LLMClient(fast_options(server.url))
    client.chat(MESSAGES, None, "turn 0")
    client.close()
    assert server.requests[0].headers["authorization"] == f"Bearer {PLACEHOLDER_KEY}"


def test_base_url_defaults_to_the_environment(serve, monkeypatch: pytest.MonkeyPatch) -> None:
    server = serve(scripted(Reply("from env")))
    monkeypatch.setenv("OPENAI_BASE_URL", server.url)
    client = LLMClient(fast_options(None))
    assert client.chat(MESSAGES, None, "turn 0").content == "from env"
    client.close()


def test_cache_answers_a_repeated_request_without_the_network(serve, tmp_path: Path) -> None:
    server = serve(scripted(Reply("first"), Reply("second")))
    cache_path = tmp_path / "llm.sqlite"
    client = LLMClient(fast_options(server.url), cache=ResponseCache(cache_path))
    a = client.chat(MESSAGES, DECISION_SCHEMA, "turn 0")
    b = client.chat(MESSAGES, DECISION_SCHEMA, "turn 0")
    client.close()
    assert (a.content, b.content) == ("first", "first")
    assert b.cached and not a.cached and a.key == b.key
    assert len(server.requests) == 1
    # a different parameter is a different request
    client = LLMClient(fast_options(server.url, temperature=0.7), cache=ResponseCache(cache_path))
    assert client.chat(MESSAGES, DECISION_SCHEMA, "turn 0").content == "second"
    client.close()


def test_replay_answers_only_from_the_cache(serve, tmp_path: Path) -> None:
    server = serve(scripted(Reply("recorded")))
    cache_path = tmp_path / "llm.sqlite"
    recorder = LLMClient(fast_options(server.url), cache=ResponseCache(cache_path))
    recorder.chat(MESSAGES, DECISION_SCHEMA, "turn 0")
    recorder.close()
    server.stop()
    replay = LLMClient(fast_options(server.url), cache=ResponseCache(cache_path, read_only=True), replay=True)
    assert replay.chat(MESSAGES, DECISION_SCHEMA, "turn 0").content == "recorded"
    with pytest.raises(ReplayMissError, match="trial t7 turn 3"):
        replay.chat([*MESSAGES, {"role": "user", "content": "new"}], DECISION_SCHEMA, "trial t7 turn 3")
    replay.close()
    with pytest.raises(InputError, match=re.escape("replay needs a response cache: replay(llm_cache=PATH)")):
        LLMClient(fast_options(server.url), replay=True)


def test_cache_is_in_wal_mode(tmp_path: Path) -> None:
    cache = ResponseCache(tmp_path / "c.sqlite")
    assert cache._db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    cache.close()


def test_replay_of_a_missing_cache_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(Exception, match="does not exist"):
        ResponseCache(tmp_path / "missing.sqlite", read_only=True)
