"""The two controllers: baseline (current closest point per hull) and predictive (Alg. 1-3).

Both share :class:`MPCController`: the same MPC core, warm start, failure handling and step
bookkeeping. They differ only in :meth:`MPCController.tracked_points`, i.e. which points the
distance constraints hold.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import (
    AliasChoices,
    Field,
    field_validator,
    model_validator,
)

from igtbench.control.mpc import MPCCore
from igtbench.control.problem import MPCParams, PointSet
from igtbench.control.shrink import (
    ShrinkError,
    shrink_closest_point,
    smooth_future_points,
)
from igtbench.defaults import POINT_SMOOTHING_M
from igtbench.model.config import load_model, validated
from igtbench.model.world import World

log = logging.getLogger(__name__)

CONTROLLERS = ("baseline", "predictive")
ControllerName = Literal["baseline", "predictive"]


class ControllerParams(MPCParams):
    """MPC parameters plus the predictive controller's own settings (ignored by the baseline)."""

    future_steps: list[int] | None = Field(None, description="n_i; default [N // 2]")
    point_smoothing_m: float = Field(
        POINT_SMOOTHING_M, ge=0.0, validation_alias=AliasChoices("point_smoothing_m", "d_min_m"),
        description="point-smoothing threshold of Alg. 3 (the paper's d_min; files may still call it d_min_m)")
    shrink_gamma: float = Field(0.9, gt=0.0, lt=1.0)
    shrink_max_iterations: int = Field(8, ge=1, le=50)
    future_linearisation: Literal["current", "predicted"] = Field(
        "current",
        description="where the future point's distance is linearised: at x(k) (the paper's Alg. 1) "
                    "or at its predicted configuration x_{n_i|k}",
    )
    on_qp_failure: Literal["hold_plan", "brake"] = Field(
        "hold_plan",
        description="a step whose QP failed: apply the previous plan (brake once it is used up), or brake at once",
    )

    @field_validator("future_steps")
    @classmethod
    def _positive(cls, steps: list[int] | None) -> list[int] | None:
        if steps is not None and (not steps or min(steps) < 1):
            raise ValueError("future_steps must be a non-empty list of steps >= 1")
        return steps

    @model_validator(mode="after")
    def _within_horizon(self) -> ControllerParams:
        if self.future_steps is not None and max(self.future_steps) > self.N:
            raise ValueError(f"future_steps {self.future_steps} exceed the horizon N = {self.N}")
        return self

    def resolved_future_steps(self) -> list[int]:
        return sorted(set(self.future_steps or [self.N // 2]))  # within N: checked on validation


# The paper's tuned parameters (Table II).
PAPER_PARAMS: dict[str, dict] = {
    "baseline": {"N": 16, "S": 1.1e5, "eps_ub": 0.12},
    "predictive": {"N": 16, "S": 1.8e5, "eps_ub": 5.2e-3},
}


def load_params(path: Path | str | None, controller: str, **overrides: object) -> ControllerParams:
    """Parameters from a YAML file (or the paper's for ``controller``), with command-line
    overrides; a bad value is a one-line :class:`ConfigError` naming the file (once) or the option."""
    base = load_model(ControllerParams, path).model_dump(exclude_unset=True) if path else dict(PAPER_PARAMS[controller])
    given = {k: v for k, v in overrides.items() if v is not None}
    options = {k: "--" + k.replace("_", "-") for k in given}
    return validated(ControllerParams, base | given, str(path) if path else f"{controller} parameters", options)


@dataclass
class StepTimings:
    distances_ms: float = 0.0  # geometry queries at x(k) (and along the plan for Alg. 1)
    points_ms: float = 0.0  # Alg. 1-3 bookkeeping beyond the queries
    qp_build_ms: float = 0.0
    qp_solve_ms: float = 0.0
    total_ms: float = 0.0  # the whole control step (what t_c measures), without logging work


@dataclass
class ControlStep:
    u: np.ndarray  # applied input (3,)
    plan: np.ndarray  # (N, 3)
    points: PointSet
    predicted_distances_m: np.ndarray  # (N, M): linear model for steps i = 1..N
    success: bool
    status: str
    timings: StepTimings = field(default_factory=StepTimings)
    fallback: bool = False  # the QP was solved by the fallback solver


def _stops_without_reversing(u: float, a: float, da: float, ts: float) -> bool:
    """From speed u >= 0 and acceleration a: ramping a up by da per step until |a| <= da,
    does u stay >= 0? (From there a last step can land on zero within the jerk limit.)"""
    if u < -1e-12:
        return False
    while a < -da:
        a += da
        u += ts * a
        if u < -1e-12:
            return False
    return True


def shift_plan(plan: np.ndarray) -> np.ndarray:
    """The previous plan moved one sample earlier, its last input repeated."""
    return np.vstack([plan[1:], plan[-1:]])


class MPCController:
    """Common step logic; subclasses choose the tracked points."""

    name = "mpc"

    def __init__(self, world: World, params: ControllerParams, point_links: np.ndarray, n_current_points: int) -> None:
        """``point_links``: the link of each tracked point; the first ``n_current_points`` are
        current closest points (the rest, of the predictive controller, future ones)."""
        self.world = world
        self.n_current_points = n_current_points
        self.params = params
        self.core = MPCCore(world.robot, point_links, params)
        self._reset_state()

    def reset(self) -> None:
        """Forget everything of the previous run (plan, solver state, counters)."""
        self.core.reset()
        self._reset_state()

    def _reset_state(self) -> None:
        self._plan = np.zeros((self.params.N, self.world.robot.n_joints))
        self._failures_in_a_row = 0
        self.qp_failures = 0

    def tracked_points(self, q: np.ndarray, plan_shifted: np.ndarray, timings: StepTimings) -> PointSet:
        raise NotImplementedError

    def _brake(self, u_last: np.ndarray, u_last2: np.ndarray) -> np.ndarray:
        """A plan to rest within the velocity, acceleration and jerk limits.

        Per joint and step, take the strongest deceleration that the jerk limit allows from the
        current acceleration and from which the joint can still come to rest without reversing
        (checked by ramping the acceleration back to zero at the jerk limit).
        """
        lim, ts = self.world.robot.limits, self.params.ts_s
        plan = np.zeros_like(self._plan)
        for j in range(len(u_last)):
            u, a = float(u_last[j]), float(u_last[j] - u_last2[j]) / ts
            sgn = np.sign(u)
            u, a = sgn * u, sgn * a  # work with u >= 0; braking means a < 0
            a_max, da = float(lim.a_max[j]), float(lim.j_max[j]) * ts
            for i in range(len(plan)):
                if u <= 0.0:
                    break
                lo, hi = max(a - da, -a_max), min(a + da, a_max)
                if u <= da * ts and lo <= -u / ts <= hi:
                    a, u = -u / ts, 0.0  # land on rest; the next step's acceleration 0 is in reach
                else:
                    for a_new in np.linspace(lo, hi, 81):
                        if _stops_without_reversing(u + ts * a_new, a_new, da, ts):
                            break
                    a, u = a_new, u + ts * a_new
                plan[i, j] = sgn * max(u, 0.0)
        return plan

    def step(self, q: np.ndarray, xd: np.ndarray, u_last: np.ndarray, u_last2: np.ndarray) -> ControlStep:
        t_start = time.perf_counter()
        timings = StepTimings()
        shifted = shift_plan(self._plan)
        points = self.tracked_points(q, shifted, timings)
        result = self.core.solve(q, xd, shifted, u_last, u_last2, points)
        timings.qp_build_ms, timings.qp_solve_ms = result.build_ms, result.solve_ms
        if result.success:
            plan = result.plan
            self._failures_in_a_row = 0
        else:
            self.qp_failures += 1
            self._failures_in_a_row += 1
            if self.qp_failures == 1:
                log.warning("%s: QP failed (%s); %s", self.name, result.status,
                            "applying the previous plan" if self.params.on_qp_failure == "hold_plan" else "braking")
            # The previous plan's next input satisfied the limits when it was planned; once it
            # is used up, brake.
            hold = self.params.on_qp_failure == "hold_plan" and self._failures_in_a_row < self.params.N
            plan = shifted if hold else self._brake(u_last, u_last2)
        self._plan = plan
        timings.total_ms = 1e3 * (time.perf_counter() - t_start)
        # For the record only (Fig. 5), so outside the timed step.
        predicted, _ = self.core.predicted_distances(q, plan, points)
        return ControlStep(plan[0].copy(), plan, points, predicted, result.success, result.status, timings,
                           result.fallback)


class BaselineController(MPCController):
    """One current closest point per convex hull, fixed on its link over the horizon."""

    name = "baseline"

    def __init__(self, world: World, params: ControllerParams) -> None:
        super().__init__(world, params, world.robot.hull_links, len(world.robot.hulls))

    def tracked_points(self, q: np.ndarray, plan_shifted: np.ndarray, timings: StepTimings) -> PointSet:
        t0 = time.perf_counter()
        hd = self.world.distances.hull_distances(q)
        timings.distances_ms += 1e3 * (time.perf_counter() - t0)
        return PointSet(hd.robot_point, hd.distance_m, hd.normal)


class PredictiveController(MPCController):
    """Per link: the current closest point and the future closest point(s) of Alg. 1-3.

    ``future_linearisation: predicted`` (beyond the paper) linearises a future point's distance at
    the configuration where it was found, x_{n_i|k}, instead of at x(k): still a lower bound of the
    true distance to that obstacle (convexity), and much tighter near the end of the horizon, where
    the linearisation at x(k) predicts contacts that are not there.
    """

    name = "predictive"

    def __init__(self, world: World, params: ControllerParams) -> None:
        self.future_steps = params.resolved_future_steps()
        n_links = len(world.robot.link_names)
        links = np.arange(n_links)
        super().__init__(world, params, np.concatenate([links] + [links] * len(self.future_steps)), n_links)

    def _reset_state(self) -> None:
        super()._reset_state()
        self.shrink_failures = 0
        self._prev_current: np.ndarray | None = None  # (n_links, 3), link coordinates
        self._prev_future: dict[int, np.ndarray] = {}  # per future step n_i, (n_links, 3)

    def _shrunk_point_link(self, link: int, hull: int, obstacle: int, pose: np.ndarray, witness_link: np.ndarray) -> np.ndarray:
        """Alg. 1 lines 5-8 for a link that intersects an obstacle at the predicted pose: its
        closest point by shrinking (Alg. 2), in link coordinates; the witness point if that fails."""
        try:
            return shrink_closest_point(
                self.world.robot.hulls[hull].mesh, pose, self.world.scenario.meshes[obstacle],
                self.params.shrink_gamma, self.params.shrink_max_iterations,
            ).point_link
        except ShrinkError as exc:
            self.shrink_failures += 1
            log.debug("link %d: shrinking failed (%s); using the witness point", link, exc)
            return witness_link

    def tracked_points(self, q: np.ndarray, plan_shifted: np.ndarray, timings: StepTimings) -> PointSet:
        distances = self.world.distances
        n_links = len(self.world.robot.link_names)
        t_start = time.perf_counter()
        q_plan = q + self.params.ts_s * np.cumsum(plan_shifted, axis=0)  # x_{i|k}, i = 1..N (Alg. 1 line 3)
        configs = np.vstack([q[None], q_plan[np.asarray(self.future_steps) - 1]])
        t0 = time.perf_counter()
        (now, poses_now), *futures = distances.link_distances_at(configs)  # x(k) and every x_{n_i|k}
        t_query = time.perf_counter() - t0
        current_link = _to_link(poses_now, now.robot_point)
        p_hat = np.empty((len(futures) * n_links, 3))
        at_future = self.params.future_linearisation == "predicted"
        p_lin = np.empty_like(p_hat) if at_future else p_hat  # where the distance is linearised
        for fi, (n_i, (fut, poses_f)) in enumerate(zip(self.future_steps, futures, strict=False)):
            r_found = _to_link(poses_f, fut.robot_point)  # Alg. 1 line 4
            for li in np.flatnonzero(fut.distance_m < 0.0).tolist():
                r_found[li] = self._shrunk_point_link(li, int(fut.hull_index[li]), int(fut.obstacle_index[li]),
                                                      poses_f[li], r_found[li])
            r_hat = smooth_future_points(r_found, current_link, self._prev_current, self._prev_future.get(n_i),
                                         self.params.point_smoothing_m)
            self._prev_future[n_i] = r_hat
            p_hat[fi * n_links:(fi + 1) * n_links] = _to_world(poses_now, r_hat)  # Alg. 1: p = H(x(k)) r
            if at_future:
                p_lin[fi * n_links:(fi + 1) * n_links] = _to_world(poses_f, r_hat)  # the point at x_{n_i|k}
        t0 = time.perf_counter()
        d_hat, n_hat = distances.point_distances(p_lin)
        t_query += time.perf_counter() - t0
        if at_future:
            # The distance of a point to a convex obstacle is convex in the point, so its tangent
            # plane at the predicted position p_f, d(p) >= d_f + n_f^T (p - p_f), is a lower bound
            # everywhere. The MPC moves the point from p_hat, so shift the offset there.
            d_hat = d_hat + np.einsum("ij,ij->i", n_hat, p_hat - p_lin)
        self._prev_current = current_link
        timings.distances_ms += 1e3 * t_query
        timings.points_ms += 1e3 * (time.perf_counter() - t_start - t_query)
        return PointSet(np.vstack([now.robot_point, p_hat]), np.concatenate([now.distance_m, d_hat]),
                        np.vstack([now.normal, n_hat]))


def _to_link(poses: np.ndarray, points_world: np.ndarray) -> np.ndarray:
    """Points (n, 3) in world coordinates to the coordinates of their links (poses (n, 4, 4))."""
    return (poses[:, :3, :3].transpose(0, 2, 1) @ (points_world - poses[:, :3, 3])[:, :, None])[:, :, 0]


def _to_world(poses: np.ndarray, points_link: np.ndarray) -> np.ndarray:
    """Points (n, 3) in link coordinates to world coordinates."""
    return (poses[:, :3, :3] @ points_link[:, :, None])[:, :, 0] + poses[:, :3, 3]


def make_controller(name: str, world: World, params: ControllerParams) -> MPCController:
    if name == "baseline":
        return BaselineController(world, params)
    if name == "predictive":
        return PredictiveController(world, params)
    raise ValueError(f"unknown controller '{name}' (choose {', '.join(CONTROLLERS)})")
