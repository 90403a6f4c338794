"""igtbench teleop, what a clinician must be able to trust: braking on release and dead-man, the
speed bound, braking on a failed QP, no collision in any stick direction, the Host allow-list,
no freezes while saving, flood control and the message limits."""

from __future__ import annotations

import itertools
import json
import threading
import time

import numpy as np
import pytest
from teleop_helpers import Running, http_status, largest_gap_s, recv_state, short_study
from websockets.datastructures import Headers
from websockets.http11 import Request
from websockets.sync.client import connect

from igtbench.control.mpc import QPResult
from igtbench.control.registry import load_params, make_controller
from igtbench.model.world import World
from igtbench.sim.operators import load_study_config
from igtbench.teleop import protocol
from igtbench.teleop.app import check_speed, live_params, speed_bound_rad_s
from igtbench.teleop.brake import brake_plan, check_stopping_path, time_to_rest
from igtbench.teleop.console import SolverConsole, kind_of
from igtbench.teleop.drive import FreeDrive
from igtbench.teleop.gate import Gate
from igtbench.teleop.server import RateLimitedLog, TeleopServer
from igtbench.teleop.session import Session
from igtbench.teleop.study import HumanStudy

TS = 0.1


@pytest.fixture(scope="module")
def live_predictive(clinical_world: World):
    return make_controller("predictive", clinical_world, live_params(load_params(None, "predictive")))


@pytest.fixture(scope="module")
def bound(clinical_world: World) -> float:
    return speed_bound_rad_s(clinical_world.robot, clinical_world.scenario.start_q)


# --------------------------------------------------------------------------- braking


def check_limits(plan: np.ndarray, u_last: np.ndarray, u_last2: np.ndarray, world: World, ts: float = TS,
                 jerk_from_start: bool = True) -> None:
    """Each joint keeps its sign, stays within a_max and v_max and ends at rest; it speeds up
    only while it sheds a positive acceleration at the jerk limit; the jerk limit holds from the
    switch from driving on with ``jerk_from_start``, else after the first two braking samples."""
    lim = world.robot.limits
    u = np.vstack([u_last2, u_last, plan])
    a = np.diff(u, axis=0) / ts
    jerk = np.diff(a, axis=0) / ts
    for j in range(u.shape[1]):
        sgn = np.sign(u_last[j]) or np.sign(a[0, j])
        seq = u[1:, j] * sgn
        assert np.all(seq >= -1e-12), "a joint reversed"
        faster = np.flatnonzero(np.diff(seq) > 1e-12)
        # speeding up: the acceleration was positive and falls by j_max Ts (or to a_max)
        assert np.all(a[faster, j] * sgn > 0), "a joint sped up without being still accelerating"
        assert np.all(a[faster + 1, j] * sgn <= np.maximum(a[faster, j] * sgn - lim.j_max[j] * ts, 0) + 1e-9 + (
            lim.a_max[j] if not jerk_from_start else 0.0)), "a joint kept accelerating"
    assert np.all(np.abs(plan) <= lim.v_max + 1e-12)
    assert np.all(np.abs(a[1:]) <= lim.a_max + 1e-9)
    # jerk[0] is the switch from the last input to braking; a state from which no stop within the
    # limits exists (too fast to shed its acceleration below v_max, or braking so hard it would
    # pass zero) lands at v_max or at rest at once, outside the jerk limit for two samples.
    assert np.all(np.abs(jerk[0 if jerk_from_start else 2:]) <= lim.j_max + 1e-6)
    assert not plan[-1].any()


def test_braking_from_full_speed_is_the_fastest_stop_within_the_limits(clinical_world: World) -> None:
    lim = clinical_world.robot.limits
    v = float(lim.v_max[0])  # 0.3 rad/s, a_max 0.5 rad/s^2, j_max 2 rad/s^3
    plan = brake_plan(np.full(3, v), np.full(3, v), lim, TS)
    check_limits(plan, np.full(3, v), np.full(3, v), clinical_world)
    # Known answer: the deceleration ramps up by j_max Ts = 0.2 rad/s^2 per sample to a_max and
    # back: speeds 0.28, 0.24, 0.19, 0.14, 0.09, 0.04, 0.01, then rest.
    assert plan[:, 0] == pytest.approx([0.28, 0.24, 0.19, 0.14, 0.09, 0.04, 0.01, 0.0], abs=1e-9)
    assert time_to_rest(plan, TS) == pytest.approx(0.7)
    assert TS * plan[:, 0].sum() == pytest.approx(0.099, abs=1e-9)  # rad travelled
    # No faster stop exists: with |a| <= a_max the speed falls by at most a_max Ts per sample,
    # and the jerk limit allows only 0.2, 0.4 rad/s^2 in the first two: at least 0.03 + 0.05 * 5 > 0.27.
    assert time_to_rest(plan, TS) <= 0.7 + 1e-9


@pytest.mark.parametrize("seed", range(6))
def test_braking_from_any_state_never_reverses_and_keeps_the_limits(clinical_world: World, seed: int) -> None:
    """From any speed and acceleration: no reversal, speed gained only while an acceleration is
    shed at the jerk limit, the limits after the first step; from a state from which a stop
    within the limits exists (speeding up included: not too fast to shed it below v_max, not
    braking so hard that it would pass zero), every limit from the first step on, the switch's
    jerk included."""
    from igtbench.teleop.brake import stop_within_limits_exists

    rng = np.random.default_rng(seed)
    lim = clinical_world.robot.limits
    for _ in range(40):
        u_last = rng.uniform(-lim.v_max, lim.v_max)
        u_last2 = u_last - TS * rng.uniform(-lim.a_max, lim.a_max)
        plan = brake_plan(u_last, u_last2, lim, TS)
        a = (u_last - u_last2) / TS
        clean = all(stop_within_limits_exists(u_last[j], a[j], lim.j_max[j] * TS, lim.a_max[j], lim.v_max[j], TS)
                    for j in range(3))
        check_limits(plan, u_last, u_last2, clinical_world, jerk_from_start=clean)
        assert len(plan) <= 12


def test_every_joint_state_stops_within_the_documented_time_angle_and_jerk(clinical_world: World) -> None:
    """Sweep 1 of benchmarks/teleop_braking.py on a coarser grid: from every joint state from
    which a stop within the limits exists (accelerating, at speed, decelerating), at rest within
    0.9 s and 0.170 rad, jerk and acceleration within their limits from the first sample on.
    The worst: released at 0.2125 rad/s while accelerating at a_max (0.9 s), at 0.26 rad/s (0.17 rad)."""
    from igtbench.teleop.brake import stop_within_limits_exists

    lim = clinical_world.robot.limits
    v, am, da = float(lim.v_max[0]), float(lim.a_max[0]), float(lim.j_max[0]) * TS
    worst_t = worst_angle = 0.0
    for u in np.linspace(0.0, v, 31):
        for a in np.linspace(-am, am, 26):
            if not stop_within_limits_exists(u, a, da, am, v, TS):
                continue
            u_last, u_last2 = np.array([u, 0.0, 0.0]), np.array([u - TS * a, 0.0, 0.0])
            plan = brake_plan(u_last, u_last2, lim, TS)
            check_limits(plan, u_last, u_last2, clinical_world, jerk_from_start=True)
            worst_t, worst_angle = max(worst_t, time_to_rest(plan, TS)), max(worst_angle, TS * plan[:, 0].sum())
    assert worst_t <= 0.9 + 1e-9 and worst_angle <= 0.170 + 1e-9
    # Known answer: released at 0.2 rad/s while accelerating at a_max, the acceleration is shed at
    # j_max Ts = 0.2 rad/s^2 per sample (0.3, 0.1, -0.1, ...): speeds 0.23, 0.24, 0.23, 0.20,
    # 0.15, 0.10, 0.05, 0.015, then rest (0.8 s; the worst state, 0.2125 rad/s, takes 0.9 s).
    plan = brake_plan(np.array([0.2, 0, 0]), np.array([0.15, 0, 0]), lim, TS)
    assert plan[:, 0] == pytest.approx([0.23, 0.24, 0.23, 0.2, 0.15, 0.1, 0.05, 0.015, 0.0], abs=1e-9)
    assert time_to_rest(plan, TS) == pytest.approx(0.8)
    assert time_to_rest(brake_plan(np.array([0.2125, 0, 0]), np.array([0.1625, 0, 0]), lim, TS), TS) == pytest.approx(0.9)


def run_and_release(session: Session, stick, seconds: float = 3.0, rest_s: float = 2.0):
    for _ in range(int(round(seconds / TS))):
        session.step(np.asarray(stick, float))
    k_release, q_release, d_release = session.steps, session.q.copy(), session.recorder.d_true[-1]
    for _ in range(int(round(rest_s / TS))):
        session.step(np.zeros(3))
    u = np.array(session.recorder.rec["u"])[k_release:]
    moving = np.flatnonzero(np.abs(u).max(axis=1) > 0.0)
    t_rest = 0.0 if not len(moving) else (moving[-1] + 1) * TS
    q = np.array(session.recorder.qs)
    angle = float(np.abs(q[-1] - q_release).max())
    d_after = np.concatenate([session.recorder.d_true[k_release:], session.recorder.rec["dint"][k_release:]])
    return t_rest, angle, d_release, float(d_after.min()), k_release


def test_release_brakes_the_robot_to_rest_and_not_toward_the_patient(clinical_world: World, live_predictive,
                                                                      bound: float) -> None:
    s = Session(clinical_world, live_predictive, bound)
    t_rest, angle, d_release, d_min, k = run_and_release(s, [0.0, 0.0, 1.0])
    assert np.abs(np.array(s.recorder.rec["u"])[k - 1]).max() > 0.25  # it was at (nearly) full speed
    assert t_rest <= 0.7 + 1e-9 and angle <= 0.1  # rest within 0.7 s and 0.1 rad (5.7 deg)
    assert all(s.braked[k:]) and s.brake_refused == 0
    assert np.array_equal(s.q, s.recorder.qs[-2])  # at rest at the end
    assert d_min >= min(d_release, live_predictive.params.distance_lower_bound) - 1e-6
    assert s.state().braking and not s.state().moving


def test_closed_loop_releases_keep_the_jerk_limit_and_the_documented_bounds(clinical_world: World, live_predictive,
                                                                             bound: float) -> None:
    """Released while still accelerating (after 3 and 8 samples) and at speed (after 20): the
    jerk, the switch included, within j_max wherever the release state admits a stop within the
    limits, at rest within 0.9 s and 0.170 rad (sweep 2 of benchmarks/teleop_braking.py, on a
    few of its releases)."""
    from igtbench.teleop.brake import stop_within_limits_exists

    lim = clinical_world.robot.limits
    s = Session(clinical_world, live_predictive, bound)
    for stick, k in itertools.product([(1, 0, 0), (0, 0, 1), (1, 1, -1)], [3, 8, 20]):
        s.reset()
        t_rest, angle, _, _, k_release = run_and_release(s, stick, seconds=k * TS, rest_s=1.2)
        u = np.vstack([np.zeros((2, 3)), np.array(s.recorder.rec["u"])])
        a = np.diff(u, axis=0) / TS
        jerk = np.diff(a, axis=0)[k_release:] / TS  # from the switch on
        clean = all(stop_within_limits_exists(u[k_release + 1, j], a[k_release, j], lim.j_max[j] * TS, lim.a_max[j],
                                              lim.v_max[j], TS) for j in range(3))
        assert t_rest <= 0.9 + 1e-9 and angle <= 0.170 + 1e-9, (stick, k, t_rest, angle)
        if clean:
            assert np.abs(jerk).max() <= lim.j_max.max() + 1e-6, (stick, k)
        assert np.all(np.abs(a[k_release + 1:]) <= lim.a_max + 1e-9)


@pytest.mark.parametrize("stick, within_m", [((1, 1, 0), 0.025), ((1, 1, 0), 0.015), ((1, 1, 0), 0.01),
                                             ((1, -1, 0), 0.02), ((1, 1, 1), 0.015), ((0, 1, 0), 0.025)])
def test_a_stop_near_contact_keeps_the_documented_bound(table_world: World, stick, within_m: float) -> None:
    """Released within d_min of the table (the worst releases of benchmarks/teleop_braking.py,
    sweep 3): a stop cannot keep a robot moving toward the table from coming closer, and it
    comes at most 4 mm closer than at release and keeps at least 3/4 of that distance (worst
    measured 3.55 mm, from 2.30 to 1.95 cm, and 77 %, from 1.00 to 0.77 cm)."""
    ctrl = make_controller("predictive", table_world, live_params(load_params(None, "predictive")))
    s = Session(table_world, ctrl, speed_bound_rad_s(table_world.robot, table_world.scenario.start_q))
    for _ in range(150):
        s.step(np.asarray(stick, float))
        if s.recorder.d_true[-1] < within_m:
            break
    k, d_release = s.steps, s.recorder.d_true[-1]
    assert d_release < within_m
    for _ in range(20):
        s.step(np.zeros(3))
    d_brake = min(min(s.recorder.d_true[k:]), min(s.recorder.rec["dint"][k:]))
    assert d_brake >= d_release - 0.004 and d_brake >= 0.75 * d_release, (d_release, d_brake)
    assert not np.any(s.u_last)  # at rest


def test_a_stopping_path_into_an_obstacle_is_refused(clinical_world: World) -> None:
    """The check that keeps the override from ever moving the robot closer than allowed: a
    stop heading down onto the patient at full speed from 1 cm away is not safe."""
    q = clinical_world.scenario.start_q.astype(float)
    d_now = clinical_world.distances.min_distance(q)
    fast = np.full(3, 0.3)
    for sign in itertools.product((-1.0, 1.0), repeat=3):
        u = fast * np.array(sign)
        plan = brake_plan(u, u, clinical_world.robot.limits, TS) * 40.0  # a stop 40 times as long
        safe, d_path = check_stopping_path(clinical_world, q, plan, TS, d_now, 0.12)
        assert safe == (d_path >= min(d_now, 0.12) - 1e-6)
        if d_path < 0.0:
            assert not safe
            return
    pytest.fail("no stopping path reached the patient")


def test_speed_max_is_bounded_by_the_joint_velocity_limits(clinical_world: World, bound: float) -> None:
    from igtbench.config import ConfigError

    # At the start pose each stick axis drives one joint (J is a permutation): the bound is v_max.
    assert bound == pytest.approx(float(clinical_world.robot.limits.v_max.min()))
    check_speed(bound, bound)
    for bad in (bound * 1.01, 5.0, 10.0, 0.0):
        with pytest.raises(ConfigError, match="--speed-max"):
            check_speed(bad, bound)


def test_a_failed_qp_brakes_the_robot(clinical_world: World, monkeypatch) -> None:
    ctrl = make_controller("predictive", clinical_world, live_params(load_params(None, "predictive")))
    s = Session(clinical_world, ctrl, 0.25, brake=False)
    for _ in range(20):
        s.step(np.array([0.0, 0.0, 1.0]))
    u_last, u_last2 = s.u_last.copy(), s.u_last2.copy()
    solve = ctrl.core.solve

    def failing(*args, **kwargs):
        r = solve(*args, **kwargs)
        return QPResult(r.plan, r.slack, False, "forced failure", r.build_ms, r.solve_ms)

    monkeypatch.setattr(ctrl.core, "solve", failing)
    s.step(np.array([0.0, 0.0, 1.0]))  # the stick is still held: the failure alone brakes
    expected = ctrl._brake(u_last, u_last2)[0]
    assert np.allclose(s.u_last, expected) and np.all(np.abs(s.u_last) <= np.abs(u_last) + 1e-12)
    assert s.solver_counts()["failures"] == 1 and s.solver_counts()["last_failure"]


@pytest.mark.slow  # 156 runs of 12 s (about 80 s)
def test_full_stick_in_every_cube_direction_never_collides_with_the_predictive_controller(clinical_world: World,
                                                                                        bound: float) -> None:
    """26 directions (faces, edges, corners) x 3 start poses x both controllers, 10 s of full
    stick at the largest allowed --speed-max, then 2 s released."""
    directions = [np.array(d, float) for d in itertools.product((-1, 0, 1), repeat=3) if any(d)]
    poses = [clinical_world.scenario.start_q.astype(float), np.array([0.5, 0.0, 0.0]), np.array([-0.4, -0.2, 0.1])]
    assert len(directions) == 26 and all(clinical_world.distances.min_distance(q) > 0.04 for q in poses)
    collisions, closest = {}, {}
    for name in ("predictive", "baseline"):
        s = Session(clinical_world, make_controller(name, clinical_world, live_params(load_params(None, name))), bound)
        collisions[name], closest[name] = 0, np.inf
        for q0, d in itertools.product(poses, directions):
            s.reset(q0)
            for _ in range(100):
                s.step(d)
            for _ in range(20):
                s.step(np.zeros(3))
            traj = s.trajectory(0)
            collisions[name] += traj.collided
            closest[name] = min(closest[name], traj.min_distance_m)
    assert collisions["predictive"] == 0, collisions
    assert closest["predictive"] < 0.01  # the runs did drive up to the patient
    print(f"collisions {collisions}, closest distance [m] {closest}")


def test_a_silent_driver_is_braked_to_rest_by_the_dead_man(clinical_world, live_predictive, bound) -> None:
    """Full stick, then the tab falls silent (no message at all, not even a zero stick): after
    0.5 s the server commands zero and the robot brakes to rest within the limits."""
    running = Running(TeleopServer(clinical_world, FreeDrive(Session(clinical_world, live_predictive, bound),
                                                             live_predictive.params)))
    try:
        with connect(running.url) as ws:
            ws.recv()
            for seq in range(1, 21):  # 2 s of full stick, a message per tick
                ws.send(json.dumps({"type": "stick", "axes": [0.0, 0.0, 1.0], "seq": seq}))
                last = recv_state(ws)
            assert last["moving"]
            states = [recv_state(ws) for _ in range(25)]  # then silence
        silent = [s for s in states if s["stick"] == [0.0, 0.0, 0.0]]
        assert silent and all(s["braking"] for s in silent)
        rest = next(i for i, s in enumerate(silent) if not s["moving"])
        assert rest * TS <= 0.9 + 1e-9  # at rest within the documented braking time (0.9 s from any state)
        assert all(not s["moving"] for s in silent[rest:])
        assert states[0]["stick"] == [0.0, 0.0, 1.0]  # the last stick held until the dead-man's 0.5 s
    finally:
        running.stop()


# --------------------------------------------------------------------------- who may connect


def request(path: str, *headers: tuple[str, str]) -> Request:
    return Request(path, Headers(list(headers)))


@pytest.mark.parametrize("headers, expected", [
    ([("Host", "127.0.0.1:8000")], None),
    ([("Host", "localhost:8000")], None),
    ([("Host", "LOCALHOST:8000")], None),
    ([("Host", "[::1]:8000")], None),
    ([("Host", "evil.example:8000")], 403),  # DNS rebinding: a foreign name
    ([("Host", "127.0.0.1:8001")], 403),  # another port
    ([("Host", "127.0.0.1")], 403),  # port 80
    ([("Host", "10.0.0.7:8000")], 403),  # an address without the token mode
    ([], 400),
    ([("Host", "127.0.0.1:8000"), ("Host", "evil.example:8000")], 400),
    ([("Host", "127.0.0.1:8000"), ("Origin", "http://127.0.0.1:8000"), ("Origin", "http://evil.example")], 400),
    ([("Host", "127.0.0.1:8000 x")], 400),
    ([("Host", "127.0.0.1:80000")], 400),
    ([("Host", "[::1:8000")], 400),
    ([("Host", "a@127.0.0.1:8000")], 400),
])
def test_the_gate_accepts_only_this_servers_names(headers, expected) -> None:
    verdict = Gate("127.0.0.1", 8000).check(request("/", *headers))
    assert (verdict and verdict[0]) == expected, verdict


def test_the_websocket_needs_this_servers_origin_and_beyond_loopback_the_token() -> None:
    gate = Gate("127.0.0.1", 8000)
    assert gate.check(request("/ws", ("Host", "localhost:8000"), ("Origin", "http://localhost:8000"))) is None
    assert gate.check(request("/ws", ("Host", "localhost:8000"), ("Origin", "http://evil.example:8000")))[0] == 403
    wide = Gate("0.0.0.0", 8000, token="s3cret")
    assert wide.check(request("/ws", ("Host", "10.0.0.7:8000")))[0] == 403  # no token
    assert wide.check(request("/ws?token=wrong", ("Host", "10.0.0.7:8000")))[0] == 403
    assert wide.check(request("/ws?token=s3cret", ("Host", "10.0.0.7:8000"))) is None
    assert wide.check(request("/?token=s3cret", ("Host", "[fe80::1]:8000"))) is None
    assert wide.check(request("/app.js", ("Host", "10.0.0.7:8000"))) is None  # code, no secret
    assert wide.check(request("/?token=s3cret", ("Host", "evil.example:8000")))[0] == 403  # names: only ours


def test_the_server_refuses_foreign_hosts_and_bad_headers_without_a_traceback(clinical_world, live_predictive,
                                                                               caplog) -> None:
    from websockets.exceptions import InvalidStatus

    running = Running(TeleopServer(clinical_world, FreeDrive(Session(clinical_world, live_predictive, 0.25),
                                                             live_predictive.params)))
    port = running.port
    try:
        with caplog.at_level("INFO"):
            assert http_status(port, f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n\r\n") == 200
            assert http_status(port, f"GET / HTTP/1.1\r\nHost: evil.example:{port}\r\n\r\n") == 403
            assert http_status(port, f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nHost: evil.example:{port}\r\n\r\n") == 400
            ws_headers = ("Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                          "Sec-WebSocket-Version: 13\r\n")
            assert http_status(port, f"GET /ws HTTP/1.1\r\nHost: evil.example:{port}\r\n"
                                     f"Origin: http://evil.example:{port}\r\n{ws_headers}\r\n") == 403
            assert http_status(port, f"GET /ws HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n{ws_headers}"
                                     f"Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n") == 400
            # Not HTTP at all (a header line without a colon, a bad request line): 400 too.
            assert http_status(port, f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nno colon here\r\n\r\n") == 400
            assert http_status(port, "GARBAGE\r\n\r\n") == 400
            assert http_status(port, f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nX: \x01\r\n\r\n") == 400
            with pytest.raises(InvalidStatus):
                with connect(running.url, additional_headers={"Host": f"evil.example:{port}"}):
                    pass
            # Nobody drove: the refused handshakes never became the driver.
            with connect(running.url) as ws:
                assert json.loads(ws.recv())["role"] == "driver"
        assert "Traceback" not in caplog.text and not [r for r in caplog.records if r.exc_info]
        assert running.server.counters.refused >= 4
    finally:
        running.stop()


# --------------------------------------------------------------------------- messages


def test_warnings_are_rate_limited_to_one_summary_line_per_second(caplog) -> None:
    limiter = RateLimitedLog(window_s=0.2)
    with caplog.at_level("WARNING"):
        for i in range(5000):
            limiter.warning("invalid", f"ignored message {i}")
        time.sleep(0.25)
        limiter.flush()
    lines = caplog.text.strip().splitlines()
    assert len(lines) == 2, lines
    assert "ignored message 0" in lines[0] and "4999 more" in lines[1] and "ignored message 4999" in lines[1]


def test_a_flood_of_sticks_keeps_the_tick_and_the_latest_stick_wins(clinical_world, live_predictive, caplog) -> None:
    running = Running(TeleopServer(clinical_world, FreeDrive(Session(clinical_world, live_predictive, 0.25),
                                                             live_predictive.params)))
    server = running.server
    try:
        with connect(running.url) as driver, connect(running.url) as watcher:
            driver.recv(), watcher.recv()
            stop, sent = threading.Event(), [0]

            def flood() -> None:  # 2000 messages/s, every tenth one invalid
                t0 = time.monotonic()
                while not stop.is_set():
                    n = sent[0] + 1
                    if n % 10 == 0:
                        driver.send('{"type": "stick", "axes": [NaN, 0, 0], "seq": 1}')
                    else:
                        driver.send(json.dumps({"type": "stick", "axes": [0.0, 0.0, 1.0 if n % 2 else 0.5], "seq": n}))
                    sent[0] = n
                    ahead = n / 2000.0 - (time.monotonic() - t0)
                    if ahead > 0:
                        time.sleep(ahead)

            def drain() -> None:  # the driver's states are read, as a page does
                try:
                    while True:
                        driver.recv()
                except Exception:
                    pass

            threading.Thread(target=drain, daemon=True).start()
            with caplog.at_level("WARNING"):
                thread = threading.Thread(target=flood, daemon=True)
                thread.start()
                states = []
                t_end = time.monotonic() + 4.0
                while time.monotonic() < t_end:
                    msg = json.loads(watcher.recv(timeout=10))
                    if msg["type"] == "state" and "clock_s" in msg:
                        states.append(msg)
                stop.set()
                thread.join(5)
                last = sent[0] - (sent[0] % 10 == 0)
                caught_up = recv_state(watcher, lambda s: s.get("ack", -1) >= last - 1, timeout_s=5)
        clocks = np.array([s["clock_s"] for s in states])
        periods = np.diff(clocks)
        rate = sent[0] / (clocks[-1] - clocks[0])
        print(f"flood {rate:.0f} msg/s: tick mean {1e3 * periods.mean():.1f} ms, median "
              f"{1e3 * np.median(periods):.1f}, p95 {1e3 * np.percentile(periods, 95):.1f}, max {1e3 * periods.max():.1f}; "
              f"dropped {server.counters.dropped}, invalid {server.counters.ignored}")
        assert rate > 1500
        assert abs(periods.mean() - TS) <= 0.2 * TS  # ticks within Ts +- 20 % (on average)
        assert np.median(periods) == pytest.approx(TS, rel=0.2)
        assert server.counters.dropped > 0.5 * sent[0]  # the excess was dropped, not queued
        assert caught_up["tick"] - states[-1]["tick"] <= 10  # no backlog: caught up within a second
        assert "ignored a message" in caplog.text
        assert len([r for r in caplog.records if "NaN" in r.getMessage()]) <= 2 * 6  # one line + one summary per s
    finally:
        running.stop()


def test_oversized_messages_are_ignored_and_huge_frames_close_the_connection(clinical_world, live_predictive,
                                                                             caplog) -> None:
    from websockets.exceptions import ConnectionClosedError

    running = Running(TeleopServer(clinical_world, FreeDrive(Session(clinical_world, live_predictive, 0.25),
                                                             live_predictive.params)))
    try:
        with caplog.at_level("WARNING"):
            with connect(running.url, max_size=None) as ws:
                ws.recv()
                ws.send(json.dumps({"type": "stick", "axes": [0, 0, 1], "seq": 1, "pad": "x" * 2000}))
                ws.send(json.dumps({"type": "stick", "axes": [0, 0, 1], "seq": 2}))
                assert recv_state(ws, lambda s: s.get("ack") == 2)["stick"] == [0.0, 0.0, 1.0]  # kept and applied
                assert running.server.counters.ignored == 1
                ws.send("y" * (protocol.MAX_FRAME_BYTES + 1))
                with pytest.raises(ConnectionClosedError) as closed:
                    while True:
                        ws.recv(timeout=10)
                assert closed.value.rcvd.code == 1009
            time.sleep(0.3)
        assert "more than 1024" in caplog.text
        assert caplog.text.count("close code 1009") == 1
    finally:
        running.stop()


# --------------------------------------------------------------------------- no freezes


def watch(ws, seconds: float) -> list[dict]:
    out, t_end = [], time.monotonic() + seconds
    while time.monotonic() < t_end:
        msg = json.loads(ws.recv(timeout=10))
        if msg["type"] == "state":
            out.append(msg)
    return out


def best_of(attempts: int, measure) -> float:
    """The smallest of a few measurements of a largest gap: a real freeze shows in every one,
    the load of other processes on a small machine in few."""
    return min(measure() for _ in range(attempts))


def test_reset_and_a_tab_closing_never_stop_the_states(tmp_path, clinical_world, live_predictive) -> None:
    session = Session(clinical_world, live_predictive, 0.25)
    running = Running(TeleopServer(clinical_world, FreeDrive(session, live_predictive.params, tmp_path / "d")))
    gaps = {}
    try:
        with connect(running.url) as driver:
            driver.recv()
            seq = [0]

            def hold(ws, axes) -> None:
                seq[0] += 1
                ws.send(json.dumps({"type": "stick", "axes": axes, "seq": seq[0]}))

            def reset_gap() -> float:
                for _ in range(15):  # 1.5 s of driving: something to save
                    hold(driver, [0.0, 0.0, 1.0])
                    recv_state(driver)
                driver.send('{"type": "reset"}')
                states = []
                for _ in range(15):  # the stick held on through the reset
                    hold(driver, [0.0, 0.0, -1.0])
                    states.append(recv_state(driver))
                return largest_gap_s(states, moving_only=True)

            gaps["reset"] = best_of(2, reset_gap)

        def close_gap() -> float:
            with connect(running.url) as tab:
                tab.recv()
                with connect(running.url) as watcher:
                    watcher.recv()
                    for _ in range(15):  # the tab drives, the watcher waits its turn
                        hold(tab, [0.0, 1.0, 0.0])
                        recv_state(tab)
                    tab.close()  # the driving tab leaves (its drive is saved)
                    return largest_gap_s(watch(watcher, 2.0))

        gaps["close"] = best_of(2, close_gap)

    finally:
        running.stop()
    assert len(list((tmp_path / "d" / "drives").iterdir())) >= 3  # two resets and the close were saved
    print(f"largest state gaps [s]: {gaps}")
    assert gaps["reset"] <= 2 * TS and gaps["close"] <= 2 * TS, gaps


@pytest.mark.slow  # a study trial saved with its Fig. 5 replay (about 5 s, twice)
def test_a_trial_ending_never_stops_the_states(tmp_path, clinical_world) -> None:
    """The states keep coming while a finished trial is saved: the largest gap, the best of two
    trials (as the reset and tab-close tests, so that another process's load on a shared machine
    does not decide it), is at most 2 Ts."""
    cfg = load_study_config(short_study(tmp_path, trials=1, max_duration_s=1.0))
    params = {c: live_params(load_params(None, c)) for c in ("baseline", "predictive")}
    folders = iter(tmp_path / f"st{k}" for k in range(2))

    def trial_end_gap() -> float:
        folder = next(folders)
        study = HumanStudy(folder, clinical_world, cfg, params, 0.025, "P01", 0.25)
        running = Running(TeleopServer(clinical_world, study))
        try:
            with connect(running.url) as ws:
                ws.recv()
                ws.send('{"type": "start"}')
                recv_state(ws, lambda s: s["status"]["phase"] == "running")
                states = []
                while not states or states[-1]["busy"] or states[-1]["status"]["phase"] != "ended" \
                        or len(states) < 40:
                    states.append(recv_state(ws))
        finally:
            running.stop()
        assert (folder / "trials.csv").is_file()
        return largest_gap_s(states)

    gap = best_of(2, trial_end_gap)
    print(f"largest state gap at a trial's end [s]: {gap:.3f}")
    assert gap <= 2 * TS


# --------------------------------------------------------------------------- console and study


def test_solver_lines_are_counted_not_printed(capfd) -> None:
    import os
    import sys

    with SolverConsole() as console:
        print("->ERROR:  Unable to perform homotopy as previous QP is not solved")
        sys.stdout.write("qpOASES -- An Implementation of the Online Active Set Strategy.\n"
                         "Copyright (C) 2007-2015 by Hans Joachim Ferreau, Andreas Potschka,\nfree text\n")
        os.write(1, b"ERROR:  Division by zero\n")
        console.say("the address line")
    out = capfd.readouterr().out
    assert out == "the address line\n"
    assert console.counts() == {"homotopy": 1, "banner": 1, "errors": 1, "warnings": 0, "other": 1}
    assert kind_of("WARNING: x") == "warnings"


def test_a_participant_is_registered_only_at_their_first_finished_trial(tmp_path, clinical_world) -> None:
    import pandas as pd

    cfg = load_study_config(short_study(tmp_path, trials=1, max_duration_s=0.5))
    params = {c: load_params(None, c) for c in ("baseline", "predictive")}
    out = tmp_path / "st"
    first = HumanStudy(out, clinical_world, cfg, params, 0.025, "P01", 0.25)
    assert first.participant == 0 and not (out / "participants.csv").exists()
    first.start()
    first.step(np.zeros(3))
    first.abandon("page closed")
    assert not (out / "participants.csv").exists()  # a trial cut short registers nobody
    second = HumanStudy(out, clinical_world, cfg, params, 0.025, "P02", 0.25)
    assert second.participant == 0  # P01 took no number
    second.start()
    while not second.step(np.zeros(3)):
        pass
    second.finish()
    table = pd.read_csv(out / "participants.csv", dtype={"participant_id": str})
    assert table[["participant", "participant_id"]].values.tolist() == [[0, "P02"]]
    assert HumanStudy(out, clinical_world, cfg, params, 0.025, "P01", 0.25).participant == 1
    # Its replay says what it was: a trial of the study with people.
    from igtbench.report.viewer import load_replay

    title = load_replay(out / "trials" / "baseline_0000").title
    assert "study with people" in title and "P02" in title and "movement" not in title, title
