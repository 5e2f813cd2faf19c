"""A small mutation check: one deliberate bug at a time in a copy of the tree, the relevant tests run.

    PYTHONPATH=src python scripts/mutation_check.py [--only NAME ...] [--list] [--timeout 300]

Each mutant is a one-place edit of the source (the text it replaces must occur exactly once) and
the test files that should catch it. The tree (``src``, ``tests``, ``pyproject.toml``) is copied
to a temporary folder, the edit applied there, and ``pytest -x`` run on those tests; a mutant is
**killed** when they fail (or time out), **survived** when they pass. The real tree is never
touched. Prints one line per mutant and the score. (A hand-written list rather than ``mutmut`` /
``cosmic-ray``: those mutate every operator of every line and would take hours on two cores;
these mutants are the bugs the fault suite exists to catch.)
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PKG = "src/satplanner/"


@dataclass(frozen=True)
class Mutant:
    """Replace ``old`` by ``new`` in ``path``; ``tests`` (pytest arguments) should then fail."""

    name: str
    path: str
    old: str
    new: str
    tests: tuple[str, ...]


LINK = "tests/faults/test_fault_link.py"
PROTO = "tests/robot/test_robot_protocol.py"
IMPORT = "tests/faults/test_fault_mapimport.py"
INPUTS = "tests/faults/test_fault_inputs.py"
MUTANTS = [
    # robot link
    Mutant("client-replay-window", PKG + "robot/client.py", 'if not self.window.accept(message["seq"]):',
           "if False:", (LINK, "-k", "second_time or replayed")),
    Mutant("server-replay-window", PKG + "robot/server.py", 'if not session.window.accept(message["seq"]):',
           "if False:", (LINK, "-k", "replayed_to_the_robot")),
    Mutant("one-handshake-key", PKG + "robot/protocol.py", '"handshake robot->controller"',
           '"handshake controller->robot"', (PROTO,)),
    Mutant("one-session-key", PKG + "robot/protocol.py", '"session robot->controller"',
           '"session controller->robot"', (PROTO,)),
    Mutant("short-keys", PKG + "robot/protocol.py", "    if len(raw) < MIN_KEY_BYTES:", "    if False:", (PROTO,)),
    Mutant("key-file-mode", PKG + "robot/protocol.py", "        if mode & 0o077:", "        if False:", (PROTO,)),
    Mutant("log-every-refusal", PKG + "robot/protocol.py", "if time.monotonic() - self.started >= self.interval:",
           "if True:", (PROTO,)),
    Mutant("server-dies-on-big-reply", PKG + "robot/server.py",
           "except ProtocolError as exc:  # a reply that cannot fit", "except ValueError as exc:",
           (LINK, "-k", "cannot_fit")),
    Mutant("nonce-used-up-by-busy", PKG + "robot/server.py",
           "            if session is not None:  # the nonce is not used up",
           "            self.recent_nonces.append(nonce)\n            if session is not None:",
           (LINK, "-k", "last_tip")),
    Mutant("notice-is-final", PKG + "robot/client.py",
           "                    refused = True\n                    continue",
           '                    raise LinkError("bad-key", "wrong key")', (LINK, "-k", "forged_notices")),
    Mutant("controller-own-count", PKG + "robot/controller.py", "return count is not None and count > move",
           "return False", (LINK, "-k", "last_tip")),
    Mutant("no-recovery", PKG + "robot/recovery.py", "    if model.robot.is_equilateral(face):\n        return None",
           "    if True:\n        return None", ("tests/robot/test_robot_recovery.py",)),
    # LLM answers
    Mutant("no-answer-cap", PKG + "llm/parsing.py", "    if len(text) > MAX_ANSWER_CHARS:", "    if False:",
           ("tests/faults/test_fault_llm.py", "-k", "huge")),
    Mutant("quadratic-parse", PKG + "llm/parsing.py", "            if tried > MAX_CANDIDATES:", "            if False:",
           ("tests/faults/test_fault_llm.py", "-k", "linear")),
    Mutant("content-not-text", PKG + "llm/client.py",
           '        return "".join(p["text"] for p in content)\n    return None',
           '        return "".join(p["text"] for p in content)\n    return str(content)',
           ("tests/faults/test_fault_llm.py", "-k", "shape")),
    Mutant("retries-claimed", PKG + "llm/client.py", "retries = max(0, attempts - 1)",
           "retries = self.options.max_retries", ("tests/faults/test_fault_llm.py", "-k", "retry_after")),
    # results database
    Mutant("no-integrity-check", PKG + "bench/store.py", '        if problems != ["ok"]:', "        if False:",
           ("tests/faults/test_fault_db.py", "-k", "bit_flipped or index")),
    Mutant("foreign-schema", PKG + "bench/store.py",
           """tables = {row[0] for row in self.conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}""",
           "tables: set[str] = set()", ("tests/faults/test_fault_db.py", "-k", "foreign")),
    Mutant("no-primary-key", PKG + "bench/store.py",
           "    checksum TEXT,\n    PRIMARY KEY (planner, config_hash, prompt_version, dataset_hash, trial_id)",
           "    checksum TEXT", ("tests/bench/test_store.py",)),
    Mutant("orphan-workers", PKG + "bench/runner.py",
           '    threading.Thread(target=_exit_with_parent, args=(parent,), name="parent-watch", daemon=True).start()',
           "    pass", ("tests/faults/test_fault_db.py", "-k", "parent_is_killed")),
    # files and messages
    Mutant("special-files-read", PKG + "errors.py", "        if not stat.S_ISREG(p.stat().st_mode):",
           "        if False:", ("tests/faults/test_fault_files.py", "-k", "special")),
    Mutant("no-bom", PKG + "errors.py", 'data.decode("utf-8-sig")', 'data.decode("utf-8")',
           ("tests/faults/test_fault_files.py", "-k", "byte_order")),
    Mutant("infinite-length", PKG + "world/scenario.py", "        if not math.isfinite(length):",
           "        if False:", ("tests/faults/test_fault_files.py", "-k", "finite")),
    Mutant("absolute-map-path", PKG + "world/scenario.py",
           "        if PurePosixPath(fields[1]).is_absolute() or PureWindowsPath(fields[1]).is_absolute():",
           "        if False:", ("tests/faults/test_fault_files.py", "-k", "relative")),
    Mutant("empty-scenario", PKG + "world/scenario.py", "    if not entries:", "    if False:",
           ("tests/faults/test_fault_files.py", "-k", "header")),
    Mutant("echo-non-map", PKG + "world/mapio.py", "(is this a map file?)\", path, 1)",
           "(is this a map file?) {lines[0]!r}\", path, 1)", ("tests/faults/test_fault_files.py", "-k", "relative")),
    Mutant("markup-in-names", PKG + "cli/bench.py", 'err.print(f"results: {escape(str(bench_.db_path))}',
           'err.print(f"results: {bench_.db_path}', ("tests/faults/test_fault_files.py", "-k", "literally")),
    # hostile map imports, map headers, specs, outputs and scenario paths
    Mutant("yaml-aliases", PKG + "world/flatyaml.py", "        if isinstance(event, yaml.AliasEvent):",
           "        if False:", (IMPORT, "-k", "alias")),
    Mutant("yaml-depth", PKG + "world/flatyaml.py", "            if depth > MAX_DEPTH:", "            if False:",
           (IMPORT, "-k", "overflow")),
    Mutant("bomb-warning-only", PKG + "world/mapimage.py",
           '            warnings.simplefilter("error", Image.DecompressionBombWarning)', "            pass",
           (IMPORT, "-k", "overflow")),
    Mutant("far-origin", PKG + "world/metric.py", " and abs(value) <= MAX_METRES", "", (IMPORT, "-k", "origins")),
    Mutant("grid-before-rows", PKG + "world/mapio.py", "        if len(row) != width:  # ask for more memory",
           "        if False:", (INPUTS, "-k", "header")),
    Mutant("spec-nesting", PKG + "spec.py", "        if self.depth == MAX_NESTING:", "        if False:",
           (INPUTS, "-k", "nested")),
    Mutant("output-folder", PKG + "cli/outputs.py", "    if value is not None and not value.parent.is_dir():",
           "    if False:", (INPUTS, "-k", "missing_folders")),
    Mutant("maps-outside", PKG + "world/scenario.py", "    if not inside:", "    if False:",
           (INPUTS, "-k", "stay_under")),
    # the mutants an earlier mutation run found surviving
    Mutant("selfcheck-first-move-only", PKG + "agent/selfcheck.py",
           "        if direction_between(prev, target) is None:",
           "        if i == 0 and direction_between(prev, target) is None:", ("tests/agent/test_agent.py",)),
    Mutant("map-trailing-text", PKG + "world/mapio.py", "    if extra:", "    if False:",
           ("tests/world/test_files.py",)),
    Mutant("pathcheck-obstacles", PKG + "world/pathcheck.py", "        if not hexmap.is_free(c):", "        if False:",
           ("tests/world/test_pathcheck.py",)),
]  # fmt: skip


def apply(tree: Path, mutant: Mutant) -> None:
    """Edit the copy; ValueError if the mutant no longer matches the source exactly once."""
    path = tree / mutant.path
    text = path.read_text()
    if text.count(mutant.old) != 1:
        raise ValueError(f"{mutant.name}: the text to replace occurs {text.count(mutant.old)} times in {mutant.path}")
    path.write_text(text.replace(mutant.old, mutant.new))


def run(mutant: Mutant, timeout: float) -> tuple[str, float]:
    """``killed`` / ``survived`` / ``killed (timeout)`` and the seconds it took."""
    with tempfile.TemporaryDirectory(prefix="satplanner-mutant-") as tmp:
        tree = Path(tmp)
        ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".cache")
        for part in ("src", "tests"):
            shutil.copytree(ROOT / part, tree / part, ignore=ignore)
        shutil.copy(ROOT / "pyproject.toml", tree / "pyproject.toml")
        (tree / "docs").mkdir()
        apply(tree, mutant)
        env = {**os.environ, "PYTHONPATH": str(tree / "src"), "SATPLANNER_FAULT_ROWS": tmp}
        cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *mutant.tests]
        t0 = time.monotonic()
        try:
            out = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return "killed (timeout)", time.monotonic() - t0
        if out.returncode == 5:
            raise ValueError(f"{mutant.name}: no test selected by {' '.join(mutant.tests)}")
        return ("survived" if out.returncode == 0 else "killed"), time.monotonic() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", nargs="*", help="Mutant names to run (default: all).")
    parser.add_argument("--list", action="store_true", help="List the mutants and exit.")
    parser.add_argument("--timeout", type=float, default=300.0, help="Seconds per mutant before it counts as killed.")
    args = parser.parse_args()
    chosen = [m for m in MUTANTS if not args.only or m.name in args.only]
    if args.list:
        for m in chosen:
            print(f"{m.name:28s} {m.path}  ->  {' '.join(m.tests)}")
        return
    killed = 0
    for m in chosen:
        outcome, seconds = run(m, args.timeout)
        killed += outcome.startswith("killed")
        print(f"{m.name:28s} {outcome:16s} {seconds:6.1f} s  ({m.path})", flush=True)
    print(f"mutation score: {killed}/{len(chosen)} killed")
    sys.exit(0 if killed == len(chosen) else 1)


if __name__ == "__main__":
    main()
