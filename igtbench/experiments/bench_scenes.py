"""The benchmark's named scenes (``igtbench bench --scene``).

"paper" (the default): the paper's conditions, the scene and the calibrated movements of the
pipeline (``experiments/paper.yaml``), where both controllers work near the table. "table": the
table-only scene with the default movements, to compare with benchmarks of earlier versions.
"panda": the Franka Panda's factorial scene (``experiments/factorial_panda.yaml``: the hand in a
cabinet, the self pairs constrained), its movements and its S with eps_ub = 25 mm, as the Panda's
other benchmarks run it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from igtbench.config import ConfigError
from igtbench.experiments.pipeline_config import load_pipeline, scene_files
from igtbench.io import portable_path
from igtbench.model.specs import TABLE_ROBOT, TABLE_SCENARIO
from igtbench.sim.movements import MovementSettings

BENCH_SCENES = ("paper", "table", "panda")
PANDA_EPS_UB_M = 0.025  # the larger margin of the Panda's factorial


@dataclass(frozen=True)
class BenchScene:
    """Where the benchmark runs: robot and scenario files (None: the defaults), the movements, and
    the MPC parameters that differ from the controllers' defaults there (none: the paper's)."""

    name: str
    description: str
    robot: str | Path | None
    scenario: str | Path | None
    movements: MovementSettings
    params: dict[str, Any] = field(default_factory=dict)


def table_scene() -> BenchScene:
    """The table-only scene with the default movements: its start and obstacles are the same in
    every version, to compare with benchmarks of earlier versions."""
    return BenchScene("table", "the table-only scene, default movements", TABLE_ROBOT, TABLE_SCENARIO,
                      MovementSettings())


def bench_scene(name: str = "paper") -> BenchScene:
    """The benchmark scene ``name`` (one of :data:`BENCH_SCENES`)."""
    if name == "table":
        return table_scene()
    if name == "panda":
        return panda_scene()
    if name != "paper":
        raise ConfigError(f"--scene: unknown bench scene '{name}' (choose {', '.join(BENCH_SCENES)})")
    pipe = load_pipeline()
    robot, scenario = scene_files(pipe)
    mv = pipe.movements
    return BenchScene("paper", f"the paper scene (experiments/paper.yaml), its movements ({mv.segments} x "
                      f"{mv.segment_duration_s:g} s, +-{mv.speed_max_rad_s:g} rad/s)", robot, scenario, mv)


def panda_scene() -> BenchScene:
    """The Panda's factorial scene, movements and parameters (module doc)."""
    from igtbench.defaults import EXPERIMENTS_DIR
    from igtbench.experiments.ablation import expanded_scenes, load_ablation_config

    cfg, base = load_ablation_config(EXPERIMENTS_DIR / "factorial_panda.yaml")
    robot, scenario, _ = next(iter(expanded_scenes(cfg, base).values()))
    mv = cfg.movements.settings()
    return BenchScene("panda", f"the Franka Panda's factorial scene (experiments/factorial_panda.yaml), its "
                      f"movements ({mv.segments} x {mv.segment_duration_s:g} s, +-{mv.speed_max_rad_s:g} m/s), "
                      f"S = {cfg.S:g}, eps_ub = {1e3 * PANDA_EPS_UB_M:g} mm",
                      portable_path(robot), portable_path(scenario), mv,
                      params={"S": cfg.S, "eps_ub": PANDA_EPS_UB_M})
