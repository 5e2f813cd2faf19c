"""The LLM side's figures for docs/llm.md: calls and tokens per trial, prompt sizes, per-turn overheads.

IMPORTANT: no language model is involved. The ``llm`` and ``hybrid`` reasoners talk over
real HTTP, through the official SDK, to the scripted OpenAI-compatible server of
``src/satplanner/testing/llm_server.py`` whose answers are the embedded ``rule`` reasoner's decisions
(the "rule oracle"). Every prompt is compiled, sent, answered, parsed and Self-Checked
exactly as with a real model, so the LLM path's plumbing, prompt sizes and call counts are
measured end to end — but the decisions, and therefore the paths, are ``rule``'s.

Tokens: the scripted server reports ``ceil(characters / 4)`` (an estimate, labelled
"≈tok"). With ``--tokenizer FILE.gguf`` the prompts of the window-size table are also
counted with that model's real tokenizer (llama.cpp's ``/tokenize``; SmolLM2's BPE is
close to, but not the same as, OpenAI's).

    PYTHONPATH=src python scripts/measure_llm.py [--trials N] [--scen FILES...] [--tokenizer FILE.gguf]
    PYTHONPATH=src python scripts/measure_llm.py --prefix-cache FILE.gguf [--calls N]

Sections: (1) calls, tokens and characters per trial for ``llm`` and ``hybrid``;
(2) prompt size per decision turn at disc windows of size 1, 2 and 3; (3) the Prompt
Manager's and Self-Check's time per turn; (4, alone, with a real model) calls per second
with llama.cpp's prompt-prefix cache on and off, on the same decision prompts.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import queue
import statistics
import time
from pathlib import Path
from typing import Any

from satplanner.agent.agent import Agent, AgentConfig
from satplanner.agent.reasoner import Decision, Reasoner, TurnInput, make_reasoner
from satplanner.agent.selfcheck import verify
from satplanner.agent.window import DISC, WindowRequest
from satplanner.llm.prompt_manager import PROMPT_VERSION, decision_prompt
from satplanner.sim.grid import on_grid
from satplanner.testing.llm_server import FakeLLMServer, queued, rule_oracle
from satplanner.world.dataset import ensure_default_dataset
from satplanner.world.scenario import Trial, load_trials


def trials_of(scen: list[str] | None, limit: int) -> list[Trial]:
    files = [Path(s) for s in scen] if scen else ensure_default_dataset()
    trials = [t for f in files for t in load_trials(f)]
    return trials[:limit] if limit else trials


# --- (1) calls and tokens per trial ------------------------------------------------------------------


def calls_per_trial(trials: list[Trial]) -> dict[str, list[dict[str, Any]]]:
    """Run every trial with ``llm`` and ``hybrid`` against the rule oracle; per-trial statistics."""
    os.environ.setdefault("OPENAI_API_KEY", "sk-measure-not-a-real-key")
    rule = Agent(make_reasoner("rule"), make_reasoner("rule"))
    rule_paths = {t.trial_id: rule.run(*on_grid(t.hexmap, t.start, t.goal)).path for t in trials}
    out: dict[str, list[dict[str, Any]]] = {}
    for kind in ("llm", "hybrid"):
        answers: queue.Queue[str] = queue.Queue()
        with FakeLLMServer(queued(answers)) as server:
            reasoner = rule_oracle(kind, answers, model="rule-oracle", base_url=server.url, max_retries="0")
            agent = Agent(reasoner, make_reasoner("rule"), AgentConfig())
            rows = []
            for t in trials:
                t0 = time.perf_counter()
                res = agent.run(*on_grid(t.hexmap, t.start, t.goal))
                stats = res.reasoner
                same = res.path == rule_paths[t.trial_id]
                rows.append({
                    "success": res.success, "moves": len(res.path) - 1, "same_as_rule": same,
                    "calls": stats["calls"], "llm_turns": stats["llm_turns"], "rule_turns": stats["rule_turns"],
                    "summaries": stats["summaries"], "prompt_tokens": stats["prompt_tokens"],
                    "completion_tokens": stats["completion_tokens"], "prompt_chars": stats["prompt_chars"],
                    "turns": res.turns, "rejections": res.self_check["rejections"], "seconds": time.perf_counter() - t0,
                })  # fmt: skip
            reasoner.close()
        out[kind] = rows
    return out


def report_calls(rows: dict[str, list[dict[str, Any]]]) -> None:
    print("(1) LLM calls and tokens per trial  [scripted server, answers from the rule reasoner: NOT an LLM]")
    print(f"    prompt version {PROMPT_VERSION}; tokens are the server's estimate ceil(chars/4) ('≈tok')")
    head = (
        f"{'reasoner':<8} {'trials':>6} {'success':>8} {'=rule':>6} {'calls/trial':>12} {'median':>7} "
        f"{'calls/move':>10} {'≈tok in/trial':>14} {'≈tok out/trial':>15} {'chars/call':>11} {'s/trial':>8}"
    )
    print(head)
    for kind, rs in rows.items():
        n = len(rs)
        calls = [r["calls"] for r in rs]
        per_move = sum(calls) / max(1, sum(r["moves"] for r in rs))
        success, same = sum(r["success"] for r in rs) / n, sum(r["same_as_rule"] for r in rs) / n
        print(
            f"{kind:<8} {n:>6} {success:>8.1%} {same:>6.0%} "
            f"{statistics.mean(calls):>12.2f} {statistics.median(calls):>7.0f} {per_move:>10.3f} "
            f"{statistics.mean(r['prompt_tokens'] for r in rs):>14.0f} "
            f"{statistics.mean(r['completion_tokens'] for r in rs):>15.0f} "
            f"{sum(r['prompt_chars'] for r in rs) / max(1, sum(calls)):>11.0f} "
            f"{statistics.mean(r['seconds'] for r in rs):>8.3f}"
        )
    if {"llm", "hybrid"} <= rows.keys():
        ratio = sum(r["calls"] for r in rows["hybrid"]) / max(1, sum(r["calls"] for r in rows["llm"]))
        summaries = statistics.mean(r["summaries"] for r in rows["hybrid"])
        print(f"    hybrid makes {ratio:.1%} of llm's calls ({summaries:.2f} of them summaries per trial); "
              f"Self-Check rejections: {sum(r['rejections'] for rs in rows.values() for r in rs)}")  # fmt: skip


# --- (2) prompt size per turn at window sizes 1, 2, 3, and (3) overheads -----------------------------


class WindowProbe(Reasoner):
    """``rule``'s decisions with every disc window forced to size ``k``; measures prompts and Self-Check."""

    name = "rule"

    def __init__(self, k: int) -> None:
        super().__init__()
        self.k = k
        self.rule = make_reasoner("rule")
        self.prompts: list[tuple[int, int, int]] = []
        """(o_system, o_memory, o_sensor + instruction) characters of each measured prompt."""
        self.texts: list[str] = []
        self.prompt_s: list[float] = []
        self.check_s: list[float] = []

    def begin_trial(self, start: Any, goal: Any, map_size: Any) -> None:
        self.rule.begin_trial(start, goal, map_size)

    def decide(self, turn: TurnInput) -> Decision:
        t0 = time.perf_counter()
        prompt = decision_prompt(turn)
        self.prompt_s.append(time.perf_counter() - t0)
        if turn.window.mode == DISC and turn.window.size == self.k:
            system, memory = len(prompt.system), len(prompt.memory)
            self.prompts.append((system, memory, len(prompt.text) - system - memory))
            self.texts.append(prompt.text)
        decision = self.rule.decide(turn)
        t0 = time.perf_counter()
        verify(decision, turn)
        self.check_s.append(time.perf_counter() - t0)
        if decision.window.mode == DISC:
            decision = dataclasses.replace(decision, window=WindowRequest(self.k, DISC, reason="probe"))
        return decision


def prompt_sizes(trials: list[Trial], tokenizer: str | None) -> None:
    print("\n(2) Prompt size per decision turn, disc windows of size k (characters; ≈tok = chars/4)")
    print("    [rule's trajectories with every disc window forced to size k; frontier turns excluded]")
    count = _tokenizer(tokenizer) if tokenizer else None
    label = f"  {Path(tokenizer).name} tokens (sample)" if tokenizer else ""
    print(f"{'k':>2} {'cells':>6} {'turns':>7} {'total mean':>11} {'median':>7} {'max':>7} {'≈tok':>6} "
          f"{'o_system':>9} {'o_memory':>9} {'o_sensor':>9}{label}")  # fmt: skip
    probes = {}
    for k in (1, 2, 3):
        probe = WindowProbe(k)
        agent = Agent(probe, make_reasoner("rule"), AgentConfig())
        for t in trials:
            agent.run(*on_grid(t.hexmap, t.start, t.goal))
        total = [sum(p) for p in probe.prompts]
        parts = [statistics.mean(p[i] for p in probe.prompts) for i in range(3)]
        real = ""
        if count is not None:
            sample = probe.texts[:: max(1, len(probe.texts) // 100)]
            tok = statistics.mean(count(p) for p in sample)
            real = f"  {tok:.0f} ({tok / statistics.mean(len(p) for p in sample):.3f}/char, {len(sample)} prompts)"
        print(f"{k:>2} {3 * k * (k + 1) + 1:>6} {len(total):>7} {statistics.mean(total):>11.0f} "
              f"{statistics.median(total):>7.0f} {max(total):>7} {statistics.mean(total) / 4:>6.0f} "
              f"{parts[0]:>9.0f} {parts[1]:>9.0f} {parts[2]:>9.0f}{real}")  # fmt: skip
        probes[k] = probe
    print("\n(3) Per-turn overhead (this machine, all turns of the runs above)")
    for k, probe in probes.items():
        print(f"    k={k}: Prompt Manager median {statistics.median(probe.prompt_s) * 1e6:.0f} µs "
              f"(mean {statistics.mean(probe.prompt_s) * 1e6:.0f}), Self-Check median "
              f"{statistics.median(probe.check_s) * 1e6:.0f} µs (mean {statistics.mean(probe.check_s) * 1e6:.0f}), "
              f"{len(probe.prompt_s)} turns")  # fmt: skip
    if count is not None:
        count.close()


class _tokenizer:
    """Counts tokens with a GGUF model's own tokenizer, through the embedded llama.cpp server."""

    def __init__(self, model: str) -> None:
        from satplanner.llm.local_server import LocalModelServer

        self.server = LocalModelServer(model)
        self.server.start()

    def __call__(self, text: str) -> int:
        count = self.server.count_tokens(text)
        if count is None:
            raise RuntimeError("the local server's /tokenize did not answer")
        return count

    def close(self) -> None:
        self.server.stop()


# --- (4) llama.cpp's prompt-prefix cache on a real small model ------------------------------------------


class _PromptRecorder(Reasoner):
    """``rule``'s decisions; keeps the decision prompt of every turn (the requests a model would get)."""

    name = "rule"

    def __init__(self) -> None:
        super().__init__()
        self.rule = make_reasoner("rule")
        self.prompts: list[Any] = []

    def begin_trial(self, start: Any, goal: Any, map_size: Any) -> None:
        self.rule.begin_trial(start, goal, map_size)

    def decide(self, turn: TurnInput) -> Decision:
        self.prompts.append(decision_prompt(turn))
        return self.rule.decide(turn)


def prefix_cache(trials: list[Trial], model: str, calls: int) -> None:
    """Calls per second of SmolLM2 on the same decision prompts with llama.cpp's ``cache_prompt`` on and off."""
    from satplanner.llm.client import ClientOptions, LLMClient
    from satplanner.llm.local_server import LocalModelServer
    from satplanner.llm.parsing import DECISION_SCHEMA

    recorder = _PromptRecorder()
    agent = Agent(recorder, make_reasoner("rule"), AgentConfig())
    for t in trials:
        agent.run(t.hexmap, t.start, t.goal)
        if len(recorder.prompts) >= calls:
            break
    prompts = recorder.prompts[:calls]
    print(f"\n(4) llama.cpp prompt-prefix cache, {Path(model).name}, {len(prompts)} consecutive decision prompts "
          "of one trial (same system prompt, different observations), answers capped at 48 tokens")  # fmt: skip
    with LocalModelServer(model) as server:
        for on in (False, True):
            options = ClientOptions(
                model=server.model_name, base_url=server.base_url, max_retries=0, timeout_s=600.0,
                local=True, prefix_cache=on, max_tokens=48,
            )  # fmt: skip
            client = LLMClient(options)
            client.chat(prompts[0].messages(), DECISION_SCHEMA, "warm-up")  # loads the weights' pages either way
            t0 = time.perf_counter()
            latencies = [
                client.chat(p.messages(), DECISION_SCHEMA, f"call {i}").latency_s for i, p in enumerate(prompts)
            ]
            wall = time.perf_counter() - t0
            client.close()
            print(f"    cache_prompt={str(on).lower():<5}: {len(prompts) / wall:.3f} calls/s, "
                  f"median {statistics.median(latencies):.2f} s per call")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scen", nargs="*", help=".scen files (default: the default 1,000-trial dataset)")
    parser.add_argument("--trials", type=int, default=0, help="use only the first N trials (0 = all)")
    parser.add_argument("--window-trials", type=int, default=0, help="trials for sections 2-3 (0 = same as --trials)")
    parser.add_argument("--tokenizer", help="a .gguf whose tokenizer also counts the prompts of section 2")
    parser.add_argument("--prefix-cache", metavar="FILE.gguf", help="only section 4: llama.cpp's prefix cache")
    parser.add_argument("--calls", type=int, default=12, help="section 4: model calls per setting")
    args = parser.parse_args()
    trials = trials_of(args.scen, args.trials)
    if args.prefix_cache:
        prefix_cache(trials, args.prefix_cache, args.calls)
        return
    print(f"{len(trials)} trials" + (" (a subset of the dataset)" if args.trials else ""))
    report_calls(calls_per_trial(trials))
    prompt_sizes(trials[: args.window_trials] if args.window_trials else trials, args.tokenizer)


if __name__ == "__main__":
    main()
