"""A bench that stops on an error while OMPL plans in the in-process thread exits with the error, not an abort.

The in-process thread used to be left running on abort; a daemon thread inside OMPL's C++ when the interpreter
finalised killed the process ("Fatal Python error: PyGILState_Release", exit 134) and hid the error.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

SCRIPT = """
import sys
from satplanner.bench.store import ResultsDB
from satplanner.cli.main import main
from satplanner.errors import InputError

def add(self, *args, **kwargs):
    raise InputError("the disk is full (simulated)")

if __name__ == "__main__":
    ResultsDB.add = add
    sys.argv = ["satplanner", "bench", "--planner", "rrtstar,bitstar", "--db", sys.argv[1], "--limit", "60", "-q"]
    main()
"""


def test_the_first_store_failing_while_rrtstar_plans_exits_2_with_the_error(tmp_path: Path) -> None:
    script = tmp_path / "bench_full_disk.py"
    script.write_text(SCRIPT, encoding="utf-8")
    done = subprocess.run(
        [sys.executable, str(script), str(tmp_path / "r.sqlite")], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 2, done.stderr[-2000:]
    assert "error: the disk is full (simulated)" in done.stderr
    assert "Fatal Python error" not in done.stderr
