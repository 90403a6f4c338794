"""The control step on the 7-joint Panda beside the 3-joint C-arm, at N = 8, 16 and 32: the QP's
size (variables, rows), the step's median and its parts (distances, Alg. 1-3, QP assembly and
solve), and the Panda / C-arm ratio, measured side by side in one run.

Run: .venv/bin/python benchmarks/bench_robots.py [--count 2] [--seed 11] [--out results/bench/robots.md]
Each robot runs on its factorial scene and movements (the C-arm: the paper scene; the Panda: its
cabinet, self pairs constrained, with their future points for the predictive controller), both
controllers with the factorial's S and eps_ub = 0.025; the robots alternate movement by movement
so that the machine's noise hits both alike.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from igtbench.control.registry import load_params, make_controller
from igtbench.defaults import EXPERIMENTS_DIR
from igtbench.experiments.ablation import load_ablation_config
from igtbench.io import write_atomic
from igtbench.model.world import load_world
from igtbench.sim.movements import generate_movements
from igtbench.sim.simulator import simulate
from igtbench.threads import one_blas_thread

one_blas_thread()  # as the CLI and its workers run

ROBOTS = {"C-arm": EXPERIMENTS_DIR / "factorial.yaml", "Panda": EXPERIMENTS_DIR / "factorial_panda.yaml"}
PARTS = ("distances", "Alg. 1-3", "QP build", "QP solve")


def setting(config: Path) -> tuple:
    cfg, base = load_ablation_config(config)
    scene = next(iter(cfg.scenes.values()))
    world = load_world(base / scene.robot, base / scene.scenario)
    return world, cfg.movements.settings(), cfg.S


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--count", type=int, default=2)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--horizons", default="8,16,32")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    worlds = {name: setting(path) for name, path in ROBOTS.items()}
    lines = [f"# The control step on both robots ({args.count} movements, seed {args.seed}; medians over every step, ms)",
             "", "| N | controller | robot | variables | rows | step | " + " | ".join(PARTS) + " | Panda / C-arm |",
             "|---|---|---|---|---|---|" + "---|" * len(PARTS) + "---|"]
    for n in (int(v) for v in args.horizons.split(",")):
        for name in ("baseline", "predictive"):
            ctrls = {}
            for robot, (world, _, s) in worlds.items():
                ctrls[robot] = make_controller(name, world, load_params(None, name, N=n, S=s, eps_ub=0.025))
            steps: dict[str, list[np.ndarray]] = {r: [] for r in ctrls}
            parts: dict[str, list[np.ndarray]] = {r: [] for r in ctrls}
            sets = {r: generate_movements(args.count, args.seed, worlds[r][1]).movements for r in ctrls}
            for i in range(args.count):
                for robot, ctrl in ctrls.items():
                    tr = simulate(worlds[robot][0], ctrl, sets[robot][i])
                    steps[robot].append(tr.step_ms)
                    parts[robot].append(tr.timings_ms)
            med = {r: float(np.median(np.concatenate(steps[r]))) for r in ctrls}
            for robot, ctrl in ctrls.items():
                core = ctrl.core
                part = np.median(np.vstack(parts[robot]), axis=0)
                ratio = f"{med['Panda'] / med['C-arm']:.2f}" if robot == "Panda" else ""
                lines.append(f"| {n} | {name} | {robot} | {core.n_var} | {core.n_con} | {med[robot]:.2f} | "
                             + " | ".join(f"{p:.2f}" for p in part) + f" | {ratio} |")
            print(lines[-2], lines[-1], sep="\n", flush=True)
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        write_atomic(args.out, text)


if __name__ == "__main__":
    main()
