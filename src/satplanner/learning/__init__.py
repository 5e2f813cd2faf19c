"""The learning-based baseline: features, the training environment, PPO training and numpy inference.

Only :mod:`satplanner.learning.train` needs torch and stable-baselines3; everything the ``rl``
planner runs at inference time is numpy.
"""
