"""Every speed optimisation against its plain reference, on the same inputs.

- Distance queries: the two-pass pruned, batch-certified queries of ``DistanceModel`` against a
  brute-force loop over every (hull, obstacle) pair through the scalar robust query
  (:func:`igtbench.model.distance.distance_between` on world vertices); queries batched over points or
  configurations against one query each.
- MPC step: the fused CasADi function (buffers bound once, no matrix crossing into Python)
  against the reference path that builds the QP matrices in Python and calls the solver; its
  success flag (read from the return code for qpOASES) against a QP known to be infeasible.
Trajectories must agree to solver tolerance.
"""

from __future__ import annotations

import numpy as np
import pytest

from igtbench import distance_between
from igtbench.control.controllers import MPCController, StepTimings
from igtbench.control.registry import load_params, make_controller
from igtbench.model.world import World
from igtbench.sim.movements import generate_movements
from igtbench.sim.simulator import simulate

POSES = 60


def brute_force(world: World, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(hulls, obstacles) matrix of signed distances, and per hull its robot witness points."""
    robot, scenario = world.robot, world.scenario
    d = np.empty((len(robot.hulls), len(scenario.meshes)))
    points = np.empty((len(robot.hulls), len(scenario.meshes), 3))
    for h in range(len(robot.hulls)):
        verts = robot.hull_world_vertices(q, h)
        for m, mesh in enumerate(scenario.meshes):
            r = distance_between(verts, mesh.vertices)
            d[h, m], points[h, m] = r.distance_m, r.point_a
    return d, points


@pytest.fixture(scope="module")
def poses(table_world: World) -> np.ndarray:
    """Random poses within the limits, half of them near the table (q3 and q2 large)."""
    lim = table_world.robot.limits
    rng = np.random.default_rng(7)
    qs = rng.uniform(lim.q_min, lim.q_max, size=(POSES, 3))
    qs[::2, 1] = rng.uniform(0.8, 1.0, size=len(qs[::2])) * np.where(rng.random(len(qs[::2])) < 0.5, lim.q_min[1], lim.q_max[1])
    return qs


def test_pruned_queries_equal_brute_force(table_world: World, poses: np.ndarray) -> None:
    dm, robot = table_world.distances, table_world.robot
    n_links = len(robot.link_names)
    for q in poses:
        d, _ = brute_force(table_world, q)
        per_hull = d.min(axis=1)
        hd = dm.hull_distances(q)
        np.testing.assert_allclose(hd.distance_m, per_hull, atol=1e-6)
        np.testing.assert_allclose(d[np.arange(len(d)), hd.obstacle_index], per_hull, atol=1e-6)
        ld, _ = dm.link_distances(q)
        for li in range(n_links):
            rows = robot.hull_links == li
            assert ld.distance_m[li] == pytest.approx(per_hull[rows].min(), abs=1e-6)
            assert robot.hull_links[ld.hull_index[li]] == li
            assert d[ld.hull_index[li], ld.obstacle_index[li]] == pytest.approx(ld.distance_m[li], abs=1e-6)
        assert dm.min_distance(q) == pytest.approx(d.min(), abs=1e-6)


def test_batched_point_queries_equal_single_queries(table_world: World, poses: np.ndarray) -> None:
    dm = table_world.distances
    rng = np.random.default_rng(3)
    for q in poses[:20]:
        pts = dm.hull_distances(q).robot_point[:6] + rng.normal(0.0, 0.05, (6, 3))
        dist, normal = dm.point_distances(pts)
        for p, d, n in zip(pts, dist, normal, strict=False):
            per_obstacle = [dm.point_distance(p, m).distance_m for m in range(len(table_world.scenario.meshes))]
            single = dm.point_distance(p)
            assert d == pytest.approx(min(per_obstacle), abs=1e-9)
            assert d == pytest.approx(single.distance_m, abs=1e-12)
            np.testing.assert_allclose(n, single.normal, atol=1e-9)


def test_batched_link_queries_equal_single_queries(table_world: World, poses: np.ndarray) -> None:
    """Several configurations in one query (one set of fcl objects each), per link or for the
    whole robot, answer exactly as one query per configuration; later queries are unaffected."""
    dm = table_world.distances
    for batch in (poses[:3], poses[10:12], poses[20:21], poses[30:34]):
        answers = dm.link_distances_at(batch)
        assert len(answers) == len(batch)
        for q, (hd, link_poses) in zip(batch, answers, strict=False):
            single, single_poses = dm.link_distances(q)
            np.testing.assert_array_equal(link_poses, single_poses)
            for field in ("distance_m", "robot_point", "obstacle_point", "normal", "obstacle_index", "hull_index"):
                np.testing.assert_array_equal(getattr(hd, field), getattr(single, field), err_msg=field)
        np.testing.assert_array_equal(dm.min_distances_at(batch), [dm.min_distance(q) for q in batch])
    d, _ = brute_force(table_world, poses[5])
    dm.link_distances_at(poses[:4])
    assert dm.min_distances_at(poses[5:9])[0] == pytest.approx(d.min(), abs=1e-6)
    np.testing.assert_allclose(dm.hull_distances(poses[5]).distance_m, d.min(axis=1), atol=1e-6)


@pytest.mark.parametrize("solver", ["qpoases", "daqp"])
def test_fused_step_reports_infeasible_qp(table_world: World, solver: str) -> None:
    """Inputs applied beyond what the acceleration limit can undo in one step make the QP
    infeasible; the fused step must say so, and succeed again on the next feasible QP."""
    ctrl = make_controller("predictive", table_world, load_params(None, "predictive", solver=solver))
    q, N = table_world.scenario.start_q, ctrl.params.N
    plan, rest = np.zeros((N, 3)), np.zeros(3)
    points = ctrl.tracked_points(q, plan, StepTimings())
    too_fast = 10.0 * table_world.robot.limits.v_max
    results = [ctrl.core.solve(q, rest, plan, u, u, points) for u in (rest, too_fast, rest)]
    assert [r.success for r in results] == [True, False, True]
    assert results[1].status != "ok"


@pytest.mark.parametrize("name", ["baseline", "predictive"])
def test_fused_mpc_step_equals_reference_path(table_world: World, table_controllers: dict[str, MPCController],
                                              name: str) -> None:
    movement = generate_movements(1, 11).movements[0]
    fast = table_controllers[name]
    ref = make_controller(name, table_world, load_params(None, name))
    ref.core.fast = False
    a, b = simulate(table_world, fast, movement), simulate(table_world, ref, movement)
    assert a.steps == b.steps
    np.testing.assert_allclose(a.u, b.u, atol=1e-7)
    np.testing.assert_allclose(a.q, b.q, atol=1e-7)
    np.testing.assert_allclose(a.distance_m, b.distance_m, atol=1e-7)
    assert np.array_equal(a.success, b.success)


def test_blas_runs_one_thread() -> None:
    """igtbench limits BLAS to one thread per process (docs/performance.md): extra threads spin on
    the cores of parallel workers, and the thread count changes the kernels and so the numbers."""
    from threadpoolctl import threadpool_info

    import igtbench  # noqa: F401  (the limit is set on import)

    blas = [info for info in threadpool_info() if info["user_api"] == "blas"]
    assert blas, "no BLAS library loaded"
    assert all(info["num_threads"] == 1 for info in blas), blas


def test_nearest_pair_is_the_whole_robot_minimum(table_world: World, poses: np.ndarray) -> None:
    """The drawn closest pair: its distance is the whole-robot minimum (brute force) and the
    distance between its two witness points."""
    dm = table_world.distances
    for q in poses[:10]:
        d, _ = brute_force(table_world, q)
        pair = dm.nearest_pair(q)
        assert pair.distance_m == pytest.approx(d.min(), abs=1e-6)
        assert pair.distance_m == dm.min_distance(q)
        if pair.distance_m > 0.0:
            assert np.linalg.norm(pair.point_a - pair.point_b) == pytest.approx(pair.distance_m, abs=1e-6)


def test_robots_of_one_spec_share_the_linearisation() -> None:
    """Two scenes of one robot file (two Robot objects) share the symbolic linearisation; a robot
    whose spec differs (its second joint's origin moved by 1 cm) gets its own."""
    from igtbench.control.mpc import linearisation
    from igtbench.control.params import MPCParams
    from igtbench.control.problem import MPCProblem
    from igtbench.model.robot import Robot
    from igtbench.model.specs import TABLE_ROBOT

    a, b = Robot.from_file(TABLE_ROBOT), Robot.from_file(TABLE_ROBOT)
    joints = [j.model_copy(update={"origin": tuple(o + 0.01 for o in j.origin)}) if i == 1 else j
              for i, j in enumerate(a.spec.joints)]
    other = Robot(a.spec.model_copy(update={"joints": joints}))
    params = MPCParams(N=4)
    links = np.arange(len(a.link_names))
    shared = linearisation(a, MPCProblem(a, links, params))
    assert linearisation(b, MPCProblem(b, links, params)) is shared
    assert linearisation(other, MPCProblem(other, links, params)) is not shared
