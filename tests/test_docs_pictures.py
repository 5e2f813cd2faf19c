"""Every picture committed under docs/ is shown by the README or a docs page (an unshown one is stale weight)."""

from __future__ import annotations

import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_every_committed_picture_is_shown_somewhere() -> None:
    listed = subprocess.run(["git", "ls-files", "docs"], cwd=ROOT, capture_output=True, text=True, check=True)
    pictures = [p for p in listed.stdout.split() if p.endswith((".png", ".gif", ".jpg"))]
    assert pictures, "git ls-files found no pictures: the check would pass vacuously"
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
    text = "\n".join(p.read_text(encoding="utf-8") for p in pages)
    unshown = [p for p in pictures if Path(p).name not in text]
    assert not unshown, f"pictures no page shows (reference them or delete them): {unshown}"
