"""The tables of ``make safety`` (results/safety/): Table II for both objectives, both tuned pairs
out of sample, the paper-tuned against the safety-tuned controller on the same held-out runs,
a tuned pair held out on other families (``oos_<objective>_<family>/``), and the scenes and
seeds of every stage.

Run as ``python -m igtbench.experiments.safety_report DIR`` on a folder holding
``tune_<controller>_<objective>/`` and ``oos_<objective>/``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import pandas as pd

from igtbench.config import ConfigError
from igtbench.experiments.stats import BREACH_TOL_M, binary_difference, rate_text
from igtbench.io import write_atomic
from igtbench.report.tables import Table, number

CONTROLLERS = ("baseline", "predictive")
OBJECTIVES = ("paper", "safe")


def _manifest(folder: Path) -> dict[str, Any]:
    path = folder / "manifest.json"
    if not path.is_file():
        raise ConfigError(f"{path}: file not found (run make safety first)")
    data = json.loads(path.read_text(encoding="utf-8"))
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: not a manifest")
    return data


def table_ii(root: Path) -> Table:
    """Per controller and objective: the best call's parameters, its Table I cost, and (safe) its
    events with their interval and bound, and how many calls met the bound."""
    table = Table(["controller", "objective", "N", "S", "eps_ub [m]", "Table I cost", "tuning runs per call",
                   "events of the best call [95 % CI]", "one-sided bound", "calls meeting the bound"],
                  title="Table II, both objectives (N = 16; the best call of each tune)")
    for c in CONTROLLERS:
        for o in OBJECTIVES:
            folder = root / f"tune_{c}_{o}"
            hist = pd.read_csv(folder / "history.csv")
            best = hist.loc[hist.cost.idxmin()]
            if o == "safe":
                runs, events = int(best.runs), int(best.events)
                cells = [str(runs), rate_text(events, runs), f"{100 * best.event_ucb:.1f} %"
                         + ("" if bool(best.feasible) else " (missed)"),
                         f"{int(hist.feasible.astype(bool).sum())} of {len(hist)}"]
                cost = float(best.table_i_cost)
            else:
                runs = _manifest(folder)["config"]["count"]
                cells = [str(runs), f"collisions {rate_text(int(best.collisions), runs)}", "", ""]
                cost = float(best.cost)
            table.add(c, o, int(best.N), f"{best.S:.3g}", f"{best.eps_ub:.3g}", f"{cost:.4f}", *cells)
    return table


def _metrics(root: Path, objective: str) -> pd.DataFrame:
    return _held_out_runs(root / f"oos_{objective}")


def _held_out_runs(folder: Path) -> pd.DataFrame:
    frame = pd.read_csv(folder / "metrics.csv")
    frame["collided"] = frame.collided.astype(str).str.lower().isin(["true", "1"])
    frame["breach"] = frame.collided | (frame.min_distance_m < frame.d_lb_m - BREACH_TOL_M)
    return frame


def out_of_sample(root: Path) -> Table:
    """Per tuned pair and controller: collisions, breaches (collision or margin breach), depth."""
    table = Table(["pair tuned with", "controller", "eps_ub [m]", "collisions [95 % CI]",
                   "collision or breach [95 % CI]", "depth median / max [mm]", "clearance mean [mm]"],
                  title="Out of sample: both tuned pairs on the same held-out scenes and movements")
    for o in OBJECTIVES:
        m = _metrics(root, o)
        for c in CONTROLLERS:
            g = m[m.controller == c]
            hit = g[g.collided]
            depth = f"{1e3 * hit.collision_depth_m.median():.1f} / {1e3 * hit.collision_depth_m.max():.1f}" if len(hit) else "-"
            table.add(o, c, f"{g.d_lb_m.iloc[0]:.3g}", rate_text(int(g.collided.sum()), len(g)),
                      rate_text(int(g.breach.sum()), len(g)), depth, f"{1e3 * g.clearance_m.mean():.1f}")
    return table


def other_families(root: Path) -> Table | None:
    """Each ``oos_<objective>_<family>/`` folder: a tuned pair held out on another family's scenes,
    per controller, with the exact McNemar test of the pair on the same runs (None without one)."""
    folders = sorted(f for f in root.glob("oos_*_*") if (f / "metrics.csv").is_file())
    if not folders:
        return None
    table = Table(["folder", "pair tuned with", "family", "controller", "eps_ub [m]", "QP-failure policy",
                   "collisions [95 % CI]",
                   "collision or breach [95 % CI]", "depth median / max [mm]",
                   "McNemar, predictive vs baseline: collisions; collision or breach"],
                  title="Out of sample on other families: a tuned pair on another family's held-out scenes")
    for folder in folders:
        objective, family = folder.name.removeprefix("oos_").split("_", 1)
        m = _held_out_runs(folder)
        params = _manifest(folder)["config"]["evaluation"]["params"]
        pair = m[m.controller == "predictive"].merge(m[m.controller == "baseline"], on=["scene", "movement"],
                                                     suffixes=("", "_ref"))
        tests = []
        for e in ("collided", "breach"):
            b = binary_difference(pair[e].to_numpy(bool), pair[f"{e}_ref"].to_numpy(bool))
            tests.append(f"{int(b['better'])} : {int(b['worse'])}, p {number(b['p_value'])}")
        for c in CONTROLLERS:
            g = m[m.controller == c]
            hit = g[g.collided]
            depth = f"{1e3 * hit.collision_depth_m.median():.1f} / {1e3 * hit.collision_depth_m.max():.1f}" if len(hit) else "-"
            table.add(folder.name, objective, family, c, f"{g.d_lb_m.iloc[0]:.3g}", params[c]["on_qp_failure"],
                      rate_text(int(g.collided.sum()), len(g)), rate_text(int(g.breach.sum()), len(g)), depth,
                      "; ".join(tests) if c == "predictive" else "")
    return table


def paired_rows(root: Path) -> Table:
    """Exact McNemar on the same (scene, movement) runs: within each pair (predictive vs
    baseline), and across the objectives (safety-tuned vs paper-tuned, per controller)."""
    table = Table(["A vs B", "endpoint", "pairs", "only B had it / only A had it", "p (McNemar)"],
                  title="Paired on the same held-out runs (scene, movement): exact McNemar on the discordant pairs")
    frames = {o: _metrics(root, o) for o in OBJECTIVES}
    keys = ["scene", "movement"]
    comparisons = [(f"{o}: predictive vs baseline", frames[o][frames[o].controller == "predictive"],
                    frames[o][frames[o].controller == "baseline"]) for o in OBJECTIVES]
    comparisons += [(f"{c}: safety-tuned vs paper-tuned", frames["safe"][frames["safe"].controller == c],
                     frames["paper"][frames["paper"].controller == c]) for c in CONTROLLERS]
    for name, first, second in comparisons:
        j = first.merge(second, on=keys, suffixes=("", "_ref"))
        for e in ("collided", "breach"):
            b = binary_difference(j[e].to_numpy(bool), j[f"{e}_ref"].to_numpy(bool))
            table.add(name, "collision" if e == "collided" else "collision or breach", int(b["pairs"]),
                      f"{int(b['better'])} / {int(b['worse'])}", number(b["p_value"]))
    return table


def stages(root: Path) -> Table:
    """Which scenes and movement seeds each stage used (from the manifests)."""
    table = Table(["stage", "folder", "scenes", "scene draw (family, seed, count)", "movement seed"],
                  title="Scenes and seeds per stage (disjoint: evaluate refuses a tune's scene or movement seed)")
    folders = [f"tune_{c}_{o}" for c in CONTROLLERS for o in OBJECTIVES] + [f"oos_{o}" for o in OBJECTIVES]
    folders += sorted(f.name for f in root.glob("oos_*_*") if (f / "manifest.json").is_file())
    for name in folders:
        inputs = _manifest(root / name)["config"]["stage_inputs"]
        draws = "; ".join(f"{Path(s['family']).name}, {s['seed']}, {s['count']}" for s in inputs["scene_sets"]) or "-"
        scenes = list(inputs["scenes"])
        shown = ", ".join(scenes) if len(scenes) <= 3 else f"{scenes[0]} .. {scenes[-1]} ({len(scenes)})"
        table.add(inputs["stage"], name, shown, draws, str(inputs["movement_seed"]))
    return table


def write_report(root: Path) -> str:
    """results.md in ``root``: its tables; returns its text."""
    tables = [table_ii(root), out_of_sample(root), paired_rows(root), other_families(root), stages(root)]
    text = "\n\n".join(t.markdown() for t in tables if t is not None)
    write_atomic(root / "results.md", text + "\n")
    return text


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print("usage: python -m igtbench.experiments.safety_report DIR", file=sys.stderr)
        return 2
    try:
        print(write_report(Path(argv[0])))
    except (ConfigError, OSError, KeyError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
