"""The scale experiment: how the planners' costs grow with the map's area and the path's length.

Seeded maps from 64² to 1024² of three kinds — ``random`` obstacles (25%), a perfect ``maze``,
``rooms`` joined by one-cell doors — each with a *short* pair (10–20 moves), a *fixed* pair
(100 moves, the same length on every size) and a *long* pair (about as many moves as the map is
wide); on the largest random map a *moves* series (20 … 1,500 optimal moves from a corner)
measures cost against path length. astar, astar-hex, dijkstra, dstar-lite and satplanner (rule)
solve the pairs in this process, timed in CPU seconds (D* Lite and SATPlanner on the random and
rooms maps: see :data:`UNKNOWN_MAP_KINDS`), and those two a second time under ``tracemalloc`` for
their peak memory. On the same queries, in the same run, a C-implemented peer (scipy's
``breadth_first_order`` over the whole map, from the start) and networkx's A* (same hex
heuristic, maps up to :data:`NETWORKX_MAX_CELLS`) give ratios for astar-hex.

Every trial is stored in the results database (dataset hash from the experiment's settings),
so an interrupted run resumes where it stopped and a finished one only reprints.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
import tracemalloc
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from satplanner.bench.specs import PlannerSpec, SpecKey, resolve
from satplanner.bench.store import ResultsDB
from satplanner.bench.trial import TrialOutcome, run_trial, trial_seed
from satplanner.planners.base import Planner, Problem
from satplanner.world.graphsearch import load_kernels
from satplanner.world.hardmaps import maze, rooms
from satplanner.world.hexgrid import Offset, distance
from satplanner.world.hexmap import HexMap
from satplanner.world.scenario import Trial

SIZES: tuple[int, ...] = (64, 128, 256, 512, 1024)
QUICK_SIZES: tuple[int, ...] = (64, 128)
KINDS: tuple[str, ...] = ("random", "maze", "rooms")
SHORT, FIXED, LONG = 15, 100, 0
"""Target path lengths of the pairs; ``LONG`` (0) means the map's width."""
MOVES_SERIES: tuple[int, ...] = (20, 50, 100, 200, 500, 1000, 1500)
"""Optimal lengths of the moves series, from the corner of the largest random map (the agents' paths are longer)."""
QUICK_MOVES_SERIES: tuple[int, ...] = (20, 50, 100)
NETWORKX_MAX_CELLS = 256 * 256
"""networkx's graph of a 1024² map takes gigabytes: its ratio is measured on the maps up to this size."""
BUDGET = 20_000
"""Move budget of the unknown-map planners (a cap, so a wandering trial cannot run for minutes)."""
MEMORY_PLANNERS = ("dstar-lite", "satplanner")
"""The unknown-map planners: their peak memory is measured, and they run on :data:`UNKNOWN_MAP_KINDS` only."""
UNKNOWN_MAP_KINDS = ("random", "rooms")
"""In a perfect maze the free-space assumption is wrong almost everywhere: D* Lite's repairs sweep the
whole map at every new wall (minutes per trial from 256² on), which measures the maze, not the code."""


def default_specs() -> list[PlannerSpec]:
    """The five planners of the experiment (the unknown-map ones with the move budget)."""
    return [
        PlannerSpec.of("astar"),
        PlannerSpec.of("astar-hex"),
        PlannerSpec.of("dijkstra"),
        PlannerSpec.of("dstar-lite", max_steps=BUDGET),
        PlannerSpec.of("satplanner", reasoner="rule", max_steps=BUDGET),
    ]


def make_map(kind: str, n: int, seed: int) -> HexMap:
    """A seeded ``kind`` map about ``n`` cells wide."""
    if kind == "random":
        rng = np.random.default_rng((seed, n))
        blocked = rng.random((n, n)) < 0.25
        labels = _components(HexMap(blocked))
        free = labels >= 0
        largest = np.bincount(labels[free]).argmax()
        return HexMap((labels != largest).reshape(n, n), f"random-{n}")
    if kind == "maze":
        return HexMap(maze((n - 1) // 2, seed).hexmap.blocked, f"maze-{n}")
    if kind == "rooms":
        per_side = max(1, (n - 1) // 16)
        return HexMap(rooms(per_side, (n - 1) // per_side - 1, seed).hexmap.blocked, f"rooms-{n}")
    raise ValueError(f"unknown map kind {kind!r}; known: {KINDS}")


def _graph(hexmap: HexMap) -> Any:
    """The free cells' adjacency as a scipy CSR matrix over flat indices (for the C-implemented peer)."""
    from scipy.sparse import coo_matrix

    n = hexmap.width * hexmap.height
    src = np.repeat(np.arange(n), 6)
    dst = hexmap.neighbor_table.ravel()
    ok = (dst >= 0) & ~hexmap.blocked.ravel()[src]
    return coo_matrix((np.ones(int(ok.sum()), np.int8), (src[ok], dst[ok])), shape=(n, n)).tocsr()


def _components(hexmap: HexMap) -> npt.NDArray[np.int64]:
    """Per flat index, the label of its free component (-1 for blocked cells)."""
    from scipy.sparse.csgraph import connected_components

    labels = connected_components(_graph(hexmap), directed=False)[1].astype(np.int64)
    labels[hexmap.blocked.ravel()] = -1
    return labels


def pair_at(hexmap: HexMap, length: int, corner: bool = False) -> tuple[Offset, Offset, int]:
    """A start near the map's centre (or its top-left corner) and the goal whose BFS distance is closest
    to ``length`` (ties: lowest index)."""
    from scipy.sparse.csgraph import shortest_path

    free = np.flatnonzero(~hexmap.blocked.ravel())
    ys, xs = np.divmod(free, hexmap.width)
    cx, cy = (0, 0) if corner else (hexmap.width // 2, hexmap.height // 2)
    cq, cr = cx - (cy - (cy & 1)) // 2, cy
    dq, dr = xs - (ys - (ys & 1)) // 2 - cq, ys - cr
    s = int(free[np.argmin((np.abs(dq) + np.abs(dr) + np.abs(dq + dr)) // 2)])
    dist = shortest_path(_graph(hexmap), unweighted=True, indices=s)
    reach = np.flatnonzero(np.isfinite(dist) & (dist > 0))
    best = int(reach[np.argmin(np.abs(dist[reach] - length))])
    return hexmap.cell(s), hexmap.cell(best), int(dist[best])


def trials(sizes: tuple[int, ...], moves: tuple[int, ...], seed: int = 0) -> Iterator[Trial]:
    """The experiment's trials, generated map by map (id ``<kind>-<n>:<pair>#<index>``)."""
    for n in sizes:
        for kind in KINDS:
            hexmap = make_map(kind, n, seed)
            for index, (name, length) in enumerate(_pairs(kind, n, sizes, moves)):
                s, t, optimal = pair_at(hexmap, length, corner=name.startswith("moves-"))
                yield Trial(hexmap, s, t, optimal, f"{kind}-{n}:{name}", index)


def _pairs(kind: str, n: int, sizes: tuple[int, ...], moves: tuple[int, ...]) -> list[tuple[str, int]]:
    """The named pair lengths of one map (the fixed pair only where the map is wide enough for it)."""
    pairs = [("short", SHORT), *([("fixed", FIXED)] if n >= 2 * FIXED else []), ("long", n)]
    if kind == "random" and n == max(sizes):
        pairs += [(f"moves-{m}", m) for m in moves]
    return pairs


def trial_ids(sizes: tuple[int, ...], moves: tuple[int, ...]) -> list[str]:
    """Every trial id of the experiment, without generating a map (to see what is stored already)."""
    return [
        f"{kind}-{n}:{name}#{i}"
        for n in sizes
        for kind in KINDS
        for i, (name, _) in enumerate(_pairs(kind, n, sizes, moves))
    ]


def dataset_hash(sizes: tuple[int, ...], moves: tuple[int, ...], seed: int) -> str:
    """The stored results' dataset key: the experiment's settings (maps and pairs are seeded from them)."""
    settings = {"experiment": "scale-2", "sizes": sizes, "moves": moves, "seed": seed, "kinds": KINDS}
    return "scale-" + hashlib.sha256(json.dumps(settings).encode()).hexdigest()[:16]


@dataclass(frozen=True)
class ScaleRow:
    """One stored trial, as the experiment reads it back."""

    planner: str
    kind: str
    n: int
    pair: str
    optimal: int
    success: bool
    moves: int
    cpu_s: float
    peak_mb: float | None
    scipy_bfs_s: float | None
    networkx_s: float | None

    @property
    def cells(self) -> int:
        return self.n * self.n

    @property
    def per_move_ms(self) -> float:
        return 1000.0 * self.cpu_s / max(self.moves, 1)


def run(
    specs: list[PlannerSpec],
    sizes: tuple[int, ...],
    moves: tuple[int, ...],
    db: ResultsDB,
    seed: int = 0,
    progress: Callable[[str], None] = lambda _: None,
) -> list[ScaleRow]:
    """Run what is not stored yet, store it trial by trial, and return every stored row."""
    dhash = dataset_hash(sizes, moves, seed)
    keys = [resolve(spec) for spec in specs]
    ids = trial_ids(sizes, moves)
    db.register(keys, dhash, len(ids), "experiment scale")
    done = {key: db.done_trials(key, dhash) for key in keys}
    wanted = {
        key: {i for i in ids if key.spec.name not in MEMORY_PLANNERS or i.startswith(UNKNOWN_MAP_KINDS)} for key in keys
    }
    planners: dict[SpecKey, Planner] = {}
    if any(wanted[k] - done[k] for k in keys):
        for trial in trials(sizes, moves, seed):
            for key in keys:
                if trial.trial_id in done[key] or trial.trial_id not in wanted[key]:
                    continue
                planner = planners.get(key)
                if planner is None:
                    planner = planners[key] = _warm(key.spec)
                progress(f"{key.label} {trial.trial_id}")
                db.add(key, dhash, [_measure(key.spec.name, planner, trial)])
    return [_row(key, o) for key in keys for o in db.outcomes(key, dhash)]


def _warm(spec: PlannerSpec) -> Planner:
    """A planner whose one-off set-up is done (compiled kernels loaded, one tiny trial solved)."""
    load_kernels(force=True)
    planner = spec.build()
    tiny = HexMap(np.zeros((8, 8), dtype=bool))
    run_trial(planner, Trial(tiny, (1, 1), (6, 6), 0, "warm-up", 0))
    return planner


def _measure(name: str, planner: Planner, trial: Trial) -> TrialOutcome:
    """Solve ``trial`` timed in CPU seconds (the planner alone; offline planners warm on the map).

    Then once more through the checked trial runner for the stored outcome, under ``tracemalloc``
    for the unknown-map planners (their peak memory); astar-hex's rows carry the peers' times.
    """
    problem = Problem(trial.hexmap, trial.start, trial.goal, trial_seed(trial.trial_id))
    if planner.knows_map:
        planner.plan(problem)  # untimed: the map's work arrays are allocated once, reused by every query
    t0 = time.process_time()
    planner.plan(problem)
    extra: dict[str, Any] = {"cpu_s": time.process_time() - t0, "optimal": trial.optimal_length}
    traced = name in MEMORY_PLANNERS
    if traced:
        tracemalloc.start()
    outcome = run_trial(planner, trial)
    if traced:
        extra["peak_mb"] = tracemalloc.get_traced_memory()[1] / 1e6
        tracemalloc.stop()
    if name == "astar-hex":
        extra.update(_peers(trial))
    return dataclasses.replace(outcome, details={**outcome.details, **extra})


def _peers(trial: Trial) -> dict[str, float | None]:
    """The same query on scipy's C BFS (whole map from the start) and networkx's A* (CPU seconds)."""
    from scipy.sparse.csgraph import breadth_first_order

    hexmap = trial.hexmap
    n = hexmap.width * hexmap.height
    graph = _graph(hexmap)
    s = hexmap.index(trial.start)
    t0 = time.process_time()
    breadth_first_order(graph, s, directed=True, return_predecessors=False)
    out: dict[str, float | None] = {"scipy_bfs_s": time.process_time() - t0, "networkx_s": None}
    try:
        import networkx as nx  # the bench-peers extra
    except ImportError:
        return out
    if n <= NETWORKX_MAX_CELLS:
        g = nx.Graph()
        coo = graph.tocoo()
        g.add_edges_from(zip(coo.row.tolist(), coo.col.tolist(), strict=True))
        w = hexmap.width

        def hex_h(a: int, b: int) -> int:
            return distance((a % w, a // w), (b % w, b // w))

        t0 = time.process_time()
        nx.astar_path(g, s, hexmap.index(trial.goal), heuristic=hex_h)
        out["networkx_s"] = time.process_time() - t0
    return out


def _row(key: SpecKey, o: dict[str, Any]) -> ScaleRow:
    scen, _, _ = o["trial_id"].partition("#")
    kind_n, _, pair = scen.partition(":")
    kind, _, n = kind_n.rpartition("-")
    d = o["details"]
    moves = d.get("moves", o["path_length"] or 0) if key.spec.name in MEMORY_PLANNERS else (o["path_length"] or 0)
    return ScaleRow(
        key.spec.name, kind, int(n), pair, int(d.get("optimal", 0)), bool(o["success"]), int(moves or 0),
        float(d["cpu_s"]), d.get("peak_mb"), d.get("scipy_bfs_s"), d.get("networkx_s"),
    )  # fmt: skip


def slope(xs: list[float], ys: list[float]) -> float | None:
    """Least-squares exponent ``p`` of ``y ≈ c · x^p`` (None with fewer than two distinct x)."""
    pts = [(math.log(x), math.log(y)) for x, y in zip(xs, ys, strict=True) if x > 0 and y > 0]
    if len({p[0] for p in pts}) < 2:
        return None
    lx, ly = np.array(pts).T
    return float(np.polyfit(lx, ly, 1)[0])


def summary(rows: list[ScaleRow]) -> dict[str, Any]:
    """The experiment's figures: exponents, per-move and per-query costs, memory, peer ratios."""
    by = {r.planner for r in rows}
    out: dict[str, Any] = {"exponents": {}, "largest": {}, "ratios": {}}
    for p in sorted(by):
        mine = [r for r in rows if r.planner == p and r.success]
        fixed = [r for r in mine if r.pair == "fixed" and r.kind == "random"]
        series = [r for r in mine if r.pair.startswith("moves-")]
        out["exponents"][p] = {
            "time_vs_cells_fixed_length": slope([r.cells for r in fixed], [r.cpu_s for r in fixed]),
            "time_vs_moves": slope([r.moves for r in series], [r.cpu_s for r in series]),
        }
        big = max((r.n for r in mine), default=0)
        largest = [r for r in mine if r.n == big]
        peaks = [r.peak_mb for r in largest if r.peak_mb is not None]
        short = [r.cpu_s * 1000 for r in largest if r.pair == "short"]
        out["largest"][p] = {
            "n": big,
            "ms_per_move_median": float(np.median([r.per_move_ms for r in mine])) if mine else None,
            "short_query_ms_median": float(np.median(short)) if short else None,
            "peak_mb_max": max(peaks) if peaks else None,
        }
    hexrows = [r for r in rows if r.planner == "astar-hex" and r.success and r.scipy_bfs_s]
    for kind in KINDS:
        mine = [r for r in hexrows if r.kind == kind and r.pair == "long"]
        out["ratios"][kind] = {
            "scipy_bfs_over_astar_hex": _median_ratio([(r.scipy_bfs_s, r.cpu_s) for r in mine]),
            "networkx_over_astar_hex": _median_ratio([(r.networkx_s, r.cpu_s) for r in mine if r.networkx_s]),
        }
    return out


def _median_ratio(pairs: list[tuple[float | None, float]]) -> float | None:
    ratios = [a / b for a, b in pairs if a is not None and b > 0]
    return float(np.median(ratios)) if ratios else None


def print_summary(console: Any, rows: list[ScaleRow], figures: dict[str, Any]) -> None:
    """Rich tables: CPU time per size and planner (long pairs), the exponents, memory and peer ratios."""
    from rich.table import Table

    sizes = sorted({r.n for r in rows})
    table = Table(title="CPU per trial (long pairs, median over map kinds): ms, and ms per move")
    table.add_column("planner")
    for n in sizes:
        table.add_column(f"{n}²", justify="right")
    for p in sorted({r.planner for r in rows}):
        cells = []
        for n in sizes:
            mine = [r for r in rows if r.planner == p and r.n == n and r.pair == "long" and r.success]
            if not mine:
                cells.append("-")
                continue
            ms = float(np.median([r.cpu_s * 1000 for r in mine]))
            cells.append(f"{ms:.2f} ({float(np.median([r.per_move_ms for r in mine])):.3f}/move)")
        table.add_row(p, *cells)
    console.print(table)
    fits = Table(title="Fitted exponents, per-move cost, short queries and peak memory on the largest maps")
    for col in ("planner", "time~cells^p (fixed 100 moves)", "time~moves^p", "ms/move", "short query ms", "peak MB"):
        fits.add_column(col, justify="left" if col == "planner" else "right")

    def fmt(x: float | None, spec: str = ".3f") -> str:
        return "-" if x is None else format(x, spec)

    for p, e in figures["exponents"].items():
        big = figures["largest"][p]
        fits.add_row(
            p, fmt(e["time_vs_cells_fixed_length"]), fmt(e["time_vs_moves"]), fmt(big["ms_per_move_median"], ".4f"),
            fmt(big["short_query_ms_median"], ".4f"), fmt(big["peak_mb_max"], ".1f"),
        )  # fmt: skip
    console.print(fits)
    peers = Table(title="Peers on the same long queries: peer CPU / astar-hex CPU (>1: astar-hex is faster)")
    for col in ("map kind", "scipy C BFS (whole map)", f"networkx A* (maps ≤ {NETWORKX_MAX_CELLS} cells)"):
        peers.add_column(col, justify="left" if col == "map kind" else "right")
    for kind, r in figures["ratios"].items():
        peers.add_row(kind, fmt(r["scipy_bfs_over_astar_hex"], ".2f"), fmt(r["networkx_over_astar_hex"], ".1f"))
    console.print(peers)
