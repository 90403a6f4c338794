"""The paper's whole pipeline: tune both controllers, evaluate them, compare with the paper.

Described by ``experiments/paper.yaml``; every stage checkpoints (tunes resume, the evaluation
resumes), so rerunning an interrupted ``make reproduce-paper`` finishes only what is missing.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

import pandas as pd
from pydantic import Field, field_validator, model_validator

from igtbench.config import ConfigError, StrictModel, load_model, parse_model, read_yaml
from igtbench.control.controllers import ControllerParams
from igtbench.control.registry import BUILT_IN, entry
from igtbench.defaults import EXPERIMENTS_DIR
from igtbench.experiments.ablation import (
    ABLATION,
    ablation_finished,
    check_scenes,
    n_runs,
    rebuild_report,
    run_ablation,
)
from igtbench.experiments.bench import BenchScene, table_scene
from igtbench.experiments.evaluation import (
    EVALUATION,
    EvaluationSpec,
    build_report,
    movement_records,
    run_evaluation,
    run_keys,
)
from igtbench.experiments.margins import StartClearance, check_start_outside_margins, start_clearance
from igtbench.experiments.metrics import METRICS, REGISTRY, load_metrics_config
from igtbench.experiments.parallel import Runner
from igtbench.experiments.stats import rate_text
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
    fit_to_clearance,
    load_tuning_config,
    search_margins,
    tune,
    tuning_summary,
)
from igtbench.folder import RunFolder, Stage
from igtbench.io import manifest, portable_path, write_atomic, write_json
from igtbench.limits import at_most
from igtbench.model.world import World, load_world
from igtbench.report.tables import Table, sci
from igtbench.sim.movements import MovementSettings, generate_movements
from igtbench.sim.operators import StudyConfig, choose_targets, load_study_config

DEFAULT_PIPELINE = EXPERIMENTS_DIR / "paper.yaml"
DEFAULT_FACTORIAL = EXPERIMENTS_DIR / "factorial.yaml"
REFERENCE = EXPERIMENTS_DIR / "paper_reference.yaml"


Count = Annotated[int, Field(ge=1), at_most("MAX_MOVEMENTS")]
Seed = Annotated[int, Field(ge=0), at_most("MAX_SEED")]
Calls = Annotated[int, Field(ge=1), at_most("MAX_TUNING_CALLS")]


class TuningSize(StrictModel):
    count: Count = 30
    seed: Seed = 1  # of the tuning movements
    calls: Calls = 40
    n_initial_points: Calls = 10
    # Weight of t_c in the tuning cost, replacing configs/metrics.yaml's (None keeps it); see
    # experiments/paper.yaml for why the pipeline sets 0.
    t_c_weight: Annotated[float, Field(ge=0.0), at_most("MAX_COST_FACTOR")] | None = None
    # One tune per optimiser seed (skopt's random_state) and per horizon setting, so that Table II
    # shows how far the optimum moves between seeds.
    bo_seeds: list[Seed] = Field(default_factory=lambda: [0], min_length=1, max_length=10)
    fixed_N: Annotated[int, Field(ge=2, le=200)] | None = 16  # tune S and eps_ub at this N (the paper's); None: not
    free_N: bool = True  # also tune N (within configs/tuning.yaml's search bounds)

    @model_validator(mode="after")
    def _initial_within_calls(self) -> TuningSize:
        if self.n_initial_points > self.calls:
            raise ValueError(f"n_initial_points ({self.n_initial_points}) exceeds calls ({self.calls}): "
                             "the optimiser would never fit its model")
        if self.fixed_N is None and not self.free_N:
            raise ValueError("fixed_N is null and free_N false: no tune left to run")
        if len(set(self.bo_seeds)) != len(self.bo_seeds):
            raise ValueError(f"bo_seeds: {self.bo_seeds} lists a seed twice")
        return self

    def runs(self, controllers: tuple[str, ...]) -> list[TuneRun]:
        """Every tune, controller by controller: the fixed-N ones first (the evaluation's)."""
        horizons = ([self.fixed_N] if self.fixed_N is not None else []) + ([None] if self.free_N else [])
        return [TuneRun(c, n, seed) for c in controllers for n in horizons for seed in self.bo_seeds]


@dataclass(frozen=True)
class TuneRun:
    """One tune of the pipeline: a controller, N fixed (or None: searched), an optimiser seed."""

    controller: str
    horizon: int | None
    bo_seed: int

    @property
    def setting(self) -> str:
        return "N free" if self.horizon is None else f"N = {self.horizon}"

    @property
    def folder(self) -> str:
        return f"tune_{self.controller}_{'Nfree' if self.horizon is None else f'N{self.horizon}'}_bo{self.bo_seed}"

    def config(self, base: TuningConfig) -> TuningConfig:
        """``base`` with this run's optimiser seed, and N held at its value (the initial points
        moved to it) when fixed."""
        data: dict[str, Any] = {**base.model_dump(), "random_state": self.bo_seed}
        if self.horizon is not None:
            data["search"]["N"] = {"low": self.horizon, "high": self.horizon}
            data["initial_points"] = {c: [[self.horizon, *p[1:]] for p in pts] for c, pts in data["initial_points"].items()}
        return TuningConfig.model_validate(data)


class EvaluationSize(StrictModel):
    count: Count = 60
    seed: Seed = 2


class StudySize(StrictModel):
    participants: Annotated[int, Field(ge=2), at_most("MAX_PARTICIPANTS")] = 21
    trials: Annotated[int, Field(ge=1), at_most("MAX_TRIALS")] = 6
    seed: Seed = 3
    config: str | None = None  # the study config, relative to the pipeline file (default configs/study.yaml)


class FactorialStage(StrictModel):
    """The paired factorial of the point models (igtbench/experiments/ablation.py and factorial.py):
    its design is in its own config, whose ``quick`` sizes a quick pipeline uses."""

    run: bool = True
    config: str | None = None  # relative to the pipeline file; default experiments/factorial.yaml
    count: Count | None = None  # paired movements per cell (default: the config's)
    quick: bool = False  # run the config's quick sizes (a quick pipeline always does)


class SceneFiles(StrictModel):
    """Robot and scenario files, relative to the pipeline file."""

    robot: str
    scenario: str


class QuickSizes(StrictModel):
    tuning: dict[str, Any] = Field(default_factory=dict)
    evaluation: dict[str, int] = Field(default_factory=dict)
    study: dict[str, int] = Field(default_factory=dict)


class Pipeline(StrictModel):
    # The controllers every stage runs (registered ones with N, S and eps_ub: they are tuned).
    controllers: list[str] = Field(default_factory=lambda: list(BUILT_IN), min_length=1)
    scene: SceneFiles | None = None  # every stage's scene but the factorial's (default: the clinical one)
    movements: MovementSettings = Field(default_factory=MovementSettings)  # of the tuning and evaluation sets
    tuning: TuningSize
    evaluation: EvaluationSize
    study: StudySize = Field(default_factory=StudySize)
    factorial: FactorialStage = Field(default_factory=FactorialStage)
    quick: QuickSizes = Field(default_factory=QuickSizes)

    @field_validator("controllers")
    @classmethod
    def _tunable(cls, names: list[str]) -> list[str]:
        from igtbench.control.registry import names as registered

        for n in names:
            if n not in registered():
                raise ValueError(f"'{n}' is not a registered controller ({', '.join(registered())})")
            if not entry(n).tunable:
                raise ValueError(f"'{n}' has no N, S and eps_ub to tune")
        if len(set(names)) != len(names):
            raise ValueError(f"{names} names a controller twice")
        return names

    def sized(self, quick: bool, source: str = "pipeline") -> Pipeline:
        if not quick:
            return self
        data = self.model_dump() | {"tuning": self.tuning.model_dump() | self.quick.tuning,
                                    "evaluation": self.evaluation.model_dump() | self.quick.evaluation,
                                    "study": self.study.model_dump() | self.quick.study}
        return parse_model(Pipeline, data, f"{source} (with its quick sizes)")


def load_pipeline(path: Path | str | None = None, quick: bool = False) -> Pipeline:
    """The pipeline, at its quick sizes if asked; every bad value is one line naming the file."""
    return load_model(Pipeline, path or DEFAULT_PIPELINE).sized(quick, str(path or DEFAULT_PIPELINE))


def scene_files(pipe: Pipeline, source: Path | str | None = None) -> tuple[str | None, str | None]:
    """The robot and scenario files of the pipeline's scene (``source``: its file, which the
    paths are relative to), as portable paths; (None, None) for the default scene."""
    if pipe.scene is None:
        return None, None
    base = Path(source or DEFAULT_PIPELINE).resolve().parent
    return portable_path(base / pipe.scene.robot), portable_path(base / pipe.scene.scenario)


# The benchmark's scenes (igtbench bench --scene). "paper" (the default): the paper's
# conditions, the scene and the calibrated movements of the pipeline, where both controllers work
# near the table. "table": the table-only scene with the default movements, to compare with
# benchmarks of earlier versions.
BENCH_SCENES = ("paper", "table")


def bench_scene(name: str = "paper") -> BenchScene:
    """The benchmark scene ``name`` (one of :data:`BENCH_SCENES`)."""
    if name == "table":
        return table_scene()
    if name != "paper":
        raise ConfigError(f"--scene: unknown bench scene '{name}' (choose {', '.join(BENCH_SCENES)})")
    pipe = load_pipeline()
    robot, scenario = scene_files(pipe)
    mv = pipe.movements
    return BenchScene("paper", f"the paper scene (experiments/paper.yaml), its movements ({mv.segments} x "
                      f"{mv.segment_duration_s:g} s, +-{mv.speed_max_rad_s:g} rad/s)", robot, scenario, mv)


def table_ii(summaries: dict[str, dict[str, Any]], runs: list[TuneRun], reference: dict[str, Any]) -> pd.DataFrame:
    """One row per controller and horizon setting (N fixed, N free): the best parameters over the
    optimiser seeds, their cost, and the spread (min, max) of each over the seeds."""
    rows = []
    groups: dict[tuple[str, str], list[TuneRun]] = {}
    for r in runs:
        groups.setdefault((r.controller, r.setting), []).append(r)
    for (c, setting), group in groups.items():
        ss = [summaries[r.folder] for r in group]
        best = min(ss, key=lambda x: x["best_cost"])
        ref = reference["table_ii"][c]
        row: dict[str, Any] = {"controller": c, "tuned_with": setting, "bo_seeds": len(ss),
                               "best_bo_seed": group[ss.index(best)].bo_seed, "N": best["best"]["N"],
                               "S": best["best"]["S"], "eps_ub_m": best["best"]["eps_ub"], "cost": best["best_cost"]}
        for name, key in (("N", "N"), ("S", "S"), ("eps_ub_m", "eps_ub")):
            values = [x["best"][key] for x in ss]
            row[f"{name}_min"], row[f"{name}_max"] = min(values), max(values)
        row["cost_min"], row["cost_max"] = min(x["best_cost"] for x in ss), max(x["best_cost"] for x in ss)
        row["at_bound"] = ", ".join(sorted({b for x in ss for b in x.get("at_bound", [])}))
        rows.append(row | {"paper_N": ref["N"], "paper_S": ref["S"], "paper_eps_ub_m": ref["eps_ub"]})
    return pd.DataFrame(rows)


def _span(lo: float, hi: float, fmt: Callable[[float], str]) -> str:
    return fmt(lo) if fmt(lo) == fmt(hi) else f"{fmt(lo)}-{fmt(hi)}"


def _table_ii(t: pd.DataFrame) -> Table:
    table = Table(["controller", "tuned with", "N", "S", "eps_ub [m]", "cost", "over the BO seeds: N / S / eps_ub / cost",
                   "best at a search bound"],
                  title="Table II: tuned MPC parameters (ours, the best of the optimiser seeds; the paper's in brackets)",
                  caption="Optimized MPC parameters (paper's values in brackets); ranges over the optimiser seeds.",
                  align="c", latex_header=["Method", "tuned with", "$N$ [-]", "$S$ [-]", "$\\epsilon_{ub}$ [m]", "cost",
                                           "range over seeds", "at a bound"])
    for _, r in t.iterrows():
        spread = " / ".join([_span(r.N_min, r.N_max, lambda v: str(int(v))), _span(r.S_min, r.S_max, sci),
                             _span(r.eps_ub_m_min, r.eps_ub_m_max, sci), _span(r.cost_min, r.cost_max, lambda v: f"{v:.3f}")])
        table.add(r.controller, f"{r.tuned_with} ({int(r.bo_seeds)} seeds)", f"{int(r.N)} ({int(r.paper_N)})",
                  f"{sci(r.S)} ({sci(r.paper_S)})", f"{sci(r.eps_ub_m)} ({sci(r.paper_eps_ub_m)})", f"{r.cost:.4f}", spread,
                  r.at_bound or "no")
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
    for c in [c for c in BUILT_IN if c in ref and f"{entry(c).label} mean" in table.index]:
        label = entry(c).label
        switches = f"{table.loc[f'{label} mean', 'point_switches']:.1f}" if "point_switches" in table.columns else ""
        out.add(f"{label}, ours", *[f"{sci(table.loc[f'{label} mean', m])} ({sci(table.loc[f'{label} sd', m])})"
                                    for m in METRICS],
                rate_text(int(table.loc[f"{label} mean", "collisions"]), int(table.loc[f"{label} mean", "movements"])),
                switches)
        out.add(f"{label}, paper", *[f"{sci(ref[c]['mean'][m])} ({sci(ref[c]['sd'][m])})" if m in ref[c]["mean"] else ""
                                     for m in METRICS], "", "")
    return out.markdown()


# The pipeline's folder: each stage in its own subfolder (with its own spec and lock); the pipeline
# itself holds the lock on the top folder and writes the tables there.
PIPELINE = Stage("reproduce", None, ("table_ii.md",), precedence=10, noun="pipeline")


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
    robot: str | None  # the scene's files as the specs keep them (None: the default)
    scenario: str | None
    world: World
    clearance: StartClearance
    tune_set: Any
    eval_set: Any
    scfg: StudyConfig
    factorial_config: Path
    best: dict[str, dict[str, Any]] = field(default_factory=dict)  # controller -> the evaluated parameters
    summaries: dict[str, Any] = field(default_factory=dict)  # tune folder -> its summary
    params: dict[str, dict[str, Any]] = field(default_factory=dict)
    table: pd.DataFrame | None = None
    study_table: pd.DataFrame | None = None
    factorial_md: str = ""

    @property
    def factorial_quick(self) -> bool:
        return self.quick or self.pipe.factorial.quick

    @property
    def tune_runs(self) -> list[TuneRun]:
        return self.pipe.tuning.runs(tuple(self.pipe.controllers))


def _setup(out_dir: Path, pipeline_path: Path | None, quick: bool, runner: Runner, say: Callable[[str], None]) -> PipelineRun:
    """Every stage's inputs, checked before the first call of the first tune: no stage may start
    inside a margin it is going to try."""
    source = Path(pipeline_path or DEFAULT_PIPELINE)
    pipe = load_pipeline(pipeline_path, quick)
    base = source.resolve().parent
    factorial_config = base / pipe.factorial.config if pipe.factorial.config else DEFAULT_FACTORIAL
    if pipe.tuning.seed == pipe.evaluation.seed:
        raise ConfigError(f"{source}: tuning and evaluation seeds must differ")
    if pipe.factorial.run:
        check_stage_seeds(source, pipe, factorial_config)
    robot, scenario = scene_files(pipe, source)
    world = load_world(robot, scenario)
    mcfg = load_metrics_config()
    tune_mcfg = mcfg
    if pipe.tuning.t_c_weight is not None:
        tune_mcfg = mcfg.model_copy(update={"weights": mcfg.weights | {"t_c_ms": pipe.tuning.t_c_weight}})
    cfg = TuningConfig.model_validate(
        load_tuning_config().model_dump() | {"calls": pipe.tuning.calls, "n_initial_points": pipe.tuning.n_initial_points})
    cfg, note = fit_to_clearance(cfg, start_clearance(world).distance_m)
    if note:
        say(note)
    study_file = base / pipe.study.config if pipe.study.config else None
    scfg = parse_model(StudyConfig, load_study_config(study_file).model_dump() | pipe.study.model_dump(exclude={"config"}),
                       f"{source}: study")
    choose_targets(world, scfg)  # an unachievable target clearance, before hours of tuning
    tune_set = generate_movements(pipe.tuning.count, pipe.tuning.seed, pipe.movements)
    for t in pipe.tuning.runs(tuple(pipe.controllers)):
        check_start_outside_margins(world, search_margins(t.config(cfg), t.controller), f"{source}: tuning ({t.folder})")
    clearance = start_clearance(world)
    if pipe.factorial.run:
        check_scenes(factorial_config)
    return PipelineRun(out_dir, pipe, quick, runner, say, read_yaml(REFERENCE), cfg, mcfg, tune_mcfg, robot, scenario,
                       world, clearance, tune_set, generate_movements(pipe.evaluation.count, pipe.evaluation.seed,
                                                                      pipe.movements), scfg, factorial_config)


def stage_seeds(pipe: Pipeline, factorial_config: Path) -> dict[str, int | None]:
    """The movement seed of each stage (the study's: of its population and targets)."""
    from igtbench.experiments.ablation import load_ablation_config

    return {"tuning": pipe.tuning.seed, "evaluation": pipe.evaluation.seed, "study": pipe.study.seed,
            "factorial": load_ablation_config(factorial_config)[0].movements.seed if pipe.factorial.run else None}


def check_stage_seeds(source: Path, pipe: Pipeline, factorial_config: Path) -> None:
    """The factorial's movements are drawn apart from Table III's and the tuning's: a seed of its
    own (the same seed would make its movements the first of the evaluation's)."""
    seeds = stage_seeds(pipe, factorial_config)
    for stage in ("tuning", "evaluation"):
        if seeds["factorial"] == seeds[stage]:
            raise ConfigError(f"{source}: the factorial's movement seed ({factorial_config.name}: movements.seed "
                              f"{seeds['factorial']}) is also the {stage} seed; give it a seed of its own")


def _tune_stage(t: TuneRun) -> Callable[[PipelineRun], None]:
    def run_tune(run: PipelineRun) -> None:
        tdir, cfg = run.out_dir / t.folder, t.config(run.cfg)
        setup = TuneSetup(t.controller, cfg, run.tune_mcfg, movement_records(run.tune_set.movements), run.robot,
                          run.scenario)
        run.say(f"tuning {t.controller} ({t.setting}, optimiser seed {t.bo_seed}): {cfg.calls} calls on "
                f"{len(run.tune_set)} movements -> {tdir}")
        frame = tune(setup, tdir, resume=(tdir / str(TUNE.spec_file)).exists(), runner=run.runner, seed=run.tune_set.seed,
                     on_call=lambda i, r, rep: run.say(f"  call {i + 1}/{cfg.calls}: cost {r['cost']:.4f}"
                                                       + (" (replayed)" if rep else "")))
        run.summaries[t.folder] = tuning_summary(frame, cfg, t.controller) | {
            "controller": t.controller, "setting": t.setting, "bo_seed": t.bo_seed}

    return run_tune


def evaluated_setting(pipe: Pipeline) -> str:
    """The tunes whose best parameters the evaluation and the study use: N fixed (the paper's
    Table II) if the pipeline tunes at a fixed N, else N free."""
    return f"N = {pipe.tuning.fixed_N}" if pipe.tuning.fixed_N is not None else "N free"


def _choose_stage(run: PipelineRun) -> None:
    """The parameters to evaluate: per controller, the best over the optimiser seeds of the
    evaluated setting."""
    setting = evaluated_setting(run.pipe)
    for c in run.pipe.controllers:
        ss = [run.summaries[t.folder] for t in run.tune_runs if t.controller == c and t.setting == setting]
        run.best[c] = min(ss, key=lambda x: x["best_cost"])["best"]
    run.params = {c: ControllerParams.model_validate(dict(run.cfg.fixed) | run.best[c]).model_dump()
                  for c in run.pipe.controllers}


def _evaluation_stage(run: PipelineRun) -> None:
    edir = run.out_dir / "evaluation"
    spec = EvaluationSpec(run.robot, run.scenario, movement_records(run.eval_set.movements), run.params, run.mcfg.d_min_m)
    folder = RunFolder(EVALUATION, edir)
    if folder.finished(spec.to_json(), run_keys(spec)):
        run.table = build_report(edir, pd.read_csv(edir / "metrics.csv"), pd.read_csv(edir / "prediction_error.csv"))
    else:
        run.say(f"evaluating both tuned controllers on {len(run.eval_set)} movements -> {edir}")
        run.table = run_evaluation(edir, spec, run.runner, run.eval_set.seed, force=folder.has_manifest)
    for name in ("table.csv", "table.md", "table.tex"):
        write_atomic(run.out_dir / name.replace("table", "table_iii"), (edir / name).read_text())
    for name in ("paired.csv", "paired.md", "paired.tex"):
        write_atomic(run.out_dir / name.replace("paired", "table_iii_paired"), (edir / name).read_text())
    write_atomic(run.out_dir / "fig5_prediction_error.png", (edir / "prediction_error.png").read_bytes())


def _study_stage(run: PipelineRun) -> None:
    sdir, scfg = run.out_dir / "study", run.scfg
    collisions_ref = run.reference["table_iii_vr"]["collisions_pct"]
    sspec = study_spec(run.world, scfg, run.params, run.mcfg.d_min_m, run.robot, run.scenario)
    folder = RunFolder(STUDY, sdir)
    if folder.finished(sspec.to_json(), run_keys(sspec)):
        run.study_table = write_study_report(sdir, load_results(sdir), collisions_ref)
    else:
        run.say(f"virtual-operator study: {scfg.participants} participants x {scfg.trials} trials "
                f"x {len(run.params)} controllers -> {sdir}")
        run.study_table = run_study(sdir, run.world, scfg, run.params, run.mcfg.d_min_m, run.runner,
                                    force=folder.has_manifest, reference=collisions_ref, robot=run.robot,
                                    scenario=run.scenario)
    for name in ("table.csv", "table.md", "table.tex"):
        write_atomic(run.out_dir / name.replace("table", "table_iii_vr"), (sdir / name).read_text())
    for name in ("paired.csv", "paired.md", "paired.tex"):
        write_atomic(run.out_dir / name.replace("paired", "table_iii_vr_paired"), (sdir / name).read_text())
    write_atomic(run.out_dir / "collisions_vr.md", (sdir / "collisions.md").read_text())
    write_atomic(run.out_dir / "prediction_error_vr.png", (sdir / "prediction_error.png").read_bytes())


def _factorial_stage(run: PipelineRun) -> None:
    fdir, d_min_m, count = run.out_dir / "factorial", run.mcfg.d_min_m, run.pipe.factorial.count
    quick = run.factorial_quick
    if ablation_finished(fdir, run.factorial_config, quick, d_min_m, count if not quick else None):
        rebuild_report(fdir, run.factorial_config, quick, d_min_m, count if not quick else None)
    else:
        run.say(f"paired factorial of the point models: {n_runs(run.factorial_config, quick, None if quick else count)} "
                f"runs -> {fdir}")
        run_ablation(fdir, run.factorial_config, quick, d_min_m, run.runner, force=RunFolder(ABLATION, fdir).has_manifest,
                     count=None if quick else count)
    run.factorial_md = (fdir / "factorial.md").read_text() if (fdir / "factorial.md").exists() else ""


def pipeline_stages(pipe: Pipeline) -> list[Callable[[PipelineRun], None]]:
    """The stages in order: each finishes (or resumes, or only rebuilds) its subfolder."""
    return [*(_tune_stage(t) for t in pipe.tuning.runs(tuple(pipe.controllers))), _choose_stage, _evaluation_stage, _study_stage,
            *([_factorial_stage] if pipe.factorial.run else [])]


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


def stage_wall_times(out_dir: Path) -> dict[str, float]:
    """Each stage folder's wall time [s], from its manifest (a resumed stage: its last run's)."""
    out = {}
    for manifest_file in sorted(out_dir.glob("*/manifest.json")):
        data = json.loads(manifest_file.read_text())
        wall = data.get("wall_time_s", data.get("extra", {}).get("wall_time_s"))
        if isinstance(wall, (int, float)):
            out[manifest_file.parent.name] = float(wall)
    return out


def _write_outputs(run: PipelineRun, wall: float) -> dict[str, Any]:
    """Table II, the manifest and the README of the pipeline's folder."""
    out_dir, pipe = run.out_dir, run.pipe
    t2 = table_ii(run.summaries, run.tune_runs, run.reference)
    write_atomic(out_dir / "table_ii.csv", t2.to_csv(index=False, float_format="%.6g"))
    write_atomic(out_dir / "table_ii.md", table_ii_markdown(t2))
    write_atomic(out_dir / "table_ii.tex", table_ii_latex(t2))
    challenge = scene_challenge(run.world, run.eval_set)
    summary = {"quick": run.quick, "pipeline": pipe.model_dump(), "tuning": run.summaries, "best": run.best,
               "evaluated_setting": evaluated_setting(pipe), "start_clearance_m": run.clearance.distance_m,
               "challenge": challenge, "wall_time_s": wall, "stage_wall_time_s": stage_wall_times(out_dir),
               "stage_seeds": stage_seeds(pipe, run.factorial_config)}
    write_json(out_dir / "manifest.json", manifest({"pipeline": pipe.model_dump(), "tuning": run.cfg.model_dump(),
                                                    "metrics": run.mcfg.model_dump(),
                                                    "tuning_metrics": run.tune_mcfg.model_dump()},
                                                   seed=None, summary=summary))
    write_atomic(out_dir / "README.md", results_readme(run, t2, wall, challenge))
    return summary


def scene_challenge(world: World, movements: Any) -> dict[str, Any]:
    """Challenge rate and share of samples within d_min of the evaluation movements under ideal
    tracking without avoidance, on the pipeline's scene."""
    from igtbench.sim.movements import challenge_rate

    rate, runs = challenge_rate(world, movements)
    return {"scene": world.scenario.name, "sid_m": world.robot.sid_m, "challenge_rate": rate,
            "near_share": float(sum(r.near_share for r in runs) / len(runs))}


def _minutes(seconds: float | None) -> str:
    return "" if seconds is None else f"{seconds / 60:.1f}"


def results_readme(run: PipelineRun, t2: pd.DataFrame, wall_s: float, challenge: dict[str, Any]) -> str:
    """The pipeline folder's README: what ran, on which scene, every table beside the paper's."""
    sid = challenge.get("sid_m")  # None: a robot without a source-image distance (not a C-arm)
    sid_text = "" if sid is None else f" (detector at a source-image distance of {sid:.3f} m)"
    pipe, quick, out_dir = run.pipe, run.quick, run.out_dir
    size = "QUICK (a smoke run, not a result)" if quick else "full"
    tc = "as configs/metrics.yaml" if pipe.tuning.t_c_weight is None else f"{pipe.tuning.t_c_weight:g}"
    mv = pipe.movements
    tune_lines = "\n".join(
        f"- `{t.folder}`: best cost {run.summaries[t.folder]['best_cost']:.4f} at call {run.summaries[t.folder]['best_call']} "
        f"of {run.summaries[t.folder]['calls']} (N {run.summaries[t.folder]['best']['N']}, S "
        f"{sci(run.summaries[t.folder]['best']['S'])}, eps_ub {sci(run.summaries[t.folder]['best']['eps_ub'])}); best "
        f"initial point {run.summaries[t.folder]['best_initial_cost']:.4f}, best GP proposal "
        f"{run.summaries[t.folder]['best_gp_cost']:.4f}" for t in run.tune_runs)
    walls = stage_wall_times(out_dir)
    tune_wall = sum(v for k, v in walls.items() if k.startswith("tune_"))
    wall_rows = Table(["stage", "wall time [min]"])
    wall_rows.add(f"tuning ({len(run.tune_runs)} tunes)", _minutes(tune_wall))
    for name in ("evaluation", "study", "factorial"):
        if name in walls:
            wall_rows.add(name, _minutes(walls[name]))
    wall_rows.add("the whole pipeline (this run)", _minutes(wall_s))
    setting = evaluated_setting(pipe)
    eval_params = "; ".join(f"{c}: N {b['N']}, S {sci(b['S'])}, eps_ub {sci(b['eps_ub'])}" for c, b in run.best.items())
    edir, sdir = out_dir / "evaluation", out_dir / "study"
    per_cell = "" if pipe.factorial.count is None or quick else f", {pipe.factorial.count} paired movements per cell"
    factorial = (f"""## The paired factorial of the point models (`factorial/`)

Every point model at the same N, S and margin on the same movements, per cell of N x eps_ub x
scene (`{run.factorial_config.name}`{per_cell});
each variant against the baseline's point model (the failure-policy variants against their own
controller). Figures: `factorial/factorial_<endpoint>.png`; every comparison: `factorial/factorial.csv`.

{run.factorial_md}
""" if run.factorial_md else "")
    return f"""# Reproduction of the paper's Tables II and III and Fig. 5, and the paired factorial

Run: `make reproduce-paper` ({size}), wall time {wall_s / 60:.1f} min on {os.cpu_count()} cores. Reference values:
Rassaerts et al., *Non-Conservative Obstacle Avoidance for Multi-Body Systems Leveraging Convex Hulls
and Predicted Closest Points* (kept in `experiments/paper_reference.yaml`).

{wall_rows.markdown()}
## Scene and movements

Scene `{challenge['scene']}`{sid_text}. The robot
starts {run.clearance.describe()} from an obstacle: outside every margin tried (every stage refuses a
margin d_lb above it). Movements: {mv.segments} joystick steps of {mv.segment_duration_s:g} s, each
component uniform in +-{mv.speed_max_rad_s:g} rad/s (the calibration is in `experiments/paper_calibration.csv`).
Under ideal tracking without avoidance, {100 * challenge['challenge_rate']:.0f} % of the evaluation movements
hit an obstacle (the challenge rate), and {100 * challenge['near_share']:.0f} % of their samples lie within 2.5 cm
of one (or in it).

## Table II

Tuned by Bayesian optimisation on {pipe.tuning.count} movements (seed {pipe.tuning.seed}), {pipe.tuning.calls} calls per tune
({pipe.tuning.n_initial_points} random initial points after the paper's values), one tune per optimiser seed
{pipe.tuning.bo_seeds}. Two assumptions the paper leaves open: the distance lower bound d_lb equals
eps_ub, and the tuning cost gives t_c weight {tc} (t_c is the one metric that does not repeat between
runs; it is still measured and reported).

{table_ii_markdown(t2)}
Evaluated (Table III, the study): the best tune of `{setting}` per controller: {eval_params}.

{tune_lines}

Histories in `tune_*/history.csv`; `tune_*/convergence.png` (cost per call) and `tune_*/objective.png`
(the cost landscape as the optimiser's Gaussian process saw it, skopt's `plot_objective`).

## Table III, simulation rows

{pipe.evaluation.count} movements (seed {pipe.evaluation.seed}), both controllers on the same movements.
Primary: paired tests (`table_iii_paired.*`: Wilcoxon signed-rank, two-sided, by movement; exact
McNemar for collisions; Holm over the metrics; effect sizes with 95 % intervals; better / worse /
tied counts). Beside it, for comparison with the paper only, its one-tailed two-sample t-test row.

{(edir / "paired.md").read_text()}
Ours beside the paper's (mean, sd in brackets):

{comparison_markdown(run.table, run.reference)}
## Table III, VR rows: the virtual-operator study

{pipe.study.participants} simulated participants x {pipe.study.trials} trials per controller (seed {pipe.study.seed}),
paired by participant and target:

{(sdir / "paired.md").read_text()}
{comparison_markdown(run.study_table, run.reference, "table_iii_vr")}
Collisions and targets reached (the paper: 6.3 % of the baseline's trials collided, none of the new
controller's):

{(sdir / "collisions.md").read_text()}
## Fig. 5, distance-prediction error

Each controller's plans scored with its own point model, as in the paper, and with the other's on
the same plans, which separates the point model from the trajectory it has to predict:

{(edir / "prediction_error.md").read_text()}
The same for the trials of the simulated operators:

{(sdir / "prediction_error.md").read_text()}
{factorial}
Files: `table_ii.*`, `table_iii.*` (Table III with p-values), `table_iii_paired.*`, `table_iii_vr*`,
`fig5_prediction_error.png`, `evaluation/metrics.csv` (one row per controller and movement),
`evaluation/prediction_error.csv`, `study/trials.csv` (one row per participant, trial and
controller), `factorial/runs.csv` (one row per run).

![Fig. 5](fig5_prediction_error.png)
"""
