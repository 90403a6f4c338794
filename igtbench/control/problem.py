"""The MPC problem of Eq. 16, independent of how it is solved.

Decision variables are ``z = [u_0 .. u_{N-1}, eps_0 .. eps_{N-1}]``. The problem is nonlinear
only through ``J(q_i)`` and the point Jacobians; the solver paths (:mod:`igtbench.control.mpc`)
linearise it around the previous plan shifted by one sample (Gauss-Newton for the tracking term),
or hand it to IPOPT whole.

Cost: ``sum_i ||J(q_i) u_i - x_d||_Q^2 + ||u_i - u_{i|k-1}||_R^2 + S eps_i^2``. The paper's
``Delta u_{i|k} = u_{i|k} - u_{i|k-1}`` is aligned in absolute time: ``u_{i|k-1}`` is the input the
previous plan had for the same instant, i.e. its entry i + 1 (the last one repeated).

Constraints, for i = 1..N (state i is the first that the inputs move): joint positions; joint
velocities (bounds on u); accelerations ``(u_i - u_{i-1}) / Ts`` and jerks, both including the
inputs applied in the last two samples; ``0 <= eps <= eps_ub``; and for every tracked point m
``d_lb - eps_{i-1} <= d(k) + n^T (p_{m,i} - p_m(k))`` (Eq. 4/5), where the point moves with its
link, ``p_{i+1} = p_i + Ts Jp(q_i, p_i) u_i`` (Eq. 14).

:class:`MPCProblem` writes the cost and the constraint rows and bounds once, for CasADi's SX and
MX alike, so the three formulations cannot drift apart.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, TypeVar

import casadi as ca
import numpy as np
from pydantic import Field, model_validator

from igtbench.config import StrictModel
from igtbench.control.solvers import fallback_solvers, step_solvers
from igtbench.defaults import SAMPLE_TIME_S
from igtbench.model.robot import Robot

Sym = TypeVar("Sym", ca.SX, ca.MX)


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
    def _check(self) -> MPCParams:
        if self.solver not in step_solvers():
            raise ValueError(f"solver must be one of {', '.join(step_solvers())}, got '{self.solver}'")
        if self.fallback_solver is not None and self.fallback_solver not in fallback_solvers():
            raise ValueError(f"fallback_solver must be one of {', '.join(fallback_solvers())} or null, "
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
class PairSet:
    """The robot's self pairs of one step (:mod:`igtbench.model.self_collision`): both witness
    points, the signed distance and the unit normal from b toward a."""

    points_a: np.ndarray  # (P, 3)
    points_b: np.ndarray  # (P, 3)
    distances_m: np.ndarray  # (P,)
    normals: np.ndarray  # (P, 3)


class MPCProblem:
    """Eq. 16 for a fixed robot, horizon and set of tracked-point links: the point prediction,
    its distance Jacobian, and the QP's cost and constraints as expressions of their inputs."""

    def __init__(self, robot: Robot, point_links: np.ndarray, params: MPCParams,
                 pair_links: np.ndarray | None = None) -> None:
        """``pair_links``: (P, 2) links of the constrained self pairs (-1: the static base),
        whose rows follow the obstacle points' (ordered (i, pair))."""
        self.robot = robot
        self.params = params
        self.point_links = np.asarray(point_links, dtype=int)
        self.n_points = len(self.point_links)
        self.pair_links = np.zeros((0, 2), dtype=int) if pair_links is None else np.asarray(pair_links, dtype=int)
        self.n_pairs = len(self.pair_links)
        self.n_u = robot.n_joints
        N, nu, ts = params.N, self.n_u, params.ts_s
        self.n_var = (nu + 1) * N
        # The rows that do not depend on the state: positions (sums of inputs), accelerations and
        # jerks (first and second differences), with zero columns for the slacks.
        lower_tri = np.kron(np.tril(np.ones((N, N))), np.eye(nu))
        diff1 = np.kron(np.eye(N) - np.eye(N, k=-1), np.eye(nu))
        diff2 = np.kron(np.eye(N) - 2.0 * np.eye(N, k=-1) + np.eye(N, k=-2), np.eye(nu))
        zeros_eps = np.zeros((nu * N, N))
        self.A_const = np.vstack([np.hstack([ts * lower_tri, zeros_eps]), np.hstack([diff1, zeros_eps]),
                                  np.hstack([diff2, zeros_eps])])
        # eps_{i-1} enters every distance row of step i (the points', then the pairs').
        self.eps_sel = np.vstack([np.kron(np.eye(N), np.ones((self.n_points, 1))),
                                  np.kron(np.eye(N), np.ones((self.n_pairs, 1)))])
        self.n_dist_rows = (self.n_points + self.n_pairs) * N
        self.n_con = self.A_const.shape[0] + self.n_dist_rows
        lim = robot.limits
        self.lbx = np.concatenate([-np.tile(lim.v_max, N), np.zeros(N)])
        self.ubx = np.concatenate([np.tile(lim.v_max, N), np.full(N, params.eps_ub)])

    def predict_sym(self, U: ca.SX, q0: ca.SX, P0: ca.SX,
                    links: np.ndarray | None = None) -> tuple[list[ca.SX], list[list[ca.SX]]]:
        """Joint states q_0..q_N and point positions p_{m,0..N} under inputs U (Eq. 14), for the
        tracked points (or points on ``links``)."""
        ts, nu, N = self.params.ts_s, self.n_u, self.params.N
        links = self.point_links if links is None else links
        qs = [q0]
        points = [[P0[3 * m: 3 * m + 3]] for m in range(len(links))]
        for i in range(N):
            u = U[nu * i: nu * (i + 1)]
            for m, link in enumerate(links):
                p = points[m][-1]
                points[m].append(p + ts * ca.mtimes(self.robot.point_jacobian_sym(qs[-1], int(link), p), u))
            qs.append(qs[-1] + ts * u)
        return qs, points

    def pair_distances_sym(self, U: ca.SX, q0: ca.SX, S0: ca.SX, snrm: ca.SX, sd0: ca.SX,
                           adjoint: bool = True) -> tuple[ca.SX, ca.SX]:
        """The self pairs' linearised distances at steps i = 1..N (rows ordered (i, pair)) and
        their Jacobian in U: ``d(k) + n^T (p_a,i - p_a(k)) + (-n)^T (p_b,i - p_b(k))``, each
        witness point moving with its link (Eq. 14) as a tracked point with the normal toward
        the other, so the row's Jacobian is the sum of the two points' rows (the difference of
        their point Jacobians along n), by :meth:`distance_jacobian_sym`'s adjoint recursion
        (``adjoint=False``: generic AD). A point on the static base stays where it is."""
        N = self.params.N
        sides: list[tuple[int, int, int]] = []  # (pair, side, link) of the moving witness points
        for k, (a, b) in enumerate(self.pair_links):
            sides += [(k, s, int(link)) for s, link in ((0, a), (1, b)) if link >= 0]
        links = np.array([link for _, _, link in sides], dtype=int)
        P0 = ca.vertcat(*[S0[6 * k + 3 * s: 6 * k + 3 * s + 3] for k, s, _ in sides])
        nrm = ca.vertcat(*[(1.0 if s == 0 else -1.0) * snrm[3 * k: 3 * k + 3] for k, s, _ in sides])
        qs, points = self.predict_sym(U, q0, P0, links)
        S = len(sides)
        side_d = [[ca.dot(nrm[3 * m: 3 * m + 3], points[m][i] - points[m][0]) for m in range(S)] for i in range(N + 1)]
        dist = ca.vertcat(*[sd0[k] + sum((side_d[i][m] for m in range(S) if sides[m][0] == k), ca.SX(0))
                            for i in range(1, N + 1) for k in range(self.n_pairs)])
        if not adjoint:
            return dist, ca.jacobian(dist, U)
        G_sides = self.distance_jacobian_sym(U, qs, points, nrm, links)  # rows (i, side)
        rows = [sum((G_sides[(i - 1) * S + m, :] for m in range(S) if sides[m][0] == k), ca.SX(1, U.numel()))
                for i in range(1, N + 1) for k in range(self.n_pairs)]
        return dist, ca.vertcat(*rows)

    def distance_jacobian_sym(self, U: ca.SX, qs: list[ca.SX], points: list[list[ca.SX]], nrm: ca.SX,
                              links: np.ndarray | None = None) -> ca.SX:
        """d d_{m,i} / d U for the Euler point model, by an adjoint recursion (rows ordered (i, m)).

        Same derivative as ``ca.jacobian`` (the reference path uses that), written out: with
        ``A_t = I + Ts [Omega_t]x`` and ``lambda_{i,t} = n^T A_{i-1} .. A_t``, input u_l acts on
        p_{l+1} directly (``Ts Jp_l``) and on every later step through q (``Ts^2 dv/dq``), so
        ``G_i[l] = lambda_{i,l+1} Ts Jp_l + sum_{t=l+1}^{i-1} lambda_{i,t+1} Ts^2 Vq_t``. About a
        third of the operations of generic forward AD through the recursion.
        """
        p = self.params
        N, nu, ts = p.N, self.n_u, p.ts_s
        links = self.point_links if links is None else links
        n_points = len(links)
        world = [self.robot.world_axes_sym(qs[i]) for i in range(N)]
        rows: list[ca.SX] = [None] * (N * n_points)  # type: ignore[list-item]
        for m, link in enumerate(links):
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
                for l in range(i - 1, -1, -1):  # noqa: E741 (l: the step index of the docstring's G_i[l])
                    blocks[l] = ts * ca.mtimes(lam, Jp[l]) + acc
                    acc = acc + ts * ts * ca.mtimes(lam, Vq[l])
                    lam = ca.mtimes(lam, A[l])
                rows[(i - 1) * n_points + m] = ca.horzcat(*blocks)
        return ca.vertcat(*rows)

    def cost(self, res: Sym, E: Sym, ubar: Sym, uref: Sym) -> tuple[Sym, Sym]:
        """Hessian and gradient of the QP in z = [U, eps], Gauss-Newton on the residuals ``res``
        (Jacobian ``E``) at the linearisation point ``ubar``."""
        p = self.params
        nU = self.n_u * p.N
        H = ca.diagcat(2.0 * (ca.mtimes(E.T, E) + p.R * ca.DM.eye(nU)), 2.0 * p.S * ca.DM.eye(p.N))
        g = ca.vertcat(2.0 * (ca.mtimes(E.T, res - ca.mtimes(E, ubar)) - p.R * uref), ca.DM.zeros(p.N))
        return H, g

    def constraint_matrix(self, G: Sym) -> Sym | ca.DM:
        """The constraint rows: the constant ones, then the linearised distances ``G`` (with
        their slacks); structural zeros stay out."""
        const = ca.sparsify(ca.DM(self.A_const))
        if not self.n_dist_rows:
            return const
        return ca.vertcat(const, ca.horzcat(G, ca.sparsify(ca.DM(self.eps_sel))))

    def constraint_bounds(self, q0: Sym, ulast: Sym, ulast2: Sym, dlb: Sym, dist: Sym, G: Sym,
                          ubar: Sym) -> tuple[Sym, Sym]:
        """Lower and upper bounds of :meth:`constraint_matrix`'s rows: joint positions around
        ``q0``, accelerations and jerks including the inputs applied in the last two samples, and
        ``d_lb`` on the distances ``dist`` linearised at ``ubar`` (rows ordered (i, m))."""
        p = self.params
        N, nu, ts = p.N, self.n_u, p.ts_s
        lim = self.robot.limits
        q_rep = ca.repmat(q0, N, 1)
        first = ca.vertcat(ulast, ca.DM.zeros(nu * (N - 1)))
        second = ca.vertcat(-2.0 * ulast + ulast2, ulast, ca.DM.zeros(nu * (N - 2)))
        a_step = ca.DM(np.tile(lim.a_max * ts, N))
        j_step = ca.DM(np.tile(lim.j_max * ts ** 2, N))
        lba = [ca.DM(np.tile(lim.q_min, N)) - q_rep, first - a_step, -second - j_step]
        uba: list[Sym | ca.DM] = [ca.DM(np.tile(lim.q_max, N)) - q_rep, first + a_step, -second + j_step]
        if self.n_dist_rows:
            lba.append(dlb - dist + ca.mtimes(G, ubar))
            uba.append(ca.DM.ones(self.n_dist_rows) * np.inf)
        return ca.vertcat(*lba), ca.vertcat(*uba)


class PointPrediction:
    """The linear distance model alone (Eq. 4/5 along Eq. 14): the distance every tracked point
    is predicted to have at steps i = 1..N under a plan. The MPC constrains these; Fig. 5 scores
    them against the true distances. Cheap to build (one SX function, no QP, compiled where a
    compiler is found: :mod:`igtbench.control.jit`), so a point model can be replayed on any plans
    without an MPC."""

    def __init__(self, problem: MPCProblem) -> None:
        from igtbench.control.jit import compiled
        from igtbench.control.qp import bind_buffers

        self.problem = problem
        N, nu, M = problem.params.N, problem.n_u, problem.n_points
        U = ca.SX.sym("U", nu * N)
        q0 = ca.SX.sym("q0", nu)
        P0 = ca.SX.sym("P0", 3 * M)
        nrm = ca.SX.sym("nrm", 3 * M)
        d0 = ca.SX.sym("d0", M)
        qs, points = problem.predict_sym(U, q0, P0)
        dist = ca.vertcat(*[
            d0[m] + ca.dot(nrm[3 * m: 3 * m + 3], points[m][i] - points[m][0])
            for i in range(1, N + 1) for m in range(M)
        ]) if M else ca.SX(0, 1)
        self._jit = compiled(ca.Function("predict", [U, q0, P0, nrm, d0], [dist, ca.horzcat(*qs)]))
        self._buffers = bind_buffers(self._jit.function)

    @property
    def compiled(self) -> bool:
        return self._jit.compiled

    def __call__(self, q: np.ndarray, plan: np.ndarray, points: PointSet) -> tuple[np.ndarray, np.ndarray]:
        """Predicted distances of every point at steps i = 1..N ((N, M)), and q_0..q_N ((N + 1, n_u))."""
        if self._jit.upgrade():  # gcc's build landed: the same numbers, faster
            from igtbench.control.qp import bind_buffers
            self._buffers = bind_buffers(self._jit.function)
        _, evaluate, (b_u, b_q, b_P, b_n, b_d), (o_d, o_q) = self._buffers
        b_u[:] = plan.reshape(-1)
        b_q[:] = q
        b_P[:] = points.points_world.reshape(-1)
        b_n[:] = points.normals.reshape(-1)
        b_d[:] = points.distances_m
        evaluate()
        N = self.problem.params.N
        return o_d.reshape(N, self.problem.n_points).copy(), o_q.reshape(N + 1, self.problem.n_u).copy()
