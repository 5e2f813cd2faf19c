"""``satplanner view``: the trace page, offline and self-contained, driven in a real headless Chromium.

The browser (``conftest.py``) needs Debian's ``chromium`` and ``chromium-driver`` and Selenium; without them the
browser test is skipped with the reason.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np
import pytest
from test_cli import run

from satplanner.testing.llm_server import SECRET, FakeLLMServer, greedy
from satplanner.world.hexmap import HexMap
from satplanner.world.mapio import write_map


@pytest.fixture
def map_file(tmp_path: Path) -> Path:
    grid = np.zeros((10, 14), dtype=bool)
    grid[1:8, 6] = True  # a wall between start and goal: the window grows and explores its frontier
    path = tmp_path / "wall.map"
    write_map(HexMap(grid, "wall"), path)
    return path


def plan_trace(map_file: Path, trace: Path, *extra: str) -> dict:
    out = run("plan", str(map_file), "--start", "1,4", "--goal", "12,4", "--planner", "satplanner",
              "--trace", str(trace), "--json", *extra)  # fmt: skip
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_the_page_is_self_contained(map_file: Path, tmp_path: Path) -> None:
    plan_trace(map_file, tmp_path / "t.jsonl")
    out = run("view", str(tmp_path / "t.jsonl"), "--out", str(tmp_path / "t.html"))
    assert out.returncode == 0, out.stderr
    page = (tmp_path / "t.html").read_text()
    assert "<script src" not in page and "<link" not in page and "@import" not in page and "url(" not in page
    assert set(re.findall(r"https?://[^\"' )]+", page)) == {"http://www.w3.org/2000/svg"}  # a namespace, not a fetch


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["{tmp}/none.jsonl", "--out", "{tmp}/x.html"], "cannot read the trace"),
        (["{map}", "--out", "{tmp}/x.html"], "not JSON"),
        (["{tmp}/t.jsonl", "--out", "{tmp}/x.png"], "--out must end in .html"),
    ],
)
def test_bad_view_input_exits_2(map_file: Path, tmp_path: Path, args: list[str], message: str) -> None:
    (tmp_path / "t.jsonl").write_text('{"kind": "turn"}\n')
    out = run("view", *[a.format(tmp=tmp_path, map=map_file) for a in args])
    assert out.returncode == 2 and message in out.stderr and "Traceback" not in out.stderr


def test_stepping_through_an_llm_trace_in_a_real_browser(browser, map_file: Path, tmp_path: Path, monkeypatch) -> None:
    from selenium.webdriver.common.by import By

    monkeypatch.setenv("OPENAI_API_KEY", SECRET)
    with FakeLLMServer(greedy()) as server:
        spec = f"satplanner:reasoner=llm(model=M,base_url={server.url},max_retries=0)"
        result = plan_trace(map_file, tmp_path / "llm.jsonl", "--planner", spec)  # the last --planner counts
    assert result["success"]
    assert run("view", str(tmp_path / "llm.jsonl"), "--out", str(tmp_path / "llm.html")).returncode == 0
    turns = [json.loads(line) for line in (tmp_path / "llm.jsonl").read_text().splitlines()]
    last_turn = [t for t in turns if t["kind"] == "turn"][-1]["turn"]

    browser.get((tmp_path / "llm.html").as_uri())
    text = lambda element_id: browser.find_element(By.ID, element_id).text  # noqa: E731
    assert text("turn-number") == "0" and text("turn-count") == str(last_turn)
    browser.find_element(By.ID, "last").click()
    assert text("turn-number") == str(last_turn)
    assert text("path-length") == str(result["path_length"])
    drawn = browser.find_element(By.ID, "path-line").get_attribute("points").split()
    moves_now = int(text("moves-this-turn"))
    assert len(drawn) == result["path_length"] - moves_now + 1  # the path before this turn's moves
    browser.find_element(By.ID, "prev").click()
    assert text("turn-number") == str(last_turn - 1)
    browser.find_element(By.ID, "next").click()
    # the LLM's prompt and answer: folded until opened
    summaries = browser.find_elements(By.CSS_SELECTOR, "#attempts details summary")
    assert summaries and summaries[0].text.startswith("prompt (")
    folded = browser.find_elements(By.CSS_SELECTOR, "#attempts details pre")[0]
    assert not folded.is_displayed()
    summaries[0].click()
    assert folded.is_displayed() and "OBSERVATION" in folded.text
    browser.get((tmp_path / "llm.html").as_uri() + "#turn=3")  # a turn to open at
    assert text("turn-number") == "3"
    shot = Path(os.environ.get("SATPLANNER_VIEW_SCREENSHOT", tmp_path / "view.png"))
    assert browser.save_screenshot(str(shot)) and shot.stat().st_size > 10_000
