"""The LLM of Fig. 3: one chat-completion call to any OpenAI-compatible endpoint, through the official SDK.

The paper's agent reasons with OpenAI o1 and DeepSeek-R1; users bring a paid API or a
local server (vLLM, Ollama, llama.cpp, or ``--local-model``). This module hides their
differences behind :meth:`LLMClient.chat`:

* **Model families** (:class:`ModelFamily`, recognised from the model name, or named with
  ``family``): what each one accepts is decided up front, not by failing first. o1-style
  models (``o1``, ``o3``, ``o4-mini``, …) get no ``temperature``, the cap as
  ``max_completion_tokens`` (only when set: hidden reasoning needs room) and the system
  prompt as a ``developer`` message; ``o1-mini`` / ``o1-preview`` accept neither, so the
  system prompt leads the user message and the answer format is plain instructions.
  DeepSeek (``deepseek-reasoner`` = R1, ``deepseek-chat``) documents JSON mode only, so it
  is asked with ``response_format={"type": "json_object"}``; R1 gets no temperature and
  returns ``reasoning_content`` next to the answer, which is kept. Local reasoning models
  (R1 distills, QwQ) think inline: no grammar is imposed (a JSON-schema grammar would
  forbid the thinking), the ``<think>…</think>`` text is split off into ``reasoning`` and
  the JSON after it is parsed.
* **Structured output.** Other models are asked for a JSON-schema structured output; a
  server that refuses ``response_format`` with a 400 *that names it* is remembered, said in
  a warning, and asked again with plain instructions (the prompt always states the answer
  format too). Any other 400 (a prompt over the context, say) is not mistaken for that.
* **Retries and timeouts.** Timeouts, 408/409/429 and 5xx are retried by the SDK itself with
  its exponential backoff (``max_retries``). The timeout is per call kind (``timeout_s`` for
  decisions, ``summary_timeout_s`` for the longer summaries). A local server (``local``) is
  never sent a call again after a timeout: it is still computing the first one, and a
  re-sent copy would only queue behind it. Re-sends are counted per call (``retries``).
  When the endpoint stays down, :class:`LLMUnavailableError` is raised; the agent ends the
  trial with the failure reason ``llm-unavailable`` instead of hanging or crashing the run.
* **Cache and replay.** With a :class:`~satplanner.llm.cache.ResponseCache` every answer is
  stored under the hash of its request; in replay mode nothing is sent and a miss raises
  :class:`~satplanner.llm.cache.ReplayMissError` naming the turn.
* **Secrets.** The API key is registered with :mod:`satplanner.llm.secrets`; every text
  returned from here (answers, reasoning, error messages) is redacted.

Latency, token usage and retries are recorded for every call in :class:`ChatReply`.
"""

from __future__ import annotations

import json
import logging
import os
import re
import time
from dataclasses import asdict, dataclass, field, replace
from typing import Any
from urllib.parse import urlparse

import openai

from satplanner.errors import InputError, SatplannerError
from satplanner.llm.cache import ReplayMissError, ResponseCache, request_key
from satplanner.llm.parsing import cap_answer
from satplanner.llm.secrets import redact, register_secret

PLACEHOLDER_KEY = "sk-no-key-needed-for-local-servers"
"""Sent to a local server when ``OPENAI_API_KEY`` is unset (the SDK insists on some key)."""

_LOCAL_HOSTS = frozenset({"127.0.0.1", "localhost", "::1", "0.0.0.0"})
DEFAULT_MAX_TOKENS = 400
"""Answer cap for ordinary models; a decision is a few dozen tokens, a summary a few hundred."""
LOCAL_THINKING_MAX_TOKENS = 4096
"""Answer cap for local reasoning models, whose thinking comes before the JSON (unbounded it could run forever)."""
_SCHEMA_WORDS = ("response_format", "json_schema", "json schema", "structured", "grammar", "schema")
"""Words of a 400 that refuses structured output itself (anything else is not a reason to drop it)."""
_THINK = re.compile(r"^\s*<think>(.*?)</think>\s*", re.DOTALL)

log = logging.getLogger("satplanner.llm")


@dataclass(frozen=True)
class ModelFamily:
    """What a family of models accepts; decided from the name before the first call (see the module docstring)."""

    name: str
    temperature: bool = True
    """Sends ``temperature`` (reasoning models fix their own)."""
    token_parameter: str = "max_tokens"
    """``max_tokens`` or ``max_completion_tokens`` (OpenAI's reasoning models)."""
    system_role: str = "system"
    """``system``, ``developer`` (o1 and later) or ``user``; ``user`` = o1-mini / o1-preview, led by the system text."""
    output: str = "json_schema"
    """``json_schema`` (structured output), ``json_object`` (JSON mode) or ``plain`` (instructions only)."""
    default_cap: int | None = DEFAULT_MAX_TOKENS
    """Answer cap when none is given (None: none; a reasoning model's hidden thinking needs the room)."""

    @property
    def reasoning(self) -> bool:
        return self.name in ("openai-reasoning", "openai-reasoning-legacy", "deepseek-reasoner", "local-reasoning")


FAMILIES: dict[str, ModelFamily] = {
    f.name: f
    for f in (
        ModelFamily("chat"),
        ModelFamily("openai-reasoning", False, "max_completion_tokens", "developer", "json_schema", None),
        ModelFamily("openai-reasoning-legacy", False, "max_completion_tokens", "user", "plain", None),
        ModelFamily("deepseek-chat", output="json_object"),
        ModelFamily("deepseek-reasoner", False, "max_tokens", "system", "json_object", None),
        ModelFamily("local-reasoning", True, "max_tokens", "system", "plain", LOCAL_THINKING_MAX_TOKENS),
    )
}
"""Known families; ``family=NAME`` picks one, ``auto`` recognises it from the model name."""

_OPENAI_LEGACY = re.compile(r"^o1-(mini|preview)")
_OPENAI_REASONING = re.compile(r"^o\d+([-_.].*)?$")
_THINKER = re.compile(r"(^|[-_.:/ ])(r1|qwq|distill|thinking)([-_.: ]|$)")


def model_family(model: str, local: bool = False) -> ModelFamily:
    """The family of ``model`` by its name (``local``: served on this machine, where R1 distills think inline)."""
    name = model.rsplit("/", 1)[-1].lower().removeprefix("local:")
    if _OPENAI_LEGACY.match(name):
        return FAMILIES["openai-reasoning-legacy"]
    if _OPENAI_REASONING.match(name):
        return FAMILIES["openai-reasoning"]
    if name.startswith("deepseek-reasoner"):
        return FAMILIES["deepseek-reasoner"]
    if _THINKER.search(name):
        return FAMILIES["local-reasoning" if local or name.endswith(".gguf") else "deepseek-reasoner"]
    if name.startswith("deepseek"):
        return FAMILIES["deepseek-chat"]
    return FAMILIES["chat"]


class LLMError(SatplannerError):
    """Base class of the LLM layer's errors."""


class LLMUnavailableError(LLMError):
    """The endpoint could not be reached or kept failing after the SDK's retries."""


class LLMBadResponseError(LLMUnavailableError):
    """The endpoint answered, but not with a chat completion (not JSON, no choices, content not text).

    A broken server or proxy, not the model's answer: the trial ends ``llm-unavailable`` (and a
    later run retries it), never with a traceback.
    """


class LLMRequestError(LLMError):
    """The endpoint refused the request itself (bad model name, bad key, unsupported parameter)."""


@dataclass(frozen=True)
class ClientOptions:
    """How to reach the model and how to sample it (from the reasoner options ``model``, ``base_url``, ...)."""

    model: str
    base_url: str | None = None
    """Default: ``OPENAI_BASE_URL``, else the SDK's default (api.openai.com)."""
    max_retries: int = 2
    """SDK retries of timeouts, 408/409/429 and 5xx (backoff 0.5 s × 2ⁿ, capped at 8 s); a local server gets none."""
    timeout_s: float = 60.0
    """Timeout of each attempt of a decision call, in seconds."""
    summary_timeout_s: float | None = None
    """Timeout of each attempt of a summary call (longer answers); None = 3 × ``timeout_s``."""
    local: bool = False
    """The endpoint is a server on this machine started for the run: a timed-out call is never re-sent."""
    prefix_cache: bool | None = None
    """llama.cpp's ``cache_prompt`` (reuse the KV cache of a repeated prompt prefix); None = the server's default."""
    temperature: float | None = 0.0
    """Sampling temperature; never sent to o1-style models."""
    max_tokens: int | None = None
    """Answer cap; None = 400 for ordinary models, no cap for reasoning models."""
    seed: int | None = 0
    """Sampling seed where the server honours it (llama.cpp, vLLM); None to omit."""
    structured: bool = True
    """Ask for the family's structured output (falls back to plain instructions on a 400 that names it)."""
    family: str = "auto"
    """A :data:`FAMILIES` name, or ``auto`` (recognised from the model name)."""

    def resolved_base_url(self) -> str | None:
        """The base URL to use: the option, else ``OPENAI_BASE_URL``, else None (SDK default)."""
        return self.base_url or os.environ.get("OPENAI_BASE_URL") or None

    def model_family(self) -> ModelFamily:
        """The family (explicit option, else recognised by name)."""
        if self.family == "auto":
            base = self.resolved_base_url()
            return model_family(self.model, self.local or (base is not None and _is_local(base)))
        if self.family not in FAMILIES:
            raise InputError(f"unknown model family {self.family!r}; known: auto, {', '.join(FAMILIES)}")
        return FAMILIES[self.family]

    def timeout_for(self, kind: str) -> float:
        """Seconds per attempt of a ``decision`` or ``summary`` call."""
        if kind == "summary":
            return self.summary_timeout_s if self.summary_timeout_s else 3 * self.timeout_s
        return self.timeout_s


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
    model_latency_s: float = 0.0
    """How long the model took to answer: this call's latency, or for a cache hit the recorded call's (so a
    replayed leaderboard reports the model's latency, not the lookup's)."""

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
    _attempts: int = field(default=0, init=False, repr=False)
    """HTTP requests sent so far (counted by the HTTP client), so a failure says how many were made."""

    def __post_init__(self) -> None:
        if self.replay and self.cache is None:
            raise InputError("replay needs a response cache: replay(llm_cache=PATH)")
        if not self.replay:
            self._sdk = _make_sdk_client(self.options, self._count_attempt)

    def _count_attempt(self, _request: object) -> None:
        self._attempts += 1

    # --- the one call --------------------------------------------------------------------------

    def chat(
        self,
        messages: list[dict[str, str]],
        schema: dict[str, Any] | None,
        label: str,
        kind: str = "decision",
        sampling: dict[str, Any] | None = None,
    ) -> ChatReply:
        """Ask the model; ``schema`` is the JSON schema of the answer, ``label`` names the turn in errors.

        ``kind`` (``decision`` / ``summary``) chooses the timeout; ``sampling`` overrides the options'
        ``temperature`` and ``seed`` for this call (a retry's schedule) and is part of the request's key.
        The messages are sent in the family's roles; the cache key is of the messages as the Prompt
        Manager wrote them.

        Raises :class:`LLMUnavailableError` when the endpoint stays down,
        :class:`LLMRequestError` when it refuses the request, and
        :class:`~satplanner.llm.cache.ReplayMissError` on a replay miss.
        """
        sampling = sampling or {}
        params = self._logical_params(schema, sampling)
        key = request_key(self.options.model, messages, params)
        t0 = time.perf_counter()
        if self.cache is not None:
            stored = self.cache.get(key)
            if stored is not None:
                hit = ChatReply(**stored)
                recorded = hit.model_latency_s or hit.latency_s
                return replace(hit, cached=True, latency_s=time.perf_counter() - t0, key=key, model_latency_s=recorded)
        if self.replay:
            raise ReplayMissError(
                f"replay: the cache {self.cache.path if self.cache else ''} holds no answer for {label} "
                f"(model {self.options.model!r}, request {key[:12]}); "
                "record it first with reasoner=llm(llm_cache=PATH,...)"
            )
        reply = _split_thinking(self._send(self._roles(messages), schema, self.options.timeout_for(kind), sampling))
        reply.latency_s = reply.model_latency_s = time.perf_counter() - t0
        reply.key = key
        if self.cache is not None:
            self.cache.put(key, self.options.model, messages, params, {**reply.to_record(), "key": ""})
        return reply

    # --- request building ----------------------------------------------------------------------

    def _logical_params(self, schema: dict[str, Any] | None, sampling: dict[str, Any]) -> dict[str, Any]:
        """The parameters that define a request for the cache (independent of server fallbacks).

        A JSON-schema family keeps the key it always had; the others add their output mode.
        """
        o = self.options
        family = o.model_family()
        params: dict[str, Any] = {
            "temperature": sampling.get("temperature", o.temperature) if family.temperature else None,
            "max_tokens": self._max_tokens(),
            "seed": sampling.get("seed", o.seed),
            "schema": schema if o.structured and family.output == "json_schema" else None,
        }
        if family.output != "json_schema" and o.structured:
            params["output"] = family.output
        return params

    def answer_cap(self) -> int | None:
        """The answer's token cap sent with each request (None: none)."""
        return self._max_tokens()

    def _max_tokens(self) -> int | None:
        if self.options.max_tokens is not None:
            return self.options.max_tokens
        return self.options.model_family().default_cap

    def _roles(self, messages: list[dict[str, str]]) -> list[dict[str, str]]:
        """The messages in the family's roles: ``developer`` for o1 and later, merged into the user turn for o1-mini."""
        role = self.options.model_family().system_role
        if role == "system":
            return messages
        system = [m["content"] for m in messages if m["role"] == "system"]
        rest = [m for m in messages if m["role"] != "system"]
        if role == "developer":
            return [{"role": "developer", "content": c} for c in system] + rest
        lead = "\n\n".join(system)
        first = next((i for i, m in enumerate(rest) if m["role"] == "user"), None)
        if first is None:
            return [{"role": "user", "content": lead}, *rest]
        merged = dict(rest[first], content=lead + "\n\n" + rest[first]["content"])
        return [*rest[:first], merged, *rest[first + 1 :]]

    def _wire_params(self, schema: dict[str, Any] | None, sampling: dict[str, Any]) -> dict[str, Any]:
        """The keyword arguments sent to the SDK, given what the endpoint has refused so far."""
        o = self.options
        family = o.model_family()
        kwargs: dict[str, Any] = {}
        cap = self._max_tokens()
        if cap is not None:
            kwargs[family.token_parameter] = cap
        temperature, seed = sampling.get("temperature", o.temperature), sampling.get("seed", o.seed)
        if family.temperature and temperature is not None and self._caps.temperature:
            kwargs["temperature"] = temperature
        if seed is not None:
            kwargs["seed"] = seed
        if schema is not None and o.structured and self._caps.schema and family.output != "plain":
            if family.output == "json_object":
                kwargs["response_format"] = {"type": "json_object"}
            else:
                kwargs["response_format"] = {
                    "type": "json_schema",
                    "json_schema": {"name": schema.get("title", "answer"), "schema": schema, "strict": True},
                }
        if o.local and o.prefix_cache is not None:
            kwargs["extra_body"] = {"cache_prompt": o.prefix_cache}
        return kwargs

    # --- sending, with the fallback ladder -------------------------------------------------------

    def _send(
        self, messages: list[dict[str, str]], schema: dict[str, Any] | None, timeout_s: float, sampling: dict[str, Any]
    ) -> ChatReply:
        """One logical call; a 400 naming ``response_format`` (or ``temperature``) drops it and tries again."""
        assert self._sdk is not None
        while True:
            kwargs = self._wire_params(schema, sampling)
            first = self._attempts
            try:
                raw = self._sdk.chat.completions.with_raw_response.create(
                    model=self.options.model,
                    messages=messages,  # type: ignore[arg-type]
                    timeout=openai.Timeout(timeout_s, connect=min(5.0, timeout_s)),
                    **kwargs,
                )
            except openai.BadRequestError as exc:
                if "response_format" in kwargs and any(w in str(exc).lower() for w in _SCHEMA_WORDS):
                    self._caps.schema = False
                    log.warning(
                        "%s refused %s output (%s): asking with plain instructions for the rest of the run",
                        self._where(),
                        kwargs["response_format"]["type"],
                        _describe(exc),
                    )
                    continue
                if "temperature" in kwargs and "temperature" in str(exc).lower():
                    self._caps.temperature = False
                    continue
                raise LLMRequestError(f"the endpoint refused the request: {_describe(exc)}") from None
            except openai.APITimeoutError:
                if self.options.local:
                    raise LLMUnavailableError(
                        f"the local model gave no answer within {timeout_s:g} s (not re-sent: it would queue behind "
                        "the call it is still computing); give it more time with the timeout options"
                    ) from None
                raise LLMUnavailableError(
                    f"LLM endpoint {self._where()} gave no answer within {timeout_s:g} s, "
                    f"{self.options.max_retries} re-sends included"
                ) from None
            except (openai.APIConnectionError, openai.RateLimitError, openai.InternalServerError) as exc:
                raise self._unavailable(exc, self._attempts - first) from None
            except openai.APIStatusError as exc:
                if exc.status_code in (408, 409):
                    raise self._unavailable(exc, self._attempts - first) from None
                raise LLMRequestError(f"the endpoint refused the request: {_describe(exc)}") from None
            retries = int(getattr(raw, "retries_taken", max(0, self._attempts - first - 1)))
            try:
                data = json.loads(raw.http_response.content)
            except (ValueError, UnicodeDecodeError):
                raise LLMBadResponseError(
                    f"LLM endpoint {self._where()} returned a malformed response: the body is not JSON"
                ) from None
            try:
                return _reply_from(data, retries=retries, structured="response_format" in kwargs)
            except LLMBadResponseError as exc:
                where = self._where()
                raise LLMBadResponseError(f"LLM endpoint {where} returned a malformed response: {exc}") from None

    def _unavailable(self, exc: openai.APIError, attempts: int) -> LLMUnavailableError:
        """The error for an endpoint that stayed down, saying how many retries were really made, and why not more."""
        retries = max(0, attempts - 1)
        if retries == 0:
            done = "with no retry"
            response = getattr(exc, "response", None)
            wait = response.headers.get("retry-after") if response is not None else None
            if wait and self.options.max_retries > 0:
                done += f" (the server asked to wait {redact(wait)[:20]} s, longer than the client waits)"
        else:
            done = f"after {retries} {'retry' if retries == 1 else 'retries'}"
        return LLMUnavailableError(f"LLM endpoint {self._where()} unavailable {done}: {_describe(exc)}")

    def close(self) -> None:
        """Close the SDK's HTTP connections and the cache."""
        if self._sdk is not None:
            self._sdk.close()
        if self.cache is not None:
            self.cache.close()

    def _where(self) -> str:
        return redact(self.options.resolved_base_url() or "(SDK default)")


def _make_sdk_client(options: ClientOptions, on_request: Any = None) -> openai.OpenAI:
    """The SDK client: key from ``OPENAI_API_KEY`` (a placeholder for local URLs), retries and timeouts.

    ``on_request`` is called with every HTTP request the SDK sends (its retries included).
    """
    base_url = options.resolved_base_url()
    key = api_key(base_url)
    register_secret(key)
    if options.max_retries < 0 or options.timeout_s <= 0:
        raise InputError(
            f"LLM client max_retries must be >= 0 and timeout_s > 0, got {options.max_retries} and {options.timeout_s}"
        )
    timeout = openai.Timeout(options.timeout_s, connect=min(5.0, options.timeout_s))
    retries = 0 if options.local else options.max_retries  # a local server is still computing a timed-out call
    http = openai.DefaultHttpxClient(timeout=timeout, event_hooks={"request": [on_request]} if on_request else {})
    return openai.OpenAI(api_key=key, base_url=base_url, max_retries=retries, timeout=timeout, http_client=http)


def api_key(base_url: str | None) -> str:
    """``OPENAI_API_KEY``, or a placeholder for a local ``base_url``; :class:`InputError` when a remote one lacks it."""
    key = os.environ.get("OPENAI_API_KEY") or None
    if key is not None:
        return key
    if base_url is None or not _is_local(base_url):
        raise InputError(
            "OPENAI_API_KEY is not set (a remote endpoint needs it; a local base_url or local_model does not)"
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


def _split_thinking(reply: ChatReply) -> ChatReply:
    """A reply opening with ``<think>…</think>`` (a local reasoning model): the thinking becomes ``reasoning``."""
    match = _THINK.match(reply.content)
    if match is None:
        return reply
    thought = match.group(1).strip()
    reasoning = thought if not reply.reasoning else reply.reasoning + "\n" + thought
    return replace(reply, content=reply.content[match.end() :], reasoning=reasoning or None)


def _reply_from(data: Any, retries: int, structured: bool) -> ChatReply:
    """Turn a chat-completion JSON body into a redacted :class:`ChatReply`; LLMBadResponseError if it is none.

    Read from the JSON itself, checking every type, rather than from the SDK's objects (which
    it builds without validation, so a bad body surfaces later as an AttributeError or a
    non-string answer). The answer is a string, null (no answer: the parser says "empty
    answer") or a list of text parts (joined); anything else is refused. Token counts that are
    not integers are dropped. Answer and reasoning are capped (:func:`cap_answer`).
    """
    if not isinstance(data, dict):
        raise LLMBadResponseError(f"the body is a JSON {_json_type(data)}, not an object")
    choices = data.get("choices")
    if not isinstance(choices, list) or not choices or not isinstance(choices[0], dict):
        raise LLMBadResponseError("no choices in the body")
    choice = choices[0]
    message = choice.get("message")
    if not isinstance(message, dict):
        raise LLMBadResponseError("the choice has no message object")
    content = _text(message.get("content"))
    if content is None:
        raise LLMBadResponseError(f"the message content is a JSON {_json_type(message.get('content'))}, not text")
    reasoning = message.get("reasoning_content")
    usage = data.get("usage") if isinstance(data.get("usage"), dict) else {}
    details = usage.get("completion_tokens_details") if isinstance(usage.get("completion_tokens_details"), dict) else {}
    finish = choice.get("finish_reason")
    return ChatReply(
        content=redact(cap_answer(content)),
        reasoning=redact(cap_answer(reasoning)) if isinstance(reasoning, str) and reasoning else None,
        finish_reason=finish if isinstance(finish, str) else None,
        prompt_tokens=_count(usage.get("prompt_tokens")),
        completion_tokens=_count(usage.get("completion_tokens")),
        reasoning_tokens=_count(details.get("reasoning_tokens")),
        retries=retries,
        structured=structured,
    )


def _text(content: Any) -> str | None:
    """The answer text of a message's ``content`` (None if it is not text)."""
    if content is None:
        return ""
    if isinstance(content, str):
        return content
    if isinstance(content, list) and all(isinstance(p, dict) and isinstance(p.get("text"), str) for p in content):
        return "".join(p["text"] for p in content)
    return None


def _json_type(value: Any) -> str:
    """The JSON name of a decoded value's type (for messages)."""
    names = {dict: "object", list: "array", str: "string", bool: "boolean", int: "number", float: "number"}
    return "null" if value is None else names.get(type(value), type(value).__name__)


def _count(value: Any) -> int | None:
    """A token count, if it is a non-negative integer."""
    return value if isinstance(value, int) and not isinstance(value, bool) and value >= 0 else None
