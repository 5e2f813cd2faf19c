"""Planner specifications: which planner, with which options, under which key.

A benchmark row is a *planner specification* in the one spec grammar of
:mod:`satplanner.spec`, e.g. ``astar``, ``rrtstar:iterations=2000`` or
``satplanner:memory=false,reasoner=llm(model=o1)`` (SATPlanner's agent configurations —
reasoner and ablations — are ordinary planner options). Several specs are separated by
commas: ``--planner astar,satplanner:memory=false`` names two.

A spec's *label* is its canonical text: its name plus the options that differ from the
planner's defaults (in the Options' field order), so a default configuration is labelled
by the bare planner name. Its stored *key* is ``(planner, config_hash, prompt_version)``:
the hash covers the planner's full :meth:`~satplanner.planners.base.Planner.config` (the
typed configuration, not the text, so any spelling of one configuration has one key), and
the prompt version comes from the planner (:meth:`~satplanner.planners.base.Planner.prompt_version`),
else ``"-"``.

A spec run on a simulated robot rather than the grid simulator (``bench --executor kinematic``)
has ``"executor"`` added to the hashed configuration, so its trials are stored apart; on the
grid (the default) nothing is added, so a grid result keeps the key it always had.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import signal
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from types import FrameType
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from satplanner.planners.base import Planner
from satplanner.errors import SatplannerError
from satplanner.spec import Spec, format_spec, non_defaults, parse_spec, parse_specs

DEFAULT_REASONER = "rule"
"""The embedded, offline reasoner used by default runs."""


@dataclass(frozen=True)
class PlannerSpec(Spec):
    """A registered planner name with typed option values, in canonical form (only non-defaults, field order)."""

    @classmethod
    def parse(cls, text: str) -> PlannerSpec:
        """One spec from its text; unknown planners or options raise :class:`InputError`."""
        spec = parse_spec(text)
        return cls.of(spec.name, **dict(spec.options))

    @classmethod
    def of(cls, name: str, **options: Any) -> PlannerSpec:
        """A spec from option values (text or typed), checked against the planner's Options."""
        from satplanner.planners.registry import planner_class

        spec = planner_class(name).canonical_spec(options)
        return cls(spec.name, spec.options)

    def with_options(self, **options: Any) -> PlannerSpec:
        """This spec with some options replaced."""
        return PlannerSpec.of(self.name, **{**dict(self.options), **options})

    @property
    def label(self) -> str:
        """Display name: the canonical spec text (``name`` for a default configuration)."""
        return format_spec(self)

    @classmethod
    def of_planner(cls, planner: Planner) -> PlannerSpec:
        """The spec of a built planner (its options already checked: nothing is parsed or built again)."""
        return cls(planner.name, non_defaults(planner.options))

    def build(self) -> Planner:
        """A fresh planner instance with these options."""
        from satplanner.planners.registry import make_planner

        return make_planner(self.name, **dict(self.options))


@dataclass(frozen=True)
class SpecKey:
    """What a stored trial is keyed by, besides the dataset and the trial: planner, config hash, prompt."""

    spec: PlannerSpec
    family: str
    config: dict[str, Any] = field(hash=False, compare=False)
    config_hash: str = ""
    prompt_version: str = "-"
    network_bound: bool = False
    executor: str = "grid"
    """What the robot was (grid, kinematic, mujoco); part of ``config`` (and the hash) unless ``grid``."""

    @property
    def label(self) -> str:
        """The spec's label (see :class:`PlannerSpec`), with ``@executor`` on a simulated robot."""
        return self.spec.label if self.executor == "grid" else f"{self.spec.label}@{self.executor}"


def resolve(spec: PlannerSpec, executor: str = "grid", planner: Planner | None = None) -> SpecKey:
    """The key of ``spec``: its configuration, family, prompt version and network needs, read from ``planner``
    (built from ``spec``; built here when not given, so a caller that has built it passes it along).

    ``executor`` other than ``grid`` enters the hashed configuration (module docstring).
    """
    if planner is None:
        planner = spec.build()
    config = planner.config() if executor == "grid" else {**planner.config(), "executor": executor}
    canonical = json.dumps(config, sort_keys=True, default=str)
    return SpecKey(
        spec=spec,
        family=planner.family,
        config=json.loads(canonical),
        config_hash=hashlib.sha256(canonical.encode()).hexdigest()[:16],
        prompt_version=planner.prompt_version() or "-",
        network_bound=planner.needs_network(),
        executor=executor,
    )


class BuildTimeout(SatplannerError):
    """Building a planner took longer than its limit (:func:`build_within`)."""


class _Alarm(BaseException):
    """Raised by SIGALRM inside the constructor: a BaseException, so a constructor's ``except Exception`` cannot
    swallow it and go on."""


def _expire(signum: int, frame: FrameType | None) -> None:
    raise _Alarm


def build_within(spec: PlannerSpec, seconds: float | None) -> Planner:
    """``spec.build()``, or :class:`BuildTimeout` once it has taken ``seconds`` of wall time (None: no limit).

    The benchmark builds every spec once in its own process before any trial runs (to read its key), so a plugin
    whose constructor never returns would hold the command up there. A thread cannot be stopped, but the main
    thread can be interrupted by a signal: SIGALRM raises inside the constructor. Signals reach only the main
    thread, so a benchmark built in another thread builds without a limit, as does code blocked inside a compiled
    extension that never checks for signals; a program whose own alarm timer is running keeps it, unlimited too.
    """
    alarm_set = signal.getitimer(signal.ITIMER_REAL)[0] > 0
    if not seconds or threading.current_thread() is not threading.main_thread() or alarm_set:
        return spec.build()
    previous = signal.signal(signal.SIGALRM, _expire)
    try:
        signal.setitimer(signal.ITIMER_REAL, seconds)
        try:
            return spec.build()
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
    except _Alarm:
        raise BuildTimeout(
            f"building the planner took over the per-trial limit of {seconds:g} s (--trial-timeout)"
        ) from None
    finally:
        signal.signal(signal.SIGALRM, previous)


def from_plugin(spec: Spec, kind: str = "planner") -> bool:
    """Whether ``spec`` names a planner (``kind``) from a plugin rather than satplanner, or holds a plugin reasoner.

    Such a planner is third-party code with no budget satplanner knows of, so the benchmark gives its trials a
    wall-time limit by default (:func:`satplanner.bench.benchmark.trial_limit`).
    """
    from satplanner.registry import registry

    if spec.name not in registry(kind).entries:
        return True
    return any(isinstance(v, Spec) and from_plugin(v, "reasoner") for _, v in spec.options)


def parse_spec_list(values: str | list[str]) -> list[PlannerSpec]:
    """Parse ``--planner`` values (repeatable, each a comma-separated list of specs); duplicates removed."""
    specs = [PlannerSpec.of(s.name, **dict(s.options)) for s in parse_specs(values)]
    return list(dict.fromkeys(specs))


def default_planners(
    build_limit: Callable[[PlannerSpec], float | None] = lambda spec: None,
) -> tuple[list[Planner], list[str]]:
    """Every registered planner that needs no network, SATPlanner-like ones with the ``rule`` reasoner, built
    (each is built to see whether it loads and needs the network; a benchmark takes the built planners as they are).

    Returns the planners and a list of warnings for registered planners that could not be loaded
    (a missing optional dependency) or built within ``build_limit(spec)`` seconds (:func:`build_within`),
    which are left out rather than failing or holding up the whole run.
    """
    from satplanner.planners.registry import planner_class, planner_names

    planners, warnings = [], []
    for name in planner_names():
        try:
            fields = {f.name for f in dataclasses.fields(planner_class(name).Options)}
            spec = PlannerSpec.of(name, reasoner=DEFAULT_REASONER) if "reasoner" in fields else PlannerSpec.of(name)
            planner = build_within(spec, build_limit(spec))
        except Exception as exc:  # an optional dependency missing: skip this planner, say so
            warnings.append(f"planner {name!r} left out: {type(exc).__name__}: {exc}")
            continue
        if not planner.needs_network():
            planners.append(planner)
    return planners, warnings
