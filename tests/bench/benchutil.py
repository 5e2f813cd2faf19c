"""Helpers of the benchmark tests: run the CLI in-process and compare its JSON output."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from satplanner.cli.main import app


def invoke(*args: str) -> str:
    """Run the CLI in-process; fail the test on a non-zero exit; return stdout."""
    result = CliRunner().invoke(app, list(args))
    assert result.exit_code == 0, (result.output, result.exception)
    return result.stdout


def bench_json(*args: str) -> list[dict]:
    """``satplanner bench ... --json --quiet`` parsed."""
    return json.loads(invoke("bench", *args, "--json", "--quiet"))


def without_times(rows: list[dict]) -> list[dict]:
    """Rows with the wall-time fields removed (they differ between runs)."""
    return [{k: v for k, v in r.items() if not k.startswith("wall_time")} for r in rows]
