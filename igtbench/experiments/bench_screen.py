"""The bench's before-and-after of the screened dense solve: qpOASES on the full QP (before)
against a dense dual active-set solve of the screened QP (after), in one run.

Per controller and horizon N, on the same movements, interleaved so that the machine's noise
hits both alike:

- the QP's rows before and after the exact screen (:mod:`igtbench.control.screen`), and how many
  rows are active at the solution, on QPs recorded in closed loop;
- the solve per solver on those QPs: qpOASES hot-started through bound buffers as in the run
  (the full QP, with the fused step's matrix sparsity), the dense solvers cold on the screened
  QP, the screen's own work and the guard included; the largest difference from qpOASES's
  solution and the guard's re-solves;
- the same dense solve with the screen's numpy forms instead of its compiled kernels;
- the median control step with each solver and the largest joint difference of the closed loops.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Iterator
from typing import Any, NotRequired, TypedDict

import casadi as ca
import numpy as np

from igtbench.control.controllers import MPCController
from igtbench.control.dense_qp import ScreenedDenseQP
from igtbench.control.qp import QPArgs, make_qp, quiet_stdout
from igtbench.control.registry import load_params, make_controller
from igtbench.control.solvers import QP_SOLVER_REGISTRY, solver_entry
from igtbench.experiments.bench_qp import record_qps, timed_solves
from igtbench.experiments.bench_runs import max_abs_dq, median_step, side_by_side
from igtbench.model.world import World
from igtbench.report.tables import Table
from igtbench.sim.movements import Movement

BEFORE = "qpoases"
AFTER = "quadprog"  # the dense solver the step comparison runs (chosen by this bench: docs/performance.md)
ACTIVE_TOL = 1e-8  # a row within this of a bound at qpOASES's solution counts as active


def mpc(world: World, name: str, **overrides: Any) -> MPCController:
    """The MPC controller ``name`` with parameter ``overrides`` (the benches time an MPC's parts)."""
    ctrl = make_controller(name, world, load_params(None, name, **overrides))
    assert isinstance(ctrl, MPCController), f"{name} is not an MPC"
    return ctrl


def dense_solvers() -> tuple[str, ...]:
    """The registered dense solvers, read when the bench runs (a plug-in's among them)."""
    return tuple(e.name for e in QP_SOLVER_REGISTRY.values() if e.kind == "dense")


def _dense_args(qp: QPArgs, n_var: int) -> tuple[np.ndarray, ...]:
    """A recorded QP as the dense solvers take it (numpy arrays, the bounds on z in full)."""
    H, A = (np.asarray(ca.DM(qp[k])) for k in ("h", "a"))
    g, lba, uba = (np.asarray(ca.DM(qp[k])).ravel() for k in ("g", "lba", "uba"))
    lbx, ubx = (np.broadcast_to(np.asarray(ca.DM(qp[k])).ravel(), n_var).copy() for k in ("lbx", "ubx"))
    return H, g, A, lba, uba, lbx, ubx


class ScreenedSolve(TypedDict):
    """One solver on the recorded QPs: median solve, the largest difference from the full QP's
    solution, and for a screened dense solver its failures and guard re-solves."""

    median_ms: float
    max_abs_diff: float
    failed: NotRequired[int]
    guard_resolves: NotRequired[int]


class ScreenedQPs(TypedDict):
    """The recorded QPs of one controller and N before and after the screen (:func:`qp_comparison`)."""

    qps: int
    vars: int
    rows: int
    active_median: float
    active_max: int
    solvers: dict[str, ScreenedSolve]
    kept_median: float  # rows the screen kept
    kept_max: int
    after_numpy_forms_median_ms: float


class ScreenedSteps(TypedDict):
    """One controller and N before and after the screen: the control step, and its QPs."""

    step_before_ms: float
    step_after_ms: float
    ratio: float
    max_abs_dq_rad: float
    guard_resolves: int
    fallbacks_before: int
    fallbacks_after: int
    qp: ScreenedQPs


ScreenResult = dict[str, dict[int, ScreenedSteps]]  # controller -> N -> before and after


def qp_comparison(ctrl: MPCController, qps: list[QPArgs]) -> ScreenedQPs:
    """Rows before and after the screen, active rows, and the solve per solver on ``qps``."""
    core = ctrl.core
    with quiet_stdout():  # qpOASES with the fused step's sparsity, as the step calls it
        qp = make_qp("screen_reference", BEFORE, core.h_sparsity, core.a_sparsity)
    times, _, reference, _ = timed_solves(qp, qps)
    dense_in = [_dense_args(qp, core.n_var) for qp in qps]
    active = []
    for args, z in zip(dense_in, reference, strict=True):
        _, _, A, lba, uba, _, _ = args
        az = A @ z
        active.append(int(np.sum(np.minimum(az - lba, uba - az) < ACTIVE_TOL)))
    solvers: dict[str, ScreenedSolve] = {BEFORE: {"median_ms": float(np.median(times)), "max_abs_diff": 0.0}}
    kept: list[int] = []
    for name in dense_solvers():
        dense = ScreenedDenseQP(solver_entry(name), core.n_u, core.params.N, core.n_con)
        t, diff, failed = [], 0.0, 0
        for args, z in zip(dense_in, reference, strict=True):
            t0 = time.perf_counter()
            res = dense.solve(*args)
            t.append(1e3 * (time.perf_counter() - t0))
            failed += not res.success
            diff = max(diff, float(np.abs(res.z - z).max())) if res.success else diff
            if name == dense_solvers()[0]:
                kept.append(res.kept_rows)
        solvers[name] = {"median_ms": float(np.median(t)), "max_abs_diff": diff, "failed": failed,
                         "guard_resolves": dense.guard_resolves}
    # The compiled kernels against their numpy forms (the fallback without numba), same QPs.
    with numpy_forms():
        dense = ScreenedDenseQP(solver_entry(AFTER), core.n_u, core.params.N, core.n_con)
        t = []
        for args in dense_in:
            t0 = time.perf_counter()
            dense.solve(*args)
            t.append(1e3 * (time.perf_counter() - t0))
    return {"qps": len(qps), "vars": core.n_var, "rows": core.n_con, "active_median": float(np.median(active)),
            "active_max": int(max(active)), "solvers": solvers, "kept_median": float(np.median(kept)),
            "kept_max": int(max(kept)), "after_numpy_forms_median_ms": float(np.median(t))}


@contextlib.contextmanager
def numpy_forms() -> Iterator[None]:
    """The screen's numpy forms instead of its compiled kernels, for the block."""
    saved = os.environ.get("IGTBENCH_NUMBA")
    os.environ["IGTBENCH_NUMBA"] = "0"
    try:
        yield
    finally:
        if saved is None:
            del os.environ["IGTBENCH_NUMBA"]
        else:
            os.environ["IGTBENCH_NUMBA"] = saved


def screen_bench(world: World, movements: list[Movement], horizons: tuple[int, ...], qp_movement: Movement,
                 say: Callable[[str], None] = print, **overrides: Any) -> ScreenResult:
    """Before (qpOASES, full QP) against after (:data:`AFTER`, screened) per controller and N,
    on ``movements`` (steps) and the QPs of ``qp_movement``; ``overrides``: MPC parameters."""
    out: ScreenResult = {}
    for n in horizons:
        for name in ("baseline", "predictive"):
            say(f"  {name}, N = {n}: {BEFORE} against {AFTER} ...")
            before = mpc(world, name, N=n, solver=BEFORE, **overrides)
            after = mpc(world, name, N=n, solver=AFTER, **overrides)
            b, a = side_by_side(world, (before, after), movements)
            sb, sa = median_step(b), median_step(a)
            dq = max_abs_dq(b, a)
            out.setdefault(name, {})[n] = {
                "step_before_ms": sb, "step_after_ms": sa, "ratio": sa / sb, "max_abs_dq_rad": dq,
                "guard_resolves": after.core.dense.guard_resolves if after.core.dense else 0,
                "fallbacks_before": int(sum(t.qp_fallbacks for t in b)), "fallbacks_after": int(sum(t.qp_fallbacks for t in a)),
                "qp": qp_comparison(before, record_qps(world, before, qp_movement))}
    return out


def screen_tables(res: ScreenResult) -> tuple[Table, Table]:
    """The QP table (rows, solve per solver) and the step table (before, after, ratio)."""
    dense = dense_solvers()
    qp = Table(["controller", "N", "vars / rows", "active median / max", "kept by the screen median / max",
                f"{BEFORE} hot, full [ms]", *[f"{s} cold, screened [ms] (ratio)" for s in dense],
                f"{AFTER}, numpy forms [ms] (ratio)",
                "max abs diff to qpOASES", "guard re-solves"])
    step = Table(["controller", "N", f"step, {BEFORE} [ms]", f"step, {AFTER} [ms]", "after / before",
                  "max abs dq [rad]", "guard re-solves", "fallbacks before / after"])
    for name, by_n in res.items():
        for n, r in sorted(by_n.items(), key=lambda kv: int(kv[0])):
            q = r["qp"]
            s = q["solvers"]
            ref = s[BEFORE]["median_ms"]
            qp.add(name, str(n), f"{q['vars']} / {q['rows']}", f"{q['active_median']:g} / {q['active_max']}",
                   f"{q['kept_median']:g} / {q['kept_max']}", f"{ref:.3f}",
                   *[f"{s[d]['median_ms']:.3f} ({s[d]['median_ms'] / ref:.2f})" for d in dense],
                   f"{q['after_numpy_forms_median_ms']:.3f} ({q['after_numpy_forms_median_ms'] / ref:.2f})",
                   ", ".join(f"{d} {s[d]['max_abs_diff']:.1e}" for d in dense),
                   ", ".join(f"{d} {s[d]['guard_resolves']}" for d in dense))
            step.add(name, str(n), f"{r['step_before_ms']:.3f}", f"{r['step_after_ms']:.3f}", f"{r['ratio']:.2f}",
                     f"{r['max_abs_dq_rad']:.1e}", str(r["guard_resolves"]),
                     f"{r['fallbacks_before']} / {r['fallbacks_after']}")
    return qp, step
