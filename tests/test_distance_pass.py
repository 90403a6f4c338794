"""The compiled distance pass against its numpy forms, hand-computed kinematics and fcl itself.

The kernels (:mod:`igtbench.model.distance_kernels`) must give the numpy forms' numbers bit for
bit: the same link poses (they reach fcl), the same pairs asked and chosen, the same witness
points, normals and Alg. 1-3 points, and so the same closed loop. Each test runs both forms in
one process, switching with ``IGTBENCH_NUMBA``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import fcl
import numpy as np
import pytest

from igtbench.config import parse_model
from igtbench.control.points import _NUMPY_FORMS, _compiled_forms
from igtbench.control.registry import load_params, make_controller
from igtbench.control.shrink import smooth_future_points
from igtbench.defaults import EXPERIMENTS_DIR
from igtbench.experiments.ablation import load_ablation_config
from igtbench.model import distance_kernels
from igtbench.model.distance import DistanceModel
from igtbench.model.pair_distance import Body, fcl_request, robust_query
from igtbench.model.robot import Robot
from igtbench.model.scenario import Scenario
from igtbench.model.specs import RobotSpec, ScenarioSpec
from igtbench.model.world import World, build_world, load_world
from igtbench.sim.movements import Movement
from igtbench.sim.simulator import simulate

pytestmark = pytest.mark.skipif(not distance_kernels.enabled(), reason="numba missing, IGTBENCH_NUMBA=0, or the "
                                "kernels' products differ from numpy's on this machine")

LIMITS = {"velocity_limit_rad_s": 0.5, "acceleration_limit_rad_s2": 2.0, "jerk_limit_rad_s3": 20.0}
# yaw about z, a slide along x (prismatic), a pitch about y at the slide's end: one box per link.
SLIDER = {
    "name": "slider", "end_effector": "hand", "task": {"kind": "linear_velocity", "point": [0.5, 0.0, 0.3]},
    "home_q": [0.0, 0.0, 0.0],
    "joints": [
        {"name": "yaw", "axis": [0, 0, 1], "position_limits_rad": [-2, 2], **LIMITS},
        {"name": "slide", "type": "prismatic", "axis": [1, 0, 0], "position_limits_rad": [0, 0.3], **LIMITS},
        {"name": "pitch", "axis": [0, 1, 0], "origin": [0.4, 0, 0.3], "position_limits_rad": [-1, 1], **LIMITS},
    ],
    "links": [
        {"name": "column", "after_joint": 1,
         "hulls": [{"name": "c", "box": {"size": [0.1, 0.1, 0.3]}, "position": [0, 0, 0.15]}]},
        {"name": "carriage", "after_joint": 2,
         "hulls": [{"name": "r", "box": {"size": [0.4, 0.08, 0.08]}, "position": [0.2, 0, 0.3]}]},
        {"name": "hand", "after_joint": 3,
         "hulls": [{"name": "h", "box": {"size": [0.2, 0.06, 0.06]}, "position": [0.5, 0, 0.3]}]},
    ],
}
SLIDER_SCENE = {"name": "blocks", "start_q": [0.0, 0.1, 0.0], "obstacles": [
    {"name": "block", "box": {"size": [0.2, 0.2, 0.2]}, "position": [0.5, 0.0, -0.05]},
    {"name": "wall", "box": {"size": [0.05, 1.0, 1.0]}, "position": [-0.4, 0.0, 0.3]}]}


def slider_world() -> World:
    return build_world(Robot(parse_model(RobotSpec, SLIDER, "robot")),
                       Scenario.from_spec(parse_model(ScenarioSpec, SLIDER_SCENE, "scenario")))


def panda_world() -> World:
    cfg, base = load_ablation_config(EXPERIMENTS_DIR / "factorial_panda.yaml")
    scene = next(iter(cfg.scenes.values()))
    return load_world(base / scene.robot, base / scene.scenario)


WORLDS: dict[str, Callable[[], World]] = {"carm": load_world, "panda": panda_world, "slider": slider_world}


@pytest.fixture(scope="module", params=sorted(WORLDS))
def world(request: pytest.FixtureRequest) -> World:
    return WORLDS[request.param]()


def both(monkeypatch: pytest.MonkeyPatch, fn: Callable[[], Any]) -> tuple[Any, Any]:
    """``fn()`` with the kernels, then with the numpy forms."""
    monkeypatch.setenv("IGTBENCH_NUMBA", "1")
    compiled = fn()
    monkeypatch.setenv("IGTBENCH_NUMBA", "0")
    numpy_forms = fn()
    monkeypatch.setenv("IGTBENCH_NUMBA", "1")
    return compiled, numpy_forms


def assert_same(a: Any, b: Any) -> None:
    """Equal bit for bit (arrays, and the fields of results), recursively."""
    if isinstance(a, (list, tuple)):
        assert len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            assert_same(x, y)
    elif hasattr(a, "__dataclass_fields__"):
        for name in a.__dataclass_fields__:
            assert_same(getattr(a, name), getattr(b, name))
    elif a is None:
        assert b is None
    else:
        assert np.array_equal(np.asarray(a), np.asarray(b)), (a, b)


def configs(robot: Robot, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(robot.limits.q_min, robot.limits.q_max, size=(n, robot.n_joints))


def test_the_products_match_numpy_here() -> None:
    assert distance_kernels._products_match()


@pytest.mark.parametrize("pruning", ["box", "ball"])
def test_link_poses_and_bounds_equal_numpy_bit_for_bit(world: World, pruning: str) -> None:
    robot = world.robot
    model = DistanceModel(robot, world.scenario, pruning)  # type: ignore[arg-type]
    for k in (1, 2, 5):
        qs = configs(robot, k, seed=k)
        model._begin()
        assert model._pass is not None
        poses, bounds = model._pass.place(qs)
        model._pass = None  # the numpy forms
        poses_np, bounds_np = model._place(qs)
        assert np.array_equal(poses, robot.link_poses(qs)) and np.array_equal(poses, poses_np)
        assert np.array_equal(bounds, bounds_np)


def test_prismatic_link_poses_by_hand() -> None:
    """The slider's carriage is the column's pose moved by the slide along the yawed x axis; the
    hand pitches about the yawed y axis through the slid joint origin."""
    world = slider_world()
    robot, model = world.robot, world.distances
    yaw, slide, pitch = 0.4, 0.2, -0.3
    model._begin()
    assert model._pass is not None
    poses, _ = model._pass.place(np.array([[yaw, slide, pitch]]))
    cz, sz, cy, sy = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch)
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    assert np.allclose(poses[0, 0, :3, :3], rz, atol=1e-15) and np.allclose(poses[0, 0, :3, 3], 0, atol=1e-15)
    assert np.allclose(poses[0, 1, :3, :3], rz, atol=1e-15)
    assert np.allclose(poses[0, 1, :3, 3], rz @ [slide, 0, 0], atol=1e-15)
    origin = np.array([0.4, 0.0, 0.3])
    assert np.allclose(poses[0, 2, :3, :3], rz @ ry, atol=1e-15)
    assert np.allclose(poses[0, 2, :3, 3], rz @ (np.array([slide, 0, 0]) + origin - ry @ origin), atol=1e-15)
    assert robot.prismatic.tolist() == [False, True, False]


@pytest.mark.parametrize("pruning", ["box", "ball"])
def test_every_query_equals_the_numpy_forms(world: World, pruning: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """Same answers bit for bit and the same GJK calls, at random poses and near the start."""
    model = DistanceModel(world.robot, world.scenario, pruning)  # type: ignore[arg-type]
    rng = np.random.default_rng(3)
    start = world.scenario.start_q
    for trial in range(12):
        qs = configs(world.robot, 1 + trial % 4, seed=trial)
        if trial % 2:
            qs = start + 0.05 * (qs - start)
        pts = world.robot.link_poses(start)[:, :3, 3] + 0.1 * rng.standard_normal((len(world.robot.link_names), 3))

        def queries(qs: np.ndarray = qs, pts: np.ndarray = pts) -> tuple[Any, ...]:
            stats = model.count_queries()
            answers = (model.link_distances_at(qs), model.hull_distances_at(qs), model.min_distances_at(qs),
                       model.nearest_pair(qs[0]), model.point_distances(pts), model.point_distance(pts[0]),
                       model.point_distance(pts[0], obstacle=0))
            return answers, stats.gjk_calls

        compiled, numpy_forms = both(monkeypatch, queries)
        assert_same(compiled, numpy_forms)


def test_hull_answers_equal_fcl_pair_by_pair(world: World) -> None:
    """The compiled pass's per-hull answers are python-fcl's certified answers of each hull's
    nearest obstacle (every pair asked)."""
    robot, scenario, model = world.robot, world.scenario, world.distances
    request = fcl_request()
    obstacles = [Body.of(m) for m in scenario.meshes]
    for q in configs(robot, 4, seed=11):
        hd = model.hull_distances(q)
        poses = robot.link_poses(q)
        for h, hull in enumerate(robot.hulls):
            body = Body.of(hull.mesh)
            pose = poses[hull.link_index]
            body.place(fcl.Transform(pose[:3, :3], pose[:3, 3]), pose[:3, :3], pose[:3, 3])
            best = min(robust_query(body, ob, request)[0] for ob in obstacles)
            assert abs(hd.distance_m[h] - best) < 1e-12


def test_alg1_forms_equal_numpy(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(7)
    compiled = _compiled_forms()
    robot = Robot.from_file()
    poses = robot.link_poses(configs(robot, 1, 1)[0])
    for _ in range(20):
        pts = rng.standard_normal((len(poses), 3))
        for name in ("to_link", "to_world"):
            assert np.array_equal(getattr(compiled, name)(poses, pts), getattr(_NUMPY_FORMS, name)(poses, pts))
        found, current, prev_c, prev_f = (pts + 0.01 * rng.standard_normal(pts.shape) for _ in range(4))
        for threshold in (0.0, 0.015, 1.0):
            args = (found, current, prev_c, prev_f, threshold)
            smoothed = both(monkeypatch, lambda args=args: smooth_future_points(*args))
            assert np.array_equal(*smoothed)
        d, n = rng.standard_normal(len(pts)), rng.standard_normal(pts.shape)
        assert np.array_equal(compiled.plus_dot_rows(d, n, pts, found), _NUMPY_FORMS.plus_dot_rows(d, n, pts, found))
        plan, steps = 0.3 * rng.standard_normal((16, 3)), np.array([8, 3, 16], dtype=np.intp)
        assert np.array_equal(compiled.plan_configs(pts[0], plan, 0.1, steps),
                              _NUMPY_FORMS.plan_configs(pts[0], plan, 0.1, steps))


@pytest.mark.parametrize("name", ["baseline", "predictive"])
def test_closed_loop_equals_the_numpy_forms(world: World, name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """A short closed loop (3 s, near the obstacles) gives the same trajectory bit for bit."""
    n_task = world.robot.task_dim
    movement = Movement(0, np.array([[0.15] * n_task, [-0.1] * n_task]) * (1.0 if n_task == 3 else 0.3), 1.5)
    ctrl = make_controller(name, world, load_params(None, name, N=8))

    def run() -> tuple[np.ndarray, ...]:
        traj = simulate(world, ctrl, movement)
        return traj.q, traj.u, traj.point_distances_m

    compiled, numpy_forms = both(monkeypatch, run)
    assert_same(compiled, numpy_forms)


def test_self_pairs_equal_the_numpy_forms(monkeypatch: pytest.MonkeyPatch) -> None:
    """The Panda's self pairs: the same nearest hull pairs, witness points and normals, and the
    same smallest distance, near home and at random poses."""
    world = panda_world()
    sc = world.self_collision
    assert sc is not None
    home = world.scenario.start_q
    for trial, q in enumerate(configs(world.robot, 16, seed=21)):
        q = q if trial % 2 else home + 0.2 * (q - home)
        compiled, numpy_forms = both(monkeypatch, lambda q=q: (sc.pair_distances(q), sc.min_distance(q)))
        assert_same(compiled, numpy_forms)
        assert compiled[1] == compiled[0].distance_m.min()
