"""The root's commands are listed without importing them, and what is listed is the commands' own help."""

from __future__ import annotations

import inspect
import os
import subprocess
import sys
from pathlib import Path

import pytest
import typer.core
import typer.main
from typer.testing import CliRunner

from satplanner.cli.main import COMMANDS, LazyGroup, app

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("numpy", "numba", "scipy", "matplotlib", "gymnasium", "openai", "pydantic", "satplanner.planners")


def _help_imports(*args: str) -> tuple[str, list[str]]:
    """``satplanner ARGS --help`` in a fresh interpreter: its output and which heavy modules it imported."""
    code = (
        "import sys\nfrom satplanner.cli.main import main\ntry:\n    main()\nexcept SystemExit:\n    pass\n"
        f"print(' '.join(m for m in {HEAVY!r} if m in sys.modules), file=sys.stderr)"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "COLUMNS": "200"}
    out = subprocess.run(
        [sys.executable, "-c", code, *args, "--help"], capture_output=True, text=True, env=env, check=True
    )
    return out.stdout, out.stderr.split()


def test_root_help_imports_no_command() -> None:
    text, heavy = _help_imports()
    assert heavy == []
    assert all(c.name in text for c in COMMANDS)


@pytest.mark.parametrize("args", [("plan",), ("bench",), ("experiment",), ("experiment", "complexity"), ("robot",)])
def test_a_command_help_imports_nothing_heavy(args: tuple[str, ...]) -> None:
    text, heavy = _help_imports(*args)
    assert "Usage: satplanner " + " ".join(args) in " ".join(text.split())
    assert heavy == []


def test_listed_help_is_each_commands_own_first_paragraph() -> None:
    group = typer.main.get_command(app)
    assert isinstance(group, LazyGroup)
    ctx = typer.Context(group)
    for entry in COMMANDS:
        real = group.get_command(ctx, entry.name)
        assert real is not None and real.name == entry.name
        assert inspect.cleandoc(real.help or "").split("\n\n")[0] == entry.help, entry.name


def test_root_help_is_the_same_with_every_command_loaded(monkeypatch: pytest.MonkeyPatch) -> None:
    runner = CliRunner()
    listed = runner.invoke(app, ["--help"], env={"COLUMNS": "160"})
    monkeypatch.setattr(LazyGroup, "format_help", typer.core.TyperGroup.format_help)  # lists the loaded commands
    loaded = runner.invoke(app, ["--help"], env={"COLUMNS": "160"})
    assert listed.exit_code == loaded.exit_code == 0
    assert listed.output == loaded.output
    assert "planners" in listed.output


def test_a_mistyped_command_is_refused_with_the_close_name() -> None:
    result = CliRunner().invoke(app, ["plam"])
    assert result.exit_code == 2
    assert "plan" in result.output


def test_the_experiment_modules_header_names_every_experiment() -> None:
    """The next maintainer reads ``satplanner/cli/experiment.py``'s first lines to find an experiment."""
    import typer.main

    from satplanner.cli import experiment

    names = sorted(typer.main.get_command(experiment.experiment_app).commands)  # type: ignore[attr-defined]
    assert len(names) >= 8 and "robot-link" in names
    assert all(f"``{name}``" in (experiment.__doc__ or "") for name in names), names
