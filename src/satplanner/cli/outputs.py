"""Files a command writes, checked when its options are read: before any work, not after it.

A command that runs for an hour and then cannot write its ``--csv`` into a missing folder loses
the hour's output; its option's :func:`in_existing_folder` callback refuses it at once, with one
line naming the option and the folder.
"""

from __future__ import annotations

from pathlib import Path

import typer

from satplanner.errors import InputError


def in_existing_folder(param: typer.CallbackParam, value: Path | None) -> Path | None:
    """Typer callback of an output option: ``value`` unchanged when its folder exists, else an InputError."""
    if value is not None and not value.parent.is_dir():
        raise InputError(f"{param.opts[0]} {value}: the folder {value.parent} does not exist (create it first)")
    return value
