"""The scale experiment's figure: CPU time against map cells (long and fixed pairs) and against moves."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from satplanner.bench.scale import ScaleRow


def plot_scale(rows: list[ScaleRow], stem: Path) -> list[Path]:
    """Two log-log panels (time per query or trial against cells; time against moves); writes PNG and SVG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.8))
    planners = sorted({r.planner for r in rows})
    for p in planners:
        mine = [r for r in rows if r.planner == p and r.success]
        for pair, style in (("long", "-o"), ("fixed", "--s")):
            sizes = sorted({r.n for r in mine if r.pair == pair})
            if not sizes:
                continue
            ys = [float(np.median([r.cpu_s for r in mine if r.pair == pair and r.n == n])) for n in sizes]
            left.plot([n * n for n in sizes], ys, style, label=f"{p} ({pair})")
        series = sorted((r.moves, r.cpu_s) for r in mine if r.pair.startswith("moves-"))
        if series:
            right.plot(*zip(*series, strict=True), "-o", label=p)
    scipy_rows = sorted((r.cells, r.scipy_bfs_s) for r in rows if r.pair == "long" and r.scipy_bfs_s)
    if scipy_rows:
        cells = sorted({c for c, _ in scipy_rows})
        left.plot(cells, [np.median([t for c2, t in scipy_rows if c2 == c]) for c in cells], ":k", label="scipy C BFS")
    for ax, xlabel in ((left, "map cells"), (right, "moves (path length)")):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("CPU seconds per query / trial")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    left.set_title("against map area (long: ~width moves; fixed: 100 moves)")
    right.set_title("against moves (largest random map)")
    fig.tight_layout()
    out = [stem.with_suffix(".png"), stem.with_suffix(".svg")]
    for path in out:
        fig.savefig(path, dpi=120)
    plt.close(fig)
    return out
