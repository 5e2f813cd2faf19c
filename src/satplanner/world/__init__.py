"""The hexagonal world: coordinates, maps, their files, the dataset, graph search, path checks and drawings."""
