"""Kinematics of the C-arm model: hand-computed poses, design numbers, Jacobians, CasADi = numpy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from igtbench.model.robot import Robot
from igtbench.model.specs import TABLE_ROBOT, TABLE_SCENARIO
from igtbench.model.world import load_world

HALF_PI = 0.5 * np.pi


def rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rx(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def ry(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def apply(h: np.ndarray, p) -> np.ndarray:
    return h[:3, :3] @ np.asarray(p, dtype=float) + h[:3, 3]


@pytest.fixture(scope="module")
def robot() -> Robot:
    """At the nominal SID (1.195 m), where the robot file draws the detector."""
    return Robot.from_file(TABLE_ROBOT)


@pytest.fixture(scope="module")
def world():
    return load_world(TABLE_ROBOT, TABLE_SCENARIO)


def random_qs(robot: Robot, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(robot.limits.q_min, robot.limits.q_max, size=(n, robot.n_joints))


def hull_index(robot: Robot, name: str) -> int:
    return [h.name for h in robot.hulls].index(name)


# --------------------------------------------------------------------------- structure


def test_model_structure(robot):
    assert robot.n_joints == 3
    assert robot.link_names == ["larm", "holder", "carc", "detector", "tube"]
    assert robot.link_frames.tolist() == [1, 2, 3, 3, 3]
    assert robot.link_names[robot.ee_link] == "detector"
    np.testing.assert_array_equal(robot.axes, np.eye(3)[[2, 0, 1]])  # z, x, y
    np.testing.assert_array_equal(robot.origins, np.zeros((3, 3)))


# --------------------------------------------------------------------------- hand-computed poses


def test_zero_pose_is_identity_for_every_frame_and_link(robot):
    q = np.zeros(robot.n_joints)
    for frame in robot.joint_frames(q):
        np.testing.assert_array_equal(frame, np.eye(4))
    for li, name in enumerate(robot.link_names):
        np.testing.assert_array_equal(robot.link_pose(q, li), np.eye(4))
        np.testing.assert_array_equal(robot.link_pose(q, name), np.eye(4))
    np.testing.assert_array_equal(robot.link_poses(q), np.broadcast_to(np.eye(4), (5, 4, 4)))


def test_hull_centres_at_zero_pose(robot):
    """The hand-computed points below are the vertex centres of these hulls."""
    np.testing.assert_allclose(robot.hulls[hull_index(robot, "detector/housing")].mesh.centre, [0, 0, 0.46], atol=1e-12)
    np.testing.assert_allclose(robot.hulls[hull_index(robot, "tube/housing")].mesh.centre, [0, 0, -0.83], atol=1e-12)
    np.testing.assert_allclose(robot.hulls[hull_index(robot, "holder/carriage")].mesh.centre, [1.12, 0, 0], atol=1e-12)


DETECTOR = np.array([0.0, 0.0, 0.46])
DETECTOR_EDGE = np.array([0.25, 0.0, 0.46])  # a point on the detector's +x side
TUBE = np.array([0.0, 0.0, -0.83])
CARRIAGE = np.array([1.12, 0.0, 0.0])

QUARTER_TURNS = [
    # joint, rotation, {link: (point at q = 0, expected world point)}
    (0, rz(HALF_PI), {"detector": [(DETECTOR, [0, 0, 0.46]), (DETECTOR_EDGE, [0, 0.25, 0.46])],
                      "tube": [(TUBE, [0, 0, -0.83])],
                      "holder": [(CARRIAGE, [0, 1.12, 0])],
                      "larm": [(CARRIAGE, [0, 1.12, 0])]}),
    (1, rx(HALF_PI), {"detector": [(DETECTOR, [0, -0.46, 0]), (DETECTOR_EDGE, [0.25, -0.46, 0])],
                      "tube": [(TUBE, [0, 0.83, 0])],
                      "holder": [(CARRIAGE, [1.12, 0, 0]), ([1.12, 0, 0.25], [1.12, -0.25, 0])],
                      "larm": [([1.36, 0, 0.95], [1.36, 0, 0.95])]}),
    (2, ry(HALF_PI), {"detector": [(DETECTOR, [0.46, 0, 0]), (DETECTOR_EDGE, [0.46, 0, -0.25])],
                      "tube": [(TUBE, [-0.83, 0, 0])],
                      "carc": [([0.95, 0, 0], [0, 0, -0.95])],
                      "holder": [(CARRIAGE, [1.12, 0, 0])],
                      "larm": [([0.7, 0, 1.75], [0.7, 0, 1.75])]}),
]


@pytest.mark.parametrize("joint, rot, points", QUARTER_TURNS, ids=["q1", "q2", "q3"])
def test_single_joint_quarter_turns(robot, joint, rot, points):
    q = np.zeros(3)
    q[joint] = HALF_PI
    for li, name in enumerate(robot.link_names):
        pose = robot.link_pose(q, name)
        moved = robot.link_frames[li] > joint  # the link is carried by this joint
        np.testing.assert_allclose(pose[:3, :3], rot if moved else np.eye(3), atol=1e-15)
        np.testing.assert_allclose(pose[:3, 3], 0.0, atol=1e-15)  # all axes through the isocenter
        np.testing.assert_array_equal(pose[3], [0, 0, 0, 1])
    for name, pairs in points.items():
        pose = robot.link_pose(q, name)
        for p0, expected in pairs:
            np.testing.assert_allclose(apply(pose, p0), expected, atol=1e-15)


def test_detector_hull_follows_quarter_turns(robot):
    """The world vertices of the housing hull are its link vertices moved by the link pose."""
    h = hull_index(robot, "detector/housing")
    for joint, rot, expected_centre in [(0, rz(HALF_PI), [0, 0, 0.46]), (1, rx(HALF_PI), [0, -0.46, 0]),
                                        (2, ry(HALF_PI), [0.46, 0, 0])]:
        q = np.zeros(3)
        q[joint] = HALF_PI
        world = robot.hull_world_vertices(q, h)
        np.testing.assert_allclose(world, robot.hulls[h].mesh.vertices @ rot.T, atol=1e-15)
        np.testing.assert_allclose(world.mean(axis=0), expected_centre, atol=1e-12)


def test_carc_rotation_is_rz_rx_ry(robot):
    for q in random_qs(robot, 25, seed=1):
        expected = {
            "larm": rz(q[0]),
            "holder": rz(q[0]) @ rx(q[1]),
            "carc": rz(q[0]) @ rx(q[1]) @ ry(q[2]),
            "detector": rz(q[0]) @ rx(q[1]) @ ry(q[2]),
            "tube": rz(q[0]) @ rx(q[1]) @ ry(q[2]),
        }
        for name, rot in expected.items():
            pose = robot.link_pose(q, name)
            np.testing.assert_allclose(pose[:3, :3], rot, atol=1e-14)
            np.testing.assert_allclose(pose[:3, 3], 0.0, atol=1e-14)
        # the joint axes in world coordinates are the successive rotated axes
        axes, points = robot.world_axes(q)
        np.testing.assert_allclose(axes, [[0, 0, 1], rz(q[0]) @ [1, 0, 0], rz(q[0]) @ rx(q[1]) @ [0, 1, 0]], atol=1e-14)
        np.testing.assert_allclose(points, 0.0, atol=1e-14)


def test_within_limits(robot):
    assert robot.within_limits(np.zeros(3))
    assert robot.within_limits(robot.limits.q_max)
    assert not robot.within_limits([0.0, 0.0, 1.01])
    assert not robot.within_limits([-1.6, 0.0, 0.0])


# --------------------------------------------------------------------------- design numbers


def test_detector_face_is_0385_above_isocenter(robot):
    h = hull_index(robot, "detector/housing")
    v0 = robot.hull_world_vertices(np.zeros(3), h)
    assert abs(v0[:, 2].min() - 0.385) < 1e-9
    # The face stays 0.385 m from the isocenter along the detector axis at any pose.
    for q in random_qs(robot, 10, seed=2):
        axis = robot.link_pose(q, "detector")[:3, 2]
        assert abs((robot.hull_world_vertices(q, h) @ axis).min() - 0.385) < 1e-9


def test_focal_spot_inside_tube_housing(robot):
    h = hull_index(robot, "tube/housing")
    verts = robot.hull_world_vertices(np.zeros(3), h)
    eq = ConvexHull(verts).equations
    focal = np.array([0.0, 0.0, -0.81])
    margins = eq[:, :3] @ focal + eq[:, 3]  # <= 0 inside
    assert margins.max() < -0.01  # inside, more than 1 cm from every face
    # the housing is a 16-sided prism of radius >= 0.15 about the y axis, centred at z = -0.83
    rel = verts - [0.0, 0.0, -0.83]
    np.testing.assert_allclose(np.abs(rel[:, 1]), 0.20, atol=1e-12)
    np.testing.assert_allclose(np.hypot(rel[:, 0], rel[:, 2]), 0.15 / np.cos(np.pi / 16), atol=1e-12)
    # source-image distance
    det = robot.hull_world_vertices(np.zeros(3), hull_index(robot, "detector/housing"))
    assert abs(det[:, 2].min() - focal[2] - 1.195) < 1e-9


def test_default_world_start_pose_is_collision_free(world):
    q0 = world.scenario.start_q
    np.testing.assert_array_equal(q0, np.zeros(3))
    assert world.robot.within_limits(q0)
    hd = world.distances.hull_distances(q0)
    assert hd.min_distance_m > 0.0
    assert world.distances.min_distance(q0) > 0.0


# --------------------------------------------------------------------------- Jacobians


def _vee(m: np.ndarray) -> np.ndarray:
    return np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]]) / 2.0


def test_jacobian_matches_finite_differences_of_detector_orientation(robot):
    h = 1e-6
    for q in np.vstack([np.zeros(3), random_qs(robot, 15, seed=3)]):
        jac = robot.jacobian(q)
        assert jac.shape == (3, 3)
        rot = robot.link_pose(q, "detector")[:3, :3]
        for j in range(3):
            dq = np.zeros(3)
            dq[j] = h
            r_plus = robot.link_pose(q + dq, "detector")[:3, :3]
            r_minus = robot.link_pose(q - dq, "detector")[:3, :3]
            # R(q + h e_j) R(q)^T ~ I + h [omega]x  (central difference)
            omega_skew = (r_plus - r_minus) @ rot.T / (2.0 * h)
            np.testing.assert_allclose(omega_skew + omega_skew.T, 0.0, atol=1e-8)
            np.testing.assert_allclose(jac[:, j], _vee(omega_skew), atol=1e-8)


def test_point_jacobian_matches_finite_differences(robot):
    h = 1e-6
    rng = np.random.default_rng(4)
    for q in random_qs(robot, 10, seed=5):
        for li in range(len(robot.link_names)):
            r = rng.uniform(-1.5, 1.5, 3)  # fixed point in link coordinates
            p = apply(robot.link_pose(q, li), r)
            jac = robot.point_jacobian(q, li, p)
            assert jac.shape == (3, 3)
            for j in range(3):
                dq = np.zeros(3)
                dq[j] = h
                fd = (apply(robot.link_pose(q + dq, li), r) - apply(robot.link_pose(q - dq, li), r)) / (2.0 * h)
                np.testing.assert_allclose(jac[:, j], fd, atol=1e-8)
            # joints after the link's frame do not move it
            np.testing.assert_array_equal(jac[:, robot.link_frames[li]:], 0.0)


# --------------------------------------------------------------------------- CasADi


def test_casadi_functions_equal_numpy(robot):
    fns = robot.casadi_functions()
    expected = {"J"} | {f"H_{n}" for n in robot.link_names} | {f"Jp_{n}" for n in robot.link_names}
    assert set(fns) == expected
    rng = np.random.default_rng(6)
    for q in np.vstack([np.zeros(3), random_qs(robot, 20, seed=7)]):
        np.testing.assert_allclose(np.array(fns["J"](q)), robot.jacobian(q), atol=1e-14)
        for li, name in enumerate(robot.link_names):
            np.testing.assert_allclose(np.array(fns[f"H_{name}"](q)), robot.link_pose(q, li), atol=1e-14)
            p = rng.uniform(-2.0, 2.0, 3)
            np.testing.assert_allclose(np.array(fns[f"Jp_{name}"](q, p)), robot.point_jacobian(q, li, p), atol=1e-14)


def test_batched_link_poses_equal_single_ones(robot):
    """(K, n) configurations at once give, bit for bit, the poses of one call per configuration."""
    rng = np.random.default_rng(5)
    qs = rng.uniform(robot.limits.q_min, robot.limits.q_max, size=(7, robot.n_joints))
    batched = robot.link_poses(qs)
    assert batched.shape == (7, len(robot.link_names), 4, 4)
    for q, poses in zip(qs, batched, strict=False):
        np.testing.assert_array_equal(poses, robot.link_poses(q))


# --------------------------------------------------------------------------- held joints


def _carm_spec() -> dict:
    from igtbench.config import read_config
    from igtbench.model.specs import DEFAULT_ROBOT

    return read_config(DEFAULT_ROBOT)


def _robot(data: dict) -> Robot:
    from igtbench.config import parse_model
    from igtbench.model.specs import RobotSpec

    return Robot(parse_model(RobotSpec, data, "robot"))


def test_the_source_image_distance_is_a_held_prismatic_joint():
    """The C-arm's SID written as a fourth, prismatic joint held at value - nominal (the
    detector after it) is the same robot as the file's source_image_distance block."""
    data = _carm_spec()
    sid = data.pop("source_image_distance")
    data["joints"].append({"name": "sid", "type": "prismatic", "axis": sid["axis"],
                           "position_limits_rad": [sid["range_m"][0] - sid["nominal_m"], 0.0],
                           "velocity_limit_rad_s": 0.05, "acceleration_limit_rad_s2": 0.1, "jerk_limit_rad_s3": 1.0,
                           "held": sid["value_m"] - sid["nominal_m"]})
    for link in data["links"]:
        if link["name"] == sid["link"]:
            link["after_joint"] = 4
    held, block = _robot(data), Robot.from_file()
    assert held.n_joints == 3 and held.held_joint_names == ["sid"] and held.link_names == block.link_names
    for q in random_qs(block, 20, seed=5):
        for h in range(len(block.hulls)):
            assert np.abs(held.hull_world_vertices(q, h) - block.hull_world_vertices(q, h)).max() < 1e-12
        assert np.abs(held.jacobian(q) - block.jacobian(q)).max() < 1e-12


def test_a_held_revolute_joint_is_the_chain_evaluated_at_its_value():
    """Holding the C-arm's roll at 0.3 rad: every hull and the task Jacobian at (q1, q3) equal the
    full chain's at (q1, 0.3, q3) (its roll column dropped)."""
    data = _carm_spec()
    data["joints"][1]["held"] = 0.3
    held, full = _robot(data), Robot.from_file()
    assert held.n_joints == 2 and held.joint_names == ["q1_larm", "q3_angulation"]
    assert held.limits.q_max.tolist() == [full.limits.q_max[0], full.limits.q_max[2]]
    for q in random_qs(held, 20, seed=6):
        q_full = np.array([q[0], 0.3, q[1]])
        for h in range(len(full.hulls)):
            assert np.abs(held.hull_world_vertices(q, h) - full.hull_world_vertices(q_full, h)).max() < 1e-12
        assert np.abs(held.jacobian(q) - full.jacobian(q_full)[:, [0, 2]]).max() < 1e-12
        assert np.abs(np.asarray(held.casadi_functions()["J"](q)) - held.jacobian(q)).max() < 1e-12


def test_a_held_value_outside_the_limits_is_refused():
    from igtbench.config import ConfigError

    data = _carm_spec()
    data["joints"][1]["held"] = 2.5
    with pytest.raises(ConfigError, match=r"held: 2.5 is outside position_limits_rad \[-2, 2\]"):
        _robot(data)
