"""The bench's QP-solver comparison: HPIPM and FATROP against qpOASES on the same recorded QPs.

Why a comparison and not a switch: the structure-exploiting solvers (Riccati recursions, linear
in N) want the OCP's variables ordered stage by stage, ``[x0 u0 x1 u1 ...]``, with the dynamics
as equality rows. The MPC's QP is condensed: its variables are ``[u_0 .. u_{N-1}, eps_0 ..
eps_{N-1}]`` with no states, the joint-position rows are sums of all earlier inputs and the
distance rows are dense lower-triangular in the inputs, so no stage split exists (CasADi's
structure detection refuses it). Both are therefore measured on the QP as one stage of
``n_var`` controls and ``n_con`` general constraints, a dense QP for them; exploiting their
structure needs the lifted problem (joint and point states with linearised dynamics), which is a
different QP with other numbers. The default solver stays qpOASES.

qpOASES gets the recorded QPs with the run's multipliers (its hot start, as in the step); the
interior-point solvers start cold, as they would.
"""

from __future__ import annotations

import time
from typing import Any

import casadi as ca
import numpy as np

from igtbench.control.controllers import MPCController
from igtbench.control.qp import quiet_stdout
from igtbench.model.world import World
from igtbench.sim.movements import Movement
from igtbench.sim.simulator import simulate

SOLVERS = ("qpoases", "hpipm", "fatrop")
TOLERANCE = 1e-6  # max abs difference of a solution from qpOASES's that counts as the same
FATROP_QPS = 5  # FATROP takes tens of ms per QP on the single-stage problem: a few suffice


def available_solvers() -> list[str]:
    """The compared solvers this CasADi build ships."""
    return [s for s in SOLVERS if ca.has_conic(s)]


def single_stage_solver(solver: str, n_var: int, n_con: int) -> ca.Function:
    """``solver`` for the condensed QP as one OCP stage (dense matrices, as the floor's qpOASES)."""
    h, a = ca.Sparsity.dense(n_var, n_var), ca.Sparsity.dense(n_con, n_var)
    opts: dict[str, Any] = {"error_on_fail": False}
    if solver == "qpoases":
        opts["printLevel"] = "none"
    else:
        opts.update({"N": 1, "nx": [0, 0], "nu": [n_var, 0], "ng": [n_con, 0]})
        if solver == "hpipm":
            opts["hpipm"] = {"mode": "robust", "iter_max": 100}
        else:
            opts.update({"structure_detection": "manual", "fatrop": {"print_level": 0, "tol": 1e-9}})
    with quiet_stdout():
        return ca.conic(f"compare_{solver}", solver, {"h": h, "a": a}, opts)


def record_qps(world: World, ctrl: MPCController, movement: Movement) -> list[dict[str, Any]]:
    """The QPs of one run of ``ctrl`` on its reference path (its fast path is restored after)."""
    ctrl.core.fast, ctrl.core.recorder = False, []
    try:
        simulate(world, ctrl, movement)
        return ctrl.core.recorder
    finally:
        ctrl.core.fast, ctrl.core.recorder = True, None


def compare_on(qps: list[dict[str, Any]], n_var: int, n_con: int) -> dict[str, dict[str, Any]]:
    """Per solver: median solve time (ms), QPs solved, and the largest difference of its
    solutions from qpOASES's on the same QPs."""
    out: dict[str, dict[str, Any]] = {}
    reference: list[np.ndarray] = []
    for name in available_solvers():
        solver = single_stage_solver(name, n_var, n_con)
        subset = qps[:FATROP_QPS] if name == "fatrop" else qps
        times, solved, diff = [], 0, 0.0
        for k, args in enumerate(subset):
            call = args if name == "qpoases" else {key: v for key, v in args.items() if not key.startswith("lam_")}
            with quiet_stdout():
                t0 = time.perf_counter()
                sol = solver(**call)
                times.append(1e3 * (time.perf_counter() - t0))
            solved += bool(solver.stats().get("success", False))
            x = np.asarray(sol["x"]).ravel()
            if name == "qpoases":
                reference.append(x)
            else:
                diff = max(diff, float(np.abs(x - reference[k]).max()))
        out[name] = {"median_ms": float(np.median(times)), "qps": len(subset), "solved": solved,
                     "max_abs_diff_to_qpoases": diff}
    return out
