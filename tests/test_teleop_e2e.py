"""igtbench teleop end to end: Ctrl-C of a running study, bad command lines, and the page in a
real browser (headless Chromium through WebDriver)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from helpers import signal_until_it_ends
from teleop_helpers import output, recv_state, short_study, start_teleop
from websockets.sync.client import connect

pytestmark = pytest.mark.slow

CHROMIUM, CHROMEDRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"


def test_ctrl_c_mid_trial_keeps_finished_trials(tmp_path: Path) -> None:
    study = short_study(tmp_path)
    out = tmp_path / "st"
    proc, port = start_teleop(["--study", str(study), "--participant", "P01", "--out", str(out)], tmp_path)
    try:
        with connect(f"ws://127.0.0.1:{port}/ws") as ws:
            assert json.loads(ws.recv())["role"] == "driver"
            ws.send(json.dumps({"type": "start"}))
            recv_state(ws, lambda s: s["status"]["phase"] == "ended" and s["status"]["result"] is not None)
            ws.send(json.dumps({"type": "next"}))
            recv_state(ws, lambda s: s["status"]["phase"] == "ready" and s["status"]["number"] == 1)
            ws.send(json.dumps({"type": "start"}))
            ws.send(json.dumps({"type": "stick", "axes": [0, 1, 0], "seq": 1}))
            recv_state(ws, lambda s: s["status"]["phase"] == "running" and s["status"]["elapsed_s"] > 0.3)
            signal_until_it_ends(proc, signal.SIGINT)
    finally:
        if proc.poll() is None:
            proc.kill()
    err = output(proc, "stderr")
    assert proc.returncode == 130 and "interrupted" in err and "Traceback" not in err, err
    trials = pd.read_csv(out / "trials.csv")
    assert len(trials) == 1 and trials.controller.iloc[0] == "baseline"
    inc = pd.read_csv(out / "incomplete.csv")
    assert inc.reason.tolist() == ["interrupted"] and inc[["controller", "trial"]].values.tolist() == [["baseline", 1]]
    assert not [p for p in out.rglob(".*.tmp")]


@pytest.mark.parametrize("args, fragment", [
    (["--controller", "fast"], "--controller"),
    (["--params", "{tmp}/bad.yaml"], "bad.yaml"),
    (["--study", "{tmp}/bad.yaml", "--participant", "P1", "--out", "{tmp}/o"], "bad.yaml"),
    (["--study", "{tmp}/study.yaml", "--participant", "P1", "--out", "{tmp}/file"], "is a file"),
    (["--study", "{tmp}/study.yaml", "--out", "{tmp}/o"], "--participant"),
    (["--study", "{tmp}/study.yaml", "--participant", "a/b", "--out", "{tmp}/o"], "--participant"),
    (["--port", "70000"], "--port"),
    (["--speed-max", "-1"], "--speed-max"),
    (["--speed-max", "5"], "--speed-max"),  # more than the joints deliver (0.3 rad/s)
])
def test_bad_teleop_command_lines_are_one_line_errors(tmp_path: Path, args: list[str], fragment: str) -> None:
    import subprocess

    (tmp_path / "bad.yaml").write_text("N: -3\nparticipants: x\n")
    (tmp_path / "file").write_text("x")
    short_study(tmp_path)
    argv = [a.replace("{tmp}", str(tmp_path)) for a in args]
    proc = subprocess.run([sys.executable, "-m", "igtbench.cli", "teleop", "--port", "0", *argv], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 2 and len(lines) == 1 and lines[0].startswith("error: ") and fragment in lines[0], proc.stderr


def test_beyond_loopback_the_page_and_the_websocket_need_the_printed_token(tmp_path: Path) -> None:
    import re
    import urllib.error
    import urllib.request

    from teleop_helpers import http_status
    from websockets.exceptions import InvalidStatus

    proc, port = start_teleop(["--host", "0.0.0.0"], tmp_path)
    try:
        token = re.search(r"\?token=([A-Za-z0-9_-]+)", proc.address_line).group(1)
        assert len(token) >= 20
        base = f"http://127.0.0.1:{port}"
        assert urllib.request.urlopen(f"{base}/?token={token}", timeout=10).status == 200
        with pytest.raises(urllib.error.HTTPError) as refused:
            urllib.request.urlopen(f"{base}/", timeout=10)
        assert refused.value.code == 403
        assert http_status(port, f"GET /?token={token} HTTP/1.1\r\nHost: evil.example:{port}\r\n\r\n") == 403
        with pytest.raises(InvalidStatus):
            with connect(f"ws://127.0.0.1:{port}/ws"):
                pass
        with connect(f"ws://127.0.0.1:{port}/ws?token={token}") as ws:
            assert json.loads(ws.recv())["role"] == "driver"
    finally:
        signal_until_it_ends(proc, signal.SIGINT)
    err = output(proc, "stderr")
    assert "token" in err and "Traceback" not in err, err


# --------------------------------------------------------------------------- the real browser


def browser():
    """Headless Chromium through chromedriver (Debian's packages); skip, or fail under
    IGTBENCH_REQUIRE_BROWSER=1, when they are missing."""
    if not (shutil.which(CHROMIUM) and shutil.which(CHROMEDRIVER)):
        reason = f"headless browser test needs {CHROMIUM} and {CHROMEDRIVER} (apt-get install chromium chromium-driver)"
        if os.environ.get("IGTBENCH_REQUIRE_BROWSER") == "1":
            pytest.fail(reason + "; IGTBENCH_REQUIRE_BROWSER=1 is set")
        pytest.skip(reason)
    from igtbench_browser import chromium_driver

    return chromium_driver(CHROMIUM, CHROMEDRIVER)


def hold_key(driver, key: str, seconds: float) -> None:
    from selenium.webdriver.common.action_chains import ActionChains

    ActionChains(driver).key_down(key).perform()
    time.sleep(seconds)
    ActionChains(driver).key_up(key).perform()


def text(driver, element_id: str) -> str:
    from selenium.webdriver.common.by import By

    return driver.find_element(By.ID, element_id).text


def wait_until(predicate, what: str, timeout_s: float = 30.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


def test_browser_drives_the_robot(tmp_path: Path) -> None:
    from selenium.webdriver.common.keys import Keys

    driver = browser()
    proc, port = start_teleop(["--out", str(tmp_path / "drive")], tmp_path)
    try:
        driver.get(f"http://127.0.0.1:{port}/")
        wait_until(lambda: text(driver, "role").startswith("You are driving"), "the page to drive")
        wait_until(lambda: text(driver, "q1") not in ("", "-"), "the joint readout")
        before = [text(driver, f"q{j}") for j in (1, 2, 3)], text(driver, "distance")
        hold_key(driver, Keys.ARROW_LEFT, 2.0)
        after = wait_until(lambda: ([text(driver, f"q{j}") for j in (1, 2, 3)], text(driver, "distance"))
                           if text(driver, "stick") == "0.00 0.00 0.00" else None, "the stick to be released")
        assert after[0] != before[0], (before, after)
        assert after[1] != before[1], (before, after)
        assert float(text(driver, "step-ms").split()[0]) > 0.0
        # Reset: back to the start pose, and the drive so far is recorded.
        driver.find_element("id", "reset").click()
        wait_until(lambda: [text(driver, f"q{j}") for j in (1, 2, 3)] == before[0], "the reset")
        wait_until(lambda: (tmp_path / "drive" / "drives" / "000" / "manifest.json").is_file(), "the recorded drive")
        shot = os.environ.get("IGTBENCH_SCREENSHOT")
        if shot:
            hold_key(driver, Keys.ARROW_LEFT, 1.5)
            time.sleep(0.5)
            driver.save_screenshot(shot)
    finally:
        driver.quit()
        signal_until_it_ends(proc, signal.SIGINT)


def test_browser_runs_a_study_trial(tmp_path: Path) -> None:
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    driver = browser()
    out = tmp_path / "st"
    proc, port = start_teleop(["--study", str(short_study(tmp_path, max_duration_s=2.0)), "--participant", "P07",
                               "--out", str(out)], tmp_path)
    try:
        driver.get(f"http://127.0.0.1:{port}/")
        wait_until(lambda: driver.find_element(By.ID, "intro").is_displayed(), "the start screen")
        assert "P07" in text(driver, "intro-id")
        driver.find_element(By.ID, "intro-ok").click()
        wait_until(lambda: text(driver, "controller") in ("A", "B"), "the controller label")
        assert text(driver, "controller") == "A"
        # The keypad's Enter starts the trial (WebDriver's ENTER key is the keypad's: code NumpadEnter).
        ActionChains(driver).send_keys(Keys.ENTER).perform()
        wait_until(lambda: not driver.find_element(By.ID, "start").is_displayed(), "the trial to start")
        hold_key(driver, Keys.ARROW_UP, 1.0)
        wait_until(lambda: "Time limit" in text(driver, "result") or "reached" in text(driver, "result"), "the trial's end")
        wait_until(lambda: (out / "trials.csv").is_file(), "trials.csv")
        trials = pd.read_csv(out / "trials.csv")
        assert len(trials) == 1 and trials.participant.tolist() == [0]
        stick = pd.read_csv(out / "trials" / "baseline_0000" / "stick.csv")
        assert stick.stick_x.max() == 1.0  # the key press reached the recorded stick trace
        wait_until(lambda: driver.find_element(By.ID, "next").is_enabled(), "the trial to be saved")
        ActionChains(driver).send_keys(Keys.RETURN).perform()  # the main Enter key: on to the next trial
        wait_until(lambda: text(driver, "trial") == "2 of 4" and driver.find_element(By.ID, "start").is_displayed(),
                   "the next trial")
        assert not [e for e in driver.get_log("browser") if e["source"] == "javascript"]  # no script errors
    finally:
        driver.quit()
        signal_until_it_ends(proc, signal.SIGINT)


def check_depth_and_framing(driver):
    """The known scene of the clinical scenario in the page's 3-D view (window.igtView), the
    robot hidden: the patient's colour where it lies on the table, the table's grey where
    nothing lies on it, the obstacles spanning most of the canvas. Returns a pixel probe."""
    def rgb_at(point, robot: bool = True) -> list[int]:
        return driver.execute_script(
            "const v = window.igtView; v.setVisible('robot', arguments[1]); v.setVisible('overlay', arguments[1]);"
            "v.setCamera({az: -2.2, el: 0.45}); v.frame(); v.render(); const p = v.project(arguments[0]);"
            "return v.pixel(p[0], p[1]);", point, robot)[:3]

    torso_top, table_top = [0.0, 0.0, 0.022], [-1.9, 0.0, -0.2]
    skin, grey = rgb_at(torso_top, robot=False), rgb_at(table_top, robot=False)
    assert skin[0] > skin[2] + 40 and skin[0] > 120, skin  # the patient's tan, not the table behind it
    assert max(grey) - min(grey) < 20 and 60 < grey[0] < 220, grey  # the table's grey
    width = driver.execute_script("return document.getElementById('scene').clientWidth")
    xs = [driver.execute_script("return window.igtView.project(arguments[0])[0]", p)
          for p in ([-2.1, 0.0, -0.2], [0.7, 0.0, -0.2])]
    assert abs(xs[1] - xs[0]) > 0.3 * width, (xs, width)  # the table spans a good part of the view
    return rgb_at


def test_a_replay_of_igtbench_view_is_drawn_by_the_same_view(tmp_path: Path) -> None:
    import subprocess

    driver = browser()
    run = [sys.executable, "-m", "igtbench.cli"]
    try:
        for args in (["movements", "--count", "1", "--seed", "4", "--out", "m.yaml"],
                     ["simulate", "--controller", "predictive", "--movements", "m.yaml", "--index", "0", "--out", "run"],
                     ["view", "run", "--out", "replay.html", "--max-frames", "20"]):
            proc = subprocess.run(run + args, cwd=tmp_path, capture_output=True, text=True, timeout=300)
            assert proc.returncode == 0, proc.stderr
        driver.get((tmp_path / "replay.html").as_uri())
        wait_until(lambda: driver.execute_script("return !!window.igtView"), "the replay's 3-D view")
        check_depth_and_framing(driver)
        driver.execute_script("window.igtShow(19)")
        assert "t = " in text(driver, "title") and "true minimum distance" in text(driver, "title")
        assert not [e for e in driver.get_log("browser") if e["source"] == "javascript"]
    finally:
        driver.quit()


def test_the_3d_view_has_depth_the_pair_on_top_and_frames_the_scene(tmp_path: Path) -> None:
    """three.js in headless Chromium (SwiftShader WebGL): the known scene at rest. Where the
    patient lies on the table, the patient's colour is seen (the table behind it is hidden); the
    table shows where nothing lies on it; the closest pair is drawn on top of everything."""
    driver = browser()
    proc, port = start_teleop([], tmp_path)
    try:
        driver.get(f"http://127.0.0.1:{port}/")
        wait_until(lambda: driver.execute_script("return !!window.igtView"), "the 3-D view")

        rgb_at = check_depth_and_framing(driver)
        torso_top = [0.0, 0.0, 0.022]
        pair = driver.execute_script("return window.igtLastPair")
        mid = [(a + b) / 2 for a, b in zip(*pair, strict=True)]  # between the detector and the patient
        red = rgb_at(mid, robot=True)
        assert red[0] > 150 and red[1] < 90 and red[2] < 90, red  # the pair's red, on top
        out = os.environ.get("IGTBENCH_VIEW_SCREENSHOT")
        if out:
            rgb_at(torso_top, robot=True)
            driver.save_screenshot(out)
        assert not [e for e in driver.get_log("browser") if e["source"] == "javascript"]
    finally:
        driver.quit()
        signal_until_it_ends(proc, signal.SIGINT)
