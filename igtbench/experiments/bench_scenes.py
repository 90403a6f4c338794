"""The benchmark's named scenes (``igtbench bench --scene``).

"paper" (the default): the paper's conditions, the scene and the calibrated movements of the
pipeline (``experiments/paper.yaml``), where both controllers work near the table. "table": the
table-only scene with the default movements, to compare with benchmarks of earlier versions.
"""

from __future__ import annotations

from igtbench.config import ConfigError
from igtbench.experiments.bench import BenchScene, table_scene
from igtbench.experiments.pipeline_config import load_pipeline, scene_files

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
