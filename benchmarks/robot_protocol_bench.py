"""The LAN protocol on loopback: round-trip times, and a 20-move path under packet loss.

    PYTHONPATH=src python benchmarks/robot_protocol_bench.py [--pings 500 --seeds 5 --out docs/img/robot-protocol.png]

The robot (kinematic, commands take no time, so only the protocol is measured) and the lossy
relay run in a child process, the Controller in this one, with the default timings. Prints
the heartbeat and command round-trip times, then for each loss rate (both directions) the
time to complete a 20-move path (80 cable commands), retransmissions, and whether every
command ran exactly once.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import statistics
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from satplanner.robot.actuators import KinematicActuators
from satplanner.robot.calibration import gait_model
from satplanner.robot.client import RobotClient
from satplanner.robot.commands import CableCommand
from satplanner.robot.controller import Controller, roll_path
from satplanner.robot.faultlink import Faults, FaultyLink
from satplanner.robot.server import RobotServer
from satplanner.world.hexgrid import neighbor

KEY = bytes.fromhex("70726f746f636f6c2d62656e63682d6b")
PATH = [(0, 0)]
for _d in (0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 0, 0, 1, 2, 3, 4, 5, 0):
    PATH.append(neighbor(PATH[-1], _d))


def robot_process(loss: float, seed: int, conn) -> None:
    """Child: serve a kinematic robot behind a relay losing ``loss`` of the datagrams; report executions."""
    model = gait_model()
    server = RobotServer(KinematicActuators(model, model.rest(model.robot.equilateral_faces[0])), KEY).start()
    link = FaultyLink(server.address, Faults(loss=loss), seed)
    conn.send(link.address)
    conn.recv()  # wait until the parent is done
    ids = [e.id for e in server.executed]
    conn.send((ids, dict(link.counts)))
    link.stop()
    server.stop()


def with_robot(loss: float, seed: int, job):
    parent, child = mp.Pipe()
    p = mp.Process(target=robot_process, args=(loss, seed, child), daemon=True)
    p.start()
    address = parent.recv()
    try:
        result = job(address)
    finally:
        parent.send("done")
        ids, counts = parent.recv()
        p.join(timeout=30)
    return result, ids, counts


def round_trips(address, pings: int) -> tuple[list[float], list[float]]:
    model = gait_model()
    client = RobotClient(address, KEY)
    client.connect()
    hb = [client.ping() for _ in range(pings)]
    cmd, face = [], client.face()
    for _ in range(pings // 10):
        roll = model.rolls(face)[0]
        for tip in roll.tips:
            start = time.perf_counter()
            outcome = client.execute(
                CableCommand.for_tip(model.robot.params, tip.cable, model.robot.is_equilateral(tip.face))
            )
            cmd.append(time.perf_counter() - start)
            face = outcome.face
    client.close()
    return hb, cmd


def drive(address) -> tuple[float, int, int]:
    model = gait_model()
    client = RobotClient(address, KEY)
    controller = Controller(client, model)
    start = time.perf_counter()
    roll_path(controller, PATH)
    elapsed = time.perf_counter() - start
    client.close()
    return elapsed, controller.finish()["moves_done"], client.retransmissions


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pings", type=int, default=500)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--out", default="docs/img/robot-protocol.png")
    args = ap.parse_args()

    (hb, cmd), _, _ = with_robot(0.0, 0, lambda a: round_trips(a, args.pings))
    hb_ms, cmd_ms = np.array(hb) * 1e3, np.array(cmd) * 1e3
    print(f"heartbeat round trip: median {np.median(hb_ms):.3f} ms, p95 {np.percentile(hb_ms, 95):.3f} ms "
          f"({len(hb)} pings)")  # fmt: skip
    print(f"cable command round trip (instant robot): median {np.median(cmd_ms):.3f} ms, "
          f"p95 {np.percentile(cmd_ms, 95):.3f} ms ({len(cmd)} commands)")  # fmt: skip

    losses = [0.0, 0.1, 0.2, 0.3]
    table = []
    for loss in losses:
        times, retx, complete, once = [], [], 0, 0
        for seed in range(args.seeds):
            (elapsed, moves, retransmissions), ids, _ = with_robot(loss, seed, drive)
            times.append(elapsed)
            retx.append(retransmissions)
            complete += moves == len(PATH) - 1
            once += ids == list(range(1, len(ids) + 1))
        table.append((loss, times))
        print(f"loss {loss:.0%}: 20-move path in {statistics.mean(times):.2f} ± {statistics.stdev(times):.2f} s "
              f"(min {min(times):.2f}, max {max(times):.2f}), {statistics.mean(retx):.1f} retransmissions, "
              f"completed {complete}/{args.seeds}, every command once {once}/{args.seeds}")  # fmt: skip

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4))
    bins = np.logspace(np.log10(min(hb_ms.min(), cmd_ms.min())), np.log10(max(hb_ms.max(), cmd_ms.max())), 50)
    ax.hist(hb_ms, bins=bins, alpha=0.7, label="heartbeat")
    ax.hist(cmd_ms, bins=bins, alpha=0.7, label="cable command (instant robot)")
    ax.set_xscale("log")
    ax.set_xlabel("round trip on loopback (ms)")
    ax.set_ylabel("count")
    ax.legend(fontsize=8)
    bx.boxplot([t for _, t in table], tick_labels=[f"{loss:.0%}" for loss, _ in table])
    bx.set_xlabel("datagram loss (each direction)")
    bx.set_ylabel("time for a 20-move path (s)")
    bx.set_title(f"80 cable commands, {args.seeds} seeds per loss rate", fontsize=10)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
