"""Evaluation: both controllers on the same movements, in worker processes, checkpointed.

Every (controller, movement) run is a task whose result (metrics and prediction-error sums) is
written to ``DIR/runs/`` atomically as soon as it finishes; a rerun skips finished tasks. The
aggregated outputs (metrics.csv, Table III, Fig. 5) are rebuilt from those files, so
:func:`build_report` also serves ``igtbench report``.
"""

from __future__ import annotations

import io
import time
from collections.abc import Callable, Iterable, Sequence
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, NotRequired

import numpy as np
import pandas as pd

from igtbench.config import ConfigError, config_digest
from igtbench.control.registry import PluginDigests, add_plugin_digests, entry, names
from igtbench.experiments.margins import check_start_outside_margins, margin_of
from igtbench.experiments.metrics import EXTRA, METRICS, SAFETY, metric_names
from igtbench.experiments.parallel import Runner
from igtbench.experiments.prediction import (
    prediction_error_figure,
    prediction_error_frame,
    prediction_error_markdown,
    prediction_error_summary,
)
from igtbench.experiments.records import RunRow
from igtbench.experiments.stats import (
    REFERENCE,
    controller_order,
    paired_latex,
    paired_markdown,
    paired_tests,
    safety_markdown,
    safety_summary,
    table_iii,
    table_latex,
    table_markdown,
)
from igtbench.experiments.task import RunRecord, RunTask
from igtbench.folder import RunFolder, RunKey, Stage, content_key, controller_run_name
from igtbench.io import CommandSettings, write_atomic
from igtbench.model.specs import DEFAULT_ROBOT, DEFAULT_SCENARIO
from igtbench.model.world import load_world
from igtbench.sim.movements import Movement
from igtbench.sim.simulator import source_from_json

if TYPE_CHECKING:
    from igtbench.sim.plant import PlantConfig
    from igtbench.sim.simulator import SourceJSON


class EvaluationSpecJSON(PluginDigests):
    """An :class:`EvaluationSpec` as DIR/evaluation.json holds it: the scene's files by path and
    by content."""

    robot: str | None
    scenario: str | None
    robot_sha256: str
    scenario_sha256: str
    movements: Sequence[SourceJSON]
    params: dict[str, dict[str, Any]]
    d_min_m: float
    plant: NotRequired[dict[str, Any]]


@dataclass(frozen=True)
class EvaluationSpec:
    """Everything that determines an evaluation's numbers (stored in DIR/evaluation.json)."""

    robot: str | None
    scenario: str | None
    movements: Sequence[SourceJSON]  # the movements, or a study's operator trials
    params: dict[str, dict[str, Any]]  # controller -> ControllerParams dump
    d_min_m: float
    plant: PlantConfig | None = None  # a plant the controllers do not know; None: the exact plant

    def margins(self) -> dict[str, float | None]:
        """Each controller's distance lower bound d_lb (None for one without a margin)."""
        return {c: margin_of(entry(c).params_from(p, f"evaluation spec: params of {c}")) for c, p in self.params.items()}

    def to_json(self) -> EvaluationSpecJSON:
        """The spec, with the content digests of the robot and scenario files (by content, not path)."""
        spec: EvaluationSpecJSON = {"robot": self.robot, "scenario": self.scenario,
                                    "robot_sha256": config_digest(self.robot or DEFAULT_ROBOT),
                                    "scenario_sha256": config_digest(self.scenario or DEFAULT_SCENARIO),
                                    "movements": self.movements, "params": self.params, "d_min_m": self.d_min_m}
        if self.plant is not None:
            spec["plant"] = self.plant.model_dump()
        add_plugin_digests(spec)
        return spec


def movement_records(movements: Iterable[Movement]) -> list[SourceJSON]:
    return [m.to_json() for m in movements]


def evaluation_tasks(spec: EvaluationSpec, skip: Callable[[str, int], bool] = lambda c, i: False) -> list[RunTask]:
    """One task per (movement, controller) not ``skip``ped, movement-major, controllers in the
    registry's order; each run also scores the other controllers' point models (Fig. 5)."""
    order = controller_order(set(spec.params))
    params = {c: entry(c).params_from(spec.params[c], f"evaluation spec: params of {c}") for c in order}
    sources = [source_from_json(m) for m in spec.movements]
    scored = {c: p for c, p in params.items() if entry(c).point_selection(p) is not None}
    plant = spec.plant
    return [RunTask(c, params[c], src, spec.robot, spec.scenario, spec.d_min_m,
                    point_models={o: p for o, p in scored.items() if o != c} if c in scored else None, plant=plant)
            for src in sources for c in order if not skip(c, src.index)]


# --------------------------------------------------------------------------- driver


# Every run's record: its key (controller, movement), the metrics and the Fig. 5 sums.
RECORD_NUMBERS = (*METRICS, "qp_failures", "qp_fallbacks", "min_distance_m", "point_switches")
EVALUATION = Stage("evaluation", "evaluation.json", ("evaluation.json", "metrics.csv"), precedence=60,
                   run_name=controller_run_name, numbers=RECORD_NUMBERS, flags=("collided",), objects=("pe",))


def run_keys(spec: EvaluationSpec) -> list[RunKey]:
    """One key per (controller, movement) of the spec, in run order, with the digest of the run's
    content (its movement, parameters, scene files and plug-ins; :func:`igtbench.folder.content_key`)."""
    scene = {k: v for k, v in spec.to_json().items() if k not in ("movements", "params")}
    return [content_key({"controller": c, "movement": int(m["index"])}, movement=m, params=spec.params[c], scene=scene)
            for m in spec.movements for c in controller_order(set(spec.params))]


def open_folder(out_dir: Path, spec: EvaluationSpec, force: bool, stage: Stage = EVALUATION,
                before_spec: Callable[[], None] | None = None) -> RunFolder:
    """Create ``out_dir``, or check that it holds the same run (resume), and lock it; a finished
    one is refused (``force`` starts it afresh). The study opens its folder through here too."""
    return RunFolder(stage, out_dir).open(spec.to_json(), run_keys(spec), force=force, before_spec=before_spec,
                                          configs=(spec.robot or DEFAULT_ROBOT, spec.scenario or DEFAULT_SCENARIO))


def run_tasks(
    folder: RunFolder,
    spec: EvaluationSpec,
    runner: Runner,
    on_done: Callable[[RunRow], None] | None = None,
) -> list[RunRow]:
    """Run every unfinished (controller, movement); checkpoint each; return all results."""
    keys = run_keys(spec)
    by_run = {(k["controller"], k["movement"]): k for k in keys}
    todo = evaluation_tasks(spec, skip=lambda c, i: folder.done({"controller": c, "movement": i}))

    def record(result: RunRecord) -> None:
        row = result.row()
        folder.write(by_run[(result.controller, result.movement)], row.to_json())
        if on_done:
            on_done(row)

    runner.run(todo, record)
    return [RunRow.from_json(r) for r in folder.records(keys)]


def run_evaluation(
    out_dir: Path,
    spec: EvaluationSpec,
    runner: Runner,
    seed: int | None,
    force: bool = False,
    config: CommandSettings | None = None,
    on_done: Callable[[RunRow], None] | None = None,
) -> pd.DataFrame:
    """The evaluation stage: prepare (or resume) ``out_dir``, run what is missing, write the
    report and the manifest (``config`` adds to the spec in it); return Table III."""
    started = time.time()
    world = load_world(spec.robot, spec.scenario)
    check_start_outside_margins(world, spec.margins(), "evaluate")
    plant = spec.plant
    if plant is not None and any(plant.obstacle_offset_m):  # the true obstacles must be clear of the start too
        from igtbench.sim.plant import offset_world

        offset_world(world, plant.obstacle_offset_m)
    with open_folder(out_dir, spec, force) as folder:
        resumed = folder.finished_runs()
        results = run_tasks(folder, spec, runner, on_done)
        table = build_report(out_dir, metrics_frame(results, spec.margins()), prediction_error_frame(results),
                             task_kind=world.robot.task.kind)
        folder.write_manifest(
            {"evaluation": {k: v for k, v in spec.to_json().items() if k != "movements"}} | (config or {}),
            seed=seed, wall_time_s=time.time() - started, resumed_runs=resumed, **runner.describe())
    return table


def finished_runs(out_dir: Path) -> int:
    """Runs already checkpointed in ``out_dir`` (for a progress bar that starts where it stopped)."""
    return RunFolder(EVALUATION, out_dir).finished_runs()


# --------------------------------------------------------------------------- outputs


def metrics_frame(results: list[RunRow], margins: dict[str, float | None] | None = None) -> pd.DataFrame:
    """metrics.csv: one row per run; the safety endpoints where every run recorded them, and each
    controller's margin d_lb (``margins``; blank for one without) for the breach endpoints."""
    safety = [k for k in SAFETY if results and all(k in r for r in results)]
    cols = ["controller", "movement", *metric_names(), *EXTRA, *safety]
    frame = pd.DataFrame([{k: r[k] for k in cols} for r in results], columns=cols)
    frame["collided"] = frame["collided"].astype(bool)
    if "ended_in_contact" in frame:
        frame["ended_in_contact"] = frame["ended_in_contact"].astype(bool)
    if margins is not None:
        frame["d_lb_m"] = [np.nan if margins.get(c) is None else margins[c] for c in frame.controller]
    return frame.sort_values(["controller", "movement"]).reset_index(drop=True)


def build_report(out_dir: Path, metrics: pd.DataFrame, pe: pd.DataFrame, title: str = "Table III (simulation)",
                 task_kind: str = "angular_velocity") -> pd.DataFrame:
    """Write metrics.csv, paired.{csv,md,tex} (the paired tests, primary), safety.{csv,md} (collision
    and breach rates with exact intervals, the collision depth), table.{csv,md,tex} (the paper's
    Table III with its one-tailed Welch tests, for comparison), prediction_error.{csv,png};
    return Table III.
    The tables are computed from metrics.csv as written, so ``igtbench report`` rebuilds them
    to the digit."""
    text = metrics.to_csv(index=False, float_format="%.9g")
    write_atomic(out_dir / "metrics.csv", text)
    metrics = pd.read_csv(io.StringIO(text))
    metrics["collided"] = metrics["collided"].astype(str).str.lower().isin(["true", "1"])
    write_atomic(out_dir / "prediction_error.csv", pe.to_csv(index=False, float_format="%.12g"))
    if "ended_in_contact" in metrics:
        metrics["ended_in_contact"] = metrics["ended_in_contact"].astype(str).str.lower().isin(["true", "1"])
    table = table_iii(metrics)
    safety = safety_summary(metrics)
    write_atomic(out_dir / "safety.csv", safety.to_csv(index=False, float_format="%.6g"))
    write_atomic(out_dir / "safety.md", safety_markdown(safety, title))
    paired = paired_tests(metrics)
    write_atomic(out_dir / "paired.csv", paired.to_csv(index=False, float_format="%.6g"))
    write_atomic(out_dir / "paired.md", paired_markdown(paired, f"{title}: paired comparisons (primary)", task_kind))
    write_atomic(out_dir / "paired.tex", paired_latex(paired, f"{title}: paired comparisons (primary)", task_kind))
    write_atomic(out_dir / "table.csv", table.to_csv(float_format="%.6g"))
    write_atomic(out_dir / "table.md", table_markdown(table, title, task_kind))
    write_atomic(out_dir / "table.tex", table_latex(table, task_kind=task_kind))
    summary = prediction_error_summary(pe)
    write_atomic(out_dir / "prediction_error_summary.csv", summary.to_csv(index=False, float_format="%.9g"))
    write_atomic(out_dir / "prediction_error.md", prediction_error_markdown(summary))
    prediction_error_figure(summary, out_dir / "prediction_error.png")
    return table


def report_from_dir(out_dir: Path, title: str = "Table III (simulation)",
                    lock: Callable[[], AbstractContextManager[Any]] | None = None) -> pd.DataFrame:
    """``igtbench report``: rebuild tables and figures from metrics.csv and prediction_error.csv
    (``title``: the tables' title, a study's own); ``lock``, taken once the inputs are checked,
    is held while the tables are written."""
    for name in ("metrics.csv", "prediction_error.csv"):
        if not (out_dir / name).is_file():
            raise ConfigError(f"{out_dir / name}: file not found (run igtbench evaluate first)")
    try:
        metrics = pd.read_csv(out_dir / "metrics.csv")
        pe = pd.read_csv(out_dir / "prediction_error.csv")
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{out_dir}: cannot read metrics.csv / prediction_error.csv ({exc})") from None
    path = out_dir / "metrics.csv"
    missing = [c for c in ("controller", "movement", *metric_names(), *EXTRA) if c not in metrics.columns]
    if missing:
        raise ConfigError(f"{path}: missing columns {', '.join(missing)}")
    present = set(metrics.controller.astype(str))
    unknown = sorted(present - set(names()))
    if unknown:
        raise ConfigError(f"{path}: unknown controller(s) {', '.join(unknown)} (known: {', '.join(names())}; "
                          "a plug-in's: --plugin FILE.py)")
    if REFERENCE not in present or len(present) < 2:
        raise ConfigError(f"{path}: Table III compares every controller with the {REFERENCE}: "
                          f"needs its rows and another's (found {', '.join(sorted(present)) or 'none'})")
    for col in ("movement", *metric_names(), "qp_failures", "qp_fallbacks", "min_distance_m", "point_switches"):
        values = pd.to_numeric(metrics[col], errors="coerce")
        bad = values.isna() | ~np.isfinite(values.astype(float))
        if bad.any():
            row = int(np.flatnonzero(bad.to_numpy())[0])
            raise ConfigError(f"{path}: column {col}, row {row + 2}: '{metrics[col].iloc[row]}' is not a finite number")
        metrics[col] = values
    twice = metrics.duplicated(["controller", "movement"])
    if twice.any():
        row = int(np.flatnonzero(twice.to_numpy())[0])
        raise ConfigError(f"{path}: row {row + 2}: {metrics.controller.iloc[row]} movement {metrics.movement.iloc[row]:g} "
                          "is listed twice; delete one of the rows")
    if not metrics["collided"].astype(str).str.lower().isin(["true", "false", "1", "0"]).all():
        raise ConfigError(f"{path}: column collided: expected True or False")
    metrics["collided"] = metrics["collided"].astype(str).str.lower().isin(["true", "1"])
    from igtbench.experiments.report_inputs import check_metrics_pairs, check_prediction_error

    check_metrics_pairs(metrics, path)
    pe = check_prediction_error(pe, out_dir / "prediction_error.csv")
    with lock() if lock else nullcontext():
        return build_report(out_dir, metrics, pe, title, kept_task_kind(out_dir))


def kept_task_kind(out_dir: Path) -> str:
    """The task of the robot kept in a results folder (the C-arm's without one): the units its
    tables show f_ps and f_vt in."""
    from igtbench.io import KEPT_ROBOT
    from igtbench.model.specs import load_robot_spec

    kept = out_dir / KEPT_ROBOT
    return load_robot_spec(kept).task.kind if kept.is_file() else "angular_velocity"
