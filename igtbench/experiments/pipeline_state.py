"""The typed records of a pipeline run: the inputs every stage reads, the state the stages hand
on, and the summary the pipeline's manifest keeps.

:class:`PipelineSummary` is written by :meth:`PipelineSummary.to_json` only (the manifest's
``summary``); its tunes are :class:`~igtbench.experiments.tune_summary.TuneRecord` entries.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from igtbench.control.controllers import ControllerParams
from igtbench.experiments.margins import StartClearance
from igtbench.experiments.metrics import MetricsConfig
from igtbench.experiments.parallel import Runner
from igtbench.experiments.pipeline_config import Pipeline, Reference
from igtbench.experiments.tune_summary import TunedParams, TuneRecord
from igtbench.experiments.tuning import TuningConfig
from igtbench.model.world import World
from igtbench.sim.movements import MovementSet
from igtbench.sim.operators import StudyConfig


@dataclass(frozen=True)
class PipelineInputs:
    """What every stage reads: the pipeline, its configs, scene and movement sets, all checked."""

    out_dir: Path
    pipe: Pipeline
    quick: bool
    runner: Runner
    say: Callable[[str], None]
    reference: Reference
    tuning: TuningConfig
    metrics: MetricsConfig
    tune_metrics: MetricsConfig  # ``metrics`` with the pipeline's t_c weight
    robot: str | None  # the scene's files as the specs keep them (None: the default)
    scenario: str | None
    world: World
    clearance: StartClearance
    tune_set: MovementSet
    eval_set: MovementSet
    study: StudyConfig | None  # None: the pipeline runs no study
    factorial_config: Path

    @property
    def factorial_quick(self) -> bool:
        return self.quick or self.pipe.factorial.quick


@dataclass(frozen=True)
class PipelineState:
    """What the stages have handed on: each stage returns a new state with its own results."""

    tunes: Mapping[str, TuneRecord] = field(default_factory=dict)  # tune folder -> its record
    best: Mapping[str, TunedParams] = field(default_factory=dict)  # controller -> the evaluated N, S, eps_ub
    params: Mapping[str, ControllerParams] = field(default_factory=dict)  # controller -> its evaluated parameters
    table: pd.DataFrame | None = None  # Table III (simulation)
    study_table: pd.DataFrame | None = None  # Table III (VR rows)
    factorial_md: str = ""


@dataclass(frozen=True)
class SceneChallenge:
    """How hard the evaluation movements are on the pipeline's scene: the share that hit an
    obstacle under ideal tracking without avoidance, and the share of samples within d_min."""

    scene: str
    sid_m: float | None  # the source-image distance (None: a robot that is not a C-arm)
    challenge_rate: float
    near_share: float


@dataclass(frozen=True)
class PipelineSummary:
    """What a finished pipeline reports: its sizes, every tune, the evaluated parameters, the
    scene's start clearance and challenge, and the wall times and movement seeds of its stages."""

    quick: bool
    pipeline: Pipeline
    tunes: Mapping[str, TuneRecord]
    best: Mapping[str, TunedParams]
    start_clearance_m: float
    challenge: SceneChallenge
    wall_time_s: float
    stage_wall_time_s: Mapping[str, float]
    stage_seeds: Mapping[str, int | None]

    def to_json(self) -> dict[str, Any]:
        """The pipeline manifest's ``summary``."""
        return {"quick": self.quick, "pipeline": self.pipeline.model_dump(),
                "tuning": {name: r.to_json() for name, r in self.tunes.items()},
                "best": {c: b.model_dump() for c, b in self.best.items()},
                "evaluated_setting": self.pipeline.tuning.evaluated_setting, "start_clearance_m": self.start_clearance_m,
                "challenge": vars(self.challenge), "wall_time_s": self.wall_time_s,
                "stage_wall_time_s": dict(self.stage_wall_time_s), "stage_seeds": dict(self.stage_seeds)}
