"""The planner registry: adding a planner is one new file plus one line here.

Entries are ``name -> "module:Class"`` and are imported lazily, so heavy optional
dependencies (OMPL, torch, MuJoCo) load only when their planner is used.
"""

from __future__ import annotations

import importlib
from typing import Any

from satplanner.errors import InputError
from satplanner.planners.base import Planner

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


def planner_names() -> list[str]:
    """Registered planner names, in registry order."""
    return list(PLANNERS)


def planner_class(name: str) -> type[Planner]:
    """The class registered under ``name``; unknown names raise :class:`InputError`."""
    try:
        target = PLANNERS[name]
    except KeyError:
        raise InputError(f"unknown planner {name!r}; known: {', '.join(PLANNERS)}") from None
    module, _, attr = target.partition(":")
    cls: type[Planner] = getattr(importlib.import_module(module), attr)
    return cls


def make_planner(name: str, **options: Any) -> Planner:
    """Instantiate the planner registered under ``name`` with ``options``."""
    return planner_class(name)(**options)
