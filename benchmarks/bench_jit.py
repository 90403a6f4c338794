"""The step's linearisation built three ways, side by side in one run: CasADi's virtual machine,
tcc's build and gcc's (-O1), per controller and horizon on the C-arm's paper scene. Per build:
the compile time (a cold cache), the median evaluation on the same inputs (the builds called in
turn, so that the machine's load hits all alike), the ratio to the interpreted one, whether the
outputs are bit for bit the interpreted ones, and the steps a build needs to pay its compile back.

Run: nice .venv/bin/python benchmarks/bench_jit.py [--horizons 8,16,32] [--no-gcc] [--out FILE.md]

gcc's compile at N = 32 takes minutes (about 3 for the baseline); --no-gcc leaves it out.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

from igtbench.control import jit
from igtbench.control.qp import quiet_stdout
from igtbench.experiments.bench_screen import mpc
from igtbench.io import cpu_model, write_atomic
from igtbench.model.world import load_world
from igtbench.threads import one_blas_thread

one_blas_thread()  # as the CLI and its workers run
REPEATS = 9  # rounds of the interleaved timing
CALLS = 40  # evaluations per build and round


def _timed(fns: dict[str, ca.Function], inputs: list[np.ndarray]) -> dict[str, float]:
    """Median ms per evaluation of each function, the functions called in turn round by round."""
    times: dict[str, list[float]] = {k: [] for k in fns}
    for f in fns.values():
        f(*inputs)
    for r in range(REPEATS):
        order = list(fns) if r % 2 == 0 else list(reversed(fns))
        for k in order:
            t0 = time.perf_counter()
            for _ in range(CALLS):
                fns[k](*inputs)
            times[k].append(1e3 * (time.perf_counter() - t0) / CALLS)
    return {k: float(np.median(v)) for k, v in times.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--horizons", default="8,16,32")
    ap.add_argument("--no-gcc", action="store_true", help="leave gcc's build out (minutes at N = 32)")
    ap.add_argument("--out", type=Path, default=None, help="also write the table to this Markdown file")
    args = ap.parse_args()
    os.environ[jit.ENV_CACHE] = tempfile.mkdtemp(prefix="igtbench-bench-jit-")  # a cold cache
    world = load_world()
    rng = np.random.default_rng(0)
    rows = ["| controller | N | C source [MB] | build | compile [s] | evaluation [ms] | / interpreted | "
            "bit for bit | steps to pay back |", "|---|---|---|---|---|---|---|---|---|"]
    for name in ("baseline", "predictive"):
        for n in (int(v) for v in args.horizons.split(",")):
            with jit.forced("off"), quiet_stdout():
                f = mpc(world, name, N=n).core.linearisation.function
            source_mb = len(jit._source(f)) / 1e6
            builds: dict[str, ca.Function] = {"interpreted": f}
            compile_s: dict[str, float] = {}
            for tier in ("tcc", *(() if args.no_gcc else ("gcc",))):
                found = jit.find_tcc() if tier == "tcc" else jit.find_compiler()
                if found is None:
                    print(f"no {tier}: left out")
                    continue
                flags = jit.TCC_FLAGS if tier == "tcc" else jit.CFLAGS
                t0 = time.perf_counter()
                build = jit._Build(f.name(), jit._source(f), found, flags)
                build.compile_now()
                compile_s[tier] = time.perf_counter() - t0
                builds[tier] = ca.external(f.name(), str(build.library))
            inputs = [rng.normal(scale=0.1, size=f.size_in(i)) for i in range(f.n_in())]
            ms = _timed(builds, inputs)
            reference = [np.asarray(o) for o in f(*inputs)]
            for tier, g in builds.items():
                same = all(np.array_equal(np.asarray(a), b) for a, b in zip(g(*inputs), reference, strict=True))
                saved = ms["interpreted"] - ms[tier]
                payback = f"{compile_s[tier] / saved * 1e3:,.0f}" if tier in compile_s and saved > 0 else "-"
                compile_shown = f"{compile_s[tier]:.2f}" if tier in compile_s else "-"
                rows.append(f"| {name} | {n} | {source_mb:.1f} | {tier} | {compile_shown} | {ms[tier]:.3f} | "
                            f"{ms[tier] / ms['interpreted']:.2f} | {'yes' if same else 'NO'} | {payback} |")
            print("\n".join(rows[-len(builds):]), flush=True)
    table = "\n".join(rows) + "\n"
    print(f"\n{cpu_model()}, load {os.getloadavg()[0]:.1f}\n\n{table}")
    if args.out:
        write_atomic(args.out, f"# The linearisation's builds\n\n{cpu_model()}\n\n{table}")


if __name__ == "__main__":
    main()
