"""A live run on disk: the folder ``igtbench simulate`` writes, plus the stick trace.

trajectory.csv/npz, summary.json and the plots (:func:`igtbench.runs.write_run`), the kept robot
and scenario files, ``manifest.json`` (whose config has what ``igtbench view`` needs: controller,
params, index) and ``stick.csv`` (t_s and the stick's three axes, fractions of the speed limit).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from igtbench.controllers import ControllerParams
from igtbench.io import keep_configs, manifest, write_atomic, write_json
from igtbench.runs import write_run
from igtbench.simulator import Trajectory


def write_live_run(folder: Path, traj: Trajectory, stick: np.ndarray, params: ControllerParams, speed_max_rad_s: float,
                   robot: Path, scenario: Path, config: dict[str, Any], seed: int | None = None) -> None:
    """Write a live run (``stick``: (K, 3) its stick trace) to ``folder``."""
    write_run(traj, folder, params.distance_lower_bound, params.eps_ub, {"source": "teleop", **config})
    write_atomic(folder / "stick.csv", pd.DataFrame(
        {"t_s": traj.t_s, "stick_x": stick[:, 0], "stick_y": stick[:, 1], "stick_z": stick[:, 2]}
    ).to_csv(index=False, float_format="%.6g"))
    digests = keep_configs(folder, robot, scenario)
    write_json(folder / "manifest.json", manifest(
        {"controller": traj.controller, "params": params.model_dump(), "index": traj.movement,
         "speed_max_rad_s": speed_max_rad_s, "robot": "kept", "scenario": "kept", **config, **digests},
        seed=seed))
