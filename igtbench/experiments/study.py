"""The virtual-operator study: every simulated participant does every trial with both controllers.

It is an evaluation whose input sources are closed-loop operators instead of open-loop step
movements, so it runs through the same checkpointed task runner (``DIR/runs/``, resumable) and
its Table III rows come from the same code as ``igtbench evaluate``. On top of the evaluation's
outputs it writes ``trials.csv`` (one row per participant, trial and controller, with the
counterbalanced order, whether the target was reached and the time to it), ``collisions.*``,
``operators.csv`` and ``targets.csv``.

The counterbalancing (each participant's order of the controllers rotated by one: with two, even
participants start with the baseline, odd ones with the predictive controller) is recorded as in
the paper's design; simulated operators neither learn nor tire,
so the order cannot change their numbers.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, cast

import numpy as np
import pandas as pd
from pydantic import BaseModel

from igtbench.control.registry import BUILT_IN
from igtbench.experiments.evaluation import (
    EVALUATION,
    EvaluationSpec,
    build_report,
    metrics_frame,
    open_folder,
    run_tasks,
)
from igtbench.experiments.margins import check_start_outside_margins
from igtbench.experiments.metrics import EXTRA, metric_names
from igtbench.experiments.parallel import Runner
from igtbench.experiments.prediction import prediction_error_frame
from igtbench.experiments.records import RunRow
from igtbench.experiments.stats import controller_order, rate_text
from igtbench.folder import RunFolder, RunKey, Stage, stage_of
from igtbench.io import CommandSettings, write_atomic
from igtbench.model.world import World
from igtbench.report.tables import Table
from igtbench.sim.operators import (
    StudyConfig,
    TrialJSON,
    choose_targets,
    choose_vias,
    draw_operators,
    trial_record,
)

TITLE = "Table III (virtual-operator study)"
# An evaluation of operator trials: its spec is evaluation.json too; its own files mark it (the
# first of them written before the spec).
STUDY = Stage("study", "evaluation.json", ("operators.csv", "trials.csv"), precedence=50, noun="study",
              run_name=EVALUATION.run_name, numbers=EVALUATION.numbers, flags=(*EVALUATION.flags, "reached"),
              objects=EVALUATION.objects)


def joint_columns(q: Any, prefix: str = "") -> dict[str, float]:
    """``{prefix}q1_rad .. {prefix}qn_rad`` of a pose, one column per joint."""
    return {f"{prefix}q{j + 1}_rad": float(v) for j, v in enumerate(q)}


def study_spec(world: World, cfg: StudyConfig, params: Mapping[str, BaseModel], d_min_m: float,
               robot: str | None = None, scenario: str | None = None) -> EvaluationSpec:
    """The study's trials as an evaluation spec; ``robot`` and ``scenario`` are the files of
    ``world`` (None: the default ones)."""
    targets = choose_targets(world, cfg)
    vias = choose_vias(world, cfg, targets) if cfg.targets.turn else [None] * len(targets)
    records = [trial_record(op, j, targets[j % len(targets)], cfg, vias[j % len(targets)])
               for op in draw_operators(cfg) for j in range(cfg.trials)]
    return EvaluationSpec(robot, scenario, records, {c: p.model_dump() for c, p in params.items()}, d_min_m)


def presentation_order(participant: int, controllers: list[str]) -> list[str]:
    """The order in which ``participant`` drives the controllers: rotated by one per participant
    (a Latin square; with two, even participants start with the first)."""
    k = participant % len(controllers)
    return controllers[k:] + controllers[:k]


def first_controller(participant: int, controllers: list[str] | None = None) -> str:
    return presentation_order(participant, controllers or list(BUILT_IN))[0]


def trials_frame(results: list[RunRow]) -> pd.DataFrame:
    cols = ["participant", "trial", "controller", "order", *metric_names(), *EXTRA, "reached", "time_to_target_s",
            "final_error_rad"]
    controllers = controller_order({r.controller for r in results})
    rows = []
    for r in results:
        order = 1 + presentation_order(r.integer("participant"), controllers).index(r.controller)
        rows.append({**{k: r[k] for k in cols if k in r}, "order": order})
    return pd.DataFrame(rows, columns=cols).sort_values(["participant", "trial", "controller"]).reset_index(drop=True)


def collision_summary(trials: pd.DataFrame) -> pd.DataFrame:
    g = trials.groupby("controller")
    out = pd.DataFrame({
        "trials": g.size(),
        "collisions": g["collided"].sum().astype(int),
        "reached": g["reached"].sum().astype(int),
        "median_time_to_target_s": g["time_to_target_s"].median(),
    })
    out["collisions_pct"] = 100.0 * out["collisions"] / out["trials"]
    out["reached_pct"] = 100.0 * out["reached"] / out["trials"]
    return out.reset_index()


def collision_markdown(summary: pd.DataFrame, reference: dict[str, float] | None = None) -> str:
    table = Table(["controller", "trials", "collisions [95 % CI]", "collisions [%]", "paper [%]", "reached [%]",
                   "median time to target [s]"])
    for _, r in summary.iterrows():
        paper = f"{reference[r.controller]:.1f}" if reference and r.controller in reference else ""
        table.add(r.controller, int(r.trials), rate_text(int(r.collisions), int(r.trials)), f"{r.collisions_pct:.1f}", paper,
                  f"{r.reached_pct:.1f}", "" if math.isnan(r.median_time_to_target_s) else f"{r.median_time_to_target_s:.1f}")
    return table.markdown()


def write_study_report(out_dir: Path, results: list[RunRow], reference: dict[str, float] | None = None,
                       title: str = TITLE) -> pd.DataFrame:
    """All outputs from the per-run results; returns Table III (VR rows)."""
    table = build_report(out_dir, metrics_frame(results), prediction_error_frame(results), title=title)
    trials = trials_frame(results)
    write_atomic(out_dir / "trials.csv", trials.to_csv(index=False, float_format="%.9g"))
    coll = collision_summary(trials)
    write_atomic(out_dir / "collisions.csv", coll.to_csv(index=False, float_format="%.6g"))
    write_atomic(out_dir / "collisions.md", collision_markdown(coll, reference))
    return table


def run_study(
    out_dir: Path,
    world: World,
    cfg: StudyConfig,
    params: Mapping[str, BaseModel],
    d_min_m: float,
    runner: Runner,
    force: bool = False,
    on_done: Callable[[RunRow], None] | None = None,
    reference: dict[str, float] | None = None,
    config: CommandSettings | None = None,
    robot: str | None = None,
    scenario: str | None = None,
) -> pd.DataFrame:
    """Run (or finish) the study into ``out_dir`` on ``world`` (from the files ``robot`` and
    ``scenario``, None: the default ones); write every output and the manifest."""
    started = time.time()
    spec = study_spec(world, cfg, params, d_min_m, robot, scenario)
    check_start_outside_margins(world, spec.margins(), "study")
    ops = draw_operators(cfg)
    trials = cast(list[TrialJSON], spec.movements[:cfg.trials])
    targets = [np.asarray(r["target_q"]) for r in trials]
    vias = [r.get("via_q") for r in trials]

    def own_files() -> None:
        controllers = controller_order(set(params))
        firsts = [o.to_json() | {"first": first_controller(o.participant, controllers)} for o in ops]
        write_atomic(out_dir / "operators.csv", pd.DataFrame(firsts).to_csv(index=False, float_format="%.6g"))
        write_atomic(out_dir / "targets.csv", pd.DataFrame(
            [{"trial": j, **joint_columns(t), "clearance_m": world.distances.min_distance(t)}
             | ({} if v is None else {**joint_columns(v, "via_"),
                                      "via_clearance_m": world.distances.min_distance(np.asarray(v))})
             for j, (t, v) in enumerate(zip(targets, vias, strict=True))]).to_csv(index=False, float_format="%.6g"))

    with open_folder(out_dir, spec, force, STUDY, before_spec=own_files) as folder:
        results = run_tasks(folder, spec, runner, on_done)
        table = write_study_report(out_dir, results, reference)
        folder.write_manifest((config or {}) | {"study": cfg.model_dump(), "params": spec.params, "d_min_m": d_min_m},
                              seed=cfg.seed, wall_time_s=time.time() - started, **runner.describe())
    return table


def load_results(out_dir: Path) -> list[RunRow]:
    """Every checkpointed trial of a study folder (simulated or with people: its stage names the
    way out of a bad record), in file order, each checked against the key (controller, index) its
    file name stands for."""
    stage = stage_of(out_dir) or STUDY
    folder = RunFolder(stage, out_dir)
    out = []
    for p in sorted((out_dir / "runs").glob("*.json")):
        controller, _, index = p.stem.rpartition("_")
        key: RunKey = {"controller": controller, "movement": int(index) if index.isdigit() else index}
        out.append(RunRow.from_json(folder.check_record(p, key, folder.load(p, stage.run_hint))))
    return out
