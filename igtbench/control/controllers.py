"""What a controller is (:class:`Controller`) and the MPC shared controller of Eq. 16.

The simulator, the live session and every stage depend only on :class:`Controller`. The MPC
controllers share :class:`MPCController` (one core, warm start, failure handling and step
bookkeeping) and differ only in their point selection (:mod:`igtbench.control.points`). The named
controllers (baseline, predictive, plug-ins) are in :mod:`igtbench.control.registry`.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from igtbench.control.mpc import MPCCore
from igtbench.control.params import HULL_CURRENT, LINK_CURRENT_FUTURE, ControllerParams, PointSelection, StepTimings
from igtbench.control.points import PointSelector
from igtbench.control.problem import PointSet
from igtbench.control.self_pairs import PairSelection
from igtbench.model.world import World

__all__ = ["Controller", "ControllerParams", "ControlStep", "MPCController", "BaselineController",
           "PredictiveController", "StepTimings", "shift_plan"]

log = logging.getLogger(__name__)


@dataclass
class ControlStep:
    u: np.ndarray  # applied input (3,)
    plan: np.ndarray  # (N, 3): the inputs it expects to apply (N = 1 for a controller without a plan)
    points: PointSet  # the closest points it looked at (M may be 0)
    predicted_distances_m: np.ndarray | None  # (N, M): its distance model at steps i = 1..N; None: none
    success: bool
    status: str
    timings: StepTimings = field(default_factory=StepTimings)
    fallback: bool = False  # the QP was solved by the fallback solver
    recovered: bool = False  # the QP failed and its relaxed version (on_qp_failure: recover) gave the plan


@runtime_checkable
class Controller(Protocol):
    """What the simulator, the live session and the stages need of a controller.

    ``point_links`` is the link of each point in ``ControlStep.points`` (the first
    ``n_current_points`` are current closest points); ``qp_failures`` counts the steps whose
    optimisation failed since ``reset`` (0 for a controller that solves none).
    """

    @property
    def name(self) -> str: ...

    @property
    def params(self) -> Any: ...  # a pydantic model with at least ts_s

    @property
    def point_links(self) -> np.ndarray: ...

    @property
    def n_current_points(self) -> int: ...

    @property
    def qp_failures(self) -> int: ...

    @property
    def ts_s(self) -> float: ...

    def reset(self) -> None: ...

    def step(self, q: np.ndarray, xd: np.ndarray, u_last: np.ndarray, u_last2: np.ndarray) -> ControlStep: ...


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
    """The MPC shared controller of Eq. 16 with a point-selection strategy
    (:mod:`igtbench.control.points`): the same core, warm start and failure handling for every
    strategy. Satisfies :class:`Controller`."""

    def __init__(self, world: World, params: ControllerParams, points: PointSelection | str, name: str = "mpc") -> None:
        """``points``: the point selection (``params.points`` overrides it)."""
        self.world = world
        self.name = name
        self.params = params
        self.points = PointSelector(world, params, params.points or points)
        self.point_links = self.points.point_links
        self.n_current_points = self.points.n_current_points
        # Self pairs the MPC constrains (the robot file's self_collision.constrain); the static
        # base's side of a pair is link -1. With future points, the pairs' future witness points too.
        sc, spec = world.self_collision, world.robot.spec.self_collision
        self.self_pairs = (PairSelection(sc, self.points.future_steps, params.ts_s)
                           if sc is not None and spec is not None and spec.constrain else None)
        pair_links = None if self.self_pairs is None else self.self_pairs.pair_links
        self.core = MPCCore(world.robot, self.point_links, params, pair_links=pair_links)
        self._reset_state()

    @property
    def ts_s(self) -> float:
        return self.params.ts_s

    @property
    def point_selection(self) -> PointSelection:
        """The selection this controller runs (what its run records and Fig. 5 replays)."""
        return self.points.selection

    @property
    def future_steps(self) -> list[int]:
        return self.points.future_steps

    @property
    def shrink_failures(self) -> int:
        return self.points.shrink_failures

    def reset(self) -> None:
        """Forget everything of the previous run (plan, solver state, counters, Alg. 3 state)."""
        self.core.reset()
        self.points.reset()
        self._reset_state()

    def _reset_state(self) -> None:
        self._plan = np.zeros((self.params.N, self.world.robot.n_joints))
        self._failures_in_a_row = 0
        self.qp_failures = 0
        self.qp_recoveries = 0  # failed steps whose plan came from the recovery QP

    def tracked_points(self, q: np.ndarray, plan_shifted: np.ndarray, timings: StepTimings) -> PointSet:
        return self.points.select(q, plan_shifted, timings)

    def predicted_distances(self, q: np.ndarray, plan: np.ndarray, points: PointSet) -> np.ndarray:
        """(N, M): the linear model's distance of every tracked point at steps i = 1..N of ``plan``."""
        return self.core.predicted_distances(q, plan, points)[0]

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
        pairs = None
        if self.self_pairs is not None:  # a distance query too: timed with the obstacles'
            t0 = time.perf_counter()
            pairs = self.self_pairs.select(q, shifted)
            timings.distances_ms += 1e3 * (time.perf_counter() - t0)
        result = self.core.solve(q, xd, shifted, u_last, u_last2, points, pairs)
        timings.qp_build_ms, timings.qp_solve_ms = result.build_ms, result.solve_ms
        recovered = False
        if result.success:
            plan = result.plan
            self._failures_in_a_row = 0
        else:
            self.qp_failures += 1
            self._failures_in_a_row += 1
            policy = self.params.on_qp_failure
            if self.qp_failures == 1:
                log.warning("%s: QP failed (%s); %s", self.name, result.status,
                            {"hold_plan": "applying the previous plan", "brake": "braking",
                             "recover": "solving it relaxed to no closer than braking"}[policy])
            if policy == "recover":
                brake = self._brake(u_last, u_last2)
                relaxed = self.core.recover(brake)
                timings.qp_solve_ms += relaxed.solve_ms
                recovered = relaxed.success
                plan = relaxed.plan if recovered else brake
                self.qp_recoveries += int(recovered)
            else:
                # The previous plan's next input satisfied the limits when it was planned; once it
                # is used up, brake.
                hold = policy == "hold_plan" and self._failures_in_a_row < self.params.N
                plan = shifted if hold else self._brake(u_last, u_last2)
        self._plan = plan
        timings.total_ms = 1e3 * (time.perf_counter() - t_start)
        # For the record only (Fig. 5), so outside the timed step.
        predicted = self.predicted_distances(q, plan, points)
        return ControlStep(plan[0].copy(), plan, points, predicted, result.success, result.status, timings,
                           result.fallback, recovered)


class BaselineController(MPCController):
    """The paper's baseline: one current closest point per convex hull, fixed on its link over
    the horizon."""

    default_points: ClassVar[PointSelection] = HULL_CURRENT

    def __init__(self, world: World, params: ControllerParams) -> None:
        super().__init__(world, params, self.default_points, "baseline")


class PredictiveController(MPCController):
    """The paper's new controller (Alg. 1-3): per link, the current closest point and the future
    closest point(s) at n_i.

    ``future_linearisation: predicted`` (beyond the paper) linearises a future point's distance at
    the configuration where it was found, x_{n_i|k}, instead of at x(k): still a lower bound of the
    true distance to that obstacle (convexity), and much tighter near the end of the horizon, where
    the linearisation at x(k) predicts contacts that are not there.
    """

    default_points: ClassVar[PointSelection] = LINK_CURRENT_FUTURE

    def __init__(self, world: World, params: ControllerParams) -> None:
        super().__init__(world, params, self.default_points, "predictive")
