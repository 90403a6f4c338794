"""Golden regression: the closed loop's numbers are frozen, so a refactoring or an optimisation
that claims "no change in behaviour" is checked, not asserted in a commit message.

In the environment the file was made in (same library versions and CPU), every joint angle,
input and tracked-point distance must agree to 1e-12. Elsewhere the last bits may differ (another
BLAS kernel, another CasADi release), and a closed loop carries such differences along, so the
bound there is 1e-6 m or rad: still far below any change of behaviour. A change that alters the
numbers on purpose regenerates the file (``make golden``) in the same commit.

One quantity is not continuous in the last bits: a future point is a witness of GJK at a future
pose, and where the closest features are (nearly) parallel, a face against a face, the witness
jumps across the contact patch with the last bit of a pose. Its distance at the current pose then
differs by up to millimetres (seen between an Intel and an AMD machine: 4e-4 m on 6 of 100 steps
of one run, a point 0.28 m away, with q and u equal to 1e-15). Elsewhere than the golden file's
environment such a difference is accepted only where it cannot act: on a point far outside every
margin (10 cm) on at most a tenth of the steps; q, u and the current closest points' distances
are held to 1e-6 throughout.
"""

from __future__ import annotations

import golden_runs
import numpy as np
import pytest

EXACT, PORTABLE = 1e-12, 1e-6
# Where a future point's witness may differ elsewhere (see above): far outside every margin.
FAR_M, AT_MOST_STEPS = 0.10, 0.10


@pytest.fixture(scope="module")
def golden() -> tuple[dict[str, np.ndarray], float, str]:
    arrays, env = golden_runs.load()
    here = golden_runs.environment()
    if env == here:
        return arrays, EXACT, "same environment as the golden file"
    differs = ", ".join(f"{k} {env.get(k)} -> {here.get(k)}" for k in sorted(here) if env.get(k) != here.get(k))
    return arrays, PORTABLE, f"environment differs from the golden file's ({differs})"


@pytest.fixture(scope="module")
def current() -> tuple[dict[str, np.ndarray], dict[str, int]]:
    n_current: dict[str, int] = {}
    return golden_runs.compute(n_current), n_current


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
    got_arrays, n_current = current
    assert sorted(got_arrays) == sorted(arrays)
    for key, expected in arrays.items():
        got = got_arrays[key]
        assert got.shape == expected.shape, key
        if tol == PORTABLE and key.endswith("point_distances_m"):
            got = _future_witnesses_checked(key, got, expected, n_current[key.split("/")[0]], why)
        err = float(np.max(np.abs(got - expected))) if got.size else 0.0
        assert err <= tol, f"{key}: max deviation {err:.3e} > {tol:g} ({why}); if intended, run make golden"


def _future_witnesses_checked(key: str, got: np.ndarray, expected: np.ndarray, n_current: int,
                              why: str) -> np.ndarray:
    """Checks the future points' distances allowing another witness of a parallel contact where
    it cannot act (module docstring); returns ``got`` to hold to 1e-6, the accepted
    differences taken out (the current points' distances stay on every step)."""
    off = np.abs(got[:, n_current:] - expected[:, n_current:]) > PORTABLE
    steps = off.any(axis=1)
    assert steps.mean() <= AT_MOST_STEPS, f"{key}: future points differ on {steps.sum()} of {len(steps)} steps ({why})"
    near = off & ((got[:, n_current:] < FAR_M) | (expected[:, n_current:] < FAR_M))
    assert not near.any(), f"{key}: a future point within {FAR_M} m differs ({why}); if intended, run make golden"
    accepted = got.copy()
    accepted[:, n_current:][off] = expected[:, n_current:][off]
    return accepted


def test_portable_check_accepts_only_far_future_witnesses() -> None:
    """The allowance above on constructed arrays: 2 current and 2 future points, 20 steps."""
    expected = np.full((20, 4), 0.3)
    expected[:, 0] = 0.01
    far = expected.copy()
    far[5, 3] += 4e-4  # another witness of a far future point on one step: accepted
    assert np.array_equal(_future_witnesses_checked("k", far, expected, 2, ""), expected)
    current = far.copy()
    current[5, 1] += 4e-4  # a current point differs: left in, so the 1e-6 bound sees it
    assert np.abs(_future_witnesses_checked("k", current, expected, 2, "") - expected).max() > PORTABLE
    near = expected.copy()
    near[:, 2] = 0.05
    shifted = near.copy()
    shifted[5, 2] += 4e-4  # a future point within 10 cm
    with pytest.raises(AssertionError, match="within"):
        _future_witnesses_checked("k", shifted, near, 2, "")
    often = expected.copy()
    often[:3, 3] += 4e-4  # 3 of 20 steps: more than a tenth
    with pytest.raises(AssertionError, match="differ on 3 of 20"):
        _future_witnesses_checked("k", often, expected, 2, "")
