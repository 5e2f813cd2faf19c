"""Mutation testing of the core modules with mutmut, one module at a time, in a copy of the tree.

    .venv/bin/python benchmarks/mutation.py [--module NAME ...] [--rev REV] [--workdir DIR [--retest]] [--list]

(mutmut is in the ``mutation`` extra: ``pip install -e '.[mutation]'``.) For each module the tree's ``src``,
``tests`` and ``pyproject.toml`` (as they are in the working tree, or as committed at ``--rev``) are copied to a
folder of their own (``--workdir``/NAME, a temporary folder by default), a ``[tool.mutmut]`` section naming the
module's files and its test selection is added to the copy's ``pyproject.toml``, and ``mutmut run`` runs there,
niced, with one worker. mutmut writes only below the folder it runs in (``mutants/``), so the working tree is
never touched, even while others edit it. mutmut maps every function to the selected tests that call it and
runs, for each mutant, only those (``pytest -x``). ``--retest`` runs again only the survivors of a run kept in
``--workdir``, against the tests as they are now (or at ``--rev``): the tests written for them, checked. Tests added
to a file the run selected are seen; a new test file is not (mutmut maps functions to tests in its first run), so
after adding one, run the module again in full. (Never ``mutmut apply`` in the working tree: it writes a mutant
into the source.)

Prints, per module, the mutants, how many the tests killed (a failing test or a timeout), the score killed /
mutants, then each survivor (including those no selected test reaches) with the lines it changes.
docs/results/mutation.md holds the figures and why each survivor is equivalent or killed since.

The hand-kept ``scripts/mutation_check.py`` stays beside it: its mutants are the fault suite's (the robot link,
the LLM answers, files), outside these modules and each checked by a chosen fault test.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import re
import shutil
import subprocess
import sys
import tarfile
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PKG = "src/satplanner/"


@dataclass(frozen=True)
class Target:
    """The files mutmut mutates and the tests (pytest arguments) that should kill their mutants."""

    files: tuple[str, ...]
    tests: tuple[str, ...]


TARGETS = {
    "hexgrid": Target((PKG + "world/hexgrid.py",), ("tests/world/test_hexgrid.py",)),
    "hexmap": Target(
        (PKG + "world/hexmap.py",),
        (
            "tests/world/test_hexmap.py",
            "tests/world/test_search.py",
            "tests/world/test_pathcheck.py",
            "tests/world/test_files.py",
            "tests/world/test_hexgrid.py",
        ),
    ),
    "sim": Target(
        (PKG + "sim/grid.py", PKG + "sim/executor.py", PKG + "sim/sensors.py"),
        ("tests/sim/test_executor_conformance.py", "tests/sim/test_sensors_env.py", "tests/sim/test_lidar_kernel.py"),
    ),
    "selfcheck": Target((PKG + "agent/selfcheck.py",), ("tests/agent/test_selfcheck.py",)),
    # Memory and the Adaptive Observation Window are read by every reasoner's turn: the pinned decision digests of
    # the default trials see any change that moves a robot, the module tests the rest.
    "memory": Target(
        (PKG + "agent/memory.py",),
        (
            "tests/agent/test_memory.py",
            "tests/agent/test_memory_sets.py",
            "tests/agent/test_interfaces.py",
            "tests/agent/test_agent.py",
            "tests/agent/test_decision_digests.py",
            "tests/test_records.py",
        ),
    ),
    # The agent's loop (paper, Fig. 3): the turn, Self-Check's place in it, Memory's writes, the Controller's moves.
    "agent": Target(
        (PKG + "agent/agent.py",),
        (
            "tests/agent/test_agent_loop.py",
            "tests/agent/test_agent.py",
            "tests/agent/test_agent_executor.py",
            "tests/agent/test_plan_horizon.py",
            "tests/agent/test_interfaces.py",
            "tests/agent/test_decision_digests.py",
        ),
    ),
    "window": Target(
        (PKG + "agent/window.py",),
        (
            "tests/agent/test_window.py",
            "tests/agent/test_interfaces.py",
            "tests/agent/test_agent.py",
            "tests/agent/test_plan_horizon.py",
            "tests/agent/test_decision_digests.py",
            "tests/test_records.py",
        ),
    ),
    "metrics": Target((PKG + "bench/metrics.py",), ("tests/bench/test_metrics.py",)),
    # The store's checksums and its refusals of damaged, foreign, read-only and full-disk files have tests of their
    # own (the checksum tests, the fault suite's database tests): mutants there are theirs to kill.
    "store": Target(
        (PKG + "bench/store.py",),
        (
            "tests/bench/test_store.py",
            "tests/bench/test_store_reads.py",
            "tests/bench/test_resume.py",
            "tests/bench/test_store_checksum.py",
            "tests/faults/test_fault_db.py",
        ),
    ),
    # The compiled kernel (planners/dstar_kernel.py) is numba's to compile, not mutmut's to rewrite: the reference
    # search makes its decisions, and the tests run both.
    "dstar_lite": Target(
        (PKG + "planners/dstar_lite.py", PKG + "planners/dstar_lite_reference.py"),
        ("tests/planners/test_dstar_lite.py", "tests/planners/test_dstar_lite_pins.py"),
    ),
}

KERNEL = re.compile(r"compiled_kernel\((?:\w+\.)?(\w+)\)")
"""A function handed to numba (``compiled_kernel(f)``): numba cannot compile mutmut's trampoline in its place."""

KILLED = {"killed", "timeout", "segfault", "caught by type check"}
"""mutmut's statuses that count as caught (a crash or a hang is a test noticing the mutant)."""


def copy_tree(dest: Path, rev: str | None, parts: tuple[str, ...]) -> None:
    """Copy ``parts`` of the tree (folders or files) into ``dest``, from the working tree or as committed at ``rev``."""
    if rev is None:
        ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".pytest_cache", ".hypothesis", "mutants")
        for part in parts:
            if (ROOT / part).is_dir():
                shutil.copytree(ROOT / part, dest / part, ignore=ignore, dirs_exist_ok=True)
            else:
                shutil.copy(ROOT / part, dest / part)
        return
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", "--format=tar", rev, *parts], capture_output=True, check=True
    ).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(dest, filter="data")


def prepare(tree: Path, target: Target, rev: str | None) -> None:
    """Copy the tree (the working tree, or commit ``rev``) into ``tree`` and configure mutmut there for ``target``."""
    copy_tree(tree, rev, ("src", "tests", "pyproject.toml"))
    text = (tree / "pyproject.toml").read_text()
    (tree / "docs").mkdir()
    for file in target.files:
        spare_kernels(tree / file)
    config = {
        "source_paths": ["src"],
        "only_mutate": list(target.files),
        "pytest_add_cli_args_test_selection": list(target.tests),
        "pytest_add_cli_args": ["-p", "no:cacheprovider"],
    }
    lines = [f"{key} = {json.dumps(value)}" for key, value in config.items()]
    (tree / "pyproject.toml").write_text(text + "\n[tool.mutmut]\n" + "\n".join(lines) + "\n")


def spare_kernels(path: Path) -> None:
    """Mark the compiled kernels defined in ``path`` (the copy) ``# pragma: no mutate block``, so mutmut leaves them
    as they are."""
    text = path.read_text()
    for name in set(KERNEL.findall(text)):
        text = re.sub(
            rf"^(\s*def {name}\(.*?:)([^\n]*)$", r"\1\2  # pragma: no mutate block", text, count=1, flags=re.M
        )
    path.write_text(text)


def statuses(tree: Path, target: Target) -> dict[str, str]:
    """Each mutant's mutmut status, read from the ``.meta`` files mutmut leaves beside the mutated copies."""
    from mutmut.stats import status_by_exit_code

    found: dict[str, str] = {}
    for file in target.files:
        meta = json.loads((tree / "mutants" / (file + ".meta")).read_text())
        found.update({name: status_by_exit_code[code] for name, code in meta["exit_code_by_key"].items()})
    return found


def mutmut(tree: Path, *args: str) -> subprocess.CompletedProcess[str]:
    """``mutmut ARGS`` in ``tree``, niced (the machine is shared)."""
    cmd = ["nice", "-n", "19", sys.executable, "-m", "mutmut", *args]
    return subprocess.run(cmd, cwd=tree, capture_output=True, text=True, env={**os.environ, "PYTHONPATH": ""})


def changed_lines(tree: Path, mutant: str) -> list[str]:
    """The lines ``mutant`` removes (``-``) and adds (``+``), from ``mutmut show``."""
    diff = mutmut(tree, "show", mutant).stdout.splitlines()
    return [line for line in diff if line.startswith(("-", "+")) and not line.startswith(("---", "+++"))]


def run(name: str, target: Target, tree: Path, rev: str | None) -> dict[str, str]:
    """Mutate ``target`` in a fresh copy at ``tree``; print its score and survivors; return the statuses."""
    prepare(tree, target, rev)
    return mutate(name, target, tree)


def retest(name: str, target: Target, tree: Path, rev: str | None) -> dict[str, str]:
    """Run the survivors of the run kept at ``tree`` again, against the tests as they are now (or at ``rev``).

    mutmut marks every mutant whose tests changed as unchecked and runs only the ones named, so the mutants the
    run killed keep that verdict here (tests only added or tightened since cannot let them survive).
    """
    before = statuses(tree, target)
    survivors = [m for m, status in before.items() if status not in KILLED]
    for copy in (tree, tree / "mutants"):
        copy_tree(copy, rev, ("tests",))
    t0 = time.monotonic()
    mutmut_run(name, tree, *survivors)
    after = statuses(tree, target)
    found = {m: after[m] if m in survivors else status for m, status in before.items()}
    report(name, found, tree, time.monotonic() - t0)
    return found


def mutate(name: str, target: Target, tree: Path) -> dict[str, str]:
    """``mutmut run`` in ``tree``; print the score and the survivors."""
    t0 = time.monotonic()
    mutmut_run(name, tree)
    found = statuses(tree, target)
    report(name, found, tree, time.monotonic() - t0)
    return found


def mutmut_run(name: str, tree: Path, *mutants: str) -> None:
    """``mutmut run`` (every mutant, or only ``mutants``) in ``tree`` with one worker; exit if it fails."""
    out = mutmut(tree, "run", "--max-children", "1", *mutants)
    if out.returncode != 0:
        sys.exit(f"{name}: mutmut run failed ({out.returncode}) in {tree}\n{out.stdout[-3000:]}\n{out.stderr[-3000:]}")


def report(name: str, found: dict[str, str], tree: Path, seconds: float) -> None:
    """Print the score of ``found`` (mutant: status) and each survivor with the lines it changes."""
    killed = sum(status in KILLED for status in found.values())
    score = f"{100 * killed / len(found):.1f}%" if found else "-"
    print(f"{name}: {killed} of {len(found)} mutants killed ({score}), {seconds:.0f} s", flush=True)
    for mutant in sorted(m for m, status in found.items() if status not in KILLED):
        print(f"  {found[mutant]}: {mutant}")
        for line in changed_lines(tree, mutant):
            print(f"    {line}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--module", action="append", choices=sorted(TARGETS), help="module to mutate (default: all)")
    ap.add_argument("--rev", help="mutate this commit's tree instead of the working tree (e.g. HEAD)")
    ap.add_argument("--workdir", type=Path, help="where the copies go (kept); default: a temporary folder")
    ap.add_argument("--list", action="store_true", help="list the modules, their files and tests, and exit")
    ap.add_argument(
        "--retest", action="store_true", help="with --workdir: run a kept run's survivors against the tests"
    )
    args = ap.parse_args(argv)
    if args.retest and args.workdir is None:
        ap.error("--retest needs the --workdir of the run it retests")
    names = args.module or list(TARGETS)
    if args.list:
        for name in names:
            print(f"{name}: {' '.join(TARGETS[name].files)} <- {' '.join(TARGETS[name].tests)}")
        return 0
    with tempfile.TemporaryDirectory(prefix="satplanner-mutmut-") as tmp:
        base = args.workdir or Path(tmp)
        for name in names:
            tree = base / name
            if args.retest:
                retest(name, TARGETS[name], tree, args.rev)
                continue
            if tree.exists():
                shutil.rmtree(tree)
            run(name, TARGETS[name], tree, args.rev)
    return 0


if __name__ == "__main__":
    sys.exit(main())
