"""The ``satplanner`` command: the root app, its lazily loaded commands and the error boundary.

Every :class:`~satplanner.errors.SatplannerError` is printed as ``error: <cause>`` on
stderr with exit code 2, never as a traceback.

The commands are registered by name, module and one-line help (:data:`COMMANDS`) and their module
is imported only when the command runs or shows its own help (click's lazy-group pattern, on
typer's group so the help keeps typer's rich formatting). ``satplanner --help`` therefore imports
typer and nothing of the planners, numpy or numba, and each command module imports its heavy
dependencies inside the command. ``tests/cli/test_lazy_commands.py`` checks that the listed help
is the commands' own.
"""

from __future__ import annotations

import gc
import importlib
import sys
from dataclasses import dataclass
from typing import Annotated, Any

import typer
import typer.core

from satplanner import __version__
from satplanner.errors import SatplannerError


@dataclass(frozen=True)
class LazyCommand:
    """A command of the root app known by name before its module is imported."""

    name: str
    target: str
    """``module:attribute``: a command function, or a :class:`typer.Typer` of sub-commands."""
    help: str
    """The first paragraph of the command's help, as the root's ``--help`` lists it."""

    def load(self) -> typer.core.TyperCommand | typer.core.TyperGroup:
        """Import the module and build the click command typer would have built."""
        module, _, attribute = self.target.partition(":")
        obj = getattr(importlib.import_module(module), attribute)
        if isinstance(obj, typer.Typer):
            command: Any = typer.main.get_group(obj)
        else:
            single = typer.Typer(add_completion=False)
            single.command(self.name)(obj)
            command = typer.main.get_command(single)
        command.name = self.name
        return command  # type: ignore[no-any-return]


COMMANDS = (
    LazyCommand("plan", "satplanner.cli.plan:plan", "Plan one path on MAP from --start to --goal with --planner."),
    LazyCommand(
        "dataset",
        "satplanner.cli.dataset:dataset",
        "Write the paper's evaluation set: MAPS random maps x PAIRS start-goal pairs (.map + .scen).",
    ),
    LazyCommand(
        "render",
        "satplanner.cli.render:render",
        "Draw MAP as hexagons with start, goal, planners' paths and one planner's explored cells (or a --trace).",
    ),
    LazyCommand(
        "bench",
        "satplanner.cli.bench:bench",
        "Run every planner on every trial (resuming what the database holds) and print Table I or II.",
    ),
    LazyCommand(
        "table",
        "satplanner.cli.bench:table",
        "Rebuild a run's Table I or II from the database, without running anything; export stored trials.",
    ),
    LazyCommand(
        "figures",
        "satplanner.cli.figures:figures",
        "Draw fig4-panel (every planner on one map), fig5-steps (SATPlanner's turns, when it is among the\n"
        "planners) and search-space-scatter (from every stored trial, or the chosen runs').",
    ),
    LazyCommand(
        "navigate",
        "satplanner.cli.navigate:navigate",
        "Navigate the robot at --robot to --goal, sensing and deciding one move at a time (exit 1 if it stopped).",
    ),
    LazyCommand(
        "view",
        "satplanner.cli.view:view",
        "Write TRACE as an HTML page: a slider through the turns, the window, path, Self-Check and LLM calls.",
    ),
    LazyCommand(
        "report",
        "satplanner.cli.report:report",
        "Write DB as an HTML page: Tables I and II beside the paper's, the trade-off and trial plots, filters.",
    ),
    LazyCommand(
        "planners",
        "satplanner.cli.catalog:planners",
        "List every planner and reasoner (built-in and plugins) with its options, types, defaults, ranges and help.",
    ),
    LazyCommand("experiment", "satplanner.cli.experiment:experiment_app", "Experiments of the paper beyond Table I."),
    LazyCommand("robot", "satplanner.cli.robot:app", "The tensegrity robot: simulate, serve, drive."),
    LazyCommand("map", "satplanner.cli.maps:map_app", "Bring occupancy maps in as hex maps with a metric frame."),
    LazyCommand("path", "satplanner.cli.maps:path_app", "Write planned or driven paths in metres."),
)
"""The root's commands in the order its help lists them (typer's: commands, then groups)."""


def _absent_help_is_false(option: Any) -> Any:
    """Give a group's ``--help`` flag the default False.

    Typer leaves it None when absent and converts that None through a pydantic adapter, which imports
    pydantic (about 0.08 s of CPU) on every ``satplanner COMMAND --help``; a bool is passed through as is.
    """
    if option is not None:
        option.default = False
    return option


class _Listed(typer.core.TyperCommand):
    """What the root's help lists for a command not imported yet: its name and its one-line help."""


class LazyGroup(typer.core.TyperGroup):
    """Typer's group whose commands are imported when one runs (or shows its own help), not to list them."""

    def __init__(self, **attrs: Any) -> None:
        super().__init__(**attrs)
        self.lazy = {c.name: c for c in COMMANDS}
        for c in COMMANDS:
            self.commands.setdefault(c.name, _Listed(name=c.name, help=c.help, callback=None))
        self._listing = False

    def get_command(self, ctx: Any, cmd_name: str) -> Any:
        """The command, imported on first use; while the root's help is drawn, the listed entry."""
        command = self.commands.get(cmd_name)
        if isinstance(command, _Listed) and not self._listing:
            command = self.commands[cmd_name] = self.lazy[cmd_name].load()
            if isinstance(command, typer.core.TyperGroup):
                _absent_help_is_false(command.get_help_option(ctx))
        return command

    def get_help_option(self, ctx: Any) -> Any:
        """The ``--help`` option, False when absent (see :func:`_absent_help_is_false`)."""
        return _absent_help_is_false(super().get_help_option(ctx))

    def format_help(self, ctx: Any, formatter: Any) -> None:
        """The root's help, listing the commands without importing them."""
        self._listing = True
        try:
            super().format_help(ctx, formatter)
        finally:
            self._listing = False


app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False, cls=LazyGroup)


def _version(show: bool) -> None:
    if show:
        typer.echo(f"satplanner {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit.")
    ] = False,
) -> None:
    """satplanner: semantic path planning on hexagonal grids (SATPlanner, its baselines and benchmark)."""


def main() -> None:
    """Console-script entry point with the project's error boundary (exit 2 on bad input)."""
    try:
        app(prog_name="satplanner")
    except SatplannerError as exc:
        from rich.console import Console
        from rich.markup import escape

        # user text in the cause is escaped (no markup) and ``:name:`` is never an emoji
        err = Console(stderr=True, emoji=False, soft_wrap=True)
        err.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False, soft_wrap=True)
        sys.exit(2)
    finally:
        # Whatever is still alive ends with the process: frozen, it is left out of the garbage collections
        # the interpreter runs while it shuts down, which otherwise walk the whole heap. Saves 0.4 s of CPU
        # in `satplanner bench --planner astar` on 1,000 fresh trials, which loads the compiled search code
        # (2.21 s against 2.61 s, median of 10 runs each, CPU of the process). Not once OMPL is
        # loaded: its bindings (nanobind) count the objects left unfinalised and print a leak report at exit.
        if "ompl" not in sys.modules:
            gc.freeze()
