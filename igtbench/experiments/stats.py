"""Table III: mean (sd) per metric and controller, and one-tailed two-sample t-tests.

Each test asks whether the predictive ("new") controller is better than the baseline in the
direction of design.md section 6: lower d_ob, f_ps, f_vs, f_vt, t_c; higher t_ob. Welch's
unequal-variance test is used (the baseline's t_ob is often constantly 0, so the variances differ).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy import stats

from igtbench.experiments.metrics import HIGHER_IS_BETTER, METRICS

ALPHA = 0.05
LABELS = {"baseline": "Base", "predictive": "New"}
UNITS = {"d_ob_m": "m", "t_ob_pct": "%", "f_ps_rad": "rad", "f_vs_rad_s2": "rad/s^2", "f_vt_rad_s": "rad/s", "t_c_ms": "ms"}
LATEX_UNITS = {**UNITS, "t_ob_pct": r"\%", "f_vs_rad_s2": r"rad/s$^2$"}
SYMBOLS = {"d_ob_m": "d_ob", "t_ob_pct": "t_ob", "f_ps_rad": "f_ps", "f_vs_rad_s2": "f_vs", "f_vt_rad_s": "f_vt", "t_c_ms": "t_c"}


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


def table_iii(metrics: pd.DataFrame, alpha: float = ALPHA) -> pd.DataFrame:
    """Rows: t-test (0/1), p-value, then mean and sd per controller; a collisions column."""
    base = metrics[metrics.controller == "baseline"]
    new = metrics[metrics.controller == "predictive"]
    rows: dict[str, dict[str, float]] = {"t-test": {}, "p-value": {}}
    for ctrl, frame in (("baseline", base), ("predictive", new)):
        rows[f"{LABELS[ctrl]} mean"] = {}
        rows[f"{LABELS[ctrl]} sd"] = {}
    for m in METRICS:
        p = one_tailed_test(new[m].to_numpy(), base[m].to_numpy(), m)
        rows["p-value"][m] = p
        rows["t-test"][m] = float(p < alpha) if not math.isnan(p) else math.nan
        for ctrl, frame in (("baseline", base), ("predictive", new)):
            rows[f"{LABELS[ctrl]} mean"][m] = float(frame[m].mean())
            rows[f"{LABELS[ctrl]} sd"][m] = float(frame[m].std(ddof=1)) if len(frame) > 1 else math.nan
    table = pd.DataFrame(rows).T[list(METRICS)]
    table["collisions"] = [
        math.nan, math.nan,
        float(base.collided.sum()), math.nan, float(new.collided.sum()), math.nan,
    ]
    if "point_switches" in metrics.columns:  # the precondition of the paper's effect, per movement
        table["point_switches"] = [
            math.nan, math.nan, float(base.point_switches.mean()), _sd(base.point_switches),
            float(new.point_switches.mean()), _sd(new.point_switches),
        ]
    table["movements"] = [math.nan, math.nan, float(len(base)), math.nan, float(len(new)), math.nan]
    return table


def _sd(values: pd.Series) -> float:
    return float(values.std(ddof=1)) if len(values) > 1 else math.nan


def _fmt(v: float, row: str, col: str | None = None) -> str:
    if isinstance(v, float) and math.isnan(v):
        return ""
    if row == "t-test" or col in ("collisions", "movements"):
        return str(int(v))
    if v == 0.0:
        return "0"
    return f"{v:.2g}" if abs(v) >= 1e-2 and abs(v) < 1e3 else f"{v:.2e}"


def table_markdown(table: pd.DataFrame, title: str = "Table III (simulation)") -> str:
    cols = list(table.columns)
    head = ["", *[f"{SYMBOLS.get(c, c)} [{UNITS[c]}]" if c in UNITS else c for c in cols]]
    lines = [f"**{title}**", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row, values in table.iterrows():
        cells = []
        for c in cols:
            txt = _fmt(values[c], row, c)
            cells.append(f"({txt})" if row.endswith("sd") and txt else txt)
        lines.append(f"| {row} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def table_latex(table: pd.DataFrame, caption: str = "Mean performance metric values (standard deviation in brackets).") -> str:
    cols = list(table.columns)
    head = " & ".join(["", *[f"${SYMBOLS.get(c, c).replace('_', '_{')}}}$ [{LATEX_UNITS[c]}]" if c in UNITS else c for c in cols]])
    lines = [
        "\\begin{table}[htbp]", f"\\caption{{{caption}}}", "\\centering",
        "\\begin{tabular}{l|" + "l" * len(cols) + "}", head + " \\\\ \\hline",
    ]
    for row, values in table.iterrows():
        cells = []
        for c in cols:
            s = _fmt(values[c], row, c)
            cells.append(f"({s})" if row.endswith("sd") and s else s)
        lines.append(" & ".join([row, *cells]) + " \\\\")
    lines += ["\\end{tabular}", "\\end{table}"]
    return "\n".join(lines) + "\n"
