"""The planner registry: adding a planner is one new file plus one line here.

Entries are ``name -> "module:Class"`` and are imported lazily, so heavy optional
dependencies (OMPL, torch, MuJoCo) load only when their planner is used.
"""

from __future__ import annotations

from typing import Any

from satplanner.planners.base import Planner
from satplanner.registry import LazyRegistry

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


_REGISTRY: LazyRegistry[Planner] = LazyRegistry("planner", PLANNERS)


def planner_names() -> list[str]:
    """Registered planner names, in registry order."""
    return _REGISTRY.names()


def planner_class(name: str) -> type[Planner]:
    """The class registered under ``name``; unknown names raise :class:`InputError`."""
    return _REGISTRY.get(name)


def make_planner(name: str, **options: Any) -> Planner:
    """Instantiate the planner registered under ``name`` with ``options``."""
    return _REGISTRY.make(name, **options)
