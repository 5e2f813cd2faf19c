"""A MkDocs hook for the API reference: ``::: satplanner.llm.*`` on a page stands for every other module there.

Each page under docs/api/ names its layer's main modules first, in reading order, with mkdocstrings'
``::: MODULE`` lines, and ends with one wildcard line, ``::: PACKAGE.*``. This hook expands the
wildcard into a ``::: MODULE`` line for every module of PACKAGE (its ``.py`` files, not its
subpackages) that the page does not already name, alphabetically, so a new module is in the
reference the moment it exists.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

WILDCARD = re.compile(r"^::: (?P<package>[\w.]+)\.\*\s*$", re.MULTILINE)
SKIPPED = {"__main__"}


def _modules(src: Path, package: str) -> list[str]:
    folder = src.joinpath(*package.split("."))
    return sorted(f"{package}.{p.stem}" for p in folder.glob("*.py") if p.stem != "__init__" and p.stem not in SKIPPED)


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    src = Path(config["docs_dir"]).parent / "src"
    named = set(re.findall(r"^::: ([\w.]+)\s*$", markdown, re.MULTILINE))

    def expand(match: re.Match[str]) -> str:
        rest = [m for m in _modules(src, match.group("package")) if m not in named]
        return "\n\n".join(f"::: {m}" for m in rest)

    return WILDCARD.sub(expand, markdown)
