"""Table II with an LLM reasoner: the scripted server over real HTTP, then the same run replayed
from its cache; LLM rows say who decided and what the calls cost."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from satplanner.cli.main import app
from satplanner.testing.llm_server import Reply, Request, greedy
from satplanner.world.dataset import write_dataset


@pytest.fixture(scope="module")
def tiny_dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("dataset")
    write_dataset(root, maps=1, pairs=2, seed=3)
    return root


def cli(*args: str) -> str:
    result = CliRunner().invoke(app, list(args))
    assert result.exit_code == 0, (result.output, result.exception)
    return result.stdout


def test_table2_runs_with_an_llm_reasoner_and_replays_from_its_cache(serve, tiny_dataset, tmp_path) -> None:
    server = serve(greedy())
    cache = tmp_path / "llm.sqlite"
    reasoner = f"llm(model=fake-model,base_url={server.url},llm_cache={cache},fallback=rule,timeout=60)"
    db = str(tmp_path / "r.sqlite")
    rows = json.loads(cli("bench", "--table2", "--reasoner", reasoner, "--scen", str(tiny_dataset), "--db", db,
                          "--json", "--quiet"))  # fmt: skip
    assert [r["ablation"] for r in rows] == ["full", "no-memory", "no-aow", "no-self-check"]
    assert all("reasoner=llm(" in r["planner"] and "fallback=rule" in r["planner"] for r in rows)
    for r in rows:
        assert r["trials"] == 2 and r["llm"]["calls"] > 0 and r["llm"]["trials"] == 2
        assert sum(r["llm"]["decision_shares"].values()) == pytest.approx(1.0)
    sent = len(server.requests)
    server.stop()
    replay = f"replay(llm_cache={cache},fallback=rule)"
    replayed = json.loads(cli("bench", "--table2", "--reasoner", replay, "--scen", str(tiny_dataset), "--db",
                              str(tmp_path / "replay.sqlite"), "--json", "--quiet"))  # fmt: skip
    assert len(server.requests) == sent  # nothing sent
    for a, b in zip(rows, replayed, strict=True):
        assert (a["success_rate"], a["path_length"], a["search_space"]) == (
            b["success_rate"],
            b["path_length"],
            b["search_space"],
        )
        assert b["llm"]["decision_shares"] == a["llm"]["decision_shares"]


def test_table_shows_fallback_share_and_cost_of_llm_rows(serve, tiny_dataset, tmp_path) -> None:
    def wrong_half(request: Request) -> Reply:  # every other decision request gets an unreadable answer
        return Reply("no idea") if request.index % 2 else greedy()(request)

    server = serve(wrong_half)
    db = str(tmp_path / "r.sqlite")
    spec = f"satplanner:reasoner=llm(model=fake-model,base_url={server.url},fallback=rule,max_retries=0,timeout=60)"
    cli("bench", "--planner", spec, "--scen", str(tiny_dataset), "--db", db, "--quiet")
    text = cli("table", db, "--price-in", "2.5", "--price-out", "10")
    assert "LLM rows: who decided" in text and "Calls/trial" in text
    (row,) = json.loads(cli("table", db, "--json", "--price-in", "2.5", "--price-out", "10"))
    usage = row["llm"]
    expected = (usage["prompt_tokens"] * 2.5 + usage["completion_tokens"] * 10) / 1e6
    assert usage["cost_usd"] == pytest.approx(expected)
    assert usage["latency_median_s"] <= usage["latency_p95_s"]
    (plain,) = json.loads(cli("table", db, "--json"))
    assert plain["llm"]["cost_usd"] is None  # no prices given, none stored: no cost figure
    markdown = tmp_path / "t.md"
    cli("table", db, "--markdown", str(markdown))
    assert "**LLM rows**" in markdown.read_text()
