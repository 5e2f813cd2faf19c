"""``satplanner planners`` lists every planner and reasoner with its options; ``satplanner --version``."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from satplanner import __version__
from satplanner.cli.main import app
from satplanner.planners import planner_names


def test_every_planner_and_reasoner_is_listed_with_typed_documented_options() -> None:
    out = CliRunner().invoke(app, ["planners", "--json"])
    assert out.exit_code == 0, out.output
    entries = {(e["kind"], e["name"]): e for e in json.loads(out.stdout)["entries"]}
    assert {name for kind, name in entries if kind == "planner"} == set(planner_names())
    assert {("reasoner", n) for n in ("rule", "llm", "hybrid", "replay")} <= set(entries)
    agent = {o["name"]: o for o in entries[("planner", "satplanner")]["options"]}
    assert agent["max_steps"] == {
        "name": "max_steps",
        "type": "int",
        "default": "0",
        "help": agent["max_steps"]["help"],
        "range": ">= 0",
    } and agent["max_steps"]["help"].startswith("Moves allowed")
    assert agent["reasoner"]["type"] == "reasoner" and agent["reasoner"]["default"] == "rule"
    llm = {o["name"]: o for o in entries[("reasoner", "llm")]["options"]}
    assert llm["timeout"]["type"] == "float" and llm["timeout"]["default"] == "0.0"  # 0 = by where the model runs
    assert all(o["help"] for e in entries.values() for o in e["options"])
    text = CliRunner().invoke(app, ["planners"]).stdout
    assert "planner rrtstar (built-in, sample-based)" in text and "iterations" in text
    assert "between 0 and 1" in text  # rrtstar's goal_bias: the range declared beside the option


def test_version() -> None:
    out = CliRunner().invoke(app, ["--version"])
    assert out.exit_code == 0 and out.stdout.strip() == f"satplanner {__version__}"
