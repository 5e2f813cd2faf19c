"""``satplanner report``: a results database as one offline page, through the command line and in a real browser."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from test_cli import run

from satplanner.bench.report import embed_json
from satplanner.bench.store import ResultsDB
from satplanner.testing.llm_server import SECRET, FakeLLMServer, greedy
from satplanner.world.dataset import write_dataset
from satplanner.world.scenario import load_trials

PLANNERS = (
    "astar",
    "satplanner",
    "satplanner:max_steps=3",
    "satplanner:reasoner=llm(model=M,base_url={url},max_calls=60)",
)
"""A* (the trade-off's reference), SATPlanner, SATPlanner out of moves (failures of kind ``budget``), and an LLM."""


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with a 2-map, 6-trial database (``r.sqlite``: Table I of :data:`PLANNERS`, then Table II) and the
    trace of its first trial."""
    root = tmp_path_factory.mktemp("report")
    write_dataset(root / "data", maps=2, pairs=3, seed=1)
    with pytest.MonkeyPatch.context() as env, FakeLLMServer(greedy()) as server:
        env.setenv("OPENAI_API_KEY", SECRET)
        planners = [f"--planner={p.format(url=server.url)}" for p in PLANNERS]
        bench = run("bench", "--scen", str(root / "data"), *planners, "--db", str(root / "r.sqlite"), "--workers",
                    "1", "-q")  # fmt: skip
    assert bench.returncode == 0, bench.stderr
    table2 = run("bench", "--table2", "--scen", str(root / "data"), "--db", str(root / "r.sqlite"), "--workers", "1")
    assert table2.returncode == 0, table2.stderr
    first = load_trials(sorted((root / "data").glob("*.scen"))[0])[0]
    (root / "traces").mkdir()
    start, goal = ("{},{}".format(*cell) for cell in (first.start, first.goal))
    plan = run("plan", str(root / "data" / first.hexmap.name), "--start", start, "--goal", goal, "--planner",
               "satplanner", "--trace", str(root / "traces" / "first.jsonl"))  # fmt: skip
    assert plan.returncode == 0, plan.stderr
    return root


def page_json(page: Path) -> dict:
    """The data a written page embeds."""
    return json.loads(re.search(r'<script type="application/json" id="data">(.*?)</script>', page.read_text(), re.S)[1])


def write(results: Path, *extra: str) -> Path:
    out = run("report", str(results / "r.sqlite"), "--out", str(results / "report.html"), *extra)
    assert out.returncode == 0, out.stderr
    return results / "report.html"


def test_the_page_holds_the_tables_and_is_self_contained(results: Path) -> None:
    data = page_json(write(results))
    page = (results / "report.html").read_text()
    assert "Table I — planners on 6 of 6 trials" in page and "paper: Success" in page and "25.97" in page
    assert "Table II — SATPlanner ablations on 6 of 6 trials" in page and "no self-check" in page and "81.36" in page
    assert "<script src" not in page and "<link" not in page and "url(" not in page and "@import" not in page
    assert not re.search(r"(src|href|action)\s*=\s*[\"']?\w+:", page)  # nothing fetched (the LLM's URL is text)
    ablations = ["satplanner:memory=false", "satplanner:aow=false", "satplanner:self_check=false"]
    assert [s["label"].split("(")[0] for s in data["specs"]] == [p.split("(")[0] for p in PLANNERS] + ablations
    assert len(data["trials"]) == 7 * 6 and len(data["maps"]) == 2
    assert "LLM rows: who decided" in page and "give their scenario files (--scen)" in page
    assert "The plots and the trials: every stored trial (7 planner specs on dataset" in page
    assert {t[8] for t in data["trials"]} >= {None, "budget"}
    assert {p["label"] for p in data["tradeoff"]} >= {"satplanner", "paper, Table I"}


def test_a_stored_trace_is_linked_from_its_trial(results: Path) -> None:
    data = page_json(write(results, "--traces", str(results / "traces")))
    linked = [(data["specs"][t[0]]["label"], t[9]) for t in data["trials"] if t[9]]
    assert linked == [("satplanner", "report-traces/first.html")]  # not the ablations': the trace says its settings
    assert "turn-number" in (results / "report-traces" / "first.html").read_text()


def test_named_runs_are_what_the_page_shows(results: Path) -> None:
    data = page_json(write(results, "--run", "2"))
    page = (results / "report.html").read_text()
    assert "Table II — SATPlanner ablations" in page and "Table I — planners" not in page
    assert "The plots and the trials: run 2 (Table II, 4 planner specs on dataset" in page
    assert len(data["specs"]) == 4 and len(data["trials"]) == 4 * 6


def test_with_the_scenario_files_the_llm_leaderboard_is_drawn(results: Path) -> None:
    page = write(results, "--scen", str(results / "data")).read_text()
    board = page[page.index("LLM leaderboard on dataset") :]
    assert "6 trials" in board and "SPL" in board and "model share" in board
    assert re.search(r"<tr data-planner=\"satplanner:reasoner=llm\(model=M,[^\"]*\"><td>satplanner:reasoner", board)


def test_embedded_data_cannot_close_its_script() -> None:
    text = embed_json({"trial": "</script><script>alert(1)</script>", "and": "a & b > c"})
    assert "<" not in text and ">" not in text and "&" not in text
    assert json.loads(text) == {"trial": "</script><script>alert(1)</script>", "and": "a & b > c"}


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["{tmp}/none.sqlite", "--out", "{tmp}/x.html"], "results database not found"),
        (["{tmp}/junk.sqlite", "--out", "{tmp}/x.html"], "not a satplanner results database"),
        (["{db}", "--out", "{tmp}/x.png"], "--out must end in .html"),
        (["{db}", "--out", "{tmp}/x.html", "--run", "99"], "the database has no run 99"),
        (["{db}", "--out", "{tmp}/x.html", "--traces", "{tmp}"], "no trace (*.jsonl) in this folder"),
        (["{tmp}/empty.sqlite", "--out", "{tmp}/x.html"], "the database holds no trial"),
    ],
)
def test_bad_input_exits_2_with_one_line(results: Path, tmp_path: Path, args: list[str], message: str) -> None:
    (tmp_path / "junk.sqlite").write_text("not a database\n")
    ResultsDB(tmp_path / "empty.sqlite").close()
    out = run("report", *[a.format(tmp=tmp_path, db=results / "r.sqlite") for a in args])
    assert out.returncode == 2 and message in out.stderr and len(out.stderr.strip().splitlines()) == 1, out.stderr
    assert not (tmp_path / "x.html").exists()


def test_the_filters_change_what_the_page_shows(browser, results: Path) -> None:
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    page = write(results, "--traces", str(results / "traces"))
    trials, specs, tradeoff = (page_json(page)[k] for k in ("trials", "specs", "tradeoff"))
    drawn = [t for t in trials if t[3] and t[4] and t[5]]  # successful, with a search space
    browser.get(page.as_uri())
    find, every = browser.find_element, browser.find_elements
    dots = lambda: len(every(By.CSS_SELECTOR, "#scatter circle"))  # noqa: E731
    listed = lambda column: [r.text for r in every(By.CSS_SELECTOR, f"#trials tbody td:nth-child({column})")]  # noqa: E731
    assert find(By.ID, "shown").text == f"{len(trials)} of {len(trials)} trials" and dots() == len(drawn)
    find(By.CSS_SELECTOR, "#f-planners input[value='astar']").click()  # A* off: its points, rows and table row go
    assert dots() == len([t for t in drawn if specs[t[0]]["label"] != "astar"]) and "astar" not in listed(1)
    assert not find(By.CSS_SELECTOR, "table.bench tr[data-planner='astar']").is_displayed()
    assert len(every(By.CSS_SELECTOR, "#tradeoff circle")) == len(tradeoff)  # A* is the reference, not a point
    Select(find(By.ID, "f-kind")).select_by_visible_text("failed: budget")
    assert listed(4) == ["budget"] * len([t for t in trials if t[8] == "budget"]) and dots() == 0
    Select(find(By.ID, "f-kind")).select_by_index(0)
    Select(find(By.ID, "f-map")).select_by_index(1)
    on_map = [t for t in trials if t[1] == 0 and specs[t[0]]["label"] != "astar"]
    assert len(set(listed(2))) == 1 and find(By.ID, "shown").text == f"{len(on_map)} of {len(trials)} trials"
    find(By.CSS_SELECTOR, "#scatter circle").click()  # a picked trial heads the list
    assert find(By.CSS_SELECTOR, "#trials tbody tr").get_attribute("class") == "chosen"
    errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert not errors, errors
    Select(find(By.ID, "f-map")).select_by_index(0)
    find(By.CSS_SELECTOR, "#trials a.trace").click()  # the trace view, beside the page
    assert find(By.ID, "turn-number").text == "0"
    assert not [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
