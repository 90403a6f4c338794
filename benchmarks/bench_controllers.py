"""Median controller step time of both controllers at N = 16 on a fixed movement set, on the
benchmark's scene (``igtbench bench``'s: the paper scene and its movements, or ``--scene table``).

Run: .venv/bin/python benchmarks/bench_controllers.py [--count 5] [--seed 11]
Both controllers run side by side (alternating movements) so machine noise hits both alike.
"""

from __future__ import annotations

import argparse

import numpy as np

from igtbench.control.registry import load_params, make_controller
from igtbench.experiments.bench_scenes import BENCH_SCENES, bench_scene
from igtbench.model.world import load_world
from igtbench.sim.movements import generate_movements
from igtbench.sim.simulator import simulate
from igtbench.threads import one_blas_thread

one_blas_thread()  # as the CLI and its workers run

PARTS = ("distances", "Alg. 1-3", "QP build", "QP solve")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--count", type=int, default=5)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--scene", choices=BENCH_SCENES, default="paper")
    args = ap.parse_args()
    where = bench_scene(args.scene)
    world = load_world(where.robot, where.scenario)
    mset = generate_movements(args.count, args.seed, where.movements)
    ctrls = {name: make_controller(name, world, load_params(None, name)) for name in ("baseline", "predictive")}
    steps: dict[str, list[np.ndarray]] = {n: [] for n in ctrls}
    parts: dict[str, list[np.ndarray]] = {n: [] for n in ctrls}
    for m in mset.movements:
        for name, c in ctrls.items():
            tr = simulate(world, c, m)
            steps[name].append(tr.step_ms)
            parts[name].append(tr.timings_ms)
    print(f"controller step time, N = 16, {args.count} movements (seed {args.seed}), ms")
    print(f"{'controller':<11} {'median':>7} {'p95':>7} {'p99':>7} " + " ".join(f"{p:>10}" for p in PARTS))
    med = {}
    for name in ctrls:
        s = np.concatenate(steps[name])
        p = np.median(np.vstack(parts[name]), axis=0)
        med[name] = np.median(s)
        print(f"{name:<11} {med[name]:7.3f} {np.percentile(s, 95):7.3f} {np.percentile(s, 99):7.3f} "
              + " ".join(f"{v:10.3f}" for v in p))
    print(f"ratio baseline / predictive (median): {med['baseline'] / med['predictive']:.2f}")


if __name__ == "__main__":
    main()
