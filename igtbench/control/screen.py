"""Exact row screening of the MPC's QP: the rows that no feasible input can make active.

The QP's variables are ``z = [u_0 .. u_{N-1}, eps_0 .. eps_{N-1}]`` and its rows are, in order,
the joint positions, the accelerations, the jerks (all ``n_u N`` each) and the distance rows
(:class:`igtbench.control.problem.MPCProblem`). The acceleration and jerk rows bound the
differences ``d_i = u_i - u_{i-1}`` (``u_{-1}`` the last applied input) and their increments, so
together with the velocity box they confine every feasible u to a box that is much tighter than
the velocity box at the first steps. Interval arithmetic over that box bounds each other row's
activity ``a_r z``; a row whose whole interval lies inside its bounds by :data:`SCREEN_MARGIN` is
satisfied, strictly, by every feasible z, so it is inactive at the solution, and dropping it
leaves the feasible set, hence the solution, as it is.

Why it is exact: the box is derived from the acceleration and jerk rows, which are always kept,
and from the velocity bounds. A velocity bound is only dropped when the acceleration and jerk
rows alone imply it (the box derived without the velocity bounds lies inside them). So every
point that satisfies the kept rows and bounds lies in the box, and satisfies every dropped row.
The margin covers the rounding of the interval sums; the solver's guard
(:mod:`igtbench.control.dense_qp`) checks the dropped rows at every solution anyway.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from igtbench.control import screen_kernels

SCREEN_MARGIN = 1e-9  # a dropped row's activity stays this far inside its bounds (absolute, in the row's units)


@dataclass(frozen=True)
class Screened:
    """One QP's screen: the rows kept, and the velocity bounds the kept rows do not imply."""

    rows: np.ndarray  # (n_con,) bool: rows kept
    lower_bounds: np.ndarray  # (n_var,) bool: lower bounds on z kept
    upper_bounds: np.ndarray  # (n_var,) bool: upper bounds on z kept
    lo: np.ndarray  # (n_var,) the box on z implied by the bounds and the acceleration and jerk rows
    hi: np.ndarray

    @property
    def n_kept(self) -> int:
        return int(self.rows.sum())


class RowScreen:
    """The screen of one QP structure: ``n_u`` joints, horizon ``N``, ``n_con`` rows."""

    def __init__(self, n_u: int, N: int, n_con: int, margin: float = SCREEN_MARGIN) -> None:
        if N < 2:
            raise ValueError("the screen needs N >= 2 (the jerk rows' first two steps)")
        self.n_u, self.N, self.n_con, self.margin = n_u, N, n_con, margin
        nU = n_u * N
        self.n_var = nU + N
        self._acc = slice(nU, 2 * nU)
        self._jerk = slice(2 * nU, 3 * nU)
        self.always = np.zeros(n_con, dtype=bool)  # the rows the box is derived from: always kept
        self.always[nU:3 * nU] = True
        self._sign = np.array([1.0, -1.0])[:, None]

    def check_rows(self, A_const: np.ndarray) -> None:
        """Raise unless the acceleration and jerk rows of ``A_const`` (the problem's constant rows)
        are the first and second differences of the inputs that :meth:`box` derives from."""
        N, nu, nU = self.N, self.n_u, self.n_u * self.N
        eye = np.eye(nu)
        diff1 = np.kron(np.eye(N) - np.eye(N, k=-1), eye)
        diff2 = np.kron(np.eye(N) - 2.0 * np.eye(N, k=-1) + np.eye(N, k=-2), eye)
        expected = np.hstack([np.vstack([diff1, diff2]), np.zeros((2 * nU, N))])
        if A_const.shape[1] != self.n_var or not np.array_equal(A_const[nU:3 * nU], expected):
            raise ValueError("the screen's derivation needs the acceleration and jerk rows as the inputs' first and "
                             "second differences (igtbench.control.problem)")

    def box(self, lba: np.ndarray, uba: np.ndarray, lbx: np.ndarray, ubx: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The box on z implied by the bounds and the acceleration and jerk rows (lo, hi), and
        which bounds on z (lower, upper) the acceleration and jerk rows do not imply alone.

        With ``d_0 = u_0 - c`` and ``d_i = u_i - u_{i-1}``: acceleration row 0 and jerk row 0
        bound u_0 itself, acceleration row i >= 1 bounds d_i, jerk row 1 (``u_1 - 2 u_0``) bounds
        ``d_1 - d_0 - c`` and jerk row i >= 2 bounds ``d_i - d_{i-1}``. That holds for any c; c is
        the centre of acceleration row 0 (the last applied input, in the problem's rows). Upper
        and negated lower bounds are stacked (axis 0), so one pass bounds both sides."""
        N, nu, nU = self.N, self.n_u, self.n_u * self.N
        acc = np.stack([uba[self._acc], -lba[self._acc]]).reshape(2, N, nu)
        jerk = np.stack([uba[self._jerk], -lba[self._jerk]]).reshape(2, N, nu)
        c = 0.5 * (uba[self._acc][:nu] + lba[self._acc][:nu])
        sc = self._sign * c  # c on the upper side, -c on the negated lower one
        acc[:, 0] = np.minimum(acc[:, 0], jerk[:, 0]) - sc  # d_0's bounds, then d_i = min(acc_i, d_{i-1} + jerk_i)
        jerk[:, 0] = 0.0
        jerk[:, 1] += sc
        s = np.add.accumulate(jerk, axis=1)
        d = s + np.minimum.accumulate(acc - s, axis=1)
        # Without the velocity bounds u_i = c + sum d: which velocity bounds the rows imply.
        sd = np.add.accumulate(d, axis=1)
        v = np.stack([ubx[:nU], -lbx[:nU]]).reshape(2, N, nu)
        keep = np.ones((2, self.n_var), dtype=bool)
        keep[:, :nU] = (sc[:, None] + sd + self.margin > v).reshape(2, nU)
        # With them: u_i = min(v_i, u_{i-1} + d_i), u_{-1} = c.
        u = (sd + np.minimum(sc[:, None], np.minimum.accumulate(v - sd, axis=1))).reshape(2, nU)
        lo = np.concatenate([-u[1], lbx[nU:]])
        hi = np.concatenate([u[0], ubx[nU:]])
        return lo, hi, keep[1], keep[0]

    def screen(self, A: np.ndarray, lba: np.ndarray, uba: np.ndarray, lbx: np.ndarray, ubx: np.ndarray) -> Screened:
        """The rows of the dense constraint matrix ``A`` (n_con, n_var) that some feasible z could
        make active, and the bounds on z to keep. An empty box (an infeasible QP) keeps all."""
        if screen_kernels.enabled():
            return self._screen_compiled(A, lba, uba, lbx, ubx)
        lo, hi, keep_lo, keep_hi = self.box(lba, uba, lbx, ubx)
        if not np.all(lo <= hi):
            every = np.ones(self.n_var, dtype=bool)
            return Screened(np.ones(self.n_con, dtype=bool), every, every, lo, hi)
        centre = A @ (0.5 * (lo + hi))
        radius = np.abs(A) @ (0.5 * (hi - lo)) + self.margin
        rows = (centre - radius < lba) | (centre + radius > uba)
        rows |= self.always
        return Screened(rows, keep_lo, keep_hi, lo, hi)

    def _screen_compiled(self, A: np.ndarray, lba: np.ndarray, uba: np.ndarray, lbx: np.ndarray,
                         ubx: np.ndarray) -> Screened:
        """:meth:`screen` by the compiled kernel (:mod:`igtbench.control.screen_kernels`)."""
        rows = np.empty(self.n_con, dtype=np.bool_)
        keep_lo, keep_hi = np.empty(self.n_var, dtype=np.bool_), np.empty(self.n_var, dtype=np.bool_)
        lo, hi = np.empty(self.n_var), np.empty(self.n_var)
        if not screen_kernels.screen(np.ascontiguousarray(A), lba, uba, lbx, ubx, self.n_u, self.N, self.margin,
                                     rows, keep_lo, keep_hi, lo, hi):
            every = np.ones(self.n_var, dtype=bool)
            return Screened(np.ones(self.n_con, dtype=bool), every, every, lo, hi)
        return Screened(rows, keep_lo, keep_hi, lo, hi)
