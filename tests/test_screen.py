"""The exact row screen and the dense solvers of the screened QP, against qpOASES on the full QP.

The oracle is qpOASES's solution of the full QP (every row): on QPs recorded in closed loop no
row the screen drops may be violated there, nor come within the screen's margin, and the dense
solvers' solutions of the screened QP must be the full QP's.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import casadi as ca
import numpy as np
import pytest
import yaml
from test_any_robot import TWO_JOINT_SCENE, TWO_JOINTS

from igtbench.control import screen_kernels
from igtbench.control.dense_qp import ScreenedDenseQP
from igtbench.control.qp import make_qp, quiet_stdout
from igtbench.control.registry import load_params, make_controller
from igtbench.control.screen import SCREEN_MARGIN, RowScreen, Screened
from igtbench.control.solvers import QP_SOLVER_REGISTRY, fallback_solvers, solver_entry
from igtbench.experiments.bench_qp import record_qps
from igtbench.experiments.bench_screen import dense_solvers
from igtbench.model.world import World, load_world
from igtbench.sim.movements import Movement, generate_movements
from igtbench.sim.simulator import simulate

DENSE = list(dense_solvers())
SAME = 1e-9  # the dense solvers against qpOASES on one QP (they agree to about 1e-14 here)


def _short(m: Movement, segments: int = 2) -> Movement:
    """The first ``segments`` segments of a movement."""
    return Movement(m.index, m.segments_rad_s[:segments], m.segment_duration_s)


def _dense(qp: dict[str, Any]) -> tuple[np.ndarray, ...]:
    n_var = ca.DM(qp["a"]).shape[1]
    H, g, A = (np.asarray(ca.DM(qp[k])) for k in ("h", "g", "a"))
    lba, uba = (np.asarray(qp[k], dtype=float).ravel() for k in ("lba", "uba"))
    lbx, ubx = (np.broadcast_to(np.asarray(qp[k], dtype=float).ravel(), n_var).copy() for k in ("lbx", "ubx"))
    return H, g.ravel(), A, lba, uba, lbx, ubx


def _recorded(world: World, name: str, N: int, movements: list[Movement]) -> tuple[list[dict[str, Any]], Any]:
    ctrl = make_controller(name, world, load_params(None, name, N=N))
    qps = [qp for m in movements for qp in record_qps(world, ctrl, m)]
    return qps, ctrl.core


@pytest.fixture(scope="module")
def clinical_qps() -> dict[str, tuple[list[dict[str, Any]], Any]]:
    """QPs of both controllers at N = 8 on two short movements of the clinical scene, where both
    work near the patient (the baseline starts at its margin)."""
    world = load_world()
    movements = [_short(m) for m in generate_movements(2, 11).movements]
    return {name: _recorded(world, name, 8, movements) for name in ("baseline", "predictive")}


@pytest.fixture(scope="module")
def arm_qps(tmp_path_factory) -> tuple[list[dict[str, Any]], Any]:
    """QPs of the baseline on a two-joint arm whose self pairs are constrained (pair rows)."""
    d = tmp_path_factory.mktemp("arm")
    (d / "robot.yaml").write_text(yaml.safe_dump(TWO_JOINTS))
    (d / "scene.yaml").write_text(yaml.safe_dump(TWO_JOINT_SCENE))
    world = load_world(d / "robot.yaml", d / "scene.yaml")
    return _recorded(world, "baseline", 8, [_short(m) for m in generate_movements(1, 3).movements])


def _reference(qps: list[dict[str, Any]], n_var: int, n_con: int) -> list[np.ndarray]:
    """qpOASES on every full QP, hot-started as in the run."""
    with quiet_stdout():
        qp = make_qp("reference", "qpoases", ca.Sparsity.dense(n_var, n_var), ca.Sparsity.dense(n_con, n_var))
        return [np.asarray(qp(**args)["x"]).ravel() for args in qps]


def _check_screen(qps: list[dict[str, Any]], core: Any) -> int:
    """No dropped row or bound is violated, or within the margin, at the full QP's solution;
    returns the rows dropped over all QPs."""
    screen = RowScreen(core.n_u, core.params.N, core.n_con)
    dropped = 0
    for args, z in zip(qps, _reference(qps, core.n_var, core.n_con), strict=True):
        _, _, A, lba, uba, lbx, ubx = _dense(args)
        s = screen.screen(A, lba, uba, lbx, ubx)
        assert s.rows[screen.always].all()
        az = A @ z
        slack = np.minimum(az - lba, uba - az)[~s.rows]
        assert slack.size == 0 or slack.min() >= SCREEN_MARGIN - 1e-12
        assert np.all(z[~s.lower_bounds] > lbx[~s.lower_bounds]) and np.all(z[~s.upper_bounds] < ubx[~s.upper_bounds])
        assert np.all(z >= s.lo - 1e-9) and np.all(z <= s.hi + 1e-9)  # the box holds the solution
        dropped += int((~s.rows).sum())
    return dropped


@pytest.mark.parametrize("name", ["baseline", "predictive"])
def test_no_dropped_row_is_violated_at_the_full_solution(clinical_qps, name) -> None:
    qps, core = clinical_qps[name]
    assert len(qps) >= 50
    dropped = _check_screen(qps, core)
    assert dropped >= len(qps) * core.n_u * core.params.N // 2  # it drops rows (most position rows), not nothing


def test_the_screen_holds_with_self_pair_rows(arm_qps) -> None:
    qps, core = arm_qps
    assert core.problem.n_pairs >= 1
    _check_screen(qps, core)


VARIANTS = [solver_entry(s) for s in DENSE] + [dataclasses.replace(solver_entry("quadprog"), options={"lapack_factor": True})]


@pytest.mark.parametrize("entry", VARIANTS, ids=lambda e: f"{e.name}{e.options}")
@pytest.mark.parametrize("name", ["baseline", "predictive"])
def test_dense_solve_of_the_screened_qp_is_the_full_qps_solution(clinical_qps, name, entry) -> None:
    qps, core = clinical_qps[name]
    dense = ScreenedDenseQP(entry, core.n_u, core.params.N, core.n_con)
    worst = 0.0
    for args, z in zip(qps, _reference(qps, core.n_var, core.n_con), strict=True):
        H, *rest = _dense(args)
        H_before = H.copy()
        out = dense.solve(H, *rest)
        assert out.success, out.status
        assert np.array_equal(H, H_before)  # the solver leaves its input alone
        worst = max(worst, float(np.abs(out.z - z).max()))
    assert worst <= SAME
    assert dense.guard_resolves == 0


@pytest.mark.skipif(not screen_kernels.enabled(), reason="numba not installed (or IGTBENCH_NUMBA=0)")
@pytest.mark.parametrize("name", ["baseline", "predictive"])
def test_compiled_kernels_and_numpy_forms_agree(clinical_qps, name, monkeypatch) -> None:
    """The compiled screen, guard and quadprog rows against their numpy forms: the same rows kept,
    the same box to rounding, and the same solutions bit for bit."""
    qps, core = clinical_qps[name]
    got: dict[str, list] = {}
    for flag in ("1", "0"):
        monkeypatch.setenv("IGTBENCH_NUMBA", flag)
        assert screen_kernels.enabled() == (flag == "1")
        dense = ScreenedDenseQP(solver_entry("quadprog"), core.n_u, core.params.N, core.n_con)
        got[flag] = []
        for args in qps:
            out = dense.solve(*_dense(args))
            assert dense.last is not None
            got[flag].append((out.z, dense.last))
    for (z1, s1), (z0, s0) in zip(got["1"], got["0"], strict=True):
        assert np.array_equal(s1.rows, s0.rows)
        assert np.array_equal(s1.lower_bounds, s0.lower_bounds) and np.array_equal(s1.upper_bounds, s0.upper_bounds)
        assert np.allclose(s1.lo, s0.lo, rtol=0, atol=1e-12) and np.allclose(s1.hi, s0.hi, rtol=0, atol=1e-12)
        assert np.array_equal(z1, z0)


def test_the_guard_resolves_when_a_dropped_row_binds(clinical_qps, monkeypatch) -> None:
    """A screen that wrongly drops every distance and position row: the guard sees the violated
    row and solves the full QP, counting the event."""
    qps, core = clinical_qps["baseline"]
    dense = ScreenedDenseQP(solver_entry("quadprog"), core.n_u, core.params.N, core.n_con)
    real = dense.screen.screen

    def too_eager(*a: Any) -> Screened:
        s = real(*a)
        return Screened(s.rows & dense.screen.always, s.lower_bounds, s.upper_bounds, s.lo, s.hi)

    monkeypatch.setattr(dense.screen, "screen", too_eager)
    reference = _reference(qps, core.n_var, core.n_con)
    binding = []  # QPs whose solution has a distance or position row active
    for args, z in zip(qps, reference, strict=True):
        _, _, A, lba, uba, *_ = _dense(args)
        az = A @ z
        binding.append(bool(np.any((np.minimum(az - lba, uba - az) < 1e-8) & ~dense.screen.always)))
    assert any(binding)
    for args, z in zip(qps, reference, strict=True):
        out = dense.solve(*_dense(args))
        assert out.success and float(np.abs(out.z - z).max()) <= SAME
    assert dense.guard_resolves >= sum(binding)


@pytest.mark.parametrize("solver", DENSE)
def test_closed_loop_with_a_dense_solver_follows_qpoases(solver) -> None:
    """Both controllers on the clinical scene: the same trajectory as with qpOASES, to rounding,
    on the fused and on the reference path; no guard event."""
    world = load_world()
    movement = _short(generate_movements(1, 11).movements[0], 1)
    for name in ("baseline", "predictive"):
        ref = simulate(world, make_controller(name, world, load_params(None, name, N=8)), movement)
        ctrl = make_controller(name, world, load_params(None, name, N=8, solver=solver))
        fast = simulate(world, ctrl, movement)
        ctrl.core.fast = False
        slow = simulate(world, ctrl, movement)
        assert float(np.abs(fast.q - ref.q).max()) <= 1e-9
        assert float(np.abs(slow.q - ref.q).max()) <= 1e-9
        assert ctrl.core.dense is not None and ctrl.core.dense.guard_resolves == 0


def test_registry_names_the_solvers_and_their_roles() -> None:
    assert {"qpoases", "daqp", "quadprog", "daqp_direct"} <= set(QP_SOLVER_REGISTRY.names())
    assert "ipopt" not in fallback_solvers() and "quadprog" not in fallback_solvers()
    assert all(QP_SOLVER_REGISTRY[n].kind == "casadi" for n in fallback_solvers())
    with pytest.raises(ValueError, match="solver must be one of"):
        load_params(None, "baseline", solver="nope")
    with pytest.raises(ValueError, match="fallback_solver must be one of"):
        load_params(None, "baseline", fallback_solver="quadprog")
    with pytest.raises(ValueError, match="not a CasADi solver"):
        make_qp("x", "quadprog", ca.Sparsity.dense(2, 2), ca.Sparsity.dense(1, 2))


def test_the_screen_refuses_rows_it_was_not_derived_for(clinical_qps) -> None:
    _, core = clinical_qps["predictive"]
    screen = RowScreen(core.n_u, core.params.N, core.n_con)
    screen.check_rows(core.problem.A_const)
    changed = core.problem.A_const.copy()
    changed[core.n_u * core.params.N, 0] = 2.0  # an acceleration row that is no first difference
    with pytest.raises(ValueError, match="first and second differences"):
        screen.check_rows(changed)
