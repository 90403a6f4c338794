"""Point selection: which closest points an MPC's distance constraints hold, as a strategy.

The paper's two controllers differ only here. Four strategies are built in, along two axes:

- granularity: one current closest point per convex **hull** (the paper's baseline) or per
  **link** (over the link's hulls);
- time: the **current** closest points only, or **current + future**: also the closest point at
  each predicted step n_i (default N/2) found by rolling the previous plan forward from x(k),
  shrunk where the body intersects (Alg. 2), smoothed (Alg. 3) and brought back to x(k) (Alg. 1).

``link_current_future`` is the paper's new controller; ``hull_current`` its baseline. The other two
isolate each axis: ``link_current`` has the new controller's granularity without its future
points, ``hull_current_future`` the baseline's granularity with them. A strategy is cheap (no
symbolic work), so a point model can be replayed along any run without building an MPC
(:class:`PointModel`).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from typing import NamedTuple

import numpy as np

from igtbench.control.params import ControllerParams, PointSelection, StepTimings
from igtbench.control.problem import MPCProblem, PointPrediction, PointSet
from igtbench.control.shrink import ShrinkError, shrink_closest_point, smooth_future_points
from igtbench.model import distance_kernels
from igtbench.model.distance import HullDistances
from igtbench.model.world import World

log = logging.getLogger(__name__)

REPLAY_BATCH_CONFIGS = 128  # configurations per batched query of select_along (each answer is as alone)


class PointSelector:
    """Finds the closest points of a :class:`PointSelection` (per hull or per link, at x(k) and
    optionally at predicted steps n_i) step by step.

    ``point_links`` gives the link of every tracked point: the first ``n_current_points`` are
    current closest points, the rest future ones (n_i-major). ``select`` keeps Alg. 3's state from
    step to step; ``reset`` forgets it.
    """

    def __init__(self, world: World, params: ControllerParams, selection: PointSelection | str) -> None:
        self.world, self.params = world, params
        self.selection = PointSelection.parse(selection)
        self.per = self.selection.per
        self.future_steps = params.resolved_future_steps() if self.selection.future else []
        robot = world.robot
        # The link of each body whose closest point is tracked.
        self.body_links = robot.hull_links.copy() if self.per == "hull" else np.arange(len(robot.link_names))
        n = len(self.body_links)
        self.n_current_points = n
        self.point_links = np.concatenate([self.body_links] * (1 + len(self.future_steps)))
        self._future_steps = np.asarray(self.future_steps, dtype=np.intp)
        self.reset()

    def reset(self) -> None:
        self.shrink_failures = 0
        self._prev_current: np.ndarray | None = None  # (n_current_points, 3), link coordinates
        self._prev_future: dict[int, np.ndarray] = {}  # per future step n_i, (n_current_points, 3)

    def select(self, q: np.ndarray, plan_shifted: np.ndarray, timings: StepTimings) -> PointSet:
        """The tracked points at ``q``, the future ones along ``plan_shifted`` (the previous plan
        shifted by one sample); adds its query and bookkeeping time to ``timings``."""
        if not self.future_steps:
            return self._current_only(q, timings)
        return self._with_future(q, plan_shifted, timings)

    def select_along(self, qs: np.ndarray, plans_shifted: np.ndarray) -> list[PointSet]:
        """:meth:`select` at every ``qs[k]`` in turn (plans ``plans_shifted[k]``), from a reset
        state, with the same answers; the distance queries, which do not depend on Alg. 3's state,
        go in a few batched calls (a replay of a whole run, for Fig. 5)."""
        self.reset()
        found: list[list[tuple[HullDistances, np.ndarray]]] = []
        per = 1 + len(self.future_steps)
        steps = max(1, REPLAY_BATCH_CONFIGS // per)
        for start in range(0, len(qs), steps):
            configs = np.vstack([self._configs(q, plan) for q, plan in
                                 zip(qs[start:start + steps], plans_shifted[start:start + steps], strict=True)])
            answers = self._at(configs)
            found.extend(answers[i:i + per] for i in range(0, len(answers), per))
        if not self.future_steps:
            return [PointSet(hd.robot_point, hd.distance_m, hd.normal) for (hd, _), in found]
        # Alg. 1-3 step by step (its state carries over), then the future points' distances,
        # which do not feed back into that state, in one batched query.
        futures = [self._future_points(q, plan, f) for q, plan, f in zip(qs, plans_shifted, found, strict=True)]
        if not futures:
            return []
        d_all, n_all = self.world.distances.point_distances(np.vstack([p_lin for _, _, p_lin in futures]))
        n = len(futures[0][1])
        return [self._point_set(now, p_hat, p_lin, d_all[k * n:(k + 1) * n], n_all[k * n:(k + 1) * n])
                for k, (now, p_hat, p_lin) in enumerate(futures)]

    def _configs(self, q: np.ndarray, plan_shifted: np.ndarray) -> np.ndarray:
        """The configurations of one step's queries: x(k), then every x_{n_i|k} along the plan."""
        if not self.future_steps:
            return np.asarray(q, dtype=float)[None]
        return _frame_forms().plan_configs(q, plan_shifted, self.params.ts_s, self._future_steps)

    # ------------------------------------------------------------------ current points only

    def _current_only(self, q: np.ndarray, timings: StepTimings) -> PointSet:
        t0 = time.perf_counter()
        distances = self.world.distances
        hd = distances.hull_distances(q) if self.per == "hull" else distances.link_distances(q)[0]
        timings.distances_ms += 1e3 * (time.perf_counter() - t0)
        return PointSet(hd.robot_point, hd.distance_m, hd.normal)

    # ------------------------------------------------------------------ Alg. 1-3

    def _at(self, configs: np.ndarray) -> list[tuple[HullDistances, np.ndarray]]:
        """Per configuration: the bodies' closest points (per hull or per link) and the poses of
        the bodies' links."""
        distances = self.world.distances
        if self.per == "link":
            return distances.link_distances_at(configs)
        links = self.world.robot.hull_links
        return [(hd, poses[links]) for hd, poses in distances.hull_distances_at(configs)]

    def _hull_of(self, body: int, found: HullDistances) -> int:
        if self.per == "hull" or found.hull_index is None:
            return body
        return int(found.hull_index[body])

    def _shrunk_point(self, body: int, hull: int, obstacle: int, pose: np.ndarray, witness: np.ndarray) -> np.ndarray:
        """Alg. 1 lines 5-8 for a body that intersects an obstacle at the predicted pose: its
        closest point by shrinking (Alg. 2), in link coordinates; the witness point if that fails."""
        try:
            return shrink_closest_point(
                self.world.robot.hulls[hull].mesh, pose, self.world.scenario.meshes[obstacle],
                self.params.shrink_gamma, self.params.shrink_max_iterations,
            ).point_link
        except ShrinkError as exc:
            self.shrink_failures += 1
            log.debug("body %d: shrinking failed (%s); using the witness point", body, exc)
            return witness

    def _with_future(self, q: np.ndarray, plan_shifted: np.ndarray, timings: StepTimings) -> PointSet:
        """Alg. 1-3 at ``q``: its queries' time goes to ``timings.distances_ms``, the rest to
        ``timings.points_ms``."""
        t_start = time.perf_counter()
        configs = self._configs(q, plan_shifted)
        t0 = time.perf_counter()
        found = self._at(configs)  # x(k) and every x_{n_i|k}
        t_query = time.perf_counter() - t0
        now, p_hat, p_lin = self._future_points(q, plan_shifted, found)
        t0 = time.perf_counter()
        d_lin, n_lin = self.world.distances.point_distances(p_lin)
        t_query += time.perf_counter() - t0
        points = self._point_set(now, p_hat, p_lin, d_lin, n_lin)
        timings.distances_ms += 1e3 * t_query
        timings.points_ms += 1e3 * (time.perf_counter() - t_start - t_query)
        return points

    def _future_points(self, q: np.ndarray, plan_shifted: np.ndarray, found: list[tuple[HullDistances, np.ndarray]]
                       ) -> tuple[HullDistances, np.ndarray, np.ndarray]:
        """Alg. 1-3 from this step's answers ``found`` at :meth:`_configs` (advancing Alg. 3's
        state): the current closest points, the future points at x(k) (``p_hat``) and where their
        distance is linearised (``p_lin``: ``p_hat``, or the point at x_{n_i|k})."""
        n = self.n_current_points
        link_of, world_of = _frame_forms()[:2]
        (now, poses_now), *futures = found
        current_link = link_of(poses_now, now.robot_point)
        p_hat = np.empty((len(futures) * n, 3))
        at_future = self.params.future_linearisation == "predicted"
        p_lin = np.empty_like(p_hat) if at_future else p_hat
        for fi, (n_i, (fut, poses_f)) in enumerate(zip(self.future_steps, futures, strict=True)):
            r_found = link_of(poses_f, fut.robot_point)  # Alg. 1 line 4
            for b in np.flatnonzero(fut.distance_m < 0.0).tolist():
                r_found[b] = self._shrunk_point(b, self._hull_of(b, fut), int(fut.obstacle_index[b]),
                                                poses_f[b], r_found[b])
            r_hat = smooth_future_points(r_found, current_link, self._prev_current, self._prev_future.get(n_i),
                                         self.params.point_smoothing_m)
            self._prev_future[n_i] = r_hat
            p_hat[fi * n:(fi + 1) * n] = world_of(poses_now, r_hat)  # Alg. 1: p = H(x(k)) r
            if at_future:
                p_lin[fi * n:(fi + 1) * n] = world_of(poses_f, r_hat)  # the point at x_{n_i|k}
        self._prev_current = current_link
        return now, p_hat, p_lin

    def _point_set(self, now: HullDistances, p_hat: np.ndarray, p_lin: np.ndarray, d_lin: np.ndarray,
                   n_lin: np.ndarray) -> PointSet:
        """The step's tracked points: the current ones, then the future ones with the distances
        and normals found at ``p_lin``."""
        d_hat = d_lin
        if self.params.future_linearisation == "predicted":
            # The distance of a point to a convex obstacle is convex in the point, so its tangent
            # plane at the predicted position p_f, d(p) >= d_f + n_f^T (p - p_f), is a lower bound
            # everywhere. The MPC moves the point from p_hat, so shift the offset there.
            d_hat = _frame_forms().plus_dot_rows(d_lin, n_lin, p_hat, p_lin)
        return PointSet(np.vstack([now.robot_point, p_hat]), np.concatenate([now.distance_m, d_hat]),
                        np.vstack([now.normal, n_lin]))


@dataclass
class PointModel:
    """A point selection with its linear distance model: what Fig. 5 scores, without an MPC."""

    selector: PointSelector
    prediction: PointPrediction

    @classmethod
    def build(cls, selection: PointSelection | str, world: World, params: ControllerParams) -> PointModel:
        selector = PointSelector(world, params, selection)
        return cls(selector, PointPrediction(MPCProblem(world.robot, selector.point_links, params)))

    @property
    def horizon(self) -> int:
        return self.prediction.problem.params.N


def to_link(poses: np.ndarray, points_world: np.ndarray) -> np.ndarray:
    """Points (n, 3) in world coordinates to the coordinates of their links (poses (n, 4, 4))."""
    return (poses[:, :3, :3].transpose(0, 2, 1) @ (points_world - poses[:, :3, 3])[:, :, None])[:, :, 0]


def to_world(poses: np.ndarray, points_link: np.ndarray) -> np.ndarray:
    """Points (n, 3) in link coordinates to world coordinates."""
    return (poses[:, :3, :3] @ points_link[:, :, None])[:, :, 0] + poses[:, :3, 3]


def _plan_configs(q: np.ndarray, plan_shifted: np.ndarray, ts_s: float, steps: np.ndarray) -> np.ndarray:
    """x(k), then x_{n_i|k} for every n_i in ``steps``: the plan rolled forward (Alg. 1 line 3)."""
    q_plan = q + ts_s * np.cumsum(plan_shifted, axis=0)  # x_{i|k}, i = 1..N
    return np.vstack([q[None], q_plan[steps - 1]])


def _plus_dot_rows(d: np.ndarray, n: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``d + einsum("ij,ij->i", n, x - y)``: distances moved along their normals."""
    return d + np.einsum("ij,ij->i", n, x - y)


class _FrameForms(NamedTuple):
    """Alg. 1's arithmetic: :func:`to_link`, :func:`to_world`, the distance shift and the plan
    rolled forward, in numpy or compiled (the same numbers, :mod:`igtbench.model.distance_kernels`;
    the smoothing, Alg. 3, chooses its form itself)."""

    to_link: Callable[[np.ndarray, np.ndarray], np.ndarray]
    to_world: Callable[[np.ndarray, np.ndarray], np.ndarray]
    plus_dot_rows: Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray]
    plan_configs: Callable[[np.ndarray, np.ndarray, float, np.ndarray], np.ndarray]


_NUMPY_FORMS = _FrameForms(to_link, to_world, _plus_dot_rows, _plan_configs)


def _frame_forms() -> _FrameForms:
    """The compiled forms where the kernels serve, else the numpy ones."""
    return _compiled_forms() if distance_kernels.enabled() else _NUMPY_FORMS


@cache
def _compiled_forms() -> _FrameForms:
    """The kernels as :data:`_NUMPY_FORMS`' functions take and return arrays (made once)."""
    k = distance_kernels.compiled()
    c = np.ascontiguousarray

    def link(poses: np.ndarray, points: np.ndarray) -> np.ndarray:
        out = np.empty((len(points), 3))
        k.to_link(c(poses), c(points), out)
        return out

    def world(poses: np.ndarray, points: np.ndarray) -> np.ndarray:
        out = np.empty((len(points), 3))
        k.to_world(c(poses), c(points), out)
        return out

    def plus_dot_rows(d: np.ndarray, n: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        out = np.array(d, dtype=float)
        k.dot_rows(c(n), c(x), c(y), out)
        return out

    def plan_configs(q: np.ndarray, plan_shifted: np.ndarray, ts_s: float, steps: np.ndarray) -> np.ndarray:
        out = np.empty((1 + len(steps), len(q)))
        k.plan_configs(c(q, dtype=float), c(plan_shifted, dtype=float), ts_s, steps, out)
        return out

    return _FrameForms(link, world, plus_dot_rows, plan_configs)
