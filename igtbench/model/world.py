"""A robot in a scenario, loaded from files and checked together (start pose valid, no collision)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from igtbench.config import ConfigError
from igtbench.model.distance import DistanceModel
from igtbench.model.robot import Robot
from igtbench.model.scenario import Scenario
from igtbench.model.self_collision import SelfCollision
from igtbench.model.specs import DEFAULT_ROBOT, DEFAULT_SCENARIO


@dataclass
class World:
    robot: Robot
    scenario: Scenario
    distances: DistanceModel
    self_collision: SelfCollision | None = None  # the robot's self pairs (None: it has none)


def build_world(robot: Robot, scenario: Scenario) -> World:
    """Combine a robot and a scenario; the start pose must be in the limits and collision-free."""
    src = scenario.source
    if scenario.start_q.size == 0:
        if robot.home_q is None:
            raise ConfigError(f"{src}: start_q: not given, and robot '{robot.name}' has no home_q")
        scenario = replace(scenario, start_q=robot.home_q.copy())
    if scenario.start_q.shape != (robot.n_joints,):
        raise ConfigError(
            f"{src}: start_q: expected {robot.n_joints} joint values, got {scenario.start_q.size}"
        )
    if not robot.within_limits(scenario.start_q):
        raise ConfigError(f"{src}: start_q: {scenario.start_q.tolist()} is outside the joint limits of '{robot.name}'")
    distances = DistanceModel(robot, scenario)
    hd = distances.hull_distances(scenario.start_q)
    if hd.min_distance_m <= 0.0:
        h = int(hd.distance_m.argmin())
        raise ConfigError(
            f"{src}: start_q: robot hull '{robot.hulls[h].name}' collides with obstacle "
            f"'{scenario.obstacle_names[hd.obstacle_index[h]]}' at the start pose"
        )
    sc = SelfCollision(robot) if robot.spec.self_collision is not None else None
    if sc is not None and not sc.pairs:
        sc = None
    if sc is not None:
        pd = sc.pair_distances(scenario.start_q)
        k = int(pd.distance_m.argmin())
        if pd.distance_m[k] <= 0.0:
            a, b = sc.pair_names[k]
            raise ConfigError(f"{src}: start_q: robot link '{a}' collides with its link '{b}' at the start pose")
    return World(robot, scenario, distances, sc)


def load_world(robot_path: Path | str | None = None, scenario_path: Path | str | None = None) -> World:
    robot = Robot.from_file(robot_path or DEFAULT_ROBOT)
    scenario = Scenario.from_file(scenario_path or DEFAULT_SCENARIO)
    return build_world(robot, scenario)
