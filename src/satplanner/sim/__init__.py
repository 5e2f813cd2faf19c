"""What stands between an agent and a world: the LiDAR and belief map, the Gymnasium environment,
the Executor port, and the in-process grid executor that implements it."""
