"""Latency of one live step of ``igtbench teleop`` as the page sees it, and the screenshot of docs/teleop.md.

Starts the server on a free loopback port, opens the page in headless Chromium (Debian's
chromium and chromedriver), drives for a minute with scripted key presses and reads the page's
own measurements (``window.igtLatency``): for every changed command, the round trip from
sending it to the arrival of the first state that applied it; the part of it the command waited
on the server for the next tick (up to Ts = 100 ms, by design); and the server's work in that
tick (controller step, distances, state message). Writes results/teleop/latency.md and
docs/teleop.png.

    .venv/bin/python benchmarks/teleop_latency.py [--seconds 60]
"""

from __future__ import annotations

import argparse
import platform
import signal
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "tests"))

from helpers import signal_until_it_ends  # noqa: E402
from igtbench_browser import chromium_driver  # noqa: E402
from teleop_helpers import start_teleop  # noqa: E402

from igtbench.threads import one_blas_thread  # noqa: E402

one_blas_thread()  # as the CLI and its workers run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    args = ap.parse_args()
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.keys import Keys

    proc, port = start_teleop([], REPO)
    driver = chromium_driver()
    try:
        driver.get(f"http://127.0.0.1:{port}/")
        time.sleep(2.0)
        keys = [Keys.ARROW_LEFT, Keys.ARROW_UP, Keys.ARROW_RIGHT, "a", Keys.ARROW_DOWN, "d"]
        rng = np.random.default_rng(0)
        end = time.monotonic() + args.seconds
        i = 0
        while time.monotonic() < end:
            key = keys[i % len(keys)]
            ActionChains(driver).key_down(key).perform()
            time.sleep(rng.uniform(0.3, 1.2))
            ActionChains(driver).key_up(key).perform()
            time.sleep(rng.uniform(0.05, 0.4))
            i += 1
        samples = driver.execute_script("return window.igtLatency;")
        ActionChains(driver).key_down(Keys.ARROW_LEFT).perform()
        time.sleep(1.2)
        ActionChains(driver).key_up(Keys.ARROW_LEFT).perform()
        time.sleep(0.3)
        (REPO / "docs").mkdir(exist_ok=True)
        driver.save_screenshot(str(REPO / "docs" / "teleop.png"))
    finally:
        driver.quit()
        signal_until_it_ends(proc, signal.SIGINT)
    rtt = np.array([s["rtt_ms"] for s in samples])
    wait = np.array([s["wait_ms"] for s in samples])
    work = np.array([s["server_ms"] for s in samples])
    rows = [("round trip: command sent -> state that applied it arrives", rtt),
            ("  of which waiting on the server for the next tick (0..Ts by design)", wait),
            ("round trip without that wait (network, tick work, page)", rtt - wait),
            ("server work in the tick (controller step, distances, message)", work)]
    lines = [f"# Live step latency of igtbench teleop (predictive controller, {len(rtt)} changed commands, "
             f"{args.seconds:.0f} s of scripted driving in headless Chromium)", "",
             "| what | median [ms] | p95 [ms] |", "|---|---|---|"]
    lines += [f"| {name} | {np.median(v):.1f} | {np.percentile(v, 95):.1f} |" for name, v in rows]
    lines += ["", f"Machine: {platform.processor() or platform.machine()}, {platform.system()}, Python "
              f"{platform.python_version()}; loopback; Ts = 100 ms.", "",
              "Reproduce: `.venv/bin/python benchmarks/teleop_latency.py` (needs /usr/bin/chromium and "
              "/usr/bin/chromedriver)."]
    out = REPO / "results" / "teleop" / "latency.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
