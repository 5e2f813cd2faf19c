"""A scripted OpenAI-compatible chat-completions server for tests (standard library only).

``FakeLLMServer(responder)`` listens on 127.0.0.1 (port 0: the OS picks a free one) and
answers ``POST /v1/chat/completions`` by calling ``responder(request)``, which returns a
:class:`Reply`: an answer, an HTTP error, a delay (for timeouts), or a dropped connection.
Every request is recorded (body and headers) so a test can check what the client sent.

Behaviours used by the tests are small responder factories at the bottom: ``greedy``
(answers sensibly from the prompt text alone), ``scripted`` (a fixed sequence), ``fenced``
(wraps another responder's answer in a code fence and prose), and ``queued`` (answers put in
by the test — the measurements feed it the ``rule`` reasoner's decisions). The server's
``reject_schema`` refuses structured output with a 400, and ``die_after`` makes it shut
itself down mid-trial.
"""

from __future__ import annotations

import json
import queue
import random
import re
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

from satplanner.llm.client import ClientOptions

Cell = tuple[int, int]

SECRET = "sk-test-SECRET-0123456789abcdef"
"""The API key the tests use; it must never show up in anything satplanner writes."""


def fast_options(url: str, **overrides: object) -> ClientOptions:
    """Client options for tests: one retry, 1 s timeout."""
    values: dict[str, object] = {"model": "fake-model", "base_url": url, "max_retries": 1, "timeout_s": 1.0}
    values.update(overrides)
    return ClientOptions(**values)  # type: ignore[arg-type]


@dataclass
class Request:
    """One received chat-completion request."""

    index: int
    body: dict[str, Any]
    headers: dict[str, str]

    @property
    def messages(self) -> list[dict[str, Any]]:
        return list(self.body.get("messages", []))

    @property
    def prompt(self) -> str:
        """Every message's content, joined (the text the model would read)."""
        return "\n".join(str(m.get("content", "")) for m in self.messages)

    @property
    def user(self) -> str:
        """The last user message."""
        users = [m for m in self.messages if m.get("role") == "user"]
        return str(users[-1]["content"]) if users else ""

    @property
    def schema_name(self) -> str | None:
        """The JSON-schema name of a structured-output request (``decision`` / ``summary``), if any."""
        rf = self.body.get("response_format") or {}
        return (rf.get("json_schema") or {}).get("name")

    @property
    def schema(self) -> dict[str, Any] | None:
        """The JSON schema the request asks the answer to follow, if any."""
        rf = self.body.get("response_format") or {}
        schema = (rf.get("json_schema") or {}).get("schema")
        return schema if isinstance(schema, dict) else None

    @property
    def kind(self) -> str:
        """``summary`` for a state-summary request, else ``decision``."""
        return "summary" if "STATE SUMMARY" in self.user else "decision"


@dataclass
class Reply:
    """What the server does with one request."""

    content: str | None = None
    status: int = 200
    delay_s: float = 0.0
    headers: dict[str, str] = field(default_factory=dict)
    reasoning: str | None = None
    error: str = "scripted error"
    drop: bool = False
    """Close the connection without answering."""
    finish_reason: str = "stop"
    body: bytes | None = None
    """Send exactly these bytes as the body (with ``status``), instead of a completion: bad responses."""


Responder = Callable[[Request], Reply]


class FakeLLMServer:
    """The scripted server; use as a context manager. ``url`` is the base URL (ends in /v1)."""

    def __init__(
        self, responder: Responder, *, reject_schema: bool = False, die_after: int | None = None, model: str = "fake"
    ) -> None:
        self.responder = responder
        self.reject_schema = reject_schema
        """Answer 400 to any request with a ``response_format`` (a server without structured output)."""
        self.die_after = die_after
        """Shut down on this request (0-based): the server dies mid-trial."""
        self.model = model
        self.requests: list[Request] = []
        self._lock = threading.Lock()
        self._httpd = _Server(("127.0.0.1", 0), _handler_for(self))
        self._thread = threading.Thread(target=self._httpd.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True)
        self._alive = False

    @property
    def port(self) -> int:
        return int(self._httpd.server_address[1])

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}/v1"

    def start(self) -> FakeLLMServer:
        self._thread.start()
        self._alive = True
        return self

    def stop(self) -> None:
        """Stop listening (idempotent): later requests get 'connection refused'."""
        with self._lock:
            alive, self._alive = self._alive, False
        if alive:
            self._httpd.shutdown()
            self._httpd.server_close()

    def __enter__(self) -> FakeLLMServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()
        self._thread.join(timeout=5)

    # --- request handling ----------------------------------------------------------------------

    def handle(self, body: dict[str, Any], headers: dict[str, str]) -> Reply:
        with self._lock:
            request = Request(len(self.requests), body, headers)
            self.requests.append(request)
        if self.die_after is not None and request.index >= self.die_after:
            self.stop()
            return Reply(drop=True)
        if self.reject_schema and body.get("response_format"):
            return Reply(status=400, error="response_format is not supported by this server")
        return self.responder(request)

    def completion(self, request_body: dict[str, Any], reply: Reply) -> dict[str, Any]:
        """The chat.completion JSON for ``reply`` (usage: an estimate of 4 characters per token)."""
        prompt_chars = sum(len(str(m.get("content", ""))) for m in request_body.get("messages", []))
        content = reply.content or ""
        message: dict[str, Any] = {"role": "assistant", "content": content}
        if reply.reasoning is not None:
            message["reasoning_content"] = reply.reasoning
        return {
            "id": f"chatcmpl-fake-{len(self.requests)}",
            "object": "chat.completion",
            "created": int(time.time()),
            "model": self.model,
            "choices": [{"index": 0, "finish_reason": reply.finish_reason, "message": message}],
            "usage": {
                "prompt_tokens": -(-prompt_chars // 4),
                "completion_tokens": -(-len(content) // 4),
                "total_tokens": -(-prompt_chars // 4) + -(-len(content) // 4),
            },
        }


class _Server(ThreadingHTTPServer):
    daemon_threads = True
    block_on_close = False

    def handle_error(self, request: Any, client_address: Any) -> None:
        """A client that gave up (timeout test) is not an error of the server."""


def _handler_for(server: FakeLLMServer) -> type[BaseHTTPRequestHandler]:
    class Handler(BaseHTTPRequestHandler):
        protocol_version = "HTTP/1.1"

        def log_message(self, format: str, *args: Any) -> None:
            """Silence the default access log on stderr."""

        def do_POST(self) -> None:
            length = int(self.headers.get("Content-Length") or 0)
            raw = self.rfile.read(length)
            if not self.path.rstrip("/").endswith("/chat/completions"):
                self._send(404, {"error": {"message": f"no route {self.path}"}})
                return
            body = json.loads(raw or b"{}")
            reply = server.handle(body, {k.lower(): v for k, v in self.headers.items()})
            if reply.delay_s:
                time.sleep(reply.delay_s)
            if reply.drop:
                self.close_connection = True
                self.connection.close()
                return
            if reply.body is not None:
                self._send_bytes(reply.status, reply.body, reply.headers)
                return
            if reply.status != 200:
                self._send(reply.status, {"error": {"message": reply.error, "type": "scripted"}}, reply.headers)
                return
            self._send(200, server.completion(body, reply), reply.headers)

        def _send(self, status: int, payload: dict[str, Any], headers: dict[str, str] | None = None) -> None:
            self._send_bytes(status, json.dumps(payload).encode(), headers)

        def _send_bytes(self, status: int, data: bytes, headers: dict[str, str] | None = None) -> None:
            self.send_response(status)
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(data)))
            for k, v in (headers or {}).items():
                self.send_header(k, v)
            self.end_headers()
            self.wfile.write(data)

    return Handler


# --- reading the prompt (our Prompt Manager's sensor text) ---------------------------------------

_POSITION = re.compile(r"YOU ARE AT \((-?\d+), (-?\d+)\)")
_GOAL = re.compile(r"THE GOAL IS \((-?\d+), (-?\d+)\)")
_NEIGHBOUR = re.compile(r"^\s*(E|NE|NW|W|SW|SE) -> \((-?\d+), (-?\d+)\) (free|blocked|unknown|off the map)", re.M)


@dataclass(frozen=True)
class PromptFacts:
    """What the sensor text says: the robot's cell, the goal, and the six neighbours' states."""

    position: Cell
    goal: Cell
    neighbours: dict[str, tuple[Cell, str]]


def read_prompt(text: str) -> PromptFacts:
    """Parse the facts the scripted behaviours need out of a decision prompt."""
    pos = _POSITION.search(text)
    goal = _GOAL.search(text)
    if pos is None or goal is None:
        raise ValueError("not a decision prompt: no 'YOU ARE AT' / 'THE GOAL IS' line")
    neighbours = {m[1]: ((int(m[2]), int(m[3])), m[4]) for m in _NEIGHBOUR.finditer(text)}
    return PromptFacts((int(pos[1]), int(pos[2])), (int(goal[1]), int(goal[2])), neighbours)


def hex_distance(a: Cell, b: Cell) -> int:
    """Hex distance between odd-r offset cells (kept independent of satplanner.world.hexgrid on purpose)."""

    def cube(c: Cell) -> tuple[int, int, int]:
        q = c[0] - (c[1] - (c[1] & 1)) // 2
        return q, c[1], -q - c[1]

    (aq, ar, as_), (bq, br, bs) = cube(a), cube(b)
    return max(abs(aq - bq), abs(ar - br), abs(as_ - bs))


def decision_json(
    moves: list[Cell], window: int = 1, obstacles: list[Cell] | None = None, rationale: str = "scripted"
) -> str:
    """A well-formed decision answer."""
    return json.dumps(
        {
            "moves": [list(c) for c in moves],
            "window": {"size": window, "mode": "disc", "contact": [], "side": "both"},
            "side": "none",
            "obstacles": [list(c) for c in obstacles or []],
            "unreachable": False,
            "rationale": rationale,
        }
    )


SUMMARY_JSON = json.dumps(
    {
        "current_position": [0, 0],
        "destination": [0, 0],
        "global_obstacles": [],
        "path_history": [],
        "verified_patterns": "none yet",
        "hypotheses": "open space ahead",
        "key_decision_points": [],
    }
)


# --- behaviours ------------------------------------------------------------------------------------


def greedy_move(facts: PromptFacts, visited: set[Cell]) -> Cell:
    """The free neighbour closest to the goal, preferring cells not visited yet."""
    free = [cell for cell, state in facts.neighbours.values() if state == "free"]
    if not free:
        raise ValueError("no free neighbour in the prompt")
    return min(free, key=lambda c: (c in visited, hex_distance(c, facts.goal), c))


_VISITED = re.compile(r"^\s*turn \d+ at \((-?\d+), (-?\d+)\)", re.M)
_PATH = re.compile(r"path history: (.*)$", re.M)


def visited_cells(text: str) -> set[Cell]:
    """Cells the prompt's memory says the robot has been at (recent turns and the summary's path history)."""
    cells = {(int(m[1]), int(m[2])) for m in _VISITED.finditer(text)}
    for line in _PATH.findall(text):
        cells |= {(int(x), int(y)) for x, y in re.findall(r"\((-?\d+), (-?\d+)\)", line)}
    return cells


def greedy() -> Responder:
    """Answers sensibly from the prompt alone, like a model would: step to the free neighbour nearest the
    goal, preferring cells the memory does not list as visited (window 1). Keeps no state of its own."""

    def respond(request: Request) -> Reply:
        if request.kind == "summary":
            return Reply(SUMMARY_JSON)
        facts = read_prompt(request.user)
        move = greedy_move(facts, visited_cells(request.user))
        return Reply(decision_json([move], rationale="closest free neighbour to the goal"))

    return respond


def scripted(*replies: Reply | Responder, then: Responder | None = None) -> Responder:
    """Decision requests get ``replies`` in order (a responder in the list answers that one request),
    then ``then`` (default: ``greedy``). Summary requests always get a valid summary."""
    pending = list(replies)
    after = then or greedy()

    def respond(request: Request) -> Reply:
        if request.kind == "summary":
            return Reply(SUMMARY_JSON)
        if pending:
            item = pending.pop(0)
            return item(request) if callable(item) else item
        return after(request)

    return respond


def fenced(inner: Responder) -> Responder:
    """``inner``'s answers, inside a Markdown code fence with prose around it."""

    def respond(request: Request) -> Reply:
        reply = inner(request)
        if reply.status == 200 and reply.content:
            reply.content = f"Here is my decision:\n```json\n{reply.content}\n```\nI hope this helps."
        return reply

    return respond


def uniform(seed: int = 0) -> Responder:
    """The *random* bound: an answer drawn uniformly among the legal ones that the request's schema allows.

    A choice request gets a label drawn from its enum; a decision request one move drawn from its per-turn
    move enum (``grammar=turn``), a size-1 disc window, no claim; with no legal move left, a window one size
    larger when the schema allows it. Seeded: the same requests get the same answers. Summaries get a valid
    summary. Without a per-turn schema it draws among the free neighbours the prompt lists.
    """
    rng = random.Random(seed)
    lock = threading.Lock()

    def respond(request: Request) -> Reply:
        if request.kind == "summary":
            return Reply(SUMMARY_JSON)
        props = (request.schema or {}).get("properties", {})
        with lock:
            if "choice" in props:
                return Reply(json.dumps({"choice": rng.choice(props["choice"]["enum"])}))
            legal = props.get("moves", {}).get("items", {}).get("enum")
            if legal is None:
                facts = read_prompt(request.user)
                legal = [list(c) for c, state in facts.neighbours.values() if state == "free"]
            move = [rng.choice(legal)] if legal else []
        largest = props.get("window", {}).get("properties", {}).get("size", {}).get("maximum", 6)
        size = 1 if move or largest <= 1 else 2
        body = json.loads(decision_json([], window=size, rationale="a uniformly random legal move"))
        body["moves"] = move
        return Reply(json.dumps(body))

    return respond


def queued(answers: queue.Queue[str]) -> Responder:
    """Answers taken from ``answers`` (filled by the test just before each request)."""

    def respond(request: Request) -> Reply:
        try:
            return Reply(answers.get(timeout=5))
        except queue.Empty:
            return Reply(status=500, error="the test queued no answer for this request")

    return respond


# --- the rule oracle: answers that come from the embedded ``rule`` reasoner ------------------------


def answer_from_decision(decision: Any) -> str:
    """A :class:`satplanner.agent.reasoner.Decision` written in the model's answer format."""
    w = decision.window
    return json.dumps(
        {
            "moves": [list(c) for c in decision.moves],
            "window": {
                "size": w.size,
                "mode": w.mode,
                "contact": [] if w.contact is None else list(w.contact),
                "side": w.side,
            },
            "side": decision.side or "none",
            "obstacles": [list(c.cell) for c in decision.claims if c.blocked],
            "unreachable": decision.unreachable is not None,
            "rationale": (decision.unreachable or decision.rationale)[:300],
        }
    )


def answer_from_summary(summary: Any) -> str:
    """A :class:`satplanner.agent.memory.StateSummary` written in the model's summary format."""
    return json.dumps(
        {
            "current_position": list(summary.current_position),
            "destination": list(summary.destination),
            "global_obstacles": [list(c) for c in summary.global_obstacles][:64],
            "path_history": [list(c) for c in summary.path_history][-64:],
            "verified_patterns": "; ".join(p.description for p in summary.verified_patterns)[:300],
            "hypotheses": "; ".join(h.text for h in summary.hypotheses)[:300],
            "key_decision_points": [list(d.position) for d in summary.key_decision_points][-16:],
        }
    )


def rule_oracle(kind: str, answers: queue.Queue[str], **options: str) -> Any:
    """An ``llm`` or ``hybrid`` reasoner whose model is the ``rule`` reasoner behind :func:`queued` (the *oracle*).

    Before each model request it asks a private ``rule`` reasoner for the same turn and
    queues that decision (or Memory's draft summary; with ``mode=choice`` the label of the
    candidate whose first move is ``rule``'s) as the server's next answer; the
    request itself still goes over HTTP with the real prompt, and the answer is parsed and
    Self-Checked like any model's. Used to measure the LLM path's plumbing, prompt sizes
    and call counts end to end, labelled as such.
    """
    from satplanner.agent.reasoner import make_reasoner, reasoner_class

    base = reasoner_class(kind)

    class RuleOracle(base):  # type: ignore[valid-type,misc]
        def __init__(self, **opts: str) -> None:
            super().__init__(**opts)
            self._oracle = make_reasoner("rule")

        def begin_trial(self, start: Any, goal: Any, map_size: Any) -> None:
            super().begin_trial(start, goal, map_size)
            self._oracle.begin_trial(start, goal, map_size)

        def _ask_model(self, turn: Any) -> Any:
            answers.put(answer_from_decision(self._oracle.decide(turn)))
            return super()._ask_model(turn)

        def _ask_choice(self, turn: Any, candidates: Any, proposal: Any) -> Any:
            label = next(c.label for c in candidates if c.first == proposal.moves[0])
            answers.put(json.dumps({"choice": label}))
            return super()._ask_choice(turn, candidates, proposal)

        def summarize(self, request: Any) -> Any:
            calls = self.stats.calls
            answers.put(answer_from_summary(request.draft))
            summary = super().summarize(request)
            if self.stats.calls == calls:  # the reasoner kept the draft without asking: withdraw the answer
                answers.get_nowait()
            return summary

    return RuleOracle(**options)
