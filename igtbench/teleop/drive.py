"""Free driving: one controller, reset and pause, and (with ``--out``) every drive recorded.

Each drive (from a start or reset to the next reset, or to the end of the server) with at least
one sample is written to ``DIR/drives/<n>/`` as ``igtbench simulate`` writes a run
(trajectory.csv/npz, summary.json, plots, manifest.json, the kept robot and scenario files) plus
``stick.csv``, so ``igtbench view DIR/drives/<n>`` (or ``igtbench view DIR --movement n``)
replays it. ``DIR/teleop.json`` marks the folder.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, TypedDict

import numpy as np

from igtbench.control.controllers import ControllerParams
from igtbench.folder import Stage
from igtbench.io import write_json
from igtbench.model.specs import DEFAULT_ROBOT, DEFAULT_SCENARIO
from igtbench.sim.simulator import Trajectory
from igtbench.teleop.record import drive_folders, write_live_run
from igtbench.teleop.session import Session

MARKER = "teleop.json"
TELEOP = Stage("teleop", None, (MARKER,), precedence=45)  # igtbench teleop --out


class DriveStatus(TypedDict):
    """What the page shows of a free drive."""

    phase: str
    elapsed_s: float


class FreeDrive:
    """The page's free-driving mode. Phases: ``running`` or ``paused``."""

    def __init__(self, session: Session, params: ControllerParams, out_dir: Path | None = None,
                 robot: Path | None = None, scenario: Path | None = None) -> None:
        self.session, self.params, self.out_dir = session, params, out_dir
        self._robot, self._scenario = robot or DEFAULT_ROBOT, scenario or DEFAULT_SCENARIO
        self.phase = "running"
        # Runs a write (function, arguments): directly, or in another process (the server's).
        self.writer: Callable[..., Any] = lambda fn, *args: fn(*args)
        self.saved: list[Path] = []
        self.taken: list[int] = []
        if out_dir is not None:
            earlier = drive_folders(out_dir)  # a folder of earlier sessions: number on after them
            self._first = int(earlier[-1].name) + 1 if earlier else 0
            write_json(out_dir / MARKER, {"kind": "drive", "controller": session.controller.name,
                                          "params": params.model_dump(), "speed_max_rad_s": session.speed_max_rad_s})

    def step(self, stick: np.ndarray) -> bool:
        if self.phase == "running":
            self.session.step(stick)
        return False  # a drive has no end of its own

    def pause(self, paused: bool) -> None:
        self.phase = "paused" if paused else "running"

    def reset(self) -> tuple[int, Trajectory, np.ndarray, np.ndarray] | None:
        """Back to the start pose; returns the drive so far (for :meth:`write`), None if nothing to keep."""
        taken = self._take()
        self.session.reset()
        return taken

    def _take(self) -> tuple[int, Trajectory, np.ndarray, np.ndarray] | None:
        """The drive so far, as independent arrays (cheap: no file, no distance query), so that
        :meth:`write` can run in another thread while the session drives on."""
        if self.out_dir is None or not self.session.steps:
            return None
        n = self._first + len(self.taken)
        traj = self.session.trajectory(n)
        assert traj is not None  # the session has samples
        self.taken.append(n)
        return n, traj, self.session.stick_trace(), self.session.brake_trace()

    def write(self, taken: tuple[int, Trajectory, np.ndarray, np.ndarray] | None) -> Path | None:
        """Write a drive taken by :meth:`reset` to ``drives/<n>/`` (touches nothing the live
        loop uses: safe in a saving thread)."""
        if taken is None or self.out_dir is None:
            return None
        n, traj, stick, brake = taken
        folder = self.out_dir / "drives" / f"{n:03d}"
        self.writer(write_live_run, folder, traj, stick, self.params, self.session.speed_max_rad_s, self._robot,
                    self._scenario, {}, None, brake)
        self.saved.append(folder)
        return folder

    def abandon(self, reason: str, deferred: bool = False) -> Callable[[], Path | None] | None:
        """The end of the server (or of the driving tab): keep the drive so far. ``deferred``:
        take it now, and return the writing for the caller to run (in a saving thread)."""
        taken = self.reset()
        if deferred:
            return None if taken is None else (lambda: self.write(taken))
        self.write(taken)
        return None

    def status(self) -> DriveStatus:
        return {"phase": self.phase, "elapsed_s": self.session.t_s}
