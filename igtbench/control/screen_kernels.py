"""Compiled kernels (numba) of the row screen, the guard, quadprog's constraint matrix and the
dense matrices' scatter from the assembly's nonzeros.

The numpy forms (:mod:`igtbench.control.screen`, :mod:`igtbench.control.dense_qp`) spend most
of their time in the overhead of some 40 small array operations a step; these loops do the same
work in one pass each. They are the same bounds in another summation order: both are sound
(every dropped row is proven inactive with the same margin), and the tests check that both give
the same rows and the same solutions on recorded QPs.

Used where numba is installed, unless ``IGTBENCH_NUMBA=0``. numba is imported, and the kernels
compiled, on the first use in a process (cached on disk where the package folder is writable), so
a process that never solves densely does not pay for it.
"""

from __future__ import annotations

import importlib.util
import os
from functools import cache
from types import SimpleNamespace
from typing import Any

import numpy as np

# numba is a dependency; the numpy forms serve where it cannot be installed.
_HAVE_NUMBA = importlib.util.find_spec("numba") is not None


def enabled() -> bool:
    """The kernels are used: numba is installed and ``IGTBENCH_NUMBA`` is not ``0``."""
    return _HAVE_NUMBA and os.environ.get("IGTBENCH_NUMBA", "1") != "0"


@cache
def _compiled() -> SimpleNamespace:
    """The kernels, compiled on first use."""
    from numba import njit

    def jit(fn: Any) -> Any:
        return njit(cache=True, nogil=True)(fn)

    return SimpleNamespace(screen=jit(_screen), violated=jit(_violated), one_sided=jit(_one_sided),
                           scatter=jit(_scatter))


def _screen(A: np.ndarray, lba: np.ndarray, uba: np.ndarray, lbx: np.ndarray, ubx: np.ndarray, nu: int, N: int,
            margin: float, rows: np.ndarray, keep_lo: np.ndarray, keep_hi: np.ndarray, lo: np.ndarray,
            hi: np.ndarray) -> bool:
    """:meth:`RowScreen.screen` as loops, into the given arrays; False if the box is empty."""
    nU = nu * N
    acc, jerk = nU, 2 * nU
    for j in range(nu):
        c = 0.5 * (uba[acc + j] + lba[acc + j])
        dh = min(uba[acc + j], uba[jerk + j]) - c
        dl = max(lba[acc + j], lba[jerk + j]) - c
        fh, fl = c + dh, c + dl
        uh, ul = min(ubx[j], c + dh), max(lbx[j], c + dl)
        keep_hi[j], keep_lo[j] = fh + margin > ubx[j], fl - margin < lbx[j]
        hi[j], lo[j] = uh, ul
        for i in range(1, N):
            k = i * nu + j
            shift = c if i == 1 else 0.0
            dh = min(uba[acc + k], dh + (uba[jerk + k] + shift))
            dl = max(lba[acc + k], dl + (lba[jerk + k] + shift))
            fh += dh
            fl += dl
            uh = min(ubx[k], uh + dh)
            ul = max(lbx[k], ul + dl)
            keep_hi[k], keep_lo[k] = fh + margin > ubx[k], fl - margin < lbx[k]
            hi[k], lo[k] = uh, ul
    n_var = A.shape[1]
    for k in range(nU, n_var):
        hi[k], lo[k] = ubx[k], lbx[k]
        keep_hi[k] = keep_lo[k] = True
    for k in range(n_var):
        if lo[k] > hi[k]:
            return False
    for r in range(A.shape[0]):
        if nU <= r < 3 * nU:
            rows[r] = True
            continue
        amin = amax = 0.0
        for k in range(n_var):
            a = A[r, k]
            if a > 0.0:
                amin += a * lo[k]
                amax += a * hi[k]
            elif a < 0.0:
                amin += a * hi[k]
                amax += a * lo[k]
        rows[r] = amin - margin < lba[r] or amax + margin > uba[r]
    return True


def _violated(A: np.ndarray, lba: np.ndarray, uba: np.ndarray, lbx: np.ndarray, ubx: np.ndarray, rows: np.ndarray,
              keep_lo: np.ndarray, keep_hi: np.ndarray, z: np.ndarray) -> bool:
    """A dropped row or bound that ``z`` violates."""
    for r in range(A.shape[0]):
        if not rows[r]:
            s = 0.0
            for k in range(A.shape[1]):
                s += A[r, k] * z[k]
            if s < lba[r] or s > uba[r]:
                return True
    for k in range(len(z)):
        if (not keep_lo[k] and z[k] < lbx[k]) or (not keep_hi[k] and z[k] > ubx[k]):
            return True
    return False


def _one_sided(A: np.ndarray, lba: np.ndarray, uba: np.ndarray, lbx: np.ndarray, ubx: np.ndarray, rows: np.ndarray,
               keep_lo: np.ndarray, keep_hi: np.ndarray, C: np.ndarray, b: np.ndarray) -> int:
    """The kept rows and bounds as one-sided rows ``C[:m] z >= b[:m]`` (quadprog's form); m."""
    m = 0
    n = A.shape[1]
    for side in range(2):  # the rows' lower bounds, then their upper bounds (the numpy form's order)
        for r in range(A.shape[0]):
            bound = lba[r] if side == 0 else uba[r]
            if rows[r] and np.isfinite(bound):
                sign = 1.0 if side == 0 else -1.0
                for k in range(n):
                    C[m, k] = sign * A[r, k]
                b[m] = sign * bound
                m += 1
    for side in range(2):  # the bounds on z, lower then upper
        for k in range(n):
            bound = lbx[k] if side == 0 else ubx[k]
            keep = keep_lo[k] if side == 0 else keep_hi[k]
            if keep and np.isfinite(bound):
                sign = 1.0 if side == 0 else -1.0
                C[m, :] = 0.0
                C[m, k] = sign
                b[m] = sign * bound
                m += 1
    return m


def _scatter(dst: np.ndarray, index: np.ndarray, values: np.ndarray) -> None:
    """``dst[index] = values`` (a flat view of a dense matrix, the nonzeros of a sparse one)."""
    for i in range(len(index)):
        dst[index[i]] = values[i]


def screen(*args: Any) -> bool:
    """:func:`_screen`, compiled."""
    return bool(_compiled().screen(*args))


def violated(*args: Any) -> bool:
    """:func:`_violated`, compiled."""
    return bool(_compiled().violated(*args))


def one_sided(*args: Any) -> int:
    """:func:`_one_sided`, compiled."""
    return int(_compiled().one_sided(*args))


def scatter(*args: Any) -> None:
    """:func:`_scatter`, compiled."""
    _compiled().scatter(*args)
