"""Options of the LLM reasoners, and how ``satplanner plan``'s LLM flags become them.

They travel as ``reasoner_options`` of the ``satplanner`` planner (``key=value`` string
pairs), so they are part of the planner's configuration hash in the results database —
except the API key, which is read from ``OPENAI_API_KEY`` and is never an option.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, get_type_hints

from satplanner.errors import InputError
from satplanner.spec import coerce

LLM_REASONERS = ("llm", "hybrid", "replay")
FALLBACKS = ("none", "rule")
"""``fallback`` values: what decides when Self-Check rejected every retry of the model."""
_FLAGS = {
    "model": "--model",
    "base_url": "--base-url",
    "llm_cache": "--llm-cache",
    "local_model": "--local-model",
    "max_retries": "--llm-retries",
    "timeout": "--llm-timeout",
}


@dataclass(frozen=True)
class LLMReasonerOptions:
    """Options of the LLM reasoners (see the module docstring)."""

    model: str = ""
    """Model name; default for ``--local-model``: ``local:<file name>``; for replay: the one in the cache."""
    base_url: str = ""
    """OpenAI-compatible base URL; default ``OPENAI_BASE_URL``."""
    llm_cache: str = ""
    """Path of the SQLite response cache (read and filled; replay reads only)."""
    local_model: str = ""
    """A GGUF file to serve with the embedded llama.cpp server for the run."""
    max_retries: int = 2
    timeout: float = 60.0
    temperature: float = 0.0
    max_tokens: int = 0
    """0 = the client's default (400 for ordinary models, no cap for reasoning models)."""
    structured: bool = True
    model_summary: bool = True
    """The model writes the state summary itself (else Memory's deterministic draft is kept)."""
    of: str = "llm"
    """``replay`` only: the reasoner that recorded the cache (``llm`` or ``hybrid``)."""
    local_threads: int = 0
    """``--local-model`` only: CPU threads of the llama.cpp server; 0 = half the cores."""
    fallback: str = "none"
    """After Self-Check rejected every retry: ``none`` ends the trial (``self-check-exhausted``), ``rule`` decides."""

    @classmethod
    def parse(cls, values: dict[str, Any]) -> LLMReasonerOptions:
        """Typed options from ``key=value`` strings (or typed values); unknown keys raise :class:`InputError`."""
        hints = get_type_hints(cls)
        unknown = sorted(set(values) - set(hints))
        if unknown:
            raise InputError(f"LLM reasoners have no option(s) {unknown}; known: {sorted(hints)}")
        typed = {k: coerce(v, hints[k], k) if isinstance(v, str) else v for k, v in values.items()}
        return cls(**typed)


def llm_cli_options(
    planner: str,
    reasoner: str | None,
    model: str | None,
    base_url: str | None,
    llm_cache: Path | None,
    local_model: Path | None,
    retries: int | None,
    timeout: float | None,
    extra: list[str] | None = None,
) -> dict[str, Any]:
    """``satplanner plan``'s LLM flags as the planner option ``reasoner_options`` ({} when none is given).

    ``extra`` holds ``--llm-option KEY=VALUE`` strings for the options without a flag of their own.
    The flags only make sense with ``--planner satplanner --reasoner llm|hybrid|replay``;
    anything else is an :class:`InputError` that names the flags.
    """
    given = {
        option: str(value)
        for option, value in (
            ("model", model),
            ("base_url", base_url),
            ("llm_cache", llm_cache),
            ("local_model", local_model),
            ("max_retries", retries),
            ("timeout", timeout),
        )
        if value is not None
    }
    flags = [_FLAGS[k] for k in given]
    for pair in extra or []:
        key, sep, value = pair.partition("=")
        if not sep:
            raise InputError(f"--llm-option expects KEY=VALUE, got {pair!r}")
        given[key.strip().replace("-", "_")] = value.strip()
        flags.append(f"--llm-option {key.strip()}")
    if not given:
        return {}
    if planner != "satplanner" or reasoner not in LLM_REASONERS:
        raise InputError(f"{', '.join(flags)} only apply to --planner satplanner --reasoner {'|'.join(LLM_REASONERS)}")
    LLMReasonerOptions.parse(given)  # bad values fail here, naming the option
    return {"reasoner_options": tuple(given.items())}
