"""The paper's published numbers, transcribed exactly from Tables I and II.

These are *the paper's* results (its own dataset, its LLM-driven SATPlanner), shown
beside ours in a separate column group and never mixed with our measurements.
Success rates are fractions (the paper prints percentages); ``None`` is the paper's "/".
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PaperRow:
    """One row of the paper's Table I or II."""

    method: str
    """The method's name as the paper prints it."""
    success_rate: float
    path_length: float
    search_space: float | None
    weighted_search_space: float | None = None


TABLE_I: dict[str, PaperRow] = {
    "astar": PaperRow("A*", 1.0, 25.97, 101.33, 2631.19),
    "dijkstra": PaperRow("Dijkstra", 1.0, 25.97, 251.04, 6518.76),
    "rrtstar": PaperRow("RRT*", 1.0, 36.52, 142.42, 5201.39),
    "bitstar": PaperRow("BIT*", 0.819, 28.33, 412.31, 11681.1),
    "dwa": PaperRow("DWA", 0.544, 26.31, None, None),
    "apf": PaperRow("APF", 0.428, 27.02, None, None),
    "rl": PaperRow("Context-aware", 0.836, 63.67, 344.83, 21955.33),
    "satplanner": PaperRow("SATPlanner", 1.0, 26.88, 63.59, 1709.6),
}
"""Table I ("Comparison of results from 1,000 independent experiments"), keyed by our planner name,
in the paper's row order (search-based, sample-based, real-time, learning-based, proposed)."""

TABLE_II: dict[str, PaperRow] = {
    "full": PaperRow("SATPlanner", 1.0, 34.3, 78.39),
    "no-memory": PaperRow("no memory", 0.833, 35.0, 81.36),
    "no-aow": PaperRow("no AOW", 0.944, 40.47, 70.66),
    "no-self-check": PaperRow("no self-check", 0.936, 34.8, 79.33),
}
"""Table II ("Comparison results of ablation experiment"), keyed by ablation name, in the paper's row order.
The paper does not say why its full SATPlanner's path length here (34.3) differs from Table I's (26.88)."""

PAPER_ORDER: tuple[str, ...] = tuple(TABLE_I)
"""Our planner names in the paper's Table I row order."""
