"""A griffe extension for the API reference: the docstrings' Sphinx roles as mkdocstrings cross-references.

The package's docstrings name other objects with Sphinx roles (:class:`Planner`,
:func:`~satplanner.world.hexgrid.center`, :mod:`satplanner.robot.executors`). This rewrites each
role, once the package is loaded, as an autorefs link ``[`center`][satplanner.world.hexgrid.center]``
when the name resolves to an object the reference renders (public, documented, in a rendered
module), and as plain code when it resolves to one it does not (a private helper) or names an
outside library or a builtin. A name found nowhere is a warning, as is a link that autorefs cannot
resolve, and ``mkdocs build --strict`` fails on either: a docstring that names a module that moved
breaks the build.

A name is looked up as Sphinx's Python domain does: as an absolute path, then from the object's
scope outwards (its class, its module, the names its module imports), and last by its first
component wherever that is defined in the package, if only once.
"""

from __future__ import annotations

import builtins
import importlib.util
import logging
import re
from collections import defaultdict
from typing import Any

import griffe

LOG = logging.getLogger("mkdocs.plugins.satplanner.sphinx_roles")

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
        self._by_name: dict[str, list[str]] = defaultdict(list)
        self._index(pkg)
        self._walk(pkg)

    def _index(self, obj: griffe.Object) -> None:
        self._by_name[obj.name].append(obj.path)
        for member in obj.members.values():
            if not isinstance(member, griffe.Alias) and member.parent is obj:
                self._index(member)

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
        first, _, rest = name.partition(".")
        defined = self._by_name.get(first, [])
        if len(defined) == 1:
            candidates.append(defined[0] + (f".{rest}" if rest else ""))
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
        name = target.lstrip("~!").removesuffix("()")
        found = self._resolve(scope, name)
        if found is None and not _outside(name):
            LOG.warning("%s: %s names nothing in the package", scope.path, match.group(0))
        if found is None or not _rendered(found):
            return f"`{title}`"
        return f"[`{title}`][{found.path}]"


def _outside(name: str) -> bool:
    """Whether ``name`` is a builtin or lies in an importable library other than satplanner."""
    first = name.lstrip(".").split(".")[0]
    if first == "satplanner":
        return False
    return hasattr(builtins, first) or ("." in name and importlib.util.find_spec(first) is not None)
