"""A dense dual active-set solve of the screened QP, cold-started, with a guard on the dropped rows.

The step's QP is small and dense (64 variables, a few hundred rows at N = 16), and most rows can
never bind (:mod:`igtbench.control.screen`). A dual active-set method starts from the
unconstrained minimiser and adds only the rows it needs, so on the screened QP it takes a few
iterations from a cold start, without the previous step's multipliers that qpOASES's hot start
carries. After each solve the guard checks the dropped rows at the solution; if any is violated
(which the screen's proof rules out, up to its margin) the full QP is solved and the event
counted (:attr:`ScreenedDenseQP.guard_resolves`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from scipy.linalg import lapack

from igtbench.control import screen_kernels
from igtbench.control.screen import RowScreen, Screened
from igtbench.control.solvers import QPSolverEntry

# (H, g, A, lba, uba, lbx, ubx, rows, keep_lower, keep_upper, options) -> z, success, status
Backend = Callable[..., tuple[np.ndarray, bool, str]]


def _quadprog(H: np.ndarray, g: np.ndarray, A: np.ndarray, lba: np.ndarray, uba: np.ndarray, lbx: np.ndarray,
              ubx: np.ndarray, rows: np.ndarray, keep_lo: np.ndarray, keep_hi: np.ndarray, options: dict[str, Any]
              ) -> tuple[np.ndarray, bool, str]:
    """Goldfarb-Idnani (quadprog): every kept row and bound as a one-sided row ``C^T z >= b``;
    option ``lapack_factor``: the Hessian given by its inverse Cholesky factor from LAPACK."""
    import quadprog

    n = len(g)
    if screen_kernels.enabled():
        C = np.empty((2 * (len(lba) + n), n))
        b = np.empty(len(C))
        m = screen_kernels.one_sided(np.ascontiguousarray(A), lba, uba, lbx, ubx, rows, keep_lo, keep_hi, C, b)
        C, b = C[:m], b[:m]
    else:
        lo_f, hi_f = rows & np.isfinite(lba), rows & np.isfinite(uba)
        eye = np.eye(n)
        C = np.vstack([A[lo_f], -A[hi_f], eye[keep_lo & np.isfinite(lbx)], -eye[keep_hi & np.isfinite(ubx)]])
        b = np.concatenate([lba[lo_f], -uba[hi_f], lbx[keep_lo & np.isfinite(lbx)], -ubx[keep_hi & np.isfinite(ubx)]])
    try:
        if options.get("lapack_factor", False):
            # quadprog factors H itself with unblocked loops, most of its time at N = 32; LAPACK's
            # Cholesky and triangular inverse give it R^-1 (H = R^T R) in a fraction of that.
            L, info = lapack.dpotrf(H, lower=1, clean=1)
            if info != 0:
                return np.full(n, np.nan), False, f"the Hessian is not positive definite (dpotrf info {info})"
            z = quadprog.solve_qp(lapack.dtrtri(L, lower=1)[0].T, -g, C.T, b, 0, True)[0]
        else:
            z = quadprog.solve_qp(H, -g, C.T, b, 0)[0]
    except ValueError as err:
        return np.full(n, np.nan), False, str(err)
    return np.asarray(z, dtype=float), True, "ok"


def _daqp(H: np.ndarray, g: np.ndarray, A: np.ndarray, lba: np.ndarray, uba: np.ndarray, lbx: np.ndarray,
          ubx: np.ndarray, rows: np.ndarray, keep_lo: np.ndarray, keep_hi: np.ndarray, options: dict[str, Any]
          ) -> tuple[np.ndarray, bool, str]:
    """daqp through its own API: the bounds on z as its simple bounds (all kept: they cost it
    next to nothing), the kept rows as its general rows."""
    import daqp

    upper, lower = np.concatenate([ubx, uba[rows]]), np.concatenate([lbx, lba[rows]])
    z, _, flag, _ = daqp.solve(H, g, A[rows], upper, lower, np.zeros(len(upper), dtype=np.int32),
                               **options)
    return np.asarray(z, dtype=float), flag == 1, "ok" if flag == 1 else f"exit flag {flag}"


BACKENDS: dict[str, Backend] = {"quadprog": _quadprog, "daqp": _daqp}


@dataclass(frozen=True)
class DenseSolve:
    """One solve: the solution, success, the solver's status, the rows kept, and whether the
    guard re-solved the full QP."""

    z: np.ndarray
    success: bool
    status: str
    kept_rows: int
    guard_resolved: bool


class ScreenedDenseQP:
    """The dense solver ``entry`` for one QP structure (``n_u`` joints, horizon ``N``, ``n_con``
    rows); :meth:`solve_nonzeros` takes the fused step's buffers (the matrices' nonzeros in the
    given sparsity), :meth:`solve` dense matrices."""

    def __init__(self, entry: QPSolverEntry, n_u: int, N: int, n_con: int,
                 h_sparsity: ca.Sparsity | None = None, a_sparsity: ca.Sparsity | None = None) -> None:
        if entry.kind != "dense":
            raise ValueError(f"{entry.name} is not a dense solver")
        self.entry = entry
        self._backend = BACKENDS[entry.plugin]
        self.screen = RowScreen(n_u, N, n_con)
        n_var = self.screen.n_var
        self._H = np.zeros((n_var, n_var))
        self._A = np.zeros((n_con, n_var))
        self._h_idx = _flat_index(h_sparsity) if h_sparsity is not None else None
        self._a_idx = _flat_index(a_sparsity) if a_sparsity is not None else None
        self.guard_resolves = 0  # solves whose screened solution violated a dropped row
        self.last: Screened | None = None

    def solve_nonzeros(self, h: np.ndarray, g: np.ndarray, a: np.ndarray, lba: np.ndarray, uba: np.ndarray,
                       lbx: np.ndarray, ubx: np.ndarray) -> DenseSolve:
        """The QP whose H and A are given as nonzeros in the sparsity given at construction."""
        if self._h_idx is None or self._a_idx is None:
            raise ValueError("solve_nonzeros needs the matrices' sparsity")
        if screen_kernels.enabled():
            screen_kernels.scatter(self._H.reshape(-1), self._h_idx, h)
            screen_kernels.scatter(self._A.reshape(-1), self._a_idx, a)
        else:
            self._H.reshape(-1)[self._h_idx] = h  # a view: the dense matrices are written in place
            self._A.reshape(-1)[self._a_idx] = a
        return self.solve(self._H, g, self._A, lba, uba, lbx, ubx)

    def solve(self, H: np.ndarray, g: np.ndarray, A: np.ndarray, lba: np.ndarray, uba: np.ndarray,
              lbx: np.ndarray, ubx: np.ndarray) -> DenseSolve:
        """min 1/2 z'Hz + g'z s.t. lba <= Az <= uba, lbx <= z <= ubx: screened, solved cold, guarded."""
        s = self.screen.screen(A, lba, uba, lbx, ubx)
        self.last = s
        z, ok, status = self._backend(H, g, A, lba, uba, lbx, ubx, s.rows, s.lower_bounds, s.upper_bounds,
                                      self.entry.options)
        if not ok:
            return DenseSolve(z, False, status, s.n_kept, False)
        if self._dropped_violated(A, lba, uba, lbx, ubx, s, z):
            self.guard_resolves += 1
            every = np.ones(len(g), dtype=bool)
            z, ok, status = self._backend(H, g, A, lba, uba, lbx, ubx, np.ones(len(lba), dtype=bool), every, every,
                                          self.entry.options)
            return DenseSolve(z, ok, status, len(lba), True)
        return DenseSolve(z, True, status, s.n_kept, False)

    @staticmethod
    def _dropped_violated(A: np.ndarray, lba: np.ndarray, uba: np.ndarray, lbx: np.ndarray, ubx: np.ndarray,
                          s: Screened, z: np.ndarray) -> bool:
        """A dropped row or bound that ``z`` violates (the screen's proof says none can be)."""
        if screen_kernels.enabled():
            return bool(screen_kernels.violated(np.ascontiguousarray(A), lba, uba, lbx, ubx, s.rows, s.lower_bounds,
                                                s.upper_bounds, z))
        az = A @ z
        if np.any(((az < lba) | (az > uba)) > s.rows):  # violated and dropped
            return True
        return bool(np.any((z < lbx) > s.lower_bounds) or np.any((z > ubx) > s.upper_bounds))


def _flat_index(sp: ca.Sparsity) -> np.ndarray:
    """The flat (row-major) index in a dense matrix of each nonzero of ``sp``, in CasADi's order."""
    rows, cols = (np.asarray(v, dtype=np.intp) for v in sp.get_triplet())
    return rows * sp.size2() + cols
