"""Fig. 5's summaries on constructed errors with known answers: mean, sd, MAE, RMSE, the rate of
optimistic errors above the margin, and the same over the steps near an obstacle."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from igtbench.experiments.prediction import (
    NEAR_M,
    error_sums,
    prediction_error_frame,
    prediction_error_markdown,
    prediction_error_summary,
)
from igtbench.experiments.records import RunRow


def _summary(errors: np.ndarray, true: np.ndarray, margin: float) -> pd.DataFrame:
    record = RunRow("predictive", 0, pe={"predictive": error_sums(errors, true, margin)})
    return prediction_error_summary(prediction_error_frame([record])).set_index("i")


def test_known_summaries():
    # Four steps, horizon 2. Step i = 1: errors +3, -1, +1, -3 cm; i = 2: all +2 cm.
    errors = np.array([[0.03, 0.02], [-0.01, 0.02], [0.01, 0.02], [-0.03, 0.02]])
    true = np.array([[0.01, 0.2], [0.02, 0.2], [0.3, 0.01], [0.4, 0.2]])  # near (< 5 cm): (0,1), (1,1), (2,2)
    s = _summary(errors, true, margin=0.015)
    assert s.loc[1, "mean_error_m"] == pytest.approx(0.0)
    assert s.loc[1, "mae_m"] == pytest.approx(0.02)
    assert s.loc[1, "rmse_m"] == pytest.approx(math.sqrt((9 + 1 + 1 + 9) / 4) / 100)
    assert s.loc[1, "sd_error_m"] == pytest.approx(np.std(errors[:, 0], ddof=1))
    assert s.loc[1, "optimistic_rate"] == pytest.approx(0.25)  # only +3 cm exceeds the 1.5 cm margin
    assert s.loc[2, "optimistic_rate"] == pytest.approx(1.0)
    assert s.loc[2, "sd_error_m"] == pytest.approx(0.0, abs=1e-12)
    # Near steps only.
    assert s.loc[1, "n_near"] == 2 and s.loc[2, "n_near"] == 1
    assert s.loc[1, "mean_error_near_m"] == pytest.approx(0.01)  # (+3 - 1) / 2
    assert s.loc[1, "mae_near_m"] == pytest.approx(0.02)
    assert s.loc[1, "optimistic_rate_near"] == pytest.approx(0.5)
    assert s.loc[2, "rmse_near_m"] == pytest.approx(0.02)


def test_a_negative_bias_is_not_rewarded_by_the_absolute_summaries():
    """A model 2 cm pessimistic everywhere has a mean error of -2 cm, but its MAE and RMSE are 2 cm
    and it is never optimistic."""
    errors = np.full((10, 3), -0.02)
    s = _summary(errors, np.full((10, 3), 0.5), margin=0.005)
    np.testing.assert_allclose(s.mean_error_m, -0.02, rtol=1e-12)
    np.testing.assert_allclose(s.mae_m, 0.02, rtol=1e-12)
    np.testing.assert_allclose(s.rmse_m, 0.02, rtol=1e-12)
    assert (s.optimistic_rate == 0.0).all()
    assert (s.n_near == 0).all() and s.mae_near_m.isna().all()  # no step near an obstacle


def test_sums_add_over_movements():
    """The summary pools movements by their sums: two halves give the whole's numbers."""
    rng = np.random.default_rng(0)
    errors, true = 0.01 * rng.standard_normal((20, 4)), rng.uniform(0.0, 2 * NEAR_M, (20, 4))
    whole = _summary(errors, true, 0.01)
    records = [RunRow("baseline", k, pe={"baseline": error_sums(errors[sl], true[sl], 0.01)})
               for k, sl in enumerate((slice(0, 7), slice(7, 20)))]
    pooled = prediction_error_summary(prediction_error_frame(records)).set_index("i")
    for col in ("mean_error_m", "sd_error_m", "mae_m", "rmse_m", "optimistic_rate", "mae_near_m", "optimistic_rate_near"):
        np.testing.assert_allclose(pooled[col], whole[col], rtol=1e-12, err_msg=col)


def test_old_frames_without_the_new_sums_still_summarise():
    """A folder written before the absolute and near sums: those summaries are blank, not an error."""
    old = pd.DataFrame({"controller": ["baseline"] * 2, "points": ["baseline"] * 2, "movement": [0, 0], "i": [1, 2],
                        "n": [10, 10], "sum_error_m": [0.1, 0.2], "sum_sq_error_m2": [0.01, 0.02]})
    s = prediction_error_summary(old)
    assert s.mean_error_m.tolist() == pytest.approx([0.01, 0.02])
    assert s.mae_m.isna().all()
    assert "| baseline | baseline (own) |" in prediction_error_markdown(s)
