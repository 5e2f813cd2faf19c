"""Secrets: the one place where the API key is kept out of everything satplanner writes.

The key lives inside the SDK client and nowhere else. Every piece of text that crosses the
LLM layer's boundary — a model's answer, its reasoning content, an error message, a log
record of any logger — passes through :func:`redact` first, so a
server that echoes the key back (some error bodies do) cannot leak it into a trace, the
response cache, a log, a result database or the terminal.
"""

from __future__ import annotations

import logging
from typing import Any

REDACTED = "[redacted]"
_MIN_SECRET_LEN = 6
"""Shorter strings are not registered: replacing them would mangle ordinary text."""

_secrets: set[str] = set()


def register_secret(value: str | None) -> None:
    """Remember ``value`` (an API key) so that :func:`redact` removes it from any text."""
    if value and len(value) >= _MIN_SECRET_LEN:
        _secrets.add(value)
        _install_log_filter()


def redact(text: str) -> str:
    """``text`` with every registered secret replaced by ``[redacted]``."""
    for secret in _secrets:
        if secret in text:
            text = text.replace(secret, REDACTED)
    return text


def redact_data(value: Any) -> Any:
    """Redact every string inside JSON-like data (dicts, lists, tuples, strings)."""
    if isinstance(value, str):
        return redact(value)
    if isinstance(value, dict):
        return {redact_data(k): redact_data(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [redact_data(v) for v in value]
    return value


_factory_installed = False


def _install_log_filter() -> None:
    """Wrap the logging record factory so every record, from any logger, is redacted (idempotent).

    A filter on a logger would miss records of its child loggers (``openai._base_client``);
    the record factory sees them all.
    """
    global _factory_installed
    if _factory_installed:
        return
    previous = logging.getLogRecordFactory()

    def factory(*args: Any, **kwargs: Any) -> logging.LogRecord:
        record = previous(*args, **kwargs)
        try:
            message = record.getMessage()
        except (TypeError, ValueError):  # a malformed record: logging reports it at emit time
            return record
        clean = redact(message)
        if clean != message:
            record.msg, record.args = clean, None
        return record

    logging.setLogRecordFactory(factory)
    _factory_installed = True
