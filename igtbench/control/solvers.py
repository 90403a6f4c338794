"""The QP solvers a step can use, one registry entry each: how it is called, with which options,
and how its failures are read.

Two kinds:

- ``casadi``: a CasADi conic plug-in on the full QP through bound buffers (qpOASES hot-starts
  from the previous step; the others start cold). Their success is CasADi's statistics flag; for
  qpOASES its return code, which costs nothing to read (a non-zero code is a failure).
- ``dense``: a dense dual active-set method on the screened QP (:mod:`igtbench.control.screen`,
  :mod:`igtbench.control.dense_qp`), cold-started, through the solver's own Python API.

Only ``casadi`` entries on the full QP may serve as the fallback or recovery solver: those
re-solve the QP of the failed step from the same buffers.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal


@dataclass(frozen=True)
class QPSolverEntry:
    """One solver: ``name`` as in ``MPCParams.solver``; ``plugin``: CasADi's conic plug-in
    (``casadi`` kind) or the dense backend's name; ``options``: passed to it as they are."""

    name: str
    kind: Literal["casadi", "dense"]
    plugin: str
    options: dict[str, Any] = field(default_factory=dict)
    failure: str = ""  # what counts as a failure, in the solver's own terms (documentation and errors)
    fallback: bool = False  # may re-solve a failed step's full QP (fallback_solver, recovery)
    return_code: bool = False  # success is read from the buffer's return code (0), not its statistics


QP_SOLVER_REGISTRY: dict[str, QPSolverEntry] = {e.name: e for e in (
    QPSolverEntry("qpoases", "casadi", "qpoases", {"printLevel": "none", "error_on_fail": False},
                  "a non-zero return code (e.g. it cannot initialise from a start inside the margin)",
                  fallback=True, return_code=True),
    QPSolverEntry("osqp", "casadi", "osqp",
                  {"osqp": {"verbose": False, "eps_abs": 1e-7, "eps_rel": 1e-7, "max_iter": 20000}, "error_on_fail": False},
                  "CasADi's success flag false", fallback=True),
    QPSolverEntry("daqp", "casadi", "daqp", {"error_on_fail": False}, "CasADi's success flag false", fallback=True),
    QPSolverEntry("qrqp", "casadi", "qrqp", {"print_iter": False, "print_header": False, "error_on_fail": False},
                  "CasADi's success flag false", fallback=True),
    QPSolverEntry("ipopt", "casadi", "nlpsol",
                  {"nlpsol": "ipopt", "error_on_fail": False,
                   "nlpsol_options": {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "error_on_fail": False}},
                  "CasADi's success flag false"),
    QPSolverEntry("quadprog", "dense", "quadprog", {},
                  "quadprog raises ValueError (inconsistent constraints, a Hessian not positive definite)"),
    QPSolverEntry("daqp_direct", "dense", "daqp", {"primal_tol": 1e-9, "dual_tol": 1e-9},
                  "an exit flag other than 1 (optimal)"),
)}


def solver_entry(name: str) -> QPSolverEntry:
    """The registry entry of ``name``; a ValueError naming the known ones otherwise."""
    try:
        return QP_SOLVER_REGISTRY[name]
    except KeyError:
        raise ValueError(f"solver must be one of {', '.join(QP_SOLVER_REGISTRY)}, got '{name}'") from None


def fallback_solvers() -> list[str]:
    """The solvers that may serve as ``fallback_solver`` (and for recovery)."""
    return [e.name for e in QP_SOLVER_REGISTRY.values() if e.fallback]
