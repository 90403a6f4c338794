"""The shared default values, in one place; each is also a config key where a user may change it.

- ``REPO_ROOT``: the repository the package is installed from (editable); the shipped
  ``configs/`` and ``experiments/`` live there.

- ``SAMPLE_TIME_S``: the controller's sample time Ts (``ts_s`` of the controller parameters); a
  movement's step count and the ideal tracker of the challenge rate use it too.
- ``NEAR_OBSTACLE_M``: d_min of the metric t_ob, "time near obstacles" (``d_min_m`` of
  ``configs/metrics.yaml``), also the "within 2.5 cm" of the challenge report.
- ``POINT_SMOOTHING_M``: the threshold of the predictive controller's point smoothing (Alg. 3,
  ``point_smoothing_m`` of the controller parameters). The paper calls both thresholds d_min and
  gives both 2.5 cm; they are separate settings here.
"""

from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
SAMPLE_TIME_S = 0.1
NEAR_OBSTACLE_M = 0.025
POINT_SMOOTHING_M = 0.025
