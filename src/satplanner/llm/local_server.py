"""``--local-model FILE.gguf``: an embedded llama.cpp server for the length of one run, offline.

The ``xllamacpp`` package (a prebuilt CPU wheel, extra ``satplanner[local-llm]``) embeds
llama.cpp's own OpenAI-compatible HTTP server. :class:`LocalModelServer` starts it in a
child process on 127.0.0.1 and a free port, waits until ``/health`` answers, and stops it
when the run ends — also when the run fails or is interrupted, and (through a parent
watchdog in the child) even when the parent process is killed outright. Reasoners of one process that
serve the same model file share one server (:func:`acquire_server`).

Run as a module (``python -m satplanner.llm.local_server --model F --port P``) it is that
child: it serves until it receives SIGTERM or its parent disappears.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path
from types import TracebackType

from satplanner.errors import InputError
from satplanner.llm.client import LLMUnavailableError

HOST = "127.0.0.1"


def default_threads() -> int:
    """Half the cores, at least one: llama.cpp's spinning threads collapse when they outnumber free cores.

    Measured here (2 cores, shared): SmolLM2-135M generated ≈ 40 tokens/s with one thread and
    ≈ 1 token/s with two while another process kept a core busy.
    """
    return max(1, (os.cpu_count() or 2) // 2)


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((HOST, 0))
        return int(s.getsockname()[1])


class LocalModelServer:
    """Context manager: an xllamacpp server for ``model_path`` on 127.0.0.1 (``base_url`` ends in /v1)."""

    def __init__(
        self,
        model_path: str | Path,
        *,
        n_ctx: int = 4096,
        threads: int | None = None,
        startup_timeout_s: float = 120.0,
        stop_timeout_s: float = 10.0,
    ) -> None:
        self.model_path = Path(model_path)
        if not self.model_path.is_file():
            raise InputError(f"local_model={self.model_path}: no such file")
        self.n_ctx = n_ctx
        self.threads = threads or default_threads()
        self.startup_timeout_s = startup_timeout_s
        self.stop_timeout_s = stop_timeout_s
        self.port = 0
        self._proc: subprocess.Popen[bytes] | None = None
        self._log = tempfile.TemporaryFile()  # noqa: SIM115 (lives as long as the server; closed in stop())

    @property
    def base_url(self) -> str:
        """The OpenAI-compatible base URL of the running server."""
        return f"http://{HOST}:{self.port}/v1"

    @property
    def model_name(self) -> str:
        """The model name used in requests and cache keys (llama.cpp serves one model and ignores it)."""
        return f"local:{self.model_path.name}"

    def count_tokens(self, text: str) -> int | None:
        """Tokens of ``text`` by the served model's own tokenizer (llama.cpp's ``/tokenize``); None if that fails."""
        body = json.dumps({"content": text}).encode()
        request = urllib.request.Request(
            f"http://{HOST}:{self.port}/tokenize", body, {"Content-Type": "application/json"}
        )
        try:
            with urllib.request.urlopen(request, timeout=30.0) as response:
                return len(json.loads(response.read())["tokens"])
        except (urllib.error.URLError, OSError, ValueError, KeyError):
            return None

    def start(self) -> None:
        """Start the child process and wait until the server answers ``/health``."""
        try:
            import xllamacpp  # noqa: F401  (fail here, with an actionable message, not in the child)
        except ImportError:
            raise InputError(
                "the reasoner option local_model needs the xllamacpp package: pip install 'satplanner[local-llm]'"
            ) from None
        self.port = free_port()
        command = [
            sys.executable,
            "-m",
            "satplanner.llm.local_server",
            "--model",
            str(self.model_path),
            "--port",
            str(self.port),
            "--ctx",
            str(self.n_ctx),
            "--threads",
            str(self.threads),
            "--parent",
            str(os.getpid()),
        ]
        env = dict(os.environ)
        package_root = str(Path(__file__).resolve().parents[2])  # the directory holding satplanner/
        env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH")) if p)
        self._proc = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=self._log, stderr=self._log, env=env)
        try:
            self._wait_ready()
        except BaseException:
            self.stop()
            raise

    def _wait_ready(self) -> None:
        """Poll ``/health`` until it reports ok, the child dies, or the startup timeout passes."""
        assert self._proc is not None
        deadline = time.monotonic() + self.startup_timeout_s
        url = f"http://{HOST}:{self.port}/health"
        while time.monotonic() < deadline:
            if self._proc.poll() is not None:
                raise LLMUnavailableError(
                    f"the local model server exited with code {self._proc.returncode} while loading "
                    f"{self.model_path.name}: {self._log_tail()}"
                )
            try:
                with urllib.request.urlopen(url, timeout=2.0) as response:
                    if response.status == 200 and json.loads(response.read() or b"{}").get("status") == "ok":
                        return
            except (urllib.error.URLError, OSError, ValueError):
                pass
            time.sleep(0.1)
        raise LLMUnavailableError(
            f"the local model server did not become ready within {self.startup_timeout_s:.0f} s: {self._log_tail()}"
        )

    def stop(self) -> None:
        """Stop the child: SIGTERM, then SIGKILL after ``stop_timeout_s``; idempotent."""
        proc, self._proc = self._proc, None
        if proc is not None and proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(self.stop_timeout_s)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        self._log.close()

    def _log_tail(self, limit: int = 600) -> str:
        """The last characters the child wrote (llama.cpp's load errors land there)."""
        self._log.seek(0)
        text = self._log.read().decode("utf-8", "replace").strip()
        return text[-limit:] or "(no output)"

    def __enter__(self) -> LocalModelServer:
        self.start()
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.stop()


class _Shared:
    """One running server and how many reasoners hold it."""

    def __init__(self, server: LocalModelServer) -> None:
        self.server = server
        self.holders = 0


_SHARED: dict[tuple[str, int, int], _Shared] = {}
_SHARED_LOCK = threading.Lock()


def acquire_server(model_path: str | Path, *, n_ctx: int, threads: int | None) -> LocalModelServer:
    """The process's server for this model, context and thread count, started on first use.

    A benchmark builds one reasoner per planner spec (Table II: four), and each used to start its own
    server: four copies of the weights in memory, four loads, four processes competing for the cores.
    Reasoners with the same model file, context and threads now share one (llama.cpp queues the requests;
    its prefix cache still serves the common system prompt). Pair every call with :func:`release_server`.
    """
    key = (str(Path(model_path).resolve()), n_ctx, threads or default_threads())
    with _SHARED_LOCK:
        shared = _SHARED.get(key)
        if shared is None:
            server = LocalModelServer(model_path, n_ctx=n_ctx, threads=threads)
            server.start()
            shared = _SHARED[key] = _Shared(server)
        shared.holders += 1
        return shared.server


def release_server(server: LocalModelServer) -> None:
    """Let go of a server from :func:`acquire_server`; the last holder stops it."""
    with _SHARED_LOCK:
        for key, shared in list(_SHARED.items()):
            if shared.server is server:
                shared.holders -= 1
                if shared.holders == 0:
                    del _SHARED[key]
                    server.stop()
                return


# --- the child process ---------------------------------------------------------------------------


def _serve(model: str, port: int, n_ctx: int, threads: int, parent: int) -> None:
    """Load ``model`` into xllamacpp and serve on 127.0.0.1:``port`` until SIGTERM or the parent is gone."""
    import xllamacpp

    signal.signal(signal.SIGTERM, lambda *_: os._exit(0))
    params = xllamacpp.CommonParams()
    params.model.path = model
    params.hostnames = [HOST]
    params.port = port
    params.n_ctx = n_ctx
    params.n_parallel = 1
    params.cpuparams.n_threads = threads
    params.cpuparams_batch.n_threads = threads
    params.verbosity = 1
    server = xllamacpp.Server(params)  # serves in its own threads while this object lives

    def watchdog() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(0)

    threading.Thread(target=watchdog, daemon=True).start()
    while server is not None:
        time.sleep(3600)


def main(argv: list[str] | None = None) -> None:
    """Entry point of the child process."""
    parser = argparse.ArgumentParser(description="satplanner's embedded llama.cpp server (child process)")
    parser.add_argument("--model", required=True)
    parser.add_argument("--port", type=int, required=True)
    parser.add_argument("--ctx", type=int, default=4096)
    parser.add_argument("--threads", type=int, default=default_threads())
    parser.add_argument("--parent", type=int, default=os.getppid())
    args = parser.parse_args(argv)
    _serve(args.model, args.port, args.ctx, args.threads, args.parent)


if __name__ == "__main__":
    main()
