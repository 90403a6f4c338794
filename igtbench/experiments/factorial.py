"""The ablation as a paired factorial: every variant against a reference variant, cell by cell.

A cell is a (scene, N, eps_ub); every variant of a cell ran the same movements, so each variant
is compared with the reference variant movement by movement. Endpoints:

- binary: ``collided`` (any true distance below zero) and ``breach`` (the minimum distance below
  the margin d_lb by more than :data:`BREACH_TOL_M`): exact McNemar on the discordant pairs;
- continuous: the six metrics (the closest approach is d_ob: lower is less conservative), the
  ``breach_depth_m`` (how far below d_lb) and the ``qp_failure_episodes`` (runs of consecutive
  failed QPs): the two-sided Wilcoxon signed-rank test, with paired effect sizes and better /
  worse / tied counts.

- safety, where the runs recorded them (:data:`igtbench.experiments.metrics.SAFETY`): the
  collision depth, the time in contact and the time to leave contact (lower is better), by the
  same signed-rank test;
- closeness without reward for penetration: ``d_ob_unbreached_m``, d_ob on the pairs in which
  neither run breached its margin (a breach or a collision cannot make a run look "closer, less
  conservative"); d_ob itself stays as the paper defines it.

Per endpoint, the p-values of all (cell, variant) comparisons form one Holm family, so a table of
many cells does not find effects by multiplicity. Rates (collisions, breaches) are reported with
exact Clopper-Pearson intervals (``factorial_rates.csv|md``), with the collision depth's median
and maximum beside them.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path
from typing import TypedDict

import numpy as np
import pandas as pd

from igtbench.experiments.metrics import REGISTRY, metric_unit
from igtbench.experiments.stats import (
    BREACH_TOL_M,
    PairedDifference,
    binary_difference,
    clopper_pearson,
    holm,
    paired_difference,
    rate_text,
    verdict,
)
from igtbench.io import write_atomic
from igtbench.report.tables import Table, distinct, number

log = logging.getLogger(__name__)

CELL = ["scene", "N", "eps_ub_m"]
BINARY = ("collided", "breach")


def continuous_endpoints() -> dict[str, bool]:
    """The continuous endpoints and whether higher is better: every registered metric, the breach
    depth and the QP-failure episodes. The closest approach is d_ob, in the paper's direction
    (lower: less conservative); its between-samples twin min_distance_m is not tested again with
    the opposite sign."""
    return {**{m.name: m.higher_is_better for m in REGISTRY}, "breach_depth_m": False, "qp_failure_episodes": False}


# The safety endpoints, tested where the runs have them (checkpoints made before they were
# recorded have not); lower is better for each.
SAFETY_CONTINUOUS: dict[str, bool] = {"collision_depth_m": False, "contact_time_s": False, "contact_exit_s": False}
UNBREACHED = "d_ob_unbreached_m"  # d_ob on the pairs in which neither run breached its margin
class CellTest(PairedDifference):
    """A row of the factorial's tests before the Holm adjustment: one endpoint of a variant
    against its reference in one cell (:data:`CELL`)."""

    scene: str
    N: int
    eps_ub_m: float
    variant: str
    reference: str
    endpoint: str


class PooledTest(TypedDict):
    """A row of pooled.csv (:func:`pooled_tests`)."""

    scene: str
    variant: str
    reference: str
    endpoint: str
    cells: int
    pairs: int
    events: int
    events_ref: int
    rate: float
    ci_low: float
    ci_high: float
    rate_ref: float
    ci_low_ref: float
    ci_high_ref: float
    better: int
    worse: int
    p_value: float
    verdict: str


COLUMNS = [*CELL, "variant", "reference", "endpoint", "pairs", "better", "worse", "tied", "mean_diff", "ci_low",
           "ci_high", "median_diff", "rank_biserial", "p_value", "p_holm", "verdict"]


def with_endpoints(runs: pd.DataFrame) -> pd.DataFrame:
    """``runs`` with the breach endpoints (d_lb per run in ``d_lb_m``)."""
    out = runs.copy()
    out["breach_depth_m"] = np.maximum(0.0, out.d_lb_m - out.min_distance_m)
    out["breach"] = out.breach_depth_m > BREACH_TOL_M
    return out


def _cell_test(cell: tuple[str, int, float], variant: str, reference: str, endpoint: str,
               diff: PairedDifference) -> CellTest:
    """The test row of one endpoint's comparison ``diff`` in ``cell`` (scene, N, eps_ub)."""
    scene, n, eps_ub = cell
    return {"scene": scene, "N": n, "eps_ub_m": eps_ub, "variant": variant, "reference": reference, "endpoint": endpoint,
            **diff}


def factorial_tests(runs: pd.DataFrame, reference: str, versus: dict[str, str] | None = None) -> pd.DataFrame:
    """One row per (cell, variant other than ``reference``, endpoint): the paired comparison
    with ``reference`` (or the variant's own in ``versus``) in the same cell, Holm-adjusted per
    endpoint over all cells and variants."""
    runs = with_endpoints(runs)
    versus = versus or {}
    rows: list[CellTest] = []
    for cell, frame in runs.groupby(CELL, sort=False):
        for variant in (v for v in dict.fromkeys(frame.variant) if v != reference):
            against = versus.get(variant, reference)
            ref = frame[frame.variant == against]
            if ref.empty:
                log.warning("factorial: cell %s has no run of the variant '%s' that '%s' is tested against: not tested",
                            dict(zip(CELL, cell, strict=True)), against, variant)
                continue
            joined = frame[frame.variant == variant].merge(ref, on=pair_keys(frame), suffixes=("", "_ref"))
            clean = joined[~joined.breach & ~joined.breach_ref]
            diffs = [(e, binary_difference(joined[e].to_numpy(), joined[f"{e}_ref"].to_numpy())) for e in BINARY]
            diffs += [(e, paired_difference(joined[e].to_numpy(), joined[f"{e}_ref"].to_numpy(), higher))
                      for e, higher in continuous_endpoints().items()]
            diffs.append((UNBREACHED, paired_difference(clean.d_ob_m.to_numpy(), clean.d_ob_m_ref.to_numpy(), False)))
            diffs += [(e, paired_difference(joined[e].to_numpy(), joined[f"{e}_ref"].to_numpy(), higher))
                      for e, higher in SAFETY_CONTINUOUS.items()
                      if e in joined and not joined[[e, f"{e}_ref"]].isna().any(axis=None)]
            rows += [_cell_test(cell, variant, against, e, d) for e, d in diffs]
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


RATE_COLUMNS = [*CELL, "variant", "movements", "collisions", "collision_rate", "collision_ci_low", "collision_ci_high",
                "breaches", "breach_rate", "breach_ci_low", "breach_ci_high", "depth_median_m", "depth_max_m",
                "contact_time_median_s", "contact_exit_max_s", "ended_in_contact"]


def rates(runs: pd.DataFrame) -> pd.DataFrame:
    """Per (cell, variant): collision and breach rates with exact 95 % intervals, the collision
    depth of the colliding runs (median, max), the time in contact of those runs (median), the
    longest time to leave contact and the runs that ended in contact (NaN where the runs did not
    record them)."""
    rows = []
    for key, g in with_endpoints(runs).groupby([*CELL, "variant"], sort=False):
        n, k_c, k_b = len(g), int(g.collided.sum()), int(g.breach.sum())
        hit = g[g.collided]
        has = "collision_depth_m" in g and not g.collision_depth_m.isna().any()
        depth = (-hit.min_distance_m).clip(lower=0.0)
        rows.append(dict(zip([*CELL, "variant"], key, strict=True)) | {
            "movements": n, "collisions": k_c, "collision_rate": k_c / n,
            **dict(zip(("collision_ci_low", "collision_ci_high"), clopper_pearson(k_c, n), strict=True)),
            "breaches": k_b, "breach_rate": k_b / n,
            **dict(zip(("breach_ci_low", "breach_ci_high"), clopper_pearson(k_b, n), strict=True)),
            "depth_median_m": float(depth.median()) if k_c else 0.0, "depth_max_m": float(depth.max()) if k_c else 0.0,
            "contact_time_median_s": (float(hit.contact_time_s.median()) if k_c else 0.0) if has else math.nan,
            "contact_exit_max_s": float(g.contact_exit_s.max()) if has else math.nan,
            "ended_in_contact": int(g.ended_in_contact.astype(bool).sum()) if has else math.nan})
    return pd.DataFrame(rows, columns=RATE_COLUMNS)


def rates_table(table: pd.DataFrame) -> Table:
    """The rates with their intervals, and the depth, in Markdown / LaTeX."""
    out = Table([*CELL, "variant", "collisions [95 % CI]", "breaches [95 % CI]", "depth median / max [mm]",
                 "time in contact, median [s]", "time to leave, max [s]", "ended in contact"],
                title="Rates per cell and variant: exact Clopper-Pearson 95 % intervals; the collision depth over "
                      "the colliding runs; time in contact over the colliding runs; the longest time to leave "
                      "contact (a run that ends in contact counts to its end)")
    for r in table.itertuples(index=False):
        depth = f"{1e3 * r.depth_median_m:.1f} / {1e3 * r.depth_max_m:.1f}" if r.collisions else "-"
        ended = "" if math.isnan(r.ended_in_contact) else str(int(r.ended_in_contact))
        out.add(r.scene, int(r.N), f"{r.eps_ub_m:g}", r.variant, rate_text(r.collisions, r.movements),
                rate_text(r.breaches, r.movements), depth, number(r.contact_time_median_s),
                number(r.contact_exit_max_s), ended)
    return out


def main_table(tests: pd.DataFrame, runs: pd.DataFrame, task_kind: str | None = "angular_velocity") -> Table:
    """The factorial's main table: per cell and variant, collisions and breaches (variant :
    reference, McNemar p after Holm), and for the closest approach and the smoothness and tracking
    metrics the median paired difference with better/worse counts (* where Holm's p < 0.05)."""
    counts = _counts(runs)
    family_size = int(tests.groupby("endpoint").size().max()) if len(tests) else 0
    repeatable = [m.name for m in REGISTRY if m.repeatable and m.name != "d_ob_m"]
    shown = ["d_ob_m", UNBREACHED, *repeatable, "qp_failure_episodes",
             *(e for e in SAFETY_CONTINUOUS if e in set(tests.endpoint))]  # d_ob: lower = closer
    table = Table([*CELL, "variant vs ref", "collisions", "breaches",
                   *[f"{e} median diff (b/w)" + (f" [{metric_unit(e, task_kind)}]" if e in REGISTRY else "") for e in shown]],
                  title="Paired factorial: each variant against the reference in its cell (counts variant : "
                        "reference with the variant's exact 95 % interval (factorial_rates.md: every rate's), p "
                        "by exact McNemar; differences variant - reference, b/w = movements better / "
                        "worse in the metric's direction, d_ob lower = closer = less conservative, "
                        "d_ob_unbreached_m on the pairs where neither run breached its margin; Holm per endpoint "
                        f"over its {family_size} cell x variant comparisons; * p < 0.05)")
    by = tests.set_index([*CELL, "variant", "endpoint"])
    margins = distinct(tests.eps_ub_m.tolist())
    for (scene, n, eps, variant), rows in tests.groupby([*CELL, "variant"], sort=False):
        key = (scene, n, eps, variant)
        ref = rows.reference.iloc[0]
        cells = []
        for e, col in (("collided", "collisions"), ("breach", "breaches")):
            r = by.loc[(*key, e)]
            star = "*" if r.p_holm < 0.05 else ""
            low, high = clopper_pearson(int(counts.loc[key, col]), int(counts.loc[key, "movements"]))
            cells.append(f"{counts.loc[key, col]} [{100 * low:.0f}-{100 * high:.0f} %] : "
                         f"{counts.loc[(scene, n, eps, ref), col]} (p {number(r.p_holm)}){star}")
        for e in shown:
            if (*key, e) not in by.index:
                cells.append("")
                continue
            r = by.loc[(*key, e)]
            star = "*" if r.p_holm < 0.05 else ""
            cells.append(f"{number(r.median_diff)} ({int(r.better)}/{int(r.worse)}){star}")
        table.add(scene, int(n), margins[eps], f"{variant} vs {ref}", *cells)
    return table


def figure_endpoints() -> dict[str, str]:
    """The endpoints drawn per cell and their axis labels (every registered metric among them)."""
    return {"collided": "collision rate", "breach": "margin-breach rate", "breach_depth_m": "breach depth [m]",
            "collision_depth_m": "collision depth [m]", "contact_exit_s": "time to leave contact [s]",
            "qp_failure_episodes": "QP-failure episodes", "min_distance_m": "closest approach [m]",
            **{m.name: f"{m.symbol} [{m.unit}]" for m in REGISTRY}, "point_switches": "point switches [steps]"}


def endpoint_label(endpoint: str, task_kind: str | None = "angular_velocity") -> str:
    """An endpoint's axis label, a metric's in the units of the robots' task (None: several kinds)."""
    if endpoint in REGISTRY:
        return f"{REGISTRY[endpoint].symbol} [{metric_unit(endpoint, task_kind)}]"
    return figure_endpoints()[endpoint]


def endpoint_figure(runs: pd.DataFrame, endpoint: str, path: Path, task_kind: str | None = "angular_velocity") -> None:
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
                ax.set_ylabel(endpoint_label(endpoint, task_kind), fontsize=8)
            if i == len(scenes) - 1:
                ax.set_xlabel("horizon N")
    axes[0][0].legend(fontsize=7)
    fig.suptitle(f"Paired factorial: {endpoint_label(endpoint, task_kind)} over N")
    save(fig, path)


POOLED_COLUMNS = ["scene", "variant", "reference", "endpoint", "cells", "pairs", "events", "events_ref", "rate",
                  "ci_low", "ci_high", "rate_ref", "ci_low_ref", "ci_high_ref", "better", "worse", "p_value", "verdict"]


def pair_keys(runs: pd.DataFrame) -> list[str]:
    """What pairs two variants' runs in a cell: the movement, within its drawn scene where the
    runs record one (a family scene pools several)."""
    return ["draw", "movement"] if "draw" in runs else ["movement"]


def pooled_tests(runs: pd.DataFrame, reference: str, versus: dict[str, str] | None = None) -> pd.DataFrame:
    """Per scene and variant, collisions and breaches pooled over the cells (N, eps_ub): the
    rates of the variant and of its reference on the same movements, with exact 95 % intervals,
    and exact McNemar on the discordant pairs of all those cells (each pair is its own stratum,
    so pooling them is the paired test stratified by cell). One verdict per scene, variant and
    endpoint, apart from the per-cell Holm families."""
    runs = with_endpoints(runs)
    versus = versus or {}
    rows: list[PooledTest] = []
    for scene, frame in runs.groupby("scene", sort=False):
        for variant in (v for v in dict.fromkeys(frame.variant) if v != reference):
            against = versus.get(variant, reference)
            mine, theirs = frame[frame.variant == variant], frame[frame.variant == against]
            joined = mine.merge(theirs, on=["N", "eps_ub_m", *pair_keys(frame)], suffixes=("", "_ref"))
            if joined.empty:
                continue
            cells = len(joined.groupby(["N", "eps_ub_m"]))
            for e in BINARY:
                b = binary_difference(joined[e].to_numpy(), joined[f"{e}_ref"].to_numpy())
                n, k, k_ref = len(joined), int(joined[e].sum()), int(joined[f"{e}_ref"].sum())
                lo, hi = clopper_pearson(k, n)
                lo_ref, hi_ref = clopper_pearson(k_ref, n)
                rows.append({"scene": scene, "variant": variant, "reference": against, "endpoint": e, "cells": cells,
                             "pairs": n, "events": k, "events_ref": k_ref, "rate": k / n, "ci_low": lo, "ci_high": hi,
                             "rate_ref": k_ref / n, "ci_low_ref": lo_ref, "ci_high_ref": hi_ref, "better": b["better"],
                             "worse": b["worse"], "p_value": b["p_value"], "verdict": verdict(b, b["p_value"])})
    return pd.DataFrame(rows, columns=POOLED_COLUMNS)


def pooled_table(pooled: pd.DataFrame) -> Table:
    out = Table(["scene", "variant vs ref", "endpoint", "cells", "variant [95 % CI]", "reference [95 % CI]",
                 "only ref / only variant", "p (McNemar)", "verdict"],
                title="Pooled over the cells of a scene: each variant's rate and its reference's on the same "
                      "movements (exact Clopper-Pearson 95 % intervals), exact McNemar on the discordant pairs of "
                      "all cells (stratified by pair, not Holm-adjusted)")
    for r in pooled.itertuples(index=False):
        out.add(r.scene, f"{r.variant} vs {r.reference}", r.endpoint, int(r.cells), rate_text(r.events, r.pairs),
                rate_text(r.events_ref, r.pairs), f"{int(r.better)} / {int(r.worse)}", number(r.p_value), r.verdict)
    return out


def write_factorial_report(out_dir: Path, runs: pd.DataFrame, reference: str,
                           versus: dict[str, str] | None = None, task_kind: str | None = "angular_velocity") -> pd.DataFrame:
    """factorial.csv (every comparison), factorial.md/tex (the main table), factorial_rates.csv|md
    (rates with exact intervals, collision depth), factorial_pooled.csv|md (per scene and variant,
    collisions and breaches pooled over the cells) and one figure per endpoint
    (factorial_<endpoint>.png)."""
    tests = factorial_tests(runs, reference, versus)
    write_atomic(out_dir / "factorial.csv", tests.to_csv(index=False, float_format="%.6g"))
    table = main_table(tests, runs, task_kind)
    write_atomic(out_dir / "factorial.md", table.markdown())
    write_atomic(out_dir / "factorial.tex", table.latex())
    rate_frame = rates(runs)
    write_atomic(out_dir / "factorial_rates.csv", rate_frame.to_csv(index=False, float_format="%.6g"))
    write_atomic(out_dir / "factorial_rates.md", rates_table(rate_frame).markdown())
    pooled = pooled_tests(runs, reference, versus)
    write_atomic(out_dir / "factorial_pooled.csv", pooled.to_csv(index=False, float_format="%.6g"))
    write_atomic(out_dir / "factorial_pooled.md", pooled_table(pooled).markdown())
    recorded = with_endpoints(runs)
    for endpoint in figure_endpoints():
        if endpoint in recorded and not recorded[endpoint].isna().all():  # older checkpoints lack the safety endpoints
            endpoint_figure(runs, endpoint, out_dir / f"factorial_{endpoint}.png", task_kind)
    return tests
