"""igtbench teleop without a browser: the live session, the message validation, the study
recording, and the server over a websocket."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from teleop_helpers import Running, recv_state, short_study
from websockets.sync.client import connect

from igtbench.config import ConfigError
from igtbench.control.registry import load_params, make_controller
from igtbench.experiments.metrics import EXTRA, METRICS
from igtbench.model.world import World
from igtbench.sim.operators import load_study_config
from igtbench.sim.simulator import simulate
from igtbench.teleop import protocol
from igtbench.teleop.drive import FreeDrive
from igtbench.teleop.server import TeleopServer
from igtbench.teleop.session import Session
from igtbench.teleop.study import HumanStudy

SPEED = 0.25


@pytest.fixture(scope="module")
def predictive(clinical_world: World):
    return make_controller("predictive", clinical_world, load_params(None, "predictive"))


# --------------------------------------------------------------------------- session


def test_a_command_moves_the_robot_and_zero_keeps_it_still(clinical_world: World, predictive) -> None:
    s = Session(clinical_world, predictive, SPEED)
    q0 = s.q.copy()
    for _ in range(5):
        s.step(np.zeros(3))
    assert np.array_equal(s.q, q0)
    for _ in range(10):
        state = s.step(np.array([0.0, 1.0, 0.0]))
    assert np.linalg.norm(s.q - q0) > 0.02
    assert state.step_ms > 0.0 and state.points_world.shape[1] == 3
    s.reset()
    assert np.array_equal(s.q, q0) and s.steps == 0


def test_the_live_step_is_the_offline_step(clinical_world: World, predictive) -> None:
    """A session fed a movement's commands records the trajectory simulate() computes."""
    from igtbench.sim.movements import generate_movements

    m = generate_movements(1, 5).movements[0]
    offline = simulate(clinical_world, predictive, m)
    s = Session(clinical_world, predictive, 1.0)
    for k in range(offline.steps):
        s.step(m.desired(k * s.ts_s))
    live = s.trajectory(m.index)
    for name in ("q", "u", "distance_m", "interval_min_distance_m", "points_world", "plans"):
        assert np.array_equal(getattr(live, name), getattr(offline, name)), name


def test_driving_at_the_patient_never_collides(clinical_world: World, predictive) -> None:
    """Full stick along every axis, both ways, for 8 s: the constraint holds and the robot does
    come close (so the test drives into something)."""
    closest = np.inf
    for axis in range(3):
        for sign in (1.0, -1.0):
            s = Session(clinical_world, predictive, SPEED)
            stick = np.zeros(3)
            stick[axis] = sign
            for _ in range(80):
                s.step(stick)
            traj = s.trajectory(0)
            assert not traj.collided, (axis, sign, traj.min_distance_m)
            closest = min(closest, traj.min_distance_m)
    assert closest < 0.05


def test_the_stick_is_clipped_to_the_speed_limit(clinical_world: World, predictive) -> None:
    s = Session(clinical_world, predictive, SPEED)
    assert np.array_equal(s.desired(np.array([3.0, -7.0, 0.5])), [SPEED, -SPEED, 0.5 * SPEED])


def test_a_twist_is_driven_on_all_six_axes(tmp_path: Path) -> None:
    """A robot whose task is a twist: six stick axes give x_d on all six (three leave the
    angular part at zero), and the live run's stick.csv has a column per axis."""
    import yaml

    from igtbench.model.robot import Robot
    from igtbench.model.scenario import Scenario
    from igtbench.model.world import build_world
    from igtbench.teleop.record import write_live_run

    robot = {"name": "arm", "end_effector": "beam", "task": {"kind": "twist", "point": [0.4, 0, 0.5]},
             "joints": [{"name": f"j{i}", "axis": axis, "origin": [0, 0, 0.5], "position_limits_rad": [-2, 2],
                         "velocity_limit_rad_s": 0.5, "acceleration_limit_rad_s2": 2.0, "jerk_limit_rad_s3": 20.0}
                        for i, axis in enumerate([[0, 0, 1], [0, 1, 0], [1, 0, 0]])],
             "links": [{"name": "beam", "after_joint": 3, "hulls": [
                 {"name": "b", "box": {"size": [0.4, 0.05, 0.05]}, "position": [0.2, 0, 0.5]}]}]}
    scene = {"name": "far", "start_q": [0, 0, 0], "obstacles": [
        {"name": "wall", "box": {"size": [0.1, 1, 1]}, "position": [-2, 0, 0.5]}]}
    (tmp_path / "r.yaml").write_text(yaml.safe_dump(robot))
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(scene))
    world = build_world(Robot.from_file(tmp_path / "r.yaml"), Scenario.from_file(tmp_path / "s.yaml"))
    controller = make_controller("predictive", world, load_params(None, "predictive", N=4))
    s = Session(world, controller, SPEED)
    assert s.stick_axes == 6
    assert np.array_equal(s.desired(np.array([0.0, 0.0, 0.0, 1.0, -0.5, 0.0])), [0, 0, 0, SPEED, -0.5 * SPEED, 0])
    assert np.array_equal(s.desired(np.array([1.0, 0.0, 0.0])), [SPEED, 0, 0, 0, 0, 0])
    for _ in range(3):
        s.step(np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0]))
    trace = s.stick_trace()
    assert trace.shape == (3, 6) and np.all(trace[:, 5] == 1.0)
    write_live_run(tmp_path / "run", s.trajectory(0), trace, controller.params, SPEED, tmp_path / "r.yaml",
                   tmp_path / "s.yaml", {})
    columns = pd.read_csv(tmp_path / "run" / "stick.csv").columns.tolist()
    assert columns == ["t_s", "stick_x", "stick_y", "stick_z", "stick_wx", "stick_wy", "stick_wz", "brake"]


# --------------------------------------------------------------------------- protocol


@pytest.mark.parametrize("raw", [
    "", "not json", "[]", "3", '{"type": "fly"}', '{"axes": [0, 0, 0]}', '{"type": "stick", "axes": [NaN, 0, 0], "seq": 1}',
    '{"type": "stick", "axes": [Infinity, 0, 0], "seq": 1}', '{"type": "stick", "axes": [1e308, 0, 0], "seq": 1}',
    '{"type": "stick", "axes": [1.5, 0, 0], "seq": 1}', '{"type": "stick", "axes": ["1", 0, 0], "seq": 1}',
    '{"type": "stick", "axes": [true, 0, 0], "seq": 1}', '{"type": "stick", "axes": [0, 0], "seq": 1}',
    '{"type": "stick", "axes": [0, 0, 0], "seq": -1}', '{"type": "stick", "axes": [0, 0, 0], "seq": 1.5}',
    '{"type": "stick", "axes": [0, 0, 0], "seq": 1, "file": "/etc/passwd"}', '{"type": "pause", "paused": "yes"}',
    '{"type": "reset", "path": "x"}', '{"type": ["stick"]}', "[" * 5000, '{"type": "stick", "axes": [0, 0, 0]}',
    '{"type": "stick", "axes": [0, 0, 0, 0], "seq": 1}', '{"type": "stick", "axes": [0, 0, 0, 0, 0, 2], "seq": 1}',
])
def test_bad_messages_are_ignored_and_logged(raw: str, caplog) -> None:
    with caplog.at_level("WARNING"):
        assert protocol.parse(raw) is None
    assert "ignored a message" in caplog.text


def test_good_messages_parse() -> None:
    assert protocol.parse('{"type": "stick", "axes": [1, -0.5, 0], "seq": 7}') == protocol.Stick((1.0, -0.5, 0.0), 7)
    assert protocol.parse('{"type": "stick", "axes": [0, 0, 0, 0.5, 0, -1], "seq": 2}') == protocol.Stick(
        (0.0, 0.0, 0.0, 0.5, 0.0, -1.0), 2)  # a twist's six axes
    assert protocol.parse('{"type": "pause", "paused": true}') == protocol.Pause(True)
    assert protocol.parse(b'{"type": "next"}') == protocol.Next()


# --------------------------------------------------------------------------- study recording


def run_trial(study: HumanStudy, stick=(0.0, 0.0, 0.0)) -> dict:
    study.start()
    while not study.step(np.array(stick)):
        pass
    return study.finish()


@pytest.fixture(scope="module")
def study_cfg(tmp_path_factory):
    return load_study_config(short_study(tmp_path_factory.mktemp("cfg"), trials=1, max_duration_s=0.5))


def make_study(out: Path, world: World, cfg, pid: str) -> HumanStudy:
    params = {c: load_params(None, c) for c in ("baseline", "predictive")}
    return HumanStudy(out, world, cfg, params, 0.025, pid, SPEED)


def test_study_trials_land_in_trials_csv_like_the_simulated_study(tmp_path, clinical_world, study_cfg) -> None:
    out = tmp_path / "st"
    st = make_study(out, clinical_world, study_cfg, "P01")
    assert st.participant == 0 and st.current.label == "A" and st.current.controller == "baseline"
    result = run_trial(st)
    assert not result["reached"] and result["duration_s"] == pytest.approx(0.5)
    trials = pd.read_csv(out / "trials.csv")
    assert list(trials.columns) == ["participant", "trial", "controller", "order", *METRICS, *EXTRA, "reached",
                                    "time_to_target_s", "final_error_rad"]
    assert len(trials) == 1 and trials.order.iloc[0] == 1
    assert (out / "trials" / "baseline_0000" / "stick.csv").is_file()
    assert not list(out.glob(".*.tmp")), "a temporary file was left"
    st.next()
    assert st.current.label == "B" and st.current.controller == "predictive"
    # Cut short: recorded as incomplete, not in trials.csv; the same trial is shown again.
    st.start()
    for _ in range(2):
        st.step(np.array([0.0, 1.0, 0.0]))
    st.abandon("page closed")
    assert st.phase == "ready" and st.current.controller == "predictive"
    inc = pd.read_csv(out / "incomplete.csv")
    assert inc[["controller", "label", "reason", "steps"]].values.tolist() == [["predictive", "B", "page closed", 2]]
    assert len(pd.read_csv(out / "trials.csv")) == 1
    with pytest.raises(ConfigError, match="other settings"):
        make_study(out, clinical_world, study_cfg.model_copy(update={"hold_s": 1.0}), "P02")
    with pytest.raises(ConfigError, match="--participant"):
        make_study(out, clinical_world, study_cfg, "../x")


@pytest.mark.slow
def test_study_resumes_counterbalances_and_reports(tmp_path, clinical_world, study_cfg) -> None:
    out = tmp_path / "st"
    st = make_study(out, clinical_world, study_cfg, "P01")
    run_trial(st)
    st.next()
    st.start()
    st.step(np.zeros(3))
    st.abandon("interrupted")
    # The same participant resumes at the unfinished trial; a second participant starts with B's controller.
    again = make_study(out, clinical_world, study_cfg, "P01")
    assert again.resumed_at == 1 and again.current.controller == "predictive"
    run_trial(again)
    again.next()
    assert again.phase == "done"
    with pytest.raises(ConfigError, match="finished all 2 trials"):
        make_study(out, clinical_world, study_cfg, "P01")
    second = make_study(out, clinical_world, study_cfg, "P02")
    assert second.participant == 1 and second.current.controller == "predictive" and second.current.label == "A"
    from igtbench.teleop.study import report

    table = report(out)
    assert {"collisions.csv", "table.md", "prediction_error.png"} <= {p.name for p in out.iterdir()}
    assert len(table) > 0
    title = (out / "table.md").read_text()
    assert "study with people" in title and "virtual-operator" not in title


# --------------------------------------------------------------------------- the server over a websocket


def test_websocket_drive_watch_and_bad_messages(clinical_world, predictive, caplog) -> None:
    session = Session(clinical_world, predictive, SPEED)
    running = Running(TeleopServer(clinical_world, FreeDrive(session, load_params(None, "predictive"))))
    url = f"ws://127.0.0.1:{running.port}/ws"
    try:
        with connect(url) as driver, connect(url) as watcher:
            hello = json.loads(driver.recv())
            assert hello["role"] == "driver" and len(hello["hulls"]) == len(clinical_world.robot.hulls)
            assert json.loads(watcher.recv())["role"] == "watcher"
            first = recv_state(driver)
            with caplog.at_level("WARNING"):
                for raw in ['{"type": "stick", "axes": [NaN, 0, 0], "seq": 1}', '{"type": "x"}', "junk",
                            '{"type": "stick", "axes": [9, 0, 0], "seq": 2}']:
                    driver.send(raw)
                watcher.send(json.dumps({"type": "stick", "axes": [1, 1, 1], "seq": 1}))  # a watcher cannot drive
                for seq in range(3, 30):
                    driver.send(json.dumps({"type": "stick", "axes": [0, 1, 0], "seq": seq}))
                    state = recv_state(driver)
            assert state["q"] != first["q"] and state["distance_m"] != first["distance_m"]
            assert state["ack"] >= 3 and running.server.ignored == 4
            assert "NaN is not a number" in caplog.text
            seen = recv_state(watcher, lambda s: s["tick"] >= state["tick"])
            assert seen["q"] != first["q"]  # the watcher sees the robot move
            # Pause holds the robot; the dead-man stops it when the driver falls silent.
            driver.send(json.dumps({"type": "pause", "paused": True}))
            held = recv_state(driver, lambda s: s["status"]["phase"] == "paused")
            assert recv_state(driver, lambda s: s["tick"] > held["tick"] + 2)["q"] == held["q"]
            driver.send(json.dumps({"type": "pause", "paused": False}))
            recv_state(driver, lambda s: s["status"]["phase"] == "running")
            late = recv_state(driver, lambda s: s["tick"] > held["tick"] + 12)
            assert late["stick"] == [0.0, 0.0, 0.0]
        # The driver left: a new tab drives again.
        with connect(url) as again:
            assert json.loads(again.recv())["role"] == "driver"
    finally:
        running.stop()


def test_a_page_of_another_site_is_refused(clinical_world, predictive) -> None:
    from websockets.exceptions import InvalidStatus

    running = Running(TeleopServer(clinical_world, FreeDrive(Session(clinical_world, predictive, SPEED),
                                                             load_params(None, "predictive"))))
    try:
        with pytest.raises(InvalidStatus):
            with connect(f"ws://127.0.0.1:{running.port}/ws", origin="http://evil.example"):
                pass
    finally:
        running.stop()


@pytest.mark.slow  # two studies with their controllers built and saved: about 10 s
def test_saving_a_trial_while_the_page_is_served_gives_the_same_record(tmp_path, clinical_world, study_cfg) -> None:
    # The server saves a finished trial in a thread while its loop keeps querying the distances
    # for the page (Session.state); the two once shared fcl's objects, so the saved Fig. 5 sums
    # depended on the timing (or the save crashed with an IndexError).
    study_cfg = study_cfg.model_copy(update={"max_duration_s": 1.0})
    quiet = make_study(tmp_path / "quiet", clinical_world, study_cfg, "P01")
    busy = make_study(tmp_path / "busy", clinical_world, study_cfg, "P01")
    for st in (quiet, busy):
        st.start()
        while not st.step(np.array([0.0, 1.0, 0.0])):
            pass
    quiet.finish()
    saver = threading.Thread(target=busy.finish)
    saver.start()
    while saver.is_alive():
        busy.session.state()  # what every tick sends the page (here 20 times as often)
        time.sleep(0.005)
    saver.join()
    read = [json.loads((d / "runs" / "baseline_0000.json").read_text()) for d in (tmp_path / "quiet", tmp_path / "busy")]
    assert read[0]["pe"] == read[1]["pe"] and read[0]["d_ob_m"] == read[1]["d_ob_m"]
