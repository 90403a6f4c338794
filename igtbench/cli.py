"""The ``igtbench`` command line. Only this module wires the parts together."""

from __future__ import annotations

import contextlib
import logging
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Optional

import numpy as np
import typer
from pydantic import ValidationError
from rich.console import Console
from rich.table import Table

from igtbench.config import ConfigError
from igtbench.parallel import Runner

app = typer.Typer(add_completion=False, no_args_is_help=True, help="MPC collision avoidance with predicted closest points (C-arm benchmark).")
robot_app = typer.Typer(no_args_is_help=True, help="Inspect the robot model and scenario.")
app.add_typer(robot_app, name="robot")
console = Console()

RobotOpt = typer.Option(None, "--robot", help="Robot YAML (default configs/robot/carm.yaml).")
ScenarioOpt = typer.Option(None, "--scenario", help="Scenario YAML (default configs/scenario/clinical.yaml; configs/scenario/table.yaml with configs/robot/carm_sid_max.yaml is the table-only scene).")
BaselineParamsOpt = typer.Option(None, "--baseline-params", help="Baseline parameters YAML (default: paper).")
PredictiveParamsOpt = typer.Option(None, "--predictive-params", help="Predictive parameters YAML (default: paper).")
MetricsConfigOpt = typer.Option(None, "--metrics-config", help="Metrics config (default configs/metrics.yaml).")
JobsOpt = typer.Option(0, "--jobs", help="Worker processes (0: one per core).")
ExecutorOpt = typer.Option("local", "--executor", help="local (processes) or dask.")
SchedulerOpt = typer.Option(None, "--scheduler", help="Dask scheduler address (default: a local cluster).")


def _parse_q(text: str | None, n: int, default: np.ndarray) -> np.ndarray:
    if text is None:
        return default
    try:
        q = np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise ConfigError(f"--q: expected {n} comma-separated numbers, got '{text}'") from None
    if q.shape != (n,):
        raise ConfigError(f"--q: expected {n} comma-separated numbers, got {q.size}")
    return q


def _check_jobs(jobs: int, executor: str = "local") -> None:
    from igtbench.parallel import EXECUTORS

    if jobs < 0:
        raise ConfigError(f"--jobs: must be >= 0, got {jobs}")
    if jobs > 256:
        raise ConfigError(f"--jobs: at most 256 worker processes, got {jobs}")
    if executor not in EXECUTORS:
        raise ConfigError(f"--executor: must be one of {', '.join(EXECUTORS)}, got '{executor}'")


@contextlib.contextmanager
def _progress(label: str, total: int, completed: int = 0) -> Iterator[Callable[[str], None]]:
    """A progress bar over runs; yields the function to call, with a line about it, as each run finishes."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    with Progress(TextColumn(f"[bold]{label}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  TimeRemainingColumn(), TextColumn("{task.fields[last]}"), console=console) as bar:
        task = bar.add_task(label, total=total, completed=completed, last="")
        yield lambda text: bar.update(task, advance=1, last=text)


def _check_segments(mset, sample_times_s: dict[str, float], source: str) -> None:
    """Every step input must last at least one sample of every controller (name -> its ts_s)."""
    for name, ts in sample_times_s.items():
        if mset.settings.segment_duration_s < ts:
            raise ConfigError(f"{source}: settings.segment_duration_s: {mset.settings.segment_duration_s:g} s is shorter "
                              f"than the {name} controller's sample time ts_s = {ts:g} s")


# Config fields set by command-line options whose names differ from the field's.
OPTION_NAMES = {"n_initial_points": "--initial-points", "segment_duration_s": "--segment-s",
                "speed_max_rad_s": "--speed-max"}


def _option_error(err: ValidationError) -> ConfigError:
    e = err.errors()[0]
    field = str(e["loc"][0]) if e["loc"] else ""
    option = OPTION_NAMES.get(field, "--" + field.replace("_", "-"))
    return ConfigError(f"{option}: {e['msg'].removeprefix('Value error, ')}")


def _with_options(cfg, **options):
    """``cfg`` (a config model) with the given command-line values (None: not given), validated."""
    given = {k: v for k, v in options.items() if v is not None}
    if not given:
        return cfg
    try:
        return type(cfg).model_validate(cfg.model_dump() | given)
    except ValidationError as err:
        raise _option_error(err) from None


# --------------------------------------------------------------------------- robot


@robot_app.command("show")
def robot_show(
    out: Path = typer.Option(..., "--out", help="PNG file to write."),
    robot: Optional[Path] = RobotOpt,
    scenario: Optional[Path] = ScenarioOpt,
    q: Optional[str] = typer.Option(None, "--q", help="Configuration Q1,Q2,Q3 in rad (default: start pose)."),
) -> None:
    """Draw the hulls coloured by link, the obstacles, and each link's closest points."""
    from igtbench.io import check_out_file
    from igtbench.plots import robot_figure, save
    from igtbench.world import load_world

    check_out_file(out, (".png", ".pdf", ".svg"))
    world = load_world(robot, scenario)
    qv = _parse_q(q, world.robot.n_joints, world.scenario.start_q)
    if not world.robot.within_limits(qv):
        raise ConfigError(f"--q: {qv.tolist()} is outside the joint limits")
    save(robot_figure(world, qv), out)
    console.print(f"wrote {out} (minimum distance {world.distances.min_distance(qv):.4f} m)")


@robot_app.command("check")
def robot_check(robot: Optional[Path] = RobotOpt, scenario: Optional[Path] = ScenarioOpt) -> None:
    """Print links, hulls, vertices, limits and the minimum distance at the start pose."""
    from igtbench.world import load_world

    world = load_world(robot, scenario)
    r, s = world.robot, world.scenario
    q0 = s.start_q
    hd = world.distances.hull_distances(q0)
    lim = Table(title=f"robot '{r.name}': joints")
    for col in ("joint", "axis", "q range [rad]", "v max [rad/s]", "a max [rad/s^2]", "j max [rad/s^3]"):
        lim.add_column(col)
    for j, name in enumerate(r.joint_names):
        lim.add_row(
            name, str(np.round(r.axes[j], 3).tolist()),
            f"[{r.limits.q_min[j]:.3g}, {r.limits.q_max[j]:.3g}]",
            f"{r.limits.v_max[j]:.3g}", f"{r.limits.a_max[j]:.3g}", f"{r.limits.j_max[j]:.3g}",
        )
    console.print(lim)
    hulls = Table(title=f"hulls at the start pose {q0.tolist()} (scenario '{s.name}')")
    for col in ("link", "hull", "vertices", "distance [m]", "nearest obstacle"):
        hulls.add_column(col)
    for h, hull in enumerate(r.hulls):
        hulls.add_row(
            r.link_names[hull.link_index], hull.name.split("/", 1)[1], str(len(hull.mesh.vertices)),
            f"{hd.distance_m[h]:.4f}", s.obstacle_names[hd.obstacle_index[h]],
        )
    console.print(hulls)
    obs = Table(title="obstacles")
    obs.add_column("obstacle")
    obs.add_column("vertices")
    for name, mesh in zip(s.obstacle_names, s.meshes):
        obs.add_row(name, str(len(mesh.vertices)))
    console.print(obs)
    i = int(np.argmin(hd.distance_m))
    sid = r.spec.source_image_distance
    if sid is not None:
        console.print(f"source-image distance: {sid.value_m:.3f} m (range {sid.range_m[0]:.3f}-{sid.range_m[1]:.3f} m; "
                      f"'{sid.link}' hulls moved {sid.value_m - sid.nominal_m:+.3f} m from their nominal {sid.nominal_m:.3f} m)",
                      markup=False)
    console.print(
        f"end effector: {r.link_names[r.ee_link]}; {len(r.link_names)} links, {len(r.hulls)} hulls, "
        f"{len(s.meshes)} obstacles\nminimum distance at the start pose: {hd.distance_m[i]:.4f} m "
        f"({r.hulls[i].name} to {s.obstacle_names[hd.obstacle_index[i]]})"
    )


# --------------------------------------------------------------------------- movements


@app.command("movements")
def movements_cmd(
    out: Path = typer.Option(..., "--out", help="YAML file to write."),
    count: int = typer.Option(60, "--count", help="Number of movements."),
    seed: int = typer.Option(2, "--seed", help="Seed of the set (SeedSequence(seed).spawn(count))."),
    speed_max: float = typer.Option(0.25, "--speed-max", help="Components uniform in [-v, v] rad/s."),
    segment_s: float = typer.Option(2.5, "--segment-s", help="Duration of one step input [s]."),
    segments: int = typer.Option(4, "--segments", help="Step inputs per movement."),
    robot: Optional[Path] = RobotOpt,
    scenario: Optional[Path] = ScenarioOpt,
) -> None:
    """Generate random step-input movements and report their challenge rate."""
    from igtbench.io import check_out_file
    from igtbench.movements import MovementSettings, challenge_rate, generate_movements, save_movements
    from igtbench.world import load_world

    check_out_file(out, (".yaml", ".yml"))
    try:
        settings = MovementSettings(segments=segments, segment_duration_s=segment_s, speed_max_rad_s=speed_max)
    except ValidationError as err:
        raise _option_error(err) from None
    world = load_world(robot, scenario)
    mset = generate_movements(count, seed, settings)
    save_movements(mset, out)  # written before the (slower) challenge rate, which only reads it
    with console.status("following every movement with ideal tracking, no avoidance ..."):
        rate, runs = challenge_rate(world, mset)
    d = np.array([r.min_distance_m for r in runs])
    console.print(
        f"wrote {count} movements to {out}\nchallenge rate (ideal tracking without avoidance hits an obstacle): "
        f"{100 * rate:.0f} % ({sum(r.collided for r in runs)}/{count}); samples within 2.5 cm of an obstacle "
        f"(or in it): {100 * np.mean([r.near_share for r in runs]):.0f} %\nclosest approach: "
        f"min {d.min():.3f} m, median {np.median(d):.3f} m, max {d.max():.3f} m"
    )


# --------------------------------------------------------------------------- simulate


@app.command("simulate")
def simulate_cmd(
    controller: str = typer.Option(..., "--controller", help="baseline or predictive."),
    movements: Path = typer.Option(..., "--movements", help="Movement set YAML (igtbench movements)."),
    index: int = typer.Option(0, "--index", help="Movement index in the set."),
    out: Path = typer.Option(..., "--out", help="Output folder."),
    params: Optional[Path] = typer.Option(None, "--params", help="Parameter YAML (default: the paper's Table II)."),
    n: Optional[int] = typer.Option(None, "--N", help="Horizon N (overrides --params)."),
    s: Optional[float] = typer.Option(None, "--S", help="Slack weight S (overrides --params)."),
    eps_ub: Optional[float] = typer.Option(None, "--eps-ub", help="Slack bound eps_ub [m] (overrides --params)."),
    solver: Optional[str] = typer.Option(None, "--solver", help="qpoases (default), osqp, daqp, qrqp, ipopt."),
    robot: Optional[Path] = RobotOpt,
    scenario: Optional[Path] = ScenarioOpt,
    force: bool = typer.Option(False, "--force", help="Overwrite the run in a non-empty --out folder."),
) -> None:
    """Run one controller on one movement; write trajectory.csv, summary.json and plots."""
    from igtbench.controllers import CONTROLLERS, load_params, make_controller
    from igtbench.config import DEFAULT_ROBOT, DEFAULT_SCENARIO
    from igtbench.io import check_out_dir, keep_configs, manifest, write_json
    from igtbench.movements import load_movements
    from igtbench.runs import write_run
    from igtbench.simulator import simulate
    from igtbench.world import load_world

    if controller not in CONTROLLERS:
        raise ConfigError(f"--controller: must be one of {', '.join(CONTROLLERS)}, got '{controller}'")
    prm = load_params(params, controller, N=n, S=s, eps_ub=eps_ub, solver=solver)
    mset = load_movements(movements)
    by_index = {m.index: m for m in mset.movements}
    if index not in by_index:
        raise ConfigError(f"--index: {index} is not in {movements} (indices {min(by_index)}..{max(by_index)})")
    world = load_world(robot, scenario)
    _check_segments(mset, {controller: prm.ts_s}, str(movements))
    check_out_dir(out, "simulate", force, must_be_empty=True)
    try:
        ctrl = make_controller(controller, world, prm)
    except ValueError as err:
        raise ConfigError(f"{params or 'parameters'}: {err}") from None
    from igtbench.mpc import quiet_stdout

    with console.status(f"simulating {controller} on movement {index} ..."), quiet_stdout():
        traj = simulate(world, ctrl, by_index[index])
    summ = write_run(traj, out, prm.distance_lower_bound, prm.eps_ub, {"params": prm.model_dump()})
    digests = keep_configs(out, robot or DEFAULT_ROBOT, scenario or DEFAULT_SCENARIO)
    write_json(out / "manifest.json", manifest(
        {"controller": controller, "params": prm.model_dump(), "movements_file": str(movements), "index": index,
         "robot": str(robot or "default"), "scenario": str(scenario or "default"), **digests},
        seed=mset.seed,
    ))
    console.print(
        f"{controller} on movement {index}: collided={summ['collided']}, min distance {summ['min_distance_m']:.4f} m, "
        f"QP failures {summ['qp_failures']}, {summ['steps']} steps, mean step {summ['mean_step_ms']:.2f} ms -> {out}"
    )


# --------------------------------------------------------------------------- evaluate

EVALUATION_SEED = 2  # the tuning set uses seed 1; the evaluation set must differ


def _params_or_exit(path: Path | None, controller: str):
    from igtbench.controllers import load_params

    return load_params(path, controller)


@app.command("evaluate")
def evaluate_cmd(
    out: Path = typer.Option(..., "--out", help="Output folder."),
    movements: Optional[Path] = typer.Option(None, "--movements", help="Movement set YAML (else --count/--seed)."),
    count: int = typer.Option(60, "--count", help="Number of generated movements."),
    seed: int = typer.Option(EVALUATION_SEED, "--seed", help="Seed of the generated movements."),
    baseline_params: Optional[Path] = BaselineParamsOpt,
    predictive_params: Optional[Path] = PredictiveParamsOpt,
    metrics_config: Optional[Path] = MetricsConfigOpt,
    jobs: int = JobsOpt,
    force: bool = typer.Option(False, "--force", help="Overwrite a finished evaluation in --out."),
    executor: str = ExecutorOpt,
    scheduler: Optional[str] = SchedulerOpt,
    robot: Optional[Path] = RobotOpt,
    scenario: Optional[Path] = ScenarioOpt,
) -> None:
    """Run both controllers on the same movements; write metrics, Table III and Fig. 5."""
    import time

    from igtbench import evaluation as ev
    from igtbench.io import check_out_dir
    from igtbench.metrics import load_metrics_config
    from igtbench.movements import generate_movements, load_movements
    from igtbench.world import load_world

    _check_jobs(jobs, executor)
    started = time.time()
    mcfg = load_metrics_config(metrics_config)
    params = {"baseline": _params_or_exit(baseline_params, "baseline"),
              "predictive": _params_or_exit(predictive_params, "predictive")}
    load_world(robot, scenario)  # validate the files before starting workers
    mset = load_movements(movements) if movements else generate_movements(count, seed)
    _check_segments(mset, {c: p.ts_s for c, p in params.items()}, str(movements or "--count/--seed"))
    check_out_dir(out, "evaluation", force)
    spec = ev.EvaluationSpec(
        robot=str(robot) if robot else None, scenario=str(scenario) if scenario else None,
        movements=ev.movement_records(mset.movements),
        params={c: p.model_dump() for c, p in params.items()}, d_min_m=mcfg.d_min_m,
    )
    with _progress("evaluate", 2 * len(mset), 0 if force else ev.finished_runs(out)) as advance:
        def on_done(r: dict) -> None:
            advance(f"{r['controller']} #{r['movement']}: d_ob {r['d_ob_m']:.3f} m")

        with Runner(jobs, executor, scheduler) as runner:
            ev.run_evaluation(out, spec, runner, mset.seed, force, on_done=on_done, config={
                "metrics": mcfg.model_dump(), "movements_file": str(movements) if movements else None,
                "count": len(mset), "movement_settings": mset.settings.model_dump()})
    print((out / "table.md").read_text())
    console.print(f"wrote {out}/ (metrics.csv, table.csv/md/tex, prediction_error.csv/png, manifest.json) "
                  f"in {time.time() - started:.0f} s")


@app.command("study")
def study_cmd(
    out: Path = typer.Option(..., "--out", help="Output folder."),
    participants: Optional[int] = typer.Option(None, "--participants", help="Simulated participants (default: config's, 21)."),
    trials: Optional[int] = typer.Option(None, "--trials", help="Trials per participant and controller (default: config's, 6)."),
    seed: Optional[int] = typer.Option(None, "--seed", help="Seed of the population and targets (default: config's)."),
    config: Optional[Path] = typer.Option(None, "--config", help="Study config (default configs/study.yaml)."),
    baseline_params: Optional[Path] = BaselineParamsOpt,
    predictive_params: Optional[Path] = PredictiveParamsOpt,
    metrics_config: Optional[Path] = MetricsConfigOpt,
    jobs: int = JobsOpt,
    force: bool = typer.Option(False, "--force", help="Overwrite a finished study in --out."),
    executor: str = ExecutorOpt,
    scheduler: Optional[str] = SchedulerOpt,
) -> None:
    """Virtual-operator study: simulated participants drive both controllers to targets (Table III, VR rows)."""
    from igtbench.evaluation import finished_runs
    from igtbench.metrics import load_metrics_config
    from igtbench.operators import load_study_config
    from igtbench.paper import REFERENCE
    from igtbench.config import read_yaml
    from igtbench.study import run_study
    from igtbench.world import load_world

    from igtbench.io import check_out_dir

    _check_jobs(jobs, executor)
    cfg = load_study_config(config)
    cfg = _with_options(cfg, participants=participants, trials=trials, seed=seed)
    mcfg = load_metrics_config(metrics_config)
    params = {"baseline": _params_or_exit(baseline_params, "baseline").model_dump(),
              "predictive": _params_or_exit(predictive_params, "predictive").model_dump()}
    world = load_world()
    check_out_dir(out, "study", force)
    reference = read_yaml(REFERENCE)["table_iii_vr"]["collisions_pct"]
    with _progress("study", 2 * cfg.participants * cfg.trials, 0 if force else finished_runs(out)) as advance:
        def on_done(r: dict) -> None:
            advance(f"{r['controller']} P{r['participant']} T{r['trial']}: "
                    f"{'collided' if r['collided'] else 'clear'}, {'reached' if r['reached'] else 'not reached'}")

        with Runner(jobs, executor, scheduler) as runner:
            run_study(out, world, cfg, params, mcfg.d_min_m, runner, force, on_done, reference,
                      {"metrics": mcfg.model_dump()})
    print((out / "table.md").read_text())
    print((out / "collisions.md").read_text())
    console.print(f"wrote {out}/ (trials.csv, metrics.csv, table.*, collisions.*, prediction_error.*, manifest.json)",
                  markup=False)


@app.command("report")
def report_cmd(run_dir: Path = typer.Argument(..., help="Folder written by igtbench evaluate (or teleop --study).")) -> None:
    """Rebuild Table III and Fig. 5 from metrics.csv and prediction_error.csv (a human study: from its trials)."""
    from igtbench.evaluation import report_from_dir
    from igtbench.io import folder_kind

    if (folder_kind(run_dir) or ("",))[0] == "human-study":  # igtbench teleop --study
        from igtbench.teleop.study import report

        report(run_dir)
        print((run_dir / "table.md").read_text())
        print((run_dir / "collisions.md").read_text())
        return
    report_from_dir(run_dir)
    print((run_dir / "table.md").read_text())


@app.command("ablate")
def ablate_cmd(
    out: Path = typer.Option(..., "--out", help="Output folder."),
    config: Optional[Path] = typer.Option(None, "--config", help="Ablation config (default experiments/ablation.yaml)."),
    quick: bool = typer.Option(False, "--quick", help="The config's small 'quick' sizes (a smoke run)."),
    metrics_config: Optional[Path] = MetricsConfigOpt,
    jobs: int = JobsOpt,
    force: bool = typer.Option(False, "--force", help="Overwrite a finished ablation in --out."),
    executor: str = ExecutorOpt,
    scheduler: Optional[str] = SchedulerOpt,
) -> None:
    """Equal-margin ablation: every controller variant at the same N and S over eps_ub, per scene."""
    from igtbench.ablation import check_scenes, n_runs, run_ablation
    from igtbench.evaluation import finished_runs
    from igtbench.io import check_out_dir
    from igtbench.metrics import load_metrics_config

    _check_jobs(jobs, executor)
    mcfg = load_metrics_config(metrics_config)
    check_scenes(config)
    check_out_dir(out, "ablation", force)
    with _progress("ablate", n_runs(config, quick), 0 if force else finished_runs(out)) as advance:
        def on_done(r: dict) -> None:
            advance(f"{r['scene']} {r['variant']} eps_ub {r['eps_ub']:g} #{r['movement']}")

        with Runner(jobs, executor, scheduler) as runner:
            run_ablation(out, config, quick, mcfg.d_min_m, runner, force, on_done)
    print((out / "ablation.md").read_text())
    console.print(f"wrote {out}/ (runs.csv, ablation.csv/md/tex/png, manifest.json)", markup=False)


# --------------------------------------------------------------------------- tune

TUNING_SEED = 1


@app.command("tune")
def tune_cmd(
    controller: str = typer.Option(..., "--controller", help="baseline or predictive."),
    out: Path = typer.Option(..., "--out", help="Output folder."),
    movements: Optional[Path] = typer.Option(None, "--movements", help="Tuning movements YAML (else --count/--seed)."),
    count: int = typer.Option(30, "--count", help="Number of generated tuning movements."),
    seed: int = typer.Option(TUNING_SEED, "--seed", help="Seed of the generated tuning movements."),
    calls: Optional[int] = typer.Option(None, "--calls", help="Objective evaluations (default: the config's, 40)."),
    n_initial: Optional[int] = typer.Option(None, "--initial-points", help="Random initial points (default: config's)."),
    config: Optional[Path] = typer.Option(None, "--config", help="Tuning config (default configs/tuning.yaml)."),
    metrics_config: Optional[Path] = MetricsConfigOpt,
    jobs: int = JobsOpt,
    executor: str = ExecutorOpt,
    scheduler: Optional[str] = SchedulerOpt,
    resume: bool = typer.Option(False, "--resume", help="Continue an interrupted tune in --out."),
    robot: Optional[Path] = RobotOpt,
    scenario: Optional[Path] = ScenarioOpt,
) -> None:
    """Tune N, S and eps_ub of one controller by Bayesian optimisation (Table II)."""
    from igtbench import tuning
    from igtbench.controllers import CONTROLLERS
    from igtbench.evaluation import movement_records
    from igtbench.io import check_out_dir
    from igtbench.metrics import load_metrics_config
    from igtbench.movements import generate_movements, load_movements
    from igtbench.world import load_world

    if controller not in CONTROLLERS:
        raise ConfigError(f"--controller: must be one of {', '.join(CONTROLLERS)}, got '{controller}'")
    _check_jobs(jobs, executor)
    cfg = tuning.load_tuning_config(config)
    cfg = _with_options(cfg, calls=calls, n_initial_points=n_initial)
    mcfg = load_metrics_config(metrics_config)
    load_world(robot, scenario)
    mset = load_movements(movements) if movements else generate_movements(count, seed)
    ts = tuning.params_for([cfg.search.N.low, cfg.search.S.low, cfg.search.eps_ub.low], cfg.fixed)["ts_s"]
    _check_segments(mset, {controller: ts}, str(movements or "--count/--seed"))
    check_out_dir(out, "tune")
    setup = tuning.TuneSetup(controller, cfg, mcfg, movement_records(mset.movements),
                             str(robot) if robot else None, str(scenario) if scenario else None)

    def on_call(i: int, row: dict, replayed: bool) -> None:
        tag = "replayed" if replayed else f"{row['wall_time_s']:.0f} s"
        console.print(f"call {i + 1:>3}/{cfg.calls}  N={row['N']:>2}  S={row['S']:.3g}  eps_ub={row['eps_ub']:.3g}  "
                      f"cost={row['cost']:.4f}  collisions={row['collisions']}  ({tag})", markup=False, soft_wrap=True)

    with Runner(jobs, executor, scheduler) as runner:
        frame = tuning.tune(setup, out, resume, runner, on_call, seed=mset.seed, config={
            "movements_file": str(movements) if movements else None, "count": len(mset),
            "movement_settings": mset.settings.model_dump()})
    summary = tuning.tuning_summary(frame, cfg, controller)
    console.print(f"best: N={summary['best']['N']}, S={summary['best']['S']:.3g}, eps_ub={summary['best']['eps_ub']:.3g} "
                  f"(cost {summary['best_cost']:.4f}, call {summary['best_call']}) -> {out}/best.yaml", markup=False)


# --------------------------------------------------------------------------- reproduce


@app.command("reproduce")
def reproduce_cmd(
    out: Path = typer.Option(Path("results/paper"), "--out", help="Output folder."),
    pipeline: Optional[Path] = typer.Option(None, "--pipeline", help="Pipeline YAML (default experiments/paper.yaml)."),
    quick: bool = typer.Option(False, "--quick", help="Run the pipeline's small 'quick' sizes."),
    jobs: int = JobsOpt,
    executor: str = ExecutorOpt,
    scheduler: Optional[str] = SchedulerOpt,
) -> None:
    """The paper's pipeline: tune both controllers, evaluate them, write Tables II/III and Fig. 5."""
    from igtbench.io import check_out_dir
    from igtbench.paper import load_pipeline, reproduce

    _check_jobs(jobs, executor)
    load_pipeline(pipeline, quick)
    check_out_dir(out, "reproduce")
    with Runner(jobs, executor, scheduler) as runner:
        summary = reproduce(out, pipeline, quick, runner, say=lambda m: console.print(m, markup=False, soft_wrap=True))
    print((out / "README.md").read_text())
    console.print(f"done in {summary['wall_time_s'] / 60:.1f} min -> {out}/", markup=False)


@app.command("view")
def view_cmd(
    run_dir: Path = typer.Argument(..., help="Folder of igtbench simulate, evaluate or study."),
    out: Path = typer.Option(..., "--out", help="HTML file to write (self-contained, opens offline)."),
    movement: Optional[int] = typer.Option(None, "--movement", "--trial", help="Movement (or trial index) of an evaluate/study folder, or drive of a teleop folder (default: the first; a teleop folder's last)."),
    controller: str = typer.Option("predictive", "--controller", help="Controller of an evaluate/study folder."),
    gif: bool = typer.Option(False, "--gif", help="Also write a short GIF next to the HTML file (same name, .gif)."),
    max_frames: int = typer.Option(200, "--max-frames", help="Samples shown in the HTML animation at most."),
) -> None:
    """Replay a run in 3-D: hulls, table, current and predicted closest points, distance; play / pause / scrub."""
    from igtbench.viewer import load_replay, write_gif, write_html

    if max_frames < 2:
        raise ConfigError(f"--max-frames: must be at least 2, got {max_frames}")
    from igtbench.io import check_out_file

    check_out_file(out, (".html", ".htm"))
    with console.status("loading the run ..."):
        replay = load_replay(run_dir, movement, controller)
    with console.status(f"writing {out} ..."):
        write_html(replay, out, max_frames)
    console.print(f"wrote {out} ({len(replay.q)} samples, {len(replay.world.robot.hulls)} hulls)", markup=False)
    if gif:
        path = out.with_suffix(".gif")
        with console.status(f"writing {path} ..."):
            write_gif(replay, path)
        console.print(f"wrote {path}", markup=False)


@app.command("bench")
def bench_cmd(
    out: Path = typer.Option(Path("results/bench"), "--out", help="Output folder (bench.json, bench.md)."),
    quick: bool = typer.Option(False, "--quick", help="Fewer movements and steps."),
) -> None:
    """Time the control step: breakdown, IPOPT NLP reference, bare floor, scaling."""
    from igtbench.bench import bench_markdown, run_bench, write_bench
    from igtbench.io import check_out_dir

    check_out_dir(out, "bench")
    res = run_bench(quick, say=lambda m: console.print(m, markup=False))
    write_bench(res, out)
    print(bench_markdown(res))
    console.print(f"wrote {out}/bench.json and bench.md", markup=False)


@app.command("teleop")
def teleop_cmd(
    controller: str = typer.Option("predictive", "--controller", help="baseline or predictive (free driving)."),
    robot: Optional[Path] = RobotOpt,
    scenario: Optional[Path] = ScenarioOpt,
    params: Optional[Path] = typer.Option(None, "--params", help="Parameter YAML (default: the paper's Table II)."),
    port: int = typer.Option(8000, "--port", help="TCP port (0: any free one)."),
    host: str = typer.Option("127.0.0.1", "--host", help="Address to listen on (default: this machine only)."),
    out: Optional[Path] = typer.Option(None, "--out", help="Folder to record drives in (study: the study folder)."),
    study: Optional[Path] = typer.Option(None, "--study", help="Study config (e.g. configs/study.yaml): run the user study."),
    participant: Optional[str] = typer.Option(None, "--participant", help="Participant ID (study mode)."),
    baseline_params: Optional[Path] = BaselineParamsOpt,
    predictive_params: Optional[Path] = PredictiveParamsOpt,
    speed_max: float = typer.Option(0.25, "--speed-max", help="Full stick = this detector angular velocity per axis [rad/s]."),
) -> None:
    """Drive the C-arm yourself in the browser with the real controller (live, at Ts); or run the user study with a person."""
    from igtbench.teleop.app import run_teleop

    run_teleop(controller, robot, scenario, params, host, port, out, study, participant, baseline_params,
               predictive_params, speed_max, say=lambda m: console.print(m, markup=False, soft_wrap=True))


INTERRUPTED = "interrupted: finished runs are saved; rerun the same command to resume"


def _terminate(signum: int, frame: object) -> None:
    """SIGTERM (a scheduler's or a user's kill) ends the command like Ctrl-C: workers are stopped,
    finished runs stay saved."""
    raise KeyboardInterrupt


def main() -> None:
    """Entry point: bad input (a config error, a bad option, an unusable path) becomes one line on
    stderr and exit status 2; Ctrl-C or SIGTERM exits 130 with the resume hint."""
    import signal

    try:  # typer >= 0.25 carries its own click
        from typer._click.exceptions import ClickException, NoArgsIsHelpError
    except ImportError:  # pragma: no cover - older typer on the stock click
        from click.exceptions import ClickException, NoArgsIsHelpError

    logging.basicConfig(level=logging.WARNING, format="%(levelname)s: %(message)s")
    signal.signal(signal.SIGTERM, _terminate)
    try:
        # Not standalone: errors reach the handlers below. typer turns a KeyboardInterrupt into
        # the return value 130 (and an explicit exit into its code).
        code = app(standalone_mode=False)
        if code == 130:
            raise KeyboardInterrupt
        if isinstance(code, int) and code != 0:
            sys.exit(code)
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)
    except (KeyboardInterrupt, typer.Abort):
        print(INTERRUPTED, file=sys.stderr)
        sys.exit(130)
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except NoArgsIsHelpError as exc:
        exc.show()
        sys.exit(0)
    except ClickException as exc:  # a bad or missing option, an unknown command: one line
        print(f"error: {exc.format_message()}", file=sys.stderr)
        sys.exit(2)
    except OSError as exc:  # e.g. a path too long, a full disk: name the file, no traceback
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"error: {where}{exc.strerror or exc}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
