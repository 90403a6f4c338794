"""The parameters of an MPC controller, its point selection (:class:`PointSelection`), and a step's timings.

Apart from :mod:`igtbench.control.controllers`, so that the point-selection strategies
(:mod:`igtbench.control.points`) and the controllers can both use them without an import cycle.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, Literal

from pydantic import AliasChoices, Field, PlainSerializer, PlainValidator, WithJsonSchema, field_validator, model_validator

from igtbench.control.problem import MPCParams
from igtbench.defaults import POINT_SMOOTHING_M
from igtbench.limits import MAX_D_MIN_M


@dataclass(frozen=True)
class PointSelection:
    """Which closest points an MPC's distance rows hold: one per convex **hull** or per **link**,
    at x(k) only or also at the predicted steps n_i (``future``). Named ``{per}_current`` or
    ``{per}_current_future`` in files, records and tables; this value is the only place the
    names are made and read."""

    per: Literal["hull", "link"]
    future: bool

    @property
    def name(self) -> str:
        return f"{self.per}_current{'_future' if self.future else ''}"

    def __str__(self) -> str:
        return self.name

    @classmethod
    def parse(cls, value: PointSelection | str) -> PointSelection:
        """The selection ``value`` names (or is); an unknown name is a ValueError listing the known."""
        if isinstance(value, PointSelection):
            return value
        for selection in POINT_SELECTIONS:
            if selection.name == value:
                return selection
        raise ValueError(f"unknown point selection {value!r} (choose {', '.join(POINT_SELECTION_NAMES)})")


HULL_CURRENT = PointSelection("hull", future=False)  # the paper's baseline
LINK_CURRENT_FUTURE = PointSelection("link", future=True)  # the paper's new controller
# Every selection, in the ablation's order: the paper's two, then one axis each.
POINT_SELECTIONS = (HULL_CURRENT, PointSelection("link", future=False), LINK_CURRENT_FUTURE,
                    PointSelection("hull", future=True))
POINT_SELECTION_NAMES = tuple(s.name for s in POINT_SELECTIONS)


def _parse_points(value: Any) -> PointSelection:
    if not isinstance(value, (str, PointSelection)):
        raise ValueError(f"expected a point selection name ({', '.join(POINT_SELECTION_NAMES)})")
    return PointSelection.parse(value)


# A selection in a config file or spec: its name on disk, the value in memory.
PointSelectionField = Annotated[PointSelection, PlainValidator(_parse_points),
                                PlainSerializer(lambda s: s.name, return_type=str),
                                WithJsonSchema({"enum": list(POINT_SELECTION_NAMES)})]


class ControllerParams(MPCParams):
    """MPC parameters plus the point selection's settings (the future-point ones are ignored by
    strategies without future points)."""

    points: PointSelectionField | None = Field(
        None, description="point selection; default the controller's own (baseline: hull_current, "
                          "predictive: link_current_future)")

    future_steps: list[int] | None = Field(None, description="n_i; default [N // 2]")
    point_smoothing_m: float = Field(
        POINT_SMOOTHING_M, ge=0.0, le=MAX_D_MIN_M, validation_alias=AliasChoices("point_smoothing_m", "d_min_m"),
        description="point-smoothing threshold of Alg. 3 (the paper's d_min; files may still call it d_min_m)")
    shrink_gamma: float = Field(0.9, gt=0.0, lt=1.0)
    shrink_max_iterations: int = Field(8, ge=1, le=50)
    future_linearisation: Literal["current", "predicted"] = Field(
        "current",
        description="where the future point's distance is linearised: at x(k) (the paper's Alg. 1) "
                    "or at its predicted configuration x_{n_i|k}",
    )
    on_qp_failure: Literal["hold_plan", "brake", "recover"] = Field(
        "recover",
        description="a step whose QP failed: recover (the default): solve it again with each violated "
                    "distance row relaxed to 'no closer than braking leaves it', which pushes back out "
                    "(brake if that fails too); brake at once; or hold_plan: apply the previous plan "
                    "(brake once it is used up). Left unset with formulation: nlp, it is brake",
    )

    @field_validator("future_steps")
    @classmethod
    def _positive(cls, steps: list[int] | None) -> list[int] | None:
        if steps is not None and (not steps or min(steps) < 1):
            raise ValueError("future_steps must be a non-empty list of steps >= 1")
        return steps

    @model_validator(mode="before")
    @classmethod
    def _policy_default(cls, data: object) -> object:
        """Unset, the policy is recover; the NLP formulation cannot recover, and brakes, the next
        safest by depth (docs/controllers.md, a failed QP)."""
        if isinstance(data, dict) and "on_qp_failure" not in data and data.get("formulation") == "nlp":
            return {**data, "on_qp_failure": "brake"}
        return data

    @model_validator(mode="after")
    def _within_horizon(self) -> ControllerParams:
        if self.future_steps is not None and max(self.future_steps) > self.N:
            raise ValueError(f"future_steps {self.future_steps} exceed the horizon N = {self.N}")
        if self.on_qp_failure == "recover" and self.formulation != "rti":
            raise ValueError("on_qp_failure: recover needs formulation: rti (it solves the step's QP again)")
        return self

    def resolved_future_steps(self) -> list[int]:
        return sorted(set(self.future_steps or [self.N // 2]))  # within N: checked on validation


@dataclass
class StepTimings:
    distances_ms: float = 0.0  # geometry queries at x(k) (and along the plan for Alg. 1)
    points_ms: float = 0.0  # Alg. 1-3 bookkeeping beyond the queries
    qp_build_ms: float = 0.0
    qp_solve_ms: float = 0.0
    total_ms: float = 0.0  # the whole control step (what t_c measures), without logging work
