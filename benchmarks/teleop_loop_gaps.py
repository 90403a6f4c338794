"""The live loop's largest gaps between ticks (due every Ts = 0.1 s) of ``igtbench teleop``, at
the moments that used to freeze it: the first connection to a fresh server, a study trial's end
(its files saved), a hand-over from a driving tab to a watching one, and a flood of connections.

The server runs in this process (a thread, as in the tests) with the clinical scene and the paper's
parameters; every tick's start is recorded by the monotonic clock. Reports the largest gap of
each phase, minus nothing (Ts included: a gap of 0.1 s is on time). Writes
results/teleop/loop_gaps.md.

Reproduce: ``.venv/bin/python benchmarks/teleop_loop_gaps.py`` (about a minute).
"""

from __future__ import annotations

import asyncio
import json
import platform
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import yaml
from websockets.sync.client import connect

from igtbench.control.registry import load_params, make_controller
from igtbench.defaults import CONFIG_DIR
from igtbench.model.world import load_world
from igtbench.sim.operators import load_study_config
from igtbench.teleop.app import live_params
from igtbench.teleop.console import SolverConsole
from igtbench.teleop.drive import FreeDrive
from igtbench.teleop.gate import MAX_CONNECTIONS_PER_S
from igtbench.teleop.server import TeleopServer
from igtbench.teleop.session import Session
from igtbench.teleop.study import HumanStudy

REPO = Path(__file__).resolve().parents[1]
TRIALS = 4
FLOOD_CLIENTS, FLOOD_S = 8, 3.0  # client threads (in a process of their own) opening connections back to back
# The flood's clients: each opens a connection, reads its hello and closes it, again and again.
FLOOD = """
import sys, threading, time
from websockets.sync.client import connect
from igtbench.threads import one_blas_thread

one_blas_thread()  # as the CLI and its workers run
url, seconds, n = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
stop, opened = time.monotonic() + seconds, [0]
def run():
    while time.monotonic() < stop:
        try:
            with connect(url) as ws:
                ws.recv(timeout=10)
        except Exception:
            pass  # refused (503): counted as an attempt all the same
        opened[0] += 1
threads = [threading.Thread(target=run) for _ in range(n)]
[t.start() for t in threads]
[t.join() for t in threads]
print(opened[0])
"""


class Served:
    """A server in a background thread, every tick's start time recorded."""

    def __init__(self, server: TeleopServer) -> None:
        self.server, self.ticks = server, []
        tick = server.tick

        async def timed() -> None:
            self.ticks.append(time.monotonic())
            await tick()

        server.tick = timed  # type: ignore[method-assign]
        ready = threading.Event()
        self.loop = asyncio.new_event_loop()

        def on_ready(host: str, port: int) -> None:
            self.port = port
            ready.set()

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
        self.url = f"ws://127.0.0.1:{self.port}/ws"

    def gap(self, since: float, until: float) -> float:
        t = [x for x in self.ticks if since <= x <= until]
        return max((b - a for a, b in zip(t, t[1:], strict=False)), default=0.0)

    def stop(self) -> None:
        self.loop.call_soon_threadsafe(self.task.cancel)
        self.thread.join(10)
        self.server.drain_saving()


def states(ws, seconds: float) -> list[dict]:
    out, end = [], time.monotonic() + seconds
    while time.monotonic() < end:
        msg = json.loads(ws.recv(timeout=10))
        if msg["type"] == "state":
            out.append(msg)
    return out


def free_drive(world) -> dict[str, float]:
    ctrl = make_controller("predictive", world, live_params(load_params(None, "predictive")))
    served = Served(TeleopServer(world, FreeDrive(Session(world, ctrl, 0.25), ctrl.params)))
    out = {}
    try:
        time.sleep(1.0)
        t0 = time.monotonic()
        with connect(served.url) as driver:  # the first connection to a fresh server
            states(driver, 1.5)
            out["first connection"] = served.gap(t0, time.monotonic())
            with connect(served.url) as watcher:
                states(watcher, 0.5)
                for seq in range(10):
                    driver.send(json.dumps({"type": "stick", "axes": [0.0, 0.0, 1.0], "seq": seq}))
                    time.sleep(0.1)
                t1 = time.monotonic()
                driver.close()  # the hand-over: the watcher drives
                states(watcher, 1.5)
                out["hand-over"] = served.gap(t1, time.monotonic())
        t2 = time.monotonic()
        flood = subprocess.run([sys.executable, "-c", FLOOD, served.url, str(FLOOD_S), str(FLOOD_CLIENTS)],
                               capture_output=True, text=True, timeout=120)
        opened = int(flood.stdout.split()[-1])
        out[f"flood ({opened / FLOOD_S:.0f} connection attempts/s for {FLOOD_S:g} s, at most "
            f"{MAX_CONNECTIONS_PER_S} admitted per second)"] = served.gap(t2, time.monotonic())
    finally:
        served.stop()
    return out


def trial_ends(world) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        cfg_data = yaml.safe_load((CONFIG_DIR / "study.yaml").read_text(encoding="utf-8"))
        cfg_data.update(trials=TRIALS // 2, max_duration_s=1.0, hold_s=min(cfg_data["hold_s"], 1.0))
        cfg_data["targets"]["count"] = TRIALS // 2
        (Path(tmp) / "study.yaml").write_text(yaml.safe_dump(cfg_data))
        cfg = load_study_config(Path(tmp) / "study.yaml")
        params = {c: live_params(load_params(None, c)).model_dump() for c in ("baseline", "predictive")}
        served = Served(TeleopServer(world, HumanStudy(Path(tmp) / "st", world, cfg, params, 0.025, "P01", 0.25)))
        worst = 0.0
        try:
            with connect(served.url) as ws:
                ws.recv(timeout=10)
                for _ in range(TRIALS):
                    ws.send('{"type": "start"}')
                    seen = []
                    while not seen or seen[-1]["busy"] or seen[-1]["status"]["phase"] != "ended":
                        msg = json.loads(ws.recv(timeout=30))
                        if msg["type"] == "state":
                            seen.append(msg)
                    t_end = seen[-1]["clock_s"]
                    states(ws, 0.5)
                    worst = max(worst, served.gap(t_end - 1.5, time.monotonic()))
                    ws.send('{"type": "next"}')
                    time.sleep(0.3)
        finally:
            served.stop()
        return worst


def main() -> None:
    with SolverConsole() as console:
        world = load_world()
        gaps = free_drive(world)
        gaps[f"a study trial's end (worst of {TRIALS})"] = trial_ends(world)
        console.say("done")
    lines = ["# The live loop's largest gaps between ticks (due every 0.1 s)", "",
             "| moment | largest gap [s] |", "|---|---|"]
    lines += [f"| {k} | {v:.3f} |" for k, v in gaps.items()]
    lines += ["", f"Machine: {platform.machine()}, {platform.system()}, Python {platform.python_version()}; "
              "other work on the machine shares its 2 cores.", "",
              "Reproduce: `.venv/bin/python benchmarks/teleop_loop_gaps.py`."]
    out = REPO / "results" / "teleop" / "loop_gaps.md"
    out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines), file=sys.stderr)


if __name__ == "__main__":
    main()
