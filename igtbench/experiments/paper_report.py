"""A pipeline folder's own outputs: Table II, the manifest and the README, every table beside the
published one.

The README is ``igtbench/data/templates/reproduce_readme.md``: ``string.Template`` text in
sections, a line ``<!-- section STAGE -->`` opening the text of a stage (the text before the
first one is always written); a stage that did not run leaves its sections out.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Set as AbstractSet
from importlib.resources import files
from pathlib import Path
from string import Template

import pandas as pd

from igtbench.control.registry import entry
from igtbench.experiments.metrics import METRICS, REGISTRY
from igtbench.experiments.pipeline_config import PublishedRows, stage_seeds
from igtbench.experiments.pipeline_state import PipelineInputs, PipelineState, PipelineSummary, SceneChallenge
from igtbench.experiments.stats import rate_text
from igtbench.experiments.tune_summary import table_ii, table_ii_latex, table_ii_markdown
from igtbench.io import manifest, write_atomic, write_json
from igtbench.model.world import World
from igtbench.report.tables import Table, sci
from igtbench.sim.movements import MovementSet

README_TEMPLATE = "reproduce_readme.md"
_SECTION = re.compile(r"^<!-- section (\w+) -->\n", re.MULTILINE)


def comparison_markdown(table: pd.DataFrame, published: PublishedRows, controllers: list[str]) -> str:
    """Our Table III rows beside the published ones (its simulation or its VR rows), for the
    ``controllers`` that both list."""
    out = Table(["", *[f"{REGISTRY[m].symbol} [{REGISTRY[m].unit}]" for m in METRICS], "collisions", "point switches"])
    out.add("t-test, ours", *[str(int(table.loc["t-test", m])) if pd.notna(table.loc["t-test", m]) else "" for m in METRICS],
            "", "")
    out.add("t-test, paper", *[str(published.t_test.get(m, "")) for m in METRICS], "", "")
    for c in [c for c in controllers if c in published.controllers and f"{entry(c).label} mean" in table.index]:
        label, ref = entry(c).label, published.controllers[c]
        switches = f"{table.loc[f'{label} mean', 'point_switches']:.1f}" if "point_switches" in table.columns else ""
        out.add(f"{label}, ours", *[f"{sci(table.loc[f'{label} mean', m])} ({sci(table.loc[f'{label} sd', m])})"
                                    for m in METRICS],
                rate_text(int(table.loc[f"{label} mean", "collisions"]), int(table.loc[f"{label} mean", "movements"])),
                switches)
        out.add(f"{label}, paper", *[f"{sci(ref.mean[m])} ({sci(ref.sd[m])})" if m in ref.mean else "" for m in METRICS],
                "", "")
    return out.markdown()


def stage_wall_times(out_dir: Path) -> dict[str, float]:
    """Each stage folder's wall time [s], from its manifest (a resumed stage: its last run's)."""
    out = {}
    for manifest_file in sorted(out_dir.glob("*/manifest.json")):
        data = json.loads(manifest_file.read_text())
        wall = data.get("wall_time_s", data.get("extra", {}).get("wall_time_s"))
        if isinstance(wall, (int, float)):
            out[manifest_file.parent.name] = float(wall)
    return out


def scene_challenge(world: World, movements: MovementSet) -> SceneChallenge:
    """Challenge rate and share of samples within d_min of the evaluation movements under ideal
    tracking without avoidance, on the pipeline's scene."""
    from igtbench.sim.movements import challenge_rate

    rate, runs = challenge_rate(world, movements)
    return SceneChallenge(world.scenario.name, world.robot.sid_m, rate, float(sum(r.near_share for r in runs) / len(runs)))


def write_outputs(run: PipelineInputs, state: PipelineState, wall: float) -> PipelineSummary:
    """Table II, the manifest and the README of the pipeline's folder; return its summary."""
    out_dir, pipe = run.out_dir, run.pipe
    t2 = table_ii(list(state.tunes.values()), run.reference.table_ii) if state.tunes else None
    if t2 is not None:
        write_atomic(out_dir / "table_ii.csv", t2.to_csv(index=False, float_format="%.6g"))
        write_atomic(out_dir / "table_ii.md", table_ii_markdown(t2))
        write_atomic(out_dir / "table_ii.tex", table_ii_latex(t2))
    summary = PipelineSummary(run.quick, pipe, state.tunes, state.best, run.clearance.distance_m,
                              scene_challenge(run.world, run.eval_set), wall, stage_wall_times(out_dir),
                              stage_seeds(pipe, run.factorial_config))
    write_json(out_dir / "manifest.json", manifest({"pipeline": pipe.model_dump(), "tuning": run.tuning.model_dump(),
                                                    "metrics": run.metrics.model_dump(),
                                                    "tuning_metrics": run.tune_metrics.model_dump()},
                                                   seed=None, summary=summary.to_json()))
    write_atomic(out_dir / "README.md", results_readme(run, state, t2, summary))
    return summary


def _minutes(seconds: float | None) -> str:
    return "" if seconds is None else f"{seconds / 60:.1f}"


def _controllers_text(names: list[str]) -> str:
    return {1: "the controller", 2: "both controllers"}.get(len(names), f"all {len(names)} controllers")


def fill_template(template: str, stages: AbstractSet[str], values: dict[str, str]) -> str:
    """``template``'s leading text and the sections of ``stages``, with ``values`` substituted."""
    parts = _SECTION.split(template)
    kept = [parts[0], *(text for name, text in zip(parts[1::2], parts[2::2], strict=True) if name in stages)]
    return Template("".join(kept)).substitute(values)


def results_readme(run: PipelineInputs, state: PipelineState, t2: pd.DataFrame | None, summary: PipelineSummary) -> str:
    """The pipeline folder's README: what ran, on which scene, every table beside the published one."""
    pipe, quick, out_dir, challenge = run.pipe, run.quick, run.out_dir, summary.challenge
    mv = pipe.movements
    walls = summary.stage_wall_time_s
    wall_rows = Table(["stage", "wall time [min]"])
    if pipe.runs("tuning"):
        tune_wall = sum(v for k, v in walls.items() if k.startswith("tune_"))
        wall_rows.add(f"tuning ({len(pipe.tune_runs)} tunes)", _minutes(tune_wall))
    for name in ("evaluation", "study", "factorial"):
        if name in walls:
            wall_rows.add(name, _minutes(walls[name]))
    wall_rows.add("the whole pipeline (this run)", _minutes(summary.wall_time_s))
    values = {
        "size": "QUICK (a smoke run, not a result)" if quick else "full", "wall_min": f"{summary.wall_time_s / 60:.1f}",
        "cores": str(os.cpu_count()), "reference": pipe.reference or "experiments/paper_reference.yaml",
        "wall_table": wall_rows.markdown(), "scene": challenge.scene,
        # a robot without a source-image distance (not a C-arm) has none to show
        "sid_text": "" if challenge.sid_m is None else f" (detector at a source-image distance of {challenge.sid_m:.3f} m)",
        "clearance": run.clearance.describe(), "segments": str(mv.segments), "segment_s": f"{mv.segment_duration_s:g}",
        "speed": f"{mv.speed_max_rad_s:g}", "challenge_pct": f"{100 * challenge.challenge_rate:.0f}",
        "near_pct": f"{100 * challenge.near_share:.0f}"}
    sections = set(pipe.stages) - (set() if state.factorial_md else {"factorial"})  # no factorial.md: nothing to show
    if pipe.runs("tuning"):
        assert t2 is not None  # a pipeline that tunes has tunes
        tuning = pipe.tuning
        values |= {
            "tune_count": str(tuning.count), "tune_seed": str(tuning.seed), "tune_calls": str(tuning.calls),
            "tune_initial": str(tuning.n_initial_points), "bo_seeds": str(tuning.bo_seeds),
            "t_c_weight": "as configs/metrics.yaml" if tuning.t_c_weight is None else f"{tuning.t_c_weight:g}",
            "table_ii": table_ii_markdown(t2), "setting": tuning.evaluated_setting,
            "eval_params": "; ".join(f"{c}: N {b.N}, S {sci(b.S)}, eps_ub {sci(b.eps_ub)}" for c, b in state.best.items()),
            "tune_lines": "\n".join(_tune_line(name, state) for name in state.tunes)}
    if pipe.runs("evaluation"):
        edir = out_dir / "evaluation"
        assert state.table is not None  # written by the evaluation stage
        values |= {"eval_count": str(pipe.evaluation.count), "eval_seed": str(pipe.evaluation.seed),
                   "controllers": _controllers_text(pipe.controllers), "eval_paired": (edir / "paired.md").read_text(),
                   "eval_comparison": comparison_markdown(state.table, run.reference.table_iii_sim, pipe.controllers),
                   "eval_prediction": (edir / "prediction_error.md").read_text()}
    if pipe.runs("study"):
        sdir = out_dir / "study"
        assert state.study_table is not None  # written by the study stage
        values |= {"participants": str(pipe.study.participants), "trials": str(pipe.study.trials),
                   "study_seed": str(pipe.study.seed), "study_paired": (sdir / "paired.md").read_text(),
                   "study_comparison": comparison_markdown(state.study_table, run.reference.table_iii_vr, pipe.controllers),
                   "study_collisions": (sdir / "collisions.md").read_text(),
                   "study_prediction": (sdir / "prediction_error.md").read_text()}
    if state.factorial_md:
        per_cell = "" if pipe.factorial.count is None or quick else f", {pipe.factorial.count} paired movements per cell"
        values |= {"factorial_config": run.factorial_config.name, "per_cell": per_cell, "factorial_md": state.factorial_md}
    template = files("igtbench").joinpath("data", "templates", README_TEMPLATE).read_text(encoding="utf-8")
    return fill_template(template, sections, values)


def _tune_line(name: str, state: PipelineState) -> str:
    s = state.tunes[name].summary
    return (f"- `{name}`: best cost {s.best_cost:.4f} at call {s.best_call} of {s.calls} (N {s.best.N}, S {sci(s.best.S)}, "
            f"eps_ub {sci(s.best.eps_ub)}); best initial point {s.best_initial_cost:.4f}, best GP proposal "
            f"{s.best_gp_cost:.4f}")
