"""Small YAML settings files (a map_server ``map.yaml``, a metric frame) read without trusting them.

Such a file is a mapping of scalars and short lists of scalars, a few hundred bytes. Before PyYAML
builds anything, its event stream is walked and refused on an alias (``*name``: nine levels of
nine aliases are 300 bytes that stand for a billion values) or on nesting deeper than a list in the
mapping (PyYAML's composer descends once per level, so 5,000 brackets exhaust the stack). The file
itself is read like every input (a regular file) and at most :data:`MAX_YAML_BYTES`.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

from satplanner.errors import InputError, first_words, read_text_file

MAX_YAML_BYTES = 1024 * 1024
"""Largest settings file read: map_server's map.yaml is a few lines."""

MAX_DEPTH = 2
"""The mapping, and a list as one of its values (``origin: [x, y, yaw]``)."""


def load_flat_yaml(path: str | Path, kind: str) -> dict[Any, Any]:
    """The mapping of a small YAML file; an alias, deep nesting, or anything but a mapping is an :class:`InputError`."""
    import yaml  # a dependency only the metric side of the package needs; imported when used

    text = read_text_file(path, kind, MAX_YAML_BYTES)
    try:
        _check_events(yaml.parse(text, Loader=yaml.SafeLoader), path)
        data = yaml.safe_load(text)
    except yaml.MarkedYAMLError as exc:
        line = None if exc.problem_mark is None else exc.problem_mark.line + 1
        raise InputError(f"not YAML: {exc.problem or exc.context}", path, line) from None
    except (yaml.YAMLError, ValueError) as exc:  # ValueError: a value PyYAML cannot build (a 5,000-digit int)
        raise InputError(f"not YAML: {first_words(exc)}", path) from None
    if not isinstance(data, dict):
        raise InputError(f"a {kind} holds a mapping of keys to values", path)
    return data


def _check_events(events: Iterable[Any], path: str | Path) -> None:
    """Refuse aliases and nesting deeper than :data:`MAX_DEPTH`, event by event (nothing is built)."""
    import yaml

    depth = 0
    for event in events:
        line = event.start_mark.line + 1
        if isinstance(event, yaml.AliasEvent):
            raise InputError("YAML aliases (*name) are not accepted here: write the value itself", path, line)
        if isinstance(event, yaml.MappingStartEvent | yaml.SequenceStartEvent):
            depth += 1
            if depth > MAX_DEPTH:
                raise InputError(
                    f"nested deeper than {MAX_DEPTH} levels: expected keys with values or lists", path, line
                )
        elif isinstance(event, yaml.MappingEndEvent | yaml.SequenceEndEvent):
            depth -= 1


def shown(value: object, limit: int = 40) -> str:
    """``repr(value)`` cut to ``limit`` characters: what an error message echoes of a value read from a file."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
