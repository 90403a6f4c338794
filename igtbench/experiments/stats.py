"""Table III: mean (sd) per metric and controller, and one-tailed two-sample t-tests.

Each test asks whether a controller (the predictive, "new", in the paper) is better than the
reference (the baseline) in the direction of its metric (the registry's: lower d_ob, f_ps, f_vs,
f_vt, t_c; higher t_ob). Welch's
unequal-variance test is used (the baseline's t_ob is often constantly 0, so the variances differ).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TypedDict

import numpy as np
import pandas as pd
from scipy import stats

from igtbench.experiments.metrics import REGISTRY, higher_is_better, metric_names, metric_unit
from igtbench.report.tables import Table, latex_text, number

ALPHA = 0.05
TIE_REL, TIE_ABS = 1e-9, 1e-15  # paired values this close are tied (rounding, not an effect)
REFERENCE = "baseline"  # the controller every other one is tested against, by default


def one_tailed_test(new: np.ndarray, base: np.ndarray, metric: str) -> float:
    """p-value of H1: ``new`` better than ``base`` for ``metric`` (NaN when undefined)."""
    new, base = np.asarray(new, float), np.asarray(base, float)
    if len(new) < 2 or len(base) < 2:
        return math.nan
    if np.ptp(new) == 0.0 and np.ptp(base) == 0.0:
        # Constant samples: the test is undefined; the difference is certain or absent.
        diff = new[0] - base[0]
        better = diff > 0 if metric in higher_is_better() else diff < 0
        return 0.0 if better else 1.0
    alternative = "greater" if metric in higher_is_better() else "less"
    return float(stats.ttest_ind(new, base, equal_var=False, alternative=alternative).pvalue)


def controller_order(present: set[str]) -> list[str]:
    """The controllers of a frame in the registry's order (unknown names last, sorted)."""
    from igtbench.control.registry import names

    known = [c for c in names() if c in present]
    return known + sorted(present - set(known))


def test_rows(controller: str, reference: str, n_compared: int) -> tuple[str, str]:
    """Names of the t-test and p-value rows of ``controller`` against ``reference`` (plain
    "t-test" and "p-value" when the table compares one pair, as the paper's)."""
    if n_compared == 1:
        return "t-test", "p-value"
    vs = f"{_label(controller)} vs {_label(reference)}"
    return f"t-test {vs}", f"p-value {vs}"


def _label(name: str) -> str:
    from igtbench.config import ConfigError
    from igtbench.control.registry import entry

    try:
        return entry(name).label
    except ConfigError:
        return name


def table_iii(metrics: pd.DataFrame, alpha: float = ALPHA, reference: str = REFERENCE) -> pd.DataFrame:
    """Every controller against ``reference``: per other controller a t-test row (0/1) and a
    p-value row, then mean and sd per controller; collisions, point switches and movements."""
    order = controller_order(set(metrics.controller.astype(str)))
    if reference not in order:
        raise ValueError(f"the reference controller '{reference}' has no rows (controllers: {', '.join(order)})")
    others = [c for c in order if c != reference]
    frames = {c: metrics[metrics.controller == c] for c in order}
    names = metric_names()
    rows: dict[str, dict[str, float]] = {}
    for c in others:
        t_row, p_row = test_rows(c, reference, len(others))
        rows[t_row], rows[p_row] = {}, {}
        for m in names:
            p = one_tailed_test(frames[c][m].to_numpy(), frames[reference][m].to_numpy(), m)
            rows[p_row][m] = p
            rows[t_row][m] = float(p < alpha) if not math.isnan(p) else math.nan
    for c in order:
        frame = frames[c]
        rows[f"{_label(c)} mean"] = {m: float(frame[m].mean()) for m in names}
        rows[f"{_label(c)} sd"] = {m: _sd(frame[m]) for m in names}
    table = pd.DataFrame(rows).T[list(names)]
    n_tests = 2 * len(others)
    blank = [math.nan] * n_tests

    def per_controller(mean_of: Callable[[pd.DataFrame], float], sd_of: Callable[[pd.DataFrame], float]) -> list[float]:
        return blank + [v for c in order for v in (mean_of(frames[c]), sd_of(frames[c]))]

    table["collisions"] = per_controller(lambda f: float(f.collided.sum()), lambda f: math.nan)
    if "point_switches" in metrics.columns:  # the precondition of the paper's effect, per movement
        table["point_switches"] = per_controller(lambda f: float(f.point_switches.mean()), lambda f: _sd(f.point_switches))
    table["movements"] = per_controller(lambda f: float(len(f)), lambda f: math.nan)
    return table


def _sd(values: pd.Series) -> float:
    return float(values.std(ddof=1)) if len(values) > 1 else math.nan


def _fmt(v: float, row: str, col: str | None = None) -> str:
    if isinstance(v, float) and math.isnan(v):
        return ""
    if row.startswith("t-test") or col in ("collisions", "movements"):
        return str(int(v))
    return number(v)


def _cells(table: pd.DataFrame) -> list[list[str]]:
    rows = []
    for row, values in table.iterrows():
        cells = []
        for c in table.columns:
            txt = _fmt(values[c], str(row), c)
            if c == "collisions" and txt and "movements" in table.columns and not math.isnan(values["movements"]):
                txt = rate_text(int(values[c]), int(values["movements"]))  # a count never without its interval
            cells.append(f"({txt})" if str(row).endswith("sd") and txt else txt)
        rows.append([str(row), *cells])
    return rows


def _header(col: str, latex: bool, task_kind: str = "angular_velocity") -> str:
    """A column's header with its unit (``task_kind``: the robot's task, whose units f_ps and f_vt take)."""
    metric = REGISTRY.find(col)
    if metric is None:
        return latex_text(col) if latex else col
    unit = metric_unit(col, task_kind)
    if latex:
        return f"${metric.symbol.replace('_', '_{')}}}$ [{metric.latex if unit == metric.unit else latex_text(unit)}]"
    return f"{metric.symbol} [{unit}]"


def table_markdown(table: pd.DataFrame, title: str = "Table III (simulation)", task_kind: str = "angular_velocity") -> str:
    return Table(["", *[_header(c, False, task_kind) for c in table.columns]], _cells(table), title=title).markdown()


def table_latex(table: pd.DataFrame, caption: str = "Mean performance metric values (standard deviation in brackets).",
                task_kind: str = "angular_velocity") -> str:
    return Table(["", *table.columns], _cells(table), caption=caption,
                 latex_header=["", *[_header(c, True, task_kind) for c in table.columns]]).latex()


# --------------------------------------------------------------------------- rates

RATE_LEVEL = 0.95  # of the exact intervals on event rates


def clopper_pearson(k: int, n: int, level: float = RATE_LEVEL) -> tuple[float, float]:
    """The exact (Clopper-Pearson) two-sided interval of a binomial rate with ``k`` events in ``n``
    trials: beta quantiles, so 0 of 60 gives [0, 0.0596] at 95 %. NaN for n = 0."""
    if n <= 0:
        return math.nan, math.nan
    if not 0 <= k <= n:
        raise ValueError(f"clopper_pearson: k = {k} events in n = {n} trials")
    alpha = 1.0 - level
    low = 0.0 if k == 0 else float(stats.beta.ppf(alpha / 2, k, n - k + 1))
    high = 1.0 if k == n else float(stats.beta.ppf(1 - alpha / 2, k + 1, n - k))
    return low, high


def rate_text(k: int, n: int, level: float = RATE_LEVEL) -> str:
    """``k/n [low-high %]``: an event count never without its exact interval."""
    low, high = clopper_pearson(k, n, level)
    if math.isnan(low):
        return f"{k}/{n}"
    return f"{k}/{n} [{100 * low:.1f}-{100 * high:.1f} %]"


# --------------------------------------------------------------------------- paired tests

def holm(p_values: list[float]) -> list[float]:
    """Holm's step-down adjustment of a family of p-values (NaN stays NaN and is not counted)."""
    idx = [i for i, p in enumerate(p_values) if not math.isnan(p)]
    order = sorted(idx, key=lambda i: p_values[i])
    out = [math.nan] * len(p_values)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(order) - rank) * p_values[i]))
        out[i] = running
    return out


def _signed_rank(better_by: np.ndarray) -> tuple[float, float]:
    """Two-sided Wilcoxon signed-rank p-value of the paired differences ``better_by`` (positive:
    the controller is better; zeros dropped) and the matched-pairs rank-biserial correlation
    (+1: better in every pair that differs, -1: worse in every one)."""
    nonzero = better_by[better_by != 0.0]
    if len(nonzero) == 0:
        return 1.0, 0.0
    ranks = stats.rankdata(np.abs(nonzero))
    w_plus, w_minus = float(ranks[nonzero > 0].sum()), float(ranks[nonzero < 0].sum())
    p = float(stats.wilcoxon(nonzero, zero_method="wilcox", alternative="two-sided").pvalue)
    return p, (w_plus - w_minus) / (w_plus + w_minus)


def _mcnemar(controller: np.ndarray, reference: np.ndarray) -> tuple[float, int, int]:
    """Exact McNemar test of a binary endpoint (True = the event, e.g. a collision): two-sided
    p-value, and the discordant pairs (only the reference had it, only the controller had it)."""
    only_ref = int(np.sum(reference & ~controller))
    only_ctrl = int(np.sum(controller & ~reference))
    n = only_ref + only_ctrl
    p = 1.0 if n == 0 else float(stats.binomtest(min(only_ref, only_ctrl), n, 0.5).pvalue)
    return p, only_ref, only_ctrl


class PairedDifference(TypedDict):
    """One endpoint compared on paired runs (:func:`paired_difference`, :func:`binary_difference`)."""

    pairs: int
    better: int  # pairs in which the controller did better (a binary endpoint: only the reference had the event)
    worse: int
    tied: int
    mean_diff: float  # controller - reference
    ci_low: float
    ci_high: float
    median_diff: float
    rank_biserial: float  # NaN for a binary endpoint
    p_value: float


class PairedRow(PairedDifference):
    """A row of paired.csv: the comparison of one controller with the reference on one metric,
    its Holm-adjusted p-value (NaN outside a Holm family) and the verdict."""

    controller: str
    reference: str
    metric: str
    p_holm: float  # NaN until the row's family is complete
    verdict: str


PAIRED_COLUMNS = ["controller", "reference", "metric", "pairs", "better", "worse", "tied", "mean_diff", "ci_low",
                  "ci_high", "median_diff", "rank_biserial", "p_value", "p_holm", "verdict"]


def paired_difference(controller: np.ndarray, reference: np.ndarray, higher_is_better: bool) -> PairedDifference:
    """One continuous endpoint on paired runs: pairs, better / worse / tied counts (in the
    endpoint's direction; equal to rounding, :data:`TIE_REL`, counts as tied), the mean
    difference (controller - reference) with its 95 % t-interval, the median difference, the
    rank-biserial correlation (+1: better in every pair that differs) and the two-sided Wilcoxon
    signed-rank p-value."""
    a, b = np.asarray(controller, float), np.asarray(reference, float)
    diff = a - b
    # Differences at the level of rounding are ties: two controllers whose extra constraints are
    # inactive solve the same QP, and differ in the last bits only.
    diff = np.where(np.abs(diff) <= TIE_REL * np.maximum(np.abs(a), np.abs(b)) + TIE_ABS, 0.0, diff)
    better_by = diff if higher_is_better else -diff
    p, r = _signed_rank(better_by)
    n = len(diff)
    mean = float(diff.mean()) if n else math.nan
    half = float(stats.t.ppf(0.975, n - 1) * diff.std(ddof=1) / math.sqrt(n)) if n > 1 else math.nan
    return {"pairs": n, "better": int(np.sum(better_by > 0)), "worse": int(np.sum(better_by < 0)),
            "tied": int(np.sum(better_by == 0)), "mean_diff": mean, "ci_low": mean - half, "ci_high": mean + half,
            "median_diff": float(np.median(diff)) if n else math.nan, "rank_biserial": r, "p_value": p}


def binary_difference(controller: np.ndarray, reference: np.ndarray) -> PairedDifference:
    """One binary endpoint (True = the event: a collision, a breach) on paired runs: exact McNemar
    on the discordant pairs; better = only the reference had the event."""
    hit, hit_ref = np.asarray(controller, bool), np.asarray(reference, bool)
    p, only_ref, only_ctrl = _mcnemar(hit, hit_ref)
    n = len(hit)
    return {"pairs": n, "better": only_ref, "worse": only_ctrl, "tied": n - only_ref - only_ctrl,
            "mean_diff": float(hit.mean() - hit_ref.mean()) if n else math.nan, "ci_low": math.nan,
            "ci_high": math.nan, "median_diff": math.nan, "rank_biserial": math.nan, "p_value": p}


def verdict(row: PairedDifference, p: float, alpha: float = ALPHA) -> str:
    """"better" or "worse" where ``p`` (adjusted) is below ``alpha``: by the sign of the
    rank-biserial correlation (a binary endpoint: of the discordant pairs); else ""."""
    if math.isnan(p) or p >= alpha:
        return ""
    r = row["rank_biserial"]
    lean = r if not math.isnan(r) else row["better"] - row["worse"]
    return "better" if lean > 0 else "worse"


def paired_tests(metrics: pd.DataFrame, reference: str = REFERENCE, alpha: float = ALPHA,
                 on: tuple[str, ...] = ("movement",)) -> pd.DataFrame:
    """Every controller against ``reference`` on the same movements (paired by ``on``: the
    movement; on a scene family the scene and the movement, so each pair lies within one scene
    and the exact McNemar test on the pooled discordant pairs is the test stratified by pair).

    Per metric (:func:`paired_difference`), with the Wilcoxon p-values Holm-adjusted over the six
    metrics; the verdict is "better" or "worse" where the adjusted p is below ``alpha``.
    Collisions are a binary endpoint (:func:`binary_difference`), not in the Holm family.
    """
    order = controller_order(set(metrics.controller.astype(str)))
    if reference not in order:
        raise ValueError(f"the reference controller '{reference}' has no rows (controllers: {', '.join(order)})")
    ref = metrics[metrics.controller == reference]
    rows: list[PairedRow] = []
    for c in (c for c in order if c != reference):
        joined = metrics[metrics.controller == c].merge(ref, on=list(on), how="inner", suffixes=("", "_ref"))
        family: list[PairedRow] = [
            {"controller": c, "reference": reference, "metric": m,
             **paired_difference(joined[m].to_numpy(), joined[f"{m}_ref"].to_numpy(), REGISTRY[m].higher_is_better),
             "p_holm": math.nan, "verdict": ""}
            for m in metric_names()]
        for row, p_adj in zip(family, holm([row["p_value"] for row in family]), strict=True):
            row["p_holm"], row["verdict"] = p_adj, verdict(row, p_adj, alpha)
        rows += family
        collided = binary_difference(joined["collided"].to_numpy(), joined["collided_ref"].to_numpy())
        rows.append({"controller": c, "reference": reference, "metric": "collided", **collided, "p_holm": math.nan,
                     "verdict": verdict(collided, collided["p_value"], alpha)})
        rows += safety_tests(joined, c, reference, alpha)
    return pd.DataFrame(rows, columns=PAIRED_COLUMNS)


BREACH_TOL_M = 1e-4  # a margin breach is the minimum distance below d_lb by more than this
# The safety family (Holm among themselves, apart from the six metrics): closeness without reward
# for penetration, then the contact endpoints; lower is better for each.
UNBREACHED = "d_ob_unbreached_m"
SAFETY_ENDPOINTS = ("collision_depth_m", "contact_time_s", "contact_exit_s")


def breached(frame: pd.DataFrame, suffix: str = "") -> np.ndarray:
    """Per run: the minimum distance below its margin ``d_lb_m`` by more than :data:`BREACH_TOL_M`
    (a run without a margin, or a frame without the column: below zero, a collision)."""
    d_min = frame[f"min_distance_m{suffix}"].to_numpy(float)
    d_lb = frame[f"d_lb_m{suffix}"].to_numpy(float) if f"d_lb_m{suffix}" in frame else np.zeros(len(frame))
    return d_min < np.where(np.isnan(d_lb), 0.0, d_lb) - BREACH_TOL_M


def safety_tests(joined: pd.DataFrame, controller: str, reference: str, alpha: float = ALPHA) -> list[PairedRow]:
    """Rows of a paired comparison (``joined``: the controller's runs, the reference's with the
    suffix ``_ref``) that never reward penetration: margin breaches by exact McNemar (where both
    have a margin), d_ob on the pairs in which neither run breached (:data:`UNBREACHED`) and, where
    recorded, the collision depth and the contact times (Wilcoxon), Holm over those."""
    if "collision_depth_m" not in joined:  # runs recorded before the safety endpoints: none
        return []
    rows: list[PairedRow] = []
    hit, hit_ref = breached(joined), breached(joined, "_ref")
    if "d_lb_m" in joined and joined[["d_lb_m", "d_lb_m_ref"]].notna().all(axis=None):
        b = binary_difference(hit, hit_ref)
        rows.append({"controller": controller, "reference": reference, "metric": "breach", **b, "p_holm": math.nan,
                     "verdict": verdict(b, b["p_value"], alpha)})
    clean = joined[~hit & ~hit_ref]
    closeness = paired_difference(clean.d_ob_m.to_numpy(), clean.d_ob_m_ref.to_numpy(), False)
    family: list[PairedRow] = [{"controller": controller, "reference": reference, "metric": UNBREACHED, **closeness,
                                "p_holm": math.nan, "verdict": ""}]
    family += [{"controller": controller, "reference": reference, "metric": e,
                **paired_difference(joined[e].to_numpy(float), joined[f"{e}_ref"].to_numpy(float), False),
                "p_holm": math.nan, "verdict": ""}
               for e in SAFETY_ENDPOINTS if not joined[[e, f"{e}_ref"]].isna().any(axis=None)]
    for row, p_adj in zip(family, holm([r["p_value"] for r in family]), strict=True):
        row["p_holm"], row["verdict"] = p_adj, verdict(row, p_adj, alpha)
    return rows + family


SAFETY_COLUMNS = ["controller", "movements", "collisions", "collision_rate", "collision_ci_low", "collision_ci_high",
                  "breaches", "breach_rate", "breach_ci_low", "breach_ci_high", "depth_median_m", "depth_max_m",
                  "contact_time_median_s", "contact_exit_max_s", "ended_in_contact", "clearance_mean_m"]


def safety_summary(metrics: pd.DataFrame) -> pd.DataFrame:
    """Per controller: collision and breach rates with exact 95 % intervals (breaches blank for
    a controller without a margin), the collision depth over the colliding runs (median, max),
    their median time in contact, the longest time to leave contact, the runs that ended in
    contact and the mean clipped clearance (NaN where the runs did not record them)."""
    rows = []
    for c in controller_order(set(metrics.controller.astype(str))):
        g = metrics[metrics.controller == c]
        n, k_c = len(g), int(g.collided.sum())
        hit = g[g.collided.astype(bool)]
        depth = (-hit.min_distance_m).clip(lower=0.0)
        has_margin = "d_lb_m" in g and g.d_lb_m.notna().all()
        k_b = int(breached(g).sum()) if has_margin else None
        has = "collision_depth_m" in g and g.collision_depth_m.notna().all()
        b_low, b_high = clopper_pearson(k_b, n) if k_b is not None else (math.nan, math.nan)
        rows.append({"controller": c, "movements": n, "collisions": k_c, "collision_rate": k_c / n,
                     **dict(zip(("collision_ci_low", "collision_ci_high"), clopper_pearson(k_c, n), strict=True)),
                     "breaches": math.nan if k_b is None else k_b, "breach_rate": math.nan if k_b is None else k_b / n,
                     "breach_ci_low": b_low, "breach_ci_high": b_high,
                     "depth_median_m": float(depth.median()) if k_c else 0.0,
                     "depth_max_m": float(depth.max()) if k_c else 0.0,
                     "contact_time_median_s": (float(hit.contact_time_s.median()) if k_c else 0.0) if has else math.nan,
                     "contact_exit_max_s": float(g.contact_exit_s.max()) if has else math.nan,
                     "ended_in_contact": int(g.ended_in_contact.astype(bool).sum()) if has else math.nan,
                     "clearance_mean_m": float(g.clearance_m.mean()) if has else math.nan})
    return pd.DataFrame(rows, columns=SAFETY_COLUMNS)


def safety_markdown(summary: pd.DataFrame, title: str = "Safety") -> str:
    """The rates with their exact intervals, and the depth: "0 collisions" never without its interval."""
    table = Table(["controller", "collisions [95 % CI]", "margin breaches [95 % CI]", "depth median / max [mm]",
                   "time in contact, median [s]", "time to leave, max [s]", "ended in contact", "clearance mean [m]"],
                  title=f"{title}: rates with exact Clopper-Pearson 95 % intervals; the depth and the time in "
                        "contact over the colliding runs; the longest time to leave contact (a run that ends in "
                        "contact counts to its end); the closest approach clipped at zero")
    for r in summary.itertuples(index=False):
        breaches = "" if math.isnan(r.breaches) else rate_text(int(r.breaches), r.movements)
        depth = f"{1e3 * r.depth_median_m:.1f} / {1e3 * r.depth_max_m:.1f}" if r.collisions else "-"
        ended = "" if math.isnan(r.ended_in_contact) else str(int(r.ended_in_contact))
        table.add(_label(r.controller), rate_text(r.collisions, r.movements), breaches, depth,
                  number(r.contact_time_median_s), number(r.contact_exit_max_s), ended, number(r.clearance_mean_m))
    return table.markdown()


def _paired_table(paired: pd.DataFrame, title: str, task_kind: str = "angular_velocity") -> Table:
    table = Table(["controller vs reference", "metric", "pairs", "better / worse / tied", "mean diff [95 % CI]",
                   "median diff", "rank-biserial", "p (Wilcoxon / McNemar)", "p (Holm)", "verdict"], title=title,
                  caption="Paired comparisons: Wilcoxon signed-rank, two-sided, Holm-adjusted over the six metrics; "
                          "collisions and breaches by exact McNemar; the safety rows (d_ob on the pairs where "
                          "neither run breached, collision depth, contact times) Holm-adjusted among themselves.")
    for _, r in paired.iterrows():
        unit = f" [{metric_unit(str(r.metric), task_kind)}]" if str(r.metric) in REGISTRY else ""
        ci = "" if math.isnan(r.ci_low) else f" [{number(r.ci_low)}, {number(r.ci_high)}]"
        table.add(f"{_label(str(r.controller))} vs {_label(str(r.reference))}", f"{r.metric}{unit}", int(r.pairs),
                  f"{int(r.better)} / {int(r.worse)} / {int(r.tied)}", f"{number(r.mean_diff)}{ci}",
                  number(r.median_diff), "" if math.isnan(r.rank_biserial) else f"{r.rank_biserial:+.2f}",
                  number(r.p_value), number(r.p_holm), r.verdict if isinstance(r.verdict, str) else "")
    return table


def paired_markdown(paired: pd.DataFrame, title: str = "Paired comparisons (primary)",
                    task_kind: str = "angular_velocity") -> str:
    return _paired_table(paired, title, task_kind).markdown()


def paired_latex(paired: pd.DataFrame, title: str = "Paired comparisons (primary)",
                 task_kind: str = "angular_velocity") -> str:
    return _paired_table(paired, title, task_kind).latex()
