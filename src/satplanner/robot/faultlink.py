"""A deliberately bad network between the Controller and the robot, for fault tests and figures.

:class:`FaultyLink` is a UDP relay on loopback: the Controller talks to the relay, the relay
talks to the robot, and every datagram in either direction may be dropped, duplicated,
delayed behind the next one (reordered) or corrupted, with seeded probabilities. An attacker
on the path is a ``tamper`` function: it sees every datagram that survived the faults and says
what to deliver instead, in either direction (reflections, replays, forged notices); ``drop``
blacks a direction out entirely; :attr:`FaultyLink.recorded` keeps the latest datagrams of each
direction for replays.
"""

from __future__ import annotations

import random
import socket
import threading
import time
from collections import Counter, deque
from collections.abc import Callable
from dataclasses import dataclass

Address = tuple[str, int]
Tamper = Callable[[str, bytes], list[tuple[str, bytes]]]
"""``tamper(direction, data)`` → the datagrams to deliver instead, as (direction, data); "up" is to the robot."""


@dataclass(frozen=True)
class Faults:
    """Per-datagram probabilities of each fault (applied independently, in both directions)."""

    loss: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    corrupt: float = 0.0
    hold: float = 0.05
    """Seconds a reordered datagram waits at most for a later one to overtake it."""


class FaultyLink:
    """Relay from :attr:`address` to ``target`` with :class:`Faults`; the first sender is the client."""

    def __init__(self, target: Address, faults: Faults, seed: int = 0, tamper: Tamper | None = None) -> None:
        self.target = target
        self.faults = faults
        self.tamper = tamper
        self.drop: set[str] = set()
        """Directions ("up", "down") whose every datagram is lost, while listed (a blackout)."""
        self.recorded: dict[str, deque[bytes]] = {"up": deque(maxlen=4096), "down": deque(maxlen=4096)}
        self.rng = random.Random(seed)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.01)
        self.client: Address | None = None
        self.held: dict[str, tuple[float, bytes]] = {}
        self.counts: Counter[str] = Counter()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="faulty-link", daemon=True)
        self._thread.start()

    @property
    def address(self) -> Address:
        """Where the Controller should send (host, port)."""
        host, port = self.sock.getsockname()[:2]
        return host, port

    def stop(self) -> None:
        """Stop relaying and release the socket."""
        self._stop.set()
        self._thread.join(timeout=5)
        self.sock.close()

    def _loop(self) -> None:
        while not self._stop.is_set():
            try:
                data, source = self.sock.recvfrom(65536)
            except TimeoutError:
                data, source = b"", None
            except OSError:
                if self._stop.is_set():
                    return
                continue  # e.g. ICMP port unreachable while the robot restarts
            if source is not None:
                if source[:2] == self.target:
                    self._relay("down", data)
                else:
                    self.client = source[:2]
                    self._relay("up", data)
            self._flush(time.monotonic())

    def inject(self, direction: str, data: bytes) -> None:
        """Deliver ``data`` in ``direction`` now, as an attacker on the path would."""
        self.counts[f"{direction}:injected"] += 1
        self._send(direction, data)

    def _relay(self, direction: str, data: bytes) -> None:
        f, rng = self.faults, self.rng
        self.counts[f"{direction}:in"] += 1
        self.recorded[direction].append(data)
        if direction in self.drop:
            self.counts[f"{direction}:blacked-out"] += 1
            return
        if rng.random() < f.loss:
            self.counts[f"{direction}:lost"] += 1
            return
        if rng.random() < f.corrupt:
            self.counts[f"{direction}:corrupted"] += 1
            flipped = bytearray(data)
            for _ in range(1 + rng.randrange(3)):
                flipped[rng.randrange(len(flipped))] ^= 1 << rng.randrange(8)
            data = bytes(flipped)
        copies = 2 if rng.random() < f.duplicate else 1
        self.counts[f"{direction}:duplicated"] += copies - 1
        if direction not in self.held and rng.random() < f.reorder:
            self.counts[f"{direction}:reordered"] += 1
            self.held[direction] = (time.monotonic() + f.hold, data)
            copies -= 1
        for _ in range(copies):
            self._deliver(direction, data)
        if direction in self.held and self.held[direction][1] is not data:
            self._deliver(direction, self.held.pop(direction)[1])

    def _flush(self, now: float) -> None:
        for direction, (due, data) in list(self.held.items()):
            if now >= due:
                del self.held[direction]
                self._deliver(direction, data)

    def _deliver(self, direction: str, data: bytes) -> None:
        if self.tamper is None:
            return self._send(direction, data)
        for where, out in self.tamper(direction, data):
            self._send(where, out)
        return None

    def _send(self, direction: str, data: bytes) -> None:
        destination = self.target if direction == "up" else self.client
        if destination is None:
            return
        try:
            self.sock.sendto(data, destination)
        except OSError:
            self.counts[f"{direction}:send-failed"] += 1
