"""The QP solvers, one registry entry each: how it is called, with which options, how its
failures are read, and how the bench compares it.

Three kinds:

- ``casadi``: a CasADi conic plug-in on the full QP through bound buffers (qpOASES hot-starts
  from the previous step; the others start cold). Their success is CasADi's statistics flag, or,
  for an entry with ``return_code``, the buffer's return code, which costs nothing to read (a
  non-zero code is a failure).
- ``dense``: a dense dual active-set method on the screened QP (:mod:`igtbench.control.screen`,
  :mod:`igtbench.control.dense_qp`), cold-started, through the solver's own Python API.
- ``ocp``: a CasADi conic plug-in that needs the problem split into OCP stages (HPIPM, FATROP).
  The step's condensed QP has no stage split, so these only enter the bench's comparison, with
  the QP as one stage (:meth:`QPSolverEntry.conic_options`).

Only ``casadi`` entries with ``fallback`` may serve as the fallback or recovery solver: those
re-solve the QP of the failed step from the same buffers.

A plug-in adds a solver with :func:`register_solver` (a ``--plugin`` file, or an entry point of
the group ``igtbench.solvers``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

from igtbench.config import ConfigError
from igtbench.registry import Registry


@dataclass(frozen=True)
class QPSolverEntry:
    """One solver: ``name`` as in ``MPCParams.solver``; ``plugin``: CasADi's conic plug-in
    (``casadi`` and ``ocp`` kinds) or the dense backend's name; ``options``: passed to it as they
    are. The ``compare`` fields say how the bench runs it on recorded QPs."""

    name: str
    kind: Literal["casadi", "dense", "ocp"]
    plugin: str
    options: dict[str, Any] = field(default_factory=dict)
    failure: str = ""  # what counts as a failure, in the solver's own terms (documentation and errors)
    fallback: bool = False  # may re-solve a failed step's full QP (fallback_solver, recovery)
    return_code: bool = False  # success is read from the buffer's return code (0), not its statistics
    warm_start: bool = False  # takes the previous solve's multipliers (the bench passes them on)
    compare: bool = False  # in the bench's comparison on the recorded QPs
    compare_qps: int | None = None  # at most this many QPs in that comparison (a slow solver)
    fresh_buffer: bool = False  # a new buffer per QP in that comparison (solutions drift on a reused one)

    @property
    def steps(self) -> bool:
        """Whether it can solve a control step's QP (``MPCParams.solver``)."""
        return self.kind != "ocp"

    def conic_options(self, n_var: int, n_con: int) -> dict[str, Any]:
        """The options of a CasADi conic solver for a QP of ``n_var`` variables and ``n_con``
        rows: an ``ocp`` solver gets the QP as one stage of ``n_var`` controls and ``n_con``
        general constraints."""
        if self.kind != "ocp":
            return dict(self.options)
        return {"N": 1, "nx": [0, 0], "nu": [n_var, 0], "ng": [n_con, 0]} | self.options

    def status(self, buffer: Any) -> tuple[bool, str]:
        """Success and status of the last solve on a CasADi ``buffer``: the return code where it
        tells (free to read), else the statistics (about 10-40 us, so only read when needed)."""
        if self.return_code and buffer.ret() == 0:
            return True, "ok"
        stats = buffer.stats()
        return bool(stats.get("success", False)), str(stats.get("return_status", "unknown"))


def _check_solver(entry: QPSolverEntry) -> None:
    if entry.kind not in ("casadi", "dense", "ocp"):
        raise ConfigError(f"QP solver '{entry.name}': kind must be casadi, dense or ocp, got {entry.kind!r}")
    if entry.fallback and entry.kind != "casadi":
        raise ConfigError(f"QP solver '{entry.name}': only a casadi solver may be a fallback")


QP_SOLVER_REGISTRY: Registry[QPSolverEntry] = Registry("QP solver", QPSolverEntry, lambda e: e.name,
                                                       group="igtbench.solvers", check=_check_solver)


def register_solver(entry: QPSolverEntry, replace: bool = False) -> QPSolverEntry:
    """Add ``entry``: a step may then name it as ``solver`` (or ``fallback_solver``), and the
    bench compares it where it says ``compare``."""
    return QP_SOLVER_REGISTRY.register(entry, replace)


for _entry in (
    QPSolverEntry("qpoases", "casadi", "qpoases", {"printLevel": "none", "error_on_fail": False},
                  "a non-zero return code (e.g. it cannot initialise from a start inside the margin)",
                  fallback=True, return_code=True, warm_start=True, compare=True),
    QPSolverEntry("osqp", "casadi", "osqp",
                  {"osqp": {"verbose": False, "eps_abs": 1e-7, "eps_rel": 1e-7, "max_iter": 20000}, "error_on_fail": False},
                  "CasADi's success flag false", fallback=True),
    QPSolverEntry("daqp", "casadi", "daqp", {"error_on_fail": False}, "CasADi's success flag false", fallback=True,
                  compare=True),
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
    QPSolverEntry("hpipm", "ocp", "hpipm", {"error_on_fail": False, "hpipm": {"mode": "robust", "iter_max": 100}},
                  "CasADi's success flag false", compare=True, fresh_buffer=True),
    QPSolverEntry("fatrop", "ocp", "fatrop",
                  {"error_on_fail": False, "structure_detection": "manual", "fatrop": {"print_level": 0, "tol": 1e-9}},
                  "CasADi's success flag false", compare=True, compare_qps=5, fresh_buffer=True),
):
    register_solver(_entry)


def solver_entry(name: str) -> QPSolverEntry:
    """The registry entry of ``name``; a ValueError naming the known ones otherwise."""
    entry = QP_SOLVER_REGISTRY.find(name)
    if entry is None:
        raise ValueError(f"solver must be one of {', '.join(QP_SOLVER_REGISTRY.names())}, got '{name}'")
    return entry


def step_solvers() -> list[str]:
    """The solvers a control step may use (``MPCParams.solver``)."""
    return [e.name for e in QP_SOLVER_REGISTRY if e.steps]


def fallback_solvers() -> list[str]:
    """The solvers that may serve as ``fallback_solver`` (and for recovery)."""
    return [e.name for e in QP_SOLVER_REGISTRY if e.fallback]
