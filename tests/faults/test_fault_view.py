"""Hostile text in every text field of a trace, then ``satplanner view``: the page shows it as text, in Chromium.

A map name or an LLM answer holding ``<!--<script>`` used to blank the page (the browser read the
rest of it as script); ``</script>``, markup and ``&`` entities must not end, change or run
anything either. The trace is a real LLM trial's, every string of it then made hostile.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fault_robot import ROOT
from fault_table import record

from satplanner.testing.llm_server import SECRET, FakeLLMServer, greedy
from satplanner.world.hexmap import HexMap
from satplanner.world.mapio import write_map

HOSTILE = "--><!--<script>window.pwned=1</script></script><img src=x onerror=window.pwned=2>&lt;\u2028"
STRUCTURE = {"kind", "map_text", "digest", "mode", "status", "side", "model", "prompt_version"}
"""Strings the trace reader interprets (record kinds, the map itself, enumerations): kept as they are."""


def satplanner(*args: str, **env: str) -> subprocess.CompletedProcess[str]:
    full = {**os.environ, "PYTHONPATH": str(ROOT / "src"), **env}
    return subprocess.run([sys.executable, "-m", "satplanner", *args], capture_output=True, text=True, env=full,
                          timeout=300)  # fmt: skip


def hostile(value: Any, key: str = "") -> tuple[Any, int]:
    """``value`` with every free-text string replaced by one holding :data:`HOSTILE`; and how many were."""
    if isinstance(value, dict):
        pairs = [(k, hostile(v, k)) for k, v in value.items()]
        return {k: v for k, (v, _) in pairs}, sum(n for _, (_, n) in pairs)
    if isinstance(value, list):
        items = [hostile(v, key) for v in value]
        return [v for v, _ in items], sum(n for _, n in items)
    if isinstance(value, str) and key not in STRUCTURE:
        return f"{value[:40]} {HOSTILE}", 1
    return value, 0


def hostile_trace(tmp_path: Path) -> tuple[Path, int]:
    """A real LLM trial's trace with every text field hostile, a Self-Check verdict and a failure reason added."""
    grid = np.zeros((6, 8), dtype=bool)
    grid[1:5, 4] = True
    write_map(HexMap(grid, "wall"), tmp_path / "wall.map")
    with FakeLLMServer(greedy()) as server:
        spec = f"satplanner:reasoner=llm(model=M,base_url={server.url},max_retries=0)"
        out = satplanner("plan", str(tmp_path / "wall.map"), "--start", "1,2", "--goal", "7,2", "--planner", spec,
                         "--trace", str(tmp_path / "t.jsonl"), OPENAI_API_KEY=SECRET)  # fmt: skip
    assert out.returncode == 0, out.stderr
    records = [json.loads(line) for line in (tmp_path / "t.jsonl").read_text().splitlines()]
    for r in records:
        if r["kind"] == "turn":
            r["attempts"][0]["verdicts"] = [{"check": "x", "reason": "y"}]
        if r["kind"] == "result":
            r["failure_reason"] = "z"
    made = [hostile(r) for r in records]
    trace = tmp_path / "hostile.jsonl"
    trace.write_text("".join(json.dumps(r) + "\n" for r, _ in made))
    return trace, sum(n for _, n in made)


def test_hostile_text_in_every_field_is_shown_as_text(browser, tmp_path: Path) -> None:
    from selenium.webdriver.common.by import By

    trace, fields = hostile_trace(tmp_path)
    page = tmp_path / "hostile.html"
    out = satplanner("view", str(trace), "--out", str(page))
    assert out.returncode == 0, out.stderr
    data = page.read_text().split('<script id="trace-data" type="application/json">')[1].split("</script>")[0]
    assert "<" not in data and ">" not in data and "&" not in data  # nothing in the data is markup

    browser.get(page.as_uri())
    text = lambda element_id: browser.find_element(By.ID, element_id).text  # noqa: E731
    assert text("turn-number") == "0" and int(text("turn-count")) > 0  # the viewer ran
    assert HOSTILE.rstrip("\u2028") in browser.title and HOSTILE[:30] in text("decided-by")
    browser.find_element(By.ID, "last").click()
    for summary in browser.find_elements(By.CSS_SELECTOR, "#attempts details summary"):
        summary.click()
    shown = browser.find_element(By.ID, "attempts").text
    assert shown.count("window.pwned=1</script></script><img src=x") >= 3  # prompt, answer, rationale, verdict...
    assert HOSTILE[:30] in text("result")
    assert browser.execute_script("return window.pwned === undefined")  # nothing ran
    errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert not errors, errors
    record("view-hostile-text", fields, "every text field (map name, reasoner, prompts, answers, rationales, "
           "verdicts, reasons) shown literally in Chromium; the viewer ran, no script ran")  # fmt: skip


@pytest.mark.parametrize("value", ["NaN", "Infinity"])
def test_a_number_that_is_not_finite_is_refused_with_one_line(tmp_path: Path, value: str) -> None:
    trace, _ = hostile_trace(tmp_path)
    lines = trace.read_text().splitlines()
    turn = json.loads(lines[1])
    turn["timing"] = {"decide_s": "X"}
    lines[1] = json.dumps(turn).replace('"X"', value)
    trace.write_text("\n".join(lines) + "\n")
    out = satplanner("view", str(trace), "--out", str(tmp_path / "x.html"))
    assert out.returncode == 2 and "not finite" in out.stderr and "Traceback" not in out.stderr
