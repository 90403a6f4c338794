"""Orchestration cost, before against after, side by side in one run; and Dask throughput.

Each measure is taken alternately on two git revisions (``--before`` and ``--after``, default
HEAD, each checked out into a temporary worktree), so that both see the same machine load:

- ``quick``: the wall time of ``igtbench reproduce --quick`` (the pipeline at its smoke-run sizes);
- ``tune``: the wall time of a 5-call tune (predictive controller, 8 movements, one worker per core);
- ``marginal``: an evaluation's marginal wall time per simulated step on one worker, Fig. 5
  scoring on: ``evaluate --jobs 1`` at two sizes (``--small`` and ``--large`` movements, both
  controllers), so that start-up (imports, building the controllers) cancels; beside it the mean
  control step t_c of the large one, their ratio, and the marginal steps per second on that core;
- ``step``: the control step's median at N = 8, 16 and 32 for both controllers, on the paper
  scene with its calibrated movements (with ``--scene table``: the table-only scene and the
  default movements, which trees older than the paper scene have too), and a controller's reset
  (what every run pays before its first step).

``dask`` (after tree only, not a comparison): the marginal throughput in steps/s of the same two
evaluations on a Dask cluster on loopback (``dask scheduler`` and 1 or 2 ``dask worker``
processes, one thread each) beside the local process pool with 1 and 2 workers.

Run with ``.venv/bin/python benchmarks/bench_orchestration.py --before <rev>``; it prints medians
over ``--repeats`` and the after/before ratios, and writes them to ``--out`` as markdown.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
LAUNCH = "import sys; from igtbench.cli import main; sys.exit(main())"
STEPS_PER_RUN = 100  # a generated movement: 10 s at Ts = 0.1 s
MEASURES = ("quick", "tune", "marginal", "step", "dask")
# --scene table: the table-only scene (robot and scenario the same in both trees), so that a
# change of the default scene between the trees does not enter the comparison.
TABLE_FILES = ("configs/robot/carm_sid_max.yaml", "configs/scenario/table.yaml")
SCENES = {"default": (), "table": ("--robot", TABLE_FILES[0], "--scenario", TABLE_FILES[1])}
SCENE_ARGS: tuple[str, ...] = ()


def igtbench(tree: Path, *args: str) -> float:
    """Run the CLI of the package in ``tree`` (cwd = tree, so its configs are the defaults); wall seconds."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", LAUNCH, *args], cwd=tree, env=env, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def evaluation(tree: Path, out: Path, count: int, *runner: str) -> tuple[float, float]:
    """Wall seconds of ``evaluate --count count`` (both controllers) and its mean t_c [ms]."""
    shutil.rmtree(out, ignore_errors=True)
    wall = igtbench(tree, "evaluate", "--count", str(count), "--out", str(out), *SCENE_ARGS, *runner)
    return wall, float(pd.read_csv(out / "metrics.csv")["t_c_ms"].mean())


# The step measure, run inside a tree: only interfaces both trees have.
STEP_SCRIPT = """
import json, time
import numpy as np
from igtbench.control.qp import quiet_stdout
from igtbench.control.registry import load_params, make_controller
from igtbench.model.world import load_world
from igtbench.sim.movements import MovementSettings, generate_movements
from igtbench.sim.simulator import simulate
from igtbench.threads import one_blas_thread

one_blas_thread()  # as the CLI and its workers run
world = load_world(ROBOT, SCENARIO)
moves = generate_movements(2, 11, MovementSettings(**MOVEMENTS)).movements
out = {}
for n in (8, 16, 32):
    for name in ("baseline", "predictive"):
        ctrl = make_controller(name, world, load_params(None, name, N=n))
        with quiet_stdout():
            out[f"{name}: step, N = {n} [ms]"] = float(np.median(np.concatenate([simulate(world, ctrl, m).step_ms
                                                                                 for m in moves])))
            if n == 16:
                times = []
                for _ in range(20):
                    t0 = time.perf_counter()
                    ctrl.reset()
                    times.append(time.perf_counter() - t0)
                out[f"{name}: reset [ms]"] = 1e3 * float(np.median(times))
print(json.dumps(out))
"""


# The step measure's scenes: robot, scenario and movement settings.
STEP_SCENES = {
    "default": ("configs/robot/carm.yaml", "configs/scenario/paper.yaml",
                {"segments": 4, "segment_duration_s": 4.0, "speed_max_rad_s": 0.3}),
    "table": (*TABLE_FILES, {}),
}
STEP_SCENE = STEP_SCENES["default"]


def steps(tree: Path) -> dict[str, float]:
    """The step measure (:data:`STEP_SCRIPT`) in ``tree``, on :data:`STEP_SCENE`."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    robot, scenario, movements = STEP_SCENE
    script = f"ROBOT, SCENARIO, MOVEMENTS = {robot!r}, {scenario!r}, {movements!r}\n" + STEP_SCRIPT
    proc = subprocess.run([sys.executable, "-c", script], cwd=tree, env=env, check=True, capture_output=True,
                          text=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def marginal(tree: Path, scratch: Path, small: int, large: int, *runner: str) -> dict[str, float]:
    """Marginal wall per step between the two sizes, t_c, their ratio and steps/s."""
    wall_s, _ = evaluation(tree, scratch / "small", small, *runner)
    wall_l, t_c = evaluation(tree, scratch / "large", large, *runner)
    per_step_s = (wall_l - wall_s) / (2 * STEPS_PER_RUN * (large - small))
    return {"marginal wall per step [ms]": 1e3 * per_step_s, "t_c per step [ms]": t_c,
            "marginal wall / t_c": 1e3 * per_step_s / t_c, "steps/s": 1.0 / per_step_s}


def measure(tree: Path, scratch: Path, which: list[str], small: int, large: int) -> dict[str, float]:
    """One sample of each chosen side-by-side measure on ``tree``."""
    shutil.rmtree(scratch, ignore_errors=True)
    out: dict[str, float] = {}
    if "quick" in which:
        out["reproduce --quick [s]"] = igtbench(tree, "reproduce", "--out", str(scratch / "quick"), "--quick")
    if "tune" in which:
        out["tune, 5 calls [s]"] = igtbench(tree, "tune", "--controller", "predictive", "--calls", "5",
                                            "--initial-points", "3", "--count", "8", "--out", str(scratch / "tune"),
                                            *SCENE_ARGS)
    if "marginal" in which:
        m = marginal(tree, scratch, small, large, "--jobs", "1")
        out |= {f"evaluate: {k}" if k != "steps/s" else "evaluate: steps/s per core": v for k, v in m.items()}
    if "step" in which:
        out |= steps(tree)
    return out


def dask_cluster(tree: Path, workers: int, logs: Path) -> contextlib.AbstractContextManager[str]:
    """A loopback Dask cluster of ``workers`` single-threaded workers with the package of ``tree``
    on their path (:func:`igtbench.experiments.parallel.loopback_cluster`)."""
    from igtbench.experiments.parallel import loopback_cluster

    return loopback_cluster(workers, logs, tree, dict(os.environ, PYTHONPATH=str(tree)))


def dask_marginal(tree: Path, scratch: Path, small: int, large: int, workers: int) -> dict[str, float]:
    """:func:`marginal` on loopback Dask: a new cluster for each size, so that both evaluations
    build their controllers (a worker keeps them between tasks, and so between evaluations)."""
    walls, t_c = [], 0.0
    for i, count in enumerate((small, large)):
        with dask_cluster(tree, workers, scratch / "logs") as address:
            wall, t_c = evaluation(tree, scratch / f"dask{i}", count, "--executor", "dask", "--scheduler", address)
        walls.append(wall)
    per_step_s = (walls[1] - walls[0]) / (2 * STEPS_PER_RUN * (large - small))
    return {"marginal wall per step [ms]": 1e3 * per_step_s, "t_c per step [ms]": t_c,
            "marginal wall / t_c": 1e3 * per_step_s / t_c, "steps/s": 1.0 / per_step_s}


def dask_throughput(tree: Path, scratch: Path, small: int, large: int) -> list[tuple[str, dict[str, float]]]:
    """Marginal steps/s of the evaluation on the local pool and on loopback Dask, 1 and 2 workers."""
    rows = []
    for workers in (1, 2):
        rows.append((f"local pool, {workers} worker(s)", marginal(tree, scratch, small, large, "--jobs", str(workers))))
        rows.append((f"Dask on loopback, {workers} worker(s)", dask_marginal(tree, scratch, small, large, workers)))
        print(rows[-2:], flush=True)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", required=True, help="git revision to compare against")
    ap.add_argument("--after", default="HEAD", help="git revision to measure (default HEAD)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--measures", default=",".join(MEASURES), help=f"comma-separated, of {', '.join(MEASURES)}")
    ap.add_argument("--small", type=int, default=4, help="movements of the small evaluation (marginal, dask)")
    ap.add_argument("--large", type=int, default=12, help="movements of the large evaluation (marginal, dask)")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "bench" / "orchestration.md")
    ap.add_argument("--scene", choices=sorted(SCENES), default="default",
                    help="table: the table-only scene in both trees (for trees whose default scene differs)")
    args = ap.parse_args()
    global SCENE_ARGS, STEP_SCENE
    SCENE_ARGS, STEP_SCENE = SCENES[args.scene], STEP_SCENES[args.scene]
    which = [m.strip() for m in args.measures.split(",") if m.strip()]
    unknown = sorted(set(which) - set(MEASURES))
    if unknown:
        ap.error(f"--measures: unknown {', '.join(unknown)}")
    side = [m for m in which if m != "dask"]
    revs = {"before": args.before, "after": args.after}
    samples: dict[str, list[dict[str, float]]] = {"before": [], "after": []}
    order: list[str] = []
    dask_rows: list[tuple[str, dict[str, float]]] = []
    # The revisions as they are now: HEAD may move while the run goes on.
    short = {label: subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", rev], capture_output=True,
                                   text=True, check=True).stdout.strip() for label, rev in revs.items()}
    revs = {label: subprocess.run(["git", "-C", str(ROOT), "rev-parse", rev], capture_output=True, text=True,
                                  check=True).stdout.strip() for label, rev in revs.items()}
    with tempfile.TemporaryDirectory(prefix="igtbench-orch-") as tmp:
        trees = {"before": Path(tmp) / "before", "after": Path(tmp) / "after"}
        for label, tree in trees.items():
            subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), revs[label]],
                           check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            # One untimed evaluation (and pipeline) per tree first: a fresh worktree compiles its
            # numba kernels into its own __pycache__ (seconds) on its first run, which would land
            # in a timed one.
            for label, tree in trees.items():
                print(f"warm-up: {label}", flush=True)
                evaluation(tree, Path(tmp) / f"{label}-warm-up", 1)
                if "quick" in which:  # the pipeline's stages use kernels an evaluation does not
                    igtbench(tree, "reproduce", "--out", str(Path(tmp) / f"{label}-warm-up-quick"), "--quick")
            for r in range(args.repeats if side else 0):
                # ABBA order: whichever runs second in a pair is not always the same tree.
                for label in (("before", "after") if r % 2 == 0 else ("after", "before")):
                    samples[label].append(measure(trees[label], Path(tmp) / f"{label}-out", side, args.small,
                                                  args.large))
                    order.append(label)
                    print(f"repeat {r + 1}/{args.repeats} {label}: {samples[label][-1]}", flush=True)
            if "dask" in which:
                dask_rows = dask_throughput(trees["after"], Path(tmp) / "dask-out", args.small, args.large)
        finally:
            for tree in trees.values():
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], check=False)
    lines = [f"# Orchestration: {short['before']} (before) against {short['after']} (after)", "",
             f"`benchmarks/bench_orchestration.py --before {short['before']} --measures {','.join(which)} "
             f"--scene {args.scene}` on "
             f"{os.cpu_count()} cores; marginal: `evaluate --jobs 1`, {args.small} against {args.large} movements "
             f"(both controllers, {STEPS_PER_RUN} steps a run, Fig. 5 scoring on).", ""]
    if side:
        lines += [f"Medians over {args.repeats} repeats in ABBA order:", "",
                  "| measure | before | after | after / before |", "|---|---|---|---|"]
        for key in samples["before"][0]:
            b = statistics.median(s[key] for s in samples["before"])
            a = statistics.median(s[key] for s in samples["after"])
            lines.append(f"| {key} | {b:.3g} | {a:.3g} | {a / b:.2f} |")
        keys = list(samples["before"][0])
        lines += ["", "Every sample, in the order taken:", "", "| repeat | tree | " + " | ".join(keys) + " |",
                  "|---|---|" + "---|" * len(keys)]
        seen = {"before": 0, "after": 0}
        for i, label in enumerate(order):
            s = samples[label][seen[label]]
            seen[label] += 1
            lines.append(f"| {i // 2 + 1} | {label} | " + " | ".join(f"{s[k]:.3g}" for k in keys) + " |")
    if dask_rows:
        lines += ["", f"Throughput of the after tree ({short['after']}), marginal between the two sizes, one sample:", "",
                  "| runner | steps/s | marginal wall per step [ms] | t_c [ms] |", "|---|---|---|---|"]
        for name, m in dask_rows:
            lines.append(f"| {name} | {m['steps/s']:.0f} | {m['marginal wall per step [ms]']:.2f} | "
                         f"{m['t_c per step [ms]']:.2f} |")
    text = "\n".join(lines) + "\n"
    print(text)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)


if __name__ == "__main__":
    main()
