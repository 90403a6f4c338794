"""The web layer of ``igtbench teleop``: one asyncio server for the page and its websocket.

``websockets`` answers plain HTTP GETs of three fixed routes (``/``, ``/app.js``,
``/style.css``, the package's ``static/`` files; nothing else, so the client never names a
file) and upgrades ``/ws``. The first websocket connection drives; later ones watch (read-only)
and the oldest watcher takes over when the driver leaves. A connection from another site's page
(an ``Origin`` that is not this server) is refused.

The loop ticks every Ts on a monotonic-clock schedule (no drift; after a stall it skips ahead
instead of bursting), applies the driver's latest stick (zero if it has been silent for more
than :data:`DEAD_MAN_S`: the dead-man), runs one controller step inline (about 1-5 ms) and
sends the state to every connection. Saving a finished trial runs in a worker thread while the
loop keeps ticking (the robot rests then).
"""

from __future__ import annotations

import asyncio
import json
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import numpy as np
from websockets.asyncio.server import ServerConnection, serve
from websockets.datastructures import Headers
from websockets.exceptions import ConnectionClosed
from websockets.http11 import Request, Response

from igtbench.defaults import NEAR_OBSTACLE_M
from igtbench.model.world import World
from igtbench.teleop import protocol
from igtbench.teleop.drive import FreeDrive
from igtbench.teleop.session import Session
from igtbench.teleop.study import HumanStudy

log = logging.getLogger(__name__)

DEAD_MAN_S = 0.5
ROUTES = {"/": ("index.html", "text/html; charset=utf-8"), "/app.js": ("app.js", "text/javascript; charset=utf-8"),
          "/style.css": ("style.css", "text/css; charset=utf-8")}
CSP = "default-src 'self'; connect-src 'self'; img-src 'self' data:; base-uri 'none'; form-action 'none'"


def _static(name: str) -> bytes:
    return resources.files("igtbench.teleop").joinpath("static", name).read_bytes()


@dataclass
class Driver:
    """The driving connection's latest stick, when it arrived, and the seq of the last one applied."""

    stick: np.ndarray = field(default_factory=lambda: np.zeros(3))
    seq: int = -1
    received: float = 0.0  # monotonic time of the last stick message
    changed: float = 0.0  # ... of the last message that changed the stick


class TeleopServer:
    """Serves one mode (:class:`FreeDrive` or :class:`HumanStudy`) to the page."""

    def __init__(self, world: World, mode: FreeDrive | HumanStudy, d_min_m: float = NEAR_OBSTACLE_M) -> None:
        self.world, self.mode, self.d_min_m = world, mode, d_min_m
        self.connections: list[ServerConnection] = []
        self.driver = Driver()
        self.ignored = 0  # invalid messages from the page (logged)
        self._busy = False  # a trial is being saved
        self._tick = 0
        self._saving: asyncio.Future | None = None
        self.stopping = False

    @property
    def session(self) -> Session:
        return self.mode.session

    # ------------------------------------------------------------------ http

    def _http(self, connection: ServerConnection, request: Request) -> Response | None:
        path = request.path.split("?", 1)[0]
        if path == "/ws":
            origin, host = request.headers.get("Origin"), request.headers.get("Host")
            if origin is not None and origin != f"http://{host}":
                log.warning("refused a websocket from origin %s", origin[:80])
                return connection.respond(403, "Forbidden origin\n")
            return None
        if request.headers.get("Upgrade") or path not in ROUTES:
            return connection.respond(404, "Not found\n")
        name, ctype = ROUTES[path]
        body = _static(name)
        headers = Headers([("Content-Type", ctype), ("Content-Length", str(len(body))), ("Cache-Control", "no-store"),
                           ("Content-Security-Policy", CSP), ("X-Content-Type-Options", "nosniff")])
        return Response(200, "OK", headers, body)

    # ------------------------------------------------------------------ websocket

    def _role(self, ws: ServerConnection) -> str:
        return "driver" if self.connections and self.connections[0] is ws else "watcher"

    def hello(self, role: str) -> dict[str, Any]:
        """The static scene, once per connection: hulls in link coordinates, obstacles in world ones."""
        from igtbench.report.plots import LINK_COLOURS

        robot, scen = self.world.robot, self.world.scenario
        study = isinstance(self.mode, HumanStudy)
        lim = robot.limits
        return {
            "type": "hello", "role": role, "mode": "study" if study else "drive",
            "controller": None if study else self.session.controller.name,
            "ts_s": self.session.ts_s, "speed_max_rad_s": self.session.speed_max_rad_s, "d_min_m": self.d_min_m,
            "joints": robot.joint_names, "q_min": lim.q_min.tolist(), "q_max": lim.q_max.tolist(),
            "hulls": [{"link": h.link_index, "vertices": h.mesh.vertices.round(5).tolist(),
                       "faces": h.mesh.triangles.tolist(), "colour": LINK_COLOURS[h.link_index % len(LINK_COLOURS)]}
                      for h in robot.hulls],
            "ee_link": robot.ee_link,
            "obstacles": [{"name": n, "vertices": m.vertices.round(5).tolist(), "faces": m.triangles.tolist()}
                          for n, m in zip(scen.obstacle_names, scen.meshes, strict=False)],
            "study": self.mode.describe() if isinstance(self.mode, HumanStudy) else None,
        }

    async def _handler(self, ws: ServerConnection) -> None:
        self.connections.append(ws)
        role = self._role(ws)
        log.info("page connected as %s", role)
        try:
            await ws.send(json.dumps(self.hello(role)))
            await ws.send(json.dumps(self.state()))
            async for raw in ws:
                message = protocol.parse(raw)
                if message is None:
                    self.ignored += 1
                elif self._role(ws) != "driver":
                    log.info("ignored a %s message from a watching page", type(message).__name__.lower())
                else:
                    await self._apply(message)
        except ConnectionClosed:
            pass
        finally:
            was_driver = self._role(ws) == "driver"
            self.connections.remove(ws)
            if was_driver:
                self._driver_left()

    def _driver_left(self) -> None:
        """The driving tab is gone: stop the robot, keep what it did, hand over to a watcher."""
        self.driver = Driver()
        reason = "interrupted" if self.stopping else "page closed"
        self.mode.abandon(reason)  # a running trial is kept as incomplete, a drive is recorded
        if self.connections:
            asyncio.ensure_future(self._send(self.connections[0], {"type": "role", "role": "driver"}))

    async def _apply(self, message: protocol.Message) -> None:
        now = time.monotonic()
        if isinstance(message, protocol.Stick):
            stick = np.array(message.axes)
            if not np.array_equal(stick, self.driver.stick):
                self.driver.changed = now
            self.driver.stick, self.driver.seq, self.driver.received = stick, message.seq, now
        elif self._busy:
            log.info("ignored a %s message while saving", type(message).__name__.lower())
        elif isinstance(self.mode, FreeDrive):
            if isinstance(message, protocol.Reset):
                taken = self.mode.reset()  # the drive so far, taken before the robot goes back
                await self._in_background(self.mode.write, taken)
            elif isinstance(message, protocol.Pause):
                self.mode.pause(message.paused)
        elif isinstance(message, protocol.Start):
            self.mode.start()
        elif isinstance(message, protocol.Next):
            self.mode.next()
            if self.mode.phase == "done":
                await self._in_background(self.mode.write_report)

    async def _in_background(self, fn: Callable[..., Any], *args: Any) -> None:
        """Run slow file writing in a thread; the loop keeps ticking (the mode does not step)."""
        self._busy = True
        try:
            await asyncio.to_thread(fn, *args)
        except Exception:  # a failed write must not take the server down: log it, keep serving
            log.exception("saving failed")
        finally:
            self._busy = False

    async def _send(self, ws: ServerConnection, data: dict[str, Any]) -> None:
        try:
            await ws.send(json.dumps(data))
        except ConnectionClosed:
            pass

    # ------------------------------------------------------------------ loop

    def _stick(self, now: float) -> np.ndarray:
        fresh = self.connections and now - self.driver.received <= DEAD_MAN_S
        return self.driver.stick if fresh else np.zeros(3)

    def state(self, extra: dict[str, Any] | None = None) -> dict[str, Any]:
        out = {"type": "state", "tick": self._tick, **self.session.state().to_json(), "status": self.mode.status(),
               "busy": self._busy, "watchers": max(0, len(self.connections) - 1), **(extra or {})}
        if isinstance(self.mode, HumanStudy):
            out["target"] = self.mode.target_vertices()
        return out

    async def tick(self) -> None:
        """One sample: the driver's stick through the mode, then the state to every page."""
        t0 = time.monotonic()
        self._tick += 1
        stick = self._stick(t0)
        seq, changed = self.driver.seq, self.driver.changed
        ended = False
        if not self._busy and self.mode.phase == "running" and self.connections:  # no page, no driving
            ended = self.mode.step(stick)
        data = self.state({"ack": seq, "stick": stick.tolist(),
                           "wait_ms": 1e3 * max(0.0, t0 - changed) if changed else None,
                           "server_ms": 1e3 * (time.monotonic() - t0)})
        message = json.dumps(data, allow_nan=False)  # the page's JSON has no NaN
        for ws in list(self.connections):
            try:
                await ws.send(message)
            except ConnectionClosed:
                pass
        if ended and isinstance(self.mode, HumanStudy):  # a drive never ends by itself
            self._saving = asyncio.ensure_future(self._in_background(self.mode.finish))

    async def run(self, host: str, port: int, on_ready: Callable[[str, int], None] | None = None) -> None:
        """Serve until cancelled (Ctrl-C)."""
        async with serve(self._handler, host, port, process_request=self._http,
                         max_size=protocol.MAX_MESSAGE_BYTES, ping_interval=5, ping_timeout=10) as server:
            bound = next(iter(server.sockets)).getsockname()[1]
            if on_ready:
                on_ready(host, bound)
            ts = self.session.ts_s
            due = time.monotonic()
            try:
                while True:
                    due += ts
                    delay = due - time.monotonic()
                    if delay < -ts:  # stalled for more than a sample: skip ahead, do not burst
                        due = time.monotonic()
                        delay = 0.0
                    await asyncio.sleep(max(0.0, delay))
                    await self.tick()
            except asyncio.CancelledError:
                self.stopping = True  # Ctrl-C: the pages are disconnected by us, not closed
                raise
