"""Self-collision: which pairs are checked, their distances by hand, a constructed self-collision
counted by the simulator, and avoided by the MPC when the pair is constrained."""

from __future__ import annotations

import numpy as np
import pytest

from igtbench.config import ConfigError, parse_model
from igtbench.control.registry import load_params, make_controller
from igtbench.model.robot import Robot
from igtbench.model.scenario import Scenario
from igtbench.model.self_collision import SelfCollision
from igtbench.model.specs import RobotSpec, ScenarioSpec
from igtbench.model.world import build_world
from igtbench.sim.movements import Movement
from igtbench.sim.simulator import simulate

LIMITS = {"velocity_limit_rad_s": 0.5, "acceleration_limit_rad_s2": 2.0, "jerk_limit_rad_s3": 20.0}


def folding_arm(constrain: bool, pairs: object = (("forearm", "column"),)) -> dict:
    """A column turning about z (with a plate sticking out along +x at z 0.30-0.35) and a forearm
    pitching about y at (0, 0, 0.5), 0.13 m above the plate at q = 0. The task is the forearm's
    angular velocity, so a command about +y tilts it down onto the plate."""
    return {
        "name": "folding_arm", "end_effector": "forearm",
        "joints": [
            {"name": "yaw", "axis": [0, 0, 1], "position_limits_rad": [-3, 3], **LIMITS},
            {"name": "pitch", "axis": [0, 1, 0], "origin": [0, 0, 0.5], "position_limits_rad": [-2, 2], **LIMITS},
        ],
        "links": [
            {"name": "column", "after_joint": 1, "hulls": [
                {"name": "post", "box": {"size": [0.1, 0.1, 0.3]}, "position": [0, 0, 0.15]},
                {"name": "plate", "box": {"size": [0.4, 0.2, 0.05]}, "position": [0.3, 0, 0.325]}]},
            {"name": "forearm", "after_joint": 2, "hulls": [
                {"name": "beam", "box": {"size": [0.4, 0.08, 0.04]}, "position": [0.25, 0, 0.5]}]},
        ],
        "self_collision": {"pairs": [list(p) for p in pairs], "constrain": constrain},
    }


SCENE = {"name": "far", "obstacles": [{"name": "wall", "box": {"size": [0.1, 1, 1]}, "position": [-2, 0, 0.5]}],
         "start_q": [0.0, 0.0]}


def world_of(robot: dict):
    return build_world(Robot(parse_model(RobotSpec, robot, "robot")), Scenario.from_spec(parse_model(ScenarioSpec, SCENE, "s")))


def test_pair_distance_by_hand():
    world = world_of(folding_arm(False))
    sc = world.self_collision
    assert sc is not None and sc.pair_names == [("forearm", "column")]
    d = sc.pair_distances(np.zeros(2))
    assert d.distance_m[0] == pytest.approx(0.48 - 0.35, abs=1e-9)  # the beam's bottom over the plate's top
    assert d.normal[0] == pytest.approx([0, 0, 1], abs=1e-9)  # from the column toward the forearm
    # Tilted by 0.15 rad about y the beam's lower far corner is the nearest point.
    th = 0.15
    corner = np.array([0.45, 0.0, 0.48 - 0.5])
    rot = np.array([[np.cos(th), 0, np.sin(th)], [0, 1, 0], [-np.sin(th), 0, np.cos(th)]])
    z = (rot @ corner)[2] + 0.5
    assert sc.pair_distances(np.array([0.0, th])).distance_m[0] == pytest.approx(z - 0.35, abs=1e-9)


def test_auto_pairs_skip_adjacent_rigid_allowed_and_touching_links():
    robot = folding_arm(False)
    robot["joints"].append({"name": "wrist", "axis": [0, 1, 0], "origin": [0.45, 0, 0.5],
                            "position_limits_rad": [-2, 2], **LIMITS})
    robot["links"].append({"name": "hand", "after_joint": 3, "hulls": [
        {"name": "h", "box": {"size": [0.2, 0.06, 0.04]}, "position": [0.56, 0, 0.5]}]})
    robot["links"].append({"name": "foot", "after_joint": 0, "hulls": [
        {"name": "f", "box": {"size": [0.5, 0.5, 0.05]}, "position": [0, 0, -0.2]}]})
    robot["links"].append({"name": "sensor", "after_joint": 1, "hulls": [  # touches the column: never checked
        {"name": "s", "box": {"size": [0.05, 0.05, 0.05]}, "position": [-0.075, 0, 0.3]}]})
    robot["self_collision"] = {"pairs": "auto"}
    names = SelfCollision(Robot(parse_model(RobotSpec, robot, "r"))).pair_names
    # hand-column (2 joints apart), foot-forearm and foot-hand (the base, 2 and 3 apart); sensor-forearm and
    # sensor-hand are 1 and 2 apart: only the latter. column-sensor share a frame; foot-column are adjacent.
    assert sorted(map(sorted, names)) == sorted(map(sorted, [("column", "hand"), ("foot", "forearm"), ("foot", "hand"),
                                                             ("sensor", "hand")]))
    robot["self_collision"] = {"pairs": "auto", "allow": [["foot", "hand"]]}
    names = SelfCollision(Robot(parse_model(RobotSpec, robot, "r"))).pair_names
    assert ("foot", "hand") not in names and ("hand", "foot") not in names


def test_a_pair_naming_an_unknown_link_is_refused():
    with pytest.raises(ConfigError, match="'elbow' is not one of the links"):
        parse_model(RobotSpec, folding_arm(False, pairs=[("forearm", "elbow")]), "robot")


def test_a_start_in_self_collision_is_refused():
    scene = dict(SCENE, start_q=[0.0, 0.9])
    with pytest.raises(ConfigError, match="collides with its link"):
        build_world(Robot(parse_model(RobotSpec, folding_arm(False), "r")),
                    Scenario.from_spec(parse_model(ScenarioSpec, scene, "s")))


MOVEMENT = Movement(0, np.array([[0.0, 0.3, 0.0]]), 6.0)  # tilt the forearm down for 6 s (1.8 rad asked)


def _run(constrain: bool):
    world = world_of(folding_arm(constrain))
    params = load_params(None, "baseline", N=8, eps_ub=0.02)
    return simulate(world, make_controller("baseline", world, params), MOVEMENT)


def test_a_self_collision_is_counted():
    traj = _run(constrain=False)
    assert traj.self_collided and traj.collided
    assert traj.self_min_distance_m is not None and traj.self_min_distance_m < 0.0
    assert traj.min_distance_m > 1.0  # the far wall is never near: the collision is the robot's own


def test_a_constrained_self_pair_is_avoided():
    traj = _run(constrain=True)
    assert not traj.collided
    assert traj.self_min_distance_m is not None and 0.0 < traj.self_min_distance_m < 0.05  # it came close and stopped
    assert traj.qp_failures == 0


def test_the_pairs_adjoint_jacobian_equals_generic_ad():
    import casadi as ca

    from igtbench.control.problem import MPCParams, MPCProblem

    robot = Robot(parse_model(RobotSpec, folding_arm(True, pairs=[("forearm", "column")]), "r"))
    problem = MPCProblem(robot, np.array([0, 1]), MPCParams(N=5), pair_links=np.array([[1, 0]]))
    U, q0 = ca.SX.sym("U", 2 * 5), ca.SX.sym("q0", 2)
    S0, snrm, sd0 = ca.SX.sym("S0", 6), ca.SX.sym("n", 3), ca.SX.sym("d", 1)
    fast = ca.Function("f", [U, q0, S0, snrm, sd0], list(problem.pair_distances_sym(U, q0, S0, snrm, sd0)))
    ad = ca.Function("g", [U, q0, S0, snrm, sd0], list(problem.pair_distances_sym(U, q0, S0, snrm, sd0, adjoint=False)))
    rng = np.random.default_rng(3)
    for _ in range(5):
        args = [rng.normal(size=10) * 0.3, rng.normal(size=2) * 0.5, rng.normal(size=6) * 0.3, rng.normal(size=3),
                rng.normal(size=1)]
        (d1, g1), (d2, g2) = fast(*args), ad(*args)
        assert np.abs(np.asarray(d1) - np.asarray(d2)).max() < 1e-12
        assert np.abs(np.asarray(g1) - np.asarray(g2)).max() < 1e-10


def test_the_pruned_minimum_equals_every_pair_visited():
    world = world_of(folding_arm(False))
    sc = world.self_collision
    assert sc is not None
    rng = np.random.default_rng(5)
    for q in rng.uniform([-3, -2], [3, 2], size=(50, 2)):
        assert sc.min_distance(q) == sc.pair_distances(q).distance_m.min()


def _pair_selection(future_steps: list[int]):
    from igtbench.control.self_pairs import PairSelection

    world = world_of(folding_arm(True))
    return world, PairSelection(world.self_collision, future_steps, ts_s=0.1)


def test_without_motion_the_future_pairs_are_the_current_ones():
    _, sel = _pair_selection([2, 4])
    assert sel.pair_links.tolist() == [[1, 0]] * 3  # forearm (link 1) and column (link 0), now and at n_i = 2, 4
    pairs = sel.select(np.array([0.0, 0.1]), np.zeros((4, 2)))
    for k in (1, 2):
        assert pairs.distances_m[k] == pytest.approx(pairs.distances_m[0], abs=1e-12)
        assert pairs.points_a[k] == pytest.approx(pairs.points_a[0], abs=1e-12)
        assert pairs.points_b[k] == pytest.approx(pairs.points_b[0], abs=1e-12)


def test_a_future_pair_is_the_pair_at_the_predicted_pose_carried_back():
    world, sel = _pair_selection([3])
    q, plan = np.array([0.2, 0.05]), np.tile([0.1, 0.2], (4, 1))
    q_f = q + 0.1 * 3 * np.array([0.1, 0.2])  # x_{3|k}: three samples of the plan
    pairs = sel.select(q, plan)
    at_f = world.self_collision.pair_distances(q_f)
    robot = world.robot
    # Carried back on its own link: the forearm's point moved by H(q) H(q_f)^-1, the column's likewise.
    for side, point_f, link in ((pairs.points_a, at_f.point_a, 1), (pairs.points_b, at_f.point_b, 0)):
        back = robot.link_pose(q_f, link) @ np.linalg.inv(robot.link_pose(q, link)) @ np.append(side[1], 1.0)
        assert back[:3] == pytest.approx(point_f[0], abs=1e-12)
    # The row's distance predicts d_f once the plan has moved the points to where they were found.
    assert pairs.normals[1] == pytest.approx(at_f.normal[0], abs=1e-12)
    shift = (at_f.point_a[0] - pairs.points_a[1]) - (at_f.point_b[0] - pairs.points_b[1])
    moved = pairs.distances_m[1] + at_f.normal[0] @ shift
    assert moved == pytest.approx(at_f.distance_m[0], abs=1e-12)


def test_the_predictive_controller_constrains_future_pairs_and_avoids_the_self_collision():
    world = world_of(folding_arm(True))
    params = load_params(None, "predictive", N=8, eps_ub=0.02)
    controller = make_controller("predictive", world, params)
    assert controller.core.problem.n_pairs == 2  # the pair now and at n_i = N / 2
    traj = simulate(world, controller, MOVEMENT)
    assert not traj.collided and traj.qp_failures == 0
    assert traj.self_min_distance_m is not None and 0.0 < traj.self_min_distance_m < 0.05


def test_the_task_tracking_weight_scales_q():
    """``task.tracking_weight`` multiplies the controller's Q: Q = 5 on a robot of weight 1 and
    Q = 1 on the same robot of weight 5 take the same steps."""
    heavy = folding_arm(False)
    heavy["task"] = {"tracking_weight": 5.0}
    runs = []
    for robot, q in ((folding_arm(False), 5.0), (heavy, 1.0)):
        world = world_of(robot)
        controller = make_controller("predictive", world, load_params(None, "predictive", N=6, Q=q))
        runs.append(simulate(world, controller, Movement(0, np.array([[0.0, 0.2, 0.0]]), 1.0)).u)
    assert np.array_equal(runs[0], runs[1])
    world = world_of(folding_arm(False))  # and the weight is felt: Q = 1 tracks slower than Q = 5
    slow = simulate(world, make_controller("predictive", world, load_params(None, "predictive", N=6, Q=1.0)),
                    Movement(0, np.array([[0.0, 0.2, 0.0]]), 1.0)).u
    assert np.abs(slow).sum() < np.abs(runs[0]).sum()
