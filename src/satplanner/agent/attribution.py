"""Decision attribution: who decided each executed decision of a trial — the model or ``rule``.

An LLM reasoner's trial mixes up to four sources, and a result that only names the
configured reasoner hides which one decided (a model whose every answer Self-Check
rejects would still "succeed" on ``rule``'s fallback moves). Each executed decision is
therefore tagged with one source:

* ``model_first`` — the model's first answer of the turn, accepted by Self-Check;
* ``model_feedback`` — the model's answer after Self-Check's feedback (attempt n > 1; the
  attempt numbers are counted too);
* ``rule_fast`` — ``hybrid``'s fast turns, decided by its embedded ``rule`` without asking the model;
* ``rule_fallback`` — ``rule`` after every answer of the turn was rejected (``fallback=rule``);
* ``deterministic`` — a reasoner that is not a model (``rule`` itself) decided.

:class:`Attribution` counts decisions and executed moves per source and says in one word
what decided the trial (``model``, ``rule`` or ``model+rule``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

MODEL_FIRST = "model_first"
MODEL_FEEDBACK = "model_feedback"
RULE_FAST = "rule_fast"
RULE_FALLBACK = "rule_fallback"
DETERMINISTIC = "deterministic"
SOURCES = (MODEL_FIRST, MODEL_FEEDBACK, RULE_FAST, RULE_FALLBACK, DETERMINISTIC)
MODEL_SOURCES = frozenset({MODEL_FIRST, MODEL_FEEDBACK})


def source_of(is_llm: bool, delegated: bool, attempt: int, fell_back: bool) -> str:
    """The source of an accepted decision: from the fallback, a hybrid fast turn, or the reasoner's attempt n."""
    if fell_back:
        return RULE_FALLBACK
    if delegated:
        return RULE_FAST
    if not is_llm:
        return DETERMINISTIC
    return MODEL_FIRST if attempt <= 1 else MODEL_FEEDBACK


@dataclass
class Attribution:
    """Executed decisions and moves per source, for one trial."""

    decisions: dict[str, int] = field(default_factory=lambda: dict.fromkeys(SOURCES, 0))
    moves: dict[str, int] = field(default_factory=lambda: dict.fromkeys(SOURCES, 0))
    feedback_attempts: dict[str, int] = field(default_factory=dict)
    """``model_feedback`` decisions by the attempt that was accepted (``"2"``, ``"3"``, ...)."""

    def add(self, source: str, attempt: int, moves: int) -> None:
        """Count one executed decision of ``source`` (accepted at ``attempt``) that made ``moves`` moves."""
        self.decisions[source] += 1
        self.moves[source] += moves
        if source == MODEL_FEEDBACK:
            key = str(attempt)
            self.feedback_attempts[key] = self.feedback_attempts.get(key, 0) + 1

    @property
    def model_decisions(self) -> int:
        return sum(self.decisions[s] for s in MODEL_SOURCES)

    def model_share(self) -> float | None:
        """Share of the executed decisions the model made (None when nothing was decided)."""
        total = sum(self.decisions.values())
        return self.model_decisions / total if total else None

    def model_move_share(self) -> float | None:
        """Share of the executed moves the model decided (None when nothing moved)."""
        total = sum(self.moves.values())
        return sum(self.moves[s] for s in MODEL_SOURCES) / total if total else None

    def decided_by(self) -> str:
        """``model`` (every decision), ``rule`` (none by the model), or ``model+rule``; ``none`` before any."""
        total = sum(self.decisions.values())
        if total == 0:
            return "none"
        if self.model_decisions == total:
            return "model"
        return "rule" if self.model_decisions == 0 else "model+rule"

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe counts and shares (``plan --json``, the database, the trace's result)."""
        return {
            "decided_by": self.decided_by(),
            "decisions": dict(self.decisions),
            "moves": dict(self.moves),
            "feedback_attempts": dict(sorted(self.feedback_attempts.items(), key=lambda kv: int(kv[0]))),
            "model_decision_share": self.model_share(),
            "model_move_share": self.model_move_share(),
        }
