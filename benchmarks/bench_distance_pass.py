"""The compiled distance pass against its numpy forms, side by side in one run: the control step's
median and its distance part (the distance queries, self pairs included, plus Alg. 1-3) at
N = 8, 16 and 32, both controllers, on the C-arm and on the Panda.

Run: nice .venv/bin/python benchmarks/bench_distance_pass.py [--count 2] [--horizons 8,16,32]
     [--robots C-arm,Panda] [--out FILE.md]

The C-arm runs the paper scene and movements with the paper's parameters (as igtbench bench), the
Panda its factorial scene (the cabinet, self pairs constrained, with their future points for the
predictive controller) and movements with the factorial's S and eps_ub = 0.025 (as
benchmarks/bench_screen.py). One controller runs every movement twice, with the kernels and with
``IGTBENCH_NUMBA=0``, alternating which goes first, so that the machine's load hits both alike;
the two trajectories must agree bit for bit (the last column).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from typing import Any

import numpy as np
from bench_screen import robot_bench_arguments, scenes  # the benchmarks folder is on the path of its scripts

from igtbench.control.qp import quiet_stdout
from igtbench.experiments.bench_screen import mpc, numpy_forms
from igtbench.io import cpu_model, write_atomic
from igtbench.model import distance_kernels
from igtbench.sim.simulator import Trajectory, simulate
from igtbench.threads import one_blas_thread

one_blas_thread()  # as the CLI and its workers run

MODES = ("compiled", "numpy")


def run(world: Any, ctrl: Any, movement: Any, mode: str) -> Trajectory:
    """One closed loop with the kernels (``compiled``) or with their numpy forms."""
    if mode == "numpy":
        with numpy_forms():
            return simulate(world, ctrl, movement)
    return simulate(world, ctrl, movement)


def measure(world: Any, movements: list, name: str, n: int, overrides: dict[str, Any]) -> dict[str, Any]:
    """Both modes on every movement, interleaved: medians of the step and of its distance part."""
    ctrl = mpc(world, name, N=n, **overrides)
    runs: dict[str, list[Trajectory]] = {m: [] for m in MODES}
    with quiet_stdout():
        for k, movement in enumerate(movements):
            for mode in (MODES if k % 2 == 0 else MODES[::-1]):
                runs[mode].append(run(world, ctrl, movement, mode))
    out: dict[str, Any] = {}
    for mode, trajs in runs.items():
        step = np.concatenate([t.step_ms for t in trajs])
        part = np.concatenate([t.timings_ms[:, 0] + t.timings_ms[:, 1] for t in trajs])
        out[mode] = {"step": float(np.median(step)), "distances": float(np.median(part))}
    out["same"] = all(np.array_equal(a.q, b.q) and np.array_equal(a.u, b.u)
                      and np.array_equal(a.point_distances_m, b.point_distances_m)
                      for a, b in zip(runs["compiled"], runs["numpy"], strict=True))
    return out


def first_call_s() -> float:
    """Importing numba and loading (or compiling) the kernels in a fresh interpreter, seconds."""
    code = ("import time; t = time.perf_counter(); from igtbench.model import distance_kernels as k; "
            "k.compiled(); k.enabled(); print(time.perf_counter() - t)")
    return float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout)


def main() -> None:
    args = robot_bench_arguments(__doc__)
    if not distance_kernels.enabled():
        raise SystemExit("the kernels do not serve here (numba missing, IGTBENCH_NUMBA=0, or other products)")
    t0 = time.perf_counter()
    lines = [f"# The compiled distance pass against its numpy forms ({args.count} movements, seed {args.seed})", "",
             f"One run of `benchmarks/bench_distance_pass.py` on {cpu_model()}, shared with other work: medians "
             "over every step, ms; \"distances\" is the step's distance queries plus Alg. 1-3.", "",
             "| robot | N | controller | step, compiled | step, numpy | ratio | distances, compiled | "
             "distances, numpy | ratio | same trajectory |", "|---|---|---|---|---|---|---|---|---|---|"]
    for robot, (world, movements, overrides) in scenes(args.count, args.seed).items():
        if robot not in args.robots.split(","):
            continue
        for n in (int(v) for v in args.horizons.split(",")):
            for name in ("baseline", "predictive"):
                r = measure(world, movements, name, n, overrides)
                c, p = r["compiled"], r["numpy"]
                lines.append(f"| {robot} | {n} | {name} | {c['step']:.3f} | {p['step']:.3f} | "
                             f"{c['step'] / p['step']:.2f} | {c['distances']:.3f} | {p['distances']:.3f} | "
                             f"{c['distances'] / p['distances']:.2f} | {'yes' if r['same'] else 'NO'} |")
                print(lines[-1], flush=True)
    lines += ["", f"First call in a fresh process (import numba, load the cached kernels): {first_call_s():.2f} s. "
              f"Wall time of this run: {time.perf_counter() - t0:.0f} s; "
              f"IGTBENCH_NUMBA={os.environ.get('IGTBENCH_NUMBA', 'unset')}."]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        write_atomic(args.out, text)


if __name__ == "__main__":
    main()
