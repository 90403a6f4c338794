"""Table III statistics: one-tailed Welch tests in the design direction, the table and its text forms."""

from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from igtbench.experiments.metrics import METRICS, higher_is_better
from igtbench.experiments.stats import (
    clopper_pearson,
    one_tailed_test,
    rate_text,
    table_iii,
    table_latex,
    table_markdown,
)

HIGHER_IS_BETTER = higher_is_better()
LOWER = [m for m in METRICS if m not in HIGHER_IS_BETTER]
ROWS = ["t-test", "p-value", "Base mean", "Base sd", "New mean", "New sd"]


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


# --------------------------------------------------------------------------- one_tailed_test


@pytest.mark.parametrize("metric", LOWER)
def test_lower_is_better_direction(rng, metric):
    base = rng.normal(1.0, 0.1, 30)
    lower = rng.normal(0.8, 0.1, 30)
    higher = rng.normal(1.2, 0.1, 30)
    assert one_tailed_test(lower, base, metric) < 0.05
    assert one_tailed_test(higher, base, metric) > 0.95


def test_t_ob_higher_is_better_direction(rng):
    assert HIGHER_IS_BETTER == {"t_ob_pct"}
    base = rng.normal(5.0, 1.0, 30)
    higher = rng.normal(8.0, 1.0, 30)
    lower = rng.normal(2.0, 1.0, 30)
    assert one_tailed_test(higher, base, "t_ob_pct") < 0.05
    assert one_tailed_test(lower, base, "t_ob_pct") > 0.95


@pytest.mark.parametrize("shift", [-0.3, -0.05, 0.0, 0.05, 0.3])
@pytest.mark.parametrize("metric", METRICS)
def test_matches_scipy_welch(metric, shift):
    r = np.random.default_rng(7)
    base = r.normal(1.0, 0.2, 25)
    new = r.normal(1.0 + shift, 0.5, 40)  # unequal sizes and variances
    alternative = "greater" if metric in HIGHER_IS_BETTER else "less"
    expected = sps.ttest_ind(new, base, equal_var=False, alternative=alternative).pvalue
    assert one_tailed_test(new, base, metric) == pytest.approx(expected, rel=1e-12, abs=1e-300)
    # The two directions are complementary.
    other = "d_ob_m" if metric in HIGHER_IS_BETTER else "t_ob_pct"
    assert one_tailed_test(new, base, metric) + one_tailed_test(new, base, other) == pytest.approx(1.0, abs=1e-12)


def test_accepts_lists_and_ints():
    new, base = [1, 2, 3, 4], [5, 6, 7, 9]
    expected = sps.ttest_ind(np.array(new, float), np.array(base, float), equal_var=False, alternative="less").pvalue
    assert one_tailed_test(new, base, "f_vt_rad_s") == pytest.approx(expected, rel=1e-12)


def test_constant_samples():
    z, one = np.zeros(10), np.ones(10)
    # Both constant: the difference is certain (p = 0) or absent (p = 1).
    assert one_tailed_test(z, one, "d_ob_m") == 0.0  # new lower: better
    assert one_tailed_test(one, z, "d_ob_m") == 1.0
    assert one_tailed_test(one, z, "t_ob_pct") == 0.0  # new higher: better
    assert one_tailed_test(z, one, "t_ob_pct") == 1.0
    assert one_tailed_test(z, z, "d_ob_m") == 1.0  # equal: not better
    assert one_tailed_test(z, z, "t_ob_pct") == 1.0


def test_one_constant_sample_uses_welch(rng):
    # The baseline's t_ob is typically constantly 0; Welch's test is still defined.
    base = np.zeros(30)
    new = np.abs(rng.normal(3.0, 1.0, 30))
    p = one_tailed_test(new, base, "t_ob_pct")
    expected = sps.ttest_ind(new, base, equal_var=False, alternative="greater").pvalue
    assert math.isfinite(p) and p < 0.05
    assert p == pytest.approx(expected, rel=1e-12, abs=1e-300)


def test_too_few_samples_is_nan():
    assert math.isnan(one_tailed_test([1.0], [1.0, 2.0], "d_ob_m"))
    assert math.isnan(one_tailed_test([1.0, 2.0], [], "d_ob_m"))


# --------------------------------------------------------------------------- table_iii

N_RUNS = 30
# (base mean, base sd, new mean, new sd) per metric, and the expected 0/1 test outcome.
DESIGN = {
    "d_ob_m": ((0.12, 0.01, 0.06, 0.01), 1),  # new lower: better
    "t_ob_pct": ((0.0, 0.0, 5.0, 1.0), 1),  # new higher: better (baseline constant 0)
    "f_ps_rad": ((1.0e-3, 1.0e-4, 0.5e-3, 1.0e-4), 1),
    "f_vs_rad_s2": ((0.07, 0.01, 0.10, 0.01), 0),  # new higher: worse
    "f_vt_rad_s": ((0.12, 0.02, 0.20, 0.02), 0),  # new worse
    "t_c_ms": ((5.0, 1.0, 12.0, 2.0), 0),  # new slower
}
# Any other metric: the new controller clearly worse in the metric's direction.
DESIGN |= {m: ((1.0, 0.1, 0.0 if m in HIGHER_IS_BETTER else 2.0, 0.1), 0) for m in METRICS if m not in DESIGN}


@pytest.fixture(scope="module")
def frame() -> pd.DataFrame:
    r = np.random.default_rng(2024)
    parts = []
    for ctrl, n_coll in (("baseline", 3), ("predictive", 1)):
        data = {"controller": [ctrl] * N_RUNS, "movement": np.arange(N_RUNS)}
        for m, ((bm, bs, nm, ns), _) in DESIGN.items():
            mu, sd = (bm, bs) if ctrl == "baseline" else (nm, ns)
            data[m] = r.normal(mu, sd, N_RUNS) if sd > 0 else np.full(N_RUNS, mu)
        collided = np.zeros(N_RUNS, dtype=bool)
        collided[r.choice(N_RUNS, n_coll, replace=False)] = True
        data["collided"] = collided
        data["qp_failures"] = np.zeros(N_RUNS, dtype=int)
        data["min_distance_m"] = np.where(collided, -0.001, data["d_ob_m"])
        parts.append(pd.DataFrame(data))
    # Interleave the controllers so the table cannot rely on row order.
    return pd.concat(parts).sample(frac=1.0, random_state=3).reset_index(drop=True)


def test_table_shape(frame):
    t = table_iii(frame)
    assert list(t.index) == ROWS
    assert list(t.columns) == [*METRICS, "collisions", "movements"]


def test_table_t_test_row(frame):
    t = table_iii(frame)
    assert t.loc["t-test", list(METRICS)].tolist() == [float(DESIGN[m][1]) for m in METRICS]


def test_table_p_values(frame):
    t = table_iii(frame)
    base = frame[frame.controller == "baseline"]
    new = frame[frame.controller == "predictive"]
    for m in METRICS:
        alt = "greater" if m in HIGHER_IS_BETTER else "less"
        p = sps.ttest_ind(new[m], base[m], equal_var=False, alternative=alt).pvalue
        assert t.loc["p-value", m] == pytest.approx(p, rel=1e-12, abs=1e-300)
        assert t.loc["t-test", m] == float(p < 0.05)


def test_table_means_and_sds_match_pandas(frame):
    t = table_iii(frame)
    g = frame.groupby("controller")[list(METRICS)]
    mean, sd = g.mean(), g.std(ddof=1)
    for ctrl, label in (("baseline", "Base"), ("predictive", "New")):
        for m in METRICS:
            assert t.loc[f"{label} mean", m] == pytest.approx(mean.loc[ctrl, m], rel=1e-12, abs=1e-15)
            assert t.loc[f"{label} sd", m] == pytest.approx(sd.loc[ctrl, m], rel=1e-12, abs=1e-15)
    assert t.loc["Base sd", "t_ob_pct"] == 0.0
    assert t.loc["Base mean", "t_ob_pct"] == 0.0


def test_table_collisions_and_counts(frame):
    t = table_iii(frame)
    assert t.loc["Base mean", "collisions"] == 3.0
    assert t.loc["New mean", "collisions"] == 1.0
    assert t.loc["Base mean", "movements"] == N_RUNS
    assert t.loc["New mean", "movements"] == N_RUNS
    for row in ("t-test", "p-value", "Base sd", "New sd"):
        assert math.isnan(t.loc[row, "collisions"]) and math.isnan(t.loc[row, "movements"])


def test_table_alpha(frame):
    # With alpha tiny nothing passes except the constant-baseline t_ob case (p about 1e-20 here).
    t = table_iii(frame, alpha=1e-300)
    assert t.loc["t-test", list(METRICS)].sum() <= 1.0


def test_table_single_run_per_controller_has_nan_sd():
    one = pd.DataFrame({
        "controller": ["baseline", "predictive"], "movement": [0, 0],
        **{m: [1.0, 2.0] for m in METRICS},
        "collided": [False, True], "qp_failures": [0, 0], "min_distance_m": [0.1, -0.1],
    })
    t = table_iii(one)
    assert all(math.isnan(v) for v in t.loc["p-value", list(METRICS)])
    assert all(math.isnan(v) for v in t.loc["t-test", list(METRICS)])
    assert all(math.isnan(v) for v in t.loc["Base sd", list(METRICS)])
    assert t.loc["New mean", "collisions"] == 1.0
    table_markdown(t)  # NaN cells render as empty, without error
    table_latex(t)


# --------------------------------------------------------------------------- text forms


def _md_rows(text: str) -> dict[str, list[str]]:
    rows = {}
    for line in text.splitlines():
        if line.startswith("| ") and not line.startswith("|---"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            rows[cells[0]] = cells[1:]
    return rows


def test_markdown(frame):
    t = table_iii(frame)
    md = table_markdown(t, title="My title")
    assert "**My title**" in md
    rows = _md_rows(md)
    for label in ROWS:
        assert label in rows, label
    for sym in ("d_ob", "t_ob", "f_ps", "f_vs", "f_vt", "t_c"):
        assert sym in md
    header = rows[""]
    assert len(header) == len(t.columns)
    assert all(len(cells) == len(t.columns) for cells in rows.values())
    assert rows["t-test"][: len(METRICS)] == [str(DESIGN[m][1]) for m in METRICS]
    # sd cells in brackets, means not
    assert all(c.startswith("(") and c.endswith(")") for c in rows["Base sd"][: len(METRICS)])
    assert not any(c.startswith("(") for c in rows["Base mean"])
    # Collisions with their exact 95 % interval (Clopper-Pearson).
    assert rows["Base mean"][len(METRICS)] == rate_text(3, N_RUNS) and rate_text(3, N_RUNS).startswith("3/")
    assert rows["New mean"][len(METRICS)] == rate_text(1, N_RUNS)
    assert rows["Base mean"][len(METRICS) + 1] == str(N_RUNS)  # movements


def test_latex(frame):
    t = table_iii(frame)
    tex = table_latex(t, caption="My caption")
    assert "\\begin{table}" in tex and "\\end{table}" in tex
    assert "\\begin{tabular}" in tex and "\\end{tabular}" in tex
    assert "\\caption{My caption}" in tex
    assert "$d_{ob}$" in tex and "$t_{c}$" in tex
    body = [ln for ln in tex.splitlines() if ln.endswith("\\\\") or ln.endswith("\\hline")]
    labels = [ln.split(" & ")[0] for ln in body[1:]]
    assert labels == ROWS
    for ln in body:
        assert ln.count(" & ") == len(t.columns)
    tline = next(ln for ln in body if ln.startswith("t-test"))
    assert tline.split(" & ")[1 : 1 + len(METRICS)] == [str(DESIGN[m][1]) for m in METRICS]


def test_latex_has_no_unescaped_specials(frame):
    tex = table_latex(table_iii(frame))
    assert re.search(r"(?<!\\)%", tex) is None
    outside_math = re.sub(r"\$[^$]*\$", "", tex)
    assert "^" not in outside_math


def test_markdown_counts_are_integers():
    n = 150
    big = pd.DataFrame({
        "controller": ["baseline"] * n + ["predictive"] * n, "movement": list(range(n)) * 2,
        **{m: np.linspace(1.0, 2.0, 2 * n) for m in METRICS},
        "collided": [True] * n + [False] * n, "qp_failures": 0, "min_distance_m": 0.1,
    })
    rows = _md_rows(table_markdown(table_iii(big)))
    assert rows["Base mean"][len(METRICS)] == f"{n}/{n} [97.6-100.0 %]"  # collisions, with their interval
    assert rows["Base mean"][len(METRICS) + 1] == str(n)  # movements


# --------------------------------------------------------------------------- paired tests


def _paired_frame(n: int, shift: dict[str, float], collided_ref: int = 0, collided_new: int = 0,
                  seed: int = 3) -> pd.DataFrame:
    """Baseline and predictive on the same n movements; the predictive's metrics shifted by ``shift``."""
    from igtbench.experiments.metrics import METRICS

    rng = np.random.default_rng(seed)
    rows = []
    for m in range(n):
        base = {k: 1.0 + rng.random() for k in METRICS}
        rows.append({"controller": "baseline", "movement": m, **base, "collided": m < collided_ref})
        rows.append({"controller": "predictive", "movement": m, **{k: v + shift.get(k, 0.0) for k, v in base.items()},
                     "collided": m < collided_new})
    frame = pd.DataFrame(rows)
    return frame.sample(frac=1.0, random_state=1)  # the pairing must not depend on the row order


def test_holm_known_values():
    from igtbench.experiments.stats import holm

    assert holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    assert holm([0.5, 0.01]) == pytest.approx([0.5, 0.02])
    adjusted = holm([0.2, float("nan"), 0.01])
    assert adjusted[0] == pytest.approx(0.2) and math.isnan(adjusted[1]) and adjusted[2] == pytest.approx(0.02)


def test_paired_constant_shift_is_better_in_every_pair():
    """d_ob lower by 1 cm in each of 10 pairs: better 10/0/0, mean diff exactly -0.01 with a
    degenerate CI, rank-biserial +1, and the exact two-sided signed-rank p = 2 / 2^10."""
    from igtbench.experiments.stats import paired_tests

    paired = paired_tests(_paired_frame(10, {"d_ob_m": -0.01})).set_index("metric")
    r = paired.loc["d_ob_m"]
    assert (r.pairs, r.better, r.worse, r.tied) == (10, 10, 0, 0)
    assert r.mean_diff == pytest.approx(-0.01) and r.ci_low == pytest.approx(-0.01) and r.ci_high == pytest.approx(-0.01)
    assert r.rank_biserial == pytest.approx(1.0)
    assert r.p_value == pytest.approx(2 / 2 ** 10)
    # Holm over the metrics: the others are tied everywhere (p = 1), so d_ob's p is multiplied by their number.
    assert r.p_holm == pytest.approx(len(METRICS) * 2 / 2 ** 10) and r.verdict == "better"
    tied = paired.loc["f_vt_rad_s"]
    assert (tied.tied, tied.p_value, tied.verdict) == (10, 1.0, "")


def test_paired_direction_follows_the_metric():
    """t_ob is better higher: a higher t_ob counts as better; a higher f_vs as worse."""
    from igtbench.experiments.stats import paired_tests

    paired = paired_tests(_paired_frame(12, {"t_ob_pct": 5.0, "f_vs_rad_s2": 0.2})).set_index("metric")
    assert paired.loc["t_ob_pct", "better"] == 12 and paired.loc["t_ob_pct", "verdict"] == "better"
    assert paired.loc["f_vs_rad_s2", "worse"] == 12 and paired.loc["f_vs_rad_s2", "verdict"] == "worse"
    assert paired.loc["f_vs_rad_s2", "rank_biserial"] == pytest.approx(-1.0)


def test_paired_ci_covers_a_noisy_true_shift():
    """The 95 % interval of the mean paired difference covers the true shift in about 95 % of
    repeated noisy experiments (200 of them, fixed seeds), and the shift is called worse."""
    from igtbench.experiments.stats import paired_tests

    frame = _paired_frame(30, {})
    new = (frame.controller == "predictive").to_numpy()
    covered, worse = 0, 0
    for seed in range(200):
        noisy = frame.copy()
        noise = 0.05 + 0.02 * np.random.default_rng(seed).standard_normal(int(new.sum()))
        noisy.loc[new, "f_ps_rad"] = noisy.loc[new, "f_ps_rad"] + noise
        r = paired_tests(noisy).set_index("metric").loc["f_ps_rad"]
        covered += r.ci_low < 0.05 < r.ci_high
        worse += r.verdict == "worse"
    assert 0.90 <= covered / 200 <= 0.99
    assert worse == 200


def test_mcnemar_on_collisions():
    """5 movements collide with the baseline only, none with the predictive only: exact McNemar
    p = 2 * 0.5^5; the collided row counts the discordant pairs."""
    from igtbench.experiments.stats import paired_tests

    r = paired_tests(_paired_frame(20, {}, collided_ref=5)).set_index("metric").loc["collided"]
    assert (r.better, r.worse, r.tied) == (5, 0, 15)
    assert r.p_value == pytest.approx(2 * 0.5 ** 5)
    assert r.verdict == ""  # 0.0625 is not below 0.05
    r = paired_tests(_paired_frame(20, {}, collided_ref=8)).set_index("metric").loc["collided"]
    assert r.p_value == pytest.approx(2 * 0.5 ** 8) and r.verdict == "better"


def test_unpaired_rows_are_left_out():
    from igtbench.experiments.stats import paired_tests

    frame = _paired_frame(10, {"d_ob_m": -0.01})
    frame = frame[~((frame.controller == "predictive") & (frame.movement == 3))]
    assert paired_tests(frame).set_index("metric").loc["d_ob_m", "pairs"] == 9


def test_rounding_level_differences_are_ties():
    """Two controllers that solve the same QP differ in the last bits: tied, not better."""
    from igtbench.experiments.stats import paired_difference

    ref = np.array([0.1, 0.2, 0.3, 1e-17])
    r = paired_difference(ref * (1 + 1e-15), ref, higher_is_better=False)
    assert (r["better"], r["worse"], r["tied"], r["p_value"]) == (0, 0, 4, 1.0)


# --------------------------------------------------------------------------- rates


def test_clopper_pearson_known_values():
    # 0 of 60: the upper bound is 1 - 0.025^(1/60) = 0.0596 (the "3/n" rule's 0.05 is the one-sided
    # 95 % bound); n of n mirrors it.
    low, high = clopper_pearson(0, 60)
    assert low == 0.0 and high == pytest.approx(1 - 0.025 ** (1 / 60), rel=1e-12) and round(high, 4) == 0.0596
    assert clopper_pearson(60, 60) == (pytest.approx(0.025 ** (1 / 60), rel=1e-12), 1.0)
    for k, n in ((0, 60), (3, 60), (1, 24), (57, 200), (99, 200), (12, 12)):
        ref = sps.binomtest(k, n).proportion_ci(0.95, method="exact")
        assert clopper_pearson(k, n) == (pytest.approx(ref.low, abs=1e-12), pytest.approx(ref.high, abs=1e-12))
        # The exact interval: at its ends the binomial tail is alpha / 2.
        lo, hi = clopper_pearson(k, n)
        if k > 0:
            assert sps.binom.sf(k - 1, n, lo) == pytest.approx(0.025, rel=1e-8)
        if k < n:
            assert sps.binom.cdf(k, n, hi) == pytest.approx(0.025, rel=1e-8)
    assert rate_text(0, 60) == "0/60 [0.0-6.0 %]"
    assert rate_text(3, 60) == "3/60 [1.0-13.9 %]"
    with pytest.raises(ValueError):
        clopper_pearson(5, 4)


def _safety_frame() -> pd.DataFrame:
    """12 paired movements, both margins 5 mm. In movements 0-3 the predictive controller goes 4 cm
    into the obstacle where the baseline stops 1 mm short of its margin; elsewhere both keep 2 cm."""
    rows = []
    for m in range(12):
        deep = m < 4
        for c in ("baseline", "predictive"):
            d = -0.04 if deep and c == "predictive" else (0.006 if deep else 0.02)
            rows.append({"controller": c, "movement": m, **{k: 1.0 for k in METRICS}, "d_ob_m": d,
                         "min_distance_m": d, "collided": d < 0.0, "d_lb_m": 0.005, "clearance_m": max(d, 0.0),
                         "collision_depth_m": max(-d, 0.0), "contact_time_s": 0.5 if d < 0 else 0.0,
                         "contact_exit_s": 0.5 if d < 0 else 0.0, "ended_in_contact": False, "qp_recoveries": 0})
    return pd.DataFrame(rows)


def test_safety_rows_never_reward_penetration():
    from igtbench.experiments.stats import paired_tests

    paired = paired_tests(_safety_frame()).set_index("metric")
    assert paired.loc["d_ob_m"].better == 4  # the paper's d_ob: the collisions look "closer"
    clean = paired.loc["d_ob_unbreached_m"]
    assert clean.pairs == 8 and clean.better == clean.worse == 0  # the breached pairs are left out
    depth = paired.loc["collision_depth_m"]
    assert (depth.better, depth.worse) == (0, 4)
    breach = paired.loc["breach"]
    assert (breach.better, breach.worse, breach.p_value) == (0, 4, pytest.approx(2 * 0.5 ** 4))
    # The six metrics keep their own Holm family: the safety rows are adjusted among themselves.
    assert paired.loc["collision_depth_m"].p_holm >= paired.loc["collision_depth_m"].p_value


def test_safety_summary_rates_with_intervals():
    from igtbench.experiments.stats import safety_markdown, safety_summary

    s = safety_summary(_safety_frame()).set_index("controller")
    new, base = s.loc["predictive"], s.loc["baseline"]
    assert (new.collisions, new.breaches, base.collisions, base.breaches) == (4, 4, 0, 0)
    assert (new.collision_ci_low, new.collision_ci_high) == clopper_pearson(4, 12)
    assert base.collision_ci_high == pytest.approx(1 - 0.025 ** (1 / 12))
    assert new.depth_median_m == pytest.approx(0.04) and new.depth_max_m == pytest.approx(0.04)
    md = safety_markdown(s.reset_index())
    assert "0/12 [0.0-26.5 %]" in md and "4/12 [9.9-65.1 %]" in md
