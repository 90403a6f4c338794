"""The QP solvers through CasADi: creation with the registry's options
(:mod:`igtbench.control.solvers`), quiet output, and buffers bound once."""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
from collections.abc import Callable, Iterator
from typing import Any

import casadi as ca
import numpy as np

from igtbench.control.solvers import solver_entry

# A conic QP's inputs by name, as a solver is called with them (h, g, a, lba, uba, lbx, ubx, x0,
# lam_x0, lam_a0): matrices and vectors, or a number for a constant bound.
QPArgs = dict[str, ca.DM | np.ndarray | float]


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


def bind_buffers(f: ca.Function, inputs: dict[int, np.ndarray] | None = None
                 ) -> tuple[Any, Callable[[], None], list[np.ndarray], list[np.ndarray]]:
    """``f`` through CasADi's buffer interface, on numpy arrays bound once: write the inputs in
    place, call ``evaluate()``, read the outputs; nothing is converted per call. ``inputs`` binds
    given arrays (by input index) instead of new ones, e.g. another buffer's outputs, so that one
    function reads what another wrote without a copy. The caller keeps all four alive for as long
    as it evaluates (``evaluate`` points into the buffer's memory)."""
    buf, evaluate = f.buffer()
    given = inputs or {}
    for i, arr in given.items():
        if arr.dtype != np.float64 or not arr.flags.c_contiguous or arr.size != f.nnz_in(i):
            raise ValueError(f"{f.name()}: input {i} needs a contiguous float64 array of {f.nnz_in(i)} entries")
    ins = [given[i] if i in given else np.zeros(f.nnz_in(i)) for i in range(f.n_in())]
    outputs = [np.zeros(f.nnz_out(i)) for i in range(f.n_out())]
    # CasADi's stub lists the buffer's size as an argument of its own; the binding reads it off
    # the buffer.
    for i, arr in enumerate(ins):
        buf.set_arg(i, arr.data)  # type: ignore[call-arg]
    for i, arr in enumerate(outputs):
        buf.set_res(i, arr.data)  # type: ignore[call-arg]
    return buf, evaluate, ins, outputs


def make_qp(name: str, solver: str, h_sparsity: ca.Sparsity, a_sparsity: ca.Sparsity) -> ca.Function:
    """A CasADi QP solver ``solver`` (a ``casadi`` or ``ocp`` entry of :data:`QP_SOLVER_REGISTRY`,
    with the entry's options) for matrices of the given sparsity."""
    entry = solver_entry(solver)
    if entry.kind == "dense":
        raise ValueError(f"{solver} is not a CasADi solver (igtbench.control.dense_qp solves with it)")
    return ca.conic(name, entry.plugin, {"h": h_sparsity, "a": a_sparsity},
                    entry.conic_options(h_sparsity.size1(), a_sparsity.size1()))
