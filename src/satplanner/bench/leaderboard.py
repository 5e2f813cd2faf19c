"""The LLM leaderboard (``satplanner experiment llm``): language models against ``rule``, D* Lite, A* and two bounds.

One row per model × reasoner × mode × fallback, on the same trials as the classical rows, so that a model's
row lands between the two *bounds*, served over the same HTTP path as a model (the scripted server of
:mod:`satplanner.testing.llm_server`, through the official SDK, prompts compiled and Self-Checked as usual):

* **oracle** — a model that always answers ``rule``'s choice: the best a model can do in that mode;
* **random** — a model that picks uniformly among the answers the per-turn schema allows.

Columns, per row (means are per trial):

* **success**; **SPL**, success weighted by path length (Anderson et al., 2018): the mean over the trials
  whose goal is reachable of ``S · l / max(p, l)``, ``l`` the shortest path (A* on the full map), ``p`` the
  path driven; **optimal**, the share of those trials solved on a shortest path; **feasible**, the share
  whose driven path is valid (every move to a neighbour, never into an obstacle), reached or not;
  **distance on failure**, the mean hex distance from where a failed trial stopped to its goal;
  **unreachable accuracy**, the share of the trials whose goal is cut off that were declared so;
* the model's part: **model share** of the executed decisions (the rest is ``rule``: fast steps, the window
  in ``choice`` mode, a fallback), **illegal** (topology and obstacle rejections per model answer),
  rejections by check, **identical** requests within a turn, calls, prompt and completion tokens, the model's
  latency (median, p95; a replayed call counts its recorded latency), the model's time and cost per trial;
* ``choice`` mode: **agrees with rule** (the share of choices that took ``rule``'s first move) and the share
  that took label A against the share a position-blind model would (position bias).

Which configuration each row ran is named in its spec: the ``rule`` rows look along their plan (look budget
6 by default), the LLM reasoners do not (their answer format has no field for it), so ``rule(lookahead=0)``
is the row an LLM row compares with on equal terms.
"""

from __future__ import annotations

import itertools
import json
import queue
import re
import statistics
from collections import Counter
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

from satplanner.agent.agent import Agent, AgentConfig
from satplanner.bench.specs import PlannerSpec
from satplanner.failure import FailureKind
from satplanner.llm.reasoners import percentile
from satplanner.sim.grid import on_grid
from satplanner.world.hexgrid import Offset, distance, neighbors
from satplanner.world.hexmap import HexMap
from satplanner.world.scenario import Trial

BASELINES = (
    PlannerSpec.parse("astar"),
    PlannerSpec.parse("dstar-lite"),
    PlannerSpec.parse("satplanner"),
    PlannerSpec.parse("satplanner:reasoner=rule(lookahead=0)"),
)
"""The classical rows: A* on the full map (the shortest paths SPL is measured against), D* Lite, and SATPlanner
with ``rule`` with its look budget and without it (the LLM reasoners' configuration)."""

BOUNDS = ("oracle", "random")
ILLEGAL = ("topology", "obstacle")
"""Self-Check's checks that an illegal move fails."""


@dataclass(frozen=True)
class Outcome:
    """One trial's outcome, as stored or as a bound produced it (what the leaderboard reads)."""

    trial_id: str
    success: bool
    path: list[Offset]
    """The path driven (also on failure)."""
    failure_kind: str | None
    details: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_stored(cls, row: dict[str, Any]) -> Outcome:
        """From :meth:`~satplanner.bench.store.ResultsDB.outcomes`' dict."""
        details = row.get("details") or {}
        driven = row["path"] or details.get("executed_path") or []
        kind = row.get("failure_kind")
        return cls(
            str(row["trial_id"]),
            bool(row["success"]),
            [(int(x), int(y)) for x, y in driven],
            None if kind is None else getattr(kind, "value", str(kind)),
            details,
        )


@dataclass(frozen=True)
class BoardRow:
    """One leaderboard row (see the module docstring for the columns)."""

    label: str
    model: str
    reasoner: str
    mode: str
    fallback: str
    source: str
    """``classical``, ``bound`` (oracle / random, scripted over HTTP) or ``model`` (a stored LLM run)."""
    trials: int
    success: float
    spl: float | None
    optimal: float | None
    feasible: float
    fail_distance: float | None
    unreachable_accuracy: float | None
    model_share: float | None = None
    illegal: float | None = None
    rejections: dict[str, int] = field(default_factory=dict)
    identical: int = 0
    calls: float | None = None
    prompt_tokens: float | None = None
    completion_tokens: float | None = None
    latency_median_s: float | None = None
    latency_p95_s: float | None = None
    model_s: float | None = None
    cost_usd: float | None = None
    agrees_with_rule: float | None = None
    first_label: float | None = None
    first_label_blind: float | None = None
    first_failure_turn: float | None = None
    """Mean turn at which the failed trials ended (an LLM row's first rejected-out turn, with ``fallback=none``)."""

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def shortest_lengths(astar: Sequence[Outcome]) -> dict[str, int | None]:
    """Each trial's shortest path length from A*'s outcomes on the full map (None: the goal is cut off)."""
    return {o.trial_id: len(o.path) - 1 if o.success else None for o in astar}


def feasible(path: list[Offset], trial: Trial) -> bool:
    """True when ``path`` starts at the trial's start and every move goes to a free neighbour on the map."""
    hexmap: HexMap = trial.hexmap
    if not path or path[0] != trial.start:
        return False
    return all(b in neighbors(a) and hexmap.is_free(b) for a, b in itertools.pairwise(path))


def board_row(
    label: str,
    outcomes: Sequence[Outcome],
    trials: dict[str, Trial],
    shortest: dict[str, int | None],
    source: str,
    identity: dict[str, str] | None = None,
) -> BoardRow:
    """The leaderboard row of one configuration's ``outcomes`` on ``trials`` (``identity``: model, reasoner, mode
    and fallback, when the label does not say them)."""
    reach = [o for o in outcomes if shortest.get(o.trial_id) is not None]
    cut = [o for o in outcomes if o.trial_id in shortest and shortest[o.trial_id] is None]
    failed = [o for o in outcomes if not o.success and o.path]

    def spl(o: Outcome) -> float:
        best = shortest[o.trial_id] or 0
        return best / max(len(o.path) - 1, best) if o.success else 0.0

    identity = identity or _identity(label, outcomes)
    row = BoardRow(
        label=label,
        **identity,
        source=source,
        trials=len(outcomes),
        success=_mean([o.success for o in outcomes]) or 0.0,
        spl=_mean([spl(o) for o in reach]),
        optimal=_mean([o.success and len(o.path) - 1 == shortest[o.trial_id] for o in reach]),
        feasible=_mean([feasible(o.path, trials[o.trial_id]) for o in outcomes]) or 0.0,
        fail_distance=_mean([distance(o.path[-1], trials[o.trial_id].goal) for o in failed]),
        unreachable_accuracy=_mean([o.failure_kind == FailureKind.UNREACHABLE.value for o in cut]),
    )
    if not prompted_a_model(outcomes):
        return row
    return _with_model_columns(row, outcomes, [o.details.get("reasoner_stats", {}) for o in outcomes])


def prompted_a_model(outcomes: Sequence[Outcome]) -> bool:
    """True when the trials' reasoner called a model (its stats count calls): a row with the model's columns."""
    return any("calls" in o.details.get("reasoner_stats", {}) for o in outcomes)


def _identity(label: str, outcomes: Sequence[Outcome]) -> dict[str, str]:
    """Model, reasoner, mode and fallback of a row, from its spec label and its trials' details."""
    first = outcomes[0].details if outcomes else {}
    stats = first.get("reasoner_stats", {})
    reasoner = str(first.get("reasoner") or label.split(":")[0])
    if reasoner == "replay":
        reasoner = _option(label, "of") or "llm"
    return {
        "model": str(stats.get("model") or "—"),
        "reasoner": reasoner,
        "mode": _option(label, "mode") or ("free" if "calls" in stats else "—"),
        "fallback": _option(label, "fallback") or ("none" if "calls" in stats else "—"),
    }


def _option(label: str, key: str) -> str | None:
    """``key``'s value in a spec label's reasoner options (``...mode=choice,...`` -> ``choice``)."""
    for part in label.replace("(", ",").replace(")", ",").split(","):
        k, _, v = part.partition("=")
        if k.strip() == key:
            return v.strip()
    return None


def _with_model_columns(row: BoardRow, outcomes: Sequence[Outcome], llm: list[dict[str, Any]]) -> BoardRow:
    """``row`` with the model's columns: decision shares, rejections, calls, tokens, latency, choices."""
    decisions: Counter[str] = Counter()
    checks: Counter[str] = Counter()
    for o in outcomes:
        decisions.update(o.details.get("attribution", {}).get("decisions", {}))
        checks.update(o.details.get("self_check", {}).get("by_check", {}))
    total = sum(decisions.values())
    answers = sum(int(s.get("calls", 0)) - int(s.get("summaries", 0)) for s in llm)  # decision answers received
    latencies = [x for s in llm for x in s.get("model_latencies_s") or s.get("call_latencies_s", [])]
    per_trial = [sum(s.get("model_latencies_s") or s.get("call_latencies_s", [])) for s in llm]
    choices = sum(int(s.get("choices", 0)) for s in llm)
    costs = [s.get("cost_usd") for s in llm]
    failed_turns = [o.details.get("turns") for o in outcomes if not o.success]
    return _replace(
        row,
        model_share=(decisions["model_first"] + decisions["model_feedback"]) / total if total else None,
        illegal=sum(checks[c] for c in ILLEGAL) / answers if answers else None,
        rejections=dict(sorted(checks.items())),
        identical=sum(int(s.get("identical_requests", 0)) for s in llm),
        calls=_mean([s.get("calls", 0) for s in llm]),
        prompt_tokens=_mean([s.get("prompt_tokens", 0) for s in llm]),
        completion_tokens=_mean([s.get("completion_tokens", 0) for s in llm]),
        latency_median_s=statistics.median(latencies) if latencies else None,
        latency_p95_s=percentile(latencies, 95),
        model_s=_mean(per_trial),
        cost_usd=None if any(c is None for c in costs) else _mean(costs),
        agrees_with_rule=sum(int(s.get("choice_agrees", 0)) for s in llm) / choices if choices else None,
        first_label=sum(int((s.get("chosen_at") or [0])[0]) for s in llm) / choices if choices else None,
        first_label_blind=sum(float(s.get("first_expected", 0.0)) for s in llm) / choices if choices else None,
        first_failure_turn=_mean([t for t in failed_turns if isinstance(t, int)]),
    )


def _replace(row: BoardRow, **changes: Any) -> BoardRow:
    return BoardRow(**{**asdict(row), **changes})


def _mean(values: Sequence[float | bool]) -> float | None:
    return sum(float(v) for v in values) / len(values) if values else None


# --- the bounds ---------------------------------------------------------------------------------------


def bound_outcomes(bound: str, reasoner: str, mode: str, trials: Sequence[Trial], seed: int = 0) -> list[Outcome]:
    """The ``oracle`` or ``random`` bound's outcomes for ``reasoner`` (``llm``/``hybrid``) in ``mode`` on ``trials``.

    The reasoner is the real one, talking over HTTP to a scripted server with ``fallback=none``; the oracle's
    server answers ``rule``'s choice, the random one draws among the legal answers (seeded).
    """
    from satplanner.testing.llm_server import FakeLLMServer, queued, rule_oracle, uniform

    answers: queue.Queue[str] = queue.Queue()
    responder = queued(answers) if bound == "oracle" else uniform(seed)
    out: list[Outcome] = []
    with FakeLLMServer(responder) as server:
        options = {"model": bound, "base_url": server.url, "mode": mode, "fallback": "none", "max_retries": "0"}
        if bound == "oracle":
            agent_reasoner = rule_oracle(reasoner, answers, **options)
        else:
            from satplanner.agent.reasoner import make_reasoner

            agent_reasoner = make_reasoner(reasoner, **options)
        agent = Agent(agent_reasoner, None, AgentConfig())
        try:
            for trial in trials:
                run = agent.run(*on_grid(trial.hexmap, trial.start, trial.goal, agent.config.lidar_range))
                kind = None if run.failure_kind is None else run.failure_kind.value
                out.append(Outcome(trial.trial_id, run.success, list(run.path), kind, run.details()))
        finally:
            agent_reasoner.close()
    return out


# --- rendering ----------------------------------------------------------------------------------------


BOARD_HEADERS = (
    "row", "model", "reasoner", "mode", "success", "SPL", "optimal", "feasible", "dist. on failure", "model share",
    "illegal", "identical", "calls", "prompt tok", "latency med / p95 s", "agrees with rule", "label A (blind)",
)  # fmt: skip
"""The leaderboard's columns, as every rendering heads them (:func:`board_cells`)."""


def board_cells(r: BoardRow) -> list[str]:
    """One row's cells under :data:`BOARD_HEADERS`, as text (the label cut by :func:`short_label`)."""
    return [
        short_label(r.label),
        r.model,
        r.reasoner,
        r.mode,
        _pct(r.success),
        _num(r.spl, ".3f"),
        _pct(r.optimal),
        _pct(r.feasible),
        _num(r.fail_distance, ".1f"),
        _pct(r.model_share),
        _pct(r.illegal),
        str(r.identical) if r.calls is not None else "—",
        _num(r.calls, ".1f"),
        _num(r.prompt_tokens, ".0f"),
        "—" if r.latency_median_s is None else f"{r.latency_median_s:.1f} / {r.latency_p95_s or 0:.1f}",
        _pct(r.agrees_with_rule),
        "—" if r.first_label is None else f"{_pct(r.first_label)} ({_pct(r.first_label_blind)})",
    ]


def markdown(rows: Sequence[BoardRow], title: str) -> str:
    """The leaderboard as a Markdown table (the classical and bound rows, then the models)."""
    head = "| " + " | ".join(BOARD_HEADERS) + " |"
    lines = [f"**{title}**", "", head, "|" + "---|" * len(BOARD_HEADERS)]
    for r in rows:
        label, *cells = board_cells(r)
        lines.append("| " + " | ".join([f"`{label}`", *cells]) + " |")
    return "\n".join(lines) + "\n"


def short_label(label: str) -> str:
    """``label`` with every file path cut to its name (a cache's or a model's place on one machine says nothing)."""
    return re.sub(r"(?<==)[^,()]*/([^,()/]+)", r"\1", label)


def _pct(x: float | None) -> str:
    return "—" if x is None else f"{100 * x:.0f}%"


def _num(x: float | None, fmt: str) -> str:
    return "—" if x is None else format(x, fmt)


def to_json(boards: dict[str, list[BoardRow]]) -> str:
    """``{dataset: [row, ...]}`` as JSON."""
    return json.dumps({k: [r.to_dict() for r in v] for k, v in boards.items()}, indent=1)
