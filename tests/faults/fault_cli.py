"""The command line as the fault tests run it: a fresh `satplanner` process, bounded in time; its one-line errors."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def satplanner(*args: str, cwd: Path | None = None, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    """Run ``satplanner ARGS`` from this checkout; a hang fails the test at ``timeout`` seconds."""
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    return subprocess.run([sys.executable, "-m", "satplanner", *args], capture_output=True, text=True, env=env,
                          timeout=timeout, cwd=cwd)  # fmt: skip


def assert_one_line_error(out: subprocess.CompletedProcess[str], cause: str) -> None:
    """Exit 2 with exactly one ``error:`` line that names ``cause``, and no traceback."""
    assert out.returncode == 2, out.stdout + out.stderr
    assert "Traceback" not in out.stderr and out.stderr.count("error:") == 1 and cause in out.stderr, out.stderr
    assert len(out.stderr.strip().splitlines()) == 1, out.stderr
