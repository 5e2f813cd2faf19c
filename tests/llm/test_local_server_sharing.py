"""Reasoners of one process that serve the same model file share one embedded server (no second load)."""

from __future__ import annotations

from pathlib import Path

import pytest

from satplanner.llm import local_server
from satplanner.llm.local_server import LocalModelServer, acquire_server, release_server
from satplanner.planners.registry import make_planner


@pytest.fixture
def started(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """Record starts and stops instead of launching llama.cpp."""
    events: list[str] = []
    monkeypatch.setattr(LocalModelServer, "start", lambda self: events.append(f"start {self.n_ctx}"))

    def stop(self: LocalModelServer) -> None:
        events.append(f"stop {self.n_ctx}")
        self._log.close()

    monkeypatch.setattr(LocalModelServer, "stop", stop)
    return events


@pytest.fixture
def gguf(tmp_path: Path) -> Path:
    path = tmp_path / "m.gguf"
    path.write_bytes(b"GGUF")
    return path


def test_one_server_per_model_context_and_threads_stopped_by_its_last_holder(started: list[str], gguf: Path) -> None:
    a = acquire_server(gguf, n_ctx=4096, threads=1)
    b = acquire_server(gguf, n_ctx=4096, threads=1)
    c = acquire_server(gguf, n_ctx=8192, threads=1)
    assert a is b and a is not c
    assert started == ["start 4096", "start 8192"]
    release_server(a)
    assert started == ["start 4096", "start 8192"]
    release_server(b)
    release_server(c)
    assert started == ["start 4096", "start 8192", "stop 4096", "stop 8192"]
    assert not local_server._SHARED


def test_the_four_table_ii_reasoners_start_one_server(started: list[str], gguf: Path) -> None:
    reasoner = f"hybrid(local_model={gguf},local_threads=1,context=4096,fallback=none,mode=choice)"
    specs = ["", "memory=false,", "aow=false,", "self_check=false,"]
    planners = [make_planner(f"satplanner:{s}reasoner={reasoner}") for s in specs]
    clients = [p.agent().reasoner.client() for p in planners]
    assert len({c.options.base_url for c in clients}) == 1
    assert started == ["start 4096"]
    for planner in planners:
        planner.close()
    assert started == ["start 4096", "stop 4096"]
