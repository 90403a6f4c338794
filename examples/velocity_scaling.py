"""A controller that is not an MPC, as a plug-in: a velocity-scaling safety filter.

The filter follows the stick by least squares (``u = J(q)^+ x_d``) and slows the motion down as
the robot nears an obstacle: while the closest point of some link approaches its obstacle, the
whole commanded velocity is scaled by ``s(d) = clip((d - d_stop) / (d_slow - d_stop), 0, 1)``,
where d is that link's distance. Moving away is never slowed. Joint velocity and acceleration
limits are applied last. It has no horizon and no distance model, so Fig. 5 does not score it.

Use it with any command that takes a controller::

    igtbench evaluate --plugin examples/velocity_scaling.py \\
        --controller baseline --controller predictive --controller velocity_scaling --out results/plugin
"""

from __future__ import annotations

import time

import numpy as np
from pydantic import Field, model_validator

from igtbench.config import StrictModel
from igtbench.control.controllers import ControlStep, StepTimings
from igtbench.control.problem import PointSet
from igtbench.control.registry import ControllerEntry, register
from igtbench.defaults import SAMPLE_TIME_S
from igtbench.model.world import World


class VelocityScalingParams(StrictModel):
    ts_s: float = Field(SAMPLE_TIME_S, ge=0.001, le=1.0)
    d_stop_m: float = Field(0.01, ge=0.0, le=1.0, description="at or below: no motion toward the obstacle")
    d_slow_m: float = Field(0.15, gt=0.0, le=2.0, description="above: full speed")

    @model_validator(mode="after")
    def _ordered(self) -> VelocityScalingParams:
        if self.d_slow_m <= self.d_stop_m:
            raise ValueError(f"d_slow_m ({self.d_slow_m}) must exceed d_stop_m ({self.d_stop_m})")
        return self


class VelocityScalingFilter:
    """Satisfies :class:`igtbench.control.controllers.Controller`."""

    name = "velocity_scaling"

    def __init__(self, world: World, params: VelocityScalingParams) -> None:
        self.world, self.params = world, params
        self.point_links = np.arange(len(world.robot.link_names))  # one closest point per link
        self.n_current_points = len(self.point_links)
        self.qp_failures = 0

    @property
    def ts_s(self) -> float:
        return self.params.ts_s

    def reset(self) -> None:
        self.qp_failures = 0

    def scale(self, d_m: float) -> float:
        p = self.params
        return float(np.clip((d_m - p.d_stop_m) / (p.d_slow_m - p.d_stop_m), 0.0, 1.0))

    def step(self, q: np.ndarray, xd: np.ndarray, u_last: np.ndarray, u_last2: np.ndarray) -> ControlStep:
        t0 = time.perf_counter()
        robot = self.world.robot
        u, *_ = np.linalg.lstsq(robot.jacobian(q), xd, rcond=None)
        t_query = time.perf_counter()
        near, _ = self.world.distances.link_distances(q)
        timings = StepTimings(distances_ms=1e3 * (time.perf_counter() - t_query))
        factor = 1.0
        for link in range(len(self.point_links)):
            approach = near.normal[link] @ (robot.point_jacobian(q, link, near.robot_point[link]) @ u)
            if approach < 0.0:  # this link's closest point moves toward its obstacle
                factor = min(factor, self.scale(float(near.distance_m[link])))
        u = factor * u
        lim, ts = robot.limits, self.params.ts_s
        u = np.clip(u, u_last - lim.a_max * ts, u_last + lim.a_max * ts)
        u = np.clip(u, -lim.v_max, lim.v_max)
        timings.total_ms = 1e3 * (time.perf_counter() - t0)
        points = PointSet(near.robot_point.copy(), near.distance_m.copy(), near.normal.copy())
        return ControlStep(u, u[None].copy(), points, None, True, f"scaled by {factor:.2f}", timings)


ENTRY = register(ControllerEntry(
    "velocity_scaling", "Scale", VelocityScalingFilter, params_model=VelocityScalingParams,
    description="velocity-scaling safety filter: slows the commanded motion by the distance to the nearest obstacle"))
