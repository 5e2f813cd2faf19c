"""Shared fixtures of the LLM tests: a scripted server on 127.0.0.1 and short SDK retry settings."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from satplanner.llm.scripted_server import SECRET, FakeLLMServer, Responder


@pytest.fixture(autouse=True)
def _api_key(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every test runs with a known secret key and no ambient base URL."""
    monkeypatch.setenv("OPENAI_API_KEY", SECRET)
    monkeypatch.delenv("OPENAI_BASE_URL", raising=False)


@pytest.fixture
def serve() -> Iterator[object]:
    """``serve(responder, **kwargs)`` starts a :class:`FakeLLMServer`; all are stopped after the test."""
    servers: list[FakeLLMServer] = []

    def start(responder: Responder, **kwargs: object) -> FakeLLMServer:
        server = FakeLLMServer(responder, **kwargs).start()  # type: ignore[arg-type]
        servers.append(server)
        return server

    yield start
    for server in servers:
        server.__exit__()
