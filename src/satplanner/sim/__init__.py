"""What stands between an agent and a world: the LiDAR and belief map, the Gymnasium environment,
the Executor port, the in-process grid executor that implements it, and the port's contract check."""

from satplanner.sim.conformance import check_executor

__all__ = ["check_executor"]
