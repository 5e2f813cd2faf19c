"""A lazy name registry: ``name -> "module:Class"``, imported on first use.

Planners and reasoners are both registered this way, so a heavy optional dependency
(OMPL, torch, the openai SDK) is imported only when its entry is used, and adding an
entry is one line in the registry's dictionary.
"""

from __future__ import annotations

import importlib
from typing import Any, Generic, TypeVar

from satplanner.errors import InputError

T = TypeVar("T")


class LazyRegistry(Generic[T]):
    """Look up, and instantiate, classes registered by name; ``kind`` names them in errors."""

    def __init__(self, kind: str, entries: dict[str, str]) -> None:
        self.kind = kind
        self.entries = entries

    def names(self) -> list[str]:
        """Registered names, in registration order."""
        return list(self.entries)

    def get(self, name: str) -> type[T]:
        """The class registered under ``name``; an unknown name raises :class:`InputError`."""
        try:
            target = self.entries[name]
        except KeyError:
            raise InputError(f"unknown {self.kind} {name!r}; known: {', '.join(self.entries)}") from None
        module, _, attr = target.partition(":")
        cls: type[T] = getattr(importlib.import_module(module), attr)
        return cls

    def make(self, name: str, **options: Any) -> T:
        """Instantiate the class registered under ``name`` with ``options``."""
        return self.get(name)(**options)
