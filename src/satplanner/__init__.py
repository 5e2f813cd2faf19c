"""satplanner: the SATPlanner agent, its hexagonal world, baselines, benchmark and tensegrity controller."""

__version__ = "0.1.0"
