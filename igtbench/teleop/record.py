"""A live run on disk: the folder ``igtbench simulate`` writes, plus the stick trace.

trajectory.csv/npz, summary.json and the plots (:func:`igtbench.report.runs.write_run`), the kept robot
and scenario files, ``manifest.json`` (whose config has what ``igtbench view`` needs: controller,
params, index) and ``stick.csv`` (t_s, the stick's axes, three or a twist's six, fractions of the
speed limit, and ``brake``: 1 where the braking override drove the sample).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypedDict

import numpy as np
import pandas as pd

from igtbench.config import ConfigError
from igtbench.io import keep_configs, manifest, write_atomic, write_json
from igtbench.report.runs import write_run
from igtbench.sim.simulator import Trajectory

STICK_AXES = ("x", "y", "z", "wx", "wy", "wz")  # stick.csv's columns: stick_x .. (a twist's angular part: stick_wx ..)


class TrialLabels(TypedDict, total=False):
    """What names a live run of a human study (a free drive has none)."""

    participant: int
    participant_id: str
    trial: int
    label: str  # A or B: the controller as the participant knows it
    status: str  # finished, or incomplete and why


def write_live_run(folder: Path, traj: Trajectory, stick: np.ndarray, params: Any, speed_max_rad_s: float,
                   robot: Path, scenario: Path, config: TrialLabels, seed: int | None = None,
                   brake: np.ndarray | None = None) -> None:
    """Write a live run (``stick``: (K, 3) its stick trace, (K, 6) for a twist; ``brake``: (K,)
    the samples the braking override drove) to ``folder``."""
    write_run(traj, folder, params, {"source": "teleop", **config})
    brake = np.zeros(len(traj.t_s), dtype=bool) if brake is None else np.asarray(brake, dtype=bool)
    write_atomic(folder / "stick.csv", pd.DataFrame(
        {"t_s": traj.t_s, **{f"stick_{axis}": stick[:, i] for i, axis in enumerate(STICK_AXES[:stick.shape[1]])},
         "brake": brake.astype(int)}
    ).to_csv(index=False, float_format="%.6g"))
    digests = keep_configs(folder, robot, scenario)
    write_json(folder / "manifest.json", manifest(
        {"controller": traj.controller, "params": params.model_dump(), "index": traj.movement,
         "speed_max_rad_s": speed_max_rad_s, "robot": "kept", "scenario": "kept", **config, **digests},
        seed=seed))


def drive_folders(out_dir: Path) -> list[Path]:
    """The recorded drives of a free-driving folder, in order."""
    root = out_dir / "drives"
    return sorted(p for p in root.iterdir() if p.is_dir() and p.name.isdigit()) if root.is_dir() else []


def recorded_run(run_dir: Path, index: int | None, controller: str) -> Path | None:
    """The folder of the recorded run that a folder of ``igtbench teleop`` names, for ``igtbench
    view``: a study trial (``--trial`` index and ``--controller``) or a drive (``--movement``,
    default the last); None for other folders."""
    if (run_dir / "human_study.json").is_file():
        trials = sorted((run_dir / "trials").glob(f"{controller}_*")) if (run_dir / "trials").is_dir() else []
        if not trials:
            raise ConfigError(f"--controller: {run_dir} has no finished trial of the {controller} controller")
        by_index = {int(p.name.rsplit("_", 1)[1]): p for p in trials}
        chosen = min(by_index) if index is None else index
        if chosen not in by_index:
            raise ConfigError(f"--trial: {chosen} is not a finished {controller} trial in {run_dir} "
                              f"(indices {', '.join(map(str, sorted(by_index)))})")
        return by_index[chosen]
    if (run_dir / "teleop.json").is_file():
        drives = {int(p.name): p for p in drive_folders(run_dir)}
        if not drives:
            raise ConfigError(f"{run_dir}: no recorded drive yet")
        chosen = max(drives) if index is None else index
        if chosen not in drives:
            raise ConfigError(f"--movement: drive {chosen} is not in {run_dir} (drives {min(drives)}..{max(drives)})")
        return drives[chosen]
    return None
