"""Orchestration cost, before against after, side by side in one run.

Three measures, each taken alternately on two git revisions (``--before`` and ``--after``, default
HEAD, each checked out into a temporary worktree), so that both see the same machine load:

- the wall time of ``igtbench reproduce --quick`` (the pipeline at its smoke-run sizes);
- the wall time of a 5-call tune (predictive controller, 8 movements, one worker per core);
- the evaluation's wall time per simulated step on one worker (``evaluate --count 8 --jobs 1``),
  against the control step's own time t_c: what the loop, the metrics and the process around the
  controller cost per step.

Run with ``.venv/bin/python benchmarks/bench_orchestration.py --before <rev>``; it prints medians
over ``--repeats`` and the after/before ratios, and writes them to ``--out`` as markdown.
"""

from __future__ import annotations

import argparse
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


def igtbench(tree: Path, *args: str) -> float:
    """Run the CLI of the package in ``tree`` (cwd = tree, so its configs are the defaults); wall seconds."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", LAUNCH, *args], cwd=tree, env=env, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def measure(tree: Path, scratch: Path) -> dict[str, float]:
    """One sample of each measure on ``tree``."""
    for sub in ("quick", "tune", "eval"):
        shutil.rmtree(scratch / sub, ignore_errors=True)
    out: dict[str, float] = {}
    out["reproduce --quick [s]"] = igtbench(tree, "reproduce", "--out", str(scratch / "quick"), "--quick")
    out["tune, 5 calls [s]"] = igtbench(tree, "tune", "--controller", "predictive", "--calls", "5",
                                        "--initial-points", "3", "--count", "8", "--out", str(scratch / "tune"))
    wall = igtbench(tree, "evaluate", "--count", "8", "--jobs", "1", "--out", str(scratch / "eval"))
    runs = pd.read_csv(scratch / "eval" / "metrics.csv")
    steps = 8 * 2 * 100  # 8 movements of 10 s at Ts = 0.1 s, two controllers
    out["evaluate: wall per step [ms]"] = 1e3 * wall / steps
    out["evaluate: t_c per step [ms]"] = float(runs["t_c_ms"].mean())
    out["evaluate: steps/s per core"] = steps / wall
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", required=True, help="git revision to compare against")
    ap.add_argument("--after", default="HEAD", help="git revision to measure (default HEAD)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "bench" / "orchestration.md")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="igtbench-orch-") as tmp:
        trees = {"before": Path(tmp) / "before", "after": Path(tmp) / "after"}
        revs = {"before": args.before, "after": args.after}
        for label, tree in trees.items():
            subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), revs[label]],
                           check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            samples: dict[str, list[dict[str, float]]] = {"before": [], "after": []}
            for r in range(args.repeats):
                # ABBA order: whichever runs second in a pair is not always the same tree.
                for label in (("before", "after") if r % 2 == 0 else ("after", "before")):
                    tree = trees[label]
                    samples[label].append(measure(tree, Path(tmp) / f"{label}-out"))
                    print(f"repeat {r + 1}/{args.repeats} {label}: {samples[label][-1]}", flush=True)
        finally:
            for tree in trees.values():
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], check=False)
    short = {label: subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", rev], capture_output=True,
                                   text=True).stdout.strip() for label, rev in revs.items()}
    lines = [f"# Orchestration: {short['before']} (before) against {short['after']} (after)", "",
             f"Medians over {args.repeats} repeats in ABBA order on {os.cpu_count()} cores "
             "(`benchmarks/bench_orchestration.py`).", "",
             "| measure | before | after | after / before |", "|---|---|---|---|"]
    for key in samples["before"][0]:
        b = statistics.median(s[key] for s in samples["before"])
        a = statistics.median(s[key] for s in samples["after"])
        lines.append(f"| {key} | {b:.3g} | {a:.3g} | {a / b:.2f} |")
    text = "\n".join(lines) + "\n"
    print(text)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)


if __name__ == "__main__":
    main()
