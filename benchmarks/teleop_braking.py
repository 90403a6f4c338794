"""Braking of ``igtbench teleop`` on release: time and angle to rest from full speed.

For both controllers (paper parameters, ``on_qp_failure: brake`` as live driving sets it) and
full stick in the 6 face and 8 corner directions of the stick cube at the largest allowed
``--speed-max``, from the scenario's start pose: 3 s of full stick, then released (the braking
override). Reports per run the joint speed at release, the time until every joint is at rest,
the largest joint angle and the detector's rotation after the release, and the true distance at
release and its minimum while braking. Writes results/teleop/braking.md.

Reproduce: ``.venv/bin/python benchmarks/teleop_braking.py`` (about half a minute).
"""

from __future__ import annotations

import itertools
import platform
from pathlib import Path

import numpy as np

from igtbench.control.registry import load_params, make_controller
from igtbench.model.world import load_world
from igtbench.teleop.app import live_params, speed_bound_rad_s
from igtbench.teleop.console import SolverConsole
from igtbench.teleop.session import Session

REPO = Path(__file__).resolve().parents[1]
DRIVE_S, REST_S = 3.0, 2.0


def rotation_deg(r_a: np.ndarray, r_b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip((np.trace(r_a.T @ r_b) - 1.0) / 2.0, -1.0, 1.0))))


def main() -> None:
    world = load_world()
    robot = world.robot
    speed = speed_bound_rad_s(robot, world.scenario.start_q)
    directions = [np.array(d, float) for d in itertools.product((-1, 0, 1), repeat=3)
                  if sum(map(abs, d)) in (1, 3)]
    rows = []
    with SolverConsole():
        for name in ("predictive", "baseline"):
            session = Session(world, make_controller(name, world, live_params(load_params(None, name))), speed)
            ts = session.ts_s
            for d in directions:
                session.reset()
                for _ in range(int(round(DRIVE_S / ts))):
                    session.step(d)
                k, q_rel, d_rel = session.steps, session.q.copy(), session.recorder.d_true[-1]
                u_rel = np.abs(session.u_last).max()
                for _ in range(int(round(REST_S / ts))):
                    session.step(np.zeros(3))
                u = np.array(session.recorder.rec["u"])[k:]
                moving = np.flatnonzero(np.abs(u).max(axis=1) > 0.0)
                t_rest = 0.0 if not len(moving) else (moving[-1] + 1) * ts
                rot = rotation_deg(robot.link_pose(q_rel, robot.ee_link)[:3, :3],
                                   robot.link_pose(session.q, robot.ee_link)[:3, :3])
                d_brake = min(min(session.recorder.d_true[k:]), min(session.recorder.rec["dint"][k:]))
                rows.append((name, d, u_rel, t_rest, float(np.abs(session.q - q_rel).max()), rot, d_rel, d_brake,
                             session.brake_refused))
    lines = [f"# Braking on release in igtbench teleop (--speed-max {speed:g} rad/s, the largest allowed; "
             f"{DRIVE_S:g} s of full stick, then released)", "",
             "| controller | stick | fastest joint at release [rad/s] | to rest [s] | largest joint angle [rad] | "
             "detector rotation [deg] | distance at release [cm] | smallest while braking [cm] | stops refused |",
             "|---|---|---|---|---|---|---|---|---|"]
    for name, d, u_rel, t_rest, ang, rot, d_rel, d_brake, refused in rows:
        lines.append(f"| {name} | {' '.join(f'{x:+.0f}' for x in d)} | {u_rel:.3f} | {t_rest:.1f} | {ang:.3f} | "
                     f"{rot:.1f} | {100 * d_rel:.2f} | {100 * d_brake:.2f} | {refused} |")
    worst = max(rows, key=lambda r: r[3])
    lines += ["", f"Longest: {worst[3]:.1f} s to rest ({worst[0]}, stick {' '.join(f'{x:+.0f}' for x in worst[1])}); "
              f"largest joint angle after a release {max(r[4] for r in rows):.3f} rad.",
              "A stop refused: its stopping path would have come closer than allowed, and the controller kept the "
              "robot for that sample.", "",
              f"Machine: {platform.machine()}, {platform.system()}, Python {platform.python_version()}.", "",
              "Reproduce: `.venv/bin/python benchmarks/teleop_braking.py`."]
    out = REPO / "results" / "teleop" / "braking.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
