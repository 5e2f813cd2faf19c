"""A lazy name registry: ``name -> "module:Class"``, imported on first use, plus plugins from entry points.

Planners and reasoners are both registered this way, so a heavy optional dependency
(OMPL, torch, the openai SDK) is imported only when its entry is used, and adding a
built-in entry is one line in the registry's dictionary. Other packages add entries through
Python entry points (the way pytest finds its plugins): groups ``satplanner.planners`` and
``satplanner.reasoners``, ``NAME = "module:Class"``. Entry points are read from the installed
packages' metadata by every process on first use, so benchmark worker processes see the
same plugins as the command that started them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any, Generic, TypeVar

from satplanner.errors import InputError, did_you_mean

if TYPE_CHECKING:
    from importlib.metadata import EntryPoint

T = TypeVar("T")

_BY_KIND: dict[str, LazyRegistry[Any]] = {}


class LazyRegistry(Generic[T]):
    """Look up, and instantiate, classes registered by name; ``kind`` names them in errors.

    ``entries`` are the built-ins (a dictionary that may be extended at run time); ``group``
    is the entry-point group whose plugins join them. A plugin never replaces a built-in:
    a clash is reported in :attr:`problems` and the built-in is kept.
    """

    def __init__(self, kind: str, entries: dict[str, str], group: str | None = None) -> None:
        self.kind = kind
        self.entries = entries
        self.group = group
        self._plugins: dict[str, EntryPoint] | None = None
        self.problems: list[str] = []
        _BY_KIND[kind] = self

    def plugins(self) -> dict[str, EntryPoint]:
        """The entry points of :attr:`group` not shadowed by a built-in (read once per process)."""
        if self._plugins is None:
            from importlib.metadata import entry_points  # deferred: it costs more than the CLI's help

            found: dict[str, EntryPoint] = {}
            for ep in entry_points(group=self.group) if self.group else ():
                if ep.name in self.entries or ep.name in found:
                    self.problems.append(
                        f"{self.kind} plugin {ep.name!r} ({ep.value}, from {_dist(ep)}) is ignored: the name is taken"
                    )
                    continue
                found[ep.name] = ep
            self._plugins = found
        return self._plugins

    def names(self) -> list[str]:
        """Registered names: built-ins in registration order, then plugins."""
        return [*self.entries, *(n for n in self.plugins() if n not in self.entries)]

    def source(self, name: str) -> str:
        """Where ``name`` comes from: ``built-in`` or the plugin's distribution."""
        if name in self.entries:
            return "built-in"
        ep = self.plugins().get(name)
        return f"plugin {_dist(ep)}" if ep is not None else "unknown"

    def get(self, name: str) -> type[T]:
        """The class registered under ``name``; an unknown name raises :class:`InputError`."""
        target = self.entries.get(name)
        if target is not None:
            module, _, attr = target.partition(":")
            cls: type[T] = getattr(importlib.import_module(module), attr)
            return cls
        ep = self.plugins().get(name)
        if ep is None:
            names = self.names()
            raise InputError(f"unknown {self.kind} {name!r}{did_you_mean(name, names)}; known: {', '.join(names)}")
        try:
            loaded = ep.load()
        except Exception as exc:  # a broken plugin: name it instead of failing with its traceback
            raise InputError(f"{self.kind} plugin {name!r} ({ep.value}) failed to load: {exc}") from None
        if getattr(loaded, "name", None) != name:
            raise InputError(
                f"{self.kind} plugin {name!r} ({ep.value}) is a class named {getattr(loaded, 'name', None)!r}: "
                "its 'name' must be the entry point's name"
            )
        plugin: type[T] = loaded
        return plugin

    def make(self, name: str, **options: Any) -> T:
        """Instantiate the class registered under ``name`` with ``options``."""
        return self.get(name)(**options)


_DEFINED_IN = {"planner": "satplanner.planners.registry", "reasoner": "satplanner.agent.reasoner"}
"""The module that defines each built-in kind's registry (imported on first use: a run of ``astar`` loads no agent)."""


def registry(kind: str) -> LazyRegistry[Any]:
    """The registry of ``kind`` (``planner``, ``reasoner``), importing the module that defines it if need be."""
    if kind not in _BY_KIND and kind in _DEFINED_IN:
        importlib.import_module(_DEFINED_IN[kind])
    try:
        return _BY_KIND[kind]
    except KeyError:
        raise InputError(f"no {kind} registry is loaded; known: {', '.join(_BY_KIND)}") from None


def _dist(ep: EntryPoint) -> str:
    """``name version`` of the distribution that declares ``ep``."""
    dist = ep.dist
    return f"{dist.metadata['Name']} {dist.version}" if dist is not None else "an unknown package"
