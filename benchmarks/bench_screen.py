"""Before against after, in one run: qpOASES on the full QP against quadprog on the screened QP
(igtbench.experiments.bench_screen), on the C-arm's paper scene and on the Panda, at N = 8, 16, 32.

Run: nice .venv/bin/python benchmarks/bench_screen.py [--count 2] [--horizons 8,16,32]
     [--robots C-arm,Panda] [--out results/bench/screen.md]

The C-arm runs the paper scene and movements with the paper's parameters (as igtbench bench);
the Panda its factorial scene (the cabinet, self pairs constrained) and movements with the
factorial's S and eps_ub = 0.025 (``igtbench bench --scene panda``). The QP table uses the QPs of
the first movement's first 50 steps.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from igtbench.experiments.bench import _truncate
from igtbench.experiments.bench_scenes import bench_scene, panda_scene
from igtbench.experiments.bench_screen import AFTER, BEFORE, screen_bench, screen_tables
from igtbench.io import cpu_model, write_atomic
from igtbench.model.world import load_world
from igtbench.sim.movements import generate_movements
from igtbench.threads import one_blas_thread

one_blas_thread()  # as the CLI and its workers run


def scenes(count: int, seed: int) -> dict[str, tuple[Any, list, dict[str, Any]]]:
    """Per robot: the world, its movements and the MPC parameter overrides (the bench's scenes)."""
    out = {}
    for label, where in (("C-arm", bench_scene("paper")), ("Panda", panda_scene())):
        out[label] = (load_world(where.robot, where.scenario),
                      generate_movements(count, seed, where.movements).movements, where.params)
    return out


def robot_bench_arguments(description: str | None) -> argparse.Namespace:
    """The options of the benchmarks that run both robots at several horizons (this one and
    bench_distance_pass.py)."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--count", type=int, default=2)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--horizons", default="8,16,32")
    ap.add_argument("--robots", default="C-arm,Panda")
    ap.add_argument("--out", type=Path, default=None)
    return ap.parse_args()


def main() -> None:
    args = robot_bench_arguments(__doc__)
    horizons = tuple(int(v) for v in args.horizons.split(","))
    parts = [f"# Before ({BEFORE}, full QP, hot start) against after ({AFTER}, screened QP, cold start)\n",
             f"One run of `benchmarks/bench_screen.py --count {args.count} --horizons {args.horizons} --robots "
             f"{args.robots}` on {cpu_model()}, 2 cores shared with other work ({args.count} movements, seed "
             f"{args.seed}); medians, ms; both solvers on the same movements, interleaved.\n"]
    for robot, (world, movements, overrides) in scenes(args.count, args.seed).items():
        if robot not in args.robots.split(","):
            continue
        print(f"{robot} ...", flush=True)
        res = screen_bench(world, movements, horizons, _truncate(movements[0], 50), **overrides)
        qp, step = screen_tables(res)
        parts += [f"## {robot}\n", "QP rows and the solve per solver on recorded QPs (the dense solvers' time "
                  "includes the screen and the guard):\n", qp.markdown(), "Control step (closed loop):\n", step.markdown()]
        print("\n".join(parts[-4:]), flush=True)
    text = "\n".join(parts)
    print(text)
    if args.out:
        write_atomic(args.out, text)


if __name__ == "__main__":
    main()
