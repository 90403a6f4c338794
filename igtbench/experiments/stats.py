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
