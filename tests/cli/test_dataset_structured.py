"""``satplanner dataset --structured``: the held-out structured set, as ``write_structured`` writes it."""

from __future__ import annotations

import os
import subprocess
import sys
import typing
from pathlib import Path

from satplanner.cli.dataset import STRUCTURED_DEFAULTS, dataset
from satplanner.world.problemsets import STRUCTURED_SEED
from satplanner.world.structured import KINDS, write_structured

ROOT = Path(__file__).resolve().parents[2]


def run(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    return subprocess.run([sys.executable, "-m", "satplanner", *args], capture_output=True, text=True, env=env)


def _files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_the_option_writes_what_write_structured_writes(tmp_path: Path) -> None:
    out = run(
        "dataset", "--structured", "--out", str(tmp_path / "cli"), "--seed", "4001", "--maps", "1", "--pairs", "2"
    )
    assert out.returncode == 0, out.stderr
    write_structured(tmp_path / "api", 4001, 1, 2)
    assert _files(tmp_path / "cli") == _files(tmp_path / "api")
    assert f"wrote {len(KINDS)} maps" in out.stdout and f"{2 * len(KINDS)} trials" in out.stdout


def test_its_defaults_are_the_held_out_set_s() -> None:
    assert STRUCTURED_DEFAULTS["seed"] == STRUCTURED_SEED
    assert write_structured.__defaults__ == (STRUCTURED_DEFAULTS["maps"], STRUCTURED_DEFAULTS["pairs"])
    hints = typing.get_type_hints(dataset, include_extras=True)
    shown = {name: hints[name].__metadata__[0].help for name in STRUCTURED_DEFAULTS}
    assert all(f"with --structured: {value}" in shown[name] for name, value in STRUCTURED_DEFAULTS.items())


def test_the_benchmark_seed_and_other_sources_are_refused(tmp_path: Path) -> None:
    zero = run("dataset", "--structured", "--out", str(tmp_path / "z"), "--seed", "0")
    assert zero.returncode == 2 and "another seed" in zero.stderr and "Traceback" not in zero.stderr
    mixed = run("dataset", "--structured", "--out", str(tmp_path / "g"), "-g", "width=22")
    assert mixed.returncode == 2 and "--structured" in mixed.stderr and "Traceback" not in mixed.stderr
