"""The fault table (docs/results/faults.md): every fault test records what it tried and what came of it.

Each test calls :func:`record` with a key from :data:`FAULTS`; rows go to a directory shared by
all pytest workers (``$SATPLANNER_FAULT_ROWS``, set by tests/conftest.py), and when a run has
recorded every fault (``pytest tests/faults`` or the whole suite) the table is rewritten from
them. The figures are counts fixed by the tests (not timings), so a run reproduces the file.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TABLE = ROOT / "docs" / "results" / "faults.md"
ROWS_ENV = "SATPLANNER_FAULT_ROWS"

FAULTS: dict[str, str] = {
    # robot link
    "flood-garbage": "Robot link: random garbage datagrams",
    "flood-bitflip": "Robot link: bit flips of genuine datagrams",
    "flood-truncated": "Robot link: truncated genuine datagrams",
    "flood-oversize": "Robot link: oversize datagrams (65 kB)",
    "flood-forged": "Robot link: forged tags in the live session",
    "replay-to-robot": "Robot link: Controller datagrams replayed to the robot",
    "replay-to-controller": "Robot link: robot datagrams replayed to the Controller",
    "reflect-robot": "Robot link: the robot's own datagrams reflected back to it",
    "reflect-controller": "Robot link: the Controller's own datagrams reflected back to it",
    "loss-20": "Robot link: 20% loss from the first datagram, both directions",
    "loss-40": "Robot link: 40% loss from the first datagram, both directions",
    "dup-reorder-20": "Robot link: 20% duplication and reordering",
    "dup-reorder-40": "Robot link: 40% duplication and reordering",
    "lost-last-ack": "Robot link: the answers to a move's last tip lost",
    "busy-then-free": "Robot link: Controller refused busy, robot freed later",
    "forged-notice": "Robot link: forged refusal notices during a correct-key handshake",
    "kill-controller": "Robot link: kill -9 of the Controller at every tip of a move, then recover and drive",
    "kill-robot": "Robot link: kill -9 of the robot mid-drive, restart, drive",
    "long-session": "Robot link: one 10,000-move session, then a new hello",
    "refusal-log": "Robot link: refusal log under a flood",
    "replayed-hellos": "Robot link: recorded hellos replayed after a restart, and after a busy",
    "blackout-counts": "Robot link: a 2.6 s blackout of the robot's answers mid-drive, after a recovery tip",
    "restart-counts": "Robot link: the robot restarted mid-move under navigate",
    "notice-shared-key": "Robot link: unknown-session notes forged by another robot holding the same key",
    "notice-own-key": "Robot link: unknown-session notes forged by a robot with its own key",
    "weak-keys": "Robot link: weak keys (odd-length hex, zeros, patterns, words, counting, text as hex)",
    # LLM
    "llm-bad-shapes": "LLM: every bad response shape",
    "llm-huge": "LLM: huge answers",
    "llm-hang": "LLM: a server that never answers",
    "llm-retry-after": "LLM: retry-after longer than the limit",
    # results database
    "db-bitflips": "Results database: bit flips",
    "db-truncated": "Results database: truncated file",
    "db-readonly": "Results database: read-only file and folder",
    "db-foreign": "Results database: foreign SQLite schema, not SQLite",
    "db-row-values": "Results database: one bit of a row's values flipped (success, path length, any byte of a row)",
    "db-disk-full": "Results database: the disk full during bench",
    "db-orphans": "Benchmark: parent killed -9, workers left",
    "plugin-faults": "Plugins: planners that raise, return None, return garbage, leave the map",
    "plugin-hangs": "Plugins: a planner whose plan() never returns, one whose constructor never returns, "
    "one that exits its process",
    "plugin-on-kinematic": "Plugins: a planner failing mid-drive on the kinematic robot",
    "plugin-on-mujoco": "Plugins: a planner failing mid-drive on the MuJoCo robot",
    "rl-policy-files": "RL: policy files that are text, a FIFO, a device, missing, the wrong arrays",
    # files
    "file-special": "Files: FIFO, /dev/zero, a directory as map or .scen",
    "file-numbers": "Files: .scen optimal length inf, 1e999, nan",
    "file-bom": "Files: UTF-8 byte-order mark in .map and .scen",
    "file-empty-scen": "Files: .scen with only its header",
    "file-map-path": "Files: .scen naming a map elsewhere, or a non-map file",
    "file-markup": "Files: rich markup in file names",
    "map-header-size": "Files: .map header of 10^12 columns or rows over one short row",
    "scen-climbing": "Files: .scen map paths climbing out (../../ok.map, ../../../../etc/passwd, a link out)",
    # map import and command-line input
    "import-special-image": "Map import: the image a FIFO, /dev/zero, a folder or over 64 MB",
    "import-hostile-values": "Map import: mode 5,000 deep, a 23-digit pixel, resolution 1e308 or 1e6, "
    "--cell-size 1e-9, a NUL in the image name, PNGs of 100 and 200 M pixels, a 5,000-digit number",
    "import-alias-bomb": "Map import: a YAML alias bomb (9 levels x 9 aliases), one alias",
    "import-origin": "Map import: origin .inf, .nan, 1e300, a map reaching past 10,000 km; a frame file's .inf",
    "spec-depth": "Planner spec nested 500 deep",
    "output-folders": "Command line: --out, --csv, --parquet, --markdown into a missing folder; "
    "--dask-scheduler 'not a url'",
    "view-hostile-text": "Trace page: <!--<script>, </script>, markup and entities in every text field",
}


def record(key: str, tried: int, outcome: str, lost: str = "nothing") -> None:
    """Record one row: ``tried`` times the fault was applied, what happened, what was lost."""
    assert key in FAULTS, f"add {key!r} to FAULTS in {__file__}"
    rows = os.environ.get(ROWS_ENV)
    if rows:
        Path(rows, f"{key}.json").write_text(json.dumps({"tried": tried, "outcome": outcome, "lost": lost}))


def render(rows: dict[str, dict[str, object]]) -> str:
    """The Markdown table of ``rows`` in the order of :data:`FAULTS`."""
    lines = [
        "# The fault suite",
        "",
        "Generated by `pytest tests/faults` (each test records its row; the file is rewritten when",
        "a run has recorded every fault). Loopback only, every loop bounded in count and time.",
        "",
        "| fault | times tried | outcome | anything lost |",
        "|---|---:|---|---|",
    ]
    for key, title in FAULTS.items():
        row = rows[key]
        lines.append(f"| {title} | {row['tried']:,} | {row['outcome']} | {row['lost']} |")
    return "\n".join(lines) + "\n"


def write_if_complete(directory: Path) -> bool:
    """Rewrite docs/results/faults.md if ``directory`` holds a row for every fault; whether it did."""
    rows = {p.stem: json.loads(p.read_text()) for p in directory.glob("*.json")}
    if set(rows) != set(FAULTS):
        return False
    text = render(rows)
    if not TABLE.exists() or TABLE.read_text() != text:
        TABLE.write_text(text)
    return True
