"""Path length against the cells a planner used: SATPlanner's look budget against D* Lite's LiDAR range.

An agent in an unknown map buys shorter paths with information. This experiment places
every configuration on one plane, against A* on the full map over the same trials:

* **x, cells used / A*'s search space** — for SATPlanner its search space (the union of
  the observation windows: every cell whose state its reasoner was shown); for a planner
  that reports ``details["observed_cells"]`` (D* Lite: every cell its LiDAR observed, all
  of which feeds its plan) that count; for planners on the full map their search space.
* **y, path length / A*'s optimal length.**

Both are *paired* ratios of sums over the trials the configuration solved (Σ own / Σ A*'s
on those trials), so a planner that fails the hard trials is not flattered by averaging
over the easy ones only. The default set sweeps SATPlanner's knob, the look budget
(option :data:`KNOB`: how many cells of its plan the reasoner may have shown each turn),
alone and with cells shown unseen priced (option :data:`PRICE`), beside D* Lite's LiDAR
range — free-space navigation given more and more of the map. The
*dominance* rows compare them: for each D* Lite range in :data:`DOMINANCE_RANGES`, the best
knob setting (the shortest path among those with at most half D* Lite's cells, with a LiDAR
range no longer than D* Lite's or the default). The paper's own two SATPlanner rows (Tables
I and II, normalised by its A*) and the target box of the default point are drawn for
reference, labelled as what they are.

The *window-1 footprint* of A*'s optimal paths (every on-map cell within one step of a
path cell but the goal) is drawn too: an agent whose every turn shows at least the six
neighbours (the paper's smallest window) shows at least the footprint of the cells it
decides from, so no such agent driving an optimal path gets left of that line.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from satplanner.bench.paper import TABLE_I, TABLE_II
from satplanner.bench.specs import DEFAULT_REASONER, PlannerSpec, SpecKey
from satplanner.spec import Spec, format_options
from satplanner.world.hexgrid import disc
from satplanner.world.scenario import Trial

REFERENCE = PlannerSpec.of("astar")
"""The paper's A* (Euclidean heuristic, Eq. 2) on the full map: the denominator of both ratios."""

DSTAR_RANGES: tuple[int, ...] = (1, 2, 3, 6, 10, 20)
"""LiDAR ranges of the D* Lite sweep (1 = the six neighbours, like SATPlanner's size-1 window)."""

TARGET_CELLS = 0.60
TARGET_PATH = 1.30
"""The target box of SATPlanner's default point: search space ≤ 0.60 × A*'s and path ≤ 1.30 × A*'s."""

KNOB = "lookahead"
"""The ``rule`` reasoner's option that trades cells for path: the look budget along its plan."""

PRICE = "unseen_cost"
"""The knob's second option (the ``rule`` reasoner's too): what its plan pays for a move into a cell shown as not
seen by the LiDAR."""

KNOB_SETTINGS: tuple[tuple[int, int | None, float | None], ...] = (
    (0, None, None), (1, None, None), (2, None, None), (3, None, None), (4, None, None), (10, None, None),
    (20, 10, None), (40, 20, None),
    (6, None, 1.5), (10, None, 1.5), (20, 10, 1.5), (40, 20, 1.5),
)  # fmt: skip
"""``(look budget, LiDAR range, price of an unseen cell)`` of the knob sweep besides the default (None: the
default range, 6, and the free-space assumption, price 1).

The longer budgets are worth more only with a longer LiDAR range (the look stops at the first unseen cell),
and are compared with D* Lite at that range."""

DOMINANCE_RANGES: tuple[int, ...] = (3, 6, 10, 20)
"""D* Lite's LiDAR ranges at which the knob's curve is compared with D* Lite's."""


def default_specs() -> list[PlannerSpec]:
    """SATPlanner (rule) by default, without the AOW, over the knob's :data:`KNOB_SETTINGS`; then D* Lite."""
    sat = PlannerSpec.of("satplanner", reasoner=DEFAULT_REASONER)
    knob = [
        sat.with_options(
            reasoner=Spec(DEFAULT_REASONER, ((KNOB, k), *(() if c is None else ((PRICE, c),)))),
            **({} if r is None else {"lidar_range": r}),
        )
        for k, r, c in KNOB_SETTINGS
    ]
    return [
        sat,
        sat.with_options(aow=False),
        *knob,
        *(PlannerSpec.of("dstar-lite", lidar_range=r) for r in DSTAR_RANGES),
    ]


@dataclass(frozen=True)
class TradeoffPoint:
    """One configuration on the plane (ratios against :data:`REFERENCE` on the trials it solved)."""

    label: str
    planner: str
    trials: int
    solved: int
    cells_ratio: float
    path_ratio: float
    mean_cells: float
    mean_path: float
    source: str = "ours"
    """``ours`` (measured here) or ``paper`` (the paper's published row)."""
    detail: str = ""
    """What sets this point apart, for the figure (e.g. ``lidar_range=6 (default)``)."""
    trail_share: float | None = None
    """Σ window-1 footprint of the cells it decided from (its path but the goal) / Σ cells used: how much of
    what it used is its own trail (at most 1 for SATPlanner, whose every turn shows the six neighbours)."""
    lidar_range: int | None = None
    """The LiDAR range the configuration sensed with (None: not an unknown-map planner)."""
    on_knob: bool = False
    """True for SATPlanner settings that differ from the default in the knob (and the LiDAR range) only."""
    priced: bool = False
    """True for knob settings that price cells shown unseen (:data:`PRICE` above 1): the knob's second curve."""

    @property
    def in_target(self) -> bool:
        """True when the point lies in the default point's target box (and solved every trial)."""
        return self.solved == self.trials and self.cells_ratio <= TARGET_CELLS and self.path_ratio <= TARGET_PATH

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "in_target": self.in_target}


def cells_used(outcome: dict[str, Any]) -> float | None:
    """The cells a stored trial used (see the module docstring); None when the planner reports none."""
    observed = outcome["details"].get("observed_cells")
    value = observed if observed is not None else outcome["search_space"]
    return None if value is None else float(value)


def tradeoff_point(
    key: SpecKey,
    outcomes: list[dict[str, Any]],
    reference: list[dict[str, Any]],
    sizes: dict[str, tuple[int, int]] | None = None,
) -> TradeoffPoint | None:
    """The point of one configuration's stored trials, paired with the reference's; None without cells.

    With ``sizes`` (trial id -> map width, height) the point also gets its ``trail_share``.
    """
    ref = {o["trial_id"]: o for o in reference if o["success"]}
    paired = [(o, ref[o["trial_id"]]) for o in outcomes if o["success"] and o["trial_id"] in ref]
    cells = [cells_used(o) for o, _ in paired]
    if not paired or any(c is None for c in cells):
        return None
    own_cells = sum(c for c in cells if c is not None)
    own_path = sum(o["path_length"] for o, _ in paired)
    ref_cells = sum(r["search_space"] for _, r in paired)
    ref_path = sum(r["path_length"] for _, r in paired)
    n = len(paired)
    trail = None
    if sizes is not None:
        trail = sum(footprint(o["path"][:-1], *sizes[o["trial_id"]]) for o, _ in paired) / own_cells
    lidar = key.config.get("lidar_range")
    return TradeoffPoint(
        key.label,
        key.spec.name,
        len(outcomes),
        n,
        own_cells / ref_cells,
        own_path / ref_path,
        own_cells / n,
        own_path / n,
        detail=point_detail(key),
        trail_share=trail,
        lidar_range=lidar if isinstance(lidar, int) else None,
        on_knob=key.spec.name == "satplanner" and on_the_knob(key.spec),
        priced=float(key.config.get(PRICE, 1.0)) > 1.0,
    )


@dataclass(frozen=True)
class Dominance:
    """The knob against D* Lite at one LiDAR range: the best knob setting with at most half D* Lite's cells."""

    lidar_range: int
    dstar_path: float
    dstar_cells: float
    best: str | None
    """The knob setting's label (None when no setting uses at most half D* Lite's cells)."""
    path: float | None
    cells: float | None

    @property
    def met(self) -> bool:
        """True when that setting's path is no longer than D* Lite's."""
        return self.path is not None and self.path <= self.dstar_path

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "met": self.met}


def dominance(points: list[TradeoffPoint], default_range: int) -> list[Dominance]:
    """For each D* Lite range of :data:`DOMINANCE_RANGES` measured, the knob's best setting at half the cells.

    A knob setting qualifies at range ``r`` when it solved every trial, senses no farther than
    ``max(r, default_range)`` and uses at most half D* Lite's cells; the best is the shortest path.
    """
    dstar = {p.lidar_range: p for p in points if p.planner == "dstar-lite" and p.source == "ours"}
    knob = [p for p in points if p.on_knob and p.solved == p.trials]
    out = []
    for r in DOMINANCE_RANGES:
        if r not in dstar:
            continue
        ref = dstar[r]
        fit = [
            p for p in knob
            if (p.lidar_range or default_range) <= max(r, default_range) and p.cells_ratio <= 0.5 * ref.cells_ratio
        ]  # fmt: skip
        best = min(fit, key=lambda p: (p.path_ratio, p.cells_ratio), default=None)
        if best is None:
            out.append(Dominance(r, ref.path_ratio, ref.cells_ratio, None, None, None))
        else:
            out.append(Dominance(r, ref.path_ratio, ref.cells_ratio, best.label, best.path_ratio, best.cells_ratio))
    return out


def on_the_knob(spec: PlannerSpec) -> bool:
    """True for a SATPlanner spec that differs from the default in the knob, its price and the LiDAR range only."""
    options = dict(spec.options)
    reasoner = options.pop("reasoner", Spec(DEFAULT_REASONER))
    reasoner = reasoner if isinstance(reasoner, Spec) else Spec(str(reasoner))
    return (
        set(options) <= {"lidar_range"}
        and reasoner.name == DEFAULT_REASONER
        and {k for k, _ in reasoner.options} <= {KNOB, PRICE}
    )


def point_detail(key: SpecKey) -> str:
    """The spec's own options (``reasoner=rule`` left out), or ``default``; a LiDAR range is always named."""
    options = [(k, v) for k, v in key.spec.options if (k, v) != ("reasoner", Spec(DEFAULT_REASONER))]
    text = format_options(tuple(options)) or "default"
    if "lidar_range" in key.config and "lidar_range" not in dict(key.spec.options):
        text += f" (lidar_range={key.config['lidar_range']})"
    return text


def footprint(path: list[list[int]], width: int, height: int) -> int:
    """On-map cells within hex distance 1 of any cell of ``path`` (odd-r offset ``[x, y]`` pairs)."""
    cells = {c for x, y in path for c in disc((x, y), 1)}
    return sum(0 <= x < width and 0 <= y < height for x, y in cells)


def window1_floor(trials: list[Trial], reference: list[dict[str, Any]]) -> float | None:
    """Σ window-1 footprint of the reference's (optimal) paths but their goals / Σ its search space (solved trials)."""
    by_id = {t.trial_id: t for t in trials}
    solved = [o for o in reference if o["success"] and o["trial_id"] in by_id]
    if not solved:
        return None
    cells = sum(
        footprint(o["path"][:-1], by_id[o["trial_id"]].hexmap.width, by_id[o["trial_id"]].hexmap.height) for o in solved
    )
    return cells / sum(o["search_space"] for o in solved)


def paper_points() -> list[TradeoffPoint]:
    """The paper's SATPlanner rows (Table I and Table II) normalised by its own A* row (its maps, its LLM)."""
    astar = TABLE_I["astar"]
    assert astar.search_space is not None
    out = []
    for label, row in (("paper, Table I", TABLE_I["satplanner"]), ("paper, Table II", TABLE_II["full"])):
        assert row.search_space is not None
        out.append(
            TradeoffPoint(
                label,
                "satplanner",
                1000,
                round(1000 * row.success_rate),
                row.search_space / astar.search_space,
                row.path_length / astar.path_length,
                row.search_space,
                row.path_length,
                source="paper",
                detail="its maps, its LLM",
            )
        )
    return out
