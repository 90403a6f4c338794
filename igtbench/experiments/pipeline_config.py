"""The schema of a pipeline file (``experiments/paper.yaml``, ``experiments/paper_panda.yaml``):
which controllers every stage runs, which stages run, their sizes, the scene and the reference.

Read by :func:`load_pipeline`; every bad value is one line naming the file. The orchestration is
:mod:`igtbench.experiments.paper`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, field_validator, model_validator

from igtbench.config import ConfigError, StrictModel, load_model, parse_model
from igtbench.control.registry import BUILT_IN, entry
from igtbench.defaults import EXPERIMENTS_DIR
from igtbench.experiments.tune_summary import TunedParams
from igtbench.experiments.tuning import TuningConfig
from igtbench.io import portable_path
from igtbench.limits import at_most
from igtbench.sim.movements import MovementSettings

DEFAULT_PIPELINE = EXPERIMENTS_DIR / "paper.yaml"
DEFAULT_FACTORIAL = EXPERIMENTS_DIR / "factorial.yaml"
DEFAULT_REFERENCE = EXPERIMENTS_DIR / "paper_reference.yaml"

Count = Annotated[int, Field(ge=1), at_most("MAX_MOVEMENTS")]
Seed = Annotated[int, Field(ge=0), at_most("MAX_SEED")]
Calls = Annotated[int, Field(ge=1), at_most("MAX_TUNING_CALLS")]

StageName = Literal["tuning", "evaluation", "study", "factorial"]
PIPELINE_STAGES: tuple[StageName, ...] = ("tuning", "evaluation", "study", "factorial")  # the order they run in


class TuningSize(StrictModel):
    count: Count = 30
    seed: Seed = 1  # of the tuning movements
    calls: Calls = 40
    n_initial_points: Calls = 10
    # Weight of t_c in the tuning cost, replacing configs/metrics.yaml's (None keeps it); see
    # experiments/paper.yaml for why the pipeline sets 0.
    t_c_weight: Annotated[float, Field(ge=0.0), at_most("MAX_COST_FACTOR")] | None = None
    # One tune per optimiser seed (skopt's random_state) and per horizon setting, so that Table II
    # shows how far the optimum moves between seeds.
    bo_seeds: list[Seed] = Field(default_factory=lambda: [0], min_length=1, max_length=10)
    fixed_N: Annotated[int, Field(ge=2, le=200)] | None = 16  # tune S and eps_ub at this N (the paper's); None: not
    free_N: bool = True  # also tune N (within configs/tuning.yaml's search bounds)

    @model_validator(mode="after")
    def _initial_within_calls(self) -> TuningSize:
        if self.n_initial_points > self.calls:
            raise ValueError(f"n_initial_points ({self.n_initial_points}) exceeds calls ({self.calls}): "
                             "the optimiser would never fit its model")
        if self.fixed_N is None and not self.free_N:
            raise ValueError("fixed_N is null and free_N false: no tune left to run")
        if len(set(self.bo_seeds)) != len(self.bo_seeds):
            raise ValueError(f"bo_seeds: {self.bo_seeds} lists a seed twice")
        return self

    def runs(self, controllers: tuple[str, ...]) -> list[TuneRun]:
        """Every tune, controller by controller: the fixed-N ones first (the evaluation's)."""
        horizons = ([self.fixed_N] if self.fixed_N is not None else []) + ([None] if self.free_N else [])
        return [TuneRun(c, n, seed) for c in controllers for n in horizons for seed in self.bo_seeds]

    @property
    def evaluated_setting(self) -> str:
        """The tunes whose best parameters the evaluation and the study use: N fixed (the paper's
        Table II) if the pipeline tunes at a fixed N, else N free."""
        return f"N = {self.fixed_N}" if self.fixed_N is not None else "N free"


@dataclass(frozen=True)
class TuneRun:
    """One tune of the pipeline: a controller, N fixed (or None: searched), an optimiser seed."""

    controller: str
    horizon: int | None
    bo_seed: int

    @property
    def setting(self) -> str:
        return "N free" if self.horizon is None else f"N = {self.horizon}"

    @property
    def folder(self) -> str:
        return f"tune_{self.controller}_{'Nfree' if self.horizon is None else f'N{self.horizon}'}_bo{self.bo_seed}"

    def config(self, base: TuningConfig) -> TuningConfig:
        """``base`` with this run's optimiser seed, and N held at its value (the initial points
        moved to it) when fixed."""
        data: dict[str, Any] = {**base.model_dump(), "random_state": self.bo_seed}
        if self.horizon is not None:
            data["search"]["N"] = {"low": self.horizon, "high": self.horizon}
            data["initial_points"] = {c: [[self.horizon, *p[1:]] for p in pts] for c, pts in data["initial_points"].items()}
        return TuningConfig.model_validate(data)


class EvaluationSize(StrictModel):
    count: Count = 60
    seed: Seed = 2


class StudySize(StrictModel):
    participants: Annotated[int, Field(ge=2), at_most("MAX_PARTICIPANTS")] = 21
    trials: Annotated[int, Field(ge=1), at_most("MAX_TRIALS")] = 6
    seed: Seed = 3
    config: str | None = None  # the study config, relative to the pipeline file (default configs/study.yaml)


class FactorialStage(StrictModel):
    """The paired factorial of the point models (igtbench/experiments/ablation.py and factorial.py):
    its design is in its own config, whose ``quick`` sizes a quick pipeline uses."""

    config: str | None = None  # relative to the pipeline file; default experiments/factorial.yaml
    count: Count | None = None  # paired movements per cell (default: the config's)
    quick: bool = False  # run the config's quick sizes (a quick pipeline always does)

    @model_validator(mode="before")
    @classmethod
    def _no_run_key(cls, data: Any) -> Any:
        if isinstance(data, dict) and "run" in data:
            raise ValueError("run: whether the factorial runs is said by the pipeline's stages list "
                             "(leave factorial out of it), not by factorial.run")
        return data


class SceneFiles(StrictModel):
    """Robot and scenario files, relative to the pipeline file."""

    robot: str
    scenario: str


class QuickSizes(StrictModel):
    tuning: dict[str, Any] = Field(default_factory=dict)
    evaluation: dict[str, int] = Field(default_factory=dict)
    study: dict[str, int] = Field(default_factory=dict)


class Pipeline(StrictModel):
    # The controllers every stage runs (registered ones with N, S and eps_ub: they are tuned).
    controllers: list[str] = Field(default_factory=lambda: list(BUILT_IN), min_length=1)
    # The stages that run, in the order of PIPELINE_STAGES; the evaluation and the study run the tuned parameters.
    stages: list[StageName] = Field(default_factory=lambda: list(PIPELINE_STAGES), min_length=1)
    scene: SceneFiles | None = None  # every stage's scene but the factorial's (default: the clinical one)
    # The published values printed beside ours, relative to this file (default: the paper's,
    # experiments/paper_reference.yaml); a controller it does not list is shown without them.
    reference: str | None = None
    movements: MovementSettings = Field(default_factory=MovementSettings)  # of the tuning and evaluation sets
    tuning: TuningSize
    evaluation: EvaluationSize
    study: StudySize = Field(default_factory=StudySize)
    factorial: FactorialStage = Field(default_factory=FactorialStage)
    quick: QuickSizes = Field(default_factory=QuickSizes)

    @field_validator("controllers")
    @classmethod
    def _tunable(cls, names: list[str]) -> list[str]:
        from igtbench.control.registry import names as registered

        for n in names:
            if n not in registered():
                raise ValueError(f"'{n}' is not a registered controller ({', '.join(registered())})")
            if not entry(n).tunable:
                raise ValueError(f"'{n}' has no N, S and eps_ub to tune")
        if len(set(names)) != len(names):
            raise ValueError(f"{names} names a controller twice")
        return names

    @field_validator("stages")
    @classmethod
    def _ordered(cls, stages: list[StageName]) -> list[StageName]:
        if len(set(stages)) != len(stages):
            raise ValueError(f"{stages} names a stage twice")
        if stages != sorted(stages, key=PIPELINE_STAGES.index):
            raise ValueError(f"{stages}: list the stages in the order they run ({', '.join(PIPELINE_STAGES)})")
        needs = [s for s in stages if s in ("evaluation", "study")]
        if needs and "tuning" not in stages:
            raise ValueError(f"{', '.join(needs)} run(s) the tuned parameters: add tuning")
        return stages

    def runs(self, stage: StageName) -> bool:
        return stage in self.stages

    @property
    def tune_runs(self) -> list[TuneRun]:
        """Every tune of the tuning stage (none without it)."""
        return self.tuning.runs(tuple(self.controllers)) if self.runs("tuning") else []

    def sized(self, quick: bool, source: str = "pipeline") -> Pipeline:
        if not quick:
            return self
        data = self.model_dump() | {"tuning": self.tuning.model_dump() | self.quick.tuning,
                                    "evaluation": self.evaluation.model_dump() | self.quick.evaluation,
                                    "study": self.study.model_dump() | self.quick.study}
        return parse_model(Pipeline, data, f"{source} (with its quick sizes)")


def load_pipeline(path: Path | str | None = None, quick: bool = False) -> Pipeline:
    """The pipeline, at its quick sizes if asked; every bad value is one line naming the file."""
    return load_model(Pipeline, path or DEFAULT_PIPELINE).sized(quick, str(path or DEFAULT_PIPELINE))


def relative_file(source: Path | str | None, name: str) -> Path:
    """``name`` as the pipeline file ``source`` (default: the shipped one) names it: relative to it."""
    return Path(source or DEFAULT_PIPELINE).resolve().parent / name


def scene_files(pipe: Pipeline, source: Path | str | None = None) -> tuple[str | None, str | None]:
    """The robot and scenario files of the pipeline's scene (``source``: its file, which the
    paths are relative to), as portable paths; (None, None) for the default scene."""
    if pipe.scene is None:
        return None, None
    return portable_path(relative_file(source, pipe.scene.robot)), portable_path(relative_file(source, pipe.scene.scenario))


def factorial_file(pipe: Pipeline, source: Path | str | None = None) -> Path:
    """The factorial's design file (default experiments/factorial.yaml)."""
    return relative_file(source, pipe.factorial.config) if pipe.factorial.config else DEFAULT_FACTORIAL


def reference_file(pipe: Pipeline, source: Path | str | None = None) -> Path:
    """The file of the values printed beside ours (default experiments/paper_reference.yaml)."""
    return relative_file(source, pipe.reference) if pipe.reference else DEFAULT_REFERENCE


def stage_seeds(pipe: Pipeline, factorial_config: Path) -> dict[str, int | None]:
    """The movement seed of each stage (the study's: of its population and targets; None: not run)."""
    from igtbench.experiments.ablation import load_ablation_config

    return {"tuning": pipe.tuning.seed if pipe.runs("tuning") else None,
            "evaluation": pipe.evaluation.seed if pipe.runs("evaluation") else None,
            "study": pipe.study.seed if pipe.runs("study") else None,
            "factorial": load_ablation_config(factorial_config)[0].movements.seed if pipe.runs("factorial") else None}


def check_stage_seeds(source: Path, pipe: Pipeline, factorial_config: Path) -> None:
    """The factorial's movements are drawn apart from Table III's and the tuning's: a seed of its
    own (the same seed would make its movements the first of the evaluation's)."""
    seeds = stage_seeds(pipe, factorial_config)
    for stage in ("tuning", "evaluation"):
        if seeds["factorial"] is not None and seeds["factorial"] == seeds[stage]:
            raise ConfigError(f"{source}: the factorial's movement seed ({factorial_config.name}: movements.seed "
                              f"{seeds['factorial']}) is also the {stage} seed; give it a seed of its own")


class MeanSd(StrictModel):
    """A controller's published Table III row: the mean and sd of each metric."""

    mean: dict[str, float]
    sd: dict[str, float]


class PublishedRows(StrictModel):
    """Published Table III rows: the t-test row, each controller's means and sds, and (the VR
    rows) the share of trials that collided per controller, in per cent."""

    t_test: dict[str, int]
    controllers: dict[str, MeanSd]
    collisions_pct: dict[str, float] | None = None

    @model_validator(mode="before")
    @classmethod
    def _controller_keys(cls, data: Any) -> Any:
        """The file lists each controller's rows under its name, beside ``t_test``."""
        if not isinstance(data, dict):
            return data
        own = {"t_test", "collisions_pct"}
        return {k: v for k, v in data.items() if k in own} | {"controllers": {k: v for k, v in data.items() if k not in own}}


class Reference(StrictModel):
    """The published values printed beside ours (``experiments/paper_reference.yaml``)."""

    table_ii: dict[str, TunedParams]
    table_iii_sim: PublishedRows
    table_iii_vr: PublishedRows


def load_reference(pipe: Pipeline, source: Path | str | None = None) -> Reference:
    return load_model(Reference, reference_file(pipe, source))
