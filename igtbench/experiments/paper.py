"""A pipeline's orchestration (``igtbench reproduce``): tune the controllers, evaluate them, run
the study and the factorial, as the pipeline file says (:mod:`igtbench.experiments.pipeline_config`).

Every stage checkpoints (tunes resume, the evaluation resumes), so rerunning an interrupted
``make reproduce-paper`` finishes only what is missing. The stages share one immutable
:class:`PipelineInputs`, read and checked before the first stage, and hand on a
:class:`PipelineState`: each returns a new one. The folder's tables and README are written by
:mod:`igtbench.experiments.paper_report`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import pandas as pd

from igtbench.config import ConfigError, parse_model
from igtbench.control.controllers import ControllerParams
from igtbench.experiments.ablation import ABLATION, ablation_finished, check_scenes, n_runs, rebuild_report, run_ablation
from igtbench.experiments.evaluation import EVALUATION, EvaluationSpec, build_report, movement_records, run_evaluation, run_keys
from igtbench.experiments.margins import check_start_outside_margins, start_clearance
from igtbench.experiments.metrics import load_metrics_config
from igtbench.experiments.paper_report import write_outputs
from igtbench.experiments.parallel import Runner
from igtbench.experiments.pipeline_config import (
    DEFAULT_PIPELINE,
    StageName,
    TuneRun,
    check_stage_seeds,
    factorial_file,
    load_pipeline,
    load_reference,
    relative_file,
    scene_files,
)
from igtbench.experiments.pipeline_state import PipelineInputs, PipelineState, PipelineSummary
from igtbench.experiments.study import STUDY, load_results, run_study, study_spec, write_study_report
from igtbench.experiments.tune_summary import TuneRecord, read_tune_summary
from igtbench.experiments.tuning import TUNE, TuneSetup, TuningConfig, fit_to_clearance, load_tuning_config, search_margins, tune
from igtbench.folder import RunFolder, Stage
from igtbench.io import write_atomic
from igtbench.model.world import load_world
from igtbench.sim.movements import generate_movements
from igtbench.sim.operators import StudyConfig, choose_targets, load_study_config

# The pipeline's folder: each stage in its own subfolder (with its own spec and lock); the pipeline
# itself holds the lock on the top folder and writes the tables there.
PIPELINE = Stage("reproduce", None, ("table_ii.md",), precedence=10, noun="pipeline")


def _setup(out_dir: Path, pipeline_path: Path | None, quick: bool, runner: Runner, say: Callable[[str], None]) -> PipelineInputs:
    """Every stage's inputs, checked before the first call of the first tune: no stage may start
    inside a margin it is going to try."""
    source = Path(pipeline_path or DEFAULT_PIPELINE)
    pipe = load_pipeline(pipeline_path, quick)
    factorial_config = factorial_file(pipe, source)
    if pipe.runs("tuning") and pipe.runs("evaluation") and pipe.tuning.seed == pipe.evaluation.seed:
        raise ConfigError(f"{source}: tuning and evaluation seeds must differ")
    if pipe.runs("factorial"):
        check_stage_seeds(source, pipe, factorial_config)
    robot, scenario = scene_files(pipe, source)
    world = load_world(robot, scenario)
    metrics = load_metrics_config()
    tune_metrics = metrics
    if pipe.tuning.t_c_weight is not None:
        tune_metrics = metrics.model_copy(update={"weights": metrics.weights | {"t_c_ms": pipe.tuning.t_c_weight}})
    cfg = TuningConfig.model_validate(
        load_tuning_config().model_dump() | {"calls": pipe.tuning.calls, "n_initial_points": pipe.tuning.n_initial_points})
    cfg, note = fit_to_clearance(cfg, start_clearance(world).distance_m)
    if note and pipe.runs("tuning"):
        say(note)
    study = None
    if pipe.runs("study"):
        study_file = relative_file(source, pipe.study.config) if pipe.study.config else None
        study = parse_model(StudyConfig, load_study_config(study_file).model_dump() | pipe.study.model_dump(exclude={"config"}),
                            f"{source}: study")
        choose_targets(world, study)  # an unachievable target clearance, before hours of tuning
    tune_set = generate_movements(pipe.tuning.count, pipe.tuning.seed, pipe.movements)
    for t in pipe.tune_runs:
        check_start_outside_margins(world, search_margins(t.config(cfg), t.controller), f"{source}: tuning ({t.folder})")
    clearance = start_clearance(world)
    if pipe.runs("factorial"):
        check_scenes(factorial_config)
    return PipelineInputs(out_dir, pipe, quick, runner, say, load_reference(pipe, source), cfg, metrics, tune_metrics,
                          robot, scenario, world, clearance, tune_set,
                          generate_movements(pipe.evaluation.count, pipe.evaluation.seed, pipe.movements), study,
                          factorial_config)


def _tune(t: TuneRun, run: PipelineInputs, state: PipelineState) -> PipelineState:
    """One tune (or its rest, or its replay): its record from the manifest it wrote."""
    tdir, cfg = run.out_dir / t.folder, t.config(run.tuning)
    setup = TuneSetup(t.controller, cfg, run.tune_metrics, movement_records(run.tune_set.movements), run.robot,
                      run.scenario)
    run.say(f"tuning {t.controller} ({t.setting}, optimiser seed {t.bo_seed}): {cfg.calls} calls on "
            f"{len(run.tune_set)} movements -> {tdir}")
    tune(setup, tdir, resume=(tdir / str(TUNE.spec_file)).exists(), runner=run.runner, seed=run.tune_set.seed,
         on_call=lambda i, c, rep: run.say(f"  call {i + 1}/{cfg.calls}: cost {c.cost:.4f}" + (" (replayed)" if rep else "")))
    record = TuneRecord(t.controller, t.setting, t.bo_seed, read_tune_summary(tdir))
    return replace(state, tunes={**state.tunes, t.folder: record})


def _tuning_stage(run: PipelineInputs, state: PipelineState) -> PipelineState:
    """Every tune, then the parameters to evaluate: per controller, the best over the optimiser
    seeds of the evaluated setting."""
    for t in run.pipe.tune_runs:
        state = _tune(t, run, state)
    setting = run.pipe.tuning.evaluated_setting
    best = {c: min((r.summary for r in state.tunes.values() if r.controller == c and r.setting == setting),
                   key=lambda s: s.best_cost).best for c in run.pipe.controllers}
    params = {c: ControllerParams.model_validate(dict(run.tuning.fixed) | b.model_dump()) for c, b in best.items()}
    return replace(state, best=best, params=params)


def _copy(src: Path, dst: Path, names: tuple[str, ...], stem: str, new_stem: str) -> None:
    """Copy ``src/<stem>.*`` files to ``dst/<new_stem>.*``."""
    for name in names:
        write_atomic(dst / name.replace(stem, new_stem, 1), (src / name).read_text())


def _evaluation_stage(run: PipelineInputs, state: PipelineState) -> PipelineState:
    edir = run.out_dir / "evaluation"
    spec = EvaluationSpec(run.robot, run.scenario, movement_records(run.eval_set.movements),
                          {c: p.model_dump() for c, p in state.params.items()}, run.metrics.d_min_m)
    folder = RunFolder(EVALUATION, edir)
    if folder.finished(spec.to_json(), run_keys(spec)):
        table = build_report(edir, pd.read_csv(edir / "metrics.csv"), pd.read_csv(edir / "prediction_error.csv"))
    else:
        run.say(f"evaluating the tuned controllers ({', '.join(run.pipe.controllers)}) on {len(run.eval_set)} movements "
                f"-> {edir}")
        table = run_evaluation(edir, spec, run.runner, run.eval_set.seed, force=folder.has_manifest)
    _copy(edir, run.out_dir, ("table.csv", "table.md", "table.tex"), "table", "table_iii")
    _copy(edir, run.out_dir, ("paired.csv", "paired.md", "paired.tex"), "paired", "table_iii_paired")
    write_atomic(run.out_dir / "fig5_prediction_error.png", (edir / "prediction_error.png").read_bytes())
    return replace(state, table=table)


def _study_stage(run: PipelineInputs, state: PipelineState) -> PipelineState:
    sdir, cfg = run.out_dir / "study", run.study
    assert cfg is not None  # read by _setup whenever the study runs
    collisions_ref = run.reference.table_iii_vr.collisions_pct
    spec = study_spec(run.world, cfg, state.params, run.metrics.d_min_m, run.robot, run.scenario)
    folder = RunFolder(STUDY, sdir)
    if folder.finished(spec.to_json(), run_keys(spec)):
        table = write_study_report(sdir, load_results(sdir), collisions_ref)
    else:
        run.say(f"virtual-operator study: {cfg.participants} participants x {cfg.trials} trials "
                f"x {len(state.params)} controllers -> {sdir}")
        table = run_study(sdir, run.world, cfg, state.params, run.metrics.d_min_m, run.runner,
                          force=folder.has_manifest, reference=collisions_ref, robot=run.robot, scenario=run.scenario)
    _copy(sdir, run.out_dir, ("table.csv", "table.md", "table.tex"), "table", "table_iii_vr")
    _copy(sdir, run.out_dir, ("paired.csv", "paired.md", "paired.tex"), "paired", "table_iii_vr_paired")
    write_atomic(run.out_dir / "collisions_vr.md", (sdir / "collisions.md").read_text())
    write_atomic(run.out_dir / "prediction_error_vr.png", (sdir / "prediction_error.png").read_bytes())
    return replace(state, study_table=table)


def _factorial_stage(run: PipelineInputs, state: PipelineState) -> PipelineState:
    fdir, d_min_m, quick = run.out_dir / "factorial", run.metrics.d_min_m, run.factorial_quick
    count = None if quick else run.pipe.factorial.count
    if ablation_finished(fdir, run.factorial_config, quick, d_min_m, count):
        rebuild_report(fdir, run.factorial_config, quick, d_min_m, count)
    else:
        run.say(f"paired factorial of the point models: {n_runs(run.factorial_config, quick, count)} runs -> {fdir}")
        run_ablation(fdir, run.factorial_config, quick, d_min_m, run.runner, force=RunFolder(ABLATION, fdir).has_manifest,
                     count=count)
    return replace(state, factorial_md=(fdir / "factorial.md").read_text() if (fdir / "factorial.md").exists() else "")


# Each stage finishes (or resumes, or only rebuilds) its subfolder; they run in the order of PIPELINE_STAGES.
STAGE_FUNCTIONS: dict[StageName, Callable[[PipelineInputs, PipelineState], PipelineState]] = {
    "tuning": _tuning_stage, "evaluation": _evaluation_stage, "study": _study_stage, "factorial": _factorial_stage}


def reproduce(
    out_dir: Path,
    pipeline_path: Path | None = None,
    quick: bool = False,
    runner: Runner | None = None,
    say: Callable[[str], None] = print,
) -> PipelineSummary:
    """Run (or finish) the pipeline into ``out_dir``; return its summary. One ``runner`` (its
    worker processes) serves every stage."""
    started = time.time()
    run = _setup(out_dir, pipeline_path, quick, runner or Runner(), say)
    with RunFolder(PIPELINE, out_dir).lock():
        state = PipelineState()
        for name in run.pipe.stages:
            state = STAGE_FUNCTIONS[name](run, state)
        return write_outputs(run, state, time.time() - started)
