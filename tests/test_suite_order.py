"""The suite collects whatever the order of the paths on pytest's command line."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_fault_tests_collect_when_another_directorys_conftest_is_loaded_after_theirs() -> None:
    # tests/llm/conftest.py is loaded after tests/faults/conftest.py here; a test that imported its helpers
    # "from conftest" got the LLM conftest and failed to collect.
    paths = ["tests/faults/test_fault_link.py", "tests/llm/test_llm_parsing.py"]
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    run = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider", *paths],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    assert "tests/faults/test_fault_link.py::" in run.stdout and "tests/llm/test_llm_parsing.py::" in run.stdout
