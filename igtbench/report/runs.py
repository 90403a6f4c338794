"""One closed-loop run on disk: trajectory.csv, summary.json and the plots."""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypedDict

import numpy as np
import pandas as pd

from igtbench.control.margins import margins_of
from igtbench.folder import Stage
from igtbench.io import named_os_errors, write_atomic, write_json
from igtbench.sim.simulator import Trajectory

SIMULATE = Stage("simulate", None, ("summary.json", "trajectory.csv"), precedence=70)  # igtbench simulate


def task_columns(kind: str) -> list[str]:
    """Column names of the task axes: ``x_rad_s`` .. for an angular velocity (the C-arm's), ``vx_m_s``
    .. for a linear velocity, both for a twist."""
    ang, lin = [f"{a}_rad_s" for a in "xyz"], [f"v{a}_m_s" for a in "xyz"]
    return {"angular_velocity": ang, "linear_velocity": lin, "twist": lin + [f"w{a}_rad_s" for a in "xyz"]}[kind]


def trajectory_frame(traj: Trajectory) -> pd.DataFrame:
    """One row per sample k: time, q, u, x_d_dot, x_e_dot, distances, timings, QP status."""
    cols: dict[str, np.ndarray] = {"t_s": traj.t_s}
    nj = traj.u.shape[1]
    for j in range(nj):
        cols[f"q{j + 1}_rad"] = traj.q[:-1, j]
    for j in range(nj):
        cols[f"u{j + 1}_rad_s"] = traj.u[:, j]
    for prefix, values in (("xd", traj.xd), ("xe", traj.xe_dot)):
        for j, name in enumerate(task_columns(traj.task_kind)):
            cols[f"{prefix}_{name}"] = values[:, j]
    cols["distance_m"] = traj.distance_m[:-1]
    cols["interval_min_distance_m"] = traj.interval_min_distance_m
    if traj.self_distance_m is not None and traj.self_interval_min_m is not None:
        cols["self_distance_m"] = traj.self_distance_m[:-1]
        cols["self_interval_min_distance_m"] = traj.self_interval_min_m
    cols["tracked_min_distance_m"] = traj.point_distances_m.min(axis=1, initial=np.inf)
    pred = traj.predicted_min_distance_m
    cols["predicted_min_distance_N_m"] = pred[:, -1] if pred is not None else np.full(traj.steps, np.nan)
    cols["step_ms"] = traj.step_ms
    for j, name in enumerate(("distances_ms", "points_ms", "qp_build_ms", "qp_solve_ms")):
        cols[name] = traj.timings_ms[:, j]
    cols["qp_success"] = traj.success
    if traj.qp_fallback is not None:
        cols["qp_fallback"] = traj.qp_fallback
    return pd.DataFrame(cols)


class SelfCollisionSummary(TypedDict, total=False):
    """A run's self-collision outcome (a robot without self-collision pairs has none)."""

    self_collided: bool
    self_min_distance_m: float


class RunSummary(SelfCollisionSummary):
    """summary.json's account of one run (the writer adds its own fields)."""

    controller: str
    movement: int
    collided: bool
    min_distance_m: float
    qp_failures: int
    qp_fallbacks: int
    steps: int
    mean_step_ms: float
    median_step_ms: float


def summary(traj: Trajectory) -> RunSummary:
    own: SelfCollisionSummary = {} if traj.self_min_distance_m is None else {
        "self_collided": traj.self_collided, "self_min_distance_m": traj.self_min_distance_m}
    return {
        "controller": traj.controller,
        "movement": traj.movement,
        "collided": traj.collided,
        "min_distance_m": traj.min_distance_m,
        **own,
        "qp_failures": traj.qp_failures,
        "qp_fallbacks": traj.qp_fallbacks,
        "steps": traj.steps,
        "mean_step_ms": float(np.mean(traj.step_ms)),
        "median_step_ms": float(np.median(traj.step_ms)),
    }


def write_run(traj: Trajectory, out_dir: Path, params: object, extra: dict[str, Any]) -> RunSummary:
    """Write the trajectory CSV, the arrays (npz), summary.json (the run's summary and the
    ``extra`` fields) and the PNG plots of one run (``params``: the controller's; the distance
    plot marks its margin if it has one); return the summary."""
    from igtbench.report.plots import trajectory_figures

    margins = margins_of(params)

    out_dir.mkdir(parents=True, exist_ok=True)
    write_atomic(out_dir / "trajectory.csv", trajectory_frame(traj).to_csv(index=False, float_format="%.9g"))
    tmp = out_dir / ".trajectory.tmp.npz"
    with named_os_errors(out_dir / "trajectory.npz"):
        tmp.unlink(missing_ok=True)  # a link left there is removed, not written through
        np.savez_compressed(
            tmp, q=traj.q, u=traj.u, plans=traj.plans, points_world=traj.points_world,
            point_distances_m=traj.point_distances_m, n_current_points=traj.n_current_points,
            point_selection=np.array(traj.point_selection or ""),
            predicted_min_distance_m=traj.predicted_min_distance_m if traj.predicted_min_distance_m is not None
            else np.full((traj.steps, 0), np.nan),
        )
        tmp.replace(out_dir / "trajectory.npz")
    summ = summary(traj)
    write_json(out_dir / "summary.json", {**summ, **extra})
    trajectory_figures(traj, None if margins is None else margins.d_lb_m, None if margins is None else margins.eps_ub_m,
                       out_dir)
    return summ
