"""The project's error types: every bad input ends in one of these, with a message that names its cause."""

from __future__ import annotations

from pathlib import Path


class SatplannerError(Exception):
    """Base class for every error satplanner reports to a user (the CLI exits 2 on it)."""


class InputError(SatplannerError):
    """Bad input: a malformed file, an invalid cell, an unknown planner or option.

    ``path`` and ``line`` (1-based) locate the cause when it comes from a file.
    """

    def __init__(self, cause: str, path: str | Path | None = None, line: int | None = None) -> None:
        self.cause = cause
        self.path = None if path is None else str(path)
        self.line = line
        where = ""
        if self.path is not None:
            where = f"{self.path}:{line}: " if line is not None else f"{self.path}: "
        super().__init__(f"{where}{cause}")


def read_text_file(path: str | Path, kind: str) -> str:
    """Read a UTF-8 text file, turning every failure into an :class:`InputError` naming it.

    ``kind`` names the file in the message ("map file", "scenario file", ...).
    """
    p = Path(path)
    try:
        return p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{kind} not found", p) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read {kind}: {exc}", p) from None
