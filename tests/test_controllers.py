"""Closed-loop tests of the baseline and predictive MPC controllers.

Every run is deterministic (fixed movements or fixed seeds), and every assertion is checked
against a quantity computed independently of the controller: the true distances from the fcl
geometry along the controller's own plan, the joint limits of the robot file, ideal tracking.
"""

from __future__ import annotations

import numpy as np
import pytest

import igtbench.control.points as points_module
from igtbench.control.controllers import MPCController, PredictiveController, StepTimings, shift_plan
from igtbench.control.mpc import QPResult
from igtbench.control.registry import load_params, make_controller
from igtbench.control.shrink import smooth_future_points as real_smooth_future_points
from igtbench.model.scenario import Scenario
from igtbench.model.specs import ScenarioSpec, load_scenario_spec
from igtbench.model.world import World, build_world
from igtbench.sim.movements import Movement, generate_movements, ideal_tracking_run
from igtbench.sim.simulator import Trajectory, simulate

TS_S = 0.1
NEAR_M = 0.10  # "an obstacle is near": the true minimum distance along the horizon is below this


# --------------------------------------------------------------------------- helpers


def horizon_states(q: np.ndarray, plan: np.ndarray, ts_s: float = TS_S) -> np.ndarray:
    """q_i = q + Ts * sum_{j < i} u_j for i = 1..N (shape (N, n)); exact for q_dot = u."""
    return q + ts_s * np.cumsum(plan, axis=0)


def true_horizon_distances(world: World, traj: Trajectory) -> np.ndarray:
    """(K, N): true whole-robot minimum distance at every state of every step's plan."""
    return np.array([
        [world.distances.min_distance(qi) for qi in horizon_states(traj.q[k], traj.plans[k], traj.ts_s)]
        for k in range(traj.steps)
    ])


def limit_ratios(traj: Trajectory, world: World) -> dict[str, np.ndarray]:
    """|value| / limit per sample and joint, with u = 0 before the run (the simulator's start)."""
    lim = world.robot.limits
    ts = traj.ts_s
    u = traj.u
    padded = np.vstack([np.zeros((2, u.shape[1])), u])  # u_{-2} = u_{-1} = 0
    acc = np.diff(padded[1:], axis=0) / ts  # (u_k - u_{k-1}) / Ts, k = 0..K-1
    jerk = np.diff(padded, n=2, axis=0) / ts ** 2  # (u_k - 2 u_{k-1} + u_{k-2}) / Ts^2
    return {"v": np.abs(u) / lim.v_max, "a": np.abs(acc) / lim.a_max, "j": np.abs(jerk) / lim.j_max}


class SmoothingSpy:
    """Stands in for ``igtbench.control.shrink.smooth_future_points``; records, per link (row),
    which branch of Alg. 3 fired and the point it gave."""

    def __init__(self) -> None:
        self.branches: list[str] = []
        self.outputs: list[np.ndarray] = []

    def __call__(self, future_points, current_points, previous_current_points, previous_future_points, d_min_m):
        out = real_smooth_future_points(future_points, current_points, previous_current_points, previous_future_points, d_min_m)
        for r in range(len(future_points)):
            # The function returns, per row, one of its input rows unchanged: equality tells the branch.
            if previous_current_points is None or previous_future_points is None:
                branch = "first"
            elif np.array_equal(out[r], future_points[r]):
                branch = "future"
            elif np.array_equal(out[r], previous_future_points[r]):
                branch = "previous_future"
            elif np.array_equal(out[r], previous_current_points[r]):
                branch = "previous_current"
            else:  # pragma: no cover - would mean the function built a new point
                branch = "unknown"
            if branch in ("previous_future", "previous_current"):
                # Alg. 3's condition: only a future point within d_min of the current point is replaced.
                assert np.linalg.norm(future_points[r] - current_points[r]) < d_min_m
            self.branches.append(branch)
            self.outputs.append(np.array(out[r], dtype=float))
        return out


def current_points_link(world: World, q: np.ndarray) -> list[np.ndarray]:
    """Each link's current closest point in link coordinates (independently of the controller)."""
    robot = world.robot
    hd = world.distances.hull_distances(q)
    best = hd.link_argmin(robot.hull_links, len(robot.link_names))
    poses = robot.link_poses(q)
    return [poses[li, :3, :3].T @ (hd.robot_point[h] - poses[li, :3, 3]) for li, h in enumerate(best)]


def to_world(world: World, q: np.ndarray, link: int, r_link: np.ndarray) -> np.ndarray:
    pose = world.robot.link_pose(q, link)
    return pose[:3, :3] @ r_link + pose[:3, 3]


# --------------------------------------------------------------------------- (a) prediction error


def test_future_point_predicts_rotating_face_better(wall_world: World, wall_controllers: dict[str, MPCController]) -> None:
    """Fig. 4b: the housing turns so that its closest edge recedes while another edge approaches.

    Start at q1 = -0.3 rad, one vertical edge of the detector housing 26 mm from the wall; turn
    about the vertical axis at 0.25 rad/s. The housing's side becomes parallel to the wall at
    q1 = 0 and the opposite edge then approaches. A horizon (1.6 s, up to 0.4 rad) that spans
    q1 = 0 sees the true minimum distance fall again, whereas the baseline's point, fixed on the
    receding edge, predicts a distance that keeps growing. The predictive controller's future
    point, found at step N/2 of the previous plan, is on the approaching edge.
    """
    world = wall_world
    movement = Movement(0, np.array([[0.0, 0.0, 0.25]]), 5.0)
    # Premises: without avoidance the movement hits the wall, and the closest point changes side.
    assert ideal_tracking_run(world, movement).collided
    hd_start = world.distances.hull_distances(world.scenario.start_q)
    hd_parallel_past = world.distances.hull_distances(np.array([0.3, 0.0, 0.0]))
    for hd in (hd_start, hd_parallel_past):
        assert world.robot.hulls[int(hd.distance_m.argmin())].name == "detector/housing"
    assert hd_start.robot_point[hd_start.distance_m.argmin(), 1] > 0.1
    assert hd_parallel_past.robot_point[hd_parallel_past.distance_m.argmin(), 1] < -0.1

    errors, near, optimism = {}, {}, {}
    for name, controller in wall_controllers.items():
        traj = simulate(world, controller, movement)
        assert traj.qp_failures == 0
        assert not traj.collided
        true = true_horizon_distances(world, traj)
        err = traj.predicted_min_distance_m - true  # (K, N): steps i = 1..N
        assert err.shape == (traj.steps, controller.params.N)
        errors[name] = np.abs(err).mean(axis=1)  # mean absolute error of each step's horizon
        near[name] = true.min(axis=1) < NEAR_M
        optimism[name] = err.max()  # largest over-prediction of the distance

    mask = near["baseline"] & near["predictive"]
    assert mask.sum() >= 30  # the wall is near for most of the 50 steps
    mae_base = errors["baseline"][mask].mean()
    mae_pred = errors["predictive"][mask].mean()
    # Measured (qpOASES, this geometry): baseline 7.5e-3 m, predictive 1.1e-3 m.
    assert mae_pred < 0.3 * mae_base, (mae_base, mae_pred)
    assert mae_base > 5e-3
    # The baseline is optimistic by several centimetres on the worst horizon (measured 7.1 cm
    # mean over the horizon, 12 cm at its end); the predictive controller's worst is 1.7 cm (a
    # horizon whose second half already passes the parallel pose, while step N/2 does not yet).
    assert errors["baseline"].max() > 0.04
    assert optimism["baseline"] > 0.08
    assert errors["predictive"].max() < 0.5 * errors["baseline"].max()
    # On the steps where the baseline's fixed point is off by more than 2 cm, the future point
    # reduces the error at least tenfold.
    bad = errors["baseline"] > 0.02
    assert bad.sum() >= 3
    assert np.all(errors["predictive"][bad] < 0.1 * errors["baseline"][bad])


# --------------------------------------------------------------------------- (b) no collision


# Linearisation tolerance: the constraint d_lb - eps <= d(k) + n^T (p_i - p(k)) holds for the
# points' Euler-integrated, first-order motion (Eq. 14) along the linearised plan, not for the
# true rotation of the hulls. At <= 0.3 rad/s and Ts = 0.1 s a point 1 m from the axes moves
# 3 cm per sample, and its second-order deviation is about r (w Ts)^2 / 2 = 0.5 mm per sample;
# add the change of the closest point within a sample and the few-sample lead of the
# constraint, and millimetres are possible. 5 mm is well above that and far below the 6-18 cm
# that ideal tracking penetrates the table on these movements.
DISTANCE_TOL_M = 5e-3

INTO_TABLE = {
    "angulation_cran": [0.0, 0.3, 0.0],  # arc end and tube housing swing up into the table top
    "angulation_caud": [0.0, -0.3, 0.0],  # collimator swings toward the table end
    "angulation_and_roll": [0.0, 0.3, 0.1],
}


@pytest.mark.parametrize("xd", list(INTO_TABLE.values()), ids=list(INTO_TABLE))
def test_predictive_never_collides_driving_into_table(
    table_world: World, table_controllers: dict[str, MPCController], xd: list[float]
) -> None:
    world = table_world
    controller = table_controllers["predictive"]
    movement = Movement(0, np.array([xd]), 15.0)
    ideal = ideal_tracking_run(world, movement)
    assert ideal.collided and ideal.min_distance_m < -0.05  # the movement drives straight at the table

    traj = simulate(world, controller, movement)
    params = controller.params
    hard_bound = params.distance_lower_bound - params.eps_ub  # 0 with d_lb defaulting to eps_ub
    assert traj.qp_failures == 0
    assert not traj.collided
    assert traj.distance_m.min() >= hard_bound - DISTANCE_TOL_M
    assert traj.interval_min_distance_m.min() >= hard_bound - DISTANCE_TOL_M
    # Not trivially far away: the controller approaches the table to within 2 cm
    # (measured about 5.3-7.1 mm after 15 s, i.e. close to d_lb = eps_ub = 5.2 mm).
    assert traj.min_distance_m < 0.02


# --------------------------------------------------------------------------- (c) joint limits


LIMIT_RTOL = 1e-6

STRESS_MOVEMENTS = [
    # Roll reversal beyond the velocity limit: saturates velocity, acceleration and jerk.
    Movement(100, np.array([[-0.45, 0.0, 0.0], [0.45, 0.0, 0.0]]), 4.0),
    # Angulation one way then the other, fast.
    Movement(101, np.array([[0.0, 0.4, 0.0], [0.0, -0.4, 0.0]]), 2.0),
]


def _near_limit_world(table_world: World) -> World:
    """The table scenario started at q1 = 1.0 rad, 0.57 rad below the L-arm's position limit."""
    spec = load_scenario_spec().model_dump()
    spec["start_q"] = [1.0, 0.0, 0.0]
    return build_world(table_world.robot, Scenario.from_spec(ScenarioSpec.model_validate(spec)))


@pytest.mark.parametrize("name", ["baseline", "predictive"])
def test_joint_limits_hold_at_every_sample(
    table_world: World, table_controllers: dict[str, MPCController], name: str
) -> None:
    controller = table_controllers[name]
    lim = table_world.robot.limits
    q_tol = LIMIT_RTOL * (lim.q_max - lim.q_min)
    # The near-limit world has the same obstacles as the controller's own world, only another
    # start pose, so it can drive this controller.
    runs = [(table_world, m) for m in generate_movements(3, 0).movements]
    runs += [(table_world, m) for m in STRESS_MOVEMENTS]
    runs.append((_near_limit_world(table_world), Movement(102, np.array([[0.0, 0.0, 0.45]]), 5.0)))

    peak = {"v": 0.0, "a": 0.0, "j": 0.0}
    closest_to_position_limit = np.inf
    for world, movement in runs:
        traj = simulate(world, controller, movement)
        assert traj.steps == movement.n_steps(TS_S)
        assert traj.qp_failures == 0, f"movement {movement.index}: {traj.qp_failures} QP failures"
        assert controller.qp_failures == 0
        assert np.all(traj.q >= lim.q_min - q_tol), f"movement {movement.index}: below q_min"
        assert np.all(traj.q <= lim.q_max + q_tol), f"movement {movement.index}: above q_max"
        for key, ratio in limit_ratios(traj, world).items():
            worst = ratio.max()
            assert worst <= 1.0 + LIMIT_RTOL, f"movement {movement.index}: {key} at {worst:.9f} of its limit"
            peak[key] = max(peak[key], worst)
        closest_to_position_limit = min(closest_to_position_limit, (traj.q - lim.q_min).min(), (lim.q_max - traj.q).min())
        # The recorded plans satisfy the limits over the whole horizon too (first input checked above).
        assert np.all(np.abs(traj.plans) <= lim.v_max * (1.0 + LIMIT_RTOL))
    # The limits were actually reached, so the checks above are not vacuous.
    assert peak["v"] > 0.999 and peak["j"] > 0.999
    assert peak["a"] > 0.75
    assert closest_to_position_limit < 0.05


# --------------------------------------------------------------------------- (d) Alg. 3 in the controller


def test_smoothing_branches_occur_in_real_run(
    table_world: World, table_controllers: dict[str, MPCController], monkeypatch: pytest.MonkeyPatch
) -> None:
    """In an ordinary run both replacement branches of Alg. 3 fire, and their point is the one used."""
    world = table_world
    controller = table_controllers["predictive"]
    assert isinstance(controller, PredictiveController)
    spy = SmoothingSpy()
    monkeypatch.setattr(points_module, "smooth_future_points", spy)
    n_links = len(world.robot.link_names)
    n_future = len(controller.future_steps)
    original_tracked_points = controller.tracked_points

    def checked_tracked_points(q, plan_shifted, timings):
        start = len(spy.outputs)
        points = original_tracked_points(q, plan_shifted, timings)
        smoothed = spy.outputs[start:]
        assert len(smoothed) == n_links * n_future
        # The future-point rows of the constraint set are the smoothed points, placed with the
        # current link poses (Alg. 1: p = H(x(k)) r), and the controller remembers them.
        for j, r_link in enumerate(smoothed):
            li, fi = j % n_links, j // n_links
            row = n_links * (1 + fi) + li
            np.testing.assert_allclose(points.points_world[row], to_world(world, q, li, r_link), atol=1e-12)
            np.testing.assert_array_equal(controller.points._prev_future[controller.future_steps[fi]][li], r_link)
        return points

    monkeypatch.setattr(controller, "tracked_points", checked_tracked_points)
    traj = simulate(world, controller, generate_movements(2, 0).movements[0])
    assert traj.qp_failures == 0
    counts = {b: spy.branches.count(b) for b in ("first", "future", "previous_future", "previous_current", "unknown")}
    assert counts["first"] == n_links * n_future  # only the first step has no previous points
    assert counts["unknown"] == 0
    assert counts["previous_future"] > 0, counts
    assert counts["previous_current"] > 0, counts
    assert counts["future"] > 0, counts


def test_smoothing_branches_forced_through_controller_state(
    table_world: World, table_controllers: dict[str, MPCController]
) -> None:
    """With a zero plan the future point equals the current one, so Alg. 3 must replace it; the
    previous points set in the controller's state decide which replacement is used."""
    world = table_world
    controller = table_controllers["predictive"]
    assert isinstance(controller, PredictiveController)
    n_links = len(world.robot.link_names)
    (n_i,) = controller.future_steps
    q = np.array([0.2, -0.3, 0.4])
    current = current_points_link(world, q)
    zero_plan = np.zeros((controller.params.N, world.robot.n_joints))
    far = np.array([0.1, 0.0, 0.0])  # 10 cm: a large shift
    near = np.array([0.0, 0.05, 0.0])  # 5 cm: a smaller shift

    cases = {
        # The future point "jumped" onto the current point (current point did not move).
        "previous_future": (np.array(current), {n_i: np.array(current) + far}),
        # The current point moved more than the future point.
        "previous_current": (np.array(current) + far, {n_i: np.array(current) + near}),
    }
    for branch, (prev_current, prev_future) in cases.items():
        controller.reset()
        controller.points._prev_current = prev_current.copy()
        controller.points._prev_future = {k: v.copy() for k, v in prev_future.items()}
        points = controller.tracked_points(q, zero_plan, StepTimings())
        for li in range(n_links):
            expected_link = prev_future[n_i][li] if branch == "previous_future" else prev_current[li]
            expected = to_world(world, q, li, expected_link)
            np.testing.assert_allclose(points.points_world[n_links + li], expected, atol=1e-12, err_msg=branch)
            # Its distance is the distance of that point now (Alg. 1's last DistCalc).
            pair = world.distances.point_distance(expected)
            assert points.distances_m[n_links + li] == pytest.approx(pair.distance_m, abs=1e-9)
            np.testing.assert_allclose(controller.points._prev_future[n_i][li], expected_link, atol=1e-12)
            np.testing.assert_allclose(controller.points._prev_current[li], current[li], atol=1e-12)
            # The current point rows are untouched by smoothing.
            np.testing.assert_allclose(points.points_world[li], to_world(world, q, li, current[li]), atol=1e-9)
    controller.reset()


def test_future_point_kept_when_far_from_current(wall_world: World, wall_controllers: dict[str, MPCController]) -> None:
    """The third branch: a future point more than d_min from the current one is used as found.

    On the wall world at q1 = -0.1 rad with a previous plan turning q1 at 0.25 rad/s, step N/2 of
    that plan is at q1 = +0.1 rad, past the parallel pose, so the housing's closest point there is
    on the opposite edge, about 0.39 m from the current one.
    """
    world = wall_world
    controller = wall_controllers["predictive"]
    assert isinstance(controller, PredictiveController)
    robot = world.robot
    det = robot.link_names.index("detector")
    n_links = len(robot.link_names)
    (n_i,) = controller.future_steps
    q = np.array([-0.1, 0.0, 0.0])
    plan = np.tile([0.25, 0.0, 0.0], (controller.params.N, 1))
    q_f = horizon_states(q, plan)[n_i - 1]
    current = current_points_link(world, q)
    future = current_points_link(world, q_f)
    assert np.linalg.norm(future[det] - current[det]) > 10 * controller.params.point_smoothing_m

    controller.reset()
    controller.points._prev_current = np.array(current)  # previous points exist: no first-step shortcut
    controller.points._prev_future = {n_i: np.array(current)}
    points = controller.tracked_points(q, plan, StepTimings())
    np.testing.assert_allclose(points.points_world[n_links + det], to_world(world, q, det, future[det]), atol=1e-9)
    # It is the approaching edge: farther now (measured 0.103 m against 0.059 m), closest at q_f.
    assert points.distances_m[n_links + det] > points.distances_m[det] + 0.03
    controller.reset()


# --------------------------------------------------------------------------- (e) determinism


def test_same_seed_gives_identical_trajectories(table_world: World,
                                                table_controllers: dict[str, MPCController]) -> None:
    first, second = generate_movements(3, 42), generate_movements(3, 42)
    for a, b in zip(first.movements, second.movements, strict=False):
        np.testing.assert_array_equal(a.segments_rad_s, b.segments_rad_s)
    assert not np.array_equal(first.movements[0].segments_rad_s, generate_movements(3, 43).movements[0].segments_rad_s)

    def run_all(movement_set, fresh: bool):
        out = {}
        for name in ("baseline", "predictive"):
            # Fresh controllers for one set, the session's (reset by simulate) for the other.
            controller = make_controller(name, table_world, load_params(None, name)) if fresh else table_controllers[name]
            out[name] = [simulate(table_world, controller, m) for m in movement_set.movements]
        return out

    runs_a, runs_b = run_all(first, fresh=True), run_all(second, fresh=False)
    for name in runs_a:
        for ta, tb in zip(runs_a[name], runs_b[name], strict=False):
            assert np.array_equal(ta.q, tb.q)
            assert np.array_equal(ta.u, tb.u)
            assert np.array_equal(ta.distance_m, tb.distance_m)
            assert np.array_equal(ta.interval_min_distance_m, tb.interval_min_distance_m)
            assert np.array_equal(ta.plans, tb.plans)
    # The two controllers really behave differently on these movements.
    assert not np.array_equal(runs_a["baseline"][0].u, runs_a["predictive"][0].u)


def test_reset_controller_reproduces_its_own_run(table_world: World, table_controllers: dict[str, MPCController]) -> None:
    controller = table_controllers["predictive"]  # shared: whatever ran on it before, reset forgets
    m0, m1 = generate_movements(2, 0).movements
    before = simulate(table_world, controller, m0)
    simulate(table_world, controller, m1)
    after = simulate(table_world, controller, m0)
    assert np.array_equal(before.u, after.u)


# --------------------------------------------------------------------------- QP failures


def _failing_solve(controller: MPCController, fail_steps: set[int]):
    """A core.solve that still solves (keeping the solver's state) but reports failure on ``fail_steps``."""
    real_solve = controller.core.solve
    calls = {"k": 0}

    def solve(*args, **kwargs):
        k = calls["k"]
        calls["k"] += 1
        result = real_solve(*args, **kwargs)
        if k in fail_steps:
            garbage = np.full_like(result.plan, np.nan)
            return QPResult(garbage, np.full_like(result.slack, np.nan), False, "forced failure")
        return result

    return solve


@pytest.fixture(scope="module")
def holding_controllers(table_world: World) -> dict[str, MPCController]:
    """Both controllers with the paper's parameters that hold the previous plan on a failed QP
    (``on_qp_failure: hold_plan``; the default is recover)."""
    return {name: make_controller(name, table_world, load_params(None, name, on_qp_failure="hold_plan"))
            for name in ("baseline", "predictive")}


def test_qp_failure_applies_previous_plan(
    table_world: World, holding_controllers: dict[str, MPCController], monkeypatch: pytest.MonkeyPatch
) -> None:
    for name, controller in holding_controllers.items():
        fail = {12, 13, 14, 40}
        monkeypatch.setattr(controller.core, "solve", _failing_solve(controller, fail))
        movement = generate_movements(1, 3).movements[0]
        traj = simulate(table_world, controller, movement)
        monkeypatch.undo()

        assert traj.steps == movement.n_steps(TS_S)  # the run went to the end
        assert traj.qp_failures == len(fail) == controller.qp_failures
        assert set(np.flatnonzero(~traj.success)) == fail
        assert np.all(np.isfinite(traj.u)) and np.all(np.isfinite(traj.plans))
        assert np.all(np.isfinite(traj.predicted_min_distance_m))
        for k in sorted(fail):
            np.testing.assert_array_equal(traj.plans[k], shift_plan(traj.plans[k - 1]), err_msg=f"{name} step {k}")
            np.testing.assert_array_equal(traj.u[k], traj.plans[k - 1][1])
        # Three failures in a row use the plan of step 11 for steps 12, 13 and 14.
        np.testing.assert_array_equal(traj.u[12:15], traj.plans[11][1:4])
        # The previous plan's inputs keep every limit.
        for key, ratio in limit_ratios(traj, table_world).items():
            assert ratio.max() <= 1.0 + LIMIT_RTOL, (name, key)
        assert not traj.collided


def test_qp_failing_longer_than_horizon_brakes_to_rest(
    table_world: World, holding_controllers: dict[str, MPCController], monkeypatch: pytest.MonkeyPatch
) -> None:
    controller = holding_controllers["predictive"]
    N = controller.params.N
    first_fail = 20
    movement = Movement(0, np.array([[0.25, 0.1, -0.2]]), 6.0)
    monkeypatch.setattr(controller.core, "solve", _failing_solve(controller, set(range(first_fail, 1000))))
    traj = simulate(table_world, controller, movement)
    monkeypatch.undo()

    assert traj.qp_failures == traj.steps - first_fail == controller.qp_failures
    plan = traj.plans[first_fail - 1]
    # Failures 1..N-1 in a row: the last good plan, its last input repeated.
    for f in range(1, N):
        np.testing.assert_array_equal(traj.u[first_fail + f - 1], plan[min(f, N - 1)])
    # From the N-th failure on: brake to rest within the acceleration and jerk limits.
    lim = table_world.robot.limits
    k0 = first_fail + N - 1
    speed = np.abs(traj.u[k0 - 1:])
    assert np.all(np.diff(speed, axis=0) <= 1e-15)  # every joint slows down, never speeds up
    acc = np.diff(traj.u[k0 - 2:], axis=0) / TS_S
    jerk = np.diff(acc, axis=0) / TS_S
    assert np.all(np.abs(acc) <= lim.a_max * (1 + 1e-9))
    assert np.all(np.abs(jerk) <= lim.j_max * (1 + 1e-9))
    assert np.abs(traj.u[first_fail - 1]).max() > 0.1  # it was moving when the solver failed
    np.testing.assert_array_equal(traj.u[-1], np.zeros(3))  # and is at rest at the end
