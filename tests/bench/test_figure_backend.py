"""Importing the figure modules leaves matplotlib's backend to the user (a notebook's inline plots keep working)."""

from __future__ import annotations

import subprocess
import sys

MODULES = ("bench.figures", "bench.tradeoff_figure", "bench.complexity_figure", "robot.plot", "world.render")


def test_no_figure_module_switches_the_backend() -> None:
    imports = "; ".join(f"import satplanner.{m}" for m in MODULES)
    code = f"import matplotlib; matplotlib.use('svg'); {imports}; print(matplotlib.get_backend())"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "svg"
