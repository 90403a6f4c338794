"""Distance-prediction error over the horizon (the paper's Fig. 5), scored fairly.

A point model (the baseline's closest point per hull, or the predictive controller's per-link
current and future points of Alg. 1-3) predicts, for every step k and horizon step i, the minimum
robot-obstacle distance at q_{i|k} under step k's plan; the error is that prediction minus the
true minimum distance at q_{i|k} (the real geometry, the plan followed open loop from q_k).

Scored on each controller's own plans only (the paper's figure), the comparison mixes the point
model with the trajectory: the predictive controller moves faster and nearer the obstacles, so
its plans are harder to predict. So every run is also scored with the other point model on the
same plans: the other controller's point selection is replayed along this run (its Alg. 3 state
carried from step to step, the future pose found by this run's previous plan) and its linear
distance model evaluated on this run's plans. Rows of ``prediction_error.csv``: ``controller``
(whose plans), ``points`` (which point model), movement, i, n, sum and sum of squares.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from igtbench.control.controllers import ControllerParams, shift_plan
from igtbench.control.points import PointModel
from igtbench.defaults import SAMPLE_TIME_S
from igtbench.experiments.records import ErrorSums, RunRow
from igtbench.model.world import World
from igtbench.report.tables import Table
from igtbench.sim.simulator import Trajectory

COLOURS = {"baseline": "#c44e52", "predictive": "#4c72b0"}
PALETTE = ("#55a868", "#8172b2", "#ccb974", "#64b5cd", "#937860")  # for the other controllers


def _colour(name: str, order: list[str]) -> str:
    return COLOURS.get(name) or PALETTE[order.index(name) % len(PALETTE)]


TRUE_DISTANCE_BATCH = 128  # configurations per batched query (each one's answer is as alone)


def true_plan_distances(world: World, traj: Trajectory) -> np.ndarray:
    """(K, N): the true minimum distance at q_{i|k}, i = 1..N, following step k's plan from q_k;
    all K * N poses in a few batched queries. Where q_{1|k} is the simulated q_{k+1} (the plan's
    first input was applied), the simulator's distance there is taken instead of asked again."""
    K, N, nu = traj.plans.shape
    poses = traj.q[:K, None, :] + traj.ts_s * np.cumsum(traj.plans, axis=1)  # (K, N, nu)
    out = np.empty((K, N))
    known = np.zeros((K, N), dtype=bool)
    known[:, 0] = (poses[:, 0] == traj.q[1:K + 1]).all(axis=1)
    out[:, 0][known[:, 0]] = traj.distance_m[1:K + 1][known[:, 0]]
    todo = poses[~known]
    if len(todo):
        out[~known] = np.concatenate([world.distances.min_distances_at(todo[i:i + TRUE_DISTANCE_BATCH])
                                      for i in range(0, len(todo), TRUE_DISTANCE_BATCH)])
    return out


def replayed_predictions(model: PointModel, traj: Trajectory) -> np.ndarray:
    """(K, N): ``model``'s predicted minimum distance along ``traj``'s plans (its N must be the
    plans'); its points selected along the run as it would have (Alg. 3's state carried from step
    to step, the future pose found by this run's previous plan), in batched queries."""
    K, N, nu = traj.plans.shape
    if model.horizon != N:
        raise ValueError(f"point model has N = {model.horizon}, the plans N = {N}")
    previous = np.concatenate([np.zeros((1, N, nu)), traj.plans[:K - 1]])
    shifted = np.stack([shift_plan(p) for p in previous])
    out = np.empty((K, N))
    for k, points in enumerate(model.selector.select_along(traj.q[:K], shifted)):
        predicted, _ = model.prediction(traj.q[k], traj.plans[k], points)
        out[k] = predicted.min(axis=1)
    return out


def point_model_params(params: ControllerParams, horizon: int) -> ControllerParams:
    """A controller's parameters as a point model on plans of length ``horizon``: its own N is
    replaced (only the point selection and the linear model are used, not its QP)."""
    future = params.future_steps
    if future and max(future) > horizon:
        future = None  # the default n_i = N / 2 of the plans' horizon
    return params.model_copy(update={"N": horizon, "future_steps": future})


NEAR_M = 0.05  # Fig. 5 is also summarised over the steps whose true distance is below this


def error_sums(errors: np.ndarray, true_m: np.ndarray, margin_m: float) -> ErrorSums:
    """Per horizon step i, over a run's K steps: the sums that the summaries need (n, sum, sum
    of squares, sum of absolute values, count of optimistic errors above ``margin_m``), over all
    steps and over the steps whose true distance is below :data:`NEAR_M` (the "near" sums)."""
    near = true_m < NEAR_M
    # Predicts more clearance than there is, by more than the margin; with no margin known, the
    # counts are null (missing), not zero.
    known = bool(np.isfinite(margin_m))
    optimistic = errors > margin_m

    def counts(mask: np.ndarray) -> list[int | None]:
        return mask.sum(axis=0).tolist() if known else [None] * errors.shape[1]

    return {"n": int(errors.shape[0]), "sum": errors.sum(axis=0).tolist(), "sumsq": (errors ** 2).sum(axis=0).tolist(),
            "sumabs": np.abs(errors).sum(axis=0).tolist(), "optimistic": counts(optimistic),
            "margin_m": float(margin_m) if known else None,
            "near": {"n": near.sum(axis=0).tolist(), "sum": np.where(near, errors, 0.0).sum(axis=0).tolist(),
                     "sumsq": np.where(near, errors ** 2, 0.0).sum(axis=0).tolist(),
                     "sumabs": np.where(near, np.abs(errors), 0.0).sum(axis=0).tolist(),
                     "optimistic": counts(near & optimistic)}}


def run_error_sums(world: World, traj: Trajectory, models: dict[str, PointModel], own_margin_m: float,
                   own: str) -> dict[str, ErrorSums]:
    """A run's Fig. 5 sums: its own point model on its plans (under ``own``, the run's controller
    name in the registry; its margin ``own_margin_m``), and each of ``models`` (name -> a point
    model built with :func:`point_model_params`) replayed on the same plans (with its own
    controller's margin)."""
    true = true_plan_distances(world, traj)
    if traj.predicted_min_distance_m is None:
        raise ValueError(f"{own} has no distance model to score")
    out = {own: error_sums(traj.predicted_min_distance_m - true, true, own_margin_m)}
    out[own]["selection"] = traj.point_selection
    for name, model in models.items():
        out[name] = error_sums(replayed_predictions(model, traj) - true, true, model.prediction.problem.params.eps_ub)
        out[name]["selection"] = model.selector.selection.name
    return out


PE_COLUMNS = ["controller", "points", "movement", "i", "n", "sum_error_m", "sum_sq_error_m2", "sum_abs_error_m",
              "optimistic", "margin_m", "n_near", "sum_error_near_m", "sum_sq_error_near_m2", "sum_abs_error_near_m",
              "optimistic_near", "selection"]
TEXT_COLUMNS = ("controller", "points", "selection")  # points: the controller whose model; selection: which model it ran


def _at(values: list[float] | list[int | None] | None, i: int) -> float | int | None:
    """Step i of a sum; NaN for a sum the record predates."""
    return np.nan if values is None else values[i]


def prediction_error_frame(results: list[RunRow]) -> pd.DataFrame:
    """Per (controller whose plans, point model, movement, horizon step i): the sums of
    :func:`error_sums` (columns :data:`PE_COLUMNS`; NaN where a record predates a sum)."""
    rows = []
    for r in results:
        for points, sums in r.pe.items():
            near = sums.get("near")
            for i in range(len(sums["sum"])):
                rows.append({"controller": r.controller, "points": points, "movement": r.movement, "i": i + 1,
                             "n": sums["n"], "sum_error_m": sums["sum"][i], "sum_sq_error_m2": _at(sums.get("sumsq"), i),
                             "sum_abs_error_m": _at(sums.get("sumabs"), i), "optimistic": _at(sums.get("optimistic"), i),
                             "margin_m": sums.get("margin_m", np.nan),
                             "n_near": near["n"][i] if near else np.nan,
                             "sum_error_near_m": near["sum"][i] if near else np.nan,
                             "sum_sq_error_near_m2": near["sumsq"][i] if near else np.nan,
                             "sum_abs_error_near_m": near["sumabs"][i] if near else np.nan,
                             "optimistic_near": near["optimistic"][i] if near else np.nan,
                             "selection": sums.get("selection")})
    frame = pd.DataFrame(rows, columns=PE_COLUMNS)
    return frame.sort_values(["controller", "points", "movement", "i"]).reset_index(drop=True)


def prediction_error_summary(pe: pd.DataFrame) -> pd.DataFrame:
    """Per (plans, point model, i), over every step of every movement: mean and sd of the error,
    its mean absolute value and RMS, the rate of optimistic errors above the model's margin; and
    the same over the steps whose true distance is below :data:`NEAR_M` (``*_near``)."""
    if "points" not in pe.columns:  # a folder written before the same-plans scoring
        pe = pe.assign(points=pe.controller)
    pe = pe.reindex(columns=PE_COLUMNS)  # a folder written before the absolute and near sums: NaN
    sums = [c for c in PE_COLUMNS[4:] if c not in ("margin_m", *TEXT_COLUMNS)]
    keys = ["controller", "points", "i"]
    g = pe.groupby(keys)[sums].sum(min_count=1).reset_index()
    g = g.merge(pe.groupby(keys)["selection"].first().reset_index(), on=keys)
    g["mean_error_m"] = g.sum_error_m / g.n
    var = (g.sum_sq_error_m2 - g.n * g.mean_error_m ** 2) / np.maximum(g.n - 1, 1)
    g["sd_error_m"] = np.sqrt(np.maximum(var, 0.0))
    g["mae_m"] = g.sum_abs_error_m / g.n
    g["rmse_m"] = np.sqrt(g.sum_sq_error_m2 / g.n)
    g["optimistic_rate"] = g.optimistic / g.n
    near = g.n_near.where(g.n_near > 0)
    g["mean_error_near_m"] = g.sum_error_near_m / near
    g["mae_near_m"] = g.sum_abs_error_near_m / near
    g["rmse_near_m"] = np.sqrt(g.sum_sq_error_near_m2 / near)
    g["optimistic_rate_near"] = g.optimistic_near / near
    return g[["controller", "points", "selection", "i", "n", "mean_error_m", "sd_error_m", "mae_m", "rmse_m",
              "optimistic_rate", "n_near", "mean_error_near_m", "mae_near_m", "rmse_near_m", "optimistic_rate_near"]]


def _cm(v: float, signed: bool = False) -> str:
    return "" if np.isnan(v) else (f"{100 * v:+.2f}" if signed else f"{100 * v:.2f}")


def _pct(v: float) -> str:
    return "" if np.isnan(v) else f"{100 * v:.1f}"


def prediction_error_markdown(summary: pd.DataFrame) -> str:
    """At i = N/2 and i = N, for every (plans, point model) pair: the mean (sd) error, MAE and RMSE
    in cm and the optimistic rate (errors above the model's margin) in %, over all steps and over
    the steps within 5 cm of an obstacle."""
    table = Table(["plans of", "point model", "i", "mean (sd) [cm]", "MAE [cm]", "RMSE [cm]", "optimistic [%]",
                   "near: steps", "near: mean [cm]", "near: MAE [cm]", "near: optimistic [%]"],
                  title=f"Fig. 5 summaries (optimistic: predicted minus true above the model's eps_ub; "
                        f"near: true distance below {100 * NEAR_M:.0f} cm)")
    for (plans, points), s in summary.groupby(["controller", "points"], sort=False):
        n = int(s.i.max())
        own = " (own)" if plans == points else ""
        model = f"{points}: {s.selection.iloc[0]}" if isinstance(s.selection.iloc[0], str) else points
        for i in (n // 2, n):
            r = s[s.i == i].iloc[0]
            table.add(plans, f"{model}{own}", i, f"{_cm(r.mean_error_m, True)} ({_cm(r.sd_error_m)})", _cm(r.mae_m),
                      _cm(r.rmse_m), _pct(r.optimistic_rate), "" if np.isnan(r.n_near) else int(r.n_near),
                      _cm(r.mean_error_near_m, True), _cm(r.mae_near_m), _pct(r.optimistic_rate_near))
    return table.markdown()


def prediction_error_figure(summary: pd.DataFrame, path: Path | str, ts_s: float = SAMPLE_TIME_S) -> None:
    """Left: each controller on its own plans (the paper's Fig. 5). Then, per controller's plans,
    both point models on those same plans."""
    from igtbench.experiments.stats import controller_order
    from igtbench.report.plots import plt, save

    order = controller_order(set(summary.controller) | set(summary.points))
    owners = [c for c in order if c in set(summary.controller)]
    same = [c for c in owners if len(set(summary[summary.controller == c].points)) > 1]
    fig, axes = plt.subplots(1, 1 + len(same), figsize=(5.2 * (1 + len(same)), 4), sharey=True, squeeze=False)
    panels = [("each on its own plans", [(c, c) for c in owners])]
    panels += [(f"every point model on the {c}'s plans", [(c, m) for m in order]) for c in same]
    for ax, (title, pairs) in zip(axes[0], panels, strict=False):
        for plans, points in pairs:
            s = summary[(summary.controller == plans) & (summary.points == points)]
            if s.empty:
                continue
            colour = _colour(points, order)
            model = f"{points} ({s.selection.iloc[0]})" if isinstance(s.selection.iloc[0], str) else points
            ax.plot(s.i, s.mean_error_m, color=colour, label=f"{model} points, mean")
            ax.fill_between(s.i, s.mean_error_m - s.sd_error_m, s.mean_error_m + s.sd_error_m, color=colour,
                            alpha=0.2, label=f"{model} points, sd")
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_xlabel(f"prediction step i (x {ts_s} s)")
        ax.set_title(title, fontsize=10)
        ax.legend(fontsize=7)
    axes[0][0].set_ylabel("predicted - actual min distance [m]")
    fig.suptitle("Distance prediction error over the horizon (Fig. 5)")
    save(fig, path)
