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

import json
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import pandas as pd
from pydantic import Field, ValidationError, field_validator, model_validator

from igtbench.control.controllers import ControllerParams
from igtbench.control.registry import entry, names
from igtbench.defaults import EXPERIMENTS_DIR, NEAR_OBSTACLE_M
from igtbench.experiments.evaluation import movement_records, prepare_dir
from igtbench.experiments.metrics import METRICS
from igtbench.experiments.parallel import Runner
from igtbench.experiments.task import RunRecord, RunTask
from igtbench.io import (
    keep_configs,
    manifest,
    read_checkpoint,
    write_atomic,
    write_json,
)
from igtbench.model.config import (
    ConfigError,
    StrictModel,
    config_digest,
    load_model,
    validation_message,
)
from igtbench.model.limits import MAX_ABLATION_RUNS, at_most
from igtbench.model.world import load_world
from igtbench.report.tables import Table
from igtbench.sim.movements import generate_movements
from igtbench.sim.simulator import source_from_json

DEFAULT_ABLATION = EXPERIMENTS_DIR / "ablation.yaml"
COMMON = ("N", "S", "eps_ub")  # set once for every variant


class Scene(StrictModel):
    robot: str
    scenario: str


class Variant(StrictModel):
    controller: str
    params: dict[str, Any] = Field(default_factory=dict)  # ControllerParams keys beyond N, S, eps_ub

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


class MovementSize(StrictModel):
    count: Annotated[int, Field(ge=1), at_most("MAX_MOVEMENTS")] = 30
    seed: Annotated[int, Field(ge=0), at_most("MAX_SEED")] = 2


class QuickAblation(StrictModel):
    count: Annotated[int, Field(ge=1), at_most("MAX_MOVEMENTS")] = 2
    eps_ub: list[float] | None = Field(None, min_length=1)


class AblationConfig(StrictModel):
    movements: MovementSize = Field(default_factory=MovementSize)
    N: int = Field(16, ge=2, le=200)
    S: float = Field(1.8e5, gt=0.0)
    eps_ub: list[float] = Field(min_length=1)
    scenes: dict[str, Scene] = Field(min_length=1)
    variants: dict[str, Variant] = Field(min_length=1)
    quick: QuickAblation = Field(default_factory=QuickAblation)

    @model_validator(mode="after")
    def _valid(self) -> AblationConfig:
        for quick in (False, True):
            sized = self.sized(quick) if quick else self
            runs = len(sized.scenes) * len(sized.variants) * len(sized.eps_ub) * sized.movements.count
            if runs > MAX_ABLATION_RUNS:
                raise ValueError(f"{'quick: ' if quick else ''}{len(sized.scenes)} scenes x {len(sized.variants)} variants x "
                                 f"{len(sized.eps_ub)} eps_ub x {sized.movements.count} movements = {runs} runs, more "
                                 f"than MAX_ABLATION_RUNS = {MAX_ABLATION_RUNS}")
        lists = [("eps_ub", self.eps_ub)] + ([("quick.eps_ub", self.quick.eps_ub)] if self.quick.eps_ub else [])
        for where, values in lists:
            if min(values) <= 0.0 or len(set(values)) != len(values):
                raise ValueError(f"{where}: values must be positive and distinct")
            for eps in values:  # every margin of either list is a valid parameter set of every variant
                for name, v in self.variants.items():
                    try:
                        self.params_of(v, eps)
                    except ValidationError as err:
                        raise ValueError(f"{where}: {eps:g}: "
                                         + validation_message(err, f"variants.{name}.params")) from None
        return self

    def params_of(self, variant: Variant, eps_ub: float) -> ControllerParams:
        return ControllerParams.model_validate(variant.params | {"N": self.N, "S": self.S, "eps_ub": eps_ub})

    def sized(self, quick: bool) -> AblationConfig:
        if not quick:
            return self
        update: dict[str, Any] = {"movements": MovementSize(count=self.quick.count, seed=self.movements.seed)}
        if self.quick.eps_ub:
            update["eps_ub"] = self.quick.eps_ub
        return self.model_copy(update=update)


def load_ablation_config(path: Path | str | None = None) -> tuple[AblationConfig, Path]:
    """The config, and the folder its scene paths are relative to."""
    p = Path(path or DEFAULT_ABLATION)
    return load_model(AblationConfig, p), p.resolve().parent


def _scene_paths(cfg: AblationConfig, base: Path) -> dict[str, tuple[str, str]]:
    """Scene name -> (robot, scenario) as absolute paths; each world is loaded once to check it."""
    out = {}
    for name, scene in cfg.scenes.items():
        robot, scenario = (str((base / f).resolve()) for f in (scene.robot, scene.scenario))
        load_world(robot, scenario)
        out[name] = (robot, scenario)
    return out


def _run_file(out_dir: Path, tag: dict[str, Any]) -> Path:
    return out_dir / "runs" / f"{tag['scene']}__{tag['variant']}__{tag['eps_ub']:.6g}__{tag['movement']:04d}.json"


def _spec(cfg: AblationConfig, base: Path, movements: list[dict[str, Any]], d_min_m: float) -> dict[str, Any]:
    """What determines the numbers: the config (scene paths as it gives them, relative to it), the
    content digests of the scene files, the movements."""
    digests = {name: [config_digest(base / s.robot), config_digest(base / s.scenario)] for name, s in cfg.scenes.items()}
    return {"config": cfg.model_dump(exclude={"quick"}), "scenes_sha256": digests, "movements": movements,
            "d_min_m": d_min_m}


def run_ablation(
    out_dir: Path,
    config_path: Path | str | None = None,
    quick: bool = False,
    d_min_m: float = NEAR_OBSTACLE_M,
    runner: Runner | None = None,
    force: bool = False,
    on_done: Callable[[dict[str, Any]], None] | None = None,
) -> pd.DataFrame:
    """Run (or finish) the ablation into ``out_dir``; write every output and the manifest."""
    started = time.time()
    cfg, base = load_ablation_config(config_path)
    cfg = cfg.sized(quick)
    scenes = _scene_paths(cfg, base)
    mset = generate_movements(cfg.movements.count, cfg.movements.seed)
    movements = movement_records(mset.movements)
    spec = _spec(cfg, base, movements, d_min_m)
    prepare_dir(out_dir, spec, force, kind="ablation")
    for name, (robot, scenario) in scenes.items():  # each scene's files, resolved, kept with the run
        keep_configs(out_dir / "scenes" / name, robot, scenario)
    tasks, files = [], []
    for scene, (robot, scenario) in scenes.items():
        for vname, variant in cfg.variants.items():
            for eps in cfg.eps_ub:
                params = cfg.params_of(variant, eps)
                for m in movements:
                    tag = {"scene": scene, "variant": vname, "eps_ub": eps, "movement": m["index"]}
                    files.append(_run_file(out_dir, tag))
                    if not files[-1].exists():
                        tasks.append(RunTask(variant.controller, params, source_from_json(m), robot, scenario, d_min_m,
                                             point_models={}, tag=tag))

    def record(result: RunRecord) -> None:
        rec = result.to_json() | result.tag
        write_json(_run_file(out_dir, result.tag), rec)
        if on_done:
            on_done(rec)

    runner = runner or Runner()
    runner.run(tasks, record)
    runs = runs_frame([read_checkpoint(f, "delete it to redo that run") for f in files])
    table = write_ablation_report(out_dir, runs)
    write_json(out_dir / "manifest.json", manifest(
        {"ablation": spec | {"movements": None}, "quick": quick}, seed=cfg.movements.seed,
        wall_time_s=time.time() - started, **runner.describe(), runs=len(files), resumed_runs=len(files) - len(tasks)))
    return table


def check_scenes(config_path: Path | str | None = None) -> None:
    """Pre-flight: the config and every scene's robot and scenario load together."""
    cfg, base = load_ablation_config(config_path)
    _scene_paths(cfg, base)


def n_runs(config_path: Path | str | None = None, quick: bool = False) -> int:
    cfg = load_ablation_config(config_path)[0].sized(quick)
    return len(cfg.scenes) * len(cfg.variants) * len(cfg.eps_ub) * cfg.movements.count


# --------------------------------------------------------------------------- outputs


def runs_frame(results: list[dict[str, Any]]) -> pd.DataFrame:
    """One row per run: scene, variant, eps_ub, movement, the metrics, the Fig. 5 error at i = N/2."""
    rows = []
    for r in results:
        pe = r["pe"][r["controller"]]
        half = len(pe["sum"]) // 2
        rows.append({"scene": r["scene"], "variant": r["variant"], "eps_ub_m": r["eps_ub"], "movement": r["movement"],
                     **{k: r[k] for k in (*METRICS, "collided", "qp_failures", "qp_fallbacks", "min_distance_m",
                                          "point_switches")},
                     "pe_half_cm": 100.0 * pe["sum"][half - 1] / pe["n"]})
    return pd.DataFrame(rows)


def ablation_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Means per (scene, variant, eps_ub); collisions and QP failures are counts, min_d_ob_m the
    closest approach of any movement."""
    g = runs.groupby(["scene", "variant", "eps_ub_m"], sort=False)
    table = g[[*METRICS, "point_switches", "pe_half_cm"]].mean()
    table.insert(0, "collisions", g["collided"].sum().astype(int))
    table.insert(2, "min_d_ob_m", g["min_distance_m"].min())
    table["qp_failures"] = g["qp_failures"].sum().astype(int)
    table["qp_fallbacks"] = g["qp_fallbacks"].sum().astype(int)
    table["movements"] = g.size()
    return table.reset_index()


def _cell(v: Any, col: str) -> str:
    if col in ("collisions", "qp_failures", "qp_fallbacks", "movements"):
        return str(int(v))
    if isinstance(v, float) and math.isnan(v):
        return ""
    if col == "eps_ub_m":
        return f"{v:g}"
    return f"{v:.3g}" if v != 0 else "0"


def _ablation_table(table: pd.DataFrame) -> Table:
    cols = list(table.columns)
    out = Table(cols, title="Equal-margin ablation: means over the movements (collisions, QP failures and fallbacks: "
                            "counts; min_d_ob_m: the closest approach of any movement; pe_half_cm: Fig. 5 error at "
                            "i = N/2, own plans)",
                caption="Equal-margin ablation (means over the movements).")
    for _, r in table.iterrows():
        out.add(*[str(r[c]) if c in ("scene", "variant") else _cell(r[c], c) for c in cols])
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
            for v, (variant, rows) in enumerate(table[table.scene == scene].groupby("variant", sort=False)):
                ax.plot(rows.eps_ub_m, rows[col], styles[v % len(styles)], label=variant, ms=4)
            ax.set_xscale("log")
            ax.set_xticks(sorted(set(table.eps_ub_m)), [f"{v:g}" for v in sorted(set(table.eps_ub_m))], fontsize=7)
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


def write_ablation_report(out_dir: Path, runs: pd.DataFrame) -> pd.DataFrame:
    write_atomic(out_dir / "runs.csv", runs.to_csv(index=False, float_format="%.9g"))
    table = ablation_table(runs)
    write_atomic(out_dir / "ablation.csv", table.to_csv(index=False, float_format="%.9g"))
    write_atomic(out_dir / "ablation.md", ablation_markdown(table))
    write_atomic(out_dir / "ablation.tex", ablation_latex(table))
    ablation_figure(table, out_dir / "ablation.png")
    return table


def ablation_finished(out_dir: Path, config_path: Path | str | None = None, quick: bool = False,
                      d_min_m: float = NEAR_OBSTACLE_M) -> bool:
    """Did an ablation with exactly these settings finish in ``out_dir``?"""
    spec_file = out_dir / "ablation.json"
    if not ((out_dir / "manifest.json").exists() and spec_file.exists()):
        return False
    cfg, base = load_ablation_config(config_path)
    cfg = cfg.sized(quick)
    spec = _spec(cfg, base, movement_records(generate_movements(cfg.movements.count, cfg.movements.seed).movements), d_min_m)
    try:
        return json.loads(spec_file.read_text()) == json.loads(json.dumps(spec))
    except json.JSONDecodeError:
        raise ConfigError(f"{spec_file}: damaged; delete it or pass --force") from None


def rebuild_report(out_dir: Path) -> pd.DataFrame:
    runs = runs_frame([json.loads(p.read_text()) for p in sorted((out_dir / "runs").glob("*.json"))])
    return write_ablation_report(out_dir, runs)

