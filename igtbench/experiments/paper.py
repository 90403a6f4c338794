"""The paper's whole pipeline: tune both controllers, evaluate them, compare with the paper.

Described by ``experiments/paper.yaml``; every stage checkpoints (tunes resume, the evaluation
resumes), so rerunning an interrupted ``make reproduce-paper`` finishes only what is missing.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

import pandas as pd
from pydantic import Field, model_validator

from igtbench.control.controllers import ControllerParams
from igtbench.control.registry import BUILT_IN, entry
from igtbench.defaults import EXPERIMENTS_DIR
from igtbench.experiments.ablation import (
    ABLATION,
    DEFAULT_ABLATION,
    ablation_finished,
    check_scenes,
    n_runs,
    rebuild_report,
    run_ablation,
)
from igtbench.experiments.evaluation import (
    EVALUATION,
    EvaluationSpec,
    build_report,
    movement_records,
    run_evaluation,
    run_keys,
)
from igtbench.experiments.metrics import METRICS, REGISTRY, load_metrics_config
from igtbench.experiments.parallel import Runner
from igtbench.experiments.study import (
    STUDY,
    load_results,
    run_study,
    study_spec,
    write_study_report,
)
from igtbench.experiments.tuning import (
    TUNE,
    TuneSetup,
    TuningConfig,
    load_tuning_config,
    tune,
    tuning_summary,
)
from igtbench.folder import RunFolder, Stage
from igtbench.io import manifest, write_atomic, write_json
from igtbench.model.config import (
    ConfigError,
    StrictModel,
    load_model,
    parse_model,
    read_yaml,
)
from igtbench.model.limits import at_most
from igtbench.model.world import load_world
from igtbench.report.tables import Table, sci
from igtbench.sim.movements import generate_movements
from igtbench.sim.operators import StudyConfig, choose_targets, load_study_config

DEFAULT_PIPELINE = EXPERIMENTS_DIR / "paper.yaml"
REFERENCE = EXPERIMENTS_DIR / "paper_reference.yaml"


Count = Annotated[int, Field(ge=1), at_most("MAX_MOVEMENTS")]
Seed = Annotated[int, Field(ge=0), at_most("MAX_SEED")]
Calls = Annotated[int, Field(ge=1), at_most("MAX_TUNING_CALLS")]


class TuningSize(StrictModel):
    count: Count = 30
    seed: Seed = 1
    calls: Calls = 40
    n_initial_points: Calls = 10
    # Weight of t_c in the tuning cost, replacing configs/metrics.yaml's (None keeps it); see
    # experiments/paper.yaml for why the pipeline sets 0.
    t_c_weight: Annotated[float, Field(ge=0.0), at_most("MAX_COST_FACTOR")] | None = None

    @model_validator(mode="after")
    def _initial_within_calls(self) -> TuningSize:
        if self.n_initial_points > self.calls:
            raise ValueError(f"n_initial_points ({self.n_initial_points}) exceeds calls ({self.calls}): "
                             "the optimiser would never fit its model")
        return self


class EvaluationSize(StrictModel):
    count: Count = 60
    seed: Seed = 2


class StudySize(StrictModel):
    participants: Annotated[int, Field(ge=2), at_most("MAX_PARTICIPANTS")] = 21
    trials: Annotated[int, Field(ge=1), at_most("MAX_TRIALS")] = 6
    seed: Seed = 3


class AblationStage(StrictModel):
    """The equal-margin ablation (igtbench/experiments/ablation.py); its sizes are in its own config, whose
    ``quick`` sizes a quick pipeline uses."""

    run: bool = True
    config: str | None = None  # relative to the pipeline file; default experiments/ablation.yaml
    quick: bool = False  # run the ablation config's quick sizes (a quick pipeline always does)


class QuickSizes(StrictModel):
    tuning: dict[str, int] = Field(default_factory=dict)
    evaluation: dict[str, int] = Field(default_factory=dict)
    study: dict[str, int] = Field(default_factory=dict)


class Pipeline(StrictModel):
    tuning: TuningSize
    evaluation: EvaluationSize
    study: StudySize = Field(default_factory=StudySize)
    ablation: AblationStage = Field(default_factory=AblationStage)
    quick: QuickSizes = Field(default_factory=QuickSizes)

    def sized(self, quick: bool, source: str = "pipeline") -> Pipeline:
        if not quick:
            return self
        data = {"tuning": self.tuning.model_dump() | self.quick.tuning,
                "evaluation": self.evaluation.model_dump() | self.quick.evaluation,
                "study": self.study.model_dump() | self.quick.study, "ablation": self.ablation.model_dump()}
        return parse_model(Pipeline, data, f"{source} (with its quick sizes)")


def load_pipeline(path: Path | str | None = None, quick: bool = False) -> Pipeline:
    """The pipeline, at its quick sizes if asked; every bad value is one line naming the file."""
    return load_model(Pipeline, path or DEFAULT_PIPELINE).sized(quick, str(path or DEFAULT_PIPELINE))


def table_ii(best: dict[str, dict[str, Any]], reference: dict[str, Any]) -> pd.DataFrame:
    rows = []
    for c in BUILT_IN:
        ref = reference["table_ii"][c]
        rows.append({"controller": c, "N": best[c]["N"], "S": best[c]["S"], "eps_ub_m": best[c]["eps_ub"],
                     "paper_N": ref["N"], "paper_S": ref["S"], "paper_eps_ub_m": ref["eps_ub"]})
    return pd.DataFrame(rows)


def _table_ii(t: pd.DataFrame) -> Table:
    table = Table(["controller", "N", "S", "eps_ub [m]"], title="Table II: tuned MPC parameters (ours; the paper's in brackets)",
                  caption="Optimized MPC parameters (paper's values in brackets).", align="c",
                  latex_header=["Method", "$N$ [-]", "$S$ [-]", "$\\epsilon_{ub}$ [m]"])
    for _, r in t.iterrows():
        table.add(r.controller, f"{int(r.N)} ({int(r.paper_N)})", f"{sci(r.S)} ({sci(r.paper_S)})",
                  f"{sci(r.eps_ub_m)} ({sci(r.paper_eps_ub_m)})")
    return table


def table_ii_markdown(t: pd.DataFrame) -> str:
    return _table_ii(t).markdown()


def table_ii_latex(t: pd.DataFrame) -> str:
    return _table_ii(t).latex()


def comparison_markdown(table: pd.DataFrame, reference: dict[str, Any], rows: str = "table_iii_sim") -> str:
    """Our Table III rows beside the paper's (its simulation or its VR rows)."""
    ref = reference[rows]
    out = Table(["", *[f"{REGISTRY[m].symbol} [{REGISTRY[m].unit}]" for m in METRICS], "collisions", "point switches"])
    out.add("t-test, ours", *[str(int(table.loc["t-test", m])) if pd.notna(table.loc["t-test", m]) else "" for m in METRICS],
            "", "")
    out.add("t-test, paper", *[str(ref["t_test"].get(m, "")) for m in METRICS], "", "")
    for c in BUILT_IN:
        label = entry(c).label
        switches = f"{table.loc[f'{label} mean', 'point_switches']:.1f}" if "point_switches" in table.columns else ""
        out.add(f"{label}, ours", *[f"{sci(table.loc[f'{label} mean', m])} ({sci(table.loc[f'{label} sd', m])})"
                                    for m in METRICS], int(table.loc[f"{label} mean", "collisions"]), switches)
        out.add(f"{label}, paper", *[f"{sci(ref[c]['mean'][m])} ({sci(ref[c]['sd'][m])})" if m in ref[c]["mean"] else ""
                                     for m in METRICS], "", "")
    return out.markdown()


# The pipeline's folder: each stage in its own subfolder (with its own spec and lock); the pipeline
# itself holds the lock on the top folder and writes the tables there.
PIPELINE = Stage("reproduce", None, ("table_ii.md", "tune_baseline", "tune_predictive"), precedence=10, noun="pipeline")


@dataclass
class PipelineRun:
    """What the pipeline's stages share: the inputs, and what each stage hands on."""

    out_dir: Path
    pipe: Pipeline
    quick: bool
    runner: Runner
    say: Callable[[str], None]
    reference: dict[str, Any]
    cfg: TuningConfig
    mcfg: Any
    tune_mcfg: Any
    tune_set: Any
    eval_set: Any
    scfg: StudyConfig
    ablation_config: Path
    best: dict[str, dict[str, Any]] = field(default_factory=dict)
    summaries: dict[str, Any] = field(default_factory=dict)
    params: dict[str, dict[str, Any]] = field(default_factory=dict)
    table: pd.DataFrame | None = None
    study_table: pd.DataFrame | None = None
    ablation_md: str = ""

    @property
    def ablation_quick(self) -> bool:
        return self.quick or self.pipe.ablation.quick


def _setup(out_dir: Path, pipeline_path: Path | None, quick: bool, runner: Runner, say: Callable[[str], None]) -> PipelineRun:
    """Every stage's inputs, checked before the first call of the first tune."""
    source = pipeline_path or DEFAULT_PIPELINE
    pipe = load_pipeline(pipeline_path, quick)
    ablation_config = (Path(source).resolve().parent / pipe.ablation.config if pipe.ablation.config else DEFAULT_ABLATION)
    mcfg = load_metrics_config()
    tune_mcfg = mcfg
    if pipe.tuning.t_c_weight is not None:
        tune_mcfg = mcfg.model_copy(update={"weights": mcfg.weights | {"t_c_ms": pipe.tuning.t_c_weight}})
    cfg = TuningConfig.model_validate(
        load_tuning_config().model_dump() | {"calls": pipe.tuning.calls, "n_initial_points": pipe.tuning.n_initial_points})
    if pipe.tuning.seed == pipe.evaluation.seed:
        raise ConfigError(f"{source}: tuning and evaluation seeds must differ")
    scfg = parse_model(StudyConfig, load_study_config().model_dump() | pipe.study.model_dump(), f"{source}: study")
    choose_targets(load_world(), scfg)  # an unachievable target clearance, before hours of tuning
    if pipe.ablation.run:
        check_scenes(ablation_config)
    return PipelineRun(out_dir, pipe, quick, runner, say, read_yaml(REFERENCE), cfg, mcfg, tune_mcfg,
                       generate_movements(pipe.tuning.count, pipe.tuning.seed),
                       generate_movements(pipe.evaluation.count, pipe.evaluation.seed), scfg, ablation_config)


def _tune_stage(controller: str) -> Callable[[PipelineRun], None]:
    def run_tune(run: PipelineRun) -> None:
        tdir, cfg = run.out_dir / f"tune_{controller}", run.cfg
        setup = TuneSetup(controller, cfg, run.tune_mcfg, movement_records(run.tune_set.movements))
        run.say(f"tuning {controller}: {cfg.calls} calls on {len(run.tune_set)} movements -> {tdir}")
        frame = tune(setup, tdir, resume=(tdir / str(TUNE.spec_file)).exists(), runner=run.runner, seed=run.tune_set.seed,
                     on_call=lambda i, r, rep: run.say(f"  call {i + 1}/{cfg.calls}: cost {r['cost']:.4f}"
                                                       + (" (replayed)" if rep else "")))
        run.summaries[controller] = tuning_summary(frame, cfg, controller)
        run.best[controller] = run.summaries[controller]["best"]

    return run_tune


def _evaluation_stage(run: PipelineRun) -> None:
    edir = run.out_dir / "evaluation"
    run.params = {c: ControllerParams.model_validate(dict(run.cfg.fixed) | run.best[c]).model_dump() for c in BUILT_IN}
    spec = EvaluationSpec(None, None, movement_records(run.eval_set.movements), run.params, run.mcfg.d_min_m)
    folder = RunFolder(EVALUATION, edir)
    if folder.finished(spec.to_json(), run_keys(spec)):
        run.table = build_report(edir, pd.read_csv(edir / "metrics.csv"), pd.read_csv(edir / "prediction_error.csv"))
    else:
        run.say(f"evaluating both tuned controllers on {len(run.eval_set)} movements -> {edir}")
        run.table = run_evaluation(edir, spec, run.runner, run.eval_set.seed, force=folder.has_manifest)
    for name in ("table.csv", "table.md", "table.tex"):
        write_atomic(run.out_dir / name.replace("table", "table_iii"), (edir / name).read_text())
    write_atomic(run.out_dir / "fig5_prediction_error.png", (edir / "prediction_error.png").read_bytes())


def _study_stage(run: PipelineRun) -> None:
    sdir, scfg = run.out_dir / "study", run.scfg
    world = load_world()
    collisions_ref = run.reference["table_iii_vr"]["collisions_pct"]
    sspec = study_spec(world, scfg, run.params, run.mcfg.d_min_m)
    folder = RunFolder(STUDY, sdir)
    if folder.finished(sspec.to_json(), run_keys(sspec)):
        run.study_table = write_study_report(sdir, load_results(sdir), collisions_ref)
    else:
        run.say(f"virtual-operator study: {scfg.participants} participants x {scfg.trials} trials "
                f"x {len(run.params)} controllers -> {sdir}")
        run.study_table = run_study(sdir, world, scfg, run.params, run.mcfg.d_min_m, run.runner,
                                    force=folder.has_manifest, reference=collisions_ref)
    for name in ("table.csv", "table.md", "table.tex"):
        write_atomic(run.out_dir / name.replace("table", "table_iii_vr"), (sdir / name).read_text())
    write_atomic(run.out_dir / "collisions_vr.md", (sdir / "collisions.md").read_text())
    write_atomic(run.out_dir / "prediction_error_vr.png", (sdir / "prediction_error.png").read_bytes())


def _ablation_stage(run: PipelineRun) -> None:
    adir, d_min_m = run.out_dir / "ablation", run.mcfg.d_min_m
    if ablation_finished(adir, run.ablation_config, run.ablation_quick, d_min_m):
        rebuild_report(adir, run.ablation_config, run.ablation_quick, d_min_m)
    else:
        run.say(f"equal-margin ablation: {n_runs(run.ablation_config, run.ablation_quick)} runs -> {adir}")
        run_ablation(adir, run.ablation_config, run.ablation_quick, d_min_m, run.runner,
                     force=RunFolder(ABLATION, adir).has_manifest)
    for name in ("ablation.md", "ablation.png"):
        write_atomic(run.out_dir / name, (adir / name).read_bytes())
    run.ablation_md = (adir / "ablation.md").read_text()


def pipeline_stages(pipe: Pipeline) -> list[Callable[[PipelineRun], None]]:
    """The stages in order: each finishes (or resumes, or only rebuilds) its subfolder."""
    return [*(_tune_stage(c) for c in BUILT_IN), _evaluation_stage, _study_stage,
            *([_ablation_stage] if pipe.ablation.run else [])]


def reproduce(
    out_dir: Path,
    pipeline_path: Path | None = None,
    quick: bool = False,
    runner: Runner | None = None,
    say: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Run (or finish) the pipeline into ``out_dir``; return a summary. One ``runner`` (its worker
    processes) serves every stage."""
    started = time.time()
    run = _setup(out_dir, pipeline_path, quick, runner or Runner(), say)
    with RunFolder(PIPELINE, out_dir).lock():
        for stage in pipeline_stages(run.pipe):
            stage(run)
        return _write_outputs(run, time.time() - started)


def _write_outputs(run: PipelineRun, wall: float) -> dict[str, Any]:
    """Table II, the manifest and the README of the pipeline's folder."""
    out_dir, pipe = run.out_dir, run.pipe
    t2 = table_ii(run.best, run.reference)
    write_atomic(out_dir / "table_ii.csv", t2.to_csv(index=False, float_format="%.6g"))
    write_atomic(out_dir / "table_ii.md", table_ii_markdown(t2))
    write_atomic(out_dir / "table_ii.tex", table_ii_latex(t2))
    challenge = scene_challenge(run.eval_set)
    summary = {"quick": run.quick, "pipeline": pipe.model_dump(), "tuning": run.summaries, "best": run.best,
               "wall_time_s": wall}
    write_json(out_dir / "manifest.json", manifest({"pipeline": pipe.model_dump(), "tuning": run.cfg.model_dump(),
                                                    "metrics": run.mcfg.model_dump(),
                                                    "tuning_metrics": run.tune_mcfg.model_dump()},
                                                   seed=None, summary=summary))
    sdir, edir = out_dir / "study", out_dir / "evaluation"
    write_atomic(out_dir / "README.md", results_readme(
        t2, run.table, run.summaries, pipe, run.quick, wall, run.reference, run.study_table,
        (sdir / "collisions.md").read_text(), challenge, (edir / "prediction_error.md").read_text(),
        (sdir / "prediction_error.md").read_text(), run.ablation_md))
    return summary


def scene_challenge(movements) -> dict[str, Any]:
    """Challenge rate and share of samples within d_min of the evaluation movements under ideal
    tracking without avoidance, on the default scene."""
    from igtbench.sim.movements import challenge_rate

    world = load_world()
    rate, runs = challenge_rate(world, movements)
    return {"scene": world.scenario.name, "sid_m": world.robot.sid_m, "challenge_rate": rate,
            "near_share": float(sum(r.near_share for r in runs) / len(runs))}


def results_readme(t2: pd.DataFrame, table: pd.DataFrame, summaries: dict[str, Any], pipe: Pipeline, quick: bool,
                   wall_s: float, reference: dict[str, Any], study_table: pd.DataFrame, collisions_md: str,
                   challenge: dict[str, Any], fig5_md: str, fig5_vr_md: str, ablation_md: str) -> str:
    size = "QUICK (a smoke run, not a result)" if quick else "full"
    tc = "as configs/metrics.yaml" if pipe.tuning.t_c_weight is None else f"{pipe.tuning.t_c_weight:g}"
    tune_lines = "\n".join(
        f"- {c}: best cost {s['best_cost']:.4f} at call {s['best_call']} of {s['calls']}; best of the initial points "
        f"{s['best_initial_cost']:.4f}, best GP proposal {s['best_gp_cost']:.4f}" for c, s in summaries.items())
    return f"""# Reproduction of the paper's Tables II and III and Fig. 5

Run: `make reproduce-paper` ({size}: tuning on {pipe.tuning.count} movements (seed {pipe.tuning.seed}),
{pipe.tuning.calls} calls per controller, t_c weight in the tuning cost {tc}; evaluation on
{pipe.evaluation.count} movements (seed {pipe.evaluation.seed}); virtual-operator study with
{pipe.study.participants} participants x {pipe.study.trials} trials (seed {pipe.study.seed})), wall time
{wall_s / 60:.1f} min on {os.cpu_count()} cores. Reference values: Rassaerts et al.,
*Non-Conservative Obstacle Avoidance for Multi-Body Systems Leveraging Convex Hulls and Predicted
Closest Points* (kept in `experiments/paper_reference.yaml`).

Scene: `{challenge['scene']}` (a patient on the table, the detector at a source-image distance of
{challenge['sid_m']:.3f} m). Under ideal tracking without avoidance, {100 * challenge['challenge_rate']:.0f} % of the
evaluation movements hit an obstacle (the challenge rate), and {100 * challenge['near_share']:.0f} % of their
samples lie within 2.5 cm of one (or in it).

{table_ii_markdown(t2)}
Tuning (history in `tune_*/history.csv`, `tune_*/convergence.png`):
{tune_lines}

**Table III, simulation rows: ours beside the paper's (mean, sd in brackets)**

{comparison_markdown(table, reference)}
**Table III, VR rows: our virtual-operator study ({pipe.study.participants} simulated participants x
{pipe.study.trials} trials per controller, seed {pipe.study.seed}) beside the paper's 21 people in VR**

{comparison_markdown(study_table, reference, "table_iii_vr")}
Collisions and targets reached (the paper: 6.3 % of the baseline's trials collided, none of the new
controller's):

{collisions_md}
**Fig. 5, distance-prediction error** (mean (sd) in cm of predicted minus actual minimum distance;
each controller's plans scored with its own point model, as in the paper, and with the other's on
the same plans, which separates the point model from the trajectory it has to predict):

{fig5_md}
The same for the trials of the simulated operators:

{fig5_vr_md}
{(ablation_md + chr(10) + "Per-run rows in `ablation/runs.csv`; the plot: `ablation.png`." + chr(10)) if ablation_md else ""}
Files: `table_ii.*`, `table_iii.*` (Table III with p-values), `fig5_prediction_error.png`,
`evaluation/metrics.csv` (one row per controller and movement), `evaluation/prediction_error.csv`;
the study's `table_iii_vr.*`, `collisions_vr.md`, `prediction_error_vr.png` and
`study/trials.csv` (one row per participant, trial and controller).

![Fig. 5](fig5_prediction_error.png)
"""
