"""The documentation site and its API reference build with warnings as errors (mkdocs.yml has ``strict: true``).

A broken link between pages, a missing anchor, an API cross-reference that resolves to nothing, or a docstring
mkdocstrings cannot render fails this test, as it fails ``mkdocs build --strict``. Skipped where the docs extra
(``pip install -e '.[docs]'``, part of the test extra) is not installed.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.skipif(
    any(importlib.util.find_spec(m) is None for m in ("mkdocs", "mkdocstrings", "mkdocstrings_handlers.python")),
    reason="needs the docs extra: pip install -e '.[docs]'",
)
def test_the_site_builds_strict_without_warnings(tmp_path: Path) -> None:
    site = tmp_path / "site"
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    log = done.stdout + done.stderr
    assert done.returncode == 0, log[-4000:]
    assert "WARNING" not in log, log[-4000:]
    assert (site / "api" / "planners" / "index.html").exists()
    agent = (site / "api" / "agent" / "index.html").read_text(encoding="utf-8")
    assert ":class:`" not in agent  # the docstrings' Sphinx roles became links (docs/_ext/sphinx_roles.py)
    assert 'id="satplanner.agent.trace_html"' in agent  # named by no line: the page's wildcard brought it in
