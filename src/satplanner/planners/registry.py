"""The planner registry: adding a planner is one new file plus one line here (or an entry point).

Entries are ``name -> "module:Class"`` and are imported lazily, so heavy optional
dependencies (OMPL, torch, MuJoCo) load only when their planner is used. Other packages
add planners through the entry-point group ``satplanner.planners`` (:mod:`satplanner.registry`).
"""

from __future__ import annotations

from typing import Any

from satplanner.errors import InputError
from satplanner.planners.base import Planner
from satplanner.registry import LazyRegistry
from satplanner.spec import parse_spec

PLANNERS: dict[str, str] = {
    "astar": "satplanner.planners.astar:AStar",
    "astar-hex": "satplanner.planners.astar:AStarHex",
    "dijkstra": "satplanner.planners.dijkstra:Dijkstra",
    "rrtstar": "satplanner.planners.rrtstar:RRTstar",
    "bitstar": "satplanner.planners.bitstar:BITstar",
    "dstar-lite": "satplanner.planners.dstar_lite:DStarLitePlanner",
    "dwa": "satplanner.planners.dwa:DWA",
    "apf": "satplanner.planners.apf:APF",
    "rl": "satplanner.planners.rl:RL",
    "satplanner": "satplanner.planners.satplanner:SATPlanner",
}

PLANNER_REGISTRY: LazyRegistry[Planner] = LazyRegistry("planner", PLANNERS, group="satplanner.planners")


def planner_names() -> list[str]:
    """Registered planner names: built-ins in registry order, then plugins."""
    return PLANNER_REGISTRY.names()


def planner_class(name: str) -> type[Planner]:
    """The class registered under ``name``; unknown names raise :class:`InputError`."""
    return PLANNER_REGISTRY.get(name)


def make_planner(spec: str, **options: Any) -> Planner:
    """A planner from a registered name or a whole spec (``"rrtstar:iterations=100"``), plus ``options``."""
    parsed = parse_spec(spec)
    written = dict(parsed.options)
    both = sorted(set(written) & set(options))
    if both:
        raise InputError(f"option {both[0]!r} given both in the spec {spec!r} and as an argument")
    return PLANNER_REGISTRY.make(parsed.name, **written, **options)
