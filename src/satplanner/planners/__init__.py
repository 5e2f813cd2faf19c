"""Planners: one file per algorithm, all behind :class:`~satplanner.planners.base.Planner`."""

from satplanner.failure import FailureKind
from satplanner.planners.base import FAMILIES, Planner, PlanResult, Problem
from satplanner.planners.registry import PLANNERS, make_planner, planner_class, planner_names

__all__ = [
    "FAMILIES",
    "PLANNERS",
    "FailureKind",
    "PlanResult",
    "Planner",
    "Problem",
    "make_planner",
    "planner_class",
    "planner_names",
]
