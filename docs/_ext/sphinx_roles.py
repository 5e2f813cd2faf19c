"""A griffe extension for the API reference: the docstrings' Sphinx roles as mkdocstrings cross-references.

The package's docstrings name other objects with Sphinx roles (:class:`Planner`,
:func:`~satplanner.world.hexgrid.center`, :mod:`satplanner.robot.executors`). This rewrites each
role, once the package is loaded, as an autorefs link ``[`center`][satplanner.world.hexgrid.center]``
when the name resolves to an object the reference renders (public, documented, in a rendered
module), and as plain code otherwise (a private helper, an outside library). A link that autorefs
cannot resolve is a warning, and ``mkdocs build --strict`` fails on it.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:py:)?(?P<role>class|func|meth|attr|data|mod|obj|exc|const|name):`(?P<body>[^`]+)`")
EXCLUDED = ("satplanner.cli", "satplanner.__main__")
"""Modules the reference does not render (the command line has its own page, docs/cli.md)."""


def _rendered(obj: griffe.Object | griffe.Alias) -> bool:
    """Whether mkdocstrings renders ``obj``: public all the way up, documented (or a module), not excluded."""
    path = obj.path
    if path.startswith(EXCLUDED) or any(p.startswith("_") for p in path.split(".")):
        return False
    target = obj.final_target if isinstance(obj, griffe.Alias) else obj
    return target.is_module or bool(target.docstring)


class SphinxRoles(griffe.Extension):
    """Rewrite Sphinx roles in every docstring of the package (see the module docstring)."""

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        self._collection = loader.modules_collection
        self._walk(pkg)

    def _walk(self, obj: griffe.Object) -> None:
        if obj.docstring is not None:
            obj.docstring.value = ROLE.sub(lambda m: self._link(obj, m), obj.docstring.value)
        for member in obj.members.values():
            if not isinstance(member, griffe.Alias) and member.parent is obj:
                self._walk(member)

    def _resolve(self, scope: griffe.Object, name: str) -> griffe.Object | griffe.Alias | None:
        """``name`` as an absolute path, else as seen from ``scope`` and each of its parents."""
        name = name.lstrip(".")
        candidates = [name] if name.startswith("satplanner") else []
        here: griffe.Object | None = scope
        while here is not None:
            candidates.append(f"{here.path}.{name}")
            here = here.parent
        for path in candidates:
            try:
                found = self._collection[path]
            except (KeyError, ValueError, griffe.AliasResolutionError, griffe.CyclicAliasError):
                continue
            try:
                return found.final_target if isinstance(found, griffe.Alias) else found
            except (griffe.AliasResolutionError, griffe.CyclicAliasError):
                return None
        return None

    def _link(self, scope: griffe.Object, match: re.Match[str]) -> str:
        body = match.group("body").strip()
        titled = re.fullmatch(r"(?P<title>.+?)\s*<(?P<target>[^>]+)>", body)
        if titled:
            title, target = titled.group("title"), titled.group("target")
        else:
            target = body.lstrip("~!")
            title = target.rsplit(".", 1)[-1] if body.startswith("~") else target.lstrip(".")
        if match.group("role") in {"func", "meth"} and not title.endswith(")"):
            title += "()"
        found = self._resolve(scope, target.lstrip("~!").removesuffix("()"))
        if found is None or not _rendered(found):
            return f"`{title}`"
        return f"[`{title}`][{found.path}]"
