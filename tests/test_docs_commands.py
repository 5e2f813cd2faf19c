"""Every command in the README and the pages under docs/ runs as pasted.

The fenced ``bash``/``sh`` blocks of each page are its commands; each page's commands run in
order as one bash script (``set -e``, so one failure fails the page) in a fresh folder, with
``satplanner`` and ``python`` being this checkout's (also as ``.venv/bin/satplanner`` and
``.venv/bin/python``, as the README calls them). Where the real thing is slow, a small dataset
stands in: the default dataset folder holds 2 maps x 5 pairs (under the default's stamp), so
``satplanner bench`` runs every planner on 10 trials instead of 1,000, and ``data/`` holds the
first 2 of the 100 maps that docs/cli.md's ``satplanner dataset --out data`` writes (the same
files: the pages build on them; cli.md's own run of that command writes all 100). Usage synopses
with placeholders are ``text`` blocks and are not run. Only the commands in :data:`SKIP` are left
out, each for the reason given there; a skip entry that matches nothing fails the test, so the
list cannot go stale.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from satplanner.world.dataset import DEFAULT_CONFIG, describe, write_dataset

ROOT = Path(__file__).resolve().parents[1]
PAGES = ["README.md", *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "docs").rglob("*.md"))]
SHELLS = {"bash", "sh", "shell"}

SKIP = {
    "satplanner experiment scale --out docs/figures": "full figure run (~11 min); --quick is tested",
    "satplanner experiment overhead": "about a minute of timing loops and MuJoCo rolls; its parts run in tests",
    "satplanner experiment scaleout": "every offline planner on 50 trials plus a Dask cluster; projection tested",
    "valgrind --tool=callgrind": "an instruction count under valgrind (~15 min)",
    "satplanner experiment search-speed": "about 22 s of CPU in timing loops on 1024² maps; its parts run in tests",
    "python3 -m venv .venv && .venv/bin/pip install -e . &&": "installs into a new venv: what .ci/run itself does",
    "python3 -m venv .venv && .venv/bin/pip install -e '.[test]'": "installs and runs the whole suite: this is .ci/run",
    'pytest -m "not slow"': "runs the fast lane of the suite this test is part of",
    "export OPENAI_API_KEY=": "an API key of the reader's own",
    "reasoner=llm(model=o1": "calls OpenAI's o1 (API key, paid)",
    "reasoner=replay(llm_cache=o1.sqlite)": "replays the o1 recording made by the command before it",
    "--table2 --limit 50 --reasoner 'llm(model=o1": "Table II with OpenAI's o1 (API key, paid)",
    "--table2 --limit 50 --reasoner 'replay(llm_cache=o1.sqlite)'": "replays the o1 Table II recorded before it",
    "local_model=$HOME/models/": "a multi-GB GGUF model on the reader's disk",
    "local_model=MODEL.gguf": "a GGUF model of the reader's own",
    "benchmarks/llm/replay.sh": "replays every committed leaderboard row (minutes); a test replays one row",
    "llm_cache=benchmarks/llm/table2-q05-hybrid-choice.sqlite": "replays Table II's recording, made on the full "
    "default dataset (the stand-in here holds other trials); a test replays it",
    "reasoner=hybrid(model=o1": "calls OpenAI's o1 (API key, paid)",
    "model=deepseek-reasoner": "calls DeepSeek (API key, paid)",
    "base_url=http://127.0.0.1:11434/v1": "an Ollama server on the reader's machine",
    "reasoner=hybrid(model=gpt-4o": "calls OpenAI's gpt-4o (API key, paid)",
    "--trace rec.jsonl --turn 7": "draws the trace of the paid o1 run above",
    "scripts/measure_llm.py --trials 40 --window-trials 5": "40 LLM-path trials and the SmolLM2 tokenizer (minutes)",
    "scripts/measure_llm.py --trials 40 --calls 4": "real SmolLM2 calls with and without the prefix cache (minutes)",
    "pip install -e '.[mutation]'": "installs the mutation-testing extra into the environment running the tests",
    "benchmarks/mutation.py --rev HEAD": "a mutation run of a core module (15 to 30 minutes)",
    "benchmarks/wall_prior_speed.py --previous": "two revisions timed in fresh processes, 5 rounds (~3 minutes)",
}


def page_commands(page: str) -> list[tuple[int, str]]:
    """``(line, command)`` of every shell block of ``page``, continuation lines joined."""
    out: list[tuple[int, str]] = []
    lang: str | None = None
    pending, first = "", 0
    for lineno, line in enumerate((ROOT / page).read_text(encoding="utf-8").splitlines(), start=1):
        fence = re.match(r"^\s*```(\S*)", line)
        if fence:
            lang = fence.group(1) if lang is None else None
            continue
        if lang not in SHELLS:
            continue
        text = line.strip()
        if not pending and (not text or text.startswith("#")):
            continue
        if not pending:
            first = lineno
        if text.endswith("\\"):
            pending += text[:-1] + " "
            continue
        out.append((first, pending + text))
        pending = ""
    return out


def skipped(command: str) -> str | None:
    return next((reason for key, reason in SKIP.items() if key in command), None)


def test_every_skip_entry_still_matches_a_command() -> None:
    commands = [c for page in PAGES for _, c in page_commands(page)]
    assert [k for k in SKIP if not any(k in c for c in commands)] == []


def test_no_usage_synopsis_hides_in_a_shell_block() -> None:
    """Placeholders (MAP, X,Y, [--option]) belong in ``text`` blocks: a shell block must run as pasted."""
    bad = [f"{page}:{n}: {c}" for page in PAGES for n, c in page_commands(page)
           if re.search(r"\bMAP\b|\bX,Y\b|\s\[--|\.\.\.(\s|$)|SCHEDULER", c) and not skipped(c)]  # fmt: skip
    assert bad == []


@pytest.fixture
def workdir(tmp_path: Path) -> dict[str, str]:
    """A fresh folder, ``satplanner``/``python`` of this checkout first on PATH, a small default dataset."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "satplanner").write_text(f'#!/bin/sh\nexec "{sys.executable}" -m satplanner "$@"\n')
    (bin_dir / "python").write_text(f'#!/bin/sh\nexec "{sys.executable}" "$@"\n')
    for exe in bin_dir.iterdir():
        exe.chmod(0o755)
    (tmp_path / "work" / ".venv").mkdir(parents=True)
    (tmp_path / "work" / ".venv" / "bin").symlink_to(bin_dir)  # the README's .venv/bin/satplanner
    data = tmp_path / "work" / "satplanner-data"
    default = data / "default"
    write_dataset(default, 2, 5, 0, DEFAULT_CONFIG)
    (default / "GENERATOR").write_text(describe(100, 10, 0, DEFAULT_CONFIG), encoding="utf-8")  # stands in for it
    write_dataset(tmp_path / "work" / "data", 2, 10, 0, DEFAULT_CONFIG)  # the first 2 maps of README's data/
    for folder in ("scripts", "benchmarks", "examples"):
        (tmp_path / "work" / folder).symlink_to(ROOT / folder)
    return {**os.environ, "PATH": f"{bin_dir}:{os.environ['PATH']}", "PYTHONPATH": str(ROOT / "src"),
            "MPLBACKEND": "Agg", "CWD": str(tmp_path / "work")}  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("page", [p for p in PAGES if any(not skipped(c) for _, c in page_commands(p))])
def test_the_page_runs_as_pasted(page: str, workdir: dict[str, str]) -> None:
    commands = [(n, c) for n, c in page_commands(page) if not skipped(c)]
    script = ["set -euo pipefail", "trap 'kill $(jobs -p) 2>/dev/null || true' EXIT"]
    for lineno, command in commands:
        script += [f"echo '>>> {page}:{lineno}' >&2", command]
    cwd = workdir.pop("CWD")
    done = subprocess.run(["bash", "-c", "\n".join(script)], cwd=cwd, env=workdir, capture_output=True, text=True,
                          timeout=1500)  # fmt: skip
    failed = [line for line in done.stderr.splitlines() if line.startswith(">>> ")][-1:]
    assert done.returncode == 0, f"{failed} failed (exit {done.returncode}):\n{done.stderr[-3000:]}"
