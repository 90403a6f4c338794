"""No run starts inside its own margin: the start clearance of a scene against a controller's d_lb.

A controller whose start pose is already closer to an obstacle than its distance lower bound
d_lb spends its first steps on being driven back out, against the operator's command, and every
step of it goes to the fallback solver: its metrics then measure the start pose, not the
controller. Every stage (evaluate, tune, study, ablate, reproduce) refuses such a run before it
writes anything; only ``igtbench simulate`` may allow it, explicitly.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from igtbench.config import ConfigError
from igtbench.control.margins import margins_of
from igtbench.model.world import World


@dataclass(frozen=True)
class StartClearance:
    """The true minimum robot-obstacle distance at the scene's start pose, and its pair."""

    distance_m: float
    hull: str
    obstacle: str

    def describe(self) -> str:
        return f"{self.distance_m:.4g} m ('{self.hull}' to '{self.obstacle}')"


def start_clearance(world: World, q: np.ndarray | None = None) -> StartClearance:
    """The clearance at ``q`` (default: the scenario's start pose)."""
    hd = world.distances.hull_distances(world.scenario.start_q if q is None else np.asarray(q, float))
    h = int(np.argmin(hd.distance_m))
    return StartClearance(float(hd.distance_m[h]), world.robot.hulls[h].name,
                          world.scenario.obstacle_names[int(hd.obstacle_index[h])])


def margin_of(params: object) -> float | None:
    """A controller's distance lower bound d_lb, or None for one without a margin (a plug-in)."""
    margins = margins_of(params)
    return None if margins is None else margins.d_lb_m


def check_start_outside_margins(world: World, margins: Mapping[str, float | None], where: str) -> StartClearance:
    """Refuse, in one line, any named margin d_lb above the start clearance; return the clearance."""
    clearance = start_clearance(world)
    inside = {name: d for name, d in margins.items() if d is not None and clearance.distance_m < d}
    if inside:
        name, d = max(inside.items(), key=lambda kv: kv[1])
        others = f" (and {len(inside) - 1} more)" if len(inside) > 1 else ""
        raise ConfigError(
            f"{where}: {name} has the margin d_lb = {d:.4g} m, but the scene '{world.scenario.name}' starts "
            f"{clearance.describe()} from an obstacle{others}: the run would start inside its margin and measure the "
            "start pose, not the controller; use a smaller eps_ub (d_lb) or a start pose farther away "
            "(igtbench simulate --allow-start-inside-margin runs it anyway)")
    return clearance
