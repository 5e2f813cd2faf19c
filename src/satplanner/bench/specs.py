"""Planner specifications: which planner, with which options, under which key.

A benchmark row is a *planner specification* written ``NAME[:KEY=VALUE,...]``, e.g.
``astar``, ``rrtstar:iterations=2000`` or ``satplanner:reasoner=rule,memory=false``
(SATPlanner's agent configurations — reasoner and ablations — are ordinary planner
options). On the command line several specs are separated by commas; a comma-separated
``KEY=VALUE`` token without a ``:`` continues the previous spec's options, so
``--planner astar,satplanner:reasoner=rule,memory=false`` names two specs.

A spec's *label* is its name plus the options that differ from the planner's defaults
(canonical, in the Options' field order), so a default configuration is labelled by the
bare planner name. Its stored *key* is ``(planner, config_hash, prompt_version)``: the
hash covers the planner's full :meth:`~satplanner.planners.base.Planner.config`, and the
prompt version comes from the planner (attribute ``prompt_version``, or a
``prompt_version`` entry of its config), else ``"-"``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field
from typing import Any

from satplanner.errors import InputError
from satplanner.planners.base import Planner
from satplanner.planners.registry import make_planner, planner_class, planner_names

NETWORK_REASONERS = frozenset({"llm", "hybrid"})
"""Reasoner option values whose decisions wait on a remote model."""

DEFAULT_REASONER = "rule"
"""The embedded, offline reasoner used by default runs."""


@dataclass(frozen=True)
class PlannerSpec:
    """A registered planner name with option values (typed, as the planner's Options declares them)."""

    name: str
    options: tuple[tuple[str, Any], ...] = ()

    @classmethod
    def parse(cls, text: str) -> PlannerSpec:
        """Parse ``NAME[:KEY=VALUE,...]``; unknown planners or options raise :class:`InputError`."""
        name, _, rest = text.strip().partition(":")
        pcls = planner_class(name.strip())
        pairs = [p for p in rest.split(",") if p.strip()]
        return cls.of(pcls.name, **pcls.parse_options(pairs))

    @classmethod
    def of(cls, name: str, **options: Any) -> PlannerSpec:
        """A spec from typed options; only options that differ from the defaults are kept (canonical form)."""
        pcls = planner_class(name)
        fields = [f.name for f in dataclasses.fields(pcls.Options)]
        unknown = sorted(set(options) - set(fields))
        if unknown:
            raise InputError(f"planner {name!r} has no option(s) {unknown}; known: {fields}")
        defaults = dataclasses.asdict(pcls.Options())
        kept = tuple((k, options[k]) for k in fields if k in options and options[k] != defaults[k])
        return cls(name, kept)

    def with_options(self, **options: Any) -> PlannerSpec:
        """This spec with some options replaced."""
        return PlannerSpec.of(self.name, **{**dict(self.options), **options})

    @property
    def label(self) -> str:
        """Display name: ``name`` or ``name:key=value,...`` for non-default options."""
        if not self.options:
            return self.name
        return self.name + ":" + ",".join(f"{k}={_text(v)}" for k, v in self.options)

    def build(self) -> Planner:
        """A fresh planner instance with these options."""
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

    @property
    def label(self) -> str:
        """The spec's label (see :class:`PlannerSpec`)."""
        return self.spec.label


def resolve(spec: PlannerSpec) -> SpecKey:
    """Instantiate ``spec`` once to read its configuration, family, prompt version and network needs."""
    planner = spec.build()
    config = planner.config()
    canonical = json.dumps(config, sort_keys=True, default=str)
    return SpecKey(
        spec=spec,
        family=planner.family,
        config=json.loads(canonical),
        config_hash=hashlib.sha256(canonical.encode()).hexdigest()[:16],
        prompt_version=prompt_version(planner, config),
        network_bound=is_network_bound(planner, config),
    )


def prompt_version(planner: Planner, config: dict[str, Any]) -> str:
    """The prompt version that is part of an LLM configuration's key; ``"-"`` when the planner has none."""
    value = getattr(planner, "prompt_version", None)
    if callable(value):
        value = value()
    if value is None:
        value = config.get("prompt_version")
    return "-" if value in (None, "") else str(value)


def is_network_bound(planner: Planner, config: dict[str, Any]) -> bool:
    """True when the planner's decisions wait on the network (an LLM reasoner): it runs in threads."""
    flag = getattr(planner, "needs_network", None)
    if flag is not None:
        return bool(flag() if callable(flag) else flag)
    return str(config.get("reasoner", "")) in NETWORK_REASONERS


def parse_spec_list(values: list[str]) -> list[PlannerSpec]:
    """Parse ``--planner`` values (repeatable, comma-separated) into specs, duplicates removed."""
    groups: list[list[str]] = []
    for value in values:
        for token in (t.strip() for t in value.split(",")):
            if not token:
                continue
            head = token.split("=", 1)[0]
            if "=" in token and ":" not in head:
                if not groups:
                    raise InputError(f"option {token!r} comes before any planner name in --planner")
                groups[-1].append(token)
            else:
                groups.append([token])
    specs = [PlannerSpec.parse(",".join(g)) for g in groups]
    return list(dict.fromkeys(specs))


def default_specs() -> tuple[list[PlannerSpec], list[str]]:
    """Every registered planner that needs no network, SATPlanner-like ones with the ``rule`` reasoner.

    Returns the specs and a list of warnings for registered planners that could not be loaded
    (a missing optional dependency), which are left out rather than failing the whole run.
    """
    specs, warnings = [], []
    for name in planner_names():
        try:
            pcls = planner_class(name)
            fields = {f.name for f in dataclasses.fields(pcls.Options)}
            spec = PlannerSpec.of(name, reasoner=DEFAULT_REASONER) if "reasoner" in fields else PlannerSpec.of(name)
            planner = spec.build()
        except Exception as exc:  # an optional dependency missing: skip this planner, say so
            warnings.append(f"planner {name!r} left out: {type(exc).__name__}: {exc}")
            continue
        if not is_network_bound(planner, planner.config()):
            specs.append(spec)
    return specs, warnings


def _text(value: Any) -> str:
    """An option value as it is written on the command line."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)
