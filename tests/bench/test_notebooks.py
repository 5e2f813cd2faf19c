"""The Python API where researchers run it: the example notebook in a Jupyter kernel, and code read on standard input.

Both run the benchmark on worker processes (``SATPLANNER_POOL_AFTER_S=0``: every unit on a worker from the
start), which is what broke there: a worker that re-imports a ``__main__`` read from standard input dies.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOK = ROOT / "examples" / "notebook.ipynb"
BUDGET_S = 60.0
"""The notebook stays quick: CI runs it on every submission."""


def test_the_example_notebook_runs_with_worker_processes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SATPLANNER_POOL_AFTER_S", "0")  # the kernel inherits it
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    t0 = time.monotonic()
    NotebookClient(
        notebook, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()
    seconds = time.monotonic() - t0
    outputs = [o for cell in notebook.cells if cell.cell_type == "code" for o in cell.outputs]
    text = "".join(o.get("text", "") for o in outputs)
    assert "40 trials stored" in text and "0 errors" in text
    assert "20/20 solved" in text
    assert sum("image/png" in o.get("data", {}) for o in outputs) == 2  # the planned paths and the env's frame
    assert any("text/markdown" in o.get("data", {}) for o in outputs)  # Table I
    assert seconds < BUDGET_S
    assert (tmp_path / "notebook.sqlite").exists()


SCRIPT = """
from satplanner.bench import Benchmark, runner

bench = Benchmark(["astar", "dijkstra"], scen=[{scen!r}], db="stdin.sqlite", workers=2)
report = bench.run()
print(report.stored, len(report.errors), len(runner._PLANNERS))
"""


def test_a_benchmark_on_workers_runs_from_standard_input(small_dataset: Path, tmp_path: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "SATPLANNER_POOL_AFTER_S": "0"}
    out = subprocess.run([sys.executable, "-"], input=SCRIPT.format(scen=str(small_dataset)), capture_output=True,
                         text=True, env=env, cwd=tmp_path, timeout=300)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["40", "0", "0"]  # every trial stored, none raised, none run in this process
