"""Linearising the future point's distance at its predicted configuration (beyond the paper).

The distance from a point to a convex obstacle is convex in the point, so the tangent plane at
any point position is a lower bound everywhere: the constraint rows built at x_{n_i|k} must stay
below the true distances of the same body points along the whole plan, as those built at x(k) do.
"""

from __future__ import annotations

import numpy as np
import pytest

from igtbench.control.points import to_link, to_world
from igtbench.control.registry import load_params, make_controller
from igtbench.model.scenario import Scenario
from igtbench.model.specs import ScenarioSpec, load_scenario_spec
from igtbench.model.world import build_world
from igtbench.sim.movements import Movement


@pytest.fixture(scope="module")
def torso_world(robot):
    """The clinical scene's torso alone (one convex obstacle, so 'nearest' is always it)."""
    clinical = load_scenario_spec()
    torso = [o for o in clinical.obstacles if o.name == "torso"]
    spec = ScenarioSpec.model_validate({"name": "torso", "obstacles": [o.model_dump() for o in torso],
                                        "start_q": [0.0, 0.0, 0.0]})
    return build_world(robot, Scenario.from_spec(spec))


# Roll toward the patient's side, then angulate: the detector's flat face turns over the torso.
MOVEMENT = Movement(0, np.array([[0.25, 0.0, 0.0], [0.05, 0.2, 0.0], [-0.2, 0.0, 0.1]]), 2.0)


def plan_bounds(world, linearisation: str) -> tuple[np.ndarray, np.ndarray]:
    """Along every step's plan: the future points' linear model at the true body-point positions,
    and the true distances of those body points (each (K, N, n_links))."""
    params = load_params(None, "predictive", future_linearisation=linearisation)
    ctrl = make_controller("predictive", world, params)
    ctrl.reset()
    robot, ts, n_links = world.robot, params.ts_s, len(world.robot.link_names)
    q, u1, u2 = world.scenario.start_q.copy(), np.zeros(3), np.zeros(3)
    models, trues = [], []
    for k in range(MOVEMENT.n_steps(ts)):
        step = ctrl.step(q, MOVEMENT.desired(k * ts), u1, u2)
        pts = step.points
        fut = slice(n_links, None)
        links = ctrl.point_links[fut]
        r = to_link(robot.link_poses(q)[links], pts.points_world[fut])  # body points, link coordinates
        q_plan = q + ts * np.cumsum(step.plan, axis=0)
        model, true = [], []
        for qi in q_plan:
            p_i = to_world(robot.link_poses(qi)[links], r)
            model.append(pts.distances_m[fut] + np.einsum("ij,ij->i", pts.normals[fut], p_i - pts.points_world[fut]))
            true.append(world.distances.point_distances(p_i)[0])
        models.append(model)
        trues.append(true)
        u2, u1 = u1, step.u
        q = q + ts * step.u
    return np.array(models), np.array(trues)


@pytest.mark.parametrize("linearisation", ["predicted", "current"])
def test_future_point_model_is_a_lower_bound_along_the_plan(torso_world, linearisation):
    model, true = plan_bounds(torso_world, linearisation)
    assert np.isfinite(model).all()
    assert (model <= true + 2e-6).all(), float((model - true).max())  # fcl answers within 1e-6


def test_linearising_at_the_predicted_pose_is_tighter_late_in_the_horizon(torso_world):
    """At i = n_i the tangent plane at x_{n_i|k} touches the true distance (the plan moves little
    between steps); the one at x(k) has turned with the body and under-estimates. Over the links,
    the predicted rows are the tighter bound: at i = N their mean gap is less than half."""
    gaps = {lin: true - model for lin in ("current", "predicted") for model, true in [plan_bounds(torso_world, lin)]}
    n = gaps["current"].shape[1]
    assert gaps["predicted"][:, n // 2 - 1].mean() < 1e-4
    assert gaps["predicted"][:, n // 2 - 1].mean() < 0.2 * gaps["current"][:, n // 2 - 1].mean()
    assert gaps["predicted"][:, -1].mean() < 0.5 * gaps["current"][:, -1].mean()
