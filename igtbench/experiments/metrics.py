"""The metrics: Table I's six as pure functions of a recorded trajectory, the registry that
plug-ins extend (:func:`register_metric`), and the weighted cost.

Definitions (the papers give only names and units; fixed here, per movement, over samples k):
  d_ob_m      closest approach: min_k of the true minimum distance                  (lower better)
  t_ob_pct    100 * share of samples with distance <= d_min (0.025 m)               (higher better)
  f_ps_rad    pose smoothness: the angle the detector retraces against the command  (lower better)
  f_vs_rad_s2 velocity smoothness: mean size of joint-acceleration reversals        (lower better)
  f_vt_rad_s  velocity tracking: mean_k ||J(q_k) u_k - x_d_dot,k||                  (lower better)
  t_c_ms      computation time: mean wall time of one controller step               (lower better)
plus point_switches, the precondition of the paper's effect (see :func:`point_switches`).

Safety endpoints beside them (:data:`SAFETY`), none of which rewards penetration:
  clearance_m          the closest approach clipped at zero: max(0, min distance)   (a collision
                       scores 0 however deep; compare it with collisions and depth beside it)
  collision_depth_m    the deepest penetration: max(0, -min distance), between samples too
  contact_time_s       Ts x the sampled intervals whose true minimum is below zero
  contact_exit_s       time to leave contact: the longest contact episode (consecutive intervals
                       in contact); one still in contact at the end runs to the end
  ended_in_contact     the last sample is inside an obstacle (contact_exit_s is then censored)
  qp_recoveries        failed steps whose plan the recovery QP gave (on_qp_failure: recover)

Why the two smoothness metrics are defined so. A smoothness metric of a shared controller must
score the robot's own oscillation and jerks, not how faithfully it follows the stick (that is
f_vt). The first definitions, mean ||Delta^2 q|| and mean ||Delta u|| / Ts, failed that: with exact
integration of constant inputs the first is Ts^2 times the second, and both mostly counted the
accelerations that the four step commands ask for, so free tracking scored worst and tuning on
them bought margin. The definitions here are zero for any tracker that follows the commands
monotonically, within its acceleration limits or not, and grow with chattering and recoil:

- f_vs: per joint, an acceleration reversal is a pair of consecutive accelerations
  a_k = (u_k - u_{k-1}) / Ts of opposite sign; it counts with the smaller of the two magnitudes.
  f_vs = mean_k ||r_k|| over the samples, with r_k the per-joint reversals (u_{-1} = 0, the start
  from rest). A monotone ramp to each commanded velocity has none; under the jerk limit a smooth
  passage from accelerating to braking reverses at small |a| once; chattering reverses at every
  sample. Units rad/s^2.
- f_ps: the angle through which the detector is driven back against the operator's command,
  summed over the run. With w_k = J(q_k) u_k the detector's angular velocity and c_k its
  component along the command direction x_d,k / |x_d,k|, a sample counts Ts * (-c_k) when the
  detector moves against the stick (c_k < 0) and is being pushed further back (c_k below the
  previous sample's velocity along the same direction). Following the command, braking for an
  obstacle, sliding along it and still coasting the old way after the stick reverses (c_k < 0 but
  rising) count nothing; recoiling from an obstacle and bouncing in front of it do. It looks at
  the end effector's pose and at low frequency (a slow bounce that f_vs barely sees), where f_vs
  looks at the joint accelerations at high frequency (chatter too small and fast to drive the
  detector back). Units rad.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import Field, model_validator

from igtbench.config import ConfigError, StrictModel, load_model
from igtbench.defaults import CONFIG_DIR, NEAR_OBSTACLE_M
from igtbench.limits import at_most
from igtbench.registry import Registry
from igtbench.sim.simulator import Trajectory

POINT_SWITCH_JUMP_M = 0.05  # a closest point that moves this far on its body between two steps ...
POINT_SWITCH_NEAR_M = 0.05  # ... while its body is this close to an obstacle has switched
DEFAULT_METRICS_CONFIG = CONFIG_DIR / "metrics.yaml"


@dataclass(frozen=True)
class Metric:
    """One metric of the tables: how it is computed from a run, how it is shown and how it enters
    the tuning cost (``weight * value / scale``; a percentage that is better higher enters as
    ``weight * (1 - value / 100)``).

    ``compute(trajectory, **settings)`` receives exactly the settings named in ``parameters``
    (name -> default; :func:`trajectory_metrics` passes the value a run was given, e.g. the
    metrics config's ``d_min_m``). ``repeatable`` is False for a metric that differs between two
    runs of the same inputs (a wall time): tables meant to repeat to the digit leave it out."""

    name: str  # its column, with its unit: d_ob_m
    symbol: str  # d_ob
    unit: str  # m
    higher_is_better: bool
    weight: float  # default weight in the tuning cost (configs/metrics.yaml may set another)
    scale: float | None  # default scale that makes it dimensionless; None for a percentage better higher
    compute: Callable[..., float]  # (run, **its parameters) -> value
    description: str
    latex_unit: str = ""
    parameters: Mapping[str, float] = field(default_factory=dict)  # the settings it needs, with their defaults
    repeatable: bool = True

    @property
    def latex(self) -> str:
        return self.latex_unit or self.unit

    def value(self, traj: Trajectory, settings: Mapping[str, float]) -> float:
        """The metric of ``traj``, with its parameters from ``settings`` where given."""
        return self.compute(traj, **{k: settings.get(k, default) for k, default in self.parameters.items()})


EXTRA = ("collided", "qp_failures", "qp_fallbacks", "min_distance_m", "point_switches")
SAFETY = ("clearance_m", "collision_depth_m", "contact_time_s", "contact_exit_s", "ended_in_contact", "qp_recoveries")
_METRIC_NAME = re.compile(r"[a-z][a-z0-9_]{0,63}")
_RESERVED = {*EXTRA, *SAFETY, "qp_failure_episodes", "controller", "movement", "participant", "trial", "call"}


def _check_metric(m: Metric) -> None:
    """A metric's name is a fresh column name, its cost terms finite and its compute callable."""
    if not isinstance(m.name, str) or not _METRIC_NAME.fullmatch(m.name) or m.name in _RESERVED:
        raise ConfigError(f"metric name {m.name!r}: use 1-64 lower-case letters, digits and '_', starting with a "
                          f"letter, and none of the run's other columns ({', '.join(sorted(_RESERVED))})")
    if not callable(m.compute):
        raise ConfigError(f"metric '{m.name}': compute must be callable")
    if not (math.isfinite(m.weight) and m.weight >= 0.0):
        raise ConfigError(f"metric '{m.name}': weight must be a finite number >= 0, got {m.weight!r}")
    if m.scale is not None and not (math.isfinite(m.scale) and m.scale > 0.0):
        raise ConfigError(f"metric '{m.name}': scale must be a positive number or None, got {m.scale!r}")
    if m.scale is None and not m.higher_is_better:
        raise ConfigError(f"metric '{m.name}': only a percentage better higher goes without a scale")


# The one place metrics are kept: every table, the tuning cost and its history take them from here.
REGISTRY: Registry[Metric] = Registry("metric", Metric, lambda m: m.name, group="igtbench.metrics",
                                      check=_check_metric)


def register_metric(metric: Metric, replace: bool = False) -> Metric:
    """Add ``metric`` to every table, the t-tests and the tuning cost (a plug-in file or an
    entry point of the group ``igtbench.metrics`` may call it)."""
    return REGISTRY.register(metric, replace)


def metric_names() -> tuple[str, ...]:
    """Every registered metric: Table I's six in their order, then the others as registered."""
    return REGISTRY.names()


_D_MIN = {"d_min_m": NEAR_OBSTACLE_M}
for _metric in (
    Metric("d_ob_m", "d_ob", "m", False, 0.2, 0.1, lambda t: obstacle_proximity(t.distance_m),
           "obstacle proximity: closest approach, min over the samples of the true minimum distance"),
    Metric("t_ob_pct", "t_ob", "%", True, 0.1, None, lambda t, d_min_m: time_near_obstacles(t.distance_m, d_min_m),
           "time near obstacles: share of samples within d_min of one", r"\%", parameters=_D_MIN),
    Metric("f_ps_rad", "f_ps", "rad", False, 0.2, 0.05, lambda t: pose_smoothness(t.xe_dot, t.xd, t.ts_s),
           "pose smoothness: the angle the detector is driven back against the command"),
    Metric("f_vs_rad_s2", "f_vs", "rad/s^2", False, 0.25, 0.01, lambda t: velocity_smoothness(t.u, t.ts_s),
           "velocity smoothness: mean size of the joint-acceleration reversals", r"rad/s$^2$"),
    Metric("f_vt_rad_s", "f_vt", "rad/s", False, 0.2, 0.5, lambda t: velocity_tracking(t.xe_dot, t.xd),
           "velocity tracking: mean error of the detector's angular velocity against the command"),
    Metric("t_c_ms", "t_c", "ms", False, 0.05, 10.0, lambda t: computation_time(t.step_ms),
           "computation time: mean wall time of one controller step", repeatable=False),
):
    register_metric(_metric)
METRICS = tuple(REGISTRY.state())  # the built-in metrics, Table I's six in its order (with plug-ins: metric_names())

# f_ps and f_vt are measured in the task's own units (their names keep the C-arm's, whose task is
# the detector's angular velocity): a tool point's metres, a twist's metres and radians.
TASK_UNITS: dict[str, dict[str, str]] = {
    "angular_velocity": {},
    "linear_velocity": {"f_ps_rad": "m", "f_vt_rad_s": "m/s"},
    "twist": {"f_ps_rad": "m, rad", "f_vt_rad_s": "m/s, rad/s"},
}


def metric_unit(name: str, task_kind: str | None = "angular_velocity") -> str:
    """The unit ``name`` is shown in for a robot whose task is ``task_kind`` (None: robots of
    several kinds, shown as the task's units)."""
    metric = REGISTRY[name]
    if task_kind is None:
        return "task units" if name in TASK_UNITS["linear_velocity"] else metric.unit
    return TASK_UNITS[task_kind].get(name, metric.unit)


def higher_is_better() -> set[str]:
    """The registered metrics that are better higher."""
    return {m.name for m in REGISTRY if m.higher_is_better}


class MetricsConfig(StrictModel):
    """The tuning cost's settings; weights and scales default to the registry's and a file may
    set any of them (a name that is not a metric is refused)."""

    d_min_m: Annotated[float, Field(gt=0.0), at_most("MAX_D_MIN_M")] = NEAR_OBSTACLE_M
    collision_penalty: Annotated[float, Field(ge=0.0), at_most("MAX_COST_FACTOR")] = 10.0
    weights: dict[str, Annotated[float, at_most("MAX_COST_FACTOR")]] = Field(default_factory=dict)
    scales: dict[str, Annotated[float, at_most("MAX_COST_FACTOR")]] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _complete(self) -> MetricsConfig:
        unknown = sorted(set(self.weights) - set(metric_names()))
        if unknown:
            raise ValueError(f"weights: unknown metric(s) {', '.join(unknown)} (the metrics are {', '.join(metric_names())})")
        scaled = {m.name for m in REGISTRY if m.scale is not None}
        unknown = sorted(set(self.scales) - scaled)
        if unknown:
            raise ValueError(f"scales: {', '.join(unknown)} take no scale (scaled metrics: {', '.join(sorted(scaled))})")
        if self.scales and min(self.scales.values()) <= 0.0:
            raise ValueError("scales must be positive")
        if self.weights and min(self.weights.values()) < 0.0:
            raise ValueError("weights must not be negative")
        return self

    @model_validator(mode="before")
    @classmethod
    def _defaults(cls, data: Any) -> Any:
        """Every metric's weight and scale: the file's where it gives one, else the registry's."""
        if not isinstance(data, dict):
            return data
        weights, scales = data.get("weights") or {}, data.get("scales") or {}
        if not isinstance(weights, dict) or not isinstance(scales, dict):
            return data  # the field validation names the wrong type
        return data | {"weights": {m.name: m.weight for m in REGISTRY} | weights,
                       "scales": {m.name: m.scale for m in REGISTRY if m.scale is not None} | scales}


def load_metrics_config(path: Path | str | None = None) -> MetricsConfig:
    return load_model(MetricsConfig, path or DEFAULT_METRICS_CONFIG)


def obstacle_proximity(distance_m: np.ndarray) -> float:
    return float(np.min(distance_m))


def time_near_obstacles(distance_m: np.ndarray, d_min_m: float = NEAR_OBSTACLE_M) -> float:
    return float(100.0 * np.mean(distance_m <= d_min_m))


def pose_smoothness(xe_dot: np.ndarray, xd: np.ndarray, ts_s: float) -> float:
    """f_ps [rad]: the angle through which the detector is driven back against the operator's
    command (module docstring): sum_k Ts max(0, -c_k) over the samples where c_k < c'_k, with
    c_k = w_k . x_d,k / |x_d,k| and c'_k = w_{k-1} . x_d,k / |x_d,k|."""
    if len(xe_dot) < 2:
        return 0.0
    speed = np.linalg.norm(xd[1:], axis=1)
    unit = xd[1:] / np.where(speed > 0.0, speed, 1.0)[:, None]
    along = np.einsum("ij,ij->i", xe_dot[1:], unit)
    along_before = np.einsum("ij,ij->i", xe_dot[:-1], unit)
    pushed_back = (along < 0.0) & (along < along_before) & (speed > 0.0)
    return float(ts_s * np.sum(-along * pushed_back))


def acceleration_reversals(u: np.ndarray, ts_s: float) -> np.ndarray:
    """Per sample and joint: min(|a_k|, |a_{k-1}|) where a_k and a_{k-1} have opposite signs, else 0."""
    a = np.diff(np.vstack([np.zeros((1, u.shape[1])), u]), axis=0) / ts_s  # a_0 from rest
    flip = a[1:] * a[:-1] < 0.0
    return np.where(flip, np.minimum(np.abs(a[1:]), np.abs(a[:-1])), 0.0)


def velocity_smoothness(u: np.ndarray, ts_s: float) -> float:
    """f_vs [rad/s^2]: mean over the samples of the norm of the joint-acceleration reversals."""
    if len(u) < 2:
        return 0.0
    return float(np.sum(np.linalg.norm(acceleration_reversals(u, ts_s), axis=1)) / len(u))


def point_switches(points_link: np.ndarray, point_distances_m: np.ndarray, n_current: int,
                   jump_m: float = POINT_SWITCH_JUMP_M, near_m: float = POINT_SWITCH_NEAR_M) -> int:
    """Steps k at which some current closest point (per link, or per hull for the baseline) moved
    by more than ``jump_m`` on its body since step k-1 while its body was within ``near_m`` of an
    obstacle at step k. A flat face turning near a body makes its closest point jump from one edge
    to another: the situation in which a controller that only knows today's points is surprised."""
    if len(points_link) < 2 or n_current == 0:
        return 0
    p = points_link[:, :n_current]
    jump = np.linalg.norm(p[1:] - p[:-1], axis=2) > jump_m
    near = point_distances_m[1:, :n_current] <= near_m
    return int(np.sum(np.any(jump & near, axis=1)))


def velocity_tracking(xe_dot: np.ndarray, xd: np.ndarray) -> float:
    return float(np.mean(np.linalg.norm(xe_dot - xd, axis=1)))


def computation_time(step_ms: np.ndarray) -> float:
    return float(np.mean(step_ms))


def failure_episodes(success: np.ndarray) -> int:
    """Maximal runs of consecutive failed optimisations (a controller that fails for 30 steps in a
    row has one episode: what a collision after a QP failure follows)."""
    failed = ~np.asarray(success, dtype=bool)
    return int(np.sum(failed[1:] & ~failed[:-1]) + (failed[0] if len(failed) else 0))


def clearance(min_distance_m: float) -> float:
    """The closest approach clipped at zero: a collision scores 0 however deep, never below a
    shallower one."""
    return max(0.0, float(min_distance_m))


def collision_depth(min_distance_m: float) -> float:
    """The deepest penetration [m]: 0 without a collision."""
    return max(0.0, -float(min_distance_m))


def contact_episodes(interval_min_distance_m: np.ndarray) -> np.ndarray:
    """Lengths, in sampled intervals, of the runs of consecutive intervals in contact (true
    minimum below zero)."""
    inside = np.concatenate([[False], np.asarray(interval_min_distance_m) < 0.0, [False]])
    edges = np.flatnonzero(np.diff(inside.astype(int)))
    return edges[1::2] - edges[::2]


def contact_endpoints(traj: Trajectory) -> dict[str, float | bool]:
    """Time in contact, time to leave contact (the longest episode) and whether the run ends in
    contact (module docstring)."""
    episodes = contact_episodes(traj.interval_min_distance_m)
    return {"contact_time_s": float(traj.ts_s * episodes.sum()),
            "contact_exit_s": float(traj.ts_s * episodes.max(initial=0)),
            "ended_in_contact": bool(traj.distance_m[-1] < 0.0)}


def trajectory_metrics(traj: Trajectory, d_min_m: float = NEAR_OBSTACLE_M,
                       **settings: float) -> dict[str, float | int | bool]:
    """Every registered metric plus collided, qp_failures, min_distance_m and point_switches of
    one run (the columns of metrics.csv), qp_failure_episodes (for the ablation's endpoints) and
    the safety endpoints (:data:`SAFETY`). Each metric takes the settings it declares
    (``d_min_m`` and any other in ``settings``; else its default)."""
    given = {"d_min_m": d_min_m, **settings}
    return {
        **{metric.name: metric.value(traj, given) for metric in REGISTRY},
        "collided": traj.collided,
        "qp_failures": traj.qp_failures,
        "qp_fallbacks": traj.qp_fallbacks,
        "min_distance_m": traj.min_distance_m,
        "point_switches": point_switches(traj.points_link, traj.point_distances_m, traj.n_current_points),
        "qp_failure_episodes": failure_episodes(traj.success),
        "clearance_m": clearance(traj.min_distance_m),
        "collision_depth_m": collision_depth(traj.min_distance_m),
        **contact_endpoints(traj),
        "qp_recoveries": traj.qp_recoveries,
    }


def weighted_cost(metrics: dict[str, float], config: MetricsConfig) -> float:
    """Table I's dimensionless weighted cost of one run (lower is better)."""
    cost = 0.0
    for metric in REGISTRY:
        name = metric.name
        if metric.scale is None:
            term = 1.0 - metrics[name] / 100.0
        else:
            term = metrics[name] / config.scales.get(name, metric.scale)
        cost += config.weights.get(name, metric.weight) * term
    return cost + (config.collision_penalty if metrics["collided"] else 0.0)
