"""Table III: mean (sd) per metric and controller, and one-tailed two-sample t-tests.

Each test asks whether a controller (the predictive, "new", in the paper) is better than the
reference (the baseline) in the direction of its metric (the registry's: lower d_ob, f_ps, f_vs,
f_vt, t_c; higher t_ob). Welch's
unequal-variance test is used (the baseline's t_ob is often constantly 0, so the variances differ).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pandas as pd
from scipy import stats

from igtbench.experiments.metrics import HIGHER_IS_BETTER, METRICS, REGISTRY
from igtbench.report.tables import Table, latex_text, number

ALPHA = 0.05
REFERENCE = "baseline"  # the controller every other one is tested against, by default


def one_tailed_test(new: np.ndarray, base: np.ndarray, metric: str) -> float:
    """p-value of H1: ``new`` better than ``base`` for ``metric`` (NaN when undefined)."""
    new, base = np.asarray(new, float), np.asarray(base, float)
    if len(new) < 2 or len(base) < 2:
        return math.nan
    if np.ptp(new) == 0.0 and np.ptp(base) == 0.0:
        # Constant samples: the test is undefined; the difference is certain or absent.
        diff = new[0] - base[0]
        better = diff > 0 if metric in HIGHER_IS_BETTER else diff < 0
        return 0.0 if better else 1.0
    alternative = "greater" if metric in HIGHER_IS_BETTER else "less"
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
    from igtbench.control.registry import entry
    from igtbench.model.config import ConfigError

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
    rows: dict[str, dict[str, float]] = {}
    for c in others:
        t_row, p_row = test_rows(c, reference, len(others))
        rows[t_row], rows[p_row] = {}, {}
        for m in METRICS:
            p = one_tailed_test(frames[c][m].to_numpy(), frames[reference][m].to_numpy(), m)
            rows[p_row][m] = p
            rows[t_row][m] = float(p < alpha) if not math.isnan(p) else math.nan
    for c in order:
        frame = frames[c]
        rows[f"{_label(c)} mean"] = {m: float(frame[m].mean()) for m in METRICS}
        rows[f"{_label(c)} sd"] = {m: _sd(frame[m]) for m in METRICS}
    table = pd.DataFrame(rows).T[list(METRICS)]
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
            cells.append(f"({txt})" if str(row).endswith("sd") and txt else txt)
        rows.append([str(row), *cells])
    return rows


def _header(col: str, latex: bool) -> str:
    metric = REGISTRY.get(col)
    if metric is None:
        return latex_text(col) if latex else col
    if latex:
        return f"${metric.symbol.replace('_', '_{')}}}$ [{metric.latex}]"
    return f"{metric.symbol} [{metric.unit}]"


def table_markdown(table: pd.DataFrame, title: str = "Table III (simulation)") -> str:
    return Table(["", *[_header(c, False) for c in table.columns]], _cells(table), title=title).markdown()


def table_latex(table: pd.DataFrame, caption: str = "Mean performance metric values (standard deviation in brackets).") -> str:
    return Table(["", *table.columns], _cells(table), caption=caption,
                 latex_header=["", *[_header(c, True) for c in table.columns]]).latex()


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


PAIRED_COLUMNS = ["controller", "reference", "metric", "pairs", "better", "worse", "tied", "mean_diff", "ci_low",
                  "ci_high", "median_diff", "rank_biserial", "p_value", "p_holm", "verdict"]


def paired_tests(metrics: pd.DataFrame, reference: str = REFERENCE, alpha: float = ALPHA) -> pd.DataFrame:
    """Every controller against ``reference`` on the same movements (paired by ``movement``).

    Per metric: the pairs, how many movements the controller is better / worse / tied on (in
    the metric's direction), the mean paired difference (controller - reference) with its 95 %
    t-interval, the median difference, the rank-biserial correlation (+1: better everywhere),
    the two-sided Wilcoxon signed-rank p-value and its Holm adjustment over the six metrics; the
    verdict is "better" or "worse" where the adjusted p is below ``alpha``. Collisions are a
    binary endpoint: exact McNemar (better = fewer collisions), not in the Holm family.
    """
    order = controller_order(set(metrics.controller.astype(str)))
    if reference not in order:
        raise ValueError(f"the reference controller '{reference}' has no rows (controllers: {', '.join(order)})")
    ref = metrics[metrics.controller == reference]
    rows: list[dict[str, object]] = []
    for c in (c for c in order if c != reference):
        joined = metrics[metrics.controller == c].merge(ref, on="movement", how="inner", suffixes=("", "_ref"))
        family: list[dict[str, object]] = []
        for m in METRICS:
            diff = (joined[m] - joined[f"{m}_ref"]).to_numpy(float)
            better_by = diff if REGISTRY[m].higher_is_better else -diff
            p, r = _signed_rank(better_by)
            n = len(diff)
            half = (float(stats.t.ppf(0.975, n - 1) * diff.std(ddof=1) / math.sqrt(n)) if n > 1 else math.nan)
            family.append({"controller": c, "reference": reference, "metric": m, "pairs": n,
                           "better": int(np.sum(better_by > 0)), "worse": int(np.sum(better_by < 0)),
                           "tied": int(np.sum(better_by == 0)), "mean_diff": float(diff.mean()) if n else math.nan,
                           "ci_low": float(diff.mean()) - half if n else math.nan,
                           "ci_high": float(diff.mean()) + half if n else math.nan,
                           "median_diff": float(np.median(diff)) if n else math.nan, "rank_biserial": r,
                           "p_value": p})
        for row, p_adj in zip(family, holm([float(f["p_value"]) for f in family]), strict=True):  # type: ignore[arg-type]
            row["p_holm"] = p_adj
            row["verdict"] = ("better" if float(row["rank_biserial"]) > 0 else "worse") if p_adj < alpha else ""  # type: ignore[arg-type]
        rows += family
        hit, hit_ref = joined["collided"].to_numpy(bool), joined["collided_ref"].to_numpy(bool)
        p, only_ref, only_ctrl = _mcnemar(hit, hit_ref)
        rows.append({"controller": c, "reference": reference, "metric": "collided", "pairs": len(hit),
                     "better": only_ref, "worse": only_ctrl, "tied": len(hit) - only_ref - only_ctrl,
                     "mean_diff": float(hit.mean() - hit_ref.mean()) if len(hit) else math.nan,
                     "ci_low": math.nan, "ci_high": math.nan, "median_diff": math.nan, "rank_biserial": math.nan,
                     "p_value": p, "p_holm": math.nan,
                     "verdict": ("better" if only_ref > only_ctrl else "worse") if p < alpha else ""})
    return pd.DataFrame(rows, columns=PAIRED_COLUMNS)


def _paired_table(paired: pd.DataFrame, title: str) -> Table:
    table = Table(["controller vs reference", "metric", "pairs", "better / worse / tied", "mean diff [95 % CI]",
                   "median diff", "rank-biserial", "p (Wilcoxon / McNemar)", "p (Holm)", "verdict"], title=title,
                  caption="Paired comparisons: Wilcoxon signed-rank, two-sided, Holm-adjusted over the six metrics; "
                          "collisions by exact McNemar.")
    for _, r in paired.iterrows():
        metric = REGISTRY.get(str(r.metric))
        unit = f" [{metric.unit}]" if metric else ""
        ci = "" if math.isnan(r.ci_low) else f" [{number(r.ci_low)}, {number(r.ci_high)}]"
        table.add(f"{_label(str(r.controller))} vs {_label(str(r.reference))}", f"{r.metric}{unit}", int(r.pairs),
                  f"{int(r.better)} / {int(r.worse)} / {int(r.tied)}", f"{number(r.mean_diff)}{ci}",
                  number(r.median_diff), "" if math.isnan(r.rank_biserial) else f"{r.rank_biserial:+.2f}",
                  number(r.p_value), number(r.p_holm), r.verdict if isinstance(r.verdict, str) else "")
    return table


def paired_markdown(paired: pd.DataFrame, title: str = "Paired comparisons (primary)") -> str:
    return _paired_table(paired, title).markdown()


def paired_latex(paired: pd.DataFrame, title: str = "Paired comparisons (primary)") -> str:
    return _paired_table(paired, title).latex()
