"""Braking of ``igtbench teleop`` on release: time, angle, jerk and closest approach, swept over
release states.

Three sweeps, both controllers (paper parameters, ``on_qp_failure: brake`` as live driving sets
it), at the largest allowed ``--speed-max``:

1. **joint states**: the braking override alone (``brake_plan``) from every state of one joint
   on a grid of speed x acceleration within the limits from which a stop within the limits
   exists (accelerating ones included): the longest time and angle to rest, the largest jerk
   and acceleration over the limits;
2. **releases**: full stick in the 6 face and 8 corner directions of the stick cube from the
   clinical scene's start pose, released after 1, 2, ..., 30 samples (0.1 to 3 s: still
   accelerating, and at speed): time to rest, largest joint angle, detector rotation, and the jerk and acceleration
   of every sample from the release on (the switch included), over the limits;
3. **near contact**: the table scene (``carm_sid_max.yaml``, ``table.yaml``), full stick in the
   26 directions of the cube for up to 15 s, released at the first sample within 2.5 (d_min), 2,
   1.5, 1 and 0.75 cm of the table (for the directions that get there): the true distance at
   release and its minimum while braking.

Writes results/teleop/braking.md. Reproduce: ``.venv/bin/python benchmarks/teleop_braking.py``
(a few minutes on 2 cores; ``--quick``: fewer releases, for a check of the script).
"""

from __future__ import annotations

import argparse
import itertools
import platform
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from igtbench.control.registry import load_params, make_controller
from igtbench.defaults import CONFIG_DIR, NEAR_OBSTACLE_M
from igtbench.model.world import load_world
from igtbench.teleop.app import live_params, speed_bound_rad_s
from igtbench.teleop.brake import brake_plan, stop_within_limits_exists, time_to_rest
from igtbench.teleop.console import SolverConsole
from igtbench.teleop.session import Session
from igtbench.threads import one_blas_thread

one_blas_thread()  # as the CLI and its workers run

REPO = Path(__file__).resolve().parents[1]
REST_S = 2.0
NEAR_M = (NEAR_OBSTACLE_M, 0.02, 0.015, 0.01, 0.0075)  # near contact: released at the first sample below each
CONTROLLERS = ("predictive", "baseline")


def rotation_deg(r_a: np.ndarray, r_b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip((np.trace(r_a.T @ r_b) - 1.0) / 2.0, -1.0, 1.0))))


def joint_state_sweep(limits, ts: float, n: int = 121) -> dict[str, float]:
    """Sweep 1 over joint 0's limits (the shipped robot's joints share them)."""
    v, am, jm = float(limits.v_max[0]), float(limits.a_max[0]), float(limits.j_max[0])
    worst = {"states": 0, "time_s": 0.0, "angle_rad": 0.0, "jerk_ratio": 0.0, "acc_ratio": 0.0, "speed_ratio": 0.0}
    for u in np.linspace(0.0, v, n):
        for a in np.linspace(-am, am, n):
            if not stop_within_limits_exists(u, a, jm * ts, am, v, ts):
                continue  # no stop within the limits exists from here
            u_prev = u - ts * a
            plan = brake_plan(np.array([u, 0.0, 0.0]), np.array([u_prev, 0.0, 0.0]), limits, ts)
            seq = np.concatenate([[u_prev, u], plan[:, 0]])
            acc = np.diff(seq) / ts
            worst["states"] += 1
            worst["time_s"] = max(worst["time_s"], time_to_rest(plan, ts))
            worst["angle_rad"] = max(worst["angle_rad"], float(ts * np.abs(plan[:, 0]).sum()))
            worst["jerk_ratio"] = max(worst["jerk_ratio"], float(np.abs(np.diff(acc)).max() / ts / jm))
            worst["acc_ratio"] = max(worst["acc_ratio"], float(np.abs(acc[1:]).max() / am))
            worst["speed_ratio"] = max(worst["speed_ratio"], float(np.abs(plan[:, 0]).max() / v))
    return worst


@dataclass
class Release:
    controller: str
    stick: np.ndarray
    k: int  # samples of full stick before the release
    u_release: float  # fastest joint's speed at release
    t_rest_s: float
    angle_rad: float
    rotation_deg: float
    jerk_ratio: float  # largest |jerk| / j_max from the release sample on (the switch included)
    acc_ratio: float
    d_release_m: float
    d_brake_m: float  # smallest true distance from the release to rest (samples and intervals)
    refused: int
    clean: bool  # every joint's state at release admits a stop within the limits (stop_within_limits_exists)


def release(session: Session, stick: np.ndarray, k: int, until_m: float | None = None,
            max_steps: int = 150) -> Release | None:
    """Drive ``stick`` for ``k`` samples (or, with ``until_m``, until the distance is below it,
    at most ``max_steps``), then release for REST_S."""
    robot, lim, ts = session.world.robot, session.world.robot.limits, session.ts_s
    session.reset()
    for _ in range(max_steps if until_m is not None else k):
        session.step(stick)
        if until_m is not None and session.recorder.d_true[-1] < until_m:
            break
    if until_m is not None and session.recorder.d_true[-1] >= until_m:
        return None
    k = session.steps
    q_rel, d_rel, refused = session.q.copy(), session.recorder.d_true[-1], session.brake_refused
    for _ in range(int(round(REST_S / ts))):
        session.step(np.zeros(3))
    u = np.vstack([np.zeros((2, robot.n_joints)), np.array(session.recorder.rec["u"])])  # two samples of rest first
    after = u[k + 2:]
    moving = np.flatnonzero(np.abs(after).max(axis=1) > 0.0)
    acc = np.diff(u, axis=0) / ts  # acc[i]: from u[i] to u[i + 1]
    jerk = np.diff(acc, axis=0) / ts  # jerk[i]: from acc[i] to acc[i + 1]
    rel_acc, rel_jerk = acc[k + 1:], jerk[k:]  # the release sample's on
    rot = rotation_deg(robot.link_pose(q_rel, robot.ee_link)[:3, :3], robot.link_pose(session.q, robot.ee_link)[:3, :3])
    d_brake = min(min(session.recorder.d_true[k:]), min(session.recorder.rec["dint"][k:]))
    a_rel = (u[k + 1] - u[k]) / ts
    clean = all(stop_within_limits_exists(u[k + 1, j], a_rel[j], lim.j_max[j] * ts, lim.a_max[j], lim.v_max[j], ts)
                for j in range(robot.n_joints))
    return Release(session.controller.name, stick, k, float(np.abs(u[k + 1]).max()),
                   0.0 if not len(moving) else float((moving[-1] + 1) * ts), float(np.abs(session.q - q_rel).max()),
                   rot, float((np.abs(rel_jerk) / lim.j_max).max()), float((np.abs(rel_acc) / lim.a_max).max()),
                   float(d_rel), float(d_brake), session.brake_refused - refused, clean)


def sessions(world, speed: float) -> dict[str, Session]:
    return {name: Session(world, make_controller(name, world, live_params(load_params(None, name))), speed)
            for name in CONTROLLERS}


def fmt(d: np.ndarray) -> str:
    return " ".join(f"{x:+.0f}" for x in d)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true", help="releases after 1, 10, 20 and 30 samples only")
    args = parser.parse_args()
    started = time.time()
    lines: list[str] = []
    with SolverConsole():
        world = load_world()
        robot, ts = world.robot, 0.1
        speed = speed_bound_rad_s(robot, world.scenario.start_q)
        states = joint_state_sweep(robot.limits, ts)
        faces_corners = [np.array(d, float) for d in itertools.product((-1, 0, 1), repeat=3) if sum(map(abs, d)) in (1, 3)]
        ks = [1, 10, 20, 30] if args.quick else list(range(1, 31))
        by_ctrl = sessions(world, speed)
        releases = [release(by_ctrl[c], d, k) for c in CONTROLLERS for d in faces_corners for k in ks]
        table_world = load_world(CONFIG_DIR / "robot" / "carm_sid_max.yaml", CONFIG_DIR / "scenario" / "table.yaml")
        table_speed = speed_bound_rad_s(table_world.robot, table_world.scenario.start_q)
        all_dirs = [np.array(d, float) for d in itertools.product((-1, 0, 1), repeat=3) if any(d)]
        by_ctrl_t = sessions(table_world, table_speed)
        near = [r for c in CONTROLLERS for d in all_dirs for until in NEAR_M
                if (r := release(by_ctrl_t[c], d, 0, until_m=until)) is not None]
    rel = [r for r in releases if r is not None]
    lines += [f"# Braking on release in igtbench teleop (--speed-max {speed:g} rad/s, the largest allowed)", "",
              "## 1. The braking override from every joint state",
              "",
              f"Joint 0's limits (v_max {robot.limits.v_max[0]:g} rad/s, a_max {robot.limits.a_max[0]:g} rad/s^2, "
              f"j_max {robot.limits.j_max[0]:g} rad/s^3, Ts {ts:g} s), a {121} x {121} grid of speed x acceleration, "
              f"the {states['states']} states from which a stop within the limits exists:", "",
              f"- longest time to rest **{states['time_s']:.1f} s**, largest angle **{states['angle_rad']:.3f} rad**;",
              f"- largest jerk {states['jerk_ratio']:.3f} x j_max, acceleration {states['acc_ratio']:.3f} x a_max, "
              f"speed {states['speed_ratio']:.3f} x v_max.", "",
              f"## 2. Releases: {len(rel)} (2 controllers x {len(faces_corners)} stick directions x releases after "
              f"{', '.join(map(str, ks)) if args.quick else '1 ... 30'} samples (0.1 ... 3 s) of full stick)", "",
              "Per controller and direction, the worst over the releases.", "",
              "| controller | stick | to rest [s] | largest joint angle [rad] | detector rotation [deg] | "
              "jerk / j_max | acceleration / a_max | stops refused |", "|---|---|---|---|---|---|---|---|"]
    for c in CONTROLLERS:
        for d in faces_corners:
            group = [r for r in rel if r.controller == c and np.array_equal(r.stick, d)]
            lines.append(f"| {c} | {fmt(d)} | {max(r.t_rest_s for r in group):.1f} | "
                         f"{max(r.angle_rad for r in group):.3f} | {max(r.rotation_deg for r in group):.1f} | "
                         f"{max(r.jerk_ratio for r in group):.3f} | {max(r.acc_ratio for r in group):.3f} | "
                         f"{sum(r.refused for r in group)} |")
    worst_t, worst_a = max(rel, key=lambda r: r.t_rest_s), max(rel, key=lambda r: r.angle_rad)
    lines += ["", f"Over all {len(rel)} releases: at rest after at most **{worst_t.t_rest_s:.1f} s** ({worst_t.controller}, "
              f"stick {fmt(worst_t.stick)}, released after {worst_t.k} samples), a joint angle of at most "
              f"**{worst_a.angle_rad:.3f} rad** ({worst_a.controller}, stick {fmt(worst_a.stick)}, after {worst_a.k}), "
              f"a detector rotation of at most {max(r.rotation_deg for r in rel):.1f} deg; acceleration at most "
              f"{max(r.acc_ratio for r in rel):.3f} x a_max; {sum(r.refused for r in rel)} stops refused. Jerk (the release "
              f"sample included): at most **{max(r.jerk_ratio for r in rel if r.clean):.3f} x j_max** in the "
              f"{sum(r.clean for r in rel)} releases from a state that admits a stop within the limits; the "
              f"{sum(not r.clean for r in rel)} others (a joint the controller was already braking so hard that it "
              f"would pass zero) land that joint at rest at once, up to "
              f"{max((r.jerk_ratio for r in rel if not r.clean), default=0.0):.3f} x j_max in that sample.", "",
              f"## 3. Near contact: the table scene, releases within "
              f"{', '.join(f'{100 * m:g}' for m in NEAR_M)} cm", "",
              "| controller | stick | released within [cm] | distance at release [cm] | smallest while braking [cm] | "
              "closer by [mm] | stops refused |", "|---|---|---|---|---|---|---|"]
    for r in sorted(near, key=lambda r: (r.controller, r.d_release_m)):
        until = f"{100 * min(m for m in NEAR_M if m > r.d_release_m):g}"
        lines.append(f"| {r.controller} | {fmt(r.stick)} | {until} | {100 * r.d_release_m:.2f} | {100 * r.d_brake_m:.2f} | "
                     f"{1000 * max(0.0, r.d_release_m - r.d_brake_m):.2f} | {r.refused} |")
    closer = max(near, key=lambda r: r.d_release_m - r.d_brake_m)
    ratio = max(near, key=lambda r: (r.d_release_m - r.d_brake_m) / r.d_release_m)
    lines += ["", f"{len(near)} releases near contact; the most a stop came closer than at release: "
              f"**{1000 * (closer.d_release_m - closer.d_brake_m):.2f} mm** ({closer.controller}, stick {fmt(closer.stick)}, "
              f"from {100 * closer.d_release_m:.2f} to {100 * closer.d_brake_m:.2f} cm); as a share of the distance at "
              f"release at most **{100 * (ratio.d_release_m - ratio.d_brake_m) / ratio.d_release_m:.1f} %** "
              f"({100 * ratio.d_release_m:.2f} to {100 * ratio.d_brake_m:.2f} cm); no stop touched "
              f"(smallest {100 * min(r.d_brake_m for r in near):.2f} cm).", "",
              "A stop refused: its stopping path would have come closer than allowed, and the controller kept the "
              "robot for that sample.", "",
              f"Machine: {platform.machine()}, {platform.system()}, Python {platform.python_version()}; "
              f"{time.time() - started:.0f} s.", "",
              "Reproduce: `.venv/bin/python benchmarks/teleop_braking.py`."]
    out = REPO / "results" / "teleop" / "braking.md"
    if not args.quick:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
