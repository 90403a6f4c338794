"""f_ps and f_vs measure the robot's own oscillation and jerks, not how it follows the stick.

(a) an ideal tracker of the step commands without obstacles scores (about) zero, and so does the
    MPC in free space; (b) chattering or bouncing in front of an obstacle scores clearly worse than
    sliding along it; (c) f_ps carries what f_vs does not (the two rank runs differently).
"""

from __future__ import annotations

import numpy as np
import pytest

from igtbench.control.registry import load_params, make_controller
from igtbench.experiments.metrics import (
    pose_smoothness,
    trajectory_metrics,
    velocity_smoothness,
)
from igtbench.model.scenario import Scenario
from igtbench.model.specs import ScenarioSpec
from igtbench.model.world import build_world
from igtbench.sim.movements import generate_movements
from igtbench.sim.simulator import Trajectory, simulate

TS = 0.1


def inputs_trajectory(u: np.ndarray, xd: np.ndarray, xe_dot: np.ndarray) -> Trajectory:
    """A recorded run from its inputs alone (the fields the smoothness metrics do not read are neutral)."""
    k = len(u)
    return Trajectory(
        controller="baseline", movement=0, ts_s=TS, t_s=TS * np.arange(k),
        q=np.vstack([np.zeros((1, 3)), TS * np.cumsum(u, axis=0)]), u=u, xd=xd, xe_dot=xe_dot,
        distance_m=np.full(k + 1, 0.5), interval_min_distance_m=np.full(k, 0.5),
        points_world=np.zeros((k, 1, 3)), points_link=np.zeros((k, 1, 3)), point_links=np.zeros(1, dtype=int),
        n_current_points=1, point_distances_m=np.full((k, 1), 0.5), plans=np.zeros((k, 2, 3)),
        predicted_min_distance_m=np.full((k, 2), 0.5), step_ms=np.ones(k), timings_ms=np.zeros((k, 4)),
        success=np.ones(k, dtype=bool),
    )


@pytest.fixture(scope="module")
def free_world(robot):
    """The C-arm with one small obstacle far away: free space."""
    spec = ScenarioSpec.model_validate({"name": "free", "start_q": [0.0, 0.0, 0.0],
                                        "obstacles": [{"name": "far", "box": {"size": [0.1, 0.1, 0.1]},
                                                       "position": [6.0, 6.0, -6.0]}]})
    return build_world(robot, Scenario.from_spec(spec))


def ideal_tracker(world, movement) -> Trajectory:
    """u = J(q)^+ x_d exactly (no limits, no obstacles): the detector follows every step at once."""
    q = world.scenario.start_q.copy()
    us, xds, ws = [], [], []
    for k in range(movement.n_steps(TS)):
        xd = movement.desired(k * TS)
        jac = world.robot.jacobian(q)
        u = np.linalg.lstsq(jac, xd, rcond=None)[0]
        us.append(u), xds.append(xd), ws.append(jac @ u)
        q = q + TS * u
    return inputs_trajectory(np.array(us), np.array(xds), np.array(ws))


# --------------------------------------------------------------------------- (a)


def test_ideal_tracker_scores_zero(free_world):
    for movement in generate_movements(5, 7).movements:
        m = trajectory_metrics(ideal_tracker(free_world, movement))
        assert m["f_ps_rad"] == 0.0
        # Only the slow drift of J(q) between the steps can reverse an acceleration.
        assert m["f_vs_rad_s2"] < 5e-3
        assert m["f_vt_rad_s"] < 1e-12


def test_mpc_in_free_space_scores_about_zero(free_world):
    """Both controllers ramp to each command within the acceleration and jerk limits: the old
    definition (mean ||Delta u|| / Ts) scored this about 0.1 rad/s^2, the new one about zero."""
    params = load_params(None, "predictive")
    for name in ("baseline", "predictive"):
        ctrl = make_controller(name, free_world, params)
        for movement in generate_movements(3, 7).movements:
            traj = simulate(free_world, ctrl, movement)
            old = np.mean(np.linalg.norm(np.diff(traj.u, axis=0) / TS, axis=1))
            m = trajectory_metrics(traj)
            assert old > 0.05
            assert m["f_ps_rad"] < 1e-4
            assert m["f_vs_rad_s2"] < 0.05 * old


# --------------------------------------------------------------------------- (b), (c)
# In front of an obstacle whose face is normal to x, the stick pushes into it (+x) and along it
# (+y). The detector's angular velocity w is the joint velocity u here (a gimbal whose axes are
# x, y, z), so every case is a hand-made run of 60 samples.

K = 60
COMMAND = np.tile([0.2, 0.1, 0.0], (K, 1))


def ramp(k0: int, k1: int, v0: float, v1: float) -> np.ndarray:
    """A velocity that goes from v0 to v1 linearly over samples k0..k1 and holds (smooth, limited)."""
    k = np.arange(K)
    return v0 + (v1 - v0) * np.clip((k - k0) / (k1 - k0), 0.0, 1.0)


def slide() -> np.ndarray:
    """Accelerates toward the command, brakes its x part to rest at the obstacle, slides along y."""
    w = np.zeros((K, 3))
    w[:, 0] = np.where(np.arange(K) < 15, ramp(0, 5, 0.0, 0.2), ramp(15, 22, 0.2, 0.0))
    w[:, 1] = ramp(0, 5, 0.0, 0.1)
    return w


def chatter() -> np.ndarray:
    """The slide, but the x velocity alternates +-0.02 rad/s every sample once at the obstacle."""
    w = slide()
    w[22:, 0] += 0.02 * (-1.0) ** np.arange(K - 22)
    return w


def bounce() -> np.ndarray:
    """The slide, but the detector bounces back from the obstacle and returns, once a second."""
    w = slide()
    w[22:, 0] -= 0.05 * (1.0 - np.cos(2.0 * np.pi * np.arange(K - 22) / 10.0))
    return w


def scores(w: np.ndarray) -> tuple[float, float]:
    return pose_smoothness(w, COMMAND, TS), velocity_smoothness(w, TS)


def test_sliding_along_an_obstacle_is_smooth():
    f_ps, f_vs = scores(slide())
    assert f_ps == 0.0  # braking for the obstacle never drives the detector back
    assert f_vs == 0.0  # accelerate, hold, brake, hold: no acceleration reverses between samples


def test_chattering_and_bouncing_score_clearly_worse_than_sliding():
    ps_slide, vs_slide = scores(slide())
    ps_chat, vs_chat = scores(chatter())
    ps_bounce, vs_bounce = scores(bounce())
    assert vs_chat > 0.2  # 0.4 rad/s^2 reversals at 37 of 60 samples
    assert vs_chat > vs_slide + 0.2
    assert ps_bounce > 0.02  # driven back by about 0.01 rad in each of the four bounces
    assert ps_bounce > ps_slide + 0.02
    assert vs_bounce > vs_slide


def test_f_ps_and_f_vs_rank_chatter_and_bounce_oppositely():
    """Fast chatter across the command: high f_vs, no f_ps (the detector is never driven back);
    a slow bounce against the command: high f_ps, lower f_vs. Neither metric follows from the
    other (the first definitions had f_ps = Ts^2 f_vs exactly)."""
    ps_chat, vs_chat = scores(chatter())
    ps_bounce, vs_bounce = scores(bounce())
    assert vs_chat > 2.0 * vs_bounce
    assert ps_bounce > 0.02 and ps_chat == 0.0
