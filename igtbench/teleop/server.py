"""The web layer of ``igtbench teleop``: one asyncio server for the page and its websocket.

``websockets`` answers plain HTTP GETs of five fixed routes (``/``, ``/app.js``, ``/scene.js``,
``/three.module.min.js``, ``/style.css``: the package's ``static/`` files, three.js vendored
among them; nothing else, so the client never names a file) and upgrades ``/ws``. The first
websocket connection drives; later ones watch (read-only) and the oldest watcher takes over when
the driver leaves.

Every request passes the gate first (:mod:`igtbench.teleop.gate`: the Host, Origin and token
checks, a 400 for what does not parse as HTTP, and the handshake flood limit).

The loop ticks every Ts on a monotonic-clock schedule (no drift; after a stall it skips ahead
instead of bursting), applies the driver's latest stick (zero if it has been silent for more
than :data:`DEAD_MAN_S`: the dead-man, which brakes the robot to rest), runs one controller
step inline (about 1-5 ms) and hands the state to every connection without waiting for any
(a connection still sending the previous state skips this one). Messages are read as they
come, yielding to the loop after each, and only the latest stick of a tick is applied (the
others are dropped and counted). Saving a drive runs in a writing process and saving a trial in a worker thread, each in order,
while the loop keeps ticking: the robot can be driven right after a Reset.
"""

from __future__ import annotations

import asyncio
import json
import logging
import multiprocessing
import signal
import time
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor, ThreadPoolExecutor
from dataclasses import dataclass, field
from importlib import resources
from typing import Any, TypedDict
from urllib.parse import urlsplit

import numpy as np
from websockets.asyncio.server import ServerConnection, serve
from websockets.datastructures import Headers
from websockets.exceptions import ConnectionClosed
from websockets.http11 import Request, Response

from igtbench.defaults import NEAR_OBSTACLE_M
from igtbench.model.world import World
from igtbench.report.viewer import static_scene
from igtbench.teleop import protocol
from igtbench.teleop.drive import DriveStatus, FreeDrive
from igtbench.teleop.gate import MAX_CONNECTIONS_PER_S, Gate, HandshakeLimit, StrictConnection
from igtbench.teleop.session import LiveStateJSON, Session
from igtbench.teleop.study import HumanStudy, StudyStatus

log = logging.getLogger(__name__)

DEAD_MAN_S = 0.5
ROUTES = {"/": ("index.html", "text/html; charset=utf-8"), "/app.js": ("app.js", "text/javascript; charset=utf-8"),
          "/scene.js": ("scene.js", "text/javascript; charset=utf-8"),
          "/three.module.min.js": ("three.module.min.js", "text/javascript; charset=utf-8"),
          "/style.css": ("style.css", "text/css; charset=utf-8")}
CSP = "default-src 'self'; connect-src 'self'; img-src 'self' data:; base-uri 'none'; form-action 'none'"
LOG_WINDOW_S = 1.0


def _static(name: str) -> bytes:
    return resources.files("igtbench.teleop").joinpath("static", name).read_bytes()


class ServerCounts(TypedDict):
    """What the server refused or dropped, and the solvers' messages by kind, for the page."""

    ignored: int
    dropped: int
    skipped_states: int
    refused: int
    solver_messages: dict[str, int]


class TickTimes(TypedDict, total=False):
    """A tick's state also acknowledges the last stick message and times the tick (a state sent
    on a new connection has none of it)."""

    ack: int  # the stick message applied
    clock_s: float
    wait_ms: float | None  # since the stick changed (None: it has not)
    server_ms: float


class TargetPart(TypedDict, total=False):
    target: list[list[list[float]]]  # a human study's target pose: the detector's hulls


class StateMessage(LiveStateJSON, TickTimes, TargetPart):
    """The state every page draws, after each tick."""

    type: str  # "state"
    tick: int
    status: StudyStatus | DriveStatus
    busy: bool
    watchers: int
    server: ServerCounts


class RoleMessage(TypedDict):
    """Tells a page its role: the driver's, or a watcher's."""

    type: str  # "role"
    role: str


@dataclass
class _Window:
    """One kind of warning's current window: when it opened, how many were held back, the last."""

    start: float
    suppressed: int
    last: str


class RateLimitedLog:
    """Warnings of one kind at most once per :data:`LOG_WINDOW_S`: the first is logged, the rest
    of the window counted, and one summary line says how many there were (flood control)."""

    def __init__(self, logger: logging.Logger = log, window_s: float = LOG_WINDOW_S) -> None:
        self.logger, self.window_s = logger, window_s
        self._windows: dict[str, _Window] = {}

    def warning(self, key: str, message: str) -> None:
        now = time.monotonic()
        window = self._windows.get(key)
        if window is not None and now - window.start < self.window_s:
            window.suppressed += 1
            window.last = message
            return
        self._summary(key)
        self.logger.warning(message)
        self._windows[key] = _Window(now, 0, message)

    def _summary(self, key: str) -> None:
        window = self._windows.get(key)
        if window is not None and window.suppressed:
            self.logger.warning("... %d more of that kind within %.0f s, the last: %s", window.suppressed, self.window_s,
                                window.last)
            window.suppressed = 0

    def flush(self) -> None:
        """The summary lines of the windows that have ended (called every tick)."""
        now = time.monotonic()
        for key, window in list(self._windows.items()):
            if now - window.start >= self.window_s:
                self._summary(key)
                del self._windows[key]


def _writer_init() -> None:
    """The writing process: Ctrl-C is the server's to handle (it waits for the writes)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _log_failure(future: Future) -> None:
    if not future.cancelled() and future.exception() is not None:
        log.error("saving failed: %s", future.exception())


@dataclass
class Driver:
    """The driving connection's latest stick, when it arrived, and the seq of the last one applied."""

    stick: np.ndarray = field(default_factory=lambda: np.zeros(3))
    seq: int = -1
    received: float = 0.0  # monotonic time of the last stick message
    changed: float = 0.0  # ... of the last message that changed the stick
    pending: int = 0  # stick messages since the last tick (all but the latest are dropped)
    # A driver who took over from the previous one drives only once its stick has been at zero:
    # a key a watching tab held at the hand-over moves nothing (the robot moves only on a
    # command given after the driver took control).
    armed: bool = True


@dataclass
class Counters:
    """What the server refused or dropped, for the page and the log."""

    ignored: int = 0  # invalid messages
    dropped: int = 0  # stick messages overtaken by a later one before a tick applied them
    skipped_states: int = 0  # states not sent to a connection still sending the previous one
    refused: int = 0  # HTTP requests and websocket handshakes refused by the gate


class TeleopServer:
    """Serves one mode (:class:`FreeDrive` or :class:`HumanStudy`) to the page."""

    def __init__(self, world: World, mode: FreeDrive | HumanStudy, d_min_m: float = NEAR_OBSTACLE_M,
                 token: str | None = None, console: Any = None) -> None:
        self.world, self.mode, self.d_min_m = world, mode, d_min_m
        self.connections: list[ServerConnection] = []
        self.driver = Driver()
        self.counters = Counters()
        self.gate = Gate("127.0.0.1", token=token)
        self.console = console  # a solver-output counter (teleop.console), shown on the page
        self.warn = RateLimitedLog()
        self._busy = False  # a finished trial is being saved (the page waits for it before Next)
        self._tick = 0
        self._saving: asyncio.Future | None = None
        self._sending: dict[ServerConnection, asyncio.Future] = {}
        self._handshakes = HandshakeLimit()
        self._saver = ThreadPoolExecutor(max_workers=1, thread_name_prefix="igtbench-save")
        # A drive's or a study trial's files (their plots above all) are written in a process of
        # their own: in a thread, the plotting held the interpreter long enough to delay the ticks.
        self._writer: ProcessPoolExecutor | None = None
        if isinstance(mode, HumanStudy) or mode.out_dir is not None:
            mode.writer = self._write_elsewhere  # a drive's or a trial's folder, plots and all
        self.stopping = False
        self._scene: str | None = None
        self._scene_json()  # before the loop starts

    @property
    def ignored(self) -> int:
        return self.counters.ignored

    @property
    def session(self) -> Session:
        return self.mode.session

    # ------------------------------------------------------------------ http

    def _http(self, connection: ServerConnection, request: Request) -> Response | None:
        try:
            verdict = self.gate.check(request)
            if verdict is not None:
                status, reason = verdict
                self.counters.refused += 1
                self.warn.warning("refused", f"refused a request for {request.path[:40]!r}: {reason}")
                return connection.respond(status, "Bad request\n" if status == 400 else "Forbidden\n")
            path = urlsplit(request.path).path
            if path == "/ws":
                return self._admit(connection)
            if request.headers.get_all("Upgrade") or path not in ROUTES:
                return connection.respond(404, "Not found\n")
            name, ctype = ROUTES[path]
            body = _static(name)
            headers = Headers([("Content-Type", ctype), ("Content-Length", str(len(body))), ("Cache-Control", "no-store"),
                               ("Content-Security-Policy", CSP), ("X-Content-Type-Options", "nosniff"),
                               ("Referrer-Policy", "no-referrer")])
            return Response(200, "OK", headers, body)
        except Exception as exc:  # whatever a request holds, one line and a 400, never a traceback
            self.counters.refused += 1
            self.warn.warning("refused", f"refused a malformed request ({type(exc).__name__})")
            return connection.respond(400, "Bad request\n")

    def _admit(self, connection: ServerConnection) -> Response | None:
        """A websocket handshake is admitted unless more than :data:`MAX_CONNECTIONS_PER_S` were
        in the last second (then 503)."""
        if not self._handshakes.admit(time.monotonic()):
            self.counters.refused += 1
            self.warn.warning("flood", f"refused a websocket connection: more than {MAX_CONNECTIONS_PER_S} in a second")
            return connection.respond(503, "Too many connections\n")
        return None

    # ------------------------------------------------------------------ websocket

    def _role(self, ws: ServerConnection) -> str:
        return "driver" if self.connections and self.connections[0] is ws else "watcher"

    def _scene_json(self) -> str:
        """The static scene as JSON text, made once (the first connection used to wait for it,
        and every later one for its hulls' conversion): joints, limits, the task's axes, the
        hulls in link coordinates and the obstacles in world ones (:func:`static_scene`)."""
        if self._scene is None:
            robot = self.world.robot
            lim = robot.limits
            self._scene = json.dumps({
                "joints": robot.joint_names, "q_min": lim.q_min.tolist(), "q_max": lim.q_max.tolist(),
                "task": {"kind": robot.task.kind, "axes": robot.task.axis_names},
                **static_scene(self.world)})
        return self._scene

    def hello_json(self, role: str) -> str:
        """The hello message, once per connection: the static scene (hulls in link coordinates,
        obstacles in world ones, :meth:`_scene_json`) and this connection's role and mode."""
        study = isinstance(self.mode, HumanStudy)
        head = json.dumps({
            "type": "hello", "role": role, "mode": "study" if study else "drive",
            "controller": None if study else self.session.controller.name,
            "ts_s": self.session.ts_s, "speed_max_rad_s": self.session.speed_max_rad_s, "d_min_m": self.d_min_m,
            "dead_man_s": DEAD_MAN_S,
            "study": self.mode.describe() if isinstance(self.mode, HumanStudy) else None,
        })
        return head[:-1] + ", " + self._scene_json()[1:]

    async def _handler(self, ws: ServerConnection) -> None:
        self.connections.append(ws)
        role = self._role(ws)
        log.info("page connected as %s", role)
        try:
            await ws.send(self.hello_json(role))
            await ws.send(json.dumps(self.state()))
            async for raw in ws:
                message = self._parse(raw)
                if message is None:
                    self.counters.ignored += 1
                elif self._role(ws) != "driver":
                    self.warn.warning("watcher", f"ignored a {type(message).__name__.lower()} message from a watching page")
                else:
                    await self._apply(message)
                await asyncio.sleep(0)  # one message at a time: a flood cannot starve the tick
        except ConnectionClosed as exc:
            codes = {frame.code for frame in (exc.sent, exc.rcvd) if frame is not None}
            if 1009 in codes:
                self.warn.warning("oversized", f"closed a connection that sent a frame of more than "
                                               f"{protocol.MAX_FRAME_BYTES} bytes (close code 1009)")
        finally:
            was_driver = self._role(ws) == "driver"
            self.connections.remove(ws)
            self._sending.pop(ws, None)
            if was_driver:
                self._driver_left()

    def _parse(self, raw: str | bytes) -> protocol.Message | None:
        try:
            return protocol.check(raw)
        except protocol.InvalidMessage as exc:
            self.warn.warning("invalid", f"ignored a message from the page: {exc}")
            return None

    def _driver_left(self) -> None:
        """The driving tab is gone: stop the robot, keep what it did, hand over to a watcher,
        which drives once its stick has been at zero (:attr:`Driver.armed`)."""
        self.driver = Driver(armed=not self.connections)
        reason = "interrupted" if self.stopping else "page closed"
        save = self.mode.abandon(reason, deferred=True)  # a running trial is kept as incomplete, a drive is recorded
        if save is not None:
            self._background(save)
        if self.connections:
            asyncio.ensure_future(self._send(self.connections[0], {"type": "role", "role": "driver"}))

    async def _apply(self, message: protocol.Message) -> None:
        now = time.monotonic()
        if isinstance(message, protocol.Stick):
            stick = np.array(message.axes)
            if not self.driver.armed:
                if stick.any():
                    self.warn.warning("not-armed", "ignored a stick held through the hand-over: release it first")
                    stick = np.zeros(3)
                else:
                    self.driver.armed = True
            if not np.array_equal(stick, self.driver.stick):
                self.driver.changed = now
            self.driver.stick, self.driver.seq, self.driver.received = stick, message.seq, now
            self.driver.pending += 1
        elif self._busy:
            log.info("ignored a %s message while saving", type(message).__name__.lower())
        elif isinstance(self.mode, FreeDrive):
            if isinstance(message, protocol.Reset):
                taken = self.mode.reset()  # the drive so far, taken before the robot goes back
                if taken is not None:
                    self._background(self.mode.write, taken)
            elif isinstance(message, protocol.Pause):
                self.mode.pause(message.paused)
        elif isinstance(message, protocol.Start):
            self.mode.start()
        elif isinstance(message, protocol.Next):
            self.mode.next()
            if self.mode.phase == "done":
                self._background(self.mode.write_report)

    def _background(self, fn: Callable[..., Any], *args: Any) -> Future[Any]:
        """Run slow file writing in the saving thread (one at a time, in order); the loop keeps
        ticking and the robot keeps being driven. Returns the thread's future (not the loop's:
        a save still running when the loop ends finishes all the same, see :meth:`drain_saving`)."""
        return self._saver.submit(self._guarded, fn, *args)

    @staticmethod
    def _guarded(fn: Callable[..., Any], *args: Any) -> Any:
        try:
            return fn(*args)
        except Exception:  # a failed write must not take the server down: log it, keep serving
            log.exception("saving failed")
            return None

    async def _finish_trial(self) -> None:
        """A study trial ended: save it off the loop; Next waits until it is saved."""
        self._busy = True
        try:
            assert isinstance(self.mode, HumanStudy)  # a drive never ends by itself
            await asyncio.wrap_future(self._background(self.mode.finish))
        finally:
            self._busy = False

    async def _send(self, ws: ServerConnection, data: RoleMessage | str) -> None:
        try:
            await ws.send(data if isinstance(data, str) else json.dumps(data))
        except ConnectionClosed:
            pass

    def _write_elsewhere(self, fn: Callable[..., Any], *args: Any) -> Future:
        """``fn(*args)`` (module-level, picklable) in the writing process, in order."""
        if self._writer is None:
            self._writer = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("forkserver"),
                                               initializer=_writer_init)
        future = self._writer.submit(fn, *args)
        future.add_done_callback(_log_failure)
        return future

    def drain_saving(self) -> None:
        """Wait for every queued save (at the end of the server)."""
        self._saver.shutdown(wait=True)
        if self._writer is not None:
            self._writer.shutdown(wait=True)

    # ------------------------------------------------------------------ loop

    def _stick(self, now: float) -> np.ndarray:
        fresh = self.connections and now - self.driver.received <= DEAD_MAN_S
        return self.driver.stick if fresh else np.zeros(3)

    def state(self, stick: np.ndarray | None = None, times: TickTimes | None = None) -> StateMessage:
        """The state for the pages: the session's (with the tick's ``stick``), the mode's status,
        the server's counts, the tick's ``times``, and a human study's target."""
        c = self.counters
        timing: TickTimes = times or {}
        target: TargetPart = {"target": self.mode.target_vertices()} if isinstance(self.mode, HumanStudy) else {}
        return {"type": "state", "tick": self._tick, **self.session.state(stick).to_json(), "status": self.mode.status(),
                "busy": self._busy, "watchers": max(0, len(self.connections) - 1),
                "server": {"ignored": c.ignored, "dropped": c.dropped, "skipped_states": c.skipped_states,
                           "refused": c.refused,
                           "solver_messages": self.console.counts() if self.console is not None else {}},
                **timing, **target}

    async def tick(self) -> None:
        """One sample: the driver's stick through the mode, then the state to every page."""
        t0 = time.monotonic()
        self._tick += 1
        stick = self._stick(t0)
        if self.driver.pending > 1:
            self.counters.dropped += self.driver.pending - 1
        self.driver.pending = 0
        seq, changed = self.driver.seq, self.driver.changed
        ended = False
        if self.mode.phase == "running" and self.connections:  # no page, no driving
            ended = self.mode.step(stick)
        data = self.state(stick, {"ack": seq, "clock_s": t0, "wait_ms": 1e3 * max(0.0, t0 - changed) if changed else None,
                                  "server_ms": 1e3 * (time.monotonic() - t0)})
        message = json.dumps(data, allow_nan=False)  # the page's JSON has no NaN
        for ws in list(self.connections):
            pending = self._sending.get(ws)
            if pending is not None and not pending.done():
                self.counters.skipped_states += 1  # a slow page misses a state, nobody waits for it
                continue
            self._sending[ws] = asyncio.ensure_future(self._send(ws, message))
        if ended:
            self._saving = asyncio.ensure_future(self._finish_trial())
        self.warn.flush()

    async def run(self, host: str, port: int, on_ready: Callable[[str, int], None] | None = None) -> None:
        """Serve until cancelled (Ctrl-C)."""
        self.gate.host = host
        async with serve(self._handler, host, port, process_request=self._http, create_connection=StrictConnection,
                         max_size=protocol.MAX_FRAME_BYTES, ping_interval=5, ping_timeout=10) as server:
            bound = next(iter(server.sockets)).getsockname()[1]
            self.gate.port = bound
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
