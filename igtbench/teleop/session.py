"""The live loop's state, without any web code: a person's stick drives the real controller.

A :class:`Session` holds the world, one controller, the pose and the last two inputs; each
:meth:`Session.step` turns a stick command (a fraction in [-1, 1]^3 of the movement speed limit)
into the desired detector angular velocity and runs one sample through
:func:`igtbench.sim.simulator.advance`, the same step, kinematic update and true-distance measurement
as the offline commands. Every sample since the last :meth:`Session.reset` is kept in a
:class:`igtbench.sim.simulator.Recorder`, so a drive or a study trial becomes an ordinary
:class:`igtbench.sim.simulator.Trajectory`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TypedDict

import numpy as np

from igtbench.control.controllers import Controller, ControlStep
from igtbench.defaults import NEAR_OBSTACLE_M
from igtbench.model.world import World
from igtbench.sim.simulator import Recorder, Trajectory, advance
from igtbench.teleop.brake import brake_plan, check_stopping_path

# Slower than this on every joint is "at rest" on the page (0.3 deg/s): the baseline pushed
# against its 12 cm margin from the clinical start (stick +-y or +-z) keeps inputs of 3e-6 to
# 1.5e-3 rad/s, which read as "moving"; the slowest braking sample is 0.01 rad/s.
MOVING_RAD_S = 5e-3


class LiveStateJSON(TypedDict):
    """A :class:`LiveState` as the page draws it (poses as 3 x 4 rows, rounded)."""

    t: float
    q: list[float]
    distance_m: float
    collided: bool
    step_ms: float
    braking: bool
    moving: bool
    solver: dict[str, int]
    poses: list[list[float]]
    points: list[list[float]]
    n_current: int
    pair: list[list[float]]
    stick: list[float]


@dataclass(frozen=True)
class LiveState:
    """What the page shows after a sample (or at rest after a reset)."""

    t_s: float
    q: np.ndarray  # (n_joints,)
    distance_m: float  # true minimum distance at q
    collided: bool  # some sample or interval of this run went below zero
    step_ms: float  # wall time of the last controller step (0 before the first)
    link_poses: np.ndarray  # (n_links, 4, 4)
    points_world: np.ndarray  # (M, 3) tracked points of the last step (none before the first)
    n_current: int  # the first n_current points are current closest points, the rest future ones
    pair: tuple[np.ndarray, np.ndarray]  # true closest pair (robot point, obstacle point)
    stick: np.ndarray  # (3,) the last command, fraction of the speed limit
    braking: bool = False  # the last sample was the braking override's
    moving: bool = False  # some joint had a non-zero input in the last sample
    solver: dict[str, int] | None = None  # this run's QP counts (see Session.solver_counts)

    def to_json(self) -> LiveStateJSON:
        return {"t": round(self.t_s, 6), "q": self.q.tolist(), "distance_m": self.distance_m,
                "collided": self.collided, "step_ms": self.step_ms, "braking": self.braking, "moving": self.moving,
                "solver": self.solver or {},
                "poses": [p[:3, :].ravel().round(6).tolist() for p in self.link_poses],
                "points": self.points_world.round(5).tolist(), "n_current": self.n_current,
                "pair": [self.pair[0].round(5).tolist(), self.pair[1].round(5).tolist()],
                "stick": self.stick.tolist()}


class Session:
    """One controller driven by a stick, sample by sample, from the scenario's start pose."""

    def __init__(self, world: World, controller: Controller, speed_max_rad_s: float, substeps: int = 4,
                 brake: bool = True, guard_m: float = NEAR_OBSTACLE_M) -> None:
        """``brake``: a released stick (all axes zero) brakes the robot to rest (:mod:`.brake`),
        along a stopping path that stays at ``guard_m`` or more from every obstacle (or no
        closer than now, if closer already), unless the controller's own step would do better."""
        self.guard_m = float(guard_m)
        self.world = world
        self.controller = controller
        self.speed_max_rad_s = float(speed_max_rad_s)
        self.substeps = substeps
        self.brake = brake
        self.ts_s = controller.ts_s
        self.reset()

    def reset(self, start_q: np.ndarray | None = None) -> None:
        """Back to the start pose (the scenario's, or ``start_q``), at rest, with a fresh
        controller state and an empty record."""
        self.controller.reset()
        nj = self.world.robot.n_joints
        self.q = np.asarray(self.world.scenario.start_q if start_q is None else start_q, dtype=float).copy()
        self.u_last, self.u_last2 = np.zeros(nj), np.zeros(nj)
        self.recorder = Recorder(self.world, self.controller, self.q, self.world.distances.min_distance(self.q))
        self.sticks: list[np.ndarray] = []
        self.braked: list[bool] = []  # per sample: the braking override's input was applied
        self.brake_refused = 0  # samples whose stopping path was not safe (the controller kept the robot)
        self._counts = {"fallbacks": 0, "failures": 0, "braked": 0}  # kept as the run goes (no sum per tick)
        self._last_points = np.zeros((0, 3))
        self._last_ms = 0.0
        self._last_status = ""

    @property
    def steps(self) -> int:
        return self.recorder.steps

    @property
    def t_s(self) -> float:
        return self.steps * self.ts_s

    @property
    def stick_axes(self) -> int:
        """The stick's axes: the task's (3, or 6 for a twist: linear, then angular)."""
        return self.world.robot.task_dim

    def fit_stick(self, stick: np.ndarray) -> np.ndarray:
        """A command clipped to [-1, 1] on the task's axes: a three-axis command leaves a twist's
        angular part at zero, a six-axis one on a three-axis task keeps its first three."""
        out = np.zeros(self.stick_axes)
        given = np.clip(np.asarray(stick, dtype=float).reshape(-1), -1.0, 1.0)[:self.stick_axes]
        out[:len(given)] = given
        return out

    def desired(self, stick: np.ndarray) -> np.ndarray:
        """x_d_dot of a stick command: each component times the speed limit, on the task's axes
        (the C-arm's detector rotation, an arm's tool velocity or twist)."""
        return self.speed_max_rad_s * self.fit_stick(stick)

    def step(self, stick: np.ndarray) -> LiveState:
        """One sample under ``stick``; returns the state after it."""
        stick = self.fit_stick(stick)
        xd = self.desired(stick)
        braking = self.brake and not stick.any()
        braker = _Braking(self) if braking else None
        controller: Controller = braker or self.controller
        # qpOASES's reports on stdout are silenced for the whole server (teleop.app), not per step.
        sample = advance(self.world, controller, self.q, xd, self.u_last, self.u_last2,
                         self.recorder.d_true[-1], self.substeps)
        self.recorder.add(self.t_s, self.q, xd, sample)
        self.sticks.append(stick)
        self.braked.append(bool(braker is not None and braker.applied))
        self._counts["fallbacks"] += bool(sample.step.fallback)
        self._counts["failures"] += not sample.step.success
        self._counts["braked"] += self.braked[-1]
        self.q = sample.q_next
        self.u_last2, self.u_last = self.u_last, sample.step.u
        self._last_points = sample.step.points.points_world
        self._last_ms = sample.step.timings.total_ms
        self._last_status = sample.step.status
        return self.state(stick)

    def solver_counts(self) -> dict[str, int]:
        """This run's QP record: samples solved by the fallback solver, failed QPs (the robot
        braked), braking samples, and stopping paths refused as unsafe."""
        rec = self.recorder.rec
        return {"fallbacks": int(self._counts["fallbacks"]), "failures": int(self._counts["failures"]),
                "last_fallback": bool(rec["fb"][-1]) if rec["fb"] else False,
                "last_failure": bool(not rec["ok"][-1]) if rec["ok"] else False,
                "braked": int(self._counts["braked"]), "brake_refused": self.brake_refused}

    @property
    def collided(self) -> bool:
        rec = self.recorder
        return bool(min(rec.d_true) < 0.0 or (rec.rec["dint"] and min(rec.rec["dint"]) < 0.0))

    def state(self, stick: np.ndarray | None = None) -> LiveState:
        pair = self.world.distances.nearest_pair(self.q)
        return LiveState(self.t_s, self.q.copy(), float(self.recorder.d_true[-1]), self.collided, self._last_ms,
                         self.world.robot.link_poses(self.q), self._last_points, self.controller.n_current_points,
                         (pair.point_a, pair.point_b), np.zeros(self.stick_axes) if stick is None else stick,
                         bool(self.braked and self.braked[-1]), bool(np.any(np.abs(self.u_last) > MOVING_RAD_S)),
                         self.solver_counts())

    def trajectory(self, index: int) -> Trajectory | None:
        """The run since the last reset (None before its first sample)."""
        return self.recorder.trajectory(index) if self.steps else None

    def stick_trace(self) -> np.ndarray:
        """(K, axes) the stick command of every sample, fractions of the speed limit."""
        return np.array(self.sticks).reshape(-1, self.stick_axes)

    def brake_trace(self) -> np.ndarray:
        """(K,) bool: the braking override drove that sample."""
        return np.array(self.braked, dtype=bool)


class _Braking:
    """The session's controller with the braking override on top, for one released-stick sample.

    The controller still runs its step (with a desired velocity of zero), so its plan, tracked
    points and solver state stay current; its input is replaced by the first input of the
    fastest stop (:func:`igtbench.teleop.brake.brake_plan`) if the whole stopping path keeps the
    true distance at or above the smaller of the present one and the near-obstacle distance
    ``guard_m`` (d_min, 2.5 cm: the page's red zone; :func:`igtbench.teleop.brake.check_stopping_path`).
    If it does not, the controller's own input (constrained away from the obstacles) followed by
    the fastest stop is checked the same way, and applied (the refusal counted) only if its path
    stays farther from the obstacles than the braking path's; otherwise the robot brakes all the
    same.
    """

    def __init__(self, session: Session) -> None:
        self.session = session
        inner = session.controller
        self.name, self.params, self.ts_s = inner.name, inner.params, inner.ts_s
        self.point_links, self.n_current_points = inner.point_links, inner.n_current_points
        self.applied = False

    @property
    def qp_failures(self) -> int:
        return self.session.controller.qp_failures

    def reset(self) -> None:
        self.session.controller.reset()

    def step(self, q: np.ndarray, xd: np.ndarray, u_last: np.ndarray, u_last2: np.ndarray) -> ControlStep:
        s = self.session
        step = s.controller.step(q, xd, u_last, u_last2)
        ts, lim = self.ts_s, s.world.robot.limits
        plan = brake_plan(u_last, u_last2, lim, ts)
        if plan.any():
            # No closer than the clinical near-obstacle distance d_min, or than now if closer already.
            d_now, d_lb = s.recorder.d_true[-1], s.guard_m
            safe, d_brake = check_stopping_path(s.world, q, plan, ts, d_now, d_lb, s.substeps)
            if not safe:
                # The controller's input now, then the fastest stop from there: used instead
                # only if its path keeps the robot farther from every obstacle.
                alternative = np.vstack([step.u[None], brake_plan(step.u, u_last, lim, ts)])
                _, d_alt = check_stopping_path(s.world, q, alternative, ts, d_now, d_lb, s.substeps)
                if d_alt > d_brake:
                    s.brake_refused += 1
                    return step
        n = len(step.plan)  # the controller's horizon
        padded = np.zeros((n, len(u_last)))
        padded[:min(n, len(plan))] = plan[:n]
        predict = getattr(s.controller, "predicted_distances", None)  # an MPC's distance model, on the new plan
        predicted = predict(q, padded, step.points) if predict is not None and step.predicted_distances_m is not None \
            else None
        self.applied = True
        return replace(step, u=padded[0].copy(), plan=padded, predicted_distances_m=predicted)
