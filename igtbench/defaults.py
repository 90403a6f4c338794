"""The shared default values, in one place, and where the shipped data is.

- ``CONFIG_DIR``, ``EXPERIMENTS_DIR``: the shipped configs (robot, scenario, metrics, tuning,
  study) and experiment descriptions (pipeline, ablation, the paper's reference numbers). They are
  package data (``igtbench/data/``), found with :mod:`importlib.resources`, so an installed
  package (editable or not) runs from any folder. The repository's top-level ``configs/`` and
  ``experiments/`` are links to these folders.
- ``REPO_ROOT``: the folder the package directory is in (the repository for an editable install).

Each value below is also a config key where a user may change it:

- ``SAMPLE_TIME_S``: the controller's sample time Ts (``ts_s`` of the controller parameters); a
  movement's step count and the ideal tracker of the challenge rate use it too.
- ``NEAR_OBSTACLE_M``: d_min of the metric t_ob, "time near obstacles" (``d_min_m`` of
  ``configs/metrics.yaml``), also the "within 2.5 cm" of the challenge report.
- ``POINT_SMOOTHING_M``: the threshold of the predictive controller's point smoothing (Alg. 3,
  ``point_smoothing_m`` of the controller parameters). The paper calls both thresholds d_min and
  gives both 2.5 cm; they are separate settings here.
"""

from importlib.resources import files
from pathlib import Path


def _package_folder(name: str) -> Path:
    """A folder of package data as a file-system path (the loaders read files by path)."""
    folder = files("igtbench").joinpath("data", name)
    if not isinstance(folder, Path):  # a zipped install: its data would first need extracting
        raise RuntimeError(f"igtbench's data folder {name!r} is not on the file system ({folder}); install the package unzipped")
    return folder.resolve()


REPO_ROOT = Path(__file__).resolve().parent.parent
CONFIG_DIR = _package_folder("configs")
EXPERIMENTS_DIR = _package_folder("experiments")
SAMPLE_TIME_S = 0.1
NEAR_OBSTACLE_M = 0.025
POINT_SMOOTHING_M = 0.025
