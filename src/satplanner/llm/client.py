"""The LLM of Fig. 3: one chat-completion call to any OpenAI-compatible endpoint, through the official SDK.

The paper's agent reasons with OpenAI o1 and DeepSeek-R1; users bring a paid API or a
local server (vLLM, Ollama, llama.cpp, or ``--local-model``). This module hides their
differences behind :meth:`LLMClient.chat`:

* **Reasoning models.** o1-style models (``o1``, ``o3``, ``o4-mini``, …) reject
  ``temperature`` and ``max_tokens``; for them ``temperature`` is omitted and the token cap
  is sent as ``max_completion_tokens`` (only when set, since hidden reasoning needs room).
  DeepSeek-R1 returns ``reasoning_content`` next to the answer; it is kept.
* **Structured output.** The answer is requested as a JSON-schema structured output; a
  server that refuses ``response_format`` with a 400 is remembered and asked again with
  plain instructions (the prompt always states the answer format too).
* **Retries.** Timeouts, 408/409/429 and 5xx are retried by the SDK itself with its
  exponential backoff (``max_retries``, ``timeout_s`` per attempt). When the endpoint stays
  down, :class:`LLMUnavailableError` is raised; the agent ends the trial with the failure
  reason ``llm-unavailable`` instead of hanging or crashing the run.
* **Cache and replay.** With a :class:`~satplanner.llm.cache.ResponseCache` every answer is
  stored under the hash of its request; in replay mode nothing is sent and a miss raises
  :class:`~satplanner.llm.cache.ReplayMissError` naming the turn.
* **Secrets.** The API key is registered with :mod:`satplanner.llm.secrets`; every text
  returned from here (answers, reasoning, error messages) is redacted.

Latency, token usage and retries are recorded for every call in :class:`ChatReply`.
"""

from __future__ import annotations

import os
import re
import time
from dataclasses import asdict, dataclass, field, replace
from typing import Any
from urllib.parse import urlparse

import openai

from satplanner.errors import InputError, SatplannerError
from satplanner.llm.cache import ReplayMissError, ResponseCache, request_key
from satplanner.llm.secrets import redact, register_secret

PLACEHOLDER_KEY = "sk-no-key-needed-for-local-servers"
"""Sent to a local server when ``OPENAI_API_KEY`` is unset (the SDK insists on some key)."""

_LOCAL_HOSTS = frozenset({"127.0.0.1", "localhost", "::1", "0.0.0.0"})
_REASONING_MODEL = re.compile(r"^(o\d+)([-_.].*)?$")
"""OpenAI o-series names (o1, o1-mini, o3, o4-mini, ...), which reject ``temperature``."""
DEFAULT_MAX_TOKENS = 400
"""Answer cap for ordinary models; a decision is a few dozen tokens, a summary a few hundred."""


class LLMError(SatplannerError):
    """Base class of the LLM layer's errors."""


class LLMUnavailableError(LLMError):
    """The endpoint could not be reached or kept failing after the SDK's retries."""

    failure_reason = "llm-unavailable"


class LLMRequestError(LLMError):
    """The endpoint refused the request itself (bad model name, bad key, unsupported parameter)."""


@dataclass(frozen=True)
class ClientOptions:
    """How to reach the model and how to sample it (the CLI's ``--model``, ``--base-url``, ...)."""

    model: str
    base_url: str | None = None
    """Default: ``OPENAI_BASE_URL``, else the SDK's default (api.openai.com)."""
    max_retries: int = 2
    """SDK retries of timeouts, 408/409/429 and 5xx (backoff 0.5 s × 2ⁿ, capped at 8 s)."""
    timeout_s: float = 60.0
    """Timeout of each attempt, in seconds."""
    temperature: float | None = 0.0
    """Sampling temperature; never sent to o1-style models."""
    max_tokens: int | None = None
    """Answer cap; None = 400 for ordinary models, no cap for reasoning models."""
    seed: int | None = 0
    """Sampling seed where the server honours it (llama.cpp, vLLM); None to omit."""
    structured: bool = True
    """Ask for a JSON-schema structured output (falls back to plain instructions on a 400)."""
    reasoning_model: bool | None = None
    """o1-style model; None = recognise it from the model name."""

    def resolved_base_url(self) -> str | None:
        """The base URL to use: the option, else ``OPENAI_BASE_URL``, else None (SDK default)."""
        return self.base_url or os.environ.get("OPENAI_BASE_URL") or None

    def is_reasoning_model(self) -> bool:
        """True for o1-style models (explicit option, else recognised by name)."""
        if self.reasoning_model is not None:
            return self.reasoning_model
        return bool(_REASONING_MODEL.match(self.model.rsplit("/", 1)[-1].lower()))


@dataclass
class ChatReply:
    """One answer and what it cost."""

    content: str
    reasoning: str | None = None
    """``reasoning_content`` (DeepSeek-R1 and servers that separate thinking), when present."""
    finish_reason: str | None = None
    latency_s: float = 0.0
    """Wall time of this call (a cache hit costs only the lookup)."""
    prompt_tokens: int | None = None
    completion_tokens: int | None = None
    reasoning_tokens: int | None = None
    retries: int = 0
    """Retries the SDK made for this call."""
    structured: bool = False
    """True when the answer was produced under a JSON-schema ``response_format``."""
    cached: bool = False
    """True when the answer came from the response cache."""
    key: str = ""
    """The request's cache key (a hash; contains no secret)."""

    def to_record(self) -> dict[str, Any]:
        """JSON-safe dictionary (for the trace and the cache)."""
        return asdict(self)


@dataclass
class _Capabilities:
    """What this endpoint turned out to refuse, remembered for the rest of the run."""

    schema: bool = True
    temperature: bool = True


@dataclass
class LLMClient:
    """Sends chat requests to one model, with caching, replay, fallbacks and redaction."""

    options: ClientOptions
    cache: ResponseCache | None = None
    replay: bool = False
    """Answer only from ``cache``; never contact an endpoint."""
    _caps: _Capabilities = field(default_factory=_Capabilities, init=False, repr=False)
    _sdk: openai.OpenAI | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        if self.replay and self.cache is None:
            raise InputError("replay needs a response cache (--llm-cache PATH)")
        if not self.replay:
            self._sdk = _make_sdk_client(self.options)

    # --- the one call --------------------------------------------------------------------------

    def chat(self, messages: list[dict[str, str]], schema: dict[str, Any] | None, label: str) -> ChatReply:
        """Ask the model; ``schema`` is the JSON schema of the answer, ``label`` names the turn in errors.

        Raises :class:`LLMUnavailableError` when the endpoint stays down,
        :class:`LLMRequestError` when it refuses the request, and
        :class:`~satplanner.llm.cache.ReplayMissError` on a replay miss.
        """
        params = self._logical_params(schema)
        key = request_key(self.options.model, messages, params)
        t0 = time.perf_counter()
        if self.cache is not None:
            stored = self.cache.get(key)
            if stored is not None:
                return replace(ChatReply(**stored), cached=True, latency_s=time.perf_counter() - t0, key=key)
        if self.replay:
            raise ReplayMissError(
                f"replay: the cache {self.cache.path if self.cache else '?'} holds no answer for {label} "
                f"(model {self.options.model!r}, request {key[:12]}); record it first with --reasoner llm --llm-cache"
            )
        reply = self._send(messages, schema)
        reply.latency_s = time.perf_counter() - t0
        reply.key = key
        if self.cache is not None:
            self.cache.put(key, self.options.model, messages, params, {**reply.to_record(), "key": ""})
        return reply

    # --- request building ----------------------------------------------------------------------

    def _logical_params(self, schema: dict[str, Any] | None) -> dict[str, Any]:
        """The parameters that define a request for the cache (independent of server fallbacks)."""
        o = self.options
        return {
            "temperature": None if o.is_reasoning_model() else o.temperature,
            "max_tokens": self._max_tokens(),
            "seed": o.seed,
            "schema": schema if o.structured else None,
        }

    def _max_tokens(self) -> int | None:
        if self.options.max_tokens is not None:
            return self.options.max_tokens
        return None if self.options.is_reasoning_model() else DEFAULT_MAX_TOKENS

    def _wire_params(self, schema: dict[str, Any] | None) -> dict[str, Any]:
        """The keyword arguments sent to the SDK, given what the endpoint has refused so far."""
        o = self.options
        kwargs: dict[str, Any] = {}
        cap = self._max_tokens()
        if o.is_reasoning_model():
            if cap is not None:
                kwargs["max_completion_tokens"] = cap
        else:
            if cap is not None:
                kwargs["max_tokens"] = cap
            if o.temperature is not None and self._caps.temperature:
                kwargs["temperature"] = o.temperature
        if o.seed is not None:
            kwargs["seed"] = o.seed
        if schema is not None and o.structured and self._caps.schema:
            kwargs["response_format"] = {
                "type": "json_schema",
                "json_schema": {"name": schema.get("title", "answer"), "schema": schema, "strict": True},
            }
        return kwargs

    # --- sending, with the fallback ladder -------------------------------------------------------

    def _send(self, messages: list[dict[str, str]], schema: dict[str, Any] | None) -> ChatReply:
        """One logical call; a 400 drops ``response_format`` (then ``temperature``) and tries again."""
        assert self._sdk is not None
        while True:
            kwargs = self._wire_params(schema)
            try:
                raw = self._sdk.chat.completions.with_raw_response.create(
                    model=self.options.model,
                    messages=messages,  # type: ignore[arg-type]
                    **kwargs,
                )
            except openai.BadRequestError as exc:
                if "response_format" in kwargs:
                    self._caps.schema = False
                    continue
                if "temperature" in kwargs and "temperature" in str(exc).lower():
                    self._caps.temperature = False
                    continue
                raise LLMRequestError(f"the endpoint refused the request: {_describe(exc)}") from None
            except (openai.APIConnectionError, openai.RateLimitError, openai.InternalServerError) as exc:
                retries = self.options.max_retries
                raise LLMUnavailableError(
                    f"LLM endpoint {self._where()} unavailable after {retries} retries: {_describe(exc)}"
                ) from None
            except openai.APIStatusError as exc:
                if exc.status_code in (408, 409):
                    raise LLMUnavailableError(f"LLM endpoint {self._where()} unavailable: {_describe(exc)}") from None
                raise LLMRequestError(f"the endpoint refused the request: {_describe(exc)}") from None
            completion = raw.parse()
            retries = int(getattr(raw, "retries_taken", 0))  # absent from older SDKs
            return _reply_from(completion, retries=retries, structured="response_format" in kwargs)

    def close(self) -> None:
        """Close the SDK's HTTP connections and the cache."""
        if self._sdk is not None:
            self._sdk.close()
        if self.cache is not None:
            self.cache.close()

    def _where(self) -> str:
        return redact(self.options.resolved_base_url() or "(SDK default)")


def _make_sdk_client(options: ClientOptions) -> openai.OpenAI:
    """The SDK client: key from ``OPENAI_API_KEY`` (a placeholder for local URLs), retries and timeouts."""
    base_url = options.resolved_base_url()
    key = api_key(base_url)
    register_secret(key)
    if options.max_retries < 0 or options.timeout_s <= 0:
        raise InputError("--max-retries must be >= 0 and --timeout must be > 0")
    timeout = openai.Timeout(options.timeout_s, connect=min(5.0, options.timeout_s))
    return openai.OpenAI(api_key=key, base_url=base_url, max_retries=options.max_retries, timeout=timeout)


def api_key(base_url: str | None) -> str:
    """``OPENAI_API_KEY``, or a placeholder for a local ``base_url``; :class:`InputError` when a remote one lacks it."""
    key = os.environ.get("OPENAI_API_KEY") or None
    if key is not None:
        return key
    if base_url is None or not _is_local(base_url):
        raise InputError(
            "OPENAI_API_KEY is not set (a remote endpoint needs it; a local --base-url or --local-model does not)"
        )
    return PLACEHOLDER_KEY


def _is_local(url: str) -> bool:
    """True when ``url`` points at this machine."""
    return (urlparse(url).hostname or "") in _LOCAL_HOSTS


def _describe(exc: openai.APIError) -> str:
    """A short, redacted description of an SDK error (status and server message)."""
    status = getattr(exc, "status_code", None)
    text = f"{type(exc).__name__}" + (f" {status}" if status else "") + f": {exc.message}"
    return redact(text)[:500]


def _reply_from(completion: Any, retries: int, structured: bool) -> ChatReply:
    """Turn an SDK ``ChatCompletion`` into a redacted :class:`ChatReply`."""
    choices = getattr(completion, "choices", None) or []  # a non-JSON body parses to a bare string
    choice = choices[0] if choices else None
    message = choice.message if choice is not None else None
    content = (message.content if message is not None else None) or ""
    reasoning = None
    if message is not None:
        reasoning = getattr(message, "reasoning_content", None) or (message.model_extra or {}).get("reasoning_content")
    usage = getattr(completion, "usage", None)
    details = getattr(usage, "completion_tokens_details", None) if usage is not None else None
    return ChatReply(
        content=redact(content),
        reasoning=redact(reasoning) if isinstance(reasoning, str) and reasoning else None,
        finish_reason=choice.finish_reason if choice is not None else None,
        prompt_tokens=usage.prompt_tokens if usage is not None else None,
        completion_tokens=usage.completion_tokens if usage is not None else None,
        reasoning_tokens=getattr(details, "reasoning_tokens", None) if details is not None else None,
        retries=retries,
        structured=structured,
    )
