"""A controller's distance margins as a record, for the readers outside the controller (the run
plots, the Fig. 5 scores, the start-clearance checks), read in one place."""

from __future__ import annotations

from dataclasses import dataclass

from igtbench.control.problem import MPCParams


@dataclass(frozen=True)
class Margins:
    """The distance lower bound d_lb [m] and the slack bound eps_ub [m] of an MPC."""

    d_lb_m: float
    eps_ub_m: float


def margins_of(params: object) -> Margins | None:
    """The margins of an MPC's parameters; None for a controller without them (a plug-in's)."""
    if not isinstance(params, MPCParams):
        return None
    return Margins(float(params.distance_lower_bound), float(params.eps_ub))
