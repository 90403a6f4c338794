"""The tuning search space: a parameter held fixed (low == high) is not searched, the pipeline's
tunes per horizon setting and optimiser seed, and the largest margin a tune can try."""

from __future__ import annotations

import pytest

from igtbench.experiments.pipeline_config import TuneRun, TuningSize
from igtbench.experiments.tuning import _full, _searched, _space, load_tuning_config, search_margins


def test_fixed_horizon_is_not_searched_and_comes_back():
    base = load_tuning_config()
    cfg = TuneRun("baseline", 16, 2).config(base)
    assert cfg.random_state == 2
    assert [d.name for d in _space(cfg)] == ["S", "eps_ub"]
    assert _full(cfg, [1e4, 0.01]) == [16, 1e4, 0.01]
    assert _searched(cfg, [16, 1e4, 0.01]) == [1e4, 0.01]
    # the paper's initial points moved to the fixed N (they are at 16 already)
    assert cfg.initial_points["baseline"] == [(16, 1.1e5, 0.12)]
    free = TuneRun("baseline", None, 0).config(base)
    assert [d.name for d in _space(free)] == ["N", "S", "eps_ub"]
    assert _full(free, [8, 1e4, 0.01]) == [8, 1e4, 0.01]


def test_initial_points_follow_a_fixed_horizon():
    cfg = TuneRun("predictive", 8, 0).config(load_tuning_config())
    assert cfg.initial_points["predictive"] == [(8, 1.8e5, 5.2e-3)]


def test_pipeline_tunes_every_controller_setting_and_seed():
    runs = TuningSize(bo_seeds=[0, 1, 2], fixed_N=16, free_N=True).runs(("baseline", "predictive"))
    assert len(runs) == 12 and len({r.folder for r in runs}) == 12
    assert runs[0].folder == "tune_baseline_N16_bo0" and runs[3].folder == "tune_baseline_Nfree_bo0"
    assert [r.setting for r in runs[:4]] == ["N = 16"] * 3 + ["N free"]
    assert len(TuningSize(bo_seeds=[5], fixed_N=None).runs(("baseline",))) == 1


def test_search_margins_are_the_upper_bound_and_the_initial_points():
    margins = search_margins(load_tuning_config(), "baseline")
    assert max(margins.values()) == pytest.approx(0.15)  # configs/tuning.yaml's eps_ub high
    assert pytest.approx(0.12) in margins.values()  # the paper's baseline value, an initial point


def test_the_search_bound_is_fitted_to_the_start_clearance():
    """Above the start clearance the eps_ub bound drops to 0.95 of it, or to the largest initial
    point where that lies between (the paper's baseline, 0.12 m, in a scene 0.121 m clear); an
    initial point at or above the clearance leaves it to the start-margin check."""
    from igtbench.experiments.tuning import fit_to_clearance

    cfg = load_tuning_config()  # eps_ub in [.., 0.15]; initial points 0.12 (baseline) and 5.2 mm (predictive)
    assert fit_to_clearance(cfg, 0.2) == (cfg, None)
    fitted, note = fit_to_clearance(cfg, 0.1211)
    assert fitted.search.eps_ub.high == 0.12 and "searching up to 0.12 m" in note
    fitted, _ = fit_to_clearance(cfg, 0.1211, ["predictive"])
    assert fitted.search.eps_ub.high == pytest.approx(0.95 * 0.1211)
    assert fit_to_clearance(cfg, 0.11) == (cfg, None)  # the baseline's initial point would start inside its margin
