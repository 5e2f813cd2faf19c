"""Options of the LLM reasoners, typed like every planner's and reasoner's (:mod:`satplanner.spec`).

They are written as the ``satplanner`` planner's nested reasoner spec, e.g.
``satplanner:reasoner=llm(model=o1,llm_cache=o1.sqlite)``, so they are part of the
planner's configuration hash in the results database — except the API key, which is read
from ``OPENAI_API_KEY`` and is never an option.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from satplanner.spec import Checked

FALLBACKS = ("none", "rule")
"""``fallback`` values: what decides when Self-Check rejected every retry of the model."""
FAMILY_NAMES = (
    "chat",
    "openai-reasoning",
    "openai-reasoning-legacy",
    "deepseek-chat",
    "deepseek-reasoner",
    "local-reasoning",
)
"""The names of :data:`satplanner.llm.client.FAMILIES` (kept here so the options need not import the client; a test
keeps the two equal): with ``auto``, the ``family`` values."""
GRAMMARS = ("turn", "static", "off")
"""``grammar`` values: the answer's schema built per turn, one schema for all turns, or none."""
MODES = ("free", "choice")
"""``mode`` values: the model writes the decision, or picks one of the candidate routes."""
MOVE_FORMS = ("cells", "directions")
"""``moves_as`` values: moves written as cells or as direction names."""
PROMPTS = ("full", "short")
"""``prompt`` values: the whole observation, or a shorter one."""
UNKEYED = frozenset({"price_in", "price_out"})
"""Options that change no request or decision: left out of the results database's configuration hash."""


@dataclass(frozen=True)
class LLMReasonerOptions(Checked):
    """Options of the LLM reasoners (see the module docstring); ranges declared beside the fields (:class:`Checked`)."""

    model: str = ""
    """Model name; default with ``local_model``: ``local:<file name>``; for replay: the one in the cache."""
    base_url: str = ""
    """OpenAI-compatible base URL; default ``OPENAI_BASE_URL``."""
    llm_cache: str = ""
    """Path of the SQLite response cache (read and filled; replay reads only)."""
    local_model: str = ""
    """A GGUF file to serve with the embedded llama.cpp server for the run."""
    max_retries: int = field(default=2, metadata={"min": 0})
    """SDK re-sends of a call that timed out or met 408/409/429/5xx (never to a ``local_model`` server)."""
    timeout: float = field(default=0.0, metadata={"min": 0})
    """Seconds per attempt of a decision call; 0 = 60 for an endpoint, 600 for ``local_model``."""
    summary_timeout: float = field(default=0.0, metadata={"min": 0})
    """Seconds per attempt of a summary call (a longer answer); 0 = 3 × ``timeout``."""
    temperature: float = 0.0
    """Sampling temperature."""
    max_tokens: int = field(default=0, metadata={"min": 0})
    """0 = the client's default (400 for ordinary models, no cap for reasoning models)."""
    structured: bool = True
    """Ask for a JSON-schema answer (structured outputs) where the endpoint supports it."""
    model_summary: bool = True
    """The model writes the state summary itself (else Memory's deterministic draft is kept)."""
    of: str = field(default="llm", metadata={"choices": ("llm", "hybrid")})
    """``replay`` only: the reasoner that recorded the cache (``llm`` or ``hybrid``)."""
    local_threads: int = field(default=0, metadata={"min": 0})
    """``local_model`` only: CPU threads of the llama.cpp server; 0 = half the cores."""
    fallback: str = field(default="none", metadata={"choices": FALLBACKS})
    """After Self-Check rejected every retry: ``none`` ends the trial (``self-check-exhausted``), ``rule`` decides."""
    max_calls: int = field(default=500, metadata={"min": 1})
    """Model calls allowed per trial (decisions, retries and summaries); the trial then ends as ``llm-call-limit``."""
    family: str = field(default="auto", metadata={"choices": ("auto", *FAMILY_NAMES)})
    """Model family (:data:`satplanner.llm.client.FAMILIES`): what the model accepts; ``auto`` = from its name."""
    context: int = field(default=8192, metadata={"min": 256})
    """``local_model``: the llama.cpp context size in tokens; the prompt budget is kept below it."""
    prompt_budget: int = field(default=0, metadata={"min": 0})
    """Most prompt tokens per request (trimmed below it); 0 = ``context`` minus the answer cap for a local model,
    else 32,000."""
    prefix_cache: bool = True
    """``local_model``: reuse llama.cpp's KV cache of the repeated prompt prefix (the system prompt)."""
    price_in: float = field(default=0.0, metadata={"min": 0})
    """USD per million prompt tokens, for the cost figure (given by you, never fetched); 0 = no cost figure."""
    price_out: float = field(default=0.0, metadata={"min": 0})
    """USD per million completion tokens (reasoning tokens are billed as completion tokens)."""
    grammar: str = field(default="turn", metadata={"choices": GRAMMARS})
    """The answer's JSON schema: ``turn`` (built for each turn: moves only to the free neighbours not rejected
    yet, window and claims to their legal values), ``static`` (one schema for every turn) or ``off`` (none)."""
    mode: str = field(default="free", metadata={"choices": MODES})
    """``free``: the model writes the whole decision (the paper); ``choice``: it picks one of a few candidate
    routes by label, and ``rule`` keeps the window (exploration) and, for ``hybrid``, the fast steps."""
    moves_as: str = field(default="cells", metadata={"choices": MOVE_FORMS})
    """How the free answer writes its moves: ``cells`` (``[x, y]``) or ``directions`` (``"NE"``)."""
    prompt: str = field(default="full", metadata={"choices": PROMPTS})
    """``full``: the Prompt Manager's whole observation; ``short``: no drawing, no local memories, the last
    three turns and the obstacles within 12 moves (a local model's latency grows with the prompt)."""
    choices: int = field(default=3, metadata={"min": 2, "max": 6})
    """``mode=choice``: most candidate routes offered (each with a different first move)."""
    totals: bool = True
    """``mode=choice``: say how many moves each candidate is longer than the shortest (no arithmetic left)."""
    retry_temperature: float = field(default=0.0, metadata={"min": 0.0, "max": 2.0})
    """Sampling temperature of a retry (attempt 2 on; seed = the attempt); 0 = ``temperature``."""
