"""Recovery from contact (``on_qp_failure: recover``) and the contact endpoints.

From inside an obstacle the QP with its hard floor d_lb - eps_ub cannot be met: holding the plan
or braking leaves the robot where it is. The recovery QP relaxes each violated distance row to
"no closer than braking leaves it", which braking itself meets, and its slack cost pushes the
robot out. Checked against the true fcl distances and the robot file's joint limits.
"""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError
from test_controllers import LIMIT_RTOL, limit_ratios

from igtbench.control.controllers import MPCController
from igtbench.control.mpc import relaxed_slack_coefficients
from igtbench.control.params import ControllerParams
from igtbench.control.registry import load_params, make_controller
from igtbench.experiments.metrics import contact_episodes, trajectory_metrics
from igtbench.model.distance import DistanceModel
from igtbench.model.robot import Robot
from igtbench.model.scenario import Scenario
from igtbench.model.specs import ScenarioSpec
from igtbench.model.world import World
from igtbench.sim.movements import Movement
from igtbench.sim.simulator import simulate

START_Q = (0.7, 0.0, 0.0)  # the detector housing's corner 3.3 cm inside the wall
INTO_WALL = np.array([[0.0, 0.0, 0.2]])  # the stick keeps turning the housing into the wall
RUN_S = 4.0


@pytest.fixture(scope="module")
def inside_world(robot: Robot) -> World:
    """A wall beside the detector with the start pose inside it. ``build_world`` refuses such a
    start, so the world is put together directly: this is the state after a collision."""
    spec = ScenarioSpec.model_validate({
        "name": "inside_wall",
        "obstacles": [{"name": "wall", "box": {"size": [0.20, 0.90, 0.16]}, "position": [0.40, 0.0, 0.44]}],
        "start_q": list(START_Q),
    })
    scenario = Scenario.from_spec(spec)
    return World(robot, scenario, DistanceModel(robot, scenario))


def _controller(world: World, name: str, policy: str, fast: bool = True) -> MPCController:
    params = ControllerParams.model_validate(load_params(None, name).model_dump() | {"on_qp_failure": policy,
                                                                                      "eps_ub": 0.01})
    ctrl = make_controller(name, world, params)
    ctrl.core.fast = fast
    return ctrl


@pytest.mark.parametrize("name", ["baseline", "predictive"])
def test_recover_backs_out_of_an_obstacle_within_the_limits(inside_world: World, name: str) -> None:
    d0 = inside_world.distances.min_distance(np.array(START_Q))
    assert d0 < -0.03
    traj = simulate(inside_world, _controller(inside_world, name, "recover"), Movement(0, INTO_WALL, RUN_S))
    m = trajectory_metrics(traj)
    # Never deeper than it started (the relaxed floor is "no closer than braking", at rest: now) ...
    assert traj.min_distance_m >= d0 - 1e-4
    assert m["collision_depth_m"] == pytest.approx(-d0, abs=1e-4)
    # ... out within a second against the stick, and outside to the end.
    first_out = int(np.argmax(traj.distance_m >= 0.0))
    assert 0 < first_out <= 10
    assert np.all(traj.distance_m[first_out:] >= 0.0)
    assert not m["ended_in_contact"] and m["contact_exit_s"] == pytest.approx(0.1 * first_out)
    # Every failed step was recovered; none after it left.
    assert 0 < traj.qp_recoveries == traj.qp_failures == m["qp_recoveries"]
    assert np.all(traj.success[first_out + 1:])
    for key, ratio in limit_ratios(traj, inside_world).items():
        assert ratio.max() <= 1.0 + LIMIT_RTOL, key


@pytest.mark.parametrize("policy", ["hold_plan", "brake"])
def test_hold_and_brake_stay_inside(inside_world: World, policy: str) -> None:
    """What the recovery is for: every QP fails from inside, and neither other policy moves out."""
    traj = simulate(inside_world, _controller(inside_world, "baseline", policy), Movement(0, INTO_WALL, RUN_S))
    m = trajectory_metrics(traj)
    assert traj.qp_failures == traj.steps and traj.qp_recoveries == 0
    assert m["ended_in_contact"] and m["contact_exit_s"] == pytest.approx(RUN_S, abs=0.11)


def test_reference_path_recovers_like_the_fused_path(inside_world: World) -> None:
    movement = Movement(0, INTO_WALL, 1.5)
    fused = simulate(inside_world, _controller(inside_world, "baseline", "recover"), movement)
    reference = simulate(inside_world, _controller(inside_world, "baseline", "recover", fast=False), movement)
    assert fused.qp_recoveries == reference.qp_recoveries > 0
    np.testing.assert_allclose(reference.q, fused.q, atol=1e-6)


def test_relaxed_rows_by_hand() -> None:
    """Two distance rows, N = 2, one joint: z = [u0, u1, eps0, eps1], d_lb = eps_ub = 0.01, so
    the hard floor is 0. Under the brake (rest) row 0's distance is d_lb - lba = -0.03: its slack
    coefficient becomes (0.01 + 0.03) / 0.01 = 4 (floor -0.03 = no closer than now); row 1's is
    +0.005, above the floor: untouched. Braking with eps = eps_ub then meets both rows."""
    rows = np.array([0, 1, 1, 0, 1])
    cols = np.array([0, 0, 1, 2, 3])
    a_nz = np.array([1.0, 1.0, 1.0, 1.0, 1.0])
    lba = np.array([0.04, 0.005])
    out = relaxed_slack_coefficients(a_nz, rows, cols, lba, 0, 2, np.zeros((2, 1)), 0.01, 0.01)
    np.testing.assert_allclose(out, [1.0, 1.0, 1.0, 4.0, 1.0], rtol=1e-6)
    z = np.array([0.0, 0.0, 0.01, 0.01])
    az = np.bincount(rows, weights=out * z[cols], minlength=2)
    assert np.all(az >= lba)
    # A brake that moves row 1 out (u1 = 0.02 adds 0.02) and row 0 in (u0 = -0.01 takes 0.01).
    out = relaxed_slack_coefficients(a_nz, rows, cols, lba, 0, 2, np.array([[-0.01], [0.02]]), 0.01, 0.01)
    np.testing.assert_allclose(out, [1.0, 1.0, 1.0, 5.0, 1.0], rtol=1e-6)


def test_recover_needs_the_real_time_sqp() -> None:
    with pytest.raises(ValidationError, match="recover needs formulation: rti"):
        ControllerParams.model_validate({"on_qp_failure": "recover", "formulation": "nlp"})
    with pytest.raises(ValidationError, match="on_qp_failure"):
        ControllerParams.model_validate({"on_qp_failure": "push"})


def test_contact_episodes_by_hand() -> None:
    d = np.array([0.1, -0.01, -0.02, 0.0, 0.03, -0.001, 0.2, -0.1, -0.1, -0.1])
    np.testing.assert_array_equal(contact_episodes(d), [2, 1, 3])
    assert len(contact_episodes(np.full(5, 0.1))) == 0
