"""Equal-margin ablation: both controllers at the same N and S over a range of eps_ub, per scene.

The tuned controllers of Table II differ in their margins (eps_ub = d_lb), so Table III mixes
the point selection with the margin. Here every controller variant runs at the same N and S and
at each eps_ub of the list, on every scene (by default the clinical scene and the table-only
scene), on the same movements. The variants are the baseline, the paper's predictive controller
and, beyond the paper, the predictive controller with its future points linearised at their
predicted configuration (``future_linearisation: predicted``).

Described by ``experiments/ablation.yaml``; checkpointed like ``evaluate`` (``DIR/runs/``, one
file per run, resumable); outputs ``runs.csv`` (one row per run), ``ablation.csv|md|tex`` (means
per scene, variant and eps_ub) and ``ablation.png``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, cast

import pandas as pd
from pydantic import Field, ValidationError, field_validator, model_validator

from igtbench.config import ConfigError, StrictModel, config_digest, load_model, validation_message
from igtbench.control.controllers import ControllerParams
from igtbench.control.registry import PluginDigests, add_plugin_digests, entry, names
from igtbench.defaults import EXPERIMENTS_DIR, NEAR_OBSTACLE_M
from igtbench.experiments.evaluation import EVALUATION, movement_records
from igtbench.experiments.factorial import write_factorial_report
from igtbench.experiments.margins import check_start_outside_margins, margin_of
from igtbench.experiments.metrics import REGISTRY, SAFETY, metric_names
from igtbench.experiments.parallel import Runner
from igtbench.experiments.records import Column, RunRow
from igtbench.experiments.task import RunRecord, RunTask
from igtbench.folder import CONTENT, RunFolder, RunKey, Stage, check_name, check_unique, content_key, key_digest
from igtbench.io import write_atomic
from igtbench.limits import MAX_ABLATION_RUNS, at_most
from igtbench.model.specs import load_robot_spec
from igtbench.model.world import load_world
from igtbench.report.tables import Table, distinct
from igtbench.sim.movements import MovementSettings, check_axes, generate_movements
from igtbench.sim.plant import PlantConfig, offset_world
from igtbench.sim.simulator import source_from_json

if TYPE_CHECKING:
    from igtbench.sim.simulator import SourceJSON

DEFAULT_ABLATION = EXPERIMENTS_DIR / "ablation.yaml"
COMMON = ("N", "S", "eps_ub")  # set once for every variant


def _run_name(key: RunKey) -> str:
    """Readable, and unique by the digest of the key's full values (eps_ub to every digit)."""
    return f"{key['scene']}__{key['variant']}__{int(key['movement']):04d}__{key_digest(key)[:16]}"


# Every endpoint of the factorial is required: a record of an older version without
# qp_failure_episodes is refused at the start, not met after runs.csv was written.
ABLATION = Stage("ablation", "ablation.json", ("ablation.json",), precedence=30, run_name=_run_name,
                 numbers=tuple(dict.fromkeys((*EVALUATION.numbers, "qp_failure_episodes"))), flags=EVALUATION.flags,
                 objects=EVALUATION.objects)


class Scene(StrictModel):
    """A scene: a robot and a scenario file, or ``count`` scenes of a family drawn with ``seed``
    (:mod:`igtbench.experiments.scene_sets`; runs of the drawn scenes are pooled under the
    scene's name, each pair within one drawn scene)."""

    robot: str | None = None
    scenario: str | None = None
    family: str | None = None
    count: Annotated[int, Field(ge=1, le=1000)] | None = None
    seed: Annotated[int, Field(ge=0), at_most("MAX_SEED")] | None = None

    @model_validator(mode="after")
    def _one_kind(self) -> Scene:
        files, drawn = (self.robot, self.scenario), (self.family, self.count, self.seed)
        if self.family is None and (None in files or any(v is not None for v in drawn[1:])):
            raise ValueError("a scene is robot and scenario files, or family, count and seed")
        if self.family is not None and (any(v is not None for v in files) or None in drawn):
            raise ValueError("a family scene gives family, count and seed (the family names its robot and scenario)")
        return self


class Variant(StrictModel):
    controller: str
    params: dict[str, Any] = Field(default_factory=dict)  # ControllerParams keys beyond N, S, eps_ub
    N: list[int] | None = Field(None, min_length=1, description="run only at these of the config's horizons (a slice)")
    versus: str | None = Field(None, description="the variant this one is tested against (default: the reference)")
    plant: PlantConfig | None = Field(None, description="a plant the controller does not know (default: the exact one)")

    def runs_at(self, horizon: int) -> bool:
        return self.N is None or horizon in self.N

    @field_validator("params")
    @classmethod
    def _not_common(cls, params: dict[str, Any]) -> dict[str, Any]:
        common = sorted(set(params) & set(COMMON))
        if common:
            raise ValueError(f"sets {', '.join(common)}: every variant runs at the config's N and S and at each eps_ub "
                             "(equal N, S and margin); set them at the top level")
        return params

    @field_validator("controller")
    @classmethod
    def _known(cls, name: str) -> str:
        if name not in names():
            raise ValueError(f"must be one of {', '.join(names())}, got '{name}'")
        if not entry(name).tunable:
            raise ValueError(f"'{name}' has no N, S and eps_ub: the ablation compares MPCs at equal N, S and margin")
        return name


class MovementSize(MovementSettings):
    """How many movements, their seed, and their settings (segments, duration, speed)."""

    count: Annotated[int, Field(ge=1), at_most("MAX_MOVEMENTS")] = 30
    seed: Annotated[int, Field(ge=0), at_most("MAX_SEED")] = 2

    def settings(self) -> MovementSettings:
        return MovementSettings(**{k: getattr(self, k) for k in MovementSettings.model_fields})


class QuickAblation(StrictModel):
    count: Annotated[int, Field(ge=1), at_most("MAX_MOVEMENTS")] = 2
    eps_ub: list[float] | None = Field(None, min_length=1)
    N: list[int] | None = Field(None, min_length=1)

    @model_validator(mode="after")
    def _valid(self) -> QuickAblation:
        if self.eps_ub is not None:
            _check_margins(self.eps_ub, "quick.eps_ub")
        return self


def _check_margins(values: list[float], what: str) -> None:
    if not values or min(values) <= 0.0 or not all(math.isfinite(v) for v in values):
        raise ValueError(f"{what}: values must be positive finite numbers")
    try:
        check_unique(values, what)
    except ValueError as err:
        raise ValueError(str(err)) from None


class AblationConfig(StrictModel):
    movements: MovementSize = Field(default_factory=MovementSize)
    N: int | list[int] = Field(16, description="the horizon, or a list of horizons (a factor of the design)")
    S: float = Field(1.8e5, gt=0.0)
    eps_ub: list[float] = Field(min_length=1)
    scenes: dict[str, Scene] = Field(min_length=1)
    variants: dict[str, Variant] = Field(min_length=1)
    reference: str | None = Field(None, description="the variant every other is tested against (default: the first)")
    quick: QuickAblation = Field(default_factory=QuickAblation)

    @property
    def horizons(self) -> list[int]:
        return [self.N] if isinstance(self.N, int) else list(self.N)

    @property
    def reference_variant(self) -> str:
        return self.reference or next(iter(self.variants))

    def versus(self) -> dict[str, str]:
        """The variants tested against another than the reference, and that one."""
        return {name: v.versus for name, v in self.variants.items() if v.versus is not None}

    @model_validator(mode="after")
    def _valid(self) -> AblationConfig:
        for what, ns in (("N", self.horizons), ("quick.N", self.quick.N or [])):
            if (what == "N" and not ns) or any(not 2 <= n <= 200 for n in ns):
                raise ValueError(f"{what}: horizons must be whole numbers in [2, 200], got {ns}")
            try:
                check_unique(ns, what)
            except ValueError as err:
                raise ValueError(str(err)) from None
        if self.reference is not None and self.reference not in self.variants:
            raise ValueError(f"reference: '{self.reference}' is not one of the variants ({', '.join(self.variants)})")
        if self.variants[self.reference_variant].N is not None:
            raise ValueError(f"variants.{self.reference_variant}.N: the reference runs in every cell; only other variants "
                             "may be restricted to a slice of the horizons")
        if self.variants[self.reference_variant].versus is not None:
            raise ValueError(f"variants.{self.reference_variant}.versus: the reference is tested against no variant "
                             "(every other is tested against it); remove versus there")
        for name, v in self.variants.items():
            if v.versus is not None and (v.versus not in self.variants or v.versus == name):
                raise ValueError(f"variants.{name}.versus: must name another variant ({', '.join(self.variants)}), "
                                 f"got '{v.versus}'")
            if v.versus is not None and self.variants[v.versus].N is not None and not set(v.N or self.horizons) <= set(
                    self.variants[v.versus].N or []):
                raise ValueError(f"variants.{name}.versus: '{v.versus}' does not run at every horizon '{name}' runs at")
            missing = sorted(set(v.N or []) - set(self.horizons) - set(self.quick.N or []))
            if missing:
                raise ValueError(f"variants.{name}.N: {missing} are not horizons of the config (N: {self.horizons})")
        for quick in (False, True):
            sized = self.sized(quick) if quick else self
            runs = sized.n_runs()
            if runs > MAX_ABLATION_RUNS:
                raise ValueError(f"{'quick: ' if quick else ''}{len(sized.scenes)} scenes x {len(sized.variants)} variants x "
                                 f"{len(sized.horizons)} N x {len(sized.eps_ub)} eps_ub x {sized.movements.count} "
                                 f"movements = {runs} runs, more than MAX_ABLATION_RUNS = {MAX_ABLATION_RUNS}")
        for what, listed in (("scenes", self.scenes), ("variants", self.variants)):
            for name in listed:  # they name files and folders
                try:
                    check_name(name, what)
                except ValueError as err:
                    raise ValueError(str(err)) from None
        lists = [("eps_ub", self.eps_ub)] + ([("quick.eps_ub", self.quick.eps_ub)] if self.quick.eps_ub else [])
        horizons = sorted(set(self.horizons) | set(self.quick.N or []))
        for where, values in lists:
            _check_margins(values, where)
            for eps in values:  # every margin of either list is a valid parameter set of every variant
                for name, v in self.variants.items():
                    for n in horizons:
                        try:
                            self.params_of(v, eps, n)
                        except ValidationError as err:
                            raise ValueError(f"{where}: {eps:g}, N = {n}: "
                                             + validation_message(err, f"variants.{name}.params")) from None
        return self

    def cells(self) -> list[tuple[str, int, float]]:
        """(variant, N, eps_ub) of every cell a variant runs in, per scene and movement."""
        return [(name, n, eps) for name, v in self.variants.items() for n in self.horizons if v.runs_at(n)
                for eps in self.eps_ub]

    def n_runs(self) -> int:
        """Runs of the design (a family scene counts its drawn scenes)."""
        scenes = sum(1 if s.family is None else int(s.count or 0) for s in self.scenes.values())
        return scenes * len(self.cells()) * self.movements.count

    def params_of(self, variant: Variant, eps_ub: float, horizon: int) -> ControllerParams:
        """The variant's controller's defaults, its params, then the cell's N, S and eps_ub."""
        return entry(variant.controller).params_with(variant.params | {"N": horizon, "S": self.S, "eps_ub": eps_ub})

    def sized(self, quick: bool, count: int | None = None) -> AblationConfig:
        """At the quick sizes if asked; ``count`` movements if given (after the quick sizes)."""
        if not quick:
            return self if count is None else self.model_copy(
                update={"movements": self.movements.model_copy(update={"count": count})})
        return self.model_copy(update={"movements": self.movements.model_copy(update={"count": count or self.quick.count}),
                                       "eps_ub": self.quick.eps_ub or self.eps_ub, "N": self.quick.N or self.N})


def load_ablation_config(path: Path | str | None = None) -> tuple[AblationConfig, Path]:
    """The config, and the folder its scene paths are relative to."""
    p = Path(path or DEFAULT_ABLATION)
    return load_model(AblationConfig, p), p.resolve().parent


def expanded_scenes(cfg: AblationConfig, base: Path) -> dict[str, tuple[str, str, str]]:
    """Run scene name -> (robot, scenario, the scene it is pooled under), absolute paths: a file
    scene is itself; a family scene ``name`` is its drawn scenes ``name-000``, ``name-001``, ..."""
    from igtbench.experiments.scene_sets import SceneSet

    out: dict[str, tuple[str, str, str]] = {}
    for name, scene in cfg.scenes.items():
        if scene.family is None:
            robot, scenario = (str((base / str(f)).resolve()) for f in (scene.robot, scene.scenario))
            out[name] = (robot, scenario, name)
            continue
        family = (base / scene.family).resolve()
        if not family.is_file():
            raise ConfigError(f"scenes.{name}.family: {family}: file not found")
        drawn = SceneSet(str(family), int(scene.count or 0), int(scene.seed or 0))
        for i, f in enumerate(drawn.files()):
            out[f"{name}-{i:03d}"] = (str(Path(drawn.robot()).resolve()), f, name)
    return out


def _scene_paths(cfg: AblationConfig, base: Path, check: bool = True) -> dict[str, tuple[str, str]]:
    """Run scene name -> (robot, scenario) as absolute paths (:func:`expanded_scenes`); with
    ``check``, each world is loaded once to check it."""
    out = {}
    for name, (robot, scenario, _) in expanded_scenes(cfg, base).items():
        if check:
            margins = {f"variant {v} at eps_ub = {eps:g}, N = {n}": margin_of(cfg.params_of(cfg.variants[v], eps, n))
                       for v, n, eps in cfg.cells()}
            world = load_world(robot, scenario)
            check_start_outside_margins(world, margins, f"ablate: scene {name}")
            try:
                check_axes(world, cfg.movements.axes)
            except ConfigError as err:
                raise ConfigError(f"ablate: scene {name}: {err}") from None
            for v in cfg.variants.values():  # the true obstacles of a pose error must be clear of the start too
                if v.plant is not None and any(v.plant.obstacle_offset_m):
                    offset_world(world, v.plant.obstacle_offset_m)
        out[name] = (robot, scenario)
    return out


class AblationSpec(PluginDigests):
    """What determines an ablation's numbers (DIR/ablation.json)."""

    config: dict[str, Any]  # the config's dump, scene paths as it gives them
    scenes_sha256: dict[str, list[str]]  # run scene -> the digests of its robot and scenario files
    movements: list[SourceJSON]
    d_min_m: float


def _spec(cfg: AblationConfig, base: Path, movements: list[SourceJSON], d_min_m: float) -> AblationSpec:
    """What determines the numbers: the config (scene paths as it gives them, relative to it), the
    content digests of the scene files, the movements."""
    digests = {name: [config_digest(robot), config_digest(scenario)]
               for name, (robot, scenario, _) in expanded_scenes(cfg, base).items()}
    config = cfg.model_dump(exclude={"quick"})
    for v in config["variants"].values():  # a config without plants has the spec it had before they existed
        if v.get("plant") is None:
            v.pop("plant", None)
    spec: AblationSpec = {"config": config, "scenes_sha256": digests, "movements": movements, "d_min_m": d_min_m}
    add_plugin_digests(spec)
    return spec


@dataclass(frozen=True)
class AblationRun:
    """One run of the design: a variant's controller on a scene at one cell's N and eps_ub, on one movement."""

    scene: str
    variant: str
    controller: str
    N: int
    eps_ub: float
    movement: int

    def key(self) -> RunKey:
        return {"scene": self.scene, "variant": self.variant, "controller": self.controller, "N": self.N,
                "eps_ub": self.eps_ub, "movement": self.movement}


@dataclass(frozen=True)
class AblationPlan:
    """What an ablation runs: its spec, and one run with its key per run."""

    cfg: AblationConfig
    scenes: dict[str, tuple[str, str]]
    spec: AblationSpec
    movements: list[SourceJSON]
    runs: list[AblationRun]
    keys: list[RunKey]  # of ``runs``, with the digest of each one's content
    pooled: dict[str, str] = field(default_factory=dict)  # a drawn scene -> the family scene it is pooled under

    @property
    def task_kind(self) -> str | None:
        """The task of every scene's robot (None: robots of several kinds)."""
        kinds = {load_robot_spec(robot).task.kind for robot, _ in self.scenes.values()}
        return kinds.pop() if len(kinds) == 1 else None


def plan(config_path: Path | str | None = None, quick: bool = False, d_min_m: float = NEAR_OBSTACLE_M,
         check: bool = True, count: int | None = None) -> AblationPlan:
    """The ablation of the config at its (quick) sizes, or on ``count`` movements; ``check``
    loads every scene's world and refuses a margin above its start clearance."""
    cfg, base = load_ablation_config(config_path)
    cfg = cfg.sized(quick, count)
    for name, v in cfg.variants.items():  # a slice of horizons this run lacks would drop the variant silently
        if not any(v.runs_at(n) for n in cfg.horizons):
            raise ConfigError(f"{config_path or DEFAULT_ABLATION}: variants.{name}.N: {v.N}: none of them is a horizon of "
                              f"this run (N: {cfg.horizons}{' with --quick' if quick else ''}); the variant would not run")
    scenes = _scene_paths(cfg, base, check)
    pooled = {name: under for name, (_, _, under) in expanded_scenes(cfg, base).items() if under != name}
    movements = movement_records(generate_movements(cfg.movements.count, cfg.movements.seed,
                                                    cfg.movements.settings()).movements)
    spec = _spec(cfg, base, movements, d_min_m)
    by_index = {m["index"]: m for m in movements}
    runs = [AblationRun(scene, vname, cfg.variants[vname].controller, n, eps, m["index"])
            for scene in scenes for vname, n, eps in cfg.cells() for m in movements]
    keys = [content_key(r.key(), movement=by_index[r.movement],
                        params=cfg.params_of(cfg.variants[r.variant], r.eps_ub, r.N).model_dump(),
                        scene=spec["scenes_sha256"][r.scene], plugins=spec.get("plugins_sha256"),
                        imports=spec.get("plugin_imports_sha256"), d_min_m=d_min_m)
            for r in runs]
    return AblationPlan(cfg, scenes, spec, movements, runs, keys, pooled)


def run_ablation(
    out_dir: Path,
    config_path: Path | str | None = None,
    quick: bool = False,
    d_min_m: float = NEAR_OBSTACLE_M,
    runner: Runner | None = None,
    force: bool = False,
    on_done: Callable[[RunRow], None] | None = None,
    count: int | None = None,
) -> pd.DataFrame:
    """Run (or finish) the ablation into ``out_dir``; write every output and the manifest."""
    started = time.time()
    p = plan(config_path, quick, d_min_m, count=count)
    cfg, spec = p.cfg, p.spec
    movements = {m["index"]: m for m in p.movements}
    with RunFolder(ABLATION, out_dir).open(spec, p.keys, force=force) as folder:
        for name, (robot, scenario) in p.scenes.items():  # each scene's files, resolved, kept with the run
            folder.keep(robot, scenario, under=f"scenes/{name}")
        tasks = []
        for run, key in zip(p.runs, p.keys, strict=True):
            if not folder.done(key):
                robot, scenario = p.scenes[run.scene]
                params = cfg.params_of(cfg.variants[run.variant], run.eps_ub, run.N)
                tag: dict[str, Column] = {"scene": run.scene, "variant": run.variant, "N": run.N, "eps_ub": run.eps_ub,
                                          "movement": run.movement, "d_lb": params.distance_lower_bound}
                if run.scene in p.pooled:
                    tag["pooled"] = p.pooled[run.scene]
                tasks.append(RunTask(run.controller, params, source_from_json(movements[run.movement]), robot,
                                     scenario, d_min_m, point_models={}, tag=tag, plant=cfg.variants[run.variant].plant))

        by_run = {key_digest({k: v for k, v in key.items() if k != CONTENT}): key for key in p.keys}

        def record(result: RunRecord) -> None:
            rec = result.row().to_json() | result.tag  # the run's row and its cell
            cell = {k: v for k, v in result.tag.items() if k not in ("d_lb", "pooled")}  # the key's values (above)
            folder.write(by_run[key_digest(cast(RunKey, cell | {"controller": result.controller}))], rec)
            if on_done:
                on_done(RunRow.from_json(rec))

        runner = runner or Runner()
        runner.run(tasks, record)
        runs = runs_frame([RunRow.from_json(r) for r in folder.records(p.keys)])
        table = write_ablation_report(out_dir, runs, cfg.reference_variant, cfg.versus(), p.task_kind)
        folder.write_manifest({"ablation": spec | {"movements": None}, "quick": quick}, seed=cfg.movements.seed,
                              wall_time_s=time.time() - started, **runner.describe(), runs=len(p.keys),
                              resumed_runs=len(p.keys) - len(tasks))
    return table


def check_scenes(config_path: Path | str | None = None) -> None:
    """Pre-flight: the config and every scene's robot and scenario load together."""
    cfg, base = load_ablation_config(config_path)
    _scene_paths(cfg, base)


def n_runs(config_path: Path | str | None = None, quick: bool = False, count: int | None = None) -> int:
    return load_ablation_config(config_path)[0].sized(quick, count).n_runs()


# --------------------------------------------------------------------------- outputs


def runs_frame(results: list[RunRow]) -> pd.DataFrame:
    """One row per run: scene (a family's drawn scenes: the family scene's name), the drawn scene
    (``draw``; a file scene: its name), variant, eps_ub, movement, the metrics, the Fig. 5 error
    at i = N/2."""
    rows = []
    for r in results:
        pe = r.pe[r.controller]
        half = len(pe["sum"]) // 2
        rows.append({"scene": r.get("pooled", r["scene"]), "draw": r["scene"], "variant": r["variant"], "N": r["N"],
                     "eps_ub_m": r["eps_ub"],
                     "movement": r["movement"], "d_lb_m": r.get("d_lb", r["eps_ub"]),
                     **{k: r[k] for k in (*metric_names(), "collided", "qp_failures", "qp_fallbacks", "min_distance_m",
                                          "point_switches")},
                     "qp_failure_episodes": r["qp_failure_episodes"],
                     **{k: r[k] for k in SAFETY},
                     "pe_half_cm": 100.0 * pe["sum"][half - 1] / pe["n"]})
    frame = pd.DataFrame(rows)
    if not any("pooled" in r for r in results):  # no family scene: the drawn scene is the scene
        frame = frame.drop(columns="draw", errors="ignore")
    return frame


def ablation_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Means per (scene, variant, eps_ub); collisions and QP failures are counts, min_d_ob_m the
    closest approach of any movement."""
    g = runs.groupby(["scene", "variant", "N", "eps_ub_m"], sort=False)
    # Every repeatable metric (not the computation time, which the bench measures): the same
    # config gives the same table to the digit.
    table = g[[*(m.name for m in REGISTRY if m.repeatable), "point_switches", "pe_half_cm"]].mean()
    table.insert(0, "collisions", g["collided"].sum().astype(int))
    table.insert(2, "min_d_ob_m", g["min_distance_m"].min())
    table["qp_failures"] = g["qp_failures"].sum().astype(int)
    table["qp_fallbacks"] = g["qp_fallbacks"].sum().astype(int)
    table["movements"] = g.size()
    return table.reset_index()


def _cell(v: Any, col: str, margins: dict[float, str]) -> str:
    if col in ("collisions", "qp_failures", "qp_fallbacks", "movements", "N"):
        return str(int(v))
    if isinstance(v, float) and math.isnan(v):
        return ""
    if col == "eps_ub_m":
        return margins[v]
    return f"{v:.3g}" if v != 0 else "0"


def _ablation_table(table: pd.DataFrame) -> Table:
    cols = list(table.columns)
    margins = distinct(table.eps_ub_m.tolist())
    out = Table(cols, title="Equal-margin ablation: means over the movements (collisions, QP failures and fallbacks: "
                            "counts; min_d_ob_m: the closest approach of any movement; pe_half_cm: Fig. 5 error at "
                            "i = N/2, own plans)",
                caption="Equal-margin ablation (means over the movements).")
    for _, r in table.iterrows():
        out.add(*[str(r[c]) if c in ("scene", "variant") else _cell(r[c], c, margins) for c in cols])
    return out


def ablation_markdown(table: pd.DataFrame) -> str:
    return _ablation_table(table).markdown()


def ablation_latex(table: pd.DataFrame) -> str:
    return _ablation_table(table).latex()


def ablation_figure(table: pd.DataFrame, path: Path) -> None:
    from igtbench.report.plots import plt, save

    panels = [("collisions", "collisions [movements]"), ("d_ob_m", "closest approach d_ob [m]"),
              ("f_vs_rad_s2", "f_vs [rad/s^2]"), ("f_ps_rad", "f_ps [rad]"), ("point_switches", "point switches [steps]"),
              ("pe_half_cm", "prediction error at N/2 [cm]")]
    scenes = list(dict.fromkeys(table.scene))
    fig, axes = plt.subplots(len(panels), len(scenes), figsize=(4.6 * len(scenes), 2.2 * len(panels)),
                             sharex=True, squeeze=False)
    styles = ["-o", "-s", "--^", ":d", "-.v"]
    for j, scene in enumerate(scenes):
        for i, (col, label) in enumerate(panels):
            ax = axes[i][j]
            lines = table[table.scene == scene].groupby(["variant", "N"], sort=False)
            for v, ((variant, n), rows) in enumerate(lines):
                label = variant if table.N.nunique() == 1 else f"{variant}, N = {n}"
                ax.plot(rows.eps_ub_m, rows[col], styles[v % len(styles)], label=label, ms=4)
            ax.set_xscale("log")
            shown = distinct(table.eps_ub_m.tolist())
            ax.set_xticks(sorted(shown), [shown[v] for v in sorted(shown)], fontsize=7)
            ax.minorticks_off()
            ax.grid(alpha=0.3)
            if j == 0:
                ax.set_ylabel(label, fontsize=8)
            if i == 0:
                ax.set_title(f"scene: {scene}", fontsize=10)
            if i == len(panels) - 1:
                ax.set_xlabel("eps_ub = d_lb [m]")
    axes[0][0].legend(fontsize=7)
    fig.suptitle("Equal-margin ablation (same N and S for every variant)")
    save(fig, path)


def write_ablation_report(out_dir: Path, runs: pd.DataFrame, reference: str,
                          versus: dict[str, str] | None = None, task_kind: str | None = "angular_velocity") -> pd.DataFrame:
    """runs.csv, the means (ablation.*), and the paired factorial against ``reference`` (or each
    variant's ``versus``) (factorial.*); ``task_kind``: the scenes' robots' task (None: several),
    whose units f_ps and f_vt are shown in."""
    write_atomic(out_dir / "runs.csv", runs.to_csv(index=False, float_format="%.9g"))
    if runs.variant.nunique() > 1:
        write_factorial_report(out_dir, runs, reference, versus, task_kind)
    table = ablation_table(runs)
    write_atomic(out_dir / "ablation.csv", table.to_csv(index=False, float_format="%.9g"))
    write_atomic(out_dir / "ablation.md", ablation_markdown(table))
    write_atomic(out_dir / "ablation.tex", ablation_latex(table))
    ablation_figure(table, out_dir / "ablation.png")
    return table


def ablation_finished(out_dir: Path, config_path: Path | str | None = None, quick: bool = False,
                      d_min_m: float = NEAR_OBSTACLE_M, count: int | None = None) -> bool:
    """Did an ablation with exactly these settings finish in ``out_dir``?"""
    p = plan(config_path, quick, d_min_m, check=False, count=count)
    return RunFolder(ABLATION, out_dir).finished(p.spec, p.keys)


def rebuild_report(out_dir: Path, config_path: Path | str | None = None, quick: bool = False,
                   d_min_m: float = NEAR_OBSTACLE_M, count: int | None = None) -> pd.DataFrame:
    """The outputs again from the checked checkpoints of a finished ablation."""
    p = plan(config_path, quick, d_min_m, check=False, count=count)
    runs = runs_frame([RunRow.from_json(r) for r in RunFolder(ABLATION, out_dir).records(p.keys)])
    return write_ablation_report(out_dir, runs, p.cfg.reference_variant, p.cfg.versus(), p.task_kind)
