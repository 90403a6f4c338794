"""Helpers of the teleop tests: a short study config, a server on a free port, a websocket client."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import yaml
from helpers import default_sigint

from igtbench.defaults import CONFIG_DIR

URL = re.compile(r"http://127\.0\.0\.1:(\d+)/")


def short_study(tmp: Path, trials: int = 2, max_duration_s: float = 1.0) -> Path:
    """configs/study.yaml with few, short trials (a time limit the test reaches quickly)."""
    cfg = yaml.safe_load((CONFIG_DIR / "study.yaml").read_text(encoding="utf-8"))
    cfg.update(trials=trials, max_duration_s=max_duration_s, hold_s=min(cfg["hold_s"], max_duration_s))
    cfg["targets"]["count"] = trials
    path = tmp / "study.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def start_teleop(args: list[str], cwd: Path, timeout_s: float = 60.0) -> tuple[subprocess.Popen, int]:
    """``igtbench teleop --port 0 ...`` in a subprocess; returns it and the port it listens on."""
    env = {**os.environ, "MPLBACKEND": "Agg", "COLUMNS": "200", "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "igtbench.cli", "teleop", "--port", "0", *args], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=default_sigint)
    # Both pipes are drained all along: a server that blocks on a full pipe would stall its loop.
    _drain(proc, "stderr")
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        match = URL.search(line or "")
        if match:
            proc.address_line = line.strip()
            _drain(proc, "stdout")
            return proc, int(match.group(1))
        if proc.poll() is not None:
            raise AssertionError(f"teleop ended early ({proc.returncode}): {output(proc, 'stderr')}")
    proc.kill()
    raise AssertionError("teleop did not print its address")


def _drain(proc: subprocess.Popen, name: str) -> None:
    """Read ``proc``'s pipe ``name`` in a thread into ``proc.captured[name]``."""
    stream = getattr(proc, name)
    lines: list[str] = []
    thread = threading.Thread(target=lambda: lines.extend(iter(stream.readline, "")), daemon=True)
    thread.start()
    if not hasattr(proc, "captured"):
        proc.captured = {}
    proc.captured[name] = (thread, lines)


def output(proc: subprocess.Popen, name: str = "stderr", timeout_s: float = 10.0) -> str:
    """What ``proc`` wrote to ``name`` (after the address line, for stdout); waits for its end."""
    thread, lines = proc.captured[name]
    thread.join(timeout_s)
    return "".join(lines)


def recv_state(ws, predicate=lambda s: True, timeout_s: float = 30.0) -> dict:
    """The next state message (of a websockets sync client) that satisfies ``predicate``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        msg = json.loads(ws.recv(timeout=timeout_s))
        if msg["type"] == "state" and predicate(msg):
            return msg
    raise AssertionError("no such state in time")


class Running:
    """A TeleopServer on a free loopback port in a background thread of this process."""

    def __init__(self, server) -> None:
        import asyncio

        self.server, self.port = server, None
        ready = threading.Event()

        def on_ready(host: str, port: int) -> None:
            self.port = port
            ready.set()

        self.loop = asyncio.new_event_loop()
        self.task = None

        def run() -> None:
            asyncio.set_event_loop(self.loop)
            self.task = self.loop.create_task(server.run("127.0.0.1", 0, on_ready))
            try:
                self.loop.run_until_complete(self.task)
            except asyncio.CancelledError:
                pass

        self.thread = threading.Thread(target=run, daemon=True)
        self.thread.start()
        assert ready.wait(30)

    @property
    def url(self) -> str:
        return f"ws://127.0.0.1:{self.port}/ws"

    def stop(self) -> None:
        self.loop.call_soon_threadsafe(self.task.cancel)
        self.thread.join(10)
        self.server.drain_saving()


def http_status(port: int, request: str, timeout_s: float = 10.0) -> int | None:
    """The status code of a raw HTTP request to 127.0.0.1:port (None if the server answered nothing)."""
    import socket

    with socket.create_connection(("127.0.0.1", port), timeout=timeout_s) as sock:
        sock.sendall(request.encode("latin-1"))
        data = b""
        try:
            while b"\r\n" not in data:
                chunk = sock.recv(4096)
                if not chunk:
                    break
                data += chunk
        except TimeoutError:
            pass
    line = data.split(b"\r\n", 1)[0].split()
    return int(line[1]) if len(line) >= 2 and line[1].isdigit() else None


def largest_gap_s(states: list[dict], moving_only: bool = False) -> float:
    """The longest interval between consecutive states by the server's clock (``moving_only``:
    between states in which the robot's time advanced)."""
    if moving_only:
        states = [s for prev, s in zip(states, states[1:], strict=False) if s["t"] != prev["t"]]
    clocks = [s["clock_s"] for s in states if "clock_s" in s]
    return max((b - a for a, b in zip(clocks, clocks[1:], strict=False)), default=0.0)
