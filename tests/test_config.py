"""Configuration files: the shipped ones load; bad ones give a one-line ConfigError naming the file
and the key path."""

from __future__ import annotations

import copy
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from pydantic import ValidationError

from igtbench.config import ConfigError
from igtbench.model.specs import (
    DEFAULT_ROBOT,
    DEFAULT_SCENARIO,
    TABLE_ROBOT,
    TABLE_SCENARIO,
    RobotSpec,
    ScenarioSpec,
    load_robot_spec,
    load_scenario_spec,
)
from igtbench.model.world import load_world

BASE_ROBOT = yaml.safe_load(DEFAULT_ROBOT.read_text(encoding="utf-8"))
BASE_SCENARIO = yaml.safe_load(DEFAULT_SCENARIO.read_text(encoding="utf-8"))


def write(path: Path, data: Any) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def modified(base: dict, change: Callable[[dict], None]) -> dict:
    data = copy.deepcopy(base)
    change(data)
    return data


def expect_config_error(fn: Callable[[], Any], path: Path, *fragments: str) -> str:
    with pytest.raises(ConfigError) as info:
        fn()
    msg = str(info.value)
    assert "\n" not in msg, msg
    assert msg.startswith(f"{path}: "), msg
    for fragment in fragments:
        assert fragment in msg, msg
    return msg


# --------------------------------------------------------------------------- shipped configs


def test_shipped_configs_load():
    robot = load_robot_spec()
    assert isinstance(robot, RobotSpec)
    assert load_robot_spec(DEFAULT_ROBOT) == robot
    assert [j.name for j in robot.joints] == ["q1_larm", "q2_roll", "q3_angulation"]
    assert [link.name for link in robot.links] == ["larm", "holder", "carc", "detector", "tube"]
    assert sum(len(link.hulls) for link in robot.links) == 20
    assert robot.source_image_distance.value_m == 0.985
    scenario = load_scenario_spec()
    assert isinstance(scenario, ScenarioSpec)
    assert load_scenario_spec(DEFAULT_SCENARIO) == scenario
    assert [o.name for o in scenario.obstacles] == ["table_top", "pedestal", "torso", "head", "legs"]
    assert scenario.start_q == [0.0, 0.0, 0.0]
    table = load_scenario_spec(TABLE_SCENARIO)
    assert [o.name for o in table.obstacles] == ["table_top", "pedestal"]
    raised = load_robot_spec(TABLE_ROBOT)  # extends carm.yaml: the same hulls at the largest SID
    assert raised.links == robot.links and raised.joints == robot.joints
    assert raised.source_image_distance.value_m == raised.source_image_distance.nominal_m == 1.195


def test_shipped_world_loads(tmp_path):
    world = load_world()
    assert world.scenario.source == str(DEFAULT_SCENARIO)
    assert world.distances.min_distance(world.scenario.start_q) > 0.0
    # the same files given explicitly, and copies of them elsewhere
    assert load_world(DEFAULT_ROBOT, DEFAULT_SCENARIO).robot.n_joints == 3
    r = write(tmp_path / "robot.yaml", BASE_ROBOT)
    s = write(tmp_path / "scenario.yaml", BASE_SCENARIO)
    copy_world = load_world(r, s)
    assert copy_world.scenario.source == str(s)
    assert len(copy_world.robot.hulls) == len(world.robot.hulls)


def test_configs_are_immutable():
    spec = load_robot_spec()
    with pytest.raises(ValidationError, match="frozen"):
        spec.name = "other"  # type: ignore[misc]


# --------------------------------------------------------------------------- robot file errors


def _hull_vertices(vertices):
    def change(r):
        r["links"][2]["hulls"][10]["hull"]["vertices"] = vertices  # carc/detector_mount
    return change


ROBOT_ERRORS = [
    # id, change, fragments expected in the message
    ("unknown_top_level_key", lambda r: r.update(colour="blue"), ["colour: Extra inputs are not permitted"]),
    ("unknown_nested_key", lambda r: r["links"][0]["hulls"][0]["box"].update(colour="blue"),
     ["links.0.hulls.0.box.colour: Extra inputs are not permitted"]),
    ("unknown_joint_key", lambda r: r["joints"][2].update(damping=0.1), ["joints.2.damping: Extra inputs"]),
    ("wrong_type_string_for_number", lambda r: r["joints"][1].update(velocity_limit_rad_s="fast"),
     ["joints.1.velocity_limit_rad_s: Input should be a valid number"]),
    ("wrong_type_list_for_number", lambda r: r["joints"][0].update(jerk_limit_rad_s3=[2.0]),
     ["joints.0.jerk_limit_rad_s3: Input should be a valid number"]),
    ("wrong_type_axis", lambda r: r["joints"][0].update(axis="z"), ["joints.0.axis"]),
    ("wrong_type_after_joint", lambda r: r["links"][1].update(after_joint="two"), ["links.1.after_joint"]),
    ("missing_key", lambda r: r.pop("end_effector"), ["end_effector: Field required"]),
    ("negative_limit", lambda r: r["joints"][2].update(acceleration_limit_rad_s2=-0.5),
     ["joints.2.acceleration_limit_rad_s2: Input should be greater than 0"]),
    ("limits_reversed", lambda r: r["joints"][0].update(position_limits_rad=[1.0, -1.0]),
     ["joints.0.position_limits_rad: position_limits_rad must be [lower, upper]"]),
    ("zero_axis", lambda r: r["joints"][1].update(axis=[0.0, 0.0, 0.0]), ["joints.1.axis: axis must be a non-zero"]),
    ("too_few_vertices", _hull_vertices([[0, 0, 0], [1, 0, 0], [0, 1, 0]]),
     ["links.2.hulls.10.hull.vertices: a hull needs at least 4 vertices, got 3"]),
    ("coplanar_vertices", _hull_vertices([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0.3, 0.7, 0]]),
     ["links.2.hulls.10.hull.vertices: vertices are coplanar"]),
    ("collinear_vertices", _hull_vertices([[0, 0, 0], [1, 1, 1], [2, 2, 2], [3, 3, 3]]),
     ["links.2.hulls.10.hull.vertices: vertices are coplanar (or collinear)"]),
    ("vertex_with_two_coordinates", _hull_vertices([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0]]),
     ["links.2.hulls.10.hull.vertices.3.2: Field required"]),
    ("chamfer_too_big", lambda r: r["links"][3]["hulls"][0]["box"].update(chamfer=0.1),
     ["links.3.hulls.0.box: chamfer must be smaller than half the smallest box size"]),
    ("arc_span_too_wide", lambda r: r["links"][2]["hulls"][0]["arc_segment"].update(angle_end_deg=0.0),
     ["links.2.hulls.0.arc_segment: angle_end_deg - angle_start_deg must be in (0, 90]"]),
    ("two_primitives", lambda r: r["links"][1]["hulls"][0].update(cylinder={"radius": 0.1, "length": 0.2}),
     ["links.1.hulls.0: give exactly one of box, cylinder, arc_segment, hull (got box, cylinder)"]),
    ("no_primitive", lambda r: r["links"][1]["hulls"][0].pop("box"), ["links.1.hulls.0: give exactly one", "got none"]),
    ("end_effector_unknown", lambda r: r.update(end_effector="camera"), ["end_effector 'camera' is not one of the links"]),
    ("after_joint_too_large", lambda r: r["links"][4].update(after_joint=4), ["link 'tube' has after_joint 4"]),
    ("duplicate_link_names", lambda r: r["links"][1].update(name="larm"), ["link names must be unique"]),
    ("no_hulls", lambda r: r["links"][1].update(hulls=[]), ["links.1.hulls: List should have at least 1 item"]),
    ("sid_below_range", lambda r: r["source_image_distance"].update(value_m=0.5),
     ["source_image_distance: value_m 0.5 is outside range_m [0.89, 1.195]"]),
    ("sid_above_range", lambda r: r["source_image_distance"].update(value_m=1.3), ["value_m 1.3 is outside range_m"]),
    ("sid_range_reversed", lambda r: r["source_image_distance"].update(range_m=[1.2, 0.9]),
     ["source_image_distance: range_m must be [lower, upper]"]),
    ("sid_unknown_link", lambda r: r["source_image_distance"].update(link="camera"),
     ["source_image_distance.link 'camera' is not one of the links"]),
    ("sid_not_a_number", lambda r: r["source_image_distance"].update(value_m="low"), ["source_image_distance.value_m"]),
]


@pytest.mark.parametrize("change, fragments", [c[1:] for c in ROBOT_ERRORS], ids=[c[0] for c in ROBOT_ERRORS])
def test_bad_robot_file(tmp_path, change, fragments):
    path = write(tmp_path / "robot.yaml", modified(BASE_ROBOT, change))
    expect_config_error(lambda: load_robot_spec(path), path, *fragments)
    expect_config_error(lambda: load_world(path, DEFAULT_SCENARIO), path, *fragments)


def test_several_errors_in_one_line(tmp_path):
    def change(r):
        r.update(colour="blue")
        r["joints"][0].update(velocity_limit_rad_s="fast")
    path = write(tmp_path / "robot.yaml", modified(BASE_ROBOT, change))
    msg = expect_config_error(lambda: load_robot_spec(path), path, "colour", "joints.0.velocity_limit_rad_s")
    assert "; " in msg


def test_sid_moves_only_the_detector_link(tmp_path):
    """SID 0.985 m moves the detector's hulls 0.21 m down the source-detector axis and nothing
    else; a robot file without the key keeps its hulls where they are drawn."""
    from igtbench.model.robot import Robot

    clinical, nominal = Robot.from_file(), Robot.from_file(TABLE_ROBOT)
    no_key = Robot.from_file(write(tmp_path / "r.yaml", {k: v for k, v in BASE_ROBOT.items() if k != "source_image_distance"}))
    assert no_key.sid_m is None
    for a, b, c in zip(clinical.hulls, nominal.hulls, no_key.hulls, strict=False):
        np.testing.assert_array_equal(b.mesh.vertices, c.mesh.vertices)
        shift = [0.0, 0.0, -0.21] if a.name.startswith("detector/") else [0.0, 0.0, 0.0]
        np.testing.assert_allclose(a.mesh.vertices - b.mesh.vertices, np.tile(shift, (len(a.mesh.vertices), 1)), atol=1e-12)
    housing = [h.name for h in clinical.hulls].index("detector/housing")
    assert abs(clinical.hulls[housing].mesh.vertices[:, 2].min() - 0.175) < 1e-12  # face = SID - 0.81


def test_extends_replaces_top_level_keys(tmp_path):
    child = write(tmp_path / "child.yaml", {"extends": str(DEFAULT_ROBOT), "name": "other"})
    spec = load_robot_spec(child)
    assert spec.name == "other" and spec.links == load_robot_spec().links
    missing = write(tmp_path / "orphan.yaml", {"extends": "nope.yaml", "name": "x"})
    expect_config_error(lambda: load_robot_spec(missing), tmp_path / "nope.yaml", "file not found")
    loop = write(tmp_path / "loop.yaml", {"extends": "loop.yaml"})
    expect_config_error(lambda: load_robot_spec(loop), loop, "more than 8 levels")


# --------------------------------------------------------------------------- scenario file errors

SCENARIO_ERRORS = [
    ("unknown_key", lambda s: s["obstacles"][0].update(color="#ffffff"), ["obstacles.0.color: Extra inputs"]),
    ("colour_not_hex", lambda s: s["obstacles"][0].update(colour="white"), ["obstacles.0.colour: String should match"]),
    ("wrong_type_start_q", lambda s: s.update(start_q="zero"), ["start_q: Input should be a valid array"]),
    ("wrong_type_start_value", lambda s: s.update(start_q=[0.0, "up", 0.0]), ["start_q.1: Input should be a valid number"]),
    ("wrong_type_position", lambda s: s["obstacles"][1].update(position=[0.0, 0.0]), ["obstacles.1.position"]),
    ("negative_box_size", lambda s: s["obstacles"][0]["box"].update(size=[2.8, -0.5, 0.06]),
     ["obstacles.0.box.size.1: Input should be greater than 0"]),
    ("no_obstacles", lambda s: s.update(obstacles=[]), ["obstacles: List should have at least 1 item"]),
    ("missing_name", lambda s: s.pop("name"), ["name: Field required"]),
    ("too_few_vertices",
     lambda s: s["obstacles"].append({"name": "tri", "hull": {"vertices": [[0, 0, -2], [1, 0, -2], [0, 1, -2]]}}),
     ["obstacles.5.hull.vertices: a hull needs at least 4 vertices, got 3"]),
    ("coplanar_vertices",
     lambda s: s["obstacles"].append({"name": "flat", "hull": {"vertices": [[0, 0, -2], [1, 0, -2], [0, 1, -2], [1, 1, -2]]}}),
     ["obstacles.5.hull.vertices: vertices are coplanar"]),
]


@pytest.mark.parametrize("change, fragments", [c[1:] for c in SCENARIO_ERRORS], ids=[c[0] for c in SCENARIO_ERRORS])
def test_bad_scenario_file(tmp_path, change, fragments):
    path = write(tmp_path / "scenario.yaml", modified(BASE_SCENARIO, change))
    expect_config_error(lambda: load_scenario_spec(path), path, *fragments)
    expect_config_error(lambda: load_world(DEFAULT_ROBOT, path), path, *fragments)


# --------------------------------------------------------------------------- the world: start pose


@pytest.mark.parametrize("start_q, fragment", [
    ([0.0, 0.0, 1.5], "start_q: [0.0, 0.0, 1.5] is outside the joint limits of 'azurion_like_carm'"),
    ([-1.6, 0.0, 0.0], "start_q: [-1.6, 0.0, 0.0] is outside the joint limits"),
    ([0.0, 2.5, 0.0], "is outside the joint limits"),
])
def test_start_pose_outside_limits(tmp_path, start_q, fragment):
    path = write(tmp_path / "scenario.yaml", modified(BASE_SCENARIO, lambda s: s.update(start_q=start_q)))
    load_scenario_spec(path)  # the file itself is fine; only the robot knows the limits
    expect_config_error(lambda: load_world(DEFAULT_ROBOT, path), path, fragment)


def test_start_pose_wrong_length(tmp_path):
    path = write(tmp_path / "scenario.yaml", modified(BASE_SCENARIO, lambda s: s.update(start_q=[0.0, 0.0])))
    expect_config_error(lambda: load_world(DEFAULT_ROBOT, path), path, "start_q: expected 3 joint values, got 2")


def test_start_pose_in_collision(tmp_path):
    # a block in the detector housing (0.5 x 0.5 x 0.15 m box centred 0.25 m above the isocenter at SID 0.985 m)
    block = {"name": "block", "box": {"size": [0.2, 0.2, 0.1]}, "position": [0.0, 0.0, 0.225]}
    path = write(tmp_path / "scenario.yaml", modified(BASE_SCENARIO, lambda s: s["obstacles"].append(block)))
    expect_config_error(lambda: load_world(DEFAULT_ROBOT, path), path,
                        "start_q: robot hull 'detector/housing' collides with obstacle 'block' at the start pose")


def test_start_pose_in_collision_from_the_pose(tmp_path):
    # the shipped obstacles, but a start pose that turns the C-arc into the table (q3 = 1.0)
    table = yaml.safe_load(TABLE_SCENARIO.read_text(encoding="utf-8"))
    path = write(tmp_path / "scenario.yaml", modified(table, lambda s: s.update(start_q=[0.0, 0.0, 1.0])))
    msg = expect_config_error(lambda: load_world(TABLE_ROBOT, path), path, "start_q: robot hull", "at the start pose")
    assert "collides with obstacle 'table_top'" in msg or "collides with obstacle 'pedestal'" in msg
    # at the clinical SID a small angulation already brings the detector onto the patient
    path = write(tmp_path / "clinical.yaml", modified(BASE_SCENARIO, lambda s: s.update(start_q=[0.0, 0.0, 0.7])))
    msg = expect_config_error(lambda: load_world(DEFAULT_ROBOT, path), path, "start_q: robot hull 'detector/housing'")
    assert "collides with obstacle 'torso'" in msg or "collides with obstacle 'head'" in msg


# --------------------------------------------------------------------------- files


def test_missing_file(tmp_path):
    missing = tmp_path / "nope.yaml"
    expect_config_error(lambda: load_robot_spec(missing), missing, "file not found")
    expect_config_error(lambda: load_scenario_spec(missing), missing, "file not found")
    expect_config_error(lambda: load_world(missing, DEFAULT_SCENARIO), missing, "file not found")
    expect_config_error(lambda: load_world(DEFAULT_ROBOT, missing), missing, "file not found")
    expect_config_error(lambda: load_world(DEFAULT_ROBOT, tmp_path), tmp_path, "file not found")  # a directory


@pytest.mark.parametrize("text, line", [
    ("name: [unclosed\njoints: 1\n", 2),
    ("name: carm\n  joints: - 1\n", 2),
    ("name: carm\njoints:\n  - {name: q1, axis: [0, 0, 1]\n", 4),
])
def test_invalid_yaml(tmp_path, text, line):
    path = tmp_path / "robot.yaml"
    path.write_text(text, encoding="utf-8")
    expect_config_error(lambda: load_robot_spec(path), path, f"not valid YAML (line {line})")
    expect_config_error(lambda: load_world(path, DEFAULT_SCENARIO), path, "not valid YAML")


@pytest.mark.parametrize("text", ["", "- 1\n- 2\n", "just a string\n", "42\n"])
def test_top_level_not_a_mapping(tmp_path, text):
    path = tmp_path / "scenario.yaml"
    path.write_text(text, encoding="utf-8")
    expect_config_error(lambda: load_scenario_spec(path), path, "expected a mapping at the top level")


# --------------------------------------------------------------------------- non-finite numbers


@pytest.mark.parametrize("change, key", [
    (lambda r: r["joints"][0].update(axis=[float("nan"), 0.0, 1.0]), "joints.0.axis.0"),  # fcl segfaults later
    (lambda r: r["joints"][1].update(velocity_limit_rad_s=float("inf")), "joints.1.velocity_limit_rad_s"),
    (lambda r: r["links"][0]["hulls"][0].update(position=[0.7, float("nan"), 1.75]), "links.0.hulls.0.position.1"),
], ids=["nan_axis", "inf_velocity_limit", "nan_hull_position"])
def test_non_finite_robot_values(tmp_path, change, key):
    path = write(tmp_path / "robot.yaml", modified(BASE_ROBOT, change))
    expect_config_error(lambda: load_robot_spec(path), path, key)


@pytest.mark.parametrize("change, key", [
    (lambda s: s["obstacles"][0].update(position=[float("nan"), 0.0, -0.23]), "obstacles.0.position.0"),
    (lambda s: s["obstacles"][1].update(position=[float("inf"), 0.0, -0.65]), "obstacles.1.position.0"),
    (lambda s: s["obstacles"][0].update(rpy=[0.0, float("nan"), 0.0]), "obstacles.0.rpy.1"),
], ids=["nan_position", "inf_position", "nan_rpy"])
def test_non_finite_scenario_values(tmp_path, change, key):
    path = write(tmp_path / "scenario.yaml", modified(BASE_SCENARIO, change))
    expect_config_error(lambda: load_world(DEFAULT_ROBOT, path), path, key)


def test_nan_start_q_is_refused(tmp_path):
    # already a ConfigError today: nan fails the joint-limit check in build_world
    path = write(tmp_path / "scenario.yaml", modified(BASE_SCENARIO, lambda s: s.update(start_q=[float("nan"), 0.0, 0.0])))
    expect_config_error(lambda: load_world(DEFAULT_ROBOT, path), path, "start_q")
