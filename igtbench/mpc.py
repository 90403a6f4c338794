"""The MPC core shared by both controllers (Eq. 16), solved as a real-time SQP.

Decision variables are ``z = [u_0 .. u_{N-1}, eps_0 .. eps_{N-1}]``. The problem is nonlinear
only through ``J(q_i)`` and the point Jacobians, so each step linearises it around the previous
plan shifted by one sample (Gauss-Newton for the tracking term) and solves one QP; more SQP
iterations are an option. All symbolic work happens once per (robot, N, point links); a step only
evaluates one CasADi function and calls the QP solver.

Cost: ``sum_i ||J(q_i) u_i - x_d||_Q^2 + ||u_i - u_{i|k-1}||_R^2 + S eps_i^2``. The paper's
``Delta u_{i|k} = u_{i|k} - u_{i|k-1}`` is aligned in absolute time: ``u_{i|k-1}`` is the input the
previous plan had for the same instant, i.e. its entry i + 1 (the last one repeated).

Constraints, for i = 1..N (state i is the first that the inputs move): joint positions; joint
velocities (bounds on u); accelerations ``(u_i - u_{i-1}) / Ts`` and jerks, both including the
inputs applied in the last two samples; ``0 <= eps <= eps_ub``; and for every tracked point m
``d_lb - eps_{i-1} <= d(k) + n^T (p_{m,i} - p_m(k))`` (Eq. 4/5), where the point moves with its
link, ``p_{i+1} = p_i + Ts Jp(q_i, p_i) u_i`` (Eq. 14).
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any, Literal

import casadi as ca
import numpy as np
from pydantic import Field, model_validator

from igtbench.config import StrictModel
from igtbench.defaults import SAMPLE_TIME_S
from igtbench.robot import Robot

QP_SOLVERS = ("qpoases", "osqp", "daqp", "qrqp", "ipopt")


class MPCParams(StrictModel):
    """Tunable MPC parameters (Table II) and solver settings."""

    N: int = Field(16, ge=2, le=200)
    S: float = Field(1.1e5, gt=0.0, le=1e12)
    eps_ub: float = Field(0.12, gt=0.0, le=1.0)
    d_lb: float | None = Field(None, gt=0.0, le=1.0, description="distance lower bound; default eps_ub")
    Q: float = Field(1.0, gt=0.0, le=1e6)
    R: float = Field(10.0, ge=0.0, le=1e6)
    ts_s: float = Field(SAMPLE_TIME_S, ge=0.001, le=1.0)
    solver: str = "qpoases"
    # Solves a step's QP when the main solver fails on it (none: count the failure at once).
    # qpOASES cannot initialise when the start lies inside the margin (d(k) < d_lb, e.g. the paper's
    # 12 cm baseline margin with the detector 10 cm above the patient) although the QP is
    # feasible; daqp, osqp and qrqp solve those QPs to the same point.
    fallback_solver: str | None = "daqp"
    sqp_iterations: int = Field(1, ge=1, le=20)
    formulation: Literal["rti", "nlp"] = Field(
        "rti", description="rti: one QP per step (real-time SQP); nlp: the full nonlinear MPC solved by IPOPT"
    )

    @model_validator(mode="after")
    def _check(self) -> "MPCParams":
        if self.solver not in QP_SOLVERS:
            raise ValueError(f"solver must be one of {', '.join(QP_SOLVERS)}, got '{self.solver}'")
        if self.fallback_solver is not None and self.fallback_solver not in QP_SOLVERS[:-1]:
            raise ValueError(f"fallback_solver must be one of {', '.join(QP_SOLVERS[:-1])} or null, "
                             f"got '{self.fallback_solver}'")
        if self.d_lb is not None and self.d_lb < self.eps_ub:
            raise ValueError(f"d_lb ({self.d_lb}) must be >= eps_ub ({self.eps_ub})")
        return self

    @property
    def distance_lower_bound(self) -> float:
        return self.eps_ub if self.d_lb is None else self.d_lb


@dataclass(frozen=True)
class PointSet:
    """The tracked points of one step: world position, signed distance, unit normal, link."""

    points_world: np.ndarray  # (M, 3)
    distances_m: np.ndarray  # (M,)
    normals: np.ndarray  # (M, 3)


@dataclass(frozen=True)
class QPResult:
    plan: np.ndarray  # (N, 3) inputs; the first is applied
    slack: np.ndarray  # (N,)
    success: bool
    status: str
    build_ms: float = 0.0
    solve_ms: float = 0.0
    fallback: bool = False  # solved by the fallback solver after the main one failed


@contextlib.contextmanager
def quiet_stdout() -> Iterator[None]:
    """Silence C-level writes to stdout (the solver libraries print there directly)."""
    sys.stdout.flush()
    libc = ctypes.CDLL(None)
    libc.fflush(None)
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        libc.fflush(None)  # C stdio buffers what it printed; drop it before fd 1 comes back
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


def bind_buffers(f: ca.Function) -> tuple[Any, Callable[[], None], list[np.ndarray], list[np.ndarray]]:
    """``f`` through CasADi's buffer interface, on numpy arrays bound once: write the inputs in
    place, call ``evaluate()``, read the outputs; nothing is converted per call. The caller keeps
    all four alive for as long as it evaluates (``evaluate`` points into the buffer's memory)."""
    buf, evaluate = f.buffer()
    inputs = [np.zeros(f.nnz_in(i)) for i in range(f.n_in())]
    outputs = [np.zeros(f.nnz_out(i)) for i in range(f.n_out())]
    for i, arr in enumerate(inputs):
        buf.set_arg(i, memoryview(arr))
    for i, arr in enumerate(outputs):
        buf.set_res(i, memoryview(arr))
    return buf, evaluate, inputs, outputs


def _solver_options(name: str) -> dict:
    if name == "qpoases":
        return {"printLevel": "none", "error_on_fail": False}
    if name == "osqp":
        return {"osqp": {"verbose": False, "eps_abs": 1e-7, "eps_rel": 1e-7, "max_iter": 20000}, "error_on_fail": False}
    if name == "ipopt":
        return {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "error_on_fail": False}
    if name == "qrqp":
        return {"print_iter": False, "print_header": False, "error_on_fail": False}
    return {"error_on_fail": False}


class MPCCore:
    """QP construction and solution for a fixed robot, horizon and set of tracked-point links."""

    def __init__(self, robot: Robot, point_links: np.ndarray, params: MPCParams, fast: bool = True) -> None:
        """``fast=True`` fuses linearisation, QP assembly and solve into one CasADi function, so
        no matrix crosses into Python; ``fast=False`` is the reference: the whole QP expanded
        symbolically, returned to Python, then solved (it also times build and solve apart)."""
        self.robot = robot
        self.params = params
        self.fast = fast
        self.recorder: list[dict] | None = None  # reference path: keep each QP (benchmark floor)
        self.point_links = np.asarray(point_links, dtype=int)
        self.n_points = len(self.point_links)
        self.n_u = robot.n_joints
        self._build()

    # ------------------------------------------------------------------ symbolic set-up

    def _predict_sym(self, U: ca.SX, q0: ca.SX, P0: ca.SX) -> tuple[list[ca.SX], list[list[ca.SX]]]:
        """Joint states q_0..q_N and point positions p_{m,0..N} under inputs U (Eq. 14)."""
        ts, nu, N = self.params.ts_s, self.n_u, self.params.N
        qs = [q0]
        points = [[P0[3 * m: 3 * m + 3]] for m in range(self.n_points)]
        for i in range(N):
            u = U[nu * i: nu * (i + 1)]
            for m, link in enumerate(self.point_links):
                p = points[m][-1]
                points[m].append(p + ts * ca.mtimes(self.robot.point_jacobian_sym(qs[-1], int(link), p), u))
            qs.append(qs[-1] + ts * u)
        return qs, points

    def _distance_jacobian_sym(self, U: ca.SX, qs: list[ca.SX], points: list[list[ca.SX]], nrm: ca.SX) -> ca.SX:
        """d d_{m,i} / d U for the Euler point model, by an adjoint recursion (rows ordered (i, m)).

        Same derivative as ``ca.jacobian`` (the reference path uses that), written out: with
        ``A_t = I + Ts [Omega_t]x`` and ``lambda_{i,t} = n^T A_{i-1} .. A_t``, input u_l acts on
        p_{l+1} directly (``Ts Jp_l``) and on every later step through q (``Ts^2 dv/dq``), so
        ``G_i[l] = lambda_{i,l+1} Ts Jp_l + sum_{t=l+1}^{i-1} lambda_{i,t+1} Ts^2 Vq_t``. About a
        third of the operations of generic forward AD through the recursion.
        """
        p = self.params
        N, nu, ts = p.N, self.n_u, p.ts_s
        world = [self.robot.world_axes_sym(qs[i]) for i in range(N)]
        rows: list[ca.SX] = [None] * (N * self.n_points)  # type: ignore[list-item]
        for m, link in enumerate(self.point_links):
            f = int(self.robot.link_frames[int(link)])
            n_row = nrm[3 * m: 3 * m + 3].T
            A, Jp, Vq = [], [], []
            for t in range(N):
                axes, origins = world[t]
                u = U[nu * t: nu * (t + 1)]
                pt = points[m][t]
                omega = sum((u[j] * axes[j] for j in range(f)), ca.SX.zeros(3))
                A.append(ca.SX.eye(3) + ts * ca.skew(omega))
                Jp.append(ca.horzcat(*[ca.cross(axes[j], pt - origins[j]) if j < f else ca.SX.zeros(3) for j in range(nu)]))
                cols = []
                for k in range(nu):
                    col = ca.SX.zeros(3)
                    for j in range(k + 1, f):
                        col += u[j] * (ca.cross(ca.cross(axes[k], axes[j]), pt - origins[j])
                                       - ca.cross(axes[j], ca.cross(axes[k], origins[j] - origins[k])))
                    cols.append(col)
                Vq.append(ca.horzcat(*cols))
            for i in range(1, N + 1):
                blocks = [ca.SX(1, nu) for _ in range(N)]  # structurally zero for l >= i
                lam = n_row  # lambda_{i,l+1}, starting at l = i - 1
                acc = ca.SX.zeros(1, nu)
                for l in range(i - 1, -1, -1):
                    blocks[l] = ts * ca.mtimes(lam, Jp[l]) + acc
                    acc = acc + ts * ts * ca.mtimes(lam, Vq[l])
                    lam = ca.mtimes(lam, A[l])
                rows[(i - 1) * self.n_points + m] = ca.horzcat(*blocks)
        return ca.vertcat(*rows)

    def _build(self) -> None:
        p = self.params
        N, nu, M, ts = p.N, self.n_u, self.n_points, p.ts_s
        lim = self.robot.limits
        n_var = (nu + 1) * N
        self.n_var = n_var

        Ubar = ca.SX.sym("Ubar", nu * N)  # linearisation point
        q0 = ca.SX.sym("q0", nu)
        xd = ca.SX.sym("xd", 3)
        uref = ca.SX.sym("uref", nu * N)  # previous plan aligned in time (Delta u)
        ulast = ca.SX.sym("ulast", nu)
        ulast2 = ca.SX.sym("ulast2", nu)
        P0 = ca.SX.sym("P0", 3 * M)
        nrm = ca.SX.sym("nrm", 3 * M)
        d0 = ca.SX.sym("d0", M)
        dlb = ca.SX.sym("dlb")
        params_in = [q0, xd, uref, ulast, ulast2, P0, nrm, d0, dlb]

        qs, points = self._predict_sym(Ubar, q0, P0)
        # Tracking residuals and their Gauss-Newton linearisation.
        res = ca.vertcat(*[
            np.sqrt(p.Q) * (ca.mtimes(self.robot.jacobian_sym(qs[i]), Ubar[nu * i: nu * (i + 1)]) - xd)
            for i in range(N)
        ])
        E = ca.jacobian(res, Ubar)
        # Predicted distances d_{m,i}, i = 1..N, ordered (i, m).
        dist = ca.vertcat(*[
            d0[m] + ca.dot(nrm[3 * m: 3 * m + 3], points[m][i] - points[m][0])
            for i in range(1, N + 1) for m in range(M)
        ]) if M else ca.SX(0, 1)
        G = ca.jacobian(dist, Ubar) if M else ca.SX(0, nu * N)

        # Hessian and gradient of the QP in z = [U, eps].
        H_uu = 2.0 * (ca.mtimes(E.T, E) + p.R * ca.SX.eye(nu * N))
        g_u = 2.0 * (ca.mtimes(E.T, res - ca.mtimes(E, Ubar)) - p.R * uref)
        H = ca.blockcat([[H_uu, ca.SX.zeros(nu * N, N)], [ca.SX.zeros(N, nu * N), 2.0 * p.S * ca.SX.eye(N)]])
        g = ca.vertcat(g_u, ca.SX.zeros(N))

        # Linear constraint rows (numeric matrices) and their bounds.
        lower_tri = np.kron(np.tril(np.ones((N, N))), np.eye(nu))
        diff1 = np.kron(np.eye(N) - np.eye(N, k=-1), np.eye(nu))
        diff2 = np.kron(np.eye(N) - 2.0 * np.eye(N, k=-1) + np.eye(N, k=-2), np.eye(nu))
        zeros_eps = np.zeros((nu * N, N))
        A_pos = np.hstack([ts * lower_tri, zeros_eps])
        A_acc = np.hstack([diff1, zeros_eps])
        A_jerk = np.hstack([diff2, zeros_eps])
        q0_rep = ca.repmat(q0, N, 1)
        first = ca.vertcat(ulast, ca.SX.zeros(nu * (N - 1)))
        second_1 = ca.vertcat(-2.0 * ulast + ulast2, ulast, ca.SX.zeros(nu * (N - 2)))
        a_step = ca.DM(np.tile(lim.a_max * ts, N))
        j_step = ca.DM(np.tile(lim.j_max * ts ** 2, N))
        eps_sel = np.kron(np.eye(N), np.ones((M, 1)))  # eps_{i-1} enters every row of step i
        A_dist = ca.horzcat(G, ca.DM(eps_sel)) if M else ca.SX(0, n_var)

        A = ca.vertcat(ca.DM(A_pos), ca.DM(A_acc), ca.DM(A_jerk), A_dist)
        inf = np.inf
        lba = ca.vertcat(
            ca.DM(np.tile(lim.q_min, N)) - q0_rep, first - a_step, -second_1 - j_step,
            (dlb - dist + ca.mtimes(G, Ubar)) if M else ca.SX(0, 1),
        )
        uba = ca.vertcat(
            ca.DM(np.tile(lim.q_max, N)) - q0_rep, first + a_step, -second_1 + j_step,
            ca.DM.ones(M * N) * inf if M else ca.SX(0, 1),
        )
        self._lbx = np.concatenate([-np.tile(lim.v_max, N), np.zeros(N)])
        self._ubx_u = np.tile(lim.v_max, N)

        self._qp_data = ca.Function("qp_data", [Ubar, *params_in], [H, g, A, lba, uba])
        self._predict = ca.Function("predict", [Ubar, q0, P0, nrm, d0], [dist, ca.horzcat(*qs)])
        self._predict_buf = bind_buffers(self._predict)
        self.n_con = A.shape[0]
        G_adj = self._distance_jacobian_sym(Ubar, qs, points, nrm) if M else G
        self._lin = ca.Function("linearise", [Ubar, *params_in], [res, E, dist, G_adj], {"cse": True})
        self._param_shapes = [x.sparsity().shape for x in params_in]
        self._A_const = np.vstack([A_pos, A_acc, A_jerk])
        self._eps_sel = eps_sel
        self.reset()
        if p.formulation == "nlp":
            self._build_nlp(Ubar, params_in, res, dist, lba, uba, np.vstack([A_pos, A_acc, A_jerk]), eps_sel)

    def _build_nlp(self, Ubar, params_in, res, dist, lba, uba, A_lin, eps_sel) -> None:
        """The same MPC as a nonlinear program for IPOPT: nonlinear tracking residuals and
        point predictions (Eq. 14) instead of their linearisation; what one writes first."""
        p = self.params
        N, nu, M = p.N, self.n_u, self.n_points
        nU = nu * N
        eps = ca.SX.sym("eps", N)
        uref = params_in[2]
        dlb = params_in[-1]
        z = ca.vertcat(Ubar, eps)
        f = ca.sumsqr(res) + p.R * ca.sumsqr(Ubar - uref) + p.S * ca.sumsqr(eps)
        g = ca.vertcat(ca.mtimes(ca.DM(A_lin), z), dist + ca.mtimes(ca.DM(eps_sel), eps))
        par = ca.vertcat(*params_in)
        opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "error_on_fail": False,
                "ipopt.tol": 1e-8, "ipopt.warm_start_init_point": "yes"}
        self._nlp = ca.nlpsol("mpc_nlp", "ipopt", {"x": z, "p": par, "f": f, "g": g}, opts)
        n_lin = A_lin.shape[0]
        lbg = ca.vertcat(lba[:n_lin], ca.repmat(dlb, M * N, 1))
        ubg = ca.vertcat(uba[:n_lin], ca.DM.ones(M * N) * np.inf)
        self._nlp_bounds = ca.Function("nlp_bounds", params_in, [par, lbg, ubg])
        del nU

    def reset(self) -> None:
        """Fresh solver instances and multipliers: a run must not depend on the runs before it
        (qpOASES hot-starts from the last problem it solved)."""
        with quiet_stdout():  # qpOASES prints its licence banner on first use
            self._qp = self._make_qp("mpc_qp", ca.Sparsity.dense(self.n_var, self.n_var),
                                     ca.Sparsity.dense(self.n_con, self.n_var))
            self._build_fused()
        self._lam_x = np.zeros(self.n_var)
        self._lam_a = np.zeros(self.n_con)

    def _make_qp(self, name: str, h_sparsity: ca.Sparsity, a_sparsity: ca.Sparsity, solver: str | None = None) -> ca.Function:
        solver = solver or self.params.solver
        if solver == "ipopt":
            return ca.qpsol(name, "nlpsol", {"h": h_sparsity, "a": a_sparsity},
                            {"nlpsol": "ipopt", "nlpsol_options": _solver_options("ipopt"), "error_on_fail": False})
        return ca.conic(name, solver, {"h": h_sparsity, "a": a_sparsity}, _solver_options(solver))

    def _build_fused(self) -> None:
        """The fused step with the main solver, its buffers bound; the fallback's is built on
        the first failure only."""
        p = self.params
        self._fused = self._fused_function(p.solver)
        self._fused(np.zeros(self.n_u * p.N), *[np.zeros(shape) for shape in self._param_shapes],
                    np.ones(self.n_var), np.zeros(self.n_var), np.zeros(self.n_var), np.zeros(self.n_con))
        # Bind numpy arrays to the inputs and outputs (see _solve_fast).
        self._buf, self._buf_eval, self._buf_in, self._buf_out = bind_buffers(self._fused)
        self._buf_in[9][:] = p.distance_lower_bound
        self._buf_in[10][:] = np.concatenate([self._ubx_u, np.full(p.N, p.eps_ub)])
        self._fallback_buf: tuple | None = None
        self._qp(h=ca.DM.eye(self.n_var), lbx=-1.0, ubx=1.0, lba=-1.0, uba=1.0)

    def _fused_function(self, solver: str) -> ca.Function:
        """One MX function: SX linearisation (shared subexpressions), then the QP's products as
        sparse matrix operations and the QP solve, all inside CasADi. The solver is created with
        the matrices' own sparsity: it receives the same numbers as a dense one, in about half
        the time (bench)."""
        p = self.params
        N, nu, M = p.N, self.n_u, self.n_points
        nU = nu * N
        ub = ca.MX.sym("Ubar", nU)
        pars = [ca.MX.sym(f"p{i}", *shape) for i, shape in enumerate(self._param_shapes)]
        q0, xd, uref, ulast, ulast2, P0, nrm, d0, dlb = pars
        ubx = ca.MX.sym("ubx", self.n_var)
        x0 = ca.MX.sym("x0", self.n_var)
        lam_x0 = ca.MX.sym("lam_x0", self.n_var)
        lam_a0 = ca.MX.sym("lam_a0", self.n_con)
        r, Em, dm, Gm = self._lin(ub, *pars)
        H = ca.diagcat(2.0 * (ca.mtimes(Em.T, Em) + p.R * ca.DM.eye(nU)), 2.0 * p.S * ca.DM.eye(N))
        g = ca.vertcat(2.0 * (ca.mtimes(Em.T, r - ca.mtimes(Em, ub)) - p.R * uref), ca.DM.zeros(N))
        # Structural zeros stay out of the matrices.
        A = ca.vertcat(ca.sparsify(ca.DM(self._A_const)), ca.horzcat(Gm, ca.sparsify(ca.DM(self._eps_sel))))
        lim = self.robot.limits
        q_rep = ca.repmat(q0, N, 1)
        first = ca.vertcat(ulast, ca.DM.zeros(nu * (N - 1)))
        second = ca.vertcat(-2.0 * ulast + ulast2, ulast, ca.DM.zeros(nu * (N - 2)))
        a_step = ca.DM(np.tile(lim.a_max * p.ts_s, N))
        j_step = ca.DM(np.tile(lim.j_max * p.ts_s ** 2, N))
        lba = ca.vertcat(ca.DM(np.tile(lim.q_min, N)) - q_rep, first - a_step, -second - j_step,
                         dlb - dm + ca.mtimes(Gm, ub))
        uba = ca.vertcat(ca.DM(np.tile(lim.q_max, N)) - q_rep, first + a_step, -second + j_step,
                         ca.DM.ones(M * N) * np.inf)
        self.h_sparsity, self.a_sparsity = H.sparsity(), A.sparsity()
        qp = self._make_qp(f"mpc_qp_fused_{solver}", self.h_sparsity, self.a_sparsity, solver)
        sol = qp(h=H, g=g, a=A, lba=lba, uba=uba, lbx=ca.DM(self._lbx), ubx=ubx, x0=x0,
                 lam_x0=lam_x0, lam_a0=lam_a0)
        return ca.Function(f"mpc_step_{solver}", [ub, *pars, ubx, x0, lam_x0, lam_a0],
                           [sol["x"], sol["lam_x"], sol["lam_a"]])

    # ------------------------------------------------------------------ numeric step

    def solve(
        self,
        q: np.ndarray,
        xd: np.ndarray,
        plan_shifted: np.ndarray,
        u_last: np.ndarray,
        u_last2: np.ndarray,
        points: PointSet,
    ) -> QPResult:
        """Solve the step's QP(s), linearised around ``plan_shifted`` ((N, 3), also the Delta-u reference)."""
        p = self.params
        N = p.N
        ubar = plan_shifted.reshape(-1)
        if self.fast and p.formulation == "rti":
            return self._solve_fast(q, xd, ubar, u_last, u_last2, points)
        uref = ubar.copy()
        args = (
            q, xd, uref, u_last, u_last2,
            points.points_world.reshape(-1), points.normals.reshape(-1), points.distances_m,
            p.distance_lower_bound,
        )
        ubx = np.concatenate([self._ubx_u, np.full(N, p.eps_ub)])
        z0 = np.concatenate([ubar, np.zeros(N)])
        if p.formulation == "nlp":
            return self._solve_nlp(args, z0, ubx)
        success, status = True, "ok"
        build_s = solve_s = 0.0
        for _ in range(p.sqp_iterations):
            t0 = time.perf_counter()
            H, g, A, lba, uba = self._qp_data(ubar, *args)
            t1 = time.perf_counter()
            qp_args = dict(h=H, g=g, a=A, lba=lba, uba=uba, lbx=self._lbx, ubx=ubx, x0=z0,
                           lam_x0=self._lam_x, lam_a0=self._lam_a)
            if self.recorder is not None:
                self.recorder.append(qp_args)
            sol = self._qp(**qp_args)
            stats = self._qp.stats()
            build_s += t1 - t0
            solve_s += time.perf_counter() - t1
            success = bool(stats.get("success", False))
            status = str(stats.get("return_status", "unknown"))
            if not success:
                break
            z0 = np.asarray(sol["x"]).ravel()
            self._lam_x = np.asarray(sol["lam_x"]).ravel()
            self._lam_a = np.asarray(sol["lam_a"]).ravel()
            ubar = z0[: self.n_u * N]
        if not success:
            self._lam_x[:] = 0.0
            self._lam_a[:] = 0.0
        return QPResult(z0[: self.n_u * N].reshape(N, self.n_u), z0[self.n_u * N:], success, status,
                        1e3 * build_s, 1e3 * solve_s)

    def _solve_fast(self, q: np.ndarray, xd: np.ndarray, ubar: np.ndarray, u_last: np.ndarray,
                    u_last2: np.ndarray, points: PointSet) -> QPResult:
        """The fused step through CasADi's buffer interface: numpy arrays are bound to the
        function's inputs and outputs once, so a call converts nothing."""
        N, nU = self.params.N, self.n_u * self.params.N
        (b_ub, b_q, b_xd, b_uref, b_ul, b_ul2, b_P, b_n, b_d, _dlb, _ubx, b_x0, b_lx, b_la) = self._buf_in
        o_x, o_lx, o_la = self._buf_out
        b_ub[:] = ubar
        b_q[:] = q
        b_xd[:] = xd
        b_uref[:] = ubar
        b_ul[:] = u_last
        b_ul2[:] = u_last2
        b_P[:] = points.points_world.reshape(-1)
        b_n[:] = points.normals.reshape(-1)
        b_d[:] = points.distances_m
        b_x0[:nU] = ubar
        b_x0[nU:] = 0.0
        t0 = time.perf_counter()
        success, status, fallback = True, "ok", False
        z = b_x0.copy()
        for _ in range(self.params.sqp_iterations):
            self._buf_eval()
            success, status = self._fused_status()
            if not success:
                fallback_z = self._solve_fallback()
                if fallback_z is not None:  # solved; the main solver restarts cold next step
                    z, success, fallback = fallback_z, True, True
                    b_lx[:] = 0.0
                    b_la[:] = 0.0
                break
            z = o_x.copy()
            b_lx[:] = o_lx
            b_la[:] = o_la
            b_ub[:] = z[:nU]
            b_x0[:] = z
        if not success:
            b_lx[:] = 0.0
            b_la[:] = 0.0
        return QPResult(z[:nU].reshape(N, self.n_u), z[nU:], success, status, 0.0, 1e3 * (time.perf_counter() - t0),
                        fallback)

    def _solve_fallback(self) -> np.ndarray | None:
        """The QP of the last fused evaluation (same inputs) with the fallback solver, from a cold
        start; its solution, or None when there is no fallback or it fails too."""
        name = self.params.fallback_solver
        if name is None or name == self.params.solver:
            return None
        if self._fallback_buf is None:
            with quiet_stdout():
                self._fallback_fn = self._fused_function(name)
            self._fallback_buf = bind_buffers(self._fallback_fn)
        buf, evaluate, inputs, outputs = self._fallback_buf
        for dst, src in zip(inputs, self._buf_in):
            dst[:] = src
        inputs[-2][:] = 0.0  # lam_x0: no multipliers from the failed solver
        inputs[-1][:] = 0.0  # lam_a0
        evaluate()
        stats = buf.stats()
        return outputs[0].copy() if bool(stats.get("success", False)) else None

    def _fused_status(self) -> tuple[bool, str]:
        """Success and status of the last fused evaluation. qpOASES reports failure in the
        return code, which costs nothing to read; the statistics dict costs ~10-40 us, so it is
        only read on failure, or for the solvers whose return code is 0 even when they fail."""
        if self.params.solver == "qpoases" and self._buf.ret() == 0:
            return True, "ok"
        stats = self._buf.stats()
        return bool(stats.get("success", False)), str(stats.get("return_status", "unknown"))

    def _solve_nlp(self, args: tuple, z0: np.ndarray, ubx: np.ndarray) -> QPResult:
        N = self.params.N
        t0 = time.perf_counter()
        par, lbg, ubg = self._nlp_bounds(*args)
        sol = self._nlp(x0=z0, p=par, lbx=self._lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        stats = self._nlp.stats()
        z = np.asarray(sol["x"]).ravel()
        return QPResult(z[: self.n_u * N].reshape(N, self.n_u), z[self.n_u * N:], bool(stats.get("success", False)),
                        str(stats.get("return_status", "unknown")), 0.0, 1e3 * (time.perf_counter() - t0))

    def predicted_distances(self, q: np.ndarray, plan: np.ndarray, points: PointSet) -> tuple[np.ndarray, np.ndarray]:
        """Distances the model predicts for every point and step i = 1..N ((N, M)), and q_0..q_N
        ((N + 1, 3)); through buffers bound once, as the fused step."""
        _, evaluate, (b_u, b_q, b_P, b_n, b_d), (o_d, o_q) = self._predict_buf
        b_u[:] = plan.reshape(-1)
        b_q[:] = q
        b_P[:] = points.points_world.reshape(-1)
        b_n[:] = points.normals.reshape(-1)
        b_d[:] = points.distances_m
        evaluate()
        return o_d.reshape(self.params.N, self.n_points).copy(), o_q.reshape(self.params.N + 1, self.n_u).copy()
