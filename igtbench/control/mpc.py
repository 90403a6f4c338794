"""The solver paths of the MPC problem (:mod:`igtbench.control.problem`), as a real-time SQP.

Each step linearises the problem around the previous plan shifted by one sample and solves one
QP; more SQP iterations are an option. All symbolic work happens once per (robot, N, point
links); a step only evaluates one CasADi function and calls the QP solver. Three paths share
one problem definition:

- :class:`FusedPath` (the default): linearisation and QP assembly in one CasADi function, whose
  output buffers are the QP solver's input buffers, so no matrix crosses into Python; a fallback
  solver takes a QP the main one fails on. The assembly is built once per controller; a run's
  reset only makes a fresh solver and solves the QP it hot-starts from (about 3 ms, where
  rebuilding the whole step takes about 10 ms a run). The linearisation is compiled C where a
  compiler is found (:mod:`igtbench.control.jit`: tcc's build at once, gcc's taken up between
  runs once its background compile lands; the same numbers, bit for bit);
- :class:`ReferencePath` (``fast=False``): the QP expanded symbolically, returned to Python, then
  solved (it times build and solve apart, and can record every QP);
- :class:`NLPPath` (``formulation: nlp``): the nonlinear MPC solved by IPOPT.

Each is a :class:`SolverPath`: ``reset``, ``solve`` and ``recover``, which solves a failed step's
QP again with its violated distance rows relaxed (``on_qp_failure: recover``; the two QP paths).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import casadi as ca
import numpy as np

from igtbench.control.dense_qp import ScreenedDenseQP
from igtbench.control.jit import JitFunction, compiled, jit_mode
from igtbench.control.problem import MPCParams, MPCProblem, PairSet, PointPrediction, PointSet
from igtbench.control.qp import QPArgs, bind_buffers, make_qp, quiet_stdout
from igtbench.control.solvers import solver_entry
from igtbench.model.robot import Robot


@dataclass
class Linearisation:
    """The symbolic part of a step that depends only on the problem's structure (robot, N, Ts,
    Q and the tracked-point links), not on S, R, eps_ub or d_lb: built once per process and
    shared by every MPC of that structure, so that a tune, which asks for a new S and eps_ub at
    every call, does not rebuild it (the largest part of an MPC's set-up)."""

    jit: JitFunction  # Ubar, q0, xd, uref, ulast, ulast2, P0, nrm, d0, dlb -> res, E, dist, G (igtbench.control.jit)
    prediction: PointPrediction
    param_shapes: list[tuple[int, int]]
    symbols: tuple[ca.SX, list[ca.SX], ca.SX, ca.SX, ca.SX, ca.SX]  # Ubar, params_in, res, E, dist, G (reference, NLP)

    @property
    def function(self) -> ca.Function:
        """Its fastest build available now (interpreted, tcc's or gcc's; the same numbers)."""
        return self.jit.function

    @property
    def compiled(self) -> bool:
        return self.jit.compiled


_LINEARISATIONS: dict[tuple, Linearisation] = {}
LINEARISATION_CACHE_SIZE = 8  # structures kept per process (a tune with N free visits many horizons)


def _structure_key(robot: Robot, point_links: np.ndarray, params: MPCParams) -> tuple:
    # The robot by its spec, which alone makes a Robot: two scenes of one robot file share.
    return (robot.spec.model_dump_json(), tuple(int(v) for v in point_links), params.N, params.ts_s, params.Q,
            jit_mode())


def _key_of(problem: MPCProblem) -> tuple:
    return (*_structure_key(problem.robot, problem.point_links, problem.params),
            tuple(map(tuple, problem.pair_links.tolist())))


def linearisation(robot: Robot, problem: MPCProblem) -> Linearisation:
    """The shared :class:`Linearisation` of ``problem``'s structure (built on first use), for
    every robot of the same spec."""
    key = _key_of(problem)
    if key in _LINEARISATIONS:
        _LINEARISATIONS[key] = _LINEARISATIONS.pop(key)  # now the most recently used
        return _LINEARISATIONS[key]
    while len(_LINEARISATIONS) >= LINEARISATION_CACHE_SIZE:
        del _LINEARISATIONS[next(iter(_LINEARISATIONS))]
    built = _build_linearisation(robot, problem)
    _LINEARISATIONS[key] = built
    return built


def _build_linearisation(robot: Robot, prob: MPCProblem) -> Linearisation:
    """The tracking residuals and their Gauss-Newton Jacobian, the predicted distances and their
    Jacobian (SX, shared subexpressions)."""
    p = prob.params
    N, nu, M = p.N, robot.n_joints, prob.n_points
    Ubar = ca.SX.sym("Ubar", nu * N)  # linearisation point
    q0 = ca.SX.sym("q0", nu)
    xd = ca.SX.sym("xd", robot.task_dim)
    uref = ca.SX.sym("uref", nu * N)  # previous plan aligned in time (Delta u)
    ulast = ca.SX.sym("ulast", nu)
    ulast2 = ca.SX.sym("ulast2", nu)
    P0 = ca.SX.sym("P0", 3 * M)
    nrm = ca.SX.sym("nrm", 3 * M)
    d0 = ca.SX.sym("d0", M)
    dlb = ca.SX.sym("dlb")
    params_in = [q0, xd, uref, ulast, ulast2, P0, nrm, d0, dlb]
    if prob.n_pairs:  # the self pairs' witness points (a then b), normals and distances
        S0, snrm, sd0 = ca.SX.sym("S0", 6 * prob.n_pairs), ca.SX.sym("snrm", 3 * prob.n_pairs), ca.SX.sym("sd0", prob.n_pairs)
        params_in += [S0, snrm, sd0]

    qs, points = prob.predict_sym(Ubar, q0, P0)
    # Tracking residuals and their Gauss-Newton linearisation.
    w_track = p.Q * robot.task.tracking_weight  # the task's units against the paper's (TaskSpec)
    res = ca.vertcat(*[
        np.sqrt(w_track) * (ca.mtimes(robot.jacobian_sym(qs[i]), Ubar[nu * i: nu * (i + 1)]) - xd)
        for i in range(N)
    ])
    w_posture = robot.task.posture_weight
    if w_posture > 0.0:  # a redundant arm's null space held by its home pose (TaskSpec)
        home = ca.DM(robot.home_q if robot.home_q is not None else np.zeros(nu))
        res = ca.vertcat(res, *[np.sqrt(w_posture) * (qs[i] - home) for i in range(1, N + 1)])
    E = ca.jacobian(res, Ubar)
    # Predicted distances d_{m,i}, i = 1..N, ordered (i, m).
    dist = ca.vertcat(*[
        d0[m] + ca.dot(nrm[3 * m: 3 * m + 3], points[m][i] - points[m][0])
        for i in range(1, N + 1) for m in range(M)
    ]) if M else ca.SX(0, 1)
    G = ca.jacobian(dist, Ubar) if M else ca.SX(0, nu * N)
    # The adjoint recursion is written for revolute joints; a robot with a prismatic one takes the
    # generic derivative (the same numbers, more operations).
    G_adj = prob.distance_jacobian_sym(Ubar, qs, points, nrm) if M and not robot.any_prismatic else G
    if prob.n_pairs:
        dist_pairs, G_pairs = prob.pair_distances_sym(Ubar, q0, S0, snrm, sd0, adjoint=not robot.any_prismatic)
        # Both paths take the pairs' adjoint Jacobian (tests check it against generic AD).
        dist, G, G_adj = ca.vertcat(dist, dist_pairs), ca.vertcat(G, G_pairs), ca.vertcat(G_adj, G_pairs)
    function = compiled(ca.Function("linearise", [Ubar, *params_in], [res, E, dist, G_adj], {"cse": True}))
    return Linearisation(function, PointPrediction(prob), [x.sparsity().shape for x in params_in],
                         (Ubar, params_in, res, E, dist, G))


@dataclass(frozen=True)
class QPResult:
    plan: np.ndarray  # (N, 3) inputs; the first is applied
    slack: np.ndarray  # (N,)
    success: bool
    status: str
    build_ms: float = 0.0
    solve_ms: float = 0.0
    fallback: bool = False  # solved by the fallback solver after the main one failed


RECOVERY_TOL = 1e-9  # relative slack added to a relaxed row's floor, so that braking meets it in floating point


def relaxed_slack_coefficients(a_nz: np.ndarray, rows: np.ndarray, cols: np.ndarray, lba: np.ndarray,
                               n_const: int, n_inputs: int, brake: np.ndarray, d_lb: float,
                               eps_ub: float) -> np.ndarray:
    """The distance rows' slack coefficients that make the QP feasible with ``brake`` applied.

    A distance row r of step i reads ``G_r U + c_r eps_i >= lba_r`` with ``c_r = 1``: its
    linearised distance ``d_r(U) = d_lb - lba_r + G_r U`` plus the slack must reach d_lb, so its
    hard floor (eps_i at eps_ub) is ``d_lb - eps_ub``. A row whose distance under the braking
    plan ``brake`` ((N, n_u), within the velocity, acceleration and jerk limits) lies below that
    floor gets ``c_r = (d_lb - d_r(brake)) / eps_ub``: its floor becomes ``d_r(brake)``, "no
    closer than braking leaves it" (at rest: no closer than now), so braking with eps at eps_ub
    meets every row and the QP is feasible. Its soft target stays d_lb, so the slack's cost S
    eps^2 keeps pushing the robot out. ``a_nz``, ``rows``, ``cols``: the constraint matrix's
    nonzeros and their triplets; returns the new values of every nonzero (the others unchanged)."""
    z = np.zeros(max(int(cols.max(initial=0)) + 1, n_inputs))
    z[:n_inputs] = brake.reshape(-1)
    in_u = cols < n_inputs
    az = np.bincount(rows[in_u], weights=a_nz[in_u] * z[cols[in_u]], minlength=len(lba))
    d_brake = d_lb - lba + az  # the linearised distance of every row under the brake (distance rows only)
    need = (d_lb - d_brake) / eps_ub * (1.0 + RECOVERY_TOL) + RECOVERY_TOL
    out = a_nz.copy()
    slack = (~in_u) & (rows >= n_const)
    out[slack] = np.maximum(a_nz[slack], need[rows[slack]])
    return out


# The linearisation's inputs after Ubar, in order (the fused assembly takes Ubar first, then
# these); with constrained self pairs their witness points, normals and distances follow.
STEP_INPUTS = ("q0", "xd", "uref", "ulast", "ulast2", "P0", "nrm", "d0", "dlb")


@dataclass(frozen=True)
class StepBuffers:
    """The fused assembly's input arrays by name, bound once and written in place each step."""

    ubar: np.ndarray
    q: np.ndarray
    xd: np.ndarray
    uref: np.ndarray
    u_last: np.ndarray
    u_last2: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    distances: np.ndarray
    d_lb: np.ndarray
    pairs: tuple[np.ndarray, ...]  # the self pairs' inputs (none without constrained pairs)

    @classmethod
    def of(cls, arrays: list[np.ndarray]) -> StepBuffers:
        ubar, q, xd, uref, u_last, u_last2, points, normals, distances, d_lb = arrays[:1 + len(STEP_INPUTS)]
        return cls(ubar, q, xd, uref, u_last, u_last2, points, normals, distances, d_lb,
                   tuple(arrays[1 + len(STEP_INPUTS):]))

    def arrays(self) -> list[np.ndarray]:
        return [self.ubar, self.q, self.xd, self.uref, self.u_last, self.u_last2, self.points, self.normals,
                self.distances, self.d_lb, *self.pairs]


@dataclass(frozen=True)
class QPBuffers:
    """A CasADi QP solver's inputs by name: the assembly's outputs (h, g, a, lba, uba), the bounds
    on z, the start and the multipliers (the solver's q and p are empty)."""

    h: np.ndarray
    g: np.ndarray
    a: np.ndarray
    lba: np.ndarray
    uba: np.ndarray
    lbx: np.ndarray
    ubx: np.ndarray
    x0: np.ndarray
    lam_x0: np.ndarray
    lam_a0: np.ndarray

    def inputs(self) -> list[np.ndarray]:
        """Every input in the solver's order (h .. lam_a0, q, p)."""
        return [*self.data(), self.x0, self.lam_x0, self.lam_a0, np.zeros(0), np.zeros(0)]

    def cold_inputs(self) -> list[np.ndarray]:
        """The same inputs with multipliers of its own, always zero: a solver that re-solves a
        failed step's QP gets none from the solver that failed."""
        return [*self.data(), self.x0, np.zeros(len(self.lam_x0)), np.zeros(len(self.lam_a0)), np.zeros(0),
                np.zeros(0)]

    def data(self) -> list[np.ndarray]:
        """The QP itself: h, g, a, lba, uba, lbx, ubx."""
        return [self.h, self.g, self.a, self.lba, self.uba, self.lbx, self.ubx]


@dataclass(frozen=True)
class BoundSolver:
    """A CasADi QP solver on bound arrays (:func:`bind_buffers`); outputs x, cost, lam_a, lam_x."""

    buffer: Any
    evaluate: Callable[[], None]
    inputs: list[np.ndarray]
    outputs: list[np.ndarray]

    @classmethod
    def bind(cls, solver: ca.Function, inputs: list[np.ndarray]) -> BoundSolver:
        return cls(*bind_buffers(solver, dict(enumerate(inputs))))


@dataclass(frozen=True)
class StepData:
    """One step's numbers, as every solver path takes them."""

    q: np.ndarray
    xd: np.ndarray
    ubar: np.ndarray  # the previous plan shifted by one sample, flat: linearisation point and Delta-u reference
    u_last: np.ndarray
    u_last2: np.ndarray
    points: PointSet
    pairs: tuple[np.ndarray, ...]  # the self pairs' inputs (:meth:`MPCCore._pair_args`)

    def parameters(self, d_lb: float) -> tuple[np.ndarray | float, ...]:
        """The linearisation's inputs after Ubar (:data:`STEP_INPUTS`, then the pairs')."""
        return (self.q, self.xd, self.ubar.copy(), self.u_last, self.u_last2, self.points.points_world.reshape(-1),
                self.points.normals.reshape(-1), self.points.distances_m, d_lb, *self.pairs)


@runtime_checkable
class SolverPath(Protocol):
    """One way of solving a step's MPC problem: what :class:`MPCCore` calls."""

    def reset(self) -> None:
        """Forget the run so far (solver state, multipliers)."""

    def solve(self, step: StepData) -> QPResult:
        """The step's plan."""

    def recover(self, brake: np.ndarray) -> QPResult:
        """The last solve's QP again with its violated distance rows relaxed (see :meth:`MPCCore.recover`)."""


class FusedPath:
    """The default path: linearisation and QP assembly in one CasADi function whose output
    buffers are the QP solver's input buffers, so no matrix crosses into Python; a fallback solver
    takes a QP the main one fails on. A dense solver (``core.dense``) solves the screened QP of the
    same buffers instead of a CasADi one."""

    def __init__(self, core: MPCCore) -> None:
        """The fused step's QP data: one MX function, the SX linearisation (shared
        subexpressions) then the QP's products as sparse matrix operations, on buffers bound
        once. Its outputs are the QP solver's inputs; the solver is created with the matrices'
        own sparsity (it receives the same numbers as a dense one, in about half the time: bench)."""
        self.core = core
        prob = core.problem
        ub = ca.MX.sym("Ubar", core.n_u * core.params.N)
        pars = [ca.MX.sym(f"p{i}", *shape) for i, shape in enumerate(core.linearisation.param_shapes)]
        q0, xd, uref, ulast, ulast2, P0, nrm, d0, dlb = pars[:len(STEP_INPUTS)]
        self.linearise = core.linearisation.function  # the build this path's assembly calls
        r, Em, dm, Gm = self.linearise(ub, *pars)
        H, g = prob.cost(r, Em, ub, uref)
        A = prob.constraint_matrix(Gm)
        lba, uba = prob.constraint_bounds(q0, ulast, ulast2, dlb, dm, Gm, ub)
        self.h_sparsity, self.a_sparsity = H.sparsity(), A.sparsity()
        _, self._assemble, asm_in, asm_out = self._assembly = bind_buffers(
            ca.Function("mpc_qp_data_fused", [ub, *pars], [H, g, A, lba, uba]))
        self.step = StepBuffers.of(asm_in)
        h, g_nz, a_nz, lba_v, uba_v = asm_out
        self.qp = QPBuffers(h, g_nz, a_nz, lba_v, uba_v, np.array(prob.lbx, dtype=float), np.zeros(core.n_var),
                            np.zeros(core.n_var), np.zeros(core.n_var), np.zeros(core.n_con))
        self.entry = solver_entry(core.params.solver)
        self._main: BoundSolver | None = None
        self._fallback: BoundSolver | None = None  # built on the first failure of a run
        self._recovery: BoundSolver | None = None  # on_qp_failure: recover; built on its first use in a run

    def reset(self) -> None:
        """A fresh main solver that first solves the QP of all-zero inputs, then hot-starts from it
        (qpOASES prints its licence banner on first use); a dense solver only needs the run's inputs."""
        core = self.core
        if core.dense is None:
            with quiet_stdout():
                solver = make_qp(f"mpc_qp_fused_{core.params.solver}", core.params.solver, self.h_sparsity,
                                 self.a_sparsity)
                self._main = BoundSolver.bind(solver, self.qp.inputs())
                self._solve_zero_qp()
        else:
            self._main = None
            self._set_run_inputs()
        self._fallback = None
        self._recovery = None

    def _solve_zero_qp(self) -> None:
        """Solve, through the bound buffers, the QP of all-zero inputs (d_lb 0, z <= 1), which a
        fresh main solver hot-starts the run from; then set the inputs that stay fixed over a
        run (d_lb, the bounds on z) and clear the start and the multipliers."""
        for arr in self.step.arrays():
            arr[:] = 0.0
        qp = self.qp
        qp.ubx[:] = 1.0
        qp.x0[:] = qp.lam_x0[:] = qp.lam_a0[:] = 0.0
        self._assemble()
        assert self._main is not None
        self._main.evaluate()
        self._set_run_inputs()

    def _set_run_inputs(self) -> None:
        """The inputs that stay fixed over a run: d_lb and the bounds on z; no start, no multipliers."""
        self.step.d_lb[:] = self.core.params.distance_lower_bound
        self.qp.ubx[:] = self.core.problem.ubx
        for arr in (self.qp.x0, self.qp.lam_x0, self.qp.lam_a0):
            arr[:] = 0.0

    def solve(self, data: StepData) -> QPResult:
        """The fused step through CasADi's buffer interface: numpy arrays are bound to the
        functions' inputs and outputs once, so a call converts nothing."""
        core = self.core
        N, nU = core.params.N, core.n_u * core.params.N
        b, qp = self.step, self.qp
        for buf, value in zip(b.pairs, data.pairs, strict=True):
            buf[:] = value
        b.ubar[:] = data.ubar
        b.q[:] = data.q
        b.xd[:] = data.xd
        b.uref[:] = data.ubar
        b.u_last[:] = data.u_last
        b.u_last2[:] = data.u_last2
        b.points[:] = data.points.points_world.reshape(-1)
        b.normals[:] = data.points.normals.reshape(-1)
        b.distances[:] = data.points.distances_m
        qp.x0[:nU] = data.ubar
        qp.x0[nU:] = 0.0
        t0 = time.perf_counter()
        success, status, fallback = True, "ok", False
        z = qp.x0.copy()
        for _ in range(core.params.sqp_iterations):
            self._assemble()
            if core.dense is not None:
                z, success, status = self._solve_dense()
            else:
                success, status = self._solve_main()
            if not success:
                fallback_z = self._solve_fallback()
                if fallback_z is not None:  # solved; the main solver restarts cold next step
                    z, success, fallback = fallback_z, True, True
                    qp.lam_x0[:] = 0.0
                    qp.lam_a0[:] = 0.0
                break
            if core.dense is None:
                assert self._main is not None
                o_x, _cost, o_la, o_lx = self._main.outputs
                z = o_x.copy()
                qp.lam_x0[:] = o_lx
                qp.lam_a0[:] = o_la
            b.ubar[:] = z[:nU]
            qp.x0[:] = z
        if not success:
            qp.lam_x0[:] = 0.0
            qp.lam_a0[:] = 0.0
        return QPResult(z[:nU].reshape(N, core.n_u), z[nU:], success, status, 0.0,
                        1e3 * (time.perf_counter() - t0), fallback)

    def _solve_main(self) -> tuple[bool, str]:
        """The CasADi main solver on the assembled buffers (hot-started for qpOASES); its success
        as its registry entry reads it."""
        assert self._main is not None
        self._main.evaluate()
        return self.entry.status(self._main.buffer)

    def _solve_dense(self) -> tuple[np.ndarray, bool, str]:
        """The dense solver on the screened QP of the assembled buffers (cold, guarded)."""
        assert self.core.dense is not None
        out = self.core.dense.solve_nonzeros(*self.qp.data())
        return out.z, out.success, out.status

    def _solve_fallback(self) -> np.ndarray | None:
        """The QP of the last assembly (same buffers) with the fallback solver, from a cold
        start; its solution, or None when there is no fallback or it fails too."""
        name = self.core.params.fallback_solver
        if name is None or name == self.core.params.solver:
            return None
        if self._fallback is None:
            with quiet_stdout():
                solver = make_qp(f"mpc_qp_fused_{name}", name, self.h_sparsity, self.a_sparsity)
            self._fallback = BoundSolver.bind(solver, self.qp.cold_inputs())
        self._fallback.evaluate()
        success, _ = solver_entry(name).status(self._fallback.buffer)
        return self._fallback.outputs[0].copy() if success else None

    def recover(self, brake: np.ndarray) -> QPResult:
        core, p = self.core, self.core.params
        t0 = time.perf_counter()
        nU = core.n_u * p.N
        a_nz = self.qp.a
        rows, cols = (np.asarray(v, dtype=int) for v in self.a_sparsity.get_triplet())
        original = a_nz.copy()
        a_nz[:] = relaxed_slack_coefficients(original, rows, cols, self.qp.lba, core.problem.A_const.shape[0], nU,
                                             brake, p.distance_lower_bound, p.eps_ub)
        try:
            if self._recovery is None:
                with quiet_stdout():
                    solver = make_qp("mpc_qp_recovery", core.recovery_solver, self.h_sparsity, self.a_sparsity)
                self._recovery = BoundSolver.bind(solver, self.qp.cold_inputs())
            self._recovery.evaluate()
            success, status = solver_entry(core.recovery_solver).status(self._recovery.buffer)
            z = self._recovery.outputs[0].copy()
        finally:
            a_nz[:] = original  # the shared buffers as assembled (the next step assembles afresh anyway)
        return _recovered(core, z, success, status, t0)


class ReferencePath:
    """``fast=False``: the QP expanded symbolically, returned to Python, then solved; it times
    build and solve apart and can record every QP (``core.recorder``)."""

    def __init__(self, core: MPCCore) -> None:
        self.core = core
        self._qp_data_fn: ca.Function | None = None
        self.reset()

    def reset(self) -> None:
        core = self.core
        self._qp: ca.Function | None = None  # this run's solver, made on its first use in a run
        self._recovery: ca.Function | None = None
        self._last_qp: QPArgs | None = None
        self._lam_x = np.zeros(core.n_var)
        self._lam_a = np.zeros(core.n_con)

    @property
    def _qp_data(self) -> ca.Function:
        """The QP, expanded symbolically (built on its first use)."""
        if self._qp_data_fn is None:
            prob = self.core.problem
            Ubar, params_in, res, E, dist, G = self.core.linearisation.symbols
            q0, _xd, uref, ulast, ulast2, _P0, _nrm, _d0, dlb = params_in[:len(STEP_INPUTS)]
            H, g = prob.cost(res, E, Ubar, uref)
            A = prob.constraint_matrix(G)
            lba, uba = prob.constraint_bounds(q0, ulast, ulast2, dlb, dist, G, Ubar)
            self._qp_data_fn = ca.Function("qp_data", [Ubar, *params_in], [H, g, A, lba, uba])
        return self._qp_data_fn

    def _fresh_qp(self) -> ca.Function:
        """This run's dense solver, hot-starting from a trivial QP (a fresh qpOASES costs about
        3 ms on its first solve, so a fast run does not make one)."""
        with quiet_stdout():
            self._qp = qp = self.core.fresh_qp_solver("mpc_qp")
            qp(h=ca.DM.eye(self.core.n_var), lbx=-1.0, ubx=1.0, lba=-1.0, uba=1.0)
        return qp

    def solve(self, data: StepData) -> QPResult:
        core, p = self.core, self.core.params
        N = p.N
        ubar = data.ubar
        args = data.parameters(p.distance_lower_bound)
        ubx = core.problem.ubx
        z0 = np.concatenate([ubar, np.zeros(N)])
        success, status = True, "ok"
        build_s = solve_s = 0.0
        for _ in range(p.sqp_iterations):
            t0 = time.perf_counter()
            H, g, A, lba, uba = self._qp_data(ubar, *args)
            t1 = time.perf_counter()
            qp_args: QPArgs = dict(h=H, g=g, a=A, lba=lba, uba=uba, lbx=core.problem.lbx, ubx=ubx, x0=z0,
                                   lam_x0=self._lam_x, lam_a0=self._lam_a)
            if core.recorder is not None:
                core.recorder.append(qp_args)
            self._last_qp = qp_args
            if core.dense is not None:
                H, A = (np.asarray(ca.DM(qp_args[k])) for k in ("h", "a"))
                out = core.dense.solve(H, np.asarray(ca.DM(qp_args["g"])).ravel(), A,
                                       *(np.asarray(ca.DM(qp_args[k])).ravel() for k in ("lba", "uba", "lbx", "ubx")))
                success, status, x = out.success, out.status, out.z
            else:
                qp = self._fresh_qp() if self._qp is None else self._qp
                sol = qp(**qp_args)
                stats = qp.stats()
                success = bool(stats.get("success", False))
                status = str(stats.get("return_status", "unknown"))
                x = np.asarray(sol["x"]).ravel()
                self._lam_x = np.asarray(sol["lam_x"]).ravel()
                self._lam_a = np.asarray(sol["lam_a"]).ravel()
            build_s += t1 - t0
            solve_s += time.perf_counter() - t1
            if not success:
                break
            z0 = x
            ubar = z0[: core.n_u * N]
        if not success:
            self._lam_x[:] = 0.0
            self._lam_a[:] = 0.0
        return QPResult(z0[: core.n_u * N].reshape(N, core.n_u), z0[core.n_u * N:], success, status,
                        1e3 * build_s, 1e3 * solve_s)

    def recover(self, brake: np.ndarray) -> QPResult:
        core, p = self.core, self.core.params
        t0 = time.perf_counter()
        if self._last_qp is None:
            raise ValueError("recover: no QP has been solved in this run")
        args = dict(self._last_qp)
        A = ca.DM(args["a"])
        rows, cols = (np.asarray(v, dtype=int) for v in A.sparsity().get_triplet())
        new = relaxed_slack_coefficients(np.asarray(A.nonzeros(), dtype=float), rows, cols,
                                         np.asarray(args["lba"], dtype=float).ravel(), core.problem.A_const.shape[0],
                                         core.n_u * p.N, brake, p.distance_lower_bound, p.eps_ub)
        args["a"] = ca.DM(A.sparsity(), new)
        args["lam_x0"], args["lam_a0"] = np.zeros(core.n_var), np.zeros(core.n_con)
        if self._recovery is None:
            with quiet_stdout():
                self._recovery = make_qp("mpc_qp_recovery", core.recovery_solver,
                                         ca.Sparsity.dense(core.n_var, core.n_var),
                                         ca.Sparsity.dense(core.n_con, core.n_var))
        sol = self._recovery(**args)
        stats = self._recovery.stats()
        return _recovered(core, np.asarray(sol["x"]).ravel(), bool(stats.get("success", False)),
                          str(stats.get("return_status", "unknown")), t0)


def _recovered(core: MPCCore, z: np.ndarray, success: bool, status: str, t0: float) -> QPResult:
    """A recovery solve's result: a solution that is not finite is a failure too."""
    N = core.params.N
    ok = success and bool(np.all(np.isfinite(z)))
    return QPResult(z[:core.n_u * N].reshape(N, core.n_u), z[core.n_u * N:], ok,
                    "recovered" if ok else f"recovery failed ({status})", 0.0, 1e3 * (time.perf_counter() - t0))


class NLPPath:
    """``formulation: nlp``: the same MPC as a nonlinear program for IPOPT, with nonlinear
    tracking residuals and point predictions (Eq. 14) instead of their linearisation; what one
    writes first. The constant rows and their bounds are the QP's."""

    def __init__(self, core: MPCCore) -> None:
        self.core = core
        p, prob = core.params, core.problem
        Ubar, params_in, res, _E, dist, G = core.linearisation.symbols
        q0, _xd, uref, ulast, ulast2, _P0, _nrm, _d0, dlb = params_in[:len(STEP_INPUTS)]
        lba, uba = prob.constraint_bounds(q0, ulast, ulast2, dlb, dist, G, Ubar)
        N, M = p.N, core.n_points + prob.n_pairs
        eps = ca.SX.sym("eps", N)
        z = ca.vertcat(Ubar, eps)
        f = ca.sumsqr(res) + p.R * ca.sumsqr(Ubar - uref) + p.S * ca.sumsqr(eps)
        g = ca.vertcat(ca.mtimes(ca.DM(prob.A_const), z), dist + ca.mtimes(ca.DM(prob.eps_sel), eps))
        par = ca.vertcat(*params_in)
        opts: dict[str, Any] = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "error_on_fail": False,
                                "ipopt.tol": 1e-8, "ipopt.warm_start_init_point": "yes"}
        self._nlp = ca.nlpsol("mpc_nlp", "ipopt", {"x": z, "p": par, "f": f, "g": g}, opts)
        n_lin = prob.A_const.shape[0]
        lbg = ca.vertcat(lba[:n_lin], ca.repmat(dlb, M * N, 1))
        ubg = ca.vertcat(uba[:n_lin], ca.DM.ones(M * N) * np.inf)
        self._bounds = ca.Function("nlp_bounds", params_in, [par, lbg, ubg])

    def reset(self) -> None:
        """Nothing to forget: IPOPT starts from the shifted plan each step."""

    def solve(self, data: StepData) -> QPResult:
        core = self.core
        N = core.params.N
        t0 = time.perf_counter()
        z0 = np.concatenate([data.ubar, np.zeros(N)])
        par, lbg, ubg = self._bounds(*data.parameters(core.params.distance_lower_bound))
        sol = self._nlp(x0=z0, p=par, lbx=core.problem.lbx, ubx=core.problem.ubx, lbg=lbg, ubg=ubg)
        stats = self._nlp.stats()
        z = np.asarray(sol["x"]).ravel()
        return QPResult(z[: core.n_u * N].reshape(N, core.n_u), z[core.n_u * N:], bool(stats.get("success", False)),
                        str(stats.get("return_status", "unknown")), 0.0, 1e3 * (time.perf_counter() - t0))

    def recover(self, brake: np.ndarray) -> QPResult:
        raise ValueError("recovery needs the real-time SQP (formulation: rti)")


class MPCCore:
    """QP construction and solution for a fixed robot, horizon and set of tracked-point links:
    the shared problem and linearisation, and the solver path a step takes (:class:`FusedPath`,
    :class:`ReferencePath` or :class:`NLPPath`)."""

    def __init__(self, robot: Robot, point_links: np.ndarray, params: MPCParams, fast: bool = True,
                 pair_links: np.ndarray | None = None) -> None:
        """``fast=True`` takes the fused path (:class:`FusedPath`); ``fast=False`` the reference
        (:class:`ReferencePath`, which also times build and solve apart). ``fast`` may be switched
        between runs (the bench and the tests compare the two on one build)."""
        self.robot = robot
        self.params = params
        self.fast = fast
        self.recorder: list[QPArgs] | None = None  # reference path: keep each QP (benchmark floor)
        self.problem = MPCProblem(robot, point_links, params, pair_links)
        self.point_links = self.problem.point_links
        self.n_points = self.problem.n_points
        self.n_u = robot.n_joints
        self.n_var = self.problem.n_var
        self.n_con = self.problem.n_con
        self.linearisation = linearisation(self.robot, self.problem)
        self.prediction = self.linearisation.prediction
        self.fused = FusedPath(self)
        self.h_sparsity, self.a_sparsity = self.fused.h_sparsity, self.fused.a_sparsity
        entry = solver_entry(self.params.solver)
        # A dense solver is cold-started and keeps no state between steps: one per core, and its
        # count of guard re-solves spans the core's runs.
        self.dense: ScreenedDenseQP | None = (
            ScreenedDenseQP(entry, self.n_u, self.params.N, self.n_con, self.h_sparsity, self.a_sparsity)
            if entry.kind == "dense" else None)
        if self.dense is not None:
            self.dense.screen.check_rows(self.problem.A_const)
        self.reference = ReferencePath(self)
        self.reset()
        self.nlp = NLPPath(self) if self.params.formulation == "nlp" else None

    @property
    def path(self) -> SolverPath:
        """The path a step takes: the NLP for ``formulation: nlp``, else fused or reference by ``fast``."""
        if self.nlp is not None:
            return self.nlp
        return self.fused if self.fast else self.reference

    @property
    def compiled(self) -> bool:
        """Whether the step's linearisation runs compiled (:mod:`igtbench.control.jit`)."""
        return self.linearisation.compiled

    def reset(self) -> None:
        """Fresh solver instances and multipliers: a run must not depend on the runs before it
        (qpOASES hot-starts from the last problem it solved). Between runs the fused path takes
        up a faster build of the linearisation once one is there (the same numbers, bit for bit)."""
        self.linearisation.jit.upgrade()
        if self.fused.linearise is not self.linearisation.function:
            self.fused = FusedPath(self)
        self.fused.reset()
        self.reference.reset()

    def fresh_qp_solver(self, name: str = "qp") -> ca.Function:
        """A new QP solver of the kind and matrix sparsity the step uses: benchmarks time the bare
        solve on it with the QPs the reference path recorded (``recorder``)."""
        with quiet_stdout():
            return make_qp(name, self.params.solver, ca.Sparsity.dense(self.n_var, self.n_var),
                           ca.Sparsity.dense(self.n_con, self.n_var))

    def solve(
        self,
        q: np.ndarray,
        xd: np.ndarray,
        plan_shifted: np.ndarray,
        u_last: np.ndarray,
        u_last2: np.ndarray,
        points: PointSet,
        pairs: PairSet | None = None,
    ) -> QPResult:
        """Solve the step's QP(s), linearised around ``plan_shifted`` ((N, n), also the Delta-u
        reference); ``pairs``: the constrained self pairs' distances (the core's ``pair_links``)."""
        step = StepData(q, xd, plan_shifted.reshape(-1), u_last, u_last2, points, self._pair_args(pairs))
        return self.path.solve(step)

    def _pair_args(self, pairs: PairSet | None) -> tuple[np.ndarray, ...]:
        """The self pairs' inputs of the linearisation (none without constrained pairs)."""
        if not self.problem.n_pairs:
            return ()
        if pairs is None or len(pairs.distances_m) != self.problem.n_pairs:
            raise ValueError(f"this MPC constrains {self.problem.n_pairs} self pairs: give their distances")
        return (np.hstack([pairs.points_a, pairs.points_b]).reshape(-1), pairs.normals.reshape(-1), pairs.distances_m)

    @property
    def recovery_solver(self) -> str:
        """The solver of :meth:`recover`: the fallback solver, else daqp (a cold start either way)."""
        return self.params.fallback_solver or "daqp"

    def recover(self, brake: np.ndarray) -> QPResult:
        """The QP of the last :meth:`solve` (which failed) again, with every distance row that
        braking cannot keep above its floor relaxed to "no closer than braking leaves it"
        (:func:`relaxed_slack_coefficients`): feasible whenever ``brake`` ((N, n_u)) keeps the
        joint limits, and its slack cost pushes the robot back out. Solved from a cold start by
        :attr:`recovery_solver`; a failure here is reported as such (the caller brakes)."""
        return self.path.recover(brake)

    def predicted_distances(self, q: np.ndarray, plan: np.ndarray, points: PointSet) -> tuple[np.ndarray, np.ndarray]:
        """Distances the model predicts for every point and step i = 1..N ((N, M)), and q_0..q_N
        ((N + 1, 3)) (:class:`PointPrediction`)."""
        return self.prediction(q, plan, points)
