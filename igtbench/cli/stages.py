"""Commands that run a stage over many runs: evaluate, study, report, ablate, tune, reproduce.
Each parses its options and calls the stage, which owns its folder and manifest."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from igtbench.cli import options as opt
from igtbench.cli.common import (
    app,
    check_family_options,
    check_jobs,
    check_movement_options,
    check_plugin_builds,
    check_segments,
    console,
    controller_params,
    load_plugin_files,
    progress,
    with_options,
)
from igtbench.config import ConfigError
from igtbench.experiments.parallel import Runner
from igtbench.limits import MAX_MOVEMENTS

if TYPE_CHECKING:
    from igtbench.experiments.metrics import MetricsConfig
    from igtbench.experiments.records import RunRow
    from igtbench.experiments.scene_sets import SceneSet
    from igtbench.sim.movements import MovementSet
    from igtbench.sim.plant import PlantConfig

log = logging.getLogger("igtbench")
# --------------------------------------------------------------------------- evaluate

EVALUATION_SEED = 2  # the tuning set uses seed 1; the evaluation set must differ
EVALUATION_SCENE_SEED = 202  # --family: the scenes' draw (tune's default is 101)


@app.command("evaluate")
def evaluate_cmd(
    out: Path = opt.Out,
    movements: Path | None = opt.MovementsFile,
    count: int | None = typer.Option(None, "--count", help="Number of generated movements (default 60)."),
    seed: int | None = typer.Option(None, "--seed", help=f"Seed of the generated movements (default {EVALUATION_SEED})."),
    controllers: list[str] | None = opt.Controllers,
    params_files: list[str] = opt.ParamsFiles,
    baseline_params: Path | None = opt.BaselineParams,
    predictive_params: Path | None = opt.PredictiveParams,
    plugins: list[Path] = opt.Plugins,
    metrics_config: Path | None = opt.MetricsConfig,
    jobs: int = opt.Jobs,
    force: bool = opt.Force,
    executor: str = opt.Executor,
    scheduler: str | None = opt.Scheduler,
    robot: Path | None = opt.Robot,
    scenario: Path | None = opt.Scenario,
    plant: Path | None = typer.Option(None, "--plant", help="A plant the controllers do not know (YAML: lag, delay, "
                                      "encoder noise, obstacle-pose error; docs/tuning.md#plant-mismatch)."),
    family: Path | None = opt.Family,
    scenes: int = typer.Option(10, "--scenes", help="With --family: scenes drawn (every movement on each)."),
    scene_seed: int = typer.Option(EVALUATION_SCENE_SEED, "--scene-seed", help="With --family: seed of the scenes' draw."),
) -> None:
    """Run the controllers (default both of the paper) on the same movements; write metrics, Table III and Fig. 5
    (--family: on every scene drawn from a family, out of sample; docs/metrics.md#out-of-sample-evaluation)."""
    import time

    from igtbench.config import load_model
    from igtbench.experiments import evaluation as ev
    from igtbench.experiments.metrics import load_metrics_config
    from igtbench.folder import check_out_dir
    from igtbench.model.world import load_world
    from igtbench.sim.movements import check_axes, generate_movements, load_movements, settings_for
    from igtbench.sim.plant import PlantConfig

    scene_set = check_family_options(family, scenes, scene_seed, robot, scenario)
    check_movement_options(movements, count, seed)
    check_jobs(jobs, executor, scheduler)
    started = time.time()
    plant_config = None if plant is None else load_model(PlantConfig, plant)
    mcfg = load_metrics_config(metrics_config)
    load_plugin_files(plugins)
    files = {"baseline": baseline_params, "predictive": predictive_params}
    params = controller_params(controllers, params_files, files)
    if scene_set is not None:
        robot, scenario = Path(scene_set.robot()), Path(scene_set.base())
    world = load_world(robot, scenario)
    check_plugin_builds(world, params)  # the files, and a trial of every plug-in, before workers
    mset = (load_movements(movements) if movements
            else generate_movements(60 if count is None else count, EVALUATION_SEED if seed is None else seed,
                                    settings_for(world)))
    check_axes(world, mset.settings.axes)
    check_segments(mset, {c: p.ts_s for c, p in params.items()}, str(movements or "--count/--seed"))
    check_out_dir(out, "evaluation" if scene_set is None else "family-evaluation", force)
    if scene_set is not None:
        _evaluate_family(out, scene_set, mset, params, files, params_files, mcfg, plant_config, jobs, executor,
                         scheduler, force, movements, started)
        return
    spec = ev.EvaluationSpec(
        robot=str(robot) if robot else None, scenario=str(scenario) if scenario else None,
        movements=ev.movement_records(mset.movements),
        params={c: p.model_dump() for c, p in params.items()}, d_min_m=mcfg.d_min_m,
        plant=plant_config,
    )
    with progress("evaluate", len(params) * len(mset), 0 if force else ev.finished_runs(out)) as advance:
        def on_done(r: RunRow) -> None:
            advance(f"{r['controller']} #{r['movement']}: d_ob {r['d_ob_m']:.3f} m")

        with Runner(jobs, executor, scheduler) as runner:
            ev.run_evaluation(out, spec, runner, mset.seed, force, on_done=on_done, config={
                "metrics": mcfg.model_dump(), "movements_file": str(movements) if movements else None,
                "count": len(mset), "movement_settings": mset.settings.model_dump()})
    print((out / "table.md").read_text())
    console.print(f"wrote {out}/ (metrics.csv, paired.csv/md/tex, safety.csv/md, table.csv/md/tex, prediction_error.csv/md/png, "
                  "manifest.json) "
                  f"in {time.time() - started:.0f} s")


def _evaluate_family(out: Path, scene_set: SceneSet, mset: MovementSet, params: dict, files: dict,
                     params_files: list[str], mcfg: MetricsConfig, plant_config: PlantConfig | None, jobs: int,
                     executor: str, scheduler: str | None, force: bool, movements: Path | None, started: float) -> None:
    """evaluate --family: every movement on every scene, pooled; refused where a tune of the
    evaluated parameters used one of the scenes or the movement seed."""
    import time

    from igtbench.experiments import evaluation as ev
    from igtbench.experiments.family_evaluation import run_family_evaluation
    from igtbench.experiments.scene_sets import tuned_inputs

    given = {c: f for c, f in files.items() if f is not None}
    given |= {item.partition("=")[0]: Path(item.partition("=")[2]) for item in params_files}
    tuned = {c: t for c, f in given.items() if (t := tuned_inputs(f)) is not None}
    spec = ev.EvaluationSpec(robot=None, scenario=None, movements=ev.movement_records(mset.movements),
                             params={c: p.model_dump() for c, p in params.items()}, d_min_m=mcfg.d_min_m,
                             plant=plant_config)
    n_scenes = scene_set.count
    with progress("evaluate", len(params) * len(mset) * n_scenes, 0) as advance:
        def on_done(r: RunRow) -> None:
            advance(f"{r['controller']} #{r['movement']}: d_ob {r['d_ob_m']:.3f} m")

        with Runner(jobs, executor, scheduler) as runner:
            run_family_evaluation(out, spec, scene_set, runner, mset.seed, tuned, force, on_done=on_done,
                                  config={"metrics": mcfg.model_dump(), "count": len(mset),
                                          "movements_file": str(movements) if movements else None,
                                          "movement_settings": mset.settings.model_dump()})
    print((out / "safety.md").read_text())
    console.print(f"wrote {out}/ (metrics.csv, safety.csv/md, depth.csv/md, scenes.csv/md, paired.csv/md, "
                  f"scenes/<scene>/, manifest.json) in {time.time() - started:.0f} s", markup=False)


@app.command("study")
def study_cmd(
    out: Path = opt.Out,
    participants: int | None = typer.Option(None, "--participants", help="Simulated participants (default: config's, 21)."),
    trials: int | None = typer.Option(None, "--trials", help="Trials per participant and controller (default: config's, 6)."),
    seed: int | None = typer.Option(None, "--seed", help="Seed of the population and targets (default: config's)."),
    config: Path | None = opt.config_option("Study", "configs/study.yaml"),
    controllers: list[str] | None = opt.Controllers,
    params_files: list[str] = opt.ParamsFiles,
    baseline_params: Path | None = opt.BaselineParams,
    predictive_params: Path | None = opt.PredictiveParams,
    plugins: list[Path] = opt.Plugins,
    metrics_config: Path | None = opt.MetricsConfig,
    jobs: int = opt.Jobs,
    force: bool = opt.Force,
    executor: str = opt.Executor,
    scheduler: str | None = opt.Scheduler,
    robot: Path | None = opt.Robot,
    scenario: Path | None = opt.Scenario,
) -> None:
    """Virtual-operator study: simulated participants drive the controllers to targets (Table III, VR rows);
    each participant's order of the controllers is rotated (counterbalanced)."""
    from igtbench.config import load_model
    from igtbench.experiments.evaluation import finished_runs
    from igtbench.experiments.metrics import load_metrics_config
    from igtbench.experiments.pipeline_config import DEFAULT_REFERENCE, Reference
    from igtbench.experiments.study import run_study
    from igtbench.folder import check_out_dir
    from igtbench.model.world import load_world
    from igtbench.sim.operators import load_study_config

    check_jobs(jobs, executor, scheduler)
    cfg = load_study_config(config)
    cfg = with_options(cfg, participants=participants, trials=trials, seed=seed)
    mcfg = load_metrics_config(metrics_config)
    load_plugin_files(plugins)
    params = controller_params(controllers, params_files, {"baseline": baseline_params, "predictive": predictive_params})
    world = load_world(robot, scenario)
    check_plugin_builds(world, params)
    check_out_dir(out, "study", force)
    reference = load_model(Reference, DEFAULT_REFERENCE).table_iii_vr.collisions_pct
    with progress("study", len(params) * cfg.participants * cfg.trials, 0 if force else finished_runs(out)) as advance:
        def on_done(r: RunRow) -> None:
            advance(f"{r['controller']} P{r['participant']} T{r['trial']}: "
                    f"{'collided' if r['collided'] else 'clear'}, {'reached' if r['reached'] else 'not reached'}")

        with Runner(jobs, executor, scheduler) as runner:
            run_study(out, world, cfg, params, mcfg.d_min_m, runner, force, on_done, reference,
                      {"metrics": mcfg.model_dump()}, str(robot) if robot else None, str(scenario) if scenario else None)
    print((out / "table.md").read_text())
    print((out / "collisions.md").read_text())
    console.print(f"wrote {out}/ (trials.csv, metrics.csv, table.*, collisions.*, prediction_error.*, manifest.json)",
                  markup=False)


@app.command("report")
def report_cmd(run_dir: Path = typer.Argument(..., help="Folder written by igtbench evaluate (or teleop --study)."),
               plugins: list[Path] = opt.Plugins) -> None:
    """Rebuild Table III and Fig. 5 from metrics.csv and prediction_error.csv (a human study: from its trials)."""
    from igtbench.experiments.evaluation import EVALUATION, report_from_dir
    from igtbench.folder import RunFolder, folder_kind, stage_of

    load_plugin_files(plugins)
    if not run_dir.is_dir():
        raise ConfigError(f"{run_dir}: not a folder (run igtbench evaluate first)")
    kind = (folder_kind(run_dir) or ("",))[0]
    folder = RunFolder(stage_of(run_dir) or EVALUATION, run_dir, option="report")  # no writes under another's lock
    if kind == "human-study":  # igtbench teleop --study
        from igtbench.teleop.study import report

        with folder.lock():
            report(run_dir)
        print((run_dir / "table.md").read_text())
        print((run_dir / "collisions.md").read_text())
        return
    if kind == "family-evaluation":  # igtbench evaluate --family: each scene's tables, then the pooled ones
        from igtbench.experiments.family_evaluation import report_family

        with folder.lock():
            report_family(run_dir)
        print((run_dir / "safety.md").read_text())
        return
    if kind == "study":  # igtbench study: an evaluation of operator trials, with its own title
        from igtbench.experiments.study import TITLE

        report_from_dir(run_dir, TITLE, lock=folder.lock)
    else:
        report_from_dir(run_dir, lock=folder.lock)
    print((run_dir / "table.md").read_text())


@app.command("ablate")
def ablate_cmd(
    out: Path = opt.Out,
    config: Path | None = opt.config_option("Ablation", "experiments/ablation.yaml"),
    quick: bool = opt.Quick,
    count: int | None = typer.Option(None, "--count", help="Paired movements per cell (default: the config's)."),
    plugins: list[Path] = opt.Plugins,
    metrics_config: Path | None = opt.MetricsConfig,
    jobs: int = opt.Jobs,
    force: bool = opt.Force,
    executor: str = opt.Executor,
    scheduler: str | None = opt.Scheduler,
) -> None:
    """Equal-margin ablation: every controller variant at the same N and S over eps_ub, per scene."""
    from igtbench.experiments.ablation import check_scenes, n_runs, run_ablation
    from igtbench.experiments.evaluation import finished_runs
    from igtbench.experiments.metrics import load_metrics_config
    from igtbench.folder import check_out_dir

    check_jobs(jobs, executor, scheduler)
    if count is not None and not 1 <= count <= MAX_MOVEMENTS:
        raise ConfigError(f"--count: must be in [1, MAX_MOVEMENTS = {MAX_MOVEMENTS}], got {count}")
    load_plugin_files(plugins)
    mcfg = load_metrics_config(metrics_config)
    check_scenes(config)
    check_out_dir(out, "ablation", force)
    with progress("ablate", n_runs(config, quick, count), 0 if force else finished_runs(out)) as advance:
        def on_done(r: RunRow) -> None:
            advance(f"{r['scene']} {r['variant']} eps_ub {r['eps_ub']:g} #{r['movement']}")

        with Runner(jobs, executor, scheduler) as runner:
            run_ablation(out, config, quick, mcfg.d_min_m, runner, force, on_done, count)
    print((out / "ablation.md").read_text())
    console.print(f"wrote {out}/ (runs.csv, ablation.csv/md/tex/png, manifest.json)", markup=False)


# --------------------------------------------------------------------------- tune

TUNING_SEED = 1
TUNING_SCENE_SEED = 101  # the tuning scenes' draw; an out-of-sample evaluation draws with another


@app.command("tune")
def tune_cmd(
    controller: str = opt.Controller,
    out: Path = opt.Out,
    movements: Path | None = opt.MovementsFile,
    count: int | None = typer.Option(None, "--count", help="Number of generated tuning movements (default 30)."),
    seed: int | None = typer.Option(None, "--seed", help=f"Seed of the generated tuning movements (default {TUNING_SEED})."),
    calls: int | None = typer.Option(None, "--calls", help="Objective evaluations (default: the config's, 40)."),
    n_initial: int | None = typer.Option(None, "--initial-points", help="Random initial points (default: config's)."),
    config: Path | None = opt.config_option("Tuning", "configs/tuning.yaml"),
    metrics_config: Path | None = opt.MetricsConfig,
    jobs: int = opt.Jobs,
    executor: str = opt.Executor,
    scheduler: str | None = opt.Scheduler,
    resume: bool = typer.Option(False, "--resume", help="Continue an interrupted tune in --out."),
    robot: Path | None = opt.Robot,
    scenario: Path | None = opt.Scenario,
    plugins: list[Path] = opt.Plugins,
    objective: str = typer.Option("paper", "--objective", help="paper: the mean Table I cost (Table II); safe: that "
                                  "cost subject to an upper confidence bound on the collision-or-breach rate over "
                                  "the tuning scenes of --family (docs/tuning.md#safety-aware-tuning)."),
    family: Path | None = opt.Family,
    scenes: int = typer.Option(8, "--scenes", help="Tuning scenes drawn from --family (every movement on each)."),
    scene_seed: int = typer.Option(TUNING_SCENE_SEED, "--scene-seed", help="Seed of the tuning scenes' draw."),
    max_rate: float = typer.Option(0.10, "--max-rate", help="safe: the most the collision-or-breach rate's upper "
                                   "bound may be."),
    level: float = typer.Option(0.95, "--level", help="safe: the one-sided confidence level of that bound."),
) -> None:
    """Tune N, S and eps_ub of one controller by Bayesian optimisation (Table II; --objective safe: under a safety bound)."""
    from igtbench.control.registry import check_names
    from igtbench.experiments import tuning
    from igtbench.experiments.evaluation import movement_records
    from igtbench.experiments.metrics import load_metrics_config
    from igtbench.folder import check_out_dir
    from igtbench.model.world import load_world
    from igtbench.sim.movements import check_axes, generate_movements, load_movements, settings_for

    load_plugin_files(plugins)
    check_names([controller], "--controller")
    tuning.check_tunable(controller)
    if objective not in tuning.OBJECTIVES:
        raise ConfigError(f"--objective: must be one of {', '.join(tuning.OBJECTIVES)}, got '{objective}'")
    if objective == "safe" and family is None:
        raise ConfigError("--objective safe: needs --family FILE (its bound is taken over scenes of a family)")
    safe = tuning.SafeObjective(max_rate, level) if objective == "safe" else None
    scene_set = check_family_options(family, scenes, scene_seed, robot, scenario)
    check_movement_options(movements, count, seed)
    check_jobs(jobs, executor, scheduler)
    cfg = tuning.load_tuning_config(config)
    cfg = with_options(cfg, calls=calls, n_initial_points=n_initial)
    if cfg.n_initial_points > cfg.calls:
        if n_initial is not None:
            raise ConfigError(f"--initial-points: {cfg.n_initial_points} random initial points is more than the "
                              f"{cfg.calls} calls (--calls): the optimiser would never propose a point")
        log.warning(f"--calls {cfg.calls} is below the config's n_initial_points ({cfg.n_initial_points}): "
                    "every call is a random initial point")
    if resume and not (out / "tune.json").exists():
        log.warning(f"--resume: {out} holds no tune to resume; starting a new one")
    mcfg = load_metrics_config(metrics_config)
    scene_files = None if scene_set is None else scene_set.files()
    if scene_set is not None:
        robot = Path(scene_set.robot())
    worlds = [load_world(robot, Path(f)) for f in scene_files] if scene_files else [load_world(robot, scenario)]
    world = worlds[0]
    if config is None:  # the shipped search follows the scenes' start clearance
        from igtbench.experiments.margins import start_clearance

        cfg, note = tuning.fit_to_clearance(cfg, min(start_clearance(w).distance_m for w in worlds), [controller])
        if note:
            log.warning(note)
    mset = (load_movements(movements) if movements
            else generate_movements(30 if count is None else count, TUNING_SEED if seed is None else seed,
                                    settings_for(world)))
    check_axes(world, mset.settings.axes)
    low = tuning.params_for([cfg.search.N.low, cfg.search.S.low, cfg.search.eps_ub.low], cfg.fixed, controller)
    check_plugin_builds(world, {controller: low})  # a plug-in MPC, tried at the search's lower bounds
    ts = low.ts_s
    check_segments(mset, {controller: ts}, str(movements or "--count/--seed"))
    check_out_dir(out, "tune")
    setup = tuning.TuneSetup(controller, cfg, mcfg, movement_records(mset.movements),
                             str(robot) if robot else None, str(scenario) if scenario else None, scenes=scene_files,
                             safe=safe, scene_sets=None if scene_set is None else [scene_set.describe()])
    n_runs = len(mset) * (len(scene_files) if scene_files else 1)
    if safe is not None:
        most = safe.most_events(n_runs)
        console.print(f"safe objective: {n_runs} runs per call ({len(scene_files or [])} scenes x {len(mset)} movements); "
                      f"the bound {max_rate:g} at {level:g} is met with at most {most} collision-or-breach run(s)",
                      markup=False)
        if most < 0:
            raise ConfigError(f"--max-rate {max_rate:g}: even 0 events in {n_runs} runs bound the rate above it at "
                              f"{level:g}; use more --scenes or --count")

    from igtbench.experiments.stats import rate_text

    def on_call(i: int, call: tuning.TuneCall, replayed: bool) -> None:
        tag = "replayed" if replayed else f"{call.wall_time_s:.0f} s"
        safe = call.safe
        console.print(f"call {i + 1:>3}/{cfg.calls}  N={call.N:>2}  S={call.S:.3g}  eps_ub={call.eps_ub:.3g}  "
                      f"cost={call.cost:.4f}  collisions={rate_text(call.collisions, n_runs)}"
                      + (f"  events={rate_text(safe.events, n_runs)} {'met' if safe.feasible else 'missed'}"
                         if safe is not None else "") + f"  ({tag})",
                      markup=False, soft_wrap=True)

    with Runner(jobs, executor, scheduler) as runner:
        frame = tuning.tune(setup, out, resume, runner, on_call, seed=mset.seed, config={
            "movements_file": str(movements) if movements else None, "count": len(mset),
            "movement_settings": mset.settings.model_dump()})
    summary = tuning.tuning_summary(frame, cfg, controller)
    if summary.safe is not None and not summary.safe.best_feasible:
        log.warning(f"no call met the safety bound: best.yaml holds the least infeasible call of {len(frame)}")
    best = summary.best
    console.print(f"best: N={best.N}, S={best.S:.3g}, eps_ub={best.eps_ub:.3g} "
                  f"(cost {summary.best_cost:.4f}, call {summary.best_call}) -> {out}/best.yaml", markup=False)


# --------------------------------------------------------------------------- reproduce


@app.command("reproduce")
def reproduce_cmd(
    out: Path = typer.Option(Path("results/paper"), "--out", help="Output folder."),
    pipeline: Path | None = typer.Option(None, "--pipeline", help="Pipeline YAML (default experiments/paper.yaml)."),
    quick: bool = opt.Quick,
    jobs: int = opt.Jobs,
    executor: str = opt.Executor,
    scheduler: str | None = opt.Scheduler,
) -> None:
    """A pipeline (default the paper's): tune its controllers, evaluate them, run the study and factorial, as its stages say."""
    from igtbench.experiments.paper import reproduce
    from igtbench.experiments.pipeline_config import load_pipeline
    from igtbench.folder import check_out_dir

    check_jobs(jobs, executor, scheduler)
    load_pipeline(pipeline, quick)
    check_out_dir(out, "reproduce")
    with Runner(jobs, executor, scheduler) as runner:
        summary = reproduce(out, pipeline, quick, runner, say=lambda m: console.print(m, markup=False, soft_wrap=True))
    print((out / "README.md").read_text())
    console.print(f"done in {summary.wall_time_s / 60:.1f} min -> {out}/", markup=False)
