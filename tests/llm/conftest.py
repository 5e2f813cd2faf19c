"""Shared fixtures of the LLM tests: a known API key (the scripted server, ``serve``, is the suite-wide fixture)."""

from __future__ import annotations

import pytest

from satplanner.testing.llm_server import SECRET


@pytest.fixture(autouse=True)
def _api_key(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every test runs with a known secret key and no ambient base URL."""
    monkeypatch.setenv("OPENAI_API_KEY", SECRET)
    monkeypatch.delenv("OPENAI_BASE_URL", raising=False)
