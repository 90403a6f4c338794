"""The six metrics of Table I as pure functions of a recorded trajectory, and the weighted cost.

Definitions (the papers give only names and units; fixed here, per movement, over samples k):
  d_ob_m      closest approach: min_k of the true minimum distance                  (lower better)
  t_ob_pct    100 * share of samples with distance <= d_min (0.025 m)               (higher better)
  f_ps_rad    pose smoothness: mean_k ||q_{k+1} - 2 q_k + q_{k-1}||                 (lower better)
  f_vs_rad_s2 velocity smoothness: mean_k ||(u_k - u_{k-1}) / Ts||, k >= 1          (lower better)
  f_vt_rad_s  velocity tracking: mean_k ||J(q_k) u_k - x_d_dot,k||                  (lower better)
  t_c_ms      computation time: mean wall time of one controller step               (lower better)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydantic import Field, model_validator

from igtbench.config import CONFIG_DIR, StrictModel, load_model
from igtbench.simulator import Trajectory

METRICS = ("d_ob_m", "t_ob_pct", "f_ps_rad", "f_vs_rad_s2", "f_vt_rad_s", "t_c_ms")
EXTRA = ("collided", "qp_failures", "min_distance_m")
HIGHER_IS_BETTER = {"t_ob_pct"}
DEFAULT_METRICS_CONFIG = CONFIG_DIR / "metrics.yaml"


class MetricsConfig(StrictModel):
    d_min_m: float = Field(0.025, gt=0.0)
    collision_penalty: float = Field(10.0, ge=0.0)
    weights: dict[str, float]
    scales: dict[str, float]

    @model_validator(mode="after")
    def _complete(self) -> "MetricsConfig":
        if set(self.weights) != set(METRICS):
            raise ValueError(f"weights must name exactly the metrics {', '.join(METRICS)}")
        need = set(METRICS) - HIGHER_IS_BETTER
        if set(self.scales) != need:
            raise ValueError(f"scales must name exactly {', '.join(sorted(need))}")
        if min(self.scales.values()) <= 0.0:
            raise ValueError("scales must be positive")
        return self


def load_metrics_config(path: Path | str | None = None) -> MetricsConfig:
    return load_model(MetricsConfig, path or DEFAULT_METRICS_CONFIG)


def obstacle_proximity(distance_m: np.ndarray) -> float:
    return float(np.min(distance_m))


def time_near_obstacles(distance_m: np.ndarray, d_min_m: float = 0.025) -> float:
    return float(100.0 * np.mean(distance_m <= d_min_m))


def pose_smoothness(q: np.ndarray) -> float:
    if len(q) < 3:
        return 0.0
    return float(np.mean(np.linalg.norm(q[2:] - 2.0 * q[1:-1] + q[:-2], axis=1)))


def velocity_smoothness(u: np.ndarray, ts_s: float) -> float:
    if len(u) < 2:
        return 0.0
    return float(np.mean(np.linalg.norm(np.diff(u, axis=0) / ts_s, axis=1)))


def velocity_tracking(xe_dot: np.ndarray, xd: np.ndarray) -> float:
    return float(np.mean(np.linalg.norm(xe_dot - xd, axis=1)))


def computation_time(step_ms: np.ndarray) -> float:
    return float(np.mean(step_ms))


def trajectory_metrics(traj: Trajectory, d_min_m: float = 0.025) -> dict[str, float | int | bool]:
    """The six metrics plus collided, qp_failures and min_distance_m of one run."""
    return {
        "d_ob_m": obstacle_proximity(traj.distance_m),
        "t_ob_pct": time_near_obstacles(traj.distance_m, d_min_m),
        "f_ps_rad": pose_smoothness(traj.q),
        "f_vs_rad_s2": velocity_smoothness(traj.u, traj.ts_s),
        "f_vt_rad_s": velocity_tracking(traj.xe_dot, traj.xd),
        "t_c_ms": computation_time(traj.step_ms),
        "collided": traj.collided,
        "qp_failures": traj.qp_failures,
        "min_distance_m": traj.min_distance_m,
    }


def weighted_cost(metrics: dict[str, float], config: MetricsConfig) -> float:
    """Table I's dimensionless weighted cost of one run (lower is better)."""
    cost = 0.0
    for name in METRICS:
        if name in HIGHER_IS_BETTER:
            term = 1.0 - metrics[name] / 100.0
        else:
            term = metrics[name] / config.scales[name]
        cost += config.weights[name] * term
    return cost + (config.collision_penalty if metrics["collided"] else 0.0)
