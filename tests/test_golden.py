"""Golden regression: the closed loop's numbers are frozen, so a refactoring or an optimisation
that claims "no change in behaviour" is checked, not asserted in a commit message.

In the environment the file was made in (same library versions and CPU), every joint angle,
input and tracked-point distance must agree to 1e-12. Elsewhere the last bits may differ (another
BLAS kernel, another CasADi release), and a closed loop carries such differences along, so the
bound there is 1e-6 m or rad: still far below any change of behaviour. A change that alters the
numbers on purpose regenerates the file (``make golden``) in the same commit.
"""

from __future__ import annotations

import golden_runs
import numpy as np
import pytest

EXACT, PORTABLE = 1e-12, 1e-6


@pytest.fixture(scope="module")
def golden() -> tuple[dict[str, np.ndarray], float, str]:
    arrays, env = golden_runs.load()
    here = golden_runs.environment()
    if env == here:
        return arrays, EXACT, "same environment as the golden file"
    differs = ", ".join(f"{k} {env.get(k)} -> {here.get(k)}" for k in sorted(here) if env.get(k) != here.get(k))
    return arrays, PORTABLE, f"environment differs from the golden file's ({differs})"


@pytest.fixture(scope="module")
def current() -> dict[str, np.ndarray]:
    return golden_runs.compute()


def test_golden_file_covers_both_controllers_near_the_patient(golden) -> None:
    arrays, _, _ = golden
    for name in golden_runs.CONTROLLERS:
        for m in range(golden_runs.MOVEMENTS):
            d = arrays[f"{name}/{m}/point_distances_m"]
            assert len(arrays[f"{name}/{m}/u"]) >= 50
            # Every baseline run reaches its 12 cm margin (to within 1 mm; it starts outside it,
            # 0.150 m from the scene), the predictive ones come within 2 cm: the obstacle
            # constraints act, not idle.
            assert d[0].min() >= 0.15 - 1e-9
            assert d.min() < (0.12 + 1e-3 if name == "baseline" else 0.02)


def test_closed_loop_matches_golden(golden, current) -> None:
    arrays, tol, why = golden
    assert sorted(current) == sorted(arrays)
    for key, expected in arrays.items():
        got = current[key]
        assert got.shape == expected.shape, key
        err = float(np.max(np.abs(got - expected))) if got.size else 0.0
        assert err <= tol, f"{key}: max deviation {err:.3e} > {tol:g} ({why}); if intended, run make golden"
