"""``satplanner robot serve|drive|simulate`` and ``plan --execute sim``, end to end."""

from __future__ import annotations

import csv
import json
import os
import re
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from figure_checks import assert_real_figure
from satplanner.cli.main import app
from satplanner.errors import InputError
from satplanner.robot.keys import KEY_ENV

ROOT = Path(__file__).resolve().parents[2]
PATH = "0,0;1,0;2,0;2,1;2,2"
KEY = "7a5abb2d377cd5a97968af7c79e39c84"


def satplanner(*args: str, **kw) -> subprocess.Popen:
    """The CLI in a subprocess, without any robot key in its environment."""
    env = {k: v for k, v in os.environ.items() if k != KEY_ENV}
    env["PYTHONPATH"] = str(ROOT / "src")
    return subprocess.Popen([sys.executable, "-m", "satplanner", *args], env=env, text=True, **kw)


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_simulate_writes_the_trajectory_and_plot(tmp_path: Path) -> None:
    out, plot = tmp_path / "traj.csv", tmp_path / "traj.png"
    result = CliRunner().invoke(
        app, ["robot", "simulate", "--path", PATH, "--out", str(out), "--plot", str(plot), "--json"]
    )
    assert result.exit_code == 0, result.output
    metrics = json.loads(result.output.strip().splitlines()[0])
    assert metrics["moves_done"] == 4 and metrics["rolls_per_move"] == 2.0
    rows = list(csv.DictReader(out.read_text().splitlines()))
    assert {r["series"] for r in rows} == {"path", "predicted", "robot"}
    assert [(int(r["cell_x"]), int(r["cell_y"])) for r in rows if r["series"] == "path"][-1] == (2, 2)
    assert_real_figure(plot)


@pytest.mark.parametrize(
    ("args", "cause"),
    [
        (["--path", "0,0;2,0"], "broken"),
        (["--path", "0,0;x"], "bad --path"),
        (["--path", PATH, "--backend", "gazebo"], "unknown --backend"),
        (["--path", PATH, "--plot", "a.gif"], "--plot"),
    ],
)
def test_simulate_bad_input(tmp_path: Path, args: list[str], cause: str) -> None:
    result = CliRunner().invoke(app, ["robot", "simulate", "--out", str(tmp_path / "t.csv"), *args])
    assert isinstance(result.exception, InputError) and cause in str(result.exception)


def test_plan_execute_sim_adds_the_execution_metrics(tmp_path: Path) -> None:
    m = tmp_path / "s.map"
    m.write_text("type hex-odd-r\nheight 3\nwidth 4\nmap\n....\n.@@.\n....\n")
    result = CliRunner().invoke(app, ["plan", str(m), "--start", "0,0", "--goal", "3,2", "--execute", "sim", "--json"])
    assert result.exit_code == 0, result.output
    out = json.loads(result.output)
    assert out["success"] and out["execution"]["moves_done"] == out["path_length"]
    assert out["execution"]["rolls_per_move"] == 2.0 and out["execution"]["max_deviation"] < 0.5
    plain = CliRunner().invoke(app, ["plan", str(m), "--start", "0,0", "--goal", "3,2", "--json"])
    assert "execution" not in json.loads(plain.output)


def test_serve_refuses_to_start_without_a_key() -> None:
    p = satplanner("robot", "serve", "--bind", "127.0.0.1:0", stderr=subprocess.PIPE, stdout=subprocess.PIPE)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 2 and "no robot key" in err


def test_serve_and_drive_over_loopback(tmp_path: Path) -> None:
    key_file = tmp_path / "key"
    key_file.write_text(KEY + "\n")
    key_file.chmod(0o600)
    port = free_port()
    server = satplanner("robot", "serve", "--bind", f"127.0.0.1:{port}", "--key-file", str(key_file),
                        stderr=subprocess.PIPE)  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        assert server.stderr is not None
        while "serving" not in server.stderr.readline():
            assert time.monotonic() < deadline and server.poll() is None
        runner = CliRunner()
        ok = runner.invoke(app, ["robot", "drive", "--robot", f"127.0.0.1:{port}", "--path", PATH, "--key-file",
                                 str(key_file), "--json"])  # fmt: skip
        assert ok.exit_code == 0, ok.output
        report = json.loads(ok.output)
        assert report["moves_done"] == 4 and report["commands"] == 16 and report["stopped"] is None
        # the same with the key in the environment
        env = runner.invoke(
            app, ["robot", "drive", "--robot", f"127.0.0.1:{port}", "--path", "0,0;1,0"], env={KEY_ENV: KEY}
        )
        assert env.exit_code == 0, env.output
        other = "4c356cdb7e261546383e8ec66374a5ec"  # a good key, not the robot's
        wrong = satplanner("robot", "drive", "--robot", f"127.0.0.1:{port}", "--path", PATH, "--key", other,
                           stderr=subprocess.PIPE, stdout=subprocess.PIPE)  # fmt: skip
        _, err = wrong.communicate(timeout=60)
        assert wrong.returncode != 0 and "wrong key" in err
    finally:
        server.terminate()
        _, log = server.communicate(timeout=30)
    assert server.returncode == 0
    assert re.search(r"refused \d+ datagrams from 127\.0\.0\.1:\d+ in .*bad-signature \d+", log)
    assert "cables at rest" in log
