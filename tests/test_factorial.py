"""The paired factorial's analysis on constructed runs with known answers: cells, the reference,
McNemar on collisions and breaches, Holm per endpoint over all cells, and the report files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.stats import beta

from igtbench.experiments.factorial import BREACH_TOL_M, factorial_tests, with_endpoints, write_factorial_report
from igtbench.experiments.metrics import METRICS


def _runs(n_movements: int = 12) -> pd.DataFrame:
    """Two scenes x two N x one margin; variants ref and new. In scene 'a' at N = 4 the reference
    collides in 8 movements and breaches its 1 cm margin in 10, the new variant in none; every
    other cell is identical between the two."""
    rng = np.random.default_rng(0)
    rows = []
    for scene in ("a", "b"):
        for n in (4, 16):
            for m in range(n_movements):
                base = {k: 1.0 + rng.random() for k in METRICS}
                for variant in ("ref", "new"):
                    hit = scene == "a" and n == 4 and variant == "ref"
                    min_d = -0.01 if hit and m < 8 else (0.005 if hit and m < 10 else 0.02)
                    rows.append({"scene": scene, "variant": variant, "N": n, "eps_ub_m": 0.01, "movement": m,
                                 "d_lb_m": 0.01, **base, "collided": min_d < 0.0, "min_distance_m": min_d,
                                 "qp_failures": 0, "qp_fallbacks": 0, "point_switches": 1,
                                 "qp_failure_episodes": 2 if hit else 0, "pe_half_cm": 0.0})
    return pd.DataFrame(rows)


def test_endpoints():
    runs = with_endpoints(_runs())
    hit = runs[(runs.scene == "a") & (runs.N == 4) & (runs.variant == "ref")]
    assert hit.breach.sum() == 10 and hit.collided.sum() == 8
    assert hit.breach_depth_m.max() == pytest.approx(0.02)
    edge = runs.assign(min_distance_m=0.01 - BREACH_TOL_M / 2)
    assert not with_endpoints(edge).breach.any()  # within the tolerance: no breach


def test_mcnemar_and_holm_over_cells():
    tests = factorial_tests(_runs(), "ref").set_index(["scene", "N", "endpoint"])
    coll = tests.loc[("a", 4, "collided")]
    assert (coll.better, coll.worse, coll.tied) == (8, 0, 4)
    assert coll.p_value == pytest.approx(2 * 0.5 ** 8)
    # Four cells in the collided family: three with p = 1, so Holm multiplies by 4.
    assert coll.p_holm == pytest.approx(4 * 2 * 0.5 ** 8) and coll.verdict == "better"
    breach = tests.loc[("a", 4, "breach")]
    assert (breach.better, breach.p_value) == (10, pytest.approx(2 * 0.5 ** 10))
    assert breach.verdict == "better"
    for cell in (("a", 16), ("b", 4), ("b", 16)):
        row = tests.loc[(*cell, "collided")]
        assert (row.better, row.worse, row.p_value, row.verdict) == (0, 0, 1.0, "")
    assert ("a", 4, "min_distance_m") not in tests.index  # the closest approach is tested once, as d_ob
    depth = tests.loc[("a", 4, "breach_depth_m")]
    assert depth.better == 10 and depth.verdict == "better"  # the new variant never breaches
    episodes = tests.loc[("a", 4, "qp_failure_episodes")]
    assert episodes.better == 12 and episodes.median_diff == pytest.approx(-2.0)


def test_a_cell_without_the_reference_is_named(caplog):
    runs = _runs()
    runs = runs[~((runs.scene == "b") & (runs.N == 16) & (runs.variant == "ref"))]
    tests = factorial_tests(runs, "ref")
    assert not ((tests.scene == "b") & (tests.N == 16)).any()
    assert "cell {'scene': 'b', 'N': 16, 'eps_ub_m': 0.01} has no run of the variant 'ref' that 'new' is tested against" \
        in caplog.text


def test_a_variant_is_tested_against_its_versus():
    """``versus`` pairs a variant with another than the reference: the brake policy of the new
    controller against the new controller itself (here: identical runs, so every pair ties)."""
    runs = _runs()
    brake = runs[runs.variant == "new"].assign(variant="new_brake")
    tests = factorial_tests(pd.concat([runs, brake], ignore_index=True), "ref", {"new_brake": "new"})
    own = tests[tests.variant == "new_brake"]
    assert set(own.reference) == {"new"} and set(tests[tests.variant == "new"].reference) == {"ref"}
    d_ob = own[own.endpoint == "d_ob_m"]
    assert (d_ob.tied == d_ob.pairs).all() and (d_ob.better == 0).all()


def test_report_files(tmp_path: Path):
    write_factorial_report(tmp_path, _runs(), "ref")
    text = (tmp_path / "factorial.md").read_text()
    # 0 of 12: the exact 95 % interval reaches 1 - 0.025^(1/12) = 26 %.
    assert "| a | 4 | 0.01 | new vs ref | 0 [0-26 %] : 8 (p 0.031)* | 0 [0-26 %] : 10 (p 7.81e-03)* |" in text
    assert (tmp_path / "factorial_collided.png").stat().st_size > 0
    # Per comparison: 2 binary endpoints, the six metrics, breach depth, QP-failure episodes and
    # d_ob on the unbreached pairs (the constructed runs have no safety endpoints recorded).
    assert len(pd.read_csv(tmp_path / "factorial.csv")) == 4 * (2 + len(METRICS) + 2 + 1)
    rates = pd.read_csv(tmp_path / "factorial_rates.csv").set_index(["scene", "N", "variant"])
    hit = rates.loc[("a", 4, "ref")]
    assert (hit.collisions, hit.breaches, hit.movements) == (8, 10, 12)
    lo, hi = beta.ppf(0.025, 8, 5), beta.ppf(0.975, 9, 4)
    assert (hit.collision_ci_low, hit.collision_ci_high) == (pytest.approx(lo, rel=1e-5), pytest.approx(hi, rel=1e-5))
    assert hit.depth_median_m == pytest.approx(0.01) and hit.depth_max_m == pytest.approx(0.01)
    assert "8/12 [34.9-90.1 %]" in (tmp_path / "factorial_rates.md").read_text()


def test_a_deeper_collision_never_scores_closer():
    """d_ob (the paper's) calls a run that goes deeper into the obstacle "closer, less
    conservative": here the new variant collides 5 cm deep where the reference stops 1 mm short,
    and d_ob scores it better in every one of those pairs. d_ob on the unbreached pairs leaves
    them out, and the collision depth scores them worse."""
    runs = _runs()
    deeper = (runs.scene == "b") & (runs.N == 4) & (runs.movement < 6)
    runs.loc[deeper & (runs.variant == "new"), ["min_distance_m", "d_ob_m", "collided"]] = [-0.05, -0.05, True]
    runs.loc[deeper & (runs.variant == "ref"), ["min_distance_m", "d_ob_m"]] = [0.011, 0.011]
    runs["collision_depth_m"] = (-runs.min_distance_m).clip(lower=0.0)
    for e in ("contact_time_s", "contact_exit_s"):
        runs[e] = 0.0
    tests = factorial_tests(runs, "ref").set_index(["scene", "N", "endpoint"])
    assert tests.loc[("b", 4, "d_ob_m")].better >= 6  # the paper's d_ob rewards the penetration
    clean = tests.loc[("b", 4, "d_ob_unbreached_m")]
    assert clean.pairs == 6 and clean.better == 0  # the 6 breached pairs are not scored
    depth = tests.loc[("b", 4, "collision_depth_m")]
    assert (depth.worse, depth.better) == (6, 0)


def test_the_shipped_factorial_runs_the_failure_policy_on_its_slice_only():
    """experiments/factorial.yaml: every point model in every cell, the hold_plan variants at N = 16
    only, the same movements everywhere (the paper scene's calibrated ones), no margin above a
    scene's start clearance (the plan refuses one)."""
    from collections import Counter

    from igtbench.defaults import EXPERIMENTS_DIR
    from igtbench.experiments.ablation import plan

    p = plan(EXPERIMENTS_DIR / "factorial.yaml", count=2)
    per_variant = Counter((k["variant"], k["N"]) for k in p.keys)
    assert {n for v, n in per_variant if v.endswith("_hold")} == {16}
    assert {n for v, n in per_variant if v == "hull_current"} == {4, 8, 16, 30}
    assert len(p.keys) == 2 * 2 * (4 * 2 * 5 + 2 * 2) and set(per_variant.values()) == {2 * 2 * 2}
    assert p.cfg.versus() == {"link_current_future_hold": "link_current_future"}
    assert {len(m["segments_rad_s"]) for m in p.movements} == {4}
    assert {m["segment_duration_s"] for m in p.movements} == {4.0}


def test_the_calibration_figures_are_data_and_name_the_chosen_movements():
    """experiments/paper_calibration.csv holds the calibration of the movements; its chosen row
    is the pipeline's movement settings."""
    from igtbench.config import read_config
    from igtbench.defaults import EXPERIMENTS_DIR

    table = pd.read_csv(EXPERIMENTS_DIR / "paper_calibration.csv")
    chosen = table[table.chosen]
    assert len(chosen) == 1
    mv = read_config(EXPERIMENTS_DIR / "paper.yaml")["movements"]
    row = chosen.iloc[0]
    assert (row.segments, row.segment_duration_s, row.speed_max_rad_s) == (
        mv["segments"], mv["segment_duration_s"], mv["speed_max_rad_s"])
    assert (row.new_t_ob_pct, row.baseline_d_ob_m) == (39, 0.116)


def test_plant_and_policy_designs_pair_each_variant_with_its_own_point_model():
    """experiments/plant_mismatch.yaml and failure_policy.yaml: every mismatched plant or policy
    is tested against the same point model on the exact plant holding its plan; a config without
    plants has the spec it had before they existed (a resume of an older run still matches)."""
    from igtbench.defaults import EXPERIMENTS_DIR
    from igtbench.experiments.ablation import plan

    assert all("plant" not in v for v in plan(EXPERIMENTS_DIR / "factorial.yaml", count=1, check=False)
               .spec["config"]["variants"].values())
    p = plan(EXPERIMENTS_DIR / "plant_mismatch.yaml", count=1)
    plants = {name: v.plant for name, v in p.cfg.variants.items()}
    assert plants["hull_current"] is None and plants["link_current_future"] is None
    assert plants["link_current_future_pose"].obstacle_offset_m == (0.0, 0.0, 0.002)
    assert p.cfg.eps_ub == [0.0013, 0.005, 0.025]
    versus = p.cfg.versus()
    for name in plants:
        if name.startswith("link_current_future_"):
            assert versus[name] == "link_current_future"
        elif name.startswith("hull_current_"):
            assert name not in versus  # against the reference, hull_current
    policy = plan(EXPERIMENTS_DIR / "failure_policy.yaml", count=1)
    assert {v.params.get("on_qp_failure") for v in policy.cfg.variants.values()} == {"hold_plan", "brake", "recover"}
    assert policy.cfg.horizons == [8, 16]


def test_pooled_over_the_cells_of_a_scene(tmp_path: Path):
    """Scene 'a': the reference collides in 8 of 24 pooled pairs (all at N = 4), the new variant
    in none: rates 8/24 and 0/24 with their exact intervals, McNemar on 8 discordant pairs."""
    from igtbench.experiments.factorial import pooled_tests

    pooled = pooled_tests(_runs(), "ref").set_index(["scene", "endpoint"])
    a = pooled.loc[("a", "collided")]
    assert (a.cells, a.pairs, a.events, a.events_ref, a.better, a.worse) == (2, 24, 0, 8, 8, 0)
    assert a.p_value == pytest.approx(2 * 0.5 ** 8) and a.verdict == "better"
    assert a.ci_high == pytest.approx(1 - 0.025 ** (1 / 24)) and a.ci_low_ref == pytest.approx(beta.ppf(0.025, 8, 17))
    b = pooled.loc[("b", "breach")]
    assert (b.events, b.events_ref, b.p_value, b.verdict) == (0, 0, 1.0, "")
    write_factorial_report(tmp_path, _runs(), "ref")
    assert "| a | new vs ref | collided | 2 | 0/24 [0.0-14.2 %] | 8/24 [15.6-55.3 %] | 8 / 0 |" in (
        tmp_path / "factorial_pooled.md").read_text()


def test_the_panda_calibration_names_the_factorials_movements():
    """experiments/panda_calibration.csv: its chosen row is the Panda factorial's movement
    settings, and the chosen setting keeps the predictive controller near an obstacle about as
    often as the C-arm's (39 %) with switching closest points."""
    from igtbench.config import read_config
    from igtbench.defaults import EXPERIMENTS_DIR

    table = pd.read_csv(EXPERIMENTS_DIR / "panda_calibration.csv")
    chosen = table[table.chosen]
    assert len(chosen) == 1
    row = chosen.iloc[0]
    mv = read_config(EXPERIMENTS_DIR / "factorial_panda.yaml")["movements"]
    assert (row.segments, row.segment_duration_s, row.speed_max_m_s) == (
        mv["segments"], mv["segment_duration_s"], mv["speed_max_rad_s"])
    assert 30 <= row.new_t_ob_pct <= 50 and row.switches_per_movement >= 1
