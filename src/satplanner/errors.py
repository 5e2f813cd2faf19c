"""The project's error types: every bad input ends in one of these, with a message that names its cause."""

from __future__ import annotations

import difflib
import stat
from collections.abc import Iterable, Sequence
from pathlib import Path

MAX_TEXT_BYTES = 64 * 1024 * 1024
"""Largest text file read (a 4000 x 4000 map is 16 MB); past it a file is refused, not read."""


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


def did_you_mean(word: str, known: Iterable[str]) -> str:
    """`` (did you mean 'astar'?)`` naming the known name closest to a mistyped ``word``, or ``""`` when none is close.

    Closeness is :func:`difflib.get_close_matches` at its default cut-off (0.6): a dropped, doubled or swapped
    letter is close, a different word is not, so an unrelated name gets no misleading suggestion.
    """
    close = difflib.get_close_matches(word, list(known), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def check_choice(value: str, choices: Sequence[str], what: str) -> str:
    """``value`` when it is one of ``choices``, else an :class:`InputError` naming it, the closest choice and them all.

    ``what`` names the value in the message (``--backend``, ``executor``): ``unknown --backend 'mujco' (did you mean
    'mujoco'?); known: kinematic, mujoco``.
    """
    if value not in choices:
        raise InputError(f"unknown {what} {value!r}{did_you_mean(value, choices)}; known: {', '.join(choices)}")
    return value


def first_words(exc: BaseException) -> str:
    """An exception's message as one short line: its first clause (up to ``;`` or a line break), text not bytes."""
    cause = exc.args[0] if exc.args else ""
    text = cause.decode(errors="replace") if isinstance(cause, bytes) else str(exc)
    return text.splitlines()[0].split(";")[0][:100] if text.strip() else type(exc).__name__


def read_file_bytes(path: str | Path, kind: str, limit: int = MAX_TEXT_BYTES) -> bytes:
    """The bytes of a file, turning every failure into an :class:`InputError` naming it.

    ``kind`` names the file in the message ("map file", "map image", ...). Only a regular file is
    opened (a FIFO would block forever, ``/dev/zero`` never ends) and at most ``limit`` bytes are read.
    """
    p = Path(path)
    try:
        if not stat.S_ISREG(p.stat().st_mode):
            raise InputError(f"{kind} is not a regular file (a folder, FIFO or device)", p)
        with p.open("rb") as f:
            data = f.read(limit + 1)
    except FileNotFoundError:
        raise InputError(f"{kind} not found", p) from None
    except OSError as exc:
        raise InputError(f"cannot read {kind}: {exc.strerror}", p) from None
    except ValueError:  # what the OS cannot take as a file name: a NUL byte in it
        raise InputError(f"cannot read {kind}: its name holds a NUL byte", repr(str(p))) from None
    if len(data) > limit:
        raise InputError(f"{kind} is too large (over {limit / (1024 * 1024):g} MB)", p)
    return data


def read_text_file(path: str | Path, kind: str, limit: int = MAX_TEXT_BYTES) -> str:
    """Read a UTF-8 text file as :func:`read_file_bytes` does; a UTF-8 byte-order mark (Windows editors') is dropped."""
    data = read_file_bytes(path, kind, limit)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(f"cannot read {kind}: not UTF-8 text (byte {exc.start})", path) from None
