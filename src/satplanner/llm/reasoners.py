"""The LLM reasoners: ``llm``, ``hybrid`` (fast and slow thinking) and ``replay``.

* ``llm`` — every turn's decision comes from the model (paper, Section IV): the Prompt
  Manager compiles the turn into o = o_system + o_memory + o_sensor, the model answers in
  JSON, the answer is parsed into a :class:`~satplanner.agent.reasoner.Decision`. An answer
  that cannot be read raises :class:`~satplanner.agent.reasoner.ReasonerError` with
  ``check="parse"``, which Self-Check records as a rejected proposal and feeds back to
  the model with the reason, like any other failed check. After the configured number of
  turns the model writes the seven-field state summary itself (:meth:`LLMReasoner.summarize`).
* ``hybrid`` — the paper's "fast and slow thinking" taken literally, against the real-time
  limitation its conclusion names: the embedded ``rule`` reasoner decides window-1 moves in
  open space that bring the robot closer to the goal ("fast"); the model is asked only when
  the window must expand, at a frontier decision, when something new got in the way and
  ``rule`` would detour or back off (no confident choice), and when an earlier model answer
  of the turn was rejected ("slow").
* ``mode=choice`` (either reasoner) — at a decision that moves, the model picks one of a few
  candidate routes by label instead of writing the move (:mod:`satplanner.llm.choice`); the
  window stays ``rule``'s (and, for ``hybrid``, the fast steps).
* ``replay`` — answers only from a response cache recorded by ``llm`` or ``hybrid``
  (``of=hybrid`` for the latter), sending nothing; a request the cache does not hold ends
  the trial with ``replay-miss`` and names the turn.

An endpoint that stays down ends the trial with the failure reason ``llm-unavailable`` (the
cause is logged as a warning); one that refuses the request (bad model name or key) with
``llm-refused: <the server's message>``.

Every decision request carries the answer's JSON schema built for its turn (``grammar=turn``,
:mod:`satplanner.llm.grammar`): moves only to free neighbours not rejected yet. No request of a turn
repeats an earlier one: a retry names its attempt and the moves already rejected (and, with
``retry_temperature``, samples warmer with the attempt as seed); a repeat would be counted in the
trial's ``identical_requests`` all the same.

Options: :class:`~satplanner.llm.options.LLMReasonerOptions`.
"""

from __future__ import annotations

import dataclasses
import logging
import statistics
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

from satplanner.agent.knowledge import known_obstacles
from satplanner.agent.memory import DecisionPoint, Hypothesis, ObstaclePattern, StateSummary
from satplanner.agent.reasoner import (
    Decision,
    ObstacleClaim,
    Reasoner,
    ReasonerError,
    ReasonerUnavailable,
    SummaryRequest,
    TurnInput,
)
from satplanner.agent.rule import RuleReasoner, chosen_side
from satplanner.agent.selfcheck import PARSE
from satplanner.agent.window import DISC, WindowRequest
from satplanner.errors import InputError
from satplanner.failure import FailureKind
from satplanner.llm.cache import ReplayMissError, ResponseCache
from satplanner.llm.choice import Candidate, candidate_routes, choice_schema, labelled, parse_choice, record
from satplanner.llm.client import ChatReply, ClientOptions, LLMClient, LLMRequestError, LLMUnavailableError, api_key
from satplanner.llm.grammar import decision_schema
from satplanner.llm.local_server import LocalModelServer, acquire_server, release_server
from satplanner.llm.options import UNKEYED, LLMReasonerOptions
from satplanner.llm.parsing import (
    SUMMARY_SCHEMA,
    Answer,
    ParseFailure,
    parse_cell,
    parse_decision,
    parse_summary,
)
from satplanner.llm.prompt_manager import (
    PROMPT_VERSION,
    Prompt,
    PromptBudget,
    choice_prompt,
    decision_prompt,
    estimate_tokens,
    summary_prompt,
    summary_template_text,
)
from satplanner.sim.sensors import UNKNOWN
from satplanner.world.hexgrid import Offset, distance, neighbor

log = logging.getLogger("satplanner.llm")


@dataclass
class _Stats:
    """Per-trial figures of the LLM side (``end_trial`` returns them)."""

    calls: int = 0
    """Requests answered (network or cache)."""
    cached: int = 0
    parse_failures: int = 0
    prompt_tokens: int = 0
    completion_tokens: int = 0
    reasoning_tokens: int = 0
    prompt_chars: int = 0
    latency_s: float = 0.0
    retries: int = 0
    structured: int = 0
    summaries: int = 0
    summary_failures: int = 0
    llm_turns: int = 0
    """Decision requests sent to the model (including Self-Check retries)."""
    rule_turns: int = 0
    """``hybrid`` only: turns decided by ``rule`` without asking the model."""
    prompt_s: float = 0.0
    """Time spent compiling prompts (the Prompt Manager's overhead)."""
    call_latencies_s: list[float] = field(default_factory=list)
    """Each call's latency (for the median and the 95th percentile)."""
    model_latencies_s: list[float] = field(default_factory=list)
    """Each call's model latency: as ``call_latencies_s``, but a cache hit counts the recorded call's."""
    trimmed: int = 0
    """Prompts trimmed to fit the token budget (least useful parts first)."""
    identical_requests: int = 0
    """Decision requests identical to an earlier one of the same turn (a retry that asks nothing new): 0."""
    choices: int = 0
    """``mode=choice``: choice requests answered with a readable label."""
    choice_agrees: int = 0
    """... of which chose the candidate whose first move is ``rule``'s."""
    choice_offered: int = 0
    """... of which offered ``rule``'s move among the candidates."""
    chosen_at: list[int] = field(default_factory=lambda: [0] * 6)
    """How often the label at each position (A, B, ...) was chosen (position bias)."""
    first_expected: float = 0.0
    """Σ 1 / candidates offered: how often position A would be chosen by a model with no position preference."""

    def add(self, prompt: Prompt, reply: ChatReply) -> None:
        self.calls += 1
        self.call_latencies_s.append(round(reply.latency_s, 4))
        self.model_latencies_s.append(round(reply.model_latency_s, 4))
        self.trimmed += prompt.trimmed > 0
        self.cached += reply.cached
        self.prompt_tokens += reply.prompt_tokens or 0
        self.completion_tokens += reply.completion_tokens or 0
        self.reasoning_tokens += reply.reasoning_tokens or 0
        self.prompt_chars += len(prompt.text)
        self.latency_s += reply.latency_s
        self.retries += reply.retries
        self.structured += reply.structured


@dataclass
class _Trial:
    """The per-trial state of a reasoner (one per thread: LLM trials may run in parallel threads)."""

    label: str
    """Names the trial in errors (``trial (3, 4)->(20, 17) on 32x32``)."""
    start: Offset
    map_size: tuple[int, int]
    rule: RuleReasoner | None
    """``hybrid`` (and its replay): the private ``rule`` reasoner that takes the fast steps."""
    started: float = field(default_factory=time.perf_counter)
    stats: _Stats = field(default_factory=_Stats)
    turns_summarized: int = 0
    """``stats.llm_turns`` at the last model-written summary."""
    max_window: int = 6
    window_fixed: bool = False
    """The agent's window bound and AOW switch, as the last decision turn gave them (the summary prompt states them)."""
    seen: set[Offset] = field(default_factory=set)
    """``mode=choice``: every cell a window has shown seen (free or blocked), for the candidates' unseen counts."""
    requests: tuple[int, set[str]] = (-1, set())
    """The turn being decided and the keys of its requests so far (for ``identical_requests``)."""


class LLMReasoner(Reasoner):
    """``llm``: every decision from the model (see the module docstring)."""

    name: ClassVar[str] = "llm"
    is_llm: ClassVar[bool] = True
    unkeyed_options: ClassVar[frozenset[str]] = UNKEYED
    prompt_version: ClassVar[str] = PROMPT_VERSION
    Options: ClassVar[type] = LLMReasonerOptions
    hybrid: ClassVar[bool] = False
    replay: ClassVar[bool] = False

    def __init__(self, **options: Any) -> None:
        super().__init__(**options)
        o: LLMReasonerOptions = self.options
        if self.replay and not o.llm_cache:
            raise InputError("the replay reasoner needs a recorded cache: replay(llm_cache=PATH)")
        if not (o.model or o.local_model or self.replay):
            raise InputError(
                f"reasoner {self.name!r} needs a model: {self.name}(model=NAME) or {self.name}(local_model=FILE.gguf)"
            )
        if o.local_model and not Path(o.local_model).is_file():
            raise InputError(f"reasoner option local_model={o.local_model}: no such file")
        self._client: LLMClient | None = None
        self._server: LocalModelServer | None = None
        self._lock = threading.Lock()
        self._local = threading.local()

    @property
    def fallback_reasoner(self) -> str | None:
        """``fallback=rule``: ``rule`` decides after rejected retries; ``fallback=none`` (default): the trial fails."""
        return None if self.options.fallback == "none" else self.options.fallback

    def _takes_fast_steps(self) -> bool:
        """``hybrid``, or the replay of a ``hybrid`` recording: ``rule`` takes the fast steps."""
        return self.hybrid or (self.replay and self.options.of == "hybrid")

    def _uses_rule(self) -> bool:
        return self._takes_fast_steps() or self.options.mode == "choice"

    # --- lifecycle -------------------------------------------------------------------------------

    def begin_trial(self, start: Offset, goal: Offset, map_size: tuple[int, int]) -> None:
        rule = RuleReasoner() if self._uses_rule() else None
        if rule is not None:
            rule.begin_trial(start, goal, map_size)
        self._local.trial = _Trial(f"trial {start}->{goal} on {map_size[0]}x{map_size[1]}", start, map_size, rule)
        self.client()

    @property
    def _t(self) -> _Trial:
        """This thread's trial (the benchmark runs LLM trials in threads that share one reasoner)."""
        trial: _Trial | None = getattr(self._local, "trial", None)
        if trial is None:
            raise RuntimeError("begin_trial() was not called in this thread")
        return trial

    @property
    def stats(self) -> _Stats:
        """This thread's current trial's figures."""
        return self._t.stats

    def check_ready(self) -> None:
        """A remote endpoint needs ``OPENAI_API_KEY``; replay and a local model do not."""
        o = self.options
        if not (self.replay or o.local_model):
            api_key(ClientOptions(model=o.model, base_url=o.base_url or None).resolved_base_url())

    def client(self) -> LLMClient:
        """The client, created on first use (starting the local model server if one is configured)."""
        with self._lock:
            return self._client or self._make_client()

    def _make_client(self) -> LLMClient:
        o = self.options
        model, base_url = o.model, o.base_url or None
        if o.local_model:
            self._server = acquire_server(o.local_model, n_ctx=o.context, threads=o.local_threads or None)
            model, base_url = model or self._server.model_name, self._server.base_url
        cache = ResponseCache(o.llm_cache, read_only=self.replay) if o.llm_cache else None
        if self.replay and not model and cache is not None:
            model = _only_model(cache)
        options = ClientOptions(
            model=model,
            base_url=base_url,
            max_retries=o.max_retries,
            timeout_s=o.timeout or (600.0 if o.local_model else 60.0),
            summary_timeout_s=o.summary_timeout or None,
            local=bool(o.local_model),
            prefix_cache=o.prefix_cache if o.local_model else None,
            temperature=o.temperature,
            max_tokens=o.max_tokens or None,
            structured=o.structured,
            family=o.family,
        )
        self._client = LLMClient(options, cache=cache, replay=self.replay)
        return self._client

    def end_trial(self) -> dict[str, Any]:
        s = self.stats
        rule = self._t.rule
        latencies = s.call_latencies_s
        out: dict[str, Any] = {
            "model": self._client.options.model if self._client else self.options.model,
            "prompt_version": PROMPT_VERSION,
            **dataclasses.asdict(s),
            "latency_median_s": statistics.median(latencies) if latencies else None,
            "latency_p95_s": percentile(latencies, 95),
            "wall_s": time.perf_counter() - self._t.started,
            "cost_usd": cost_usd(s.prompt_tokens, s.completion_tokens, self.options.price_in, self.options.price_out),
        }
        if rule is not None:
            out["rule"] = rule.end_trial()
        return out

    def close(self) -> None:
        """Close the client and stop the local model server (idempotent)."""
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._server is not None:
            release_server(self._server)
            self._server = None

    # --- decisions -------------------------------------------------------------------------------

    def decide(self, turn: TurnInput) -> Decision:
        rule = self._t.rule
        if self.options.mode == "choice" and rule is not None:
            return self._choose(turn, rule)
        if rule is not None and turn.attempt == 1:
            replans = rule.replans
            fast = rule.decide(turn)
            if is_fast(turn, fast, replanned=rule.replans != replans):
                return self._delegate(fast, "fast turn")
        return self._ask_model(turn)

    def _delegate(self, decision: Decision, why: str) -> Decision:
        """``rule``'s decision, taken without asking the model (labelled so, and counted)."""
        self.stats.rule_turns += 1
        return dataclasses.replace(decision, rationale=f"[rule, {why}] {decision.rationale}", delegated=True)

    def _ask_model(self, turn: TurnInput) -> Decision:
        o: LLMReasonerOptions = self.options
        t0 = time.perf_counter()
        self._t.max_window, self._t.window_fixed = turn.max_window, turn.window_fixed
        prompt = decision_prompt(turn, self.budget(), short=o.prompt == "short", moves_as=o.moves_as)
        schema = decision_schema(turn, o.grammar, o.moves_as)
        self.stats.prompt_s += time.perf_counter() - t0
        self.stats.llm_turns += 1
        label = f"{self._t.label} turn {turn.turn} attempt {turn.attempt}"
        reply = self._send(prompt, schema, label, sampling=self._sampling(turn))
        self._count_repeat(turn, reply)
        answer = parse_decision(reply.content)
        record = _record(prompt, reply)
        if isinstance(answer, ParseFailure):
            self.stats.parse_failures += 1
            start = reply.content.strip()[:160]
            cut = " (cut off at the token limit: answer shorter)" if reply.finish_reason == "length" else ""
            raise ReasonerError(
                f"the answer could not be read: {answer.reason}{cut}; it began {start!r}",
                check=PARSE,
                extra={"llm": {**record, "parse_failure": answer.reason}},
            )
        return to_decision(answer, turn, extra={"llm": {**record, "parsed": _answer_dict(answer)}})

    def _sampling(self, turn: TurnInput) -> dict[str, Any] | None:
        """A retry's sampling (``retry_temperature``, seed = the attempt); None: the options'."""
        if turn.attempt > 1 and self.options.retry_temperature > 0:
            return {"temperature": self.options.retry_temperature, "seed": turn.attempt}
        return None

    def _count_repeat(self, turn: TurnInput, reply: ChatReply) -> None:
        """Count a request identical to an earlier one of the same turn (by its cache key)."""
        t = self._t
        if t.requests[0] != turn.turn:
            t.requests = (turn.turn, set())
        if reply.key in t.requests[1]:
            self.stats.identical_requests += 1
        t.requests[1].add(reply.key)

    # --- the choice mode -------------------------------------------------------------------------

    def _choose(self, turn: TurnInput, rule: RuleReasoner) -> Decision:
        """``mode=choice``: ``rule`` keeps the window (and hybrid's fast steps); the model picks the route."""
        t, o = self._t, self.options
        t.seen.update(c for c, st in zip(turn.window.cells, turn.window.states, strict=True) if st != UNKNOWN)
        replans = rule.replans
        proposal = rule.decide(turn)
        if not proposal.moves:
            return self._delegate(proposal, "window")
        if self._takes_fast_steps() and turn.attempt == 1 and is_fast(turn, proposal, rule.replans != replans):
            return self._delegate(proposal, "fast turn")
        routes = candidate_routes(turn, known_obstacles(turn), t.seen, o.choices, keep=proposal.moves[0])
        if len(routes) < 2:
            return self._delegate(proposal, "one route")
        candidates = labelled(routes, f"{t.label}|{turn.turn}|{turn.attempt}|{turn.position}")
        return self._ask_choice(turn, candidates, proposal)

    def _ask_choice(self, turn: TurnInput, candidates: list[Candidate], proposal: Decision) -> Decision:
        """Ask the model to pick one of ``candidates``; ``proposal`` is ``rule``'s decision (its window is kept)."""
        t0 = time.perf_counter()
        prompt = choice_prompt(turn, candidates, self.options.totals)
        labels = [c.label for c in candidates]
        schema = choice_schema(labels) if self.options.grammar != "off" else None
        self.stats.prompt_s += time.perf_counter() - t0
        self.stats.llm_turns += 1
        label = f"{self._t.label} turn {turn.turn} attempt {turn.attempt} (choice)"
        reply = self._send(prompt, schema, label, sampling=self._sampling(turn))
        self._count_repeat(turn, reply)
        chosen = parse_choice(reply.content, labels)
        rec = record(candidates, chosen if isinstance(chosen, str) else None, proposal.moves[0])
        offered = [{"label": c.label, "first": list(c.first), "moves": c.moves, "unseen": c.unseen} for c in candidates]
        extra = {**_record(prompt, reply), "choice": rec.to_dict(), "offered": offered}
        if isinstance(chosen, ParseFailure):
            self.stats.parse_failures += 1
            raise ReasonerError(f"the answer could not be read: {chosen.reason}", check=PARSE, extra={"llm": extra})
        s = self.stats
        s.choices += 1
        s.choice_offered += rec.rule_at is not None
        s.choice_agrees += rec.chosen == rec.rule_at
        s.chosen_at[rec.chosen or 0] += 1
        s.first_expected += 1 / rec.offered
        pick = candidates[labels.index(chosen)]
        frontier = turn.window.frontier
        return Decision(
            moves=(pick.first,),
            window=proposal.window,
            rationale=f"model chose route {chosen} of {len(candidates)}: {pick.direction} first, {pick.moves} moves",
            claims=(ObstacleClaim(pick.first, False),),
            side=None if frontier is None else chosen_side(frontier, list(pick.path)),
            extra={"llm": extra},
        )

    def budget(self) -> PromptBudget:
        """The prompt's token budget: ``prompt_budget``, or the local context minus the answer cap, else 32,000.

        Counted with the local server's tokenizer when the estimate comes near the budget.
        """
        o = self.options
        client = self.client()
        if o.prompt_budget > 0:
            tokens = o.prompt_budget
        elif o.local_model:
            tokens = o.context - (client.answer_cap() or 0) - 64
        else:
            tokens = 32_000
        server = self._server
        if server is None:
            return PromptBudget(tokens)

        def count(text: str) -> int:
            estimate = estimate_tokens(text)
            exact = None if estimate <= 0.8 * tokens else server.count_tokens(text)
            return estimate if exact is None else exact

        return PromptBudget(tokens, count)

    def _send(
        self,
        prompt: Prompt,
        schema: dict[str, Any] | None,
        label: str,
        kind: str = "decision",
        sampling: dict[str, Any] | None = None,
    ) -> ChatReply:
        """One request; endpoint failures become :class:`ReasonerUnavailable` (the trial ends with the reason).

        The trial's calls are bounded (``max_calls``): past it the trial ends as ``llm-call-limit``.
        """
        if self.stats.calls >= self.options.max_calls:
            raise ReasonerUnavailable(
                FailureKind.LLM_CALL_LIMIT,
                reason=f"llm-call-limit: {self.options.max_calls} model calls in this trial (option max_calls)",
            )
        try:
            reply = self.client().chat(prompt.messages(), schema, label, kind, sampling)
        except LLMUnavailableError as exc:
            log.warning("%s: %s", label, exc)  # the failure reason stays the bare 'llm-unavailable'
            raise ReasonerUnavailable(FailureKind.LLM_UNAVAILABLE, str(exc)) from None
        except LLMRequestError as exc:
            raise ReasonerUnavailable(FailureKind.LLM_REFUSED, reason=f"llm-refused: {exc}") from None
        except ReplayMissError as exc:
            raise ReasonerUnavailable(FailureKind.REPLAY_MISS, reason=f"replay-miss: {exc}") from None
        self.stats.add(prompt, reply)
        return reply

    # --- the model-side memory -------------------------------------------------------------------

    def summarize(self, request: SummaryRequest) -> StateSummary:
        """The model writes the seven-field summary; its facts are checked against Memory's draft.

        Cells the model lists as obstacles but was never shown blocked are dropped and the
        obstacles it forgot are kept (Memory cannot be made to invent or erase an obstacle,
        just as Self-Check verifies a decision's claims); position, destination and path
        history are facts and stay as recorded. The model's own words — its verified
        patterns, its hypotheses and its key decision points — are added to the summary.
        An unreadable or failed summary keeps the draft, and so does a ``hybrid`` trial in
        which the model was not asked anything since the last summary.
        """
        t = self._t
        if self.options.mode == "choice":
            return request.draft  # a choice prompt shows no memory: the model's summary would never be read
        if not self.options.model_summary or t.stats.llm_turns == t.turns_summarized:
            return request.draft  # hybrid: the model was not asked since the last summary, nothing of its own to add
        t.turns_summarized = t.stats.llm_turns
        prompt = summary_prompt(request, t.start, t.map_size, 1 if t.window_fixed else t.max_window)
        try:
            reply = self._send(prompt, SUMMARY_SCHEMA, f"{t.label} summary after turn {request.turn}", "summary")
        except ReasonerUnavailable:
            self.stats.summary_failures += 1
            return request.draft  # the next decision request reports the outage
        self.stats.summaries += 1
        parsed = parse_summary(reply.content)
        if isinstance(parsed, ParseFailure):
            self.stats.summary_failures += 1
            return request.draft
        return merge_summary(request, parsed.fields, author=self.recorded_as)

    @property
    def recorded_as(self) -> str:
        """The name that appears in prompts: a replay must send exactly what the recording sent."""
        return self.options.of if self.replay else self.name


class HybridReasoner(LLMReasoner):
    """``hybrid``: ``rule`` for fast window-1 steps, the model for the slow decisions."""

    name: ClassVar[str] = "hybrid"
    hybrid: ClassVar[bool] = True


class ReplayReasoner(LLMReasoner):
    """``replay``: answers only from the response cache (option ``llm_cache``); nothing is sent."""

    name: ClassVar[str] = "replay"
    replay: ClassVar[bool] = True


# --- helpers ------------------------------------------------------------------------------------------


def is_fast(turn: TurnInput, decision: Decision, replanned: bool) -> bool:
    """True for ``rule``'s confident open-space steps, which ``hybrid`` takes without asking the model.

    Confident: one move, a size-1 disc window before and after, no side choice and no
    declaration, and the move either brings the robot closer to the goal or continues the
    plan ``rule`` already had (``replanned`` is False: nothing new got in its way).
    """
    return (
        turn.window.mode == DISC
        and turn.window.size == 1
        and decision.window.mode == DISC
        and decision.window.size == 1
        and decision.unreachable is None
        and decision.side is None
        and len(decision.moves) == 1
        and (not replanned or distance(decision.moves[0], turn.goal) < distance(turn.position, turn.goal))
    )


def to_decision(answer: Answer, turn: TurnInput, extra: dict[str, Any]) -> Decision:
    """The agent's :class:`Decision` for a parsed answer (directions resolved to cells; no legality check)."""
    moves: list[Offset] = []
    prev = turn.position
    for m in answer.moves:
        target = neighbor(prev, m) if isinstance(m, int) else m
        moves.append(target)
        prev = target
    reason = f"model: {answer.rationale[:80]}"
    if answer.window is None:
        w = turn.window
        contact = w.frontier.contact if w.frontier is not None else None
        request = WindowRequest(w.size, w.mode, contact, reason=reason)
    else:
        a = answer.window
        request = WindowRequest(a.size, a.mode, a.contact, a.side, reason)
    return Decision(
        moves=tuple(moves),
        window=request,
        rationale=answer.rationale,
        claims=tuple(ObstacleClaim(c, True) for c in answer.obstacles),
        unreachable=answer.unreachable,
        side=answer.side,
        extra=extra,
    )


def merge_summary(request: SummaryRequest, fields: dict[str, Any], author: str) -> StateSummary:
    """The model's summary with its factual fields checked against Memory's draft (see ``summarize``)."""
    draft = request.draft
    patterns = list(draft.verified_patterns)
    hypotheses = list(draft.hypotheses)
    text = _own_words(fields.get("verified_patterns"))
    if text:
        patterns.append(ObstaclePattern((), (), f"model: {text}"))
    text = _own_words(fields.get("hypotheses"))
    if text:
        hypotheses.append(Hypothesis((), f"model: {text}"))
    points = list(draft.key_decision_points)
    raw_points = fields.get("key_decision_points")
    for raw in raw_points[:4] if isinstance(raw_points, list) else []:
        c = parse_cell(raw)
        if c is not None:
            points.append(DecisionPoint(request.turn, c, "model", "marked as a key decision point by the model"))
    return dataclasses.replace(
        draft,
        verified_patterns=tuple(patterns),
        hypotheses=tuple(hypotheses),
        key_decision_points=tuple(points),
        author=author,
    )


def _own_words(value: Any) -> str:
    """The model's text, or '' when it is empty or the summary request's own wording (never stored as a fact)."""
    text = str(value or "").strip()
    if len(text) < 3 or text.lower().strip(" .;:") in summary_template_text():
        return ""
    return text[:200]


def _record(prompt: Prompt, reply: ChatReply) -> dict[str, Any]:
    """The trace fields of one model call (no secret: the prompt and the redacted answer)."""
    return {
        "prompt_version": PROMPT_VERSION,
        "prompt": prompt.text,
        "answer": reply.content,
        "reasoning": reply.reasoning,
        "latency_s": round(reply.latency_s, 6),
        "prompt_tokens": reply.prompt_tokens,
        "completion_tokens": reply.completion_tokens,
        "reasoning_tokens": reply.reasoning_tokens,
        "retries": reply.retries,
        "structured": reply.structured,
        "cached": reply.cached,
        "request": reply.key[:16],
    }


def _answer_dict(answer: Answer) -> dict[str, Any]:
    return {
        "moves": [list(m) if isinstance(m, tuple) else m for m in answer.moves],
        "window": None if answer.window is None else dataclasses.asdict(answer.window),
        "side": answer.side,
        "obstacles": [list(c) for c in answer.obstacles],
        "unreachable": answer.unreachable,
    }


def percentile(values: list[float], q: float) -> float | None:
    """The ``q``-th percentile (linear interpolation, like numpy's default); None for no values."""
    if not values:
        return None
    ordered = sorted(values)
    rank = (len(ordered) - 1) * q / 100
    low = int(rank)
    high = min(low + 1, len(ordered) - 1)
    return ordered[low] + (ordered[high] - ordered[low]) * (rank - low)


def cost_usd(prompt_tokens: int, completion_tokens: int, price_in: float, price_out: float) -> float | None:
    """Cost in USD at the given prices per million tokens (None when no price was given)."""
    if price_in <= 0 and price_out <= 0:
        return None
    return (prompt_tokens * price_in + completion_tokens * price_out) / 1e6


def _only_model(cache: ResponseCache) -> str:
    """The model a replay cache was recorded with (there must be exactly one, else the option ``model`` is needed)."""
    models = cache.recorded_models()
    if len(models) != 1:
        raise InputError(
            f"the cache {cache.path} holds answers of {len(models)} models ({', '.join(models) or 'none'}): "
            "name one with replay(model=NAME)"
        )
    return models[0]
