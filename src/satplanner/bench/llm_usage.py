"""What an LLM row of a table cost and who decided it, from the stored trials' details.

A success rate alone does not say whether the model planned: with ``fallback=rule`` a model
whose every answer was rejected still "succeeds" on ``rule``'s moves. For each LLM row this
computes, over its stored trials, the share of executed decisions per source (model's first
answer, model after feedback, ``hybrid``'s fast ``rule`` turns, ``rule`` fallback), model calls,
prompt / completion / reasoning tokens and re-sends per trial, the median and 95th-percentile
latency over all calls, the reasoner's wall time per trial, and the cost per trial — from the
prices stored with the trials or from the prices given to ``satplanner table`` (USD per million
tokens; never fetched).
"""

from __future__ import annotations

import statistics
from dataclasses import asdict, dataclass
from typing import Any

from satplanner.agent.attribution import SOURCES

SOURCE_WORDS = {
    "model_first": "model",
    "model_feedback": "model after feedback",
    "rule_fast": "rule fast turns",
    "rule_fallback": "rule fallback",
    "deterministic": "deterministic",
}


@dataclass(frozen=True)
class LLMUsage:
    """One LLM row's attribution and usage (means are per stored trial)."""

    trials: int
    decision_shares: dict[str, float]
    """Share of all executed decisions of the row, per source."""
    calls: float
    prompt_tokens: float
    completion_tokens: float
    reasoning_tokens: float
    resends: float
    latency_median_s: float | None
    latency_p95_s: float | None
    wall_s: float
    cost_usd: float | None
    """Mean cost per trial; None without prices."""

    @property
    def fallback_share(self) -> float:
        return self.decision_shares.get("rule_fallback", 0.0)

    def decided(self) -> str:
        """``model 62%, rule fallback 38%`` (sources with a share, largest first)."""
        parts = sorted(((v, k) for k, v in self.decision_shares.items() if v > 0), reverse=True)
        return ", ".join(f"{SOURCE_WORDS[k]} {100 * v:.0f}%" for v, k in parts) or "no decision"

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def llm_usage(details: list[dict[str, Any]], price_in: float = 0.0, price_out: float = 0.0) -> LLMUsage | None:
    """The usage of a row from its trials' ``details`` (None when no trial called a model)."""
    stats = [d.get("reasoner_stats") or {} for d in details]
    if not any("calls" in s for s in stats):
        return None
    from satplanner.llm.reasoners import percentile  # the LLM client only for rows that called a model

    n = len(details)
    decisions = dict.fromkeys(SOURCES, 0)
    for d in details:
        for source, count in ((d.get("attribution") or {}).get("decisions") or {}).items():
            decisions[source] = decisions.get(source, 0) + int(count)
    total = sum(decisions.values())
    latencies = sorted(x for s in stats for x in s.get("call_latencies_s") or [])

    def mean(key: str) -> float:
        return sum(float(s.get(key) or 0) for s in stats) / n

    if price_in > 0 or price_out > 0:
        cost: float | None = (mean("prompt_tokens") * price_in + mean("completion_tokens") * price_out) / 1e6
    else:
        stored = [s.get("cost_usd") for s in stats]
        cost = sum(float(c) for c in stored if c is not None) / n if any(c is not None for c in stored) else None
    return LLMUsage(
        trials=n,
        decision_shares={k: v / total for k, v in decisions.items() if v} if total else {},
        calls=mean("calls"),
        prompt_tokens=mean("prompt_tokens"),
        completion_tokens=mean("completion_tokens"),
        reasoning_tokens=mean("reasoning_tokens"),
        resends=mean("retries"),
        latency_median_s=statistics.median(latencies) if latencies else None,
        latency_p95_s=percentile(latencies, 95),
        wall_s=mean("wall_s"),
        cost_usd=cost,
    )


def usage_headers() -> list[str]:
    """Column headers of the LLM usage table."""
    return [
        "Decided by (share of decisions)",
        "Calls/trial",
        "Prompt tok/trial",
        "Completion tok/trial",
        "Reasoning tok/trial",
        "Re-sends/trial",
        "Latency p50 / p95 s",
        "LLM s/trial",
        "Cost/trial (USD)",
    ]


def usage_cells(u: LLMUsage) -> list[str]:
    """The LLM usage table's cells of one row."""

    def s(x: float | None) -> str:
        return "/" if x is None else f"{x:.2f}"

    return [
        u.decided(),
        f"{u.calls:.1f}",
        f"{u.prompt_tokens:,.0f}",
        f"{u.completion_tokens:,.0f}",
        f"{u.reasoning_tokens:,.0f}",
        f"{u.resends:.2f}",
        f"{s(u.latency_median_s)} / {s(u.latency_p95_s)}",
        f"{u.wall_s:.2f}",
        "— (no prices)" if u.cost_usd is None else f"{u.cost_usd:.4f}",
    ]
