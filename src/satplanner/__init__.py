"""satplanner: the SATPlanner agent, its hexagonal world, baselines, benchmark and tensegrity controller.

Importing the package registers the Gymnasium environment ``satplanner/HexNav-v0``
(:class:`satplanner.sim.env.HexNavEnv`), so ``import satplanner; gymnasium.make("satplanner/HexNav-v0")``
works. Importing Gymnasium costs about 0.2 s of CPU, more than the whole command line may spend
starting up, so the package does not import it: it registers the environment at once when Gymnasium
is already imported, and otherwise right after Gymnasium's own import finishes (a one-shot import hook).
Gymnasium 1.x has no plugin entry points; without importing satplanner, use the module prefix it
does support: ``gymnasium.make("satplanner:satplanner/HexNav-v0")``.
"""

from __future__ import annotations

import sys
from importlib.machinery import ModuleSpec
from importlib.util import find_spec
from types import ModuleType
from typing import Any

__version__ = "0.1.0"

ENV_ID = "satplanner/HexNav-v0"
"""The Gymnasium id of :class:`satplanner.sim.env.HexNavEnv`."""
MAX_EPISODE_STEPS = 400
"""The registered step budget (the RL baseline's): on the default 24×24 random maps an optimal path is
about 15 moves, so a random policy ends its episode here instead of wandering for thousands of steps."""


def _register_env(gymnasium: Any) -> None:
    """Register HexNav-v0 with an entry-point string (cheap: the env module loads on first ``make``)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="satplanner.sim.env:HexNavEnv", max_episode_steps=MAX_EPISODE_STEPS)


class _RegisterWhenGymnasiumLoads:
    """A meta-path finder that lets Gymnasium import normally, then registers the environment; used once."""

    def find_spec(self, fullname: str, path: object = None, target: object = None) -> ModuleSpec | None:
        if fullname != "gymnasium":
            return None
        sys.meta_path.remove(self)
        spec = find_spec(fullname)
        if spec is None or spec.loader is None:
            return spec
        exec_module = spec.loader.exec_module

        def exec_then_register(module: ModuleType) -> None:
            exec_module(module)
            _register_env(module)

        spec.loader.exec_module = exec_then_register  # type: ignore[method-assign]
        return spec


# The hook saves `satplanner --help` 0.17 s of CPU: 0.24 s with it, 0.41 s importing Gymnasium here instead
# (median of 10 fresh processes each).
if "gymnasium" in sys.modules:
    _register_env(sys.modules["gymnasium"])
elif not any(isinstance(f, _RegisterWhenGymnasiumLoads) for f in sys.meta_path):
    sys.meta_path.insert(0, _RegisterWhenGymnasiumLoads())
