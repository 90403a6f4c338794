"""What ``igtbench report`` checks of a folder's tables before it rewrites anything: the
movement indices are whole numbers, every controller shares movements with the reference (else
every paired test is "0 pairs, p 1"), and ``prediction_error.csv`` holds its columns with finite
numbers (a NaN left Fig. 5's summary silently empty, a missing column raised AttributeError)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from igtbench.config import ConfigError
from igtbench.experiments.prediction import PE_COLUMNS, TEXT_COLUMNS
from igtbench.experiments.stats import REFERENCE

# The columns Fig. 5 cannot do without (older folders lack the absolute and near sums: NaN there).
PE_REQUIRED = ("controller", "movement", "i", "n", "sum_error_m", "sum_sq_error_m2")


def check_metrics_pairs(metrics: pd.DataFrame, path: Path) -> None:
    """Whole movement indices, and movements every controller shares with the reference."""
    movement = metrics["movement"].astype(float)
    whole = np.isclose(movement, np.round(movement), rtol=0.0, atol=0.0)
    if not whole.all():
        row = int(np.flatnonzero(~whole)[0])
        raise ConfigError(f"{path}: column movement, row {row + 2}: '{metrics['movement'].iloc[row]}' is not a whole "
                          "movement index")
    ref = set(movement[metrics.controller.astype(str) == REFERENCE])
    for name in dict.fromkeys(metrics.controller.astype(str)):
        if name != REFERENCE and not ref & set(movement[metrics.controller.astype(str) == name]):
            raise ConfigError(f"{path}: {name} has no movement in common with the {REFERENCE}: nothing to compare "
                              "pairwise (the rows of one evaluation share their movements)")


def check_prediction_error(pe: pd.DataFrame, path: Path) -> pd.DataFrame:
    """``pe`` with its number columns as numbers: the required columns present (when it has rows)
    and finite, the others finite or blank (a sum an older folder did not record)."""
    if pe.empty:
        return pe
    missing = [c for c in PE_REQUIRED if c not in pe.columns]
    if missing:
        raise ConfigError(f"{path}: missing columns {', '.join(missing)}")
    for col in [c for c in PE_COLUMNS if c in pe.columns and c not in TEXT_COLUMNS]:
        values = pd.to_numeric(pe[col], errors="coerce")
        bad = ~np.isfinite(values.astype(float)) if col in PE_REQUIRED else np.isinf(values.astype(float))
        bad |= values.isna() & pe[col].notna()  # text that is no number
        if bad.any():
            row = int(np.flatnonzero(bad.to_numpy())[0])
            raise ConfigError(f"{path}: column {col}, row {row + 2}: '{pe[col].iloc[row]}' is not a finite number")
        pe[col] = values
    return pe
