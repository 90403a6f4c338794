"""Out-of-sample evaluation on a scene family: every movement on every drawn scene, the
controllers paired, the verdicts pooled over the scenes with exact intervals.

Each scene is an ordinary evaluation in ``DIR/scenes/<scene>/`` (checkpointed, resumable, its
own Table III); ``DIR`` holds the pooled outputs: metrics.csv (with the scene), safety.{csv,md}
(collision and breach rates with exact 95 % intervals), depth.{csv,md} (the collision depth
distribution), scenes.{csv,md} (per scene, with the discordant pairs) and paired.{csv,md}
(paired by scene and movement, so every comparison is within a scene).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from igtbench.experiments.evaluation import EVALUATION, EvaluationSpec, run_evaluation
from igtbench.experiments.margins import check_start_outside_margins
from igtbench.experiments.parallel import Runner
from igtbench.experiments.records import Column, RunRow
from igtbench.experiments.scene_sets import SceneSet, StageInputs, check_disjoint
from igtbench.experiments.stats import (
    breached,
    controller_order,
    paired_markdown,
    paired_tests,
    rate_text,
    safety_markdown,
    safety_summary,
)
from igtbench.folder import RunFolder, Stage
from igtbench.io import CommandSettings, write_atomic
from igtbench.model.world import load_world
from igtbench.report.tables import Table

FAMILY_EVALUATION = Stage("family-evaluation", "family_evaluation.json", ("family_evaluation.json",), precedence=55)
DEPTH_QUANTILES = (0.25, 0.5, 0.75, 0.9)


def scene_folder(out_dir: Path, scene_file: str) -> Path:
    return out_dir / "scenes" / Path(scene_file).stem


def run_family_evaluation(
    out_dir: Path,
    spec: EvaluationSpec,
    scene_set: SceneSet,
    runner: Runner,
    seed: int | None,
    tuned: dict[str, StageInputs] | None = None,
    force: bool = False,
    config: CommandSettings | None = None,
    on_done: Callable[[RunRow], None] | None = None,
) -> pd.DataFrame:
    """Evaluate ``spec``'s controllers on every scene of ``scene_set`` (``spec.scenario`` is
    replaced by each scene; ``seed``: the movements'); refuse first if a scene or the movement
    seed was used by a tune of a controller evaluated (``tuned``: controller -> its tune's
    inputs). Return the pooled safety table."""
    started = time.time()
    top = {"scene_set": scene_set.describe(), "evaluation": {k: v for k, v in spec.to_json().items()
                                                            if k not in ("scenario", "scenario_sha256")}}
    # Checked on the drawn scenes before anything is written; the folder then keeps its own copies.
    drawn = replace(scene_set, root=None).files()
    inputs = StageInputs.of_files("out-of-sample evaluation", drawn, seed, [scene_set.describe()])
    for controller, stage in (tuned or {}).items():
        check_disjoint(inputs, stage, f"the parameters of {controller}")
    for f in drawn:
        check_start_outside_margins(load_world(scene_set.robot(), f), spec.margins(), f"evaluate: scene {Path(f).stem}")
    with RunFolder(FAMILY_EVALUATION, out_dir).open(top, force=force, refuse_finished=False) as folder:
        files = replace(scene_set, root=out_dir / "scene_files").files()
        frames = []
        for f in files:
            sub = scene_folder(out_dir, f)
            scene_spec = replace(spec, robot=scene_set.robot(), scenario=f)
            if force or not RunFolder(EVALUATION, sub).finished(scene_spec.to_json()):
                run_evaluation(sub, scene_spec, runner, seed, force=force, on_done=on_done)
            frame = pd.read_csv(sub / "metrics.csv")
            frame.insert(0, "scene", Path(f).stem)
            frames.append(frame)
        metrics = pd.concat(frames, ignore_index=True)
        summary = write_pooled_report(out_dir, metrics, scene_set)
        folder.write_manifest(
            top | {"stage_inputs": inputs.to_json(),
                   "tuned_stage_inputs": {c: s.to_json() for c, s in (tuned or {}).items()}} | (config or {}),
            seed=seed, wall_time_s=time.time() - started, **runner.describe())
    return summary


def _as_bool(series: pd.Series) -> pd.Series:
    return series.astype(str).str.lower().isin(["true", "1"])


def depth_frame(metrics: pd.DataFrame) -> pd.DataFrame:
    """The collision depth distribution per controller: colliding runs, quantiles and max [m]."""
    rows = []
    for c in controller_order(set(metrics.controller.astype(str))):
        g = metrics[(metrics.controller == c) & metrics.collided]
        depth = g.collision_depth_m.to_numpy(float) if "collision_depth_m" in g else (-g.min_distance_m).clip(0.0).to_numpy()
        row: dict[str, Column] = {"controller": c, "runs": int((metrics.controller == c).sum()), "collisions": len(depth)}
        for q in DEPTH_QUANTILES:
            row[f"depth_p{int(100 * q)}_m"] = float(np.quantile(depth, q)) if len(depth) else np.nan
        row["depth_max_m"] = float(depth.max()) if len(depth) else np.nan
        rows.append(row)
    return pd.DataFrame(rows)


def depth_markdown(depth: pd.DataFrame, title: str) -> str:
    table = Table(["controller", "collisions", *(f"p{int(100 * q)} [mm]" for q in DEPTH_QUANTILES), "max [mm]"],
                  title=f"{title}: collision depth (deepest penetration per colliding run)")
    for r in depth.itertuples(index=False):
        cells = [f"{1e3 * getattr(r, f'depth_p{int(100 * q)}_m'):.1f}" if r.collisions else "-" for q in DEPTH_QUANTILES]
        table.add(r.controller, rate_text(int(r.collisions), int(r.runs)), *cells,
                  f"{1e3 * r.depth_max_m:.1f}" if r.collisions else "-")
    return table.markdown()


def scenes_frame(metrics: pd.DataFrame, reference: str) -> pd.DataFrame:
    """Per scene and controller: collisions and breaches, and against ``reference`` the
    discordant pairs of each (only the reference had it / only the controller had it)."""
    rows = []
    metrics = metrics.assign(breach=breached(metrics))
    for scene, g in metrics.groupby("scene", sort=True):
        ref = g[g.controller == reference].set_index("movement")
        for c in controller_order(set(g.controller.astype(str))):
            h = g[g.controller == c].set_index("movement")
            row: dict[str, Column] = {"scene": scene, "controller": c, "movements": len(h),
                                      "collisions": int(h.collided.sum()), "breaches": int(h.breach.sum())}
            if c != reference:
                j = h.merge(ref, left_index=True, right_index=True, suffixes=("", "_ref"))
                for e in ("collided", "breach"):
                    row[f"{e}_only_reference"] = int((j[f"{e}_ref"] & ~j[e]).sum())
                    row[f"{e}_only_controller"] = int((j[e] & ~j[f"{e}_ref"]).sum())
            rows.append(row)
    return pd.DataFrame(rows)


def scenes_markdown(frame: pd.DataFrame, title: str) -> str:
    table = Table(["scene", "controller", "collisions", "breaches", "collision pairs only ref / only ctrl",
                   "breach pairs only ref / only ctrl"], title=f"{title}: per scene")
    for r in frame.to_dict("records"):
        disc = [f"{int(r[f'{e}_only_reference'])} / {int(r[f'{e}_only_controller'])}"
                if not pd.isna(r.get(f"{e}_only_reference", np.nan)) else "" for e in ("collided", "breach")]
        table.add(r["scene"], r["controller"], rate_text(r["collisions"], r["movements"]),
                  rate_text(r["breaches"], r["movements"]), *disc)
    return table.markdown()


def write_pooled_report(out_dir: Path, metrics: pd.DataFrame, scene_set: SceneSet) -> pd.DataFrame:
    """The pooled outputs of DIR (see the module's docstring); return the safety table."""
    from igtbench.experiments.stats import REFERENCE

    metrics = metrics.copy()
    metrics["collided"] = _as_bool(metrics["collided"])
    if "ended_in_contact" in metrics:
        metrics["ended_in_contact"] = _as_bool(metrics["ended_in_contact"])
    n_scenes, n_mov = metrics.scene.nunique(), metrics.movement.nunique()
    title = (f"Out of sample: {n_scenes} scenes of {Path(scene_set.family).name} (scene seed {scene_set.seed}) "
             f"x {n_mov} movements")
    write_atomic(out_dir / "metrics.csv", metrics.to_csv(index=False, float_format="%.9g"))
    safety = safety_summary(metrics)
    write_atomic(out_dir / "safety.csv", safety.to_csv(index=False, float_format="%.6g"))
    write_atomic(out_dir / "safety.md", safety_markdown(safety, title))
    depth = depth_frame(metrics)
    write_atomic(out_dir / "depth.csv", depth.to_csv(index=False, float_format="%.6g"))
    write_atomic(out_dir / "depth.md", depth_markdown(depth, title))
    present = set(metrics.controller.astype(str))
    if REFERENCE in present and len(present) > 1:
        scenes = scenes_frame(metrics, REFERENCE)
        write_atomic(out_dir / "scenes.csv", scenes.to_csv(index=False))
        write_atomic(out_dir / "scenes.md", scenes_markdown(scenes, title))
        paired = paired_tests(metrics, on=("scene", "movement"))
        write_atomic(out_dir / "paired.csv", paired.to_csv(index=False, float_format="%.6g"))
        write_atomic(out_dir / "paired.md", paired_markdown(paired, f"{title}: paired by scene and movement"))
    return safety


def report_family(out_dir: Path) -> pd.DataFrame:
    """``igtbench report`` on a family evaluation: the pooled tables again, from the scenes'
    metrics.csv files (``igtbench report DIR/scenes/<scene>`` rebuilds one scene's own tables)."""
    import json

    from igtbench.config import ConfigError

    try:
        drawn = json.loads((out_dir / "manifest.json").read_text(encoding="utf-8"))["config"]["scene_set"]
        scene_set = SceneSet(str(drawn["family"]), int(drawn["count"]), int(drawn["seed"]))
    except (OSError, ValueError, KeyError, TypeError):
        raise ConfigError(f"{out_dir}/manifest.json: missing or damaged (run igtbench evaluate --family first)") from None
    frames = []
    scenes = out_dir / "scenes"
    for sub in sorted(p for p in scenes.iterdir() if (p / "metrics.csv").is_file()) if scenes.is_dir() else []:
        frame = pd.read_csv(sub / "metrics.csv")
        frame.insert(0, "scene", sub.name)
        frames.append(frame)
    if not frames:
        raise ConfigError(f"{out_dir}/scenes: holds no scene's evaluation")
    return write_pooled_report(out_dir, pd.concat(frames, ignore_index=True), scene_set)
