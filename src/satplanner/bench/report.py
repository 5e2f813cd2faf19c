"""A results database as one self-contained HTML page (``satplanner report DB --out report.html``).

The page shows Table I and Table II of the latest run of each (or of the runs named) with the paper's
numbers beside (the cells of :func:`~satplanner.bench.tables.text_table`, the same as the terminal's) and
the LLM rows' usage; then, over every stored trial (or the named runs', :mod:`satplanner.bench.selection`,
said on the page), the path/cells trade-off (:mod:`satplanner.bench.tradeoff`, against A* on the full map
where it is stored), a per-trial scatter of search space against path length and a list of the trials, with
filters by planner, map and outcome (success or failure kind). Given the trials' scenario files, it adds the
LLM leaderboard (:mod:`satplanner.bench.leaderboard`, whose feasibility and distances need the maps). A
SATPlanner trace (``plan --trace``) given in ``traces`` is written as its trace view
(:mod:`satplanner.agent.trace_html`) beside the page and linked from the stored trials that drove its path
on its map with the reasoner and the agent's settings its header names.

The plots are hand-written SVG drawn by a few hundred lines of inline JavaScript, not a plotting library:
the page stays small (plotly's bundle alone would be about 3.5 MB per page) and needs no network, and two
scatters with log axes, tooltips and filters need nothing more. The data travels as JSON inside a
``<script type="application/json">`` with every ``<``, ``>`` and ``&`` written as a ``\\u`` escape, so no
stored text (a trial id, a spec label) can close the script; the script puts text in as text only.
"""

from __future__ import annotations

import html
import re
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path
from typing import Any
from urllib.parse import quote

import matplotlib

from satplanner.agent.trace import TraceView
from satplanner.agent.trace_html import embed_json, write_trace_html
from satplanner.bench.benchmark import scenario_files
from satplanner.bench.figures import planner_colour
from satplanner.bench.leaderboard import (
    BASELINES,
    BOARD_HEADERS,
    Outcome,
    board_cells,
    board_row,
    prompted_a_model,
    shortest_lengths,
)
from satplanner.bench.llm_usage import usage_cells, usage_headers
from satplanner.bench.selection import TABLE_KINDS, chosen_runs, select
from satplanner.bench.specs import SpecKey
from satplanner.bench.store import ResultsDB, RunInfo
from satplanner.bench.tables import BenchTable, compute_table, text_table
from satplanner.bench.tradeoff import REFERENCE, TradeoffPoint, cells_used, paper_points, tradeoff_point
from satplanner.errors import InputError
from satplanner.world.scenario import Trial, load_trials

TEMPLATE = "report_view.html"
"""The page (HTML, CSS and JavaScript, beside this module) with ``__TITLE__``, ``__BODY__`` and ``__DATA__``."""

TraceKey = tuple[str, tuple[tuple[int, int], ...]]
"""A trial as a trace knows it: the map's name and the path driven."""


@dataclass(frozen=True)
class TraceLink:
    """A trace's view, and the configuration the trace says it ran (its reasoner and the agent's settings)."""

    href: str
    reasoner: str
    settings: dict[str, Any]

    def fits(self, key: SpecKey) -> bool:
        """True when ``key`` is a SATPlanner configuration with this reasoner and these of the agent's settings."""
        config = key.config
        return (
            key.spec.name == "satplanner"
            and config.get("reasoner") == self.reasoner
            and all(config.get(name, value) == value for name, value in self.settings.items())
        )


@dataclass(frozen=True)
class ReportRun:
    """One run of the report: its record and, for Table I and II runs, its computed table."""

    info: RunInfo
    table: BenchTable | None


def report_runs(db: ResultsDB, run_ids: list[int] | None = None) -> list[ReportRun]:
    """The runs ``run_ids`` names, else the latest Table I and Table II runs the database holds."""
    if run_ids:
        infos = chosen_runs(db, run_ids, latest=False)
    else:
        latest = {info.kind: info for info in db.runs()}
        infos = [latest[kind] for kind in TABLE_KINDS if kind in latest]
    return [ReportRun(i, compute_table(db, i) if i.kind in TABLE_KINDS else None) for i in infos]


def map_of(trial_id: str) -> str:
    """The map a trial ran on, as its scenario file names it (``hex-0-007.map.scen#3`` -> ``hex-0-007.map``)."""
    scen = trial_id.rpartition("#")[0]
    return scen.removesuffix(".scen")


def trace_links(traces: Path, out: Path) -> dict[TraceKey, list[TraceLink]]:
    """Write every trace in the folder ``traces`` as its trace view beside ``out``; the links by trial."""
    paths = sorted(traces.glob("*.jsonl")) if traces.is_dir() else []
    if not paths:
        raise InputError("no trace (*.jsonl) in this folder", traces)
    folder = out.with_name(out.stem + "-traces")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot make the folder of the trace views: {exc.strerror}", folder) from None
    links: dict[TraceKey, list[TraceLink]] = {}
    for path in paths:
        view = TraceView(path)
        driven = tuple((int(x), int(y)) for x, y in (view.result or {}).get("path") or [view.start])
        page = write_trace_html(path, folder / (path.stem + ".html"))
        header = view.header
        link = TraceLink(f"{quote(folder.name)}/{quote(page.name)}", header["reasoner"], header.get("config") or {})
        links.setdefault((str(header["map"].get("name", "")), driven), []).append(link)
    return links


def _trace_of(key: SpecKey, row: dict[str, Any], links: dict[TraceKey, list[TraceLink]]) -> str | None:
    """The href of the first trace of this stored trial's map and driven path whose configuration fits ``key``."""
    driven = tuple((int(x), int(y)) for x, y in Outcome.from_stored(row).path)
    return next((link.href for link in links.get((map_of(row["trial_id"]), driven), []) if link.fits(key)), None)


def _colours(keys: list[SpecKey]) -> list[str]:
    """Each spec's colour: its planner's (as in every figure) for the first spec of a planner, then unused ones."""
    spare = [str(matplotlib.colors.to_hex(c)) for c in matplotlib.colormaps["tab20b"].colors]
    used: set[str] = set()
    out = []
    for key in keys:
        colour = planner_colour(key.spec.name)
        if colour in used:
            colour = next((c for c in spare if c not in used), colour)
        used.add(colour)
        out.append(colour)
    return out


def _trial_row(spec: int, maps: dict[str, int], row: dict[str, Any], trace: str | None) -> list[Any]:
    """One trial as the page's compact array (its script names the columns: ``SPEC``, ``MAP``, ``ID``, ...)."""
    kind = row["failure_kind"]
    return [
        spec, maps.setdefault(map_of(row["trial_id"]), len(maps)), row["trial_id"], int(bool(row["success"])),
        row["path_length"], row["search_space"], cells_used(row), round(1000 * row["wall_time_s"], 3),
        None if kind is None else kind.value, trace,
    ]  # fmt: skip


@dataclass(frozen=True)
class Stored:
    """The stored trials a page shows: (spec key, dataset) pairs, each pair's outcomes (read once), and which."""

    pairs: list[tuple[SpecKey, str]]
    outcomes: list[list[dict[str, Any]]]
    what: str
    """What the trials are, in words (:class:`~satplanner.bench.selection.Selection`)."""

    @classmethod
    def read(cls, db: ResultsDB, runs: list[RunInfo]) -> Stored:
        """The trials of ``runs``, or every stored trial when ``runs`` is empty."""
        chosen = select(db, runs)
        if not chosen.pairs:
            raise InputError("the database holds no trial (run satplanner bench first)", db.path)
        return cls(chosen.pairs, [db.outcomes(key, dataset) for key, dataset in chosen.pairs], chosen.what)


def page_data(stored: Stored, links: dict[TraceKey, list[TraceLink]]) -> dict[str, Any]:
    """What the page's script draws: specs, maps, trials and trade-off points."""
    maps: dict[str, int] = {}
    trials = []
    for i, ((key, _), rows) in enumerate(zip(stored.pairs, stored.outcomes, strict=True)):
        for row in rows:
            trials.append(_trial_row(i, maps, row, _trace_of(key, row, links)))
    keys = [key for key, _ in stored.pairs]
    return {
        "specs": [
            {"label": k.label, "name": k.spec.name, "colour": c} for k, c in zip(keys, _colours(keys), strict=True)
        ],
        "maps": list(maps),
        "trials": trials,
        "tradeoff": _tradeoff(stored),
    }


def _tradeoff(stored: Stored) -> list[dict[str, Any]]:
    """The trade-off points of every spec on a dataset where A* on the full map is stored, then the paper's."""
    reference = {d: i for i, (k, d) in enumerate(stored.pairs) if k.spec == REFERENCE}
    out = []
    for i, (key, dataset) in enumerate(stored.pairs):
        if dataset not in reference or i == reference[dataset]:
            continue
        point = tradeoff_point(key, stored.outcomes[i], stored.outcomes[reference[dataset]])
        if point is not None:
            out.append(_point(point, i))
    return out + [_point(p, None) for p in paper_points()]


def _point(p: TradeoffPoint, spec: int | None) -> dict[str, Any]:
    return {
        "spec": spec, "label": p.label, "detail": p.detail, "source": p.source, "x": p.cells_ratio,
        "y": p.path_ratio, "solved": p.solved, "trials": p.trials,
    }  # fmt: skip


def _html_table(headers: list[str], rows: list[list[str]], labels: list[str], paper: int = 0) -> str:
    """An HTML table of text cells (escaped); each row carries its spec label for the planner filter."""
    e = html.escape
    first_paper = len(headers) - paper
    head = "".join(f"<th{' class=paper' if i >= first_paper else ''}>{e(h)}</th>" for i, h in enumerate(headers))
    body = "".join(
        f'<tr data-planner="{e(label)}">'
        + "".join(f"<td{' class=paper' if i >= first_paper else ''}>{e(c)}</td>" for i, c in enumerate(row))
        + "</tr>"
        for row, label in zip(rows, labels, strict=True)
    )
    return f"<div class=wide><table class=bench><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table></div>"


def _table_section(run: ReportRun) -> str:
    """A Table I or II run's section: the table with the paper's columns, its caption and its LLM rows' usage."""
    assert run.table is not None
    t = text_table(run.table)
    e = html.escape
    parts = [f"<h2>{e(t.title)}</h2>", f"<p class=run>{e(_run_line(run.info))}</p>"]
    parts.append(_html_table(t.headers, t.rows, t.labels, t.paper_columns))
    parts += [f"<p class=caption>{e(line)}</p>" for line in t.caption]
    llm = [r for r in run.table.rows if r.llm is not None]
    if llm:
        parts.append("<h3>LLM rows: who decided, calls, tokens, latency, cost</h3>")
        cells = [[r.key.label, *usage_cells(r.llm)] for r in llm if r.llm is not None]
        parts.append(_html_table(["Planner", *usage_headers()], cells, [r.key.label for r in llm]))
    return "<section>" + "".join(parts) + "</section>"


def _run_line(info: RunInfo) -> str:
    """A run in one line: its id, kind, size, dataset, whether it finished, and the command that ran it."""
    state = "" if info.finished else ", unfinished"
    kind = TABLE_KINDS.get(info.kind, info.kind)
    specs = f"{len(info.keys)} planner specs, dataset {info.dataset_hash[:12]}{state}"
    return f"Run {info.run_id} ({kind}, {specs}): {info.command}"


def _leaderboards(stored: Stored, trials: dict[str, Trial]) -> str:
    """The LLM leaderboard of each dataset whose specs include A* on the full map and a model's row, over ``trials``.

    The oracle and random bounds are left out: they are not stored, ``satplanner experiment llm`` runs them.
    """
    astar = BASELINES[0]
    parts = []
    for dataset in dict.fromkeys(d for _, d in stored.pairs):
        mine = [(k, [Outcome.from_stored(o) for o in rows if o["trial_id"] in trials])
                for (k, d), rows in zip(stored.pairs, stored.outcomes, strict=True) if d == dataset]  # fmt: skip
        reference = next((outs for k, outs in mine if k.spec == astar and outs), None)
        if reference is None or not any(prompted_a_model(outs) for _, outs in mine):
            continue
        shortest = shortest_lengths(reference)
        rows = [board_row(k.label, outs, trials, shortest, "model" if prompted_a_model(outs) else "classical")
                for k, outs in mine if outs]  # fmt: skip
        title = f"LLM leaderboard on dataset {dataset[:12]} ({len(reference)} trials)"
        table = _html_table(list(BOARD_HEADERS), [board_cells(r) for r in rows], [r.label for r in rows])
        note = "<p class=note>The oracle and random bounds are not stored: satplanner experiment llm runs them.</p>"
        parts.append(f"<section><h2>{html.escape(title)}</h2>{table}{note}</section>")
    return "".join(parts)


def _leaderboard_note(stored: Stored) -> str:
    """Without scenario files: a line saying the leaderboard needs them, when some row called a model."""
    if not any(prompted_a_model([Outcome.from_stored(o) for o in rows]) for rows in stored.outcomes):
        return ""
    return "<p class=note>The LLM leaderboard needs the maps of the trials: give their scenario files (--scen).</p>"


def render_report(
    db: ResultsDB,
    runs: list[ReportRun],
    stored: Stored,
    links: dict[TraceKey, list[TraceLink]],
    trials: dict[str, Trial] | None,
) -> str:
    """The page's HTML: the tables of ``runs``, then ``stored``'s trials; with ``trials`` (by id), the leaderboard."""
    e = html.escape
    scope = "".join(f"<li>{e(_run_line(r.info))}</li>" for r in runs) or "<li>no Table I or II run</li>"
    body = (
        f"<p>The runs:</p><ul id=runs>{scope}</ul><p id=trials-read>The plots and the trials: {e(stored.what)}.</p>"
        + "".join(_table_section(r) for r in runs if r.table)
    )
    body += _leaderboard_note(stored) if trials is None else _leaderboards(stored, trials)
    template = files("satplanner.bench").joinpath(TEMPLATE).read_text(encoding="utf-8")
    values = {
        "TITLE": e(f"satplanner results: {db.path.name}"),
        "BODY": body,
        "DATA": embed_json(page_data(stored, links)),
    }
    return re.sub("__(TITLE|BODY|DATA)__", lambda m: values[m.group(1)], template)  # one pass: nothing filled is read


def write_report(
    db_path: Path,
    out: Path,
    run_ids: list[int] | None = None,
    traces: Path | None = None,
    scen: list[Path] | None = None,
    maps_root: Path | None = None,
) -> str:
    """Write the report of the database ``db_path`` to ``out`` (.html), traces' views beside it; returns which
    trials it shows, in words.

    ``scen`` (scenario files or folders) gives the trials' maps, for the LLM leaderboard; ``maps_root``: the folder
    those maps must lie in (default: each ``.scen``'s own, :func:`~satplanner.world.scenario.load_trials`).
    """
    if out.suffix.lower() not in (".html", ".htm"):
        raise InputError(f"--out must end in .html, got {out.name!r}")
    trials = None
    if scen:
        trials = {t.trial_id: t for f in scenario_files(scen) for t in load_trials(f, maps_root=maps_root)}
    with ResultsDB(db_path, create=False) as db:
        runs = report_runs(db, run_ids)
        stored = Stored.read(db, [r.info for r in runs] if run_ids else [])
        links = {} if traces is None else trace_links(traces, out)
        page = render_report(db, runs, stored, links, trials)
    try:
        out.write_text(page, encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot write the page: {exc.strerror}", out) from None
    return stored.what
