"""The bench's QP-solver comparison: other solvers against qpOASES on the same recorded QPs, and
the structure-exploiting alternative on a problem of the lifted MPC's size.

Why a comparison and not a switch: the structure-exploiting solvers (Riccati recursions, linear
in N) want the OCP's variables ordered stage by stage, ``[x0 u0 x1 u1 ...]``, with the dynamics
as equality rows. The MPC's QP is condensed: its variables are ``[u_0 .. u_{N-1}, eps_0 ..
eps_{N-1}]`` with no states, the joint-position rows are sums of all earlier inputs and the
distance rows are dense lower-triangular in the inputs, so no stage split exists (CasADi's
structure detection refuses it). So HPIPM and FATROP are measured:

- on the recorded QPs as one stage of ``n_var`` controls and ``n_con`` general constraints (a
  dense QP for them), with the largest difference of their solutions from qpOASES's;
- and HPIPM also on an OCP of the *lifted* problem's dimensions (:func:`lifted_ocp_estimate`): per stage
  the joint motion, every tracked point's position and the last two inputs as states, the inputs
  and the slack as controls, the distance, acceleration and jerk rows as constraints. Its data are
  random (a fixed seed), so it times the Riccati recursion at the right sizes without building
  the lifted MPC, a different QP whose numbers would differ in the last bits.

The compared solvers are the registry's entries with ``compare``
(:mod:`igtbench.control.solvers`), against the step's default solver, qpOASES. Every solver is
called through CasADi's buffer interface (no conversion in the timed call), on the recorded QPs
in the run's order: a solver that takes multipliers (qpOASES) hot-starts from each QP's
predecessor as in the run, daqp runs as CasADi calls it, the interior-point solvers start cold.
"""

from __future__ import annotations

import time
from typing import NotRequired, TypedDict

import casadi as ca
import numpy as np

from igtbench.control.controllers import MPCController
from igtbench.control.qp import QPArgs, bind_buffers, make_qp, quiet_stdout
from igtbench.control.solvers import QP_SOLVER_REGISTRY, solver_entry
from igtbench.model.world import World
from igtbench.sim.movements import Movement
from igtbench.sim.simulator import simulate

REFERENCE = "qpoases"  # the step's default solver: the others are compared with its solutions
LIFTED = "hpipm, lifted OCP"  # the row of lifted_ocp_estimate in a comparison
TOLERANCE = 1e-6  # max abs difference of a solution from qpOASES's that counts as the same
LIFTED_REPEATS = 10


class SolverComparison(TypedDict):
    """One solver on the recorded QPs (:func:`compare_on`), or HPIPM on the lifted OCP
    (:func:`lifted_ocp_estimate`, with its state size and iterations; no difference: other data)."""

    median_ms: float
    qps: int
    solved: int
    max_abs_diff_to_qpoases: float | None
    nx: NotRequired[int]
    iterations: NotRequired[int]


def available_solvers() -> list[str]:
    """The compared solvers (the registry's entries with ``compare``, the reference first) that
    this CasADi build ships."""
    names = [e.name for e in QP_SOLVER_REGISTRY if e.compare and e.name != REFERENCE]
    return [s for s in (REFERENCE, *names) if ca.has_conic(solver_entry(s).plugin)]


def single_stage_solver(solver: str, n_var: int, n_con: int) -> ca.Function:
    """``solver`` for the condensed QP (dense matrices, as the floor's qpOASES; an ``ocp`` solver
    takes it as one stage), with the registry's options."""
    with quiet_stdout():
        return make_qp(f"compare_{solver}", solver, ca.Sparsity.dense(n_var, n_var), ca.Sparsity.dense(n_con, n_var))


def record_qps(world: World, ctrl: MPCController, movement: Movement) -> list[QPArgs]:
    """The QPs of one run of ``ctrl`` on its reference path (its fast path is restored after)."""
    ctrl.core.fast, ctrl.core.recorder = False, []
    try:
        simulate(world, ctrl, movement)
        return ctrl.core.recorder
    finally:
        ctrl.core.fast, ctrl.core.recorder = True, None


def fill_inputs(qp: ca.Function, ins: list[np.ndarray], args: QPArgs, skip: tuple[str, ...] = ()) -> None:
    """Write a recorded QP ``args`` (by input name; a missing or skipped input is 0) into the
    bound input arrays ``ins`` of ``qp``, in its inputs' sparsity."""
    for i in range(qp.n_in()):
        name = qp.name_in(i)
        value = 0.0 if name in skip else args.get(name, 0.0)
        dm = ca.DM.ones(qp.sparsity_in(i)) * float(value) if isinstance(value, (int, float)) else ca.DM(value)
        ins[i][:] = np.asarray(ca.project(dm, qp.sparsity_in(i)).nonzeros())


def timed_solves(qp: ca.Function, qps: list[QPArgs], skip: tuple[str, ...] = (), cold: bool = False
                 ) -> tuple[list[float], int, list[np.ndarray], int]:
    """Solve ``qps`` in turn on ``qp`` through bound buffers (``cold``: on a fresh buffer each):
    the solve times (ms), how many it solved, the solutions and the last solve's iterations (-1:
    a solver that counts none)."""
    times: list[float] = []
    solutions: list[np.ndarray] = []
    solved, stats = 0, {}
    with quiet_stdout():  # banners on a new solver memory, and messages, outside the timed calls
        buf, evaluate, ins, outs = bind_buffers(qp)  # buf and outs must stay alive while evaluating
        for k, args in enumerate(qps):
            if cold and k:  # a new buffer: on a reused one, HPIPM's solutions drift (docs/performance.md)
                buf, evaluate, ins, outs = bind_buffers(qp)
            fill_inputs(qp, ins, args, skip)
            t0 = time.perf_counter()
            evaluate()
            times.append(1e3 * (time.perf_counter() - t0))
            stats = buf.stats()
            solved += bool(stats.get("success", False))
            solutions.append(outs[0].copy())
    return times, solved, solutions, int(stats.get("iter_count", -1))


def compare_on(qps: list[QPArgs], n_var: int, n_con: int) -> dict[str, SolverComparison]:
    """Per solver: median solve time (ms), QPs solved, and the largest difference of its
    solutions from qpOASES's on the same QPs."""
    out: dict[str, SolverComparison] = {}
    reference: list[np.ndarray] = []
    for name in available_solvers():
        entry = solver_entry(name)
        subset = qps[:entry.compare_qps] if entry.compare_qps else qps
        skip = () if entry.warm_start else ("lam_x0", "lam_a0")  # the others get no multipliers
        times, solved, solutions, _ = timed_solves(single_stage_solver(name, n_var, n_con), subset, skip,
                                                   entry.fresh_buffer)
        if name == REFERENCE:
            reference = solutions
        diff = max((float(np.abs(x - r).max()) for x, r in zip(solutions, reference, strict=False)), default=0.0)
        out[name] = {"median_ms": float(np.median(times)), "qps": len(subset), "solved": solved,
                     "max_abs_diff_to_qpoases": 0.0 if name == REFERENCE else diff}
    return out


def lifted_ocp_estimate(n_steps: int, n_points: int, n_u: int, repeats: int = LIFTED_REPEATS,
                        seed: int = 0) -> SolverComparison:
    """HPIPM on an OCP of the lifted MPC's dimensions (module doc): median solve (ms), solves
    that succeeded, the state size and the iterations of the last solve. Random data of a fixed
    seed: near-identity dynamics, positive definite stage costs, one-sided rows that a part of the
    steps make active."""
    rng = np.random.default_rng(seed)
    nx, nu, ng = n_u + 3 * n_points + 2 * n_u, n_u + 1, n_points + 2 * n_u
    nxs, nus, ngs = [nx] * (n_steps + 1), [nu] * n_steps + [0], [ng] * n_steps + [0]
    width = [x + u for x, u in zip(nxs, nus, strict=True)]
    start = np.concatenate([[0], np.cumsum(width)])
    n_var, n_rows = int(start[-1]), n_steps * nx + sum(ngs)
    H, A = np.zeros((n_var, n_var)), np.zeros((n_rows, n_var))
    lba, uba = np.zeros(n_rows), np.zeros(n_rows)
    r = 0
    for k in range(n_steps):
        s = start[k]
        A[r:r + nx, s:s + nx] = np.eye(nx) + 0.01 * rng.standard_normal((nx, nx))  # x_{k+1} = A x_k + B u_k
        A[r:r + nx, s + nx:s + nx + nu] = 0.02 * rng.standard_normal((nx, nu))
        A[r:r + nx, start[k + 1]:start[k + 1] + nx] = -np.eye(nx)
        r += nx
        A[r:r + ng, s:s + width[k]] = rng.standard_normal((ng, width[k]))
        lba[r:r + ng], uba[r:r + ng] = -1.0, np.inf
        r += ng
    for k in range(n_steps + 1):
        s, w = start[k], width[k]
        B = rng.standard_normal((w, w))
        H[s:s + w, s:s + w] = B @ B.T / w + np.eye(w)
    lbx, ubx = np.full(n_var, -5.0), np.full(n_var, 5.0)
    lbx[:nx] = ubx[:nx] = 0.0  # the initial state is given
    h, a = ca.sparsify(ca.DM(H)), ca.sparsify(ca.DM(A))
    with quiet_stdout():
        qp = ca.conic("lifted_hpipm", "hpipm", {"h": h.sparsity(), "a": a.sparsity()},
                      {"N": n_steps, "nx": nxs, "nu": nus, "ng": ngs, "error_on_fail": False,
                       "hpipm": {"mode": "speed"}})
    args: QPArgs = {"h": h, "g": rng.standard_normal(n_var), "a": a, "lba": lba, "uba": uba, "lbx": lbx, "ubx": ubx}
    times, solved, _, iterations = timed_solves(qp, [args] * repeats, cold=True)
    return {"median_ms": float(np.median(times)), "qps": repeats, "solved": solved, "nx": nx,
            "iterations": iterations, "max_abs_diff_to_qpoases": None}
