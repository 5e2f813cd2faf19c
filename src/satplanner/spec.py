"""Typed option values from text: how ``KEY=VALUE`` strings of the CLI become an option's declared type."""

from __future__ import annotations

from typing import Any

from satplanner.errors import InputError


def coerce(raw: str, kind: Any, key: str) -> Any:
    """Convert a CLI string to an option's declared type (bool, int, float or str)."""
    try:
        if kind is bool:
            if raw.lower() not in ("1", "0", "true", "false", "yes", "no"):
                raise ValueError(raw)
            return raw.lower() in ("1", "true", "yes")
        if kind in (int, float):
            return kind(raw)
    except ValueError:
        raise InputError(f"option {key!r} expects {getattr(kind, '__name__', kind)}, got {raw!r}") from None
    return raw
