"""Robot keys: how a pre-shared key is written, read, judged and made.

A key is at least 128 bits of random bytes, written as hex or base64. What is typed is judged
as well as its length, since a password can be spelled in either alphabet: hex must have an
even number of digits (an odd one is refused, never read as base64), base64 must mix upper
and lower case and must not read like words or counting, and the decoded bytes must look
random (not a few byte values repeated, not a counting pattern, not text written as hex). The
checks cannot recognise every password, so :func:`new_key` (``satplanner robot new-key``) makes
keys for people. Of 200,000 random keys of each kind, no ``secrets.token_hex(16)`` was refused,
and 15 ``token_urlsafe(16)``, 7 base64 of 16 bytes and no ``token_urlsafe(32)`` were (single-case
or word-like by chance).
"""

from __future__ import annotations

import base64
import binascii
import itertools
import logging
import math
import os
import re
import secrets
import stat
from collections.abc import Callable
from pathlib import Path

from satplanner.errors import InputError

KEY_ENV = "SATPLANNER_ROBOT_KEY"
MIN_KEY_BYTES = 16
"""128 bits: the least key material accepted (after decoding its hex or base64 text)."""
HOW_TO_MAKE = "make one with: satplanner robot new-key --out robot.key (or: openssl rand -hex 16)"

_HEX = re.compile(r"[0-9a-fA-F]+")
_B64 = re.compile(r"[A-Za-z0-9+/_-]+={0,2}")
_COUNTING_RUN = 5
"""Characters in a row that count (``1234``, ``dcba``) or repeat (``aaaa``): a typed key, not a random one."""

# English letter frequencies (per cent) and its most common letter pairs: base64 text that reads
# like words scores high (the score of a random key is about 0, at most 1.0 in 10,000).
_ENGLISH = dict(zip("etaoinshrdlcumwfgypbvkjxqz", (12.7, 9.1, 8.2, 7.5, 7.0, 6.7, 6.3, 6.1, 6.0, 4.3, 4.0, 2.8, 2.8,
                                                    2.4, 2.4, 2.2, 2.0, 2.0, 1.9, 1.5, 1.0, 0.8, 0.15, 0.15, 0.1, 0.07),
                    strict=True))  # fmt: skip
_PAIR_TEXT = "thheineranreonatenndtiesorteofedisitalarsttontngsehaasouiolevecomedehiriroicneearacelichllbemasiomur"
_PAIRS = frozenset(_PAIR_TEXT[i : i + 2] for i in range(0, len(_PAIR_TEXT), 2))
_WORDLIKE = 1.0
"""Bits per character, above which base64 text reads like words (log-likelihood against random base64)."""


def _letter_bits(letter: str) -> float:
    return math.log2(26 * _ENGLISH[letter] / sum(_ENGLISH.values()))


def word_score(text: str) -> float:
    """How much more ``text`` reads like English than like random base64, in bits per character.

    The letters' English frequencies against a uniform choice, plus two bits per common English
    letter pair; random base64 scores about 0 (its top 0.01% about 1), words 1 to 1.6.
    """
    folded = text.rstrip("=").lower()
    bits = sum(_letter_bits(c) for c in folded if c in _ENGLISH)
    bits += 2 * sum(a + b in _PAIRS for a, b in itertools.pairwise(folded))
    return bits / max(1, len(folded))


def counting_run(text: str) -> int:
    """The longest run of characters that step by one (``1234``, ``cba``) or repeat (``aaa``)."""
    longest = run = 1
    step: int | None = None
    for a, b in itertools.pairwise(text):
        d = ord(b) - ord(a)
        if d not in (-1, 0, 1):
            run, step = 1, None
        elif d == step:
            run += 1
        else:
            run, step = 2, d
        longest = max(longest, run)
    return longest


def _decode(text: str) -> bytes:
    """The bytes ``text`` writes as hex or base64; InputError naming why it is neither (or typed, not random)."""
    if _HEX.fullmatch(text):
        if len(text) % 2:
            raise InputError(f"robot key has an odd number of hex digits ({len(text)}); {HOW_TO_MAKE}")
        return bytes.fromhex(text)
    if not _B64.fullmatch(text) or not (re.search("[a-z]", text) and re.search("[A-Z]", text)):
        raise InputError(f"robot key must be written in hex or base64 (128 bits or more); {HOW_TO_MAKE}")
    if counting_run(text) >= _COUNTING_RUN or word_score(text) > _WORDLIKE:
        raise InputError(f"robot key reads like words or counting, not random base64; {HOW_TO_MAKE}")
    padded = text.rstrip("=")
    padded += "=" * (-len(padded) % 4)
    try:
        return base64.urlsafe_b64decode(padded.replace("+", "-").replace("/", "_"))
    except (binascii.Error, ValueError):
        raise InputError(f"robot key is not valid base64; {HOW_TO_MAKE}") from None


def _weakness(raw: bytes) -> str | None:
    """Why ``raw`` does not look random (None if it does): few byte values, a counting pattern, or text."""
    half = min(len(raw), 256) // 2
    steps = {(b - a) % 256 for a, b in itertools.pairwise(raw)}
    if len(set(raw)) < half:
        return f"repeats a few byte values ({len(set(raw))} distinct in {len(raw)} bytes)"
    if len(steps) < min(len(raw) - 1, 256) // 2:
        return "is a counting or repeating pattern"
    if all(0x20 <= b < 0x7F for b in raw):
        return "is text written as hex or base64"
    return None


def decode_key(text: str) -> bytes:
    """The key material of a key written as hex or base64; InputError if it is short or not random.

    Entropy is judged by the decoded length, not by the characters typed: 32 hex digits or 22+
    base64 characters (128 bits) at least, and then by how the text and the bytes look (the
    module docstring).
    """
    raw = _decode(text.strip())
    if len(raw) < MIN_KEY_BYTES:
        raise InputError(
            f"robot key too short: {8 * len(raw)} bits, need at least {8 * MIN_KEY_BYTES} "
            f"({2 * MIN_KEY_BYTES} hex digits); {HOW_TO_MAKE}"
        )
    weakness = _weakness(raw)
    if weakness is not None:
        raise InputError(f"robot key {weakness}, not a random secret; {HOW_TO_MAKE}")
    return raw


def new_key() -> str:
    """A fresh 128-bit key as 32 hex digits (drawn again in the rare case the checks would refuse it)."""
    while True:
        text = secrets.token_hex(MIN_KEY_BYTES)
        if _weakness(bytes.fromhex(text)) is None:
            return text


def load_key(key: str | None = None, key_file: Path | None = None, warn: Callable[[str], None] | None = None) -> bytes:
    """The shared key from ``key``, else ``key_file``, else $SATPLANNER_ROBOT_KEY (see :func:`decode_key`).

    Whitespace around the key is stripped the same way for all three. A key file readable by
    group or others is used but ``warn`` is told (as ssh does for private keys).
    """
    if key is not None and key_file is not None:
        raise InputError("give either a key or a key file, not both")
    if key is not None:
        text = key
    elif key_file is not None:
        text = _read_key_file(Path(key_file), warn or logging.getLogger("satplanner.robot").warning)
    elif os.environ.get(KEY_ENV, "").strip():
        text = os.environ[KEY_ENV]
    else:
        raise InputError(f"no robot key: give --key-file (or --key) or set {KEY_ENV}; {HOW_TO_MAKE}")
    return decode_key(text)


def _read_key_file(path: Path, warn: Callable[[str], None]) -> str:
    try:
        mode = path.stat().st_mode
        if not stat.S_ISREG(mode):
            raise InputError("key file is not a regular file", path)
        data = path.read_bytes()[:4096]
    except OSError as exc:
        raise InputError(f"cannot read key file: {exc.strerror}", path) from None
    if mode & 0o077:
        warn(f"key file {path} is readable by group or others (mode {stat.S_IMODE(mode):o}): chmod 600 it")
    try:
        return data.decode()
    except UnicodeDecodeError:
        raise InputError("key file is not text (expected hex or base64)", path) from None
