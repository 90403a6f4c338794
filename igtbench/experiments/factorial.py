"""The ablation as a paired factorial: every variant against a reference variant, cell by cell.

A cell is a (scene, N, eps_ub); every variant of a cell ran the same movements, so each variant
is compared with the reference variant movement by movement. Endpoints:

- binary: ``collided`` (any true distance below zero) and ``breach`` (the minimum distance below
  the margin d_lb by more than :data:`BREACH_TOL_M`): exact McNemar on the discordant pairs;
- continuous: the six metrics (the closest approach is d_ob: lower is less conservative), the
  ``breach_depth_m`` (how far below d_lb) and the ``qp_failure_episodes`` (runs of consecutive
  failed QPs): the two-sided Wilcoxon signed-rank test, with paired effect sizes and better /
  worse / tied counts.

Per endpoint, the p-values of all (cell, variant) comparisons form one Holm family, so a table of
many cells does not find effects by multiplicity.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from igtbench.experiments.metrics import METRICS, REGISTRY
from igtbench.experiments.stats import binary_difference, holm, paired_difference, verdict
from igtbench.io import write_atomic
from igtbench.report.tables import Table, distinct, number

log = logging.getLogger(__name__)

BREACH_TOL_M = 1e-4  # a margin breach is the minimum distance below d_lb by more than this
CELL = ["scene", "N", "eps_ub_m"]
BINARY = ("collided", "breach")
# Continuous endpoints and whether higher is better.
# The closest approach is d_ob, in the paper's direction (lower: less conservative); its
# between-samples twin min_distance_m is not tested again with the opposite sign.
CONTINUOUS: dict[str, bool] = {**{m: REGISTRY[m].higher_is_better for m in METRICS},
                               "breach_depth_m": False, "qp_failure_episodes": False}
COLUMNS = [*CELL, "variant", "reference", "endpoint", "pairs", "better", "worse", "tied", "mean_diff", "ci_low",
           "ci_high", "median_diff", "rank_biserial", "p_value", "p_holm", "verdict"]


def with_endpoints(runs: pd.DataFrame) -> pd.DataFrame:
    """``runs`` with the breach endpoints (d_lb per run in ``d_lb_m``)."""
    out = runs.copy()
    out["breach_depth_m"] = np.maximum(0.0, out.d_lb_m - out.min_distance_m)
    out["breach"] = out.breach_depth_m > BREACH_TOL_M
    return out


def factorial_tests(runs: pd.DataFrame, reference: str, versus: dict[str, str] | None = None) -> pd.DataFrame:
    """One row per (cell, variant other than ``reference``, endpoint): the paired comparison
    with ``reference`` (or the variant's own in ``versus``) in the same cell, Holm-adjusted per
    endpoint over all cells and variants."""
    runs = with_endpoints(runs)
    versus = versus or {}
    rows: list[dict[str, Any]] = []
    for cell, frame in runs.groupby(CELL, sort=False):
        for variant in (v for v in dict.fromkeys(frame.variant) if v != reference):
            against = versus.get(variant, reference)
            ref = frame[frame.variant == against]
            if ref.empty:
                log.warning("factorial: cell %s has no run of the variant '%s' that '%s' is tested against: not tested",
                            dict(zip(CELL, cell, strict=True)), against, variant)
                continue
            joined = frame[frame.variant == variant].merge(ref, on="movement", suffixes=("", "_ref"))
            head = dict(zip(CELL, cell, strict=True)) | {"variant": variant, "reference": against}
            for e in BINARY:
                rows.append(head | {"endpoint": e} | binary_difference(joined[e].to_numpy(), joined[f"{e}_ref"].to_numpy()))
            for e, higher in CONTINUOUS.items():
                rows.append(head | {"endpoint": e}
                            | paired_difference(joined[e].to_numpy(), joined[f"{e}_ref"].to_numpy(), higher))
    out = pd.DataFrame(rows, columns=[c for c in COLUMNS if c not in ("p_holm", "verdict")])
    out["p_holm"] = math.nan
    for _, idx in out.groupby("endpoint", sort=False).groups.items():
        out.loc[idx, "p_holm"] = holm(out.loc[idx, "p_value"].astype(float).tolist())
    out["verdict"] = [verdict(r, r["p_holm"]) for r in out.to_dict("records")]
    return out[COLUMNS]


def _counts(runs: pd.DataFrame) -> pd.DataFrame:
    """Per (cell, variant): collisions, breaches and movements."""
    g = with_endpoints(runs).groupby([*CELL, "variant"], sort=False)
    return pd.DataFrame({"collisions": g.collided.sum().astype(int), "breaches": g.breach.sum().astype(int),
                         "movements": g.size()})


def main_table(tests: pd.DataFrame, runs: pd.DataFrame) -> Table:
    """The factorial's main table: per cell and variant, collisions and breaches (variant :
    reference, McNemar p after Holm), and for the closest approach and the smoothness and tracking
    metrics the median paired difference with better/worse counts (* where Holm's p < 0.05)."""
    counts = _counts(runs)
    shown = ["d_ob_m", "t_ob_pct", "f_ps_rad", "f_vs_rad_s2", "f_vt_rad_s", "qp_failure_episodes"]  # d_ob: lower = closer
    table = Table([*CELL, "variant vs ref", "collisions", "breaches",
                   *[f"{e} median diff (b/w)" for e in shown]],
                  title="Paired factorial: each variant against the reference in its cell (counts variant : "
                        "reference, p by exact McNemar; differences variant - reference, b/w = movements better / "
                        "worse in the metric's direction, d_ob lower = closer = less conservative; Holm over all "
                        "cells per endpoint; * p < 0.05)")
    by = tests.set_index([*CELL, "variant", "endpoint"])
    margins = distinct(tests.eps_ub_m.tolist())
    for (scene, n, eps, variant), rows in tests.groupby([*CELL, "variant"], sort=False):
        key = (scene, n, eps, variant)
        ref = rows.reference.iloc[0]
        cells = []
        for e, col in (("collided", "collisions"), ("breach", "breaches")):
            r = by.loc[(*key, e)]
            star = "*" if r.p_holm < 0.05 else ""
            cells.append(f"{counts.loc[key, col]} : {counts.loc[(scene, n, eps, ref), col]} "
                         f"(p {number(r.p_holm)}){star}")
        for e in shown:
            r = by.loc[(*key, e)]
            star = "*" if r.p_holm < 0.05 else ""
            cells.append(f"{number(r.median_diff)} ({int(r.better)}/{int(r.worse)}){star}")
        table.add(scene, int(n), margins[eps], f"{variant} vs {ref}", *cells)
    return table


FIGURE_ENDPOINTS = {"collided": "collision rate", "breach": "margin-breach rate", "breach_depth_m": "breach depth [m]",
                    "qp_failure_episodes": "QP-failure episodes", "min_distance_m": "closest approach [m]",
                    **{m: f"{REGISTRY[m].symbol} [{REGISTRY[m].unit}]" for m in METRICS},
                    "point_switches": "point switches [steps]"}


def endpoint_figure(runs: pd.DataFrame, endpoint: str, path: Path) -> None:
    """One endpoint's mean over N, a line per variant, a panel per (scene, eps_ub)."""
    from igtbench.report.plots import plt, save

    runs = with_endpoints(runs)
    scenes, margins = list(dict.fromkeys(runs.scene)), sorted(set(runs.eps_ub_m))
    fig, axes = plt.subplots(len(scenes), len(margins), figsize=(4.2 * len(margins), 3.0 * len(scenes)),
                             sharex=True, squeeze=False)
    styles = ["-o", "-s", "--^", ":d", "-.v", "-x"]
    for i, scene in enumerate(scenes):
        for j, eps in enumerate(margins):
            ax = axes[i][j]
            cell = runs[(runs.scene == scene) & (runs.eps_ub_m == eps)]
            for v, (variant, rows) in enumerate(cell.groupby("variant", sort=False)):
                mean = rows.groupby("N")[endpoint].mean()
                ax.plot(mean.index, mean.to_numpy(float), styles[v % len(styles)], label=variant, ms=4)
            ax.set_xticks(sorted(set(runs.N)))
            ax.grid(alpha=0.3)
            ax.set_title(f"{scene}, eps_ub = {distinct(margins)[eps]} m", fontsize=9)
            if j == 0:
                ax.set_ylabel(FIGURE_ENDPOINTS[endpoint], fontsize=8)
            if i == len(scenes) - 1:
                ax.set_xlabel("horizon N")
    axes[0][0].legend(fontsize=7)
    fig.suptitle(f"Paired factorial: {FIGURE_ENDPOINTS[endpoint]} over N")
    save(fig, path)


def write_factorial_report(out_dir: Path, runs: pd.DataFrame, reference: str,
                           versus: dict[str, str] | None = None) -> pd.DataFrame:
    """factorial.csv (every comparison), factorial.md/tex (the main table), and one figure per
    endpoint (factorial_<endpoint>.png)."""
    tests = factorial_tests(runs, reference, versus)
    write_atomic(out_dir / "factorial.csv", tests.to_csv(index=False, float_format="%.6g"))
    table = main_table(tests, runs)
    write_atomic(out_dir / "factorial.md", table.markdown())
    write_atomic(out_dir / "factorial.tex", table.latex())
    for endpoint in FIGURE_ENDPOINTS:
        endpoint_figure(runs, endpoint, out_dir / f"factorial_{endpoint}.png")
    return tests
