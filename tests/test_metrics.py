"""The Table I metrics and the weighted cost on hand-built trajectories with known values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from igtbench.config import ConfigError
from igtbench.experiments.metrics import (
    EXTRA,
    METRICS,
    REGISTRY,
    SAFETY,
    MetricsConfig,
    load_metrics_config,
    trajectory_metrics,
    weighted_cost,
)
from igtbench.sim.simulator import Trajectory

K = 7  # samples: q and distance_m have K + 1 rows, everything else K
TS = 0.1
N = 2  # horizon
M = 2  # tracked points


def make_traj(**overrides) -> Trajectory:
    """A 7-step trajectory with simple, hand-checkable arrays; fields can be overridden."""
    fields = dict(
        controller="baseline",
        movement=0,
        ts_s=TS,
        t_s=TS * np.arange(K),
        q=np.zeros((K + 1, 3)),
        u=np.zeros((K, 3)),
        xd=np.zeros((K, 3)),
        xe_dot=np.zeros((K, 3)),
        distance_m=np.full(K + 1, 0.5),
        interval_min_distance_m=np.full(K, 0.5),
        points_world=np.zeros((K, M, 3)),
        points_link=np.zeros((K, M, 3)),
        point_links=np.zeros(M, dtype=int),
        n_current_points=M,
        point_distances_m=np.full((K, M), 0.5),
        plans=np.zeros((K, N, 3)),
        predicted_min_distance_m=np.full((K, N), 0.5),
        step_ms=np.ones(K),
        timings_ms=np.zeros((K, 4)),
        success=np.ones(K, dtype=bool),
    )
    fields.update(overrides)
    return Trajectory(**fields)


# --------------------------------------------------------------------------- d_ob, t_ob


DIST = np.array([0.1, 0.05, 0.025, 0.02, 0.03, 0.01, 0.2, 0.3])  # 3 of 8 samples <= 0.025


def test_d_ob_is_min_of_sample_distances():
    m = trajectory_metrics(make_traj(distance_m=DIST))
    assert m["d_ob_m"] == 0.01


def test_d_ob_ignores_interval_minimum():
    # d_ob is defined on the samples; the between-sample minimum only feeds collided/min_distance_m.
    m = trajectory_metrics(make_traj(distance_m=DIST, interval_min_distance_m=np.full(K, 0.005)))
    assert m["d_ob_m"] == 0.01
    assert m["min_distance_m"] == 0.005


def test_t_ob_share_of_samples_within_d_min_inclusive():
    m = trajectory_metrics(make_traj(distance_m=DIST))  # 0.025 (boundary), 0.02, 0.01
    assert m["t_ob_pct"] == pytest.approx(37.5, abs=1e-12)


def test_t_ob_uses_given_d_min():
    m = trajectory_metrics(make_traj(distance_m=DIST), d_min_m=0.05)  # + 0.05, 0.03 -> 5 of 8
    assert m["t_ob_pct"] == pytest.approx(62.5, abs=1e-12)
    m = trajectory_metrics(make_traj(distance_m=DIST), d_min_m=0.001)
    assert m["t_ob_pct"] == 0.0


# --------------------------------------------------------------------------- f_ps, f_vs by hand
# (their behaviour on ideal tracking, sliding, chattering and recoil: tests/test_smoothness.py)


def test_f_vs_reversals_by_hand():
    # One joint: u = 0, 0.1, 0.1, 0.05, 0.1, 0.1, 0.1 -> a = 0, 1, 0, -0.5, 0.5, 0, 0 (a_0 from rest).
    # Opposite signs only at (a_3, a_4) = (-0.5, 0.5): reversal 0.5, over 7 samples.
    u = np.zeros((K, 3))
    u[:, 1] = [0.0, 0.1, 0.1, 0.05, 0.1, 0.1, 0.1]
    m = trajectory_metrics(make_traj(u=u))
    assert m["f_vs_rad_s2"] == pytest.approx(0.5 / K, rel=1e-12)


def test_f_vs_norm_over_joints_and_smaller_magnitude():
    # Two joints reverse at the same sample: joint 0 a = +0.3 -> -0.4 (counts 0.3), joint 2
    # a = -0.4 -> +0.3 (counts 0.3): the norm 0.3 sqrt(2) at one sample.
    u = np.zeros((K, 3))
    u[:, 0] = [0.0, 0.0, 0.03, -0.01, -0.01, -0.01, -0.01]
    u[:, 2] = [0.0, 0.0, -0.04, -0.01, -0.01, -0.01, -0.01]
    m = trajectory_metrics(make_traj(u=u))
    assert m["f_vs_rad_s2"] == pytest.approx(0.3 * math.sqrt(2) / K, rel=1e-12)


def test_f_vs_zero_for_monotone_ramps_and_constant_u():
    ramp = np.minimum(np.arange(K), 3)[:, None] * np.array([0.02, -0.01, 0.0])  # up, then held
    assert trajectory_metrics(make_traj(u=ramp))["f_vs_rad_s2"] == 0.0
    assert trajectory_metrics(make_traj(u=np.tile([0.1, -0.2, 0.05], (K, 1))))["f_vs_rad_s2"] == 0.0


def test_f_vs_divides_by_ts():
    u = np.zeros((K, 3))
    u[:, 0] = [0.0, 0.02, 0.0, 0.02, 0.0, 0.02, 0.0]  # a = 0, +, -, +, -, +, - (0.02 / Ts each)
    m1 = trajectory_metrics(make_traj(u=u))
    m2 = trajectory_metrics(make_traj(u=u, ts_s=0.05))
    assert m1["f_vs_rad_s2"] == pytest.approx(5 * 0.02 / TS / K, rel=1e-12)
    assert m2["f_vs_rad_s2"] == pytest.approx(2.0 * m1["f_vs_rad_s2"], rel=1e-12)


def test_f_ps_pushed_back_angle_by_hand():
    # The command pushes +x throughout. The detector moves +x at 0.1, is pushed back to -0.05
    # (counts 0.05 Ts), further to -0.08 (counts 0.08 Ts), comes back to -0.02 (rising: not
    # counted), then +x again (along the command: not counted).
    xd = np.tile([0.2, 0.0, 0.0], (K, 1))
    w = np.zeros((K, 3))
    w[:, 0] = [0.1, 0.1, -0.05, -0.08, -0.02, 0.1, 0.1]
    w[:, 1] = 0.3  # motion across the command does not count
    m = trajectory_metrics(make_traj(xd=xd, xe_dot=w))
    assert m["f_ps_rad"] == pytest.approx(0.13 * TS, rel=1e-12)


def test_f_ps_ignores_reversals_the_command_asks_for():
    # The stick reverses and the detector follows it at once, or coasts on and brakes: moving
    # against the new command while slowing down is not being pushed back.
    xd = np.zeros((K, 3))
    xd[:3, 1], xd[3:, 1] = 0.2, -0.2
    assert trajectory_metrics(make_traj(xd=xd, xe_dot=xd.copy()))["f_ps_rad"] == 0.0
    coasting = xd.copy()
    coasting[3:, 1] = [0.15, 0.08, 0.0, -0.1]
    assert trajectory_metrics(make_traj(xd=xd, xe_dot=coasting))["f_ps_rad"] == 0.0
    # No command, no direction to be pushed against.
    assert trajectory_metrics(make_traj(xe_dot=coasting))["f_ps_rad"] == 0.0


# --------------------------------------------------------------------------- f_vt, t_c


def test_f_vt_mean_norm_of_tracking_error():
    xd = np.tile([0.1, 0.2, -0.1], (K, 1))
    err = np.zeros((K, 3))
    err[0] = [3.0, 4.0, 0.0]  # 5
    err[1] = [0.0, 0.0, -1.0]  # 1
    err[2] = [1.0, 2.0, 2.0]  # 3
    m = trajectory_metrics(make_traj(xd=xd, xe_dot=xd + err))
    assert m["f_vt_rad_s"] == pytest.approx(9.0 / K, rel=1e-12)


def test_f_vt_zero_for_perfect_tracking():
    xd = np.tile([0.1, 0.2, -0.1], (K, 1))
    assert trajectory_metrics(make_traj(xd=xd, xe_dot=xd.copy()))["f_vt_rad_s"] == 0.0


def test_t_c_mean_step_time():
    m = trajectory_metrics(make_traj(step_ms=np.arange(1.0, K + 1)))
    assert m["t_c_ms"] == pytest.approx(4.0, rel=1e-12)


# --------------------------------------------------------------------------- extras


def test_collided_between_samples():
    dint = np.full(K, 0.05)
    dint[4] = -0.002  # passes through an obstacle between samples 4 and 5
    traj = make_traj(distance_m=np.full(K + 1, 0.05), interval_min_distance_m=dint)
    m = trajectory_metrics(traj)
    assert (traj.distance_m > 0).all()
    assert m["collided"] is True
    assert m["min_distance_m"] == -0.002
    assert m["d_ob_m"] == 0.05


def test_collided_at_a_sample():
    d = np.full(K + 1, 0.05)
    d[K] = -0.001
    m = trajectory_metrics(make_traj(distance_m=d, interval_min_distance_m=np.full(K, 0.05)))
    assert m["collided"] is True
    assert m["min_distance_m"] == -0.001


def test_not_collided_when_touching_but_not_negative():
    d = DIST.copy()
    d[3] = 0.0  # contact, not penetration
    m = trajectory_metrics(make_traj(distance_m=d, interval_min_distance_m=np.full(K, 0.004)))
    assert m["collided"] is False
    assert m["min_distance_m"] == 0.0


def test_qp_failures_counts_unsuccessful_steps():
    ok = np.ones(K, dtype=bool)
    ok[[1, 5]] = False
    m = trajectory_metrics(make_traj(success=ok))
    assert m["qp_failures"] == 2
    assert isinstance(m["qp_failures"], int)
    assert trajectory_metrics(make_traj())["qp_failures"] == 0


def test_point_switches_counts_jumps_near_an_obstacle():
    # Point 0 jumps 6 cm on its body at k = 2 (near: 3 cm) and at k = 5 (far: 8 cm); point 1
    # jumps 4 cm at k = 3 (near, but under the 5 cm jump) and 10 cm at k = 4 and 6 (near).
    pl = np.zeros((K, M, 3))
    pl[2:, 0, 0] += 0.06
    pl[5:, 0, 0] += 0.06
    pl[3:, 1, 1] += 0.04
    pl[4:, 1, 1] += 0.10
    pl[6:, 1, 1] -= 0.10
    d = np.full((K, M), 0.03)
    d[5, 0] = 0.08
    m = trajectory_metrics(make_traj(points_link=pl, point_distances_m=d))
    assert m["point_switches"] == 3  # steps 2, 4 and 6
    # Only the current points count: the second point is a future one here.
    assert trajectory_metrics(make_traj(points_link=pl, point_distances_m=d, n_current_points=1))["point_switches"] == 1
    # Within 5 cm means <= 0.05 m at the step of the jump.
    assert trajectory_metrics(make_traj(points_link=pl, point_distances_m=np.full((K, M), 0.051)))["point_switches"] == 0


def test_trajectory_metrics_keys_and_types():
    m = trajectory_metrics(make_traj(distance_m=DIST))
    assert list(m) == [*METRICS, *EXTRA, "qp_failure_episodes", *SAFETY]
    for name in METRICS:
        assert isinstance(m[name], float) and math.isfinite(m[name])
    assert isinstance(m["collided"], bool)
    assert m["min_distance_m"] == pytest.approx(0.01)


def test_failure_episodes_count_runs_of_failed_steps():
    from igtbench.experiments.metrics import failure_episodes

    ok = np.ones(12, dtype=bool)
    assert failure_episodes(ok) == 0
    ok[[0, 1, 4, 7, 8, 9]] = False  # three runs: [0, 1], [4], [7, 8, 9]
    assert failure_episodes(ok) == 3
    assert failure_episodes(np.zeros(5, dtype=bool)) == 1
    assert failure_episodes(np.array([], dtype=bool)) == 0


# --------------------------------------------------------------------------- weighted cost

SHIPPED_WEIGHTS = {"d_ob_m": 0.2, "t_ob_pct": 0.1, "f_ps_rad": 0.2, "f_vs_rad_s2": 0.25, "f_vt_rad_s": 0.2, "t_c_ms": 0.05}
SHIPPED_SCALES = {"d_ob_m": 0.1, "f_ps_rad": 0.05, "f_vs_rad_s2": 0.01, "f_vt_rad_s": 0.5, "t_c_ms": 10.0}
RUN = {**dict.fromkeys(METRICS, 0.0), "d_ob_m": 0.05, "t_ob_pct": 40.0, "f_ps_rad": 0.01, "f_vs_rad_s2": 0.1,
       "f_vt_rad_s": 0.25, "t_c_ms": 5.0,
       "collided": False, "qp_failures": 0, "min_distance_m": 0.05, "point_switches": 0}


@pytest.fixture(scope="module")
def shipped():
    cfg = load_metrics_config()
    # The hand computations below use these numbers (configs/metrics.yaml, Table I).
    assert {k: cfg.weights[k] for k in SHIPPED_WEIGHTS} == SHIPPED_WEIGHTS
    assert {k: cfg.scales[k] for k in SHIPPED_SCALES} == SHIPPED_SCALES
    assert cfg.collision_penalty == 10.0
    assert cfg.d_min_m == 0.025
    # A metric beyond Table I's six weighs nothing in them.
    return cfg.model_copy(update={"weights": {k: w if k in SHIPPED_WEIGHTS else 0.0 for k, w in cfg.weights.items()}})


def test_weighted_cost_by_hand(shipped):
    # 0.2*0.05/0.1 + 0.1*(1 - 0.4) + 0.2*0.01/0.05 + 0.25*0.1/0.01 + 0.2*0.25/0.5 + 0.05*5/10
    expected = 0.1 + 0.06 + 0.04 + 2.5 + 0.1 + 0.025
    assert weighted_cost(RUN, shipped) == pytest.approx(expected, rel=1e-12)


def test_weighted_cost_collision_penalty(shipped):
    hit = {**RUN, "collided": True}
    assert weighted_cost(hit, shipped) == pytest.approx(2.825 + 10.0, rel=1e-12)


def test_weighted_cost_t_ob_enters_as_one_minus_share(shipped):
    zero = {name: 0.0 for name in METRICS} | {"collided": False}
    # Everything zero except t_ob: t_ob = 0 costs the full weight, t_ob = 100 costs nothing.
    assert weighted_cost(zero, shipped) == pytest.approx(0.1, rel=1e-12)
    assert weighted_cost({**zero, "t_ob_pct": 100.0}, shipped) == pytest.approx(0.0, abs=1e-15)
    assert weighted_cost({**zero, "t_ob_pct": 25.0}, shipped) == pytest.approx(0.075, rel=1e-12)
    # Higher t_ob is better, so the cost must decrease.
    assert weighted_cost({**RUN, "t_ob_pct": 80.0}, shipped) < weighted_cost(RUN, shipped)


def test_weighted_cost_of_trajectory_metrics(shipped):
    # End to end on a hand-built trajectory: d_ob 0.01, t_ob 37.5, the rest zero except t_c = 1.
    m = trajectory_metrics(make_traj(distance_m=DIST), shipped.d_min_m)
    expected = 0.2 * 0.01 / 0.1 + 0.1 * (1 - 0.375) + 0.05 * 1.0 / 10.0
    assert weighted_cost(m, shipped) == pytest.approx(expected, rel=1e-12)


def test_weighted_cost_custom_config():
    cfg = MetricsConfig(
        d_min_m=0.01, collision_penalty=3.0,
        weights={name: 1.0 for name in METRICS},
        scales={"d_ob_m": 1.0, "f_ps_rad": 2.0, "f_vs_rad_s2": 4.0, "f_vt_rad_s": 0.5, "t_c_ms": 10.0},
    )
    run = {**dict.fromkeys(METRICS, 0.0), "d_ob_m": 0.5, "t_ob_pct": 50.0, "f_ps_rad": 1.0, "f_vs_rad_s2": 2.0,
           "f_vt_rad_s": 1.0, "t_c_ms": 20.0, "collided": True}
    assert weighted_cost(run, cfg) == pytest.approx(0.5 + 0.5 + 0.5 + 0.5 + 2.0 + 2.0 + 3.0, rel=1e-12)


# --------------------------------------------------------------------------- bad config

GOOD_YAML = """\
d_min_m: 0.025
collision_penalty: 10.0
weights:
  d_ob_m: 0.2
  t_ob_pct: 0.1
  f_ps_rad: 0.2
  f_vs_rad_s2: 0.25
  f_vt_rad_s: 0.2
  t_c_ms: 0.05
scales:
  d_ob_m: 0.1
  f_ps_rad: 0.05
  f_vs_rad_s2: 0.05
  f_vt_rad_s: 0.5
  t_c_ms: 10.0
"""


def test_good_yaml_loads(tmp_path):
    p = tmp_path / "metrics.yaml"
    p.write_text(GOOD_YAML)
    assert load_metrics_config(p).weights["f_vs_rad_s2"] == 0.25


def test_weights_and_scales_default_to_the_registry(tmp_path):
    """A file sets only what it names; every other metric keeps the registry's weight and scale."""
    p = tmp_path / "metrics.yaml"
    p.write_text("weights:\n  t_c_ms: 0.0\nscales:\n  f_vt_rad_s: 0.25\n")
    cfg = load_metrics_config(p)
    assert cfg.weights == {name: (0.0 if name == "t_c_ms" else m.weight) for name, m in REGISTRY.items()}
    assert cfg.scales == {name: (0.25 if name == "f_vt_rad_s" else m.scale) for name, m in REGISTRY.items()
                          if m.scale is not None}
    assert set(cfg.weights) == set(METRICS)


@pytest.mark.parametrize(
    "edit, words",
    [
        (lambda s: s.replace("  t_ob_pct: 0.1\n", "  t_ob_pct: 0.1\n  bogus: 1.0\n"), ["weights"]),  # extra weight
        (lambda s: s.replace("  f_vt_rad_s: 0.5\n", "  f_vt_rad_s: 0.5\n  t_ob_pct: 1.0\n"), ["scales"]),  # unscaled metric
        (lambda s: s.replace("  d_ob_m: 0.2\n", "  d_ob_m: -0.2\n"), ["weights"]),  # negative weight
        (lambda s: s.replace("  f_vt_rad_s: 0.5\n", "  f_vt_rad_s: 0.0\n"), ["scales"]),  # non-positive scale
        (lambda s: s.replace("d_min_m: 0.025", "d_min_m: -0.1"), ["d_min_m"]),
        (lambda s: s + "unknown_key: 1\n", ["unknown_key"]),
        (lambda s: s.replace("  d_ob_m: 0.2\n", "  d_ob_m: heavy\n"), ["weights"]),
    ],
    ids=["missing-weight", "extra-weight", "missing-scale", "zero-scale", "negative-d_min", "unknown-key", "not-a-number"],
)
def test_bad_metrics_config_raises_config_error(tmp_path, edit, words):
    p = tmp_path / "metrics.yaml"
    p.write_text(edit(GOOD_YAML))
    with pytest.raises(ConfigError) as info:
        load_metrics_config(p)
    msg = str(info.value)
    assert "\n" not in msg
    assert str(p) in msg
    for w in words:
        assert w in msg


def test_missing_metrics_config_file(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        load_metrics_config(tmp_path / "nope.yaml")


def test_clearance_and_depth_never_reward_penetration():
    """The same run, ever deeper into the obstacle at sample 3: d_ob (the paper's) falls, so it
    calls the deeper run closer and less conservative; the clipped clearance stays at 0 and the
    collision depth grows with it."""
    scores = []
    for depth in (0.0, 0.001, 0.01, 0.05):
        dist = np.full(K + 1, 0.02)
        dist[3] = -depth
        interval = np.minimum(dist[:-1], dist[1:])
        m = trajectory_metrics(make_traj(distance_m=dist, interval_min_distance_m=interval))
        scores.append((m["d_ob_m"], m["clearance_m"], m["collision_depth_m"], m["contact_time_s"]))
    d_ob, clear, depth, contact = (np.array(v) for v in zip(*scores, strict=True))
    assert np.all(np.diff(d_ob) < 0.0)  # the paper's definition rewards it
    np.testing.assert_array_equal(clear, 0.0)
    np.testing.assert_allclose(depth, [0.0, 0.001, 0.01, 0.05])
    # Intervals 2 and 3 touch the sample inside (TS each); the touching run (depth 0) is not inside.
    np.testing.assert_allclose(contact, [0.0, 2 * TS, 2 * TS, 2 * TS])
    assert trajectory_metrics(make_traj(distance_m=DIST))["clearance_m"] == pytest.approx(0.01)


def test_tracking_and_pose_smoothness_are_shown_in_the_tasks_units():
    """f_ps and f_vt keep the C-arm's names, but a tool point's are metres and a twist's mixed:
    headers and labels follow the robot's task."""
    import pandas as pd

    from igtbench.experiments.factorial import endpoint_label
    from igtbench.experiments.metrics import metric_unit
    from igtbench.experiments.stats import table_markdown

    assert [metric_unit("f_vt_rad_s", k) for k in ("angular_velocity", "linear_velocity", "twist", None)] == [
        "rad/s", "m/s", "m/s, rad/s", "task units"]
    assert metric_unit("f_ps_rad", "linear_velocity") == "m" and metric_unit("d_ob_m", "twist") == "m"
    assert endpoint_label("f_vt_rad_s", "linear_velocity") == "f_vt [m/s]"
    table = pd.DataFrame({"f_vt_rad_s": [0.1], "f_vs_rad_s2": [1.0]}, index=["baseline mean"])
    assert "f_vt [m/s]" in table_markdown(table, task_kind="linear_velocity")
    assert "f_vt [rad/s]" in table_markdown(table) and "f_vs [rad/s^2]" in table_markdown(table, task_kind="twist")
