"""Table I and Table II computed from the results database, and their renderings.

Rows are always computed from stored trials (never from in-memory results), so the table
``satplanner bench`` prints and the one ``satplanner table DB`` rebuilds are the same.
Table I follows the paper's row order and family grouping; planners the paper lacks
(``astar-hex``, ``dstar-lite``, ...) come after the paper's rows of their family. The
paper's own numbers (:mod:`satplanner.bench.paper`) sit in a separate column group.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rich.markup import escape
from rich.table import Table

from satplanner.bench.ablation import ablation_of
from satplanner.bench.execution import ExecutionStats, execution_cells, execution_headers, execution_stats
from satplanner.bench.llm_usage import LLMUsage, llm_usage, usage_cells, usage_headers
from satplanner.bench.metrics import MeanCI, PlannerMetrics, summarize
from satplanner.bench.paper import PAPER_ORDER, TABLE_I, TABLE_II, PaperRow
from satplanner.bench.specs import SpecKey
from satplanner.bench.store import ResultsDB, RunInfo
from satplanner.errors import InputError
from satplanner.planners.base import FAMILIES
from satplanner.planners.registry import planner_names
from satplanner.spec import Spec, format_options, format_value

FAMILY_TITLES = {
    "search-based": "Search-based",
    "sample-based": "Sample-based",
    "real-time": "Real-time",
    "learning-based": "Learning-based",
    "proposed": "Proposed",
}


@dataclass(frozen=True)
class TableRow:
    """One planner spec's measured metrics with the paper's row beside it."""

    key: SpecKey
    metrics: PlannerMetrics
    paper: PaperRow | None
    ablation: str | None = None
    llm: LLMUsage | None = None
    """An LLM row's attribution and usage (:mod:`satplanner.bench.llm_usage`); None for other planners."""
    execution: ExecutionStats | None = None
    """A robot row's execution figures (:mod:`satplanner.bench.execution`); None on the grid simulator."""

    def to_dict(self, dataset_hash: str) -> dict[str, Any]:
        """JSON row: the metrics' fields (``planner`` is the spec label) plus key, family and the paper's row."""
        paper = None
        if self.paper is not None:
            paper = {
                "method": self.paper.method,
                "success_rate": self.paper.success_rate,
                "path_length": self.paper.path_length,
                "search_space": self.paper.search_space,
                "weighted_search_space": self.paper.weighted_search_space,
            }
        extra: dict[str, Any] = {
            "name": self.key.spec.name,
            "options": {k: format_value(v) if isinstance(v, Spec) else v for k, v in self.key.spec.options},
            "family": self.key.family,
            "config_hash": self.key.config_hash,
            "prompt_version": self.key.prompt_version,
            "dataset_hash": dataset_hash,
            "paper": paper,
        }
        if self.ablation is not None:
            extra["ablation"] = self.ablation
        if self.llm is not None:
            extra["llm"] = self.llm.to_dict()
        if self.key.executor != "grid":
            extra["executor"] = self.key.executor
            extra["execution"] = None if self.execution is None else self.execution.to_dict()
        return {**self.metrics.to_dict(), **extra}


@dataclass(frozen=True)
class BenchTable:
    """A computed table: Table I (``kind="table1"``) or Table II (``kind="table2"``)."""

    kind: str
    dataset_hash: str
    dataset_trials: int
    rows: list[TableRow]

    @property
    def on_robot(self) -> bool:
        """True when some row ran on a simulated robot: the table then has the execution columns."""
        return any(r.key.executor != "grid" for r in self.rows)

    def to_json(self) -> list[dict[str, Any]]:
        """The ``--json`` output: one object per planner spec."""
        return [r.to_dict(self.dataset_hash) for r in self.rows]


def compute_table(db: ResultsDB, run: RunInfo, price_in: float = 0.0, price_out: float = 0.0) -> BenchTable:
    """The table of a recorded run from its stored trials (specs with no stored trial are left out).

    LLM rows also get their attribution and usage, costed at ``price_in`` / ``price_out`` (USD per
    million tokens) when given, else at the prices stored with the trials.
    """
    records = [r for k in run.keys for r in db.records(k, run.dataset_hash)]
    by_label = {m.planner: m for m in summarize(records)}
    rows = []
    for key in run.keys:
        if key.label not in by_label:
            continue
        ablation = ablation_of(key.spec) if run.kind == "table2" else None
        paper = TABLE_II.get(ablation or "") if run.kind == "table2" else TABLE_I.get(key.spec.name)
        usage = None
        if key.network_bound or _prompts_a_model(key):
            details = [o["details"] for o in db.outcomes(key, run.dataset_hash)]
            usage = llm_usage(details, price_in, price_out)
        execution = None
        if key.executor != "grid":
            execution = execution_stats([o["details"] for o in db.outcomes(key, run.dataset_hash)])
        rows.append(TableRow(key, by_label[key.label], paper, ablation, usage, execution))
    if run.kind == "table1":
        rows.sort(key=_table1_order)
    return BenchTable(run.kind, run.dataset_hash, db.dataset_trials(run.dataset_hash), rows)


def _prompts_a_model(key: SpecKey) -> bool:
    """True for a spec whose reasoner is an LLM reasoner (``replay`` included, which sends nothing)."""
    name = key.config.get("reasoner")
    if not isinstance(name, str):
        return False
    from satplanner.agent.reasoner import reasoner_class, reasoner_names  # only SATPlanner's specs name one

    return name in reasoner_names() and reasoner_class(name).is_llm


def _table1_order(row: TableRow) -> tuple[int, int]:
    return table1_position(row.key.spec.name, row.key.family)


def table1_position(name: str, family: str) -> tuple[int, int]:
    """Sort key of a planner in Table I: the paper's family order, then its row order, then registry order."""
    group = FAMILIES.index(family) if family in FAMILIES else len(FAMILIES)
    names = planner_names()
    if name in PAPER_ORDER:
        within = PAPER_ORDER.index(name)
    else:
        within = len(PAPER_ORDER) + (names.index(name) if name in names else len(names))
    return group, within


# --- cell formatting ----------------------------------------------------------------------------


def _pct(x: float | None) -> str:
    return "/" if x is None else f"{100 * x:.1f}%"


def _success(m: PlannerMetrics) -> str:
    lo, hi = m.success_ci
    return f"{100 * m.success_rate:.1f}% [{100 * lo:.1f}, {100 * hi:.1f}]"


def _mean(ci: MeanCI | None, digits: int = 2) -> str:
    if ci is None:
        return "/"
    return f"{ci.mean:.{digits}f} ± {(ci.high - ci.low) / 2:.{digits}f}"


def _num(x: float | None, digits: int = 2) -> str:
    return "/" if x is None else f"{x:.{digits}f}"


def _ms(ci: MeanCI | None) -> str:
    return "/" if ci is None else f"{1000 * ci.mean:.2f}"


def _common(m: PlannerMetrics) -> str:
    c = m.common_path_length
    return "/" if c is None else f"{c.mean:.2f} (n={c.n})"


def _failures(m: PlannerMetrics) -> str:
    return ", ".join(f"{k} {v}" for k, v in m.failure_kinds.items()) or "-"


def _cells(t: BenchTable, row: TableRow) -> tuple[list[str], list[str]]:
    """(our cells, the paper's cells) of a row, in column order."""
    m, p = row.metrics, row.paper
    if t.kind == "table1":
        ours = [
            _success(m),
            _mean(m.path_length),
            _mean(m.search_space),
            _num(m.weighted_search_space, 1),
            _common(m),
            _ms(m.wall_time_s),
        ]
        paper = (
            [_pct(p.success_rate), _num(p.path_length), _num(p.search_space), _num(p.weighted_search_space)]
            if p
            else ["—"] * 4
        )
    else:
        ours = [_success(m), _mean(m.path_length), _mean(m.search_space), _ms(m.wall_time_s)]
        paper = [_pct(p.success_rate), _num(p.path_length), _num(p.search_space)] if p else ["—"] * 3
    if row.llm is not None and row.llm.fallback_share > 0:
        ours[0] += f" · rule fallback {100 * row.llm.fallback_share:.0f}%"  # whose success it is
    if t.on_robot:
        ours += execution_cells(row.execution)
    return ours, paper


def _headers(t: BenchTable) -> tuple[list[str], list[str]]:
    robot = execution_headers() if t.on_robot else []
    if t.kind == "table1":
        ours = ["Success [95% CI]", "Path length", "Search space", "Weighted SS", "Common path", "ms/trial"]
        return ours + robot, ["Success", "Path length", "Search space", "Weighted SS"]
    ours = ["Success [95% CI]", "Path length", "Search space", "ms/trial"]
    return ours + robot, ["Success", "Path length", "Search space"]


def _first_column(
    t: BenchTable, row: TableRow, previous: TableRow | None, text: Callable[[str], str] = escape
) -> list[str]:
    """The row's group (family or ablation) and label, passed through ``text`` (rich's escape by default)."""
    label = text(row.key.label)  # user text (planner options): never markup
    if t.kind == "table2":
        return [text(row.paper.method) if row.paper else label, label]
    family = text(FAMILY_TITLES.get(row.key.family, row.key.family))
    show = previous is None or previous.key.family != row.key.family
    return [family if show else "", label]


def _title(t: BenchTable) -> str:
    what = "Table I — planners" if t.kind == "table1" else "Table II — SATPlanner ablations"
    n = max((r.metrics.trials for r in t.rows), default=0)
    return f"{what} on {n} of {t.dataset_trials} trials (dataset {t.dataset_hash[:12]})"


@dataclass(frozen=True)
class TextTable:
    """A table's title, headers, rows and caption as plain text, escaped for no format: for renderings that escape
    for their own (the HTML report), with the same columns and cells as the terminal's and the Markdown table."""

    title: str
    headers: list[str]
    """The group and planner columns, ours, then the paper's (``paper: ...``)."""
    paper_columns: int
    """How many of the last columns are the paper's."""
    rows: list[list[str]]
    labels: list[str]
    """Each row's spec label."""
    caption: list[str]


def text_table(t: BenchTable) -> TextTable:
    """The table as plain text cells (see :class:`TextTable`)."""
    ours, paper = _headers(t)
    first = ["Family" if t.kind == "table1" else "Ablation", "Planner"]
    rows, previous = [], None
    for row in t.rows:
        mine, theirs = _cells(t, row)
        rows.append([*_first_column(t, row, previous, str), *mine, *theirs])
        previous = row
    headers = first + ours + [f"paper: {h}" for h in paper]
    return TextTable(_title(t), headers, len(paper), rows, [r.key.label for r in t.rows], _caption(t).splitlines())


def rich_table(t: BenchTable) -> Table:
    """The table for the terminal; the paper's numbers in their own column group on the right."""
    ours, paper = _headers(t)
    table = Table(title=_title(t), caption=_caption(t), header_style="bold", caption_justify="left")
    table.add_column("Family" if t.kind == "table1" else "Ablation", style="dim")
    table.add_column("Planner", style="bold")
    for h in ours:
        table.add_column(h, justify="right")
    for h in paper:
        table.add_column(f"paper: {h}", justify="right", style="cyan", header_style="bold cyan")
    previous = None
    for row in t.rows:
        if t.kind == "table1" and previous is not None and previous.key.family != row.key.family:
            table.add_section()
        mine, theirs = _cells(t, row)
        table.add_row(*_first_column(t, row, previous), *mine, *theirs)
        previous = row
    return table


def _caption(t: BenchTable) -> str:
    first = "Means over successful trials ± 95% CI half-width"
    if t.kind == "table1":
        first += (
            "; Weighted SS = mean search space × mean path length; "
            "Common path = mean length on the trials every listed planner solved; '/' = not applicable"
        )
    lines = [first + ".", "Columns 'paper:' are the paper's published numbers (its own dataset and LLM), not ours."]
    if t.on_robot:
        lines.append(
            "Rows NAME@EXECUTOR ran on a simulated robot: rolls per move, the measured centre's deviation from "
            "the hex path (L = strut lengths), moves that arrived in another cell than intended."
        )
    failures = [f"{r.key.label}: {_failures(r.metrics)}" for r in t.rows if r.metrics.failure_kinds]
    if failures:
        lines.append("Failures by kind — " + "; ".join(failures))
    return "\n".join(lines)


def llm_rich_table(t: BenchTable) -> Table | None:
    """The LLM rows' attribution and usage, for the terminal (None when the table has no LLM row)."""
    rows = [r for r in t.rows if r.llm is not None]
    if not rows:
        return None
    table = Table(title="LLM rows: who decided, calls, tokens, latency, cost", header_style="bold")
    table.add_column("Planner", style="bold")
    for h in usage_headers():
        table.add_column(h, justify="right")
    for r in rows:
        assert r.llm is not None
        table.add_row(r.key.label, *usage_cells(r.llm))
    return table


def llm_markdown(t: BenchTable) -> str:
    """The LLM rows' attribution and usage as Markdown ('' when the table has no LLM row)."""
    rows = [r for r in t.rows if r.llm is not None]
    if not rows:
        return ""
    header = ["Planner", *usage_headers()]
    lines = ["", "**LLM rows**", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join([f"`{r.key.label}`", *usage_cells(r.llm)]) + " |" for r in rows if r.llm]
    return "\n".join(lines) + "\n"


def markdown_table(t: BenchTable) -> str:
    """The table as GitHub Markdown, with the same columns and caption."""
    text = text_table(t)
    lines = [f"**{text.title}**", "", "| " + " | ".join(text.headers) + " |", "|" + "---|" * len(text.headers)]
    for group, label, *cells in text.rows:
        lines.append("| " + " | ".join([group, f"`{label}`", *cells]) + " |")
    lines += ["", *text.caption]
    return "\n".join(lines) + "\n" + llm_markdown(t)


def csv_table(t: BenchTable) -> str:
    """The table as CSV: one line per spec, every JSON field flattened (CIs as low/high columns)."""
    out = io.StringIO()
    rows = [_flatten(d) for d in t.to_json()]
    fields = list(dict.fromkeys(k for r in rows for k in r))
    writer = csv.DictWriter(out, fieldnames=fields, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return out.getvalue()


TRIAL_COLUMNS = (
    "planner", "name", "options", "family", "config_hash", "prompt_version", "dataset_hash", "trial_id",
    "success", "path_length", "search_space", "wall_time_s", "failure_kind", "failure_reason",
)  # fmt: skip
"""The columns of a per-trial row (:func:`trial_rows`, ``table --csv`` / ``--parquet``)."""


def trial_rows(db: ResultsDB, pairs: list[tuple[SpecKey, str]]) -> list[dict[str, Any]]:
    """Every stored trial of these (spec key, dataset) pairs, one flat dict each (:data:`TRIAL_COLUMNS`, ``options``
    as text): a run's :attr:`~satplanner.bench.store.RunInfo.pairs`, or a :mod:`~satplanner.bench.selection`'s."""
    rows = []
    for key, dataset in pairs:
        spec = {
            "planner": key.label,
            "name": key.spec.name,
            "options": format_options(key.spec.options),
            "family": key.family,
            "config_hash": key.config_hash,
            "prompt_version": key.prompt_version,
            "dataset_hash": dataset,
        }
        for o in db.outcomes(key, dataset):
            rows.append({**spec, **{c: o[c] for c in TRIAL_COLUMNS if c in o}, "success": bool(o["success"])})
    return rows


def write_trial_rows(rows: list[dict[str, Any]], path: Path) -> None:
    """Write per-trial rows as CSV, or as Parquet when ``path`` ends in ``.parquet`` (needs pyarrow)."""
    if path.suffix == ".parquet":
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            raise InputError("--parquet needs pyarrow: pip install 'satplanner[parquet]'") from None
        types = {"success": pa.bool_(), "path_length": pa.int64(), "search_space": pa.int64(),
                 "wall_time_s": pa.float64()}  # fmt: skip
        schema = pa.schema([(c, types.get(c, pa.string())) for c in TRIAL_COLUMNS])
        pq.write_table(pa.Table.from_pylist(rows, schema=schema), path)
        return
    with path.open("w", encoding="utf-8", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=TRIAL_COLUMNS, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)


def _flatten(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for k, v in d.items():
        name = f"{prefix}{k}"
        if k == "options":
            flat[name] = ",".join(f"{a}={b}" for a, b in v.items())
        elif isinstance(v, dict):
            flat.update(_flatten(v, name + "_"))
        elif isinstance(v, list) and len(v) == 2 and k.endswith("ci95"):
            flat[name + "_low"], flat[name + "_high"] = v
        elif v is None and k == "paper":
            continue
        else:
            flat[name] = v
    return flat
