"""Validated configuration files: robot, scenario.

Every file is parsed into a frozen pydantic model with ``extra="forbid"``, so a wrong key or
value becomes a :class:`ConfigError` whose one-line message names the file and the key path.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, TypeVar

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

PACKAGE_ROOT = Path(__file__).resolve().parent
# The shipped configs live at the top of the repository (the package is installed editable).
CONFIG_DIR = PACKAGE_ROOT.parent / "configs"
DEFAULT_ROBOT = CONFIG_DIR / "robot" / "carm.yaml"
DEFAULT_SCENARIO = CONFIG_DIR / "scenario" / "clinical.yaml"
# The earlier default scene, kept as a named alternative: the detector at its largest SID over the
# bare table (nothing with a large flat face comes near an obstacle there).
TABLE_ROBOT = CONFIG_DIR / "robot" / "carm_sid_max.yaml"
TABLE_SCENARIO = CONFIG_DIR / "scenario" / "table.yaml"

Vec3 = tuple[float, float, float]
PositiveFloat = Annotated[float, Field(gt=0.0)]


class ConfigError(ValueError):
    """A configuration file or value is wrong; the message is one line, fit for a user."""


class StrictModel(BaseModel):
    """Base for all config models: unknown keys are refused, values are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


# --------------------------------------------------------------------------- shapes


class BoxSpec(StrictModel):
    """Axis-aligned box centred on the shape's origin; ``chamfer`` cuts every edge."""

    size: tuple[PositiveFloat, PositiveFloat, PositiveFloat]
    chamfer: float = Field(0.0, ge=0.0)

    @model_validator(mode="after")
    def _chamfer_fits(self) -> "BoxSpec":
        if self.chamfer >= 0.5 * min(self.size):
            raise ValueError("chamfer must be smaller than half the smallest box size")
        return self


class CylinderSpec(StrictModel):
    """Prism with ``sides`` faces approximating a cylinder along the shape's local z axis.

    ``radius_y`` (optional) makes the cross-section an ellipse with semi-axes ``radius`` (local x)
    and ``radius_y`` (local y), e.g. a patient's torso. The polygon is circumscribed (its faces
    touch the true circle or ellipse), so the hull covers the cylinder.
    """

    radius: PositiveFloat
    radius_y: PositiveFloat | None = None
    length: PositiveFloat
    sides: int = Field(16, ge=3, le=256)


class ArcSegmentSpec(StrictModel):
    """Piece of an annulus in the local x-z plane (angles from +x toward +z), ``width`` along y.

    The outer boundary is covered by its tangent lines, so the hull contains the true segment.
    """

    radius_inner: PositiveFloat
    radius_outer: PositiveFloat
    width: PositiveFloat
    angle_start_deg: float
    angle_end_deg: float

    @model_validator(mode="after")
    def _ordered(self) -> "ArcSegmentSpec":
        if self.radius_outer <= self.radius_inner:
            raise ValueError("radius_outer must exceed radius_inner")
        span = self.angle_end_deg - self.angle_start_deg
        if not 0.0 < span <= 90.0:
            raise ValueError("angle_end_deg - angle_start_deg must be in (0, 90] for a convex segment")
        return self


class HullSpec(StrictModel):
    """Raw vertices; the shape is their convex hull."""

    vertices: list[Vec3]

    @field_validator("vertices")
    @classmethod
    def _solid(cls, vertices: list[Vec3]) -> list[Vec3]:
        if len(vertices) < 4:
            raise ValueError(f"a hull needs at least 4 vertices, got {len(vertices)}")
        pts = np.asarray(vertices, dtype=float)
        if not np.all(np.isfinite(pts)):
            raise ValueError("vertices must be finite numbers")
        centred = pts - pts.mean(axis=0)
        sv = np.linalg.svd(centred, compute_uv=False)
        if sv[2] <= 1e-9 * max(sv[0], 1e-12):
            raise ValueError("vertices are coplanar (or collinear): the hull has no volume")
        return vertices


class ShapeSpec(StrictModel):
    """One convex hull: exactly one primitive plus a pose (``position`` metres, ``rpy`` radians)."""

    name: str
    box: BoxSpec | None = None
    cylinder: CylinderSpec | None = None
    arc_segment: ArcSegmentSpec | None = None
    hull: HullSpec | None = None
    position: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)

    @model_validator(mode="after")
    def _one_primitive(self) -> "ShapeSpec":
        given = [k for k in ("box", "cylinder", "arc_segment", "hull") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(
                f"give exactly one of box, cylinder, arc_segment, hull (got {', '.join(given) or 'none'})"
            )
        return self


# --------------------------------------------------------------------------- robot


class JointSpec(StrictModel):
    """A revolute joint: axis and a point on it, both in world coordinates at q = 0."""

    name: str
    axis: Vec3
    origin: Vec3 = (0.0, 0.0, 0.0)
    position_limits_rad: tuple[float, float]
    velocity_limit_rad_s: PositiveFloat
    acceleration_limit_rad_s2: PositiveFloat
    jerk_limit_rad_s3: PositiveFloat

    @field_validator("axis")
    @classmethod
    def _nonzero(cls, axis: Vec3) -> Vec3:
        if float(np.linalg.norm(axis)) < 1e-9:
            raise ValueError("axis must be a non-zero vector")
        return axis

    @field_validator("position_limits_rad")
    @classmethod
    def _ordered(cls, lim: tuple[float, float]) -> tuple[float, float]:
        if not lim[0] < lim[1]:
            raise ValueError("position_limits_rad must be [lower, upper] with lower < upper")
        return lim


class LinkSpec(StrictModel):
    """A rigid body moved by the first ``after_joint`` joints; its hulls are given at q = 0."""

    name: str
    after_joint: int = Field(ge=1)
    hulls: list[ShapeSpec] = Field(min_length=1)


class SourceImageDistanceSpec(StrictModel):
    """The detector's source-image distance (SID): the housing slides along the source-detector axis.

    The hulls of ``link`` are drawn at ``nominal_m``; at ``value_m`` they are moved by
    ``(value_m - nominal_m)`` along ``axis`` (focal spot toward detector, at q = 0). A clinician
    lowers the detector onto the patient, so the SID sets how close the detector works to the body.
    """

    link: str = "detector"
    axis: Vec3 = (0.0, 0.0, 1.0)
    nominal_m: PositiveFloat
    range_m: tuple[PositiveFloat, PositiveFloat]
    value_m: PositiveFloat

    @model_validator(mode="after")
    def _in_range(self) -> "SourceImageDistanceSpec":
        lo, hi = self.range_m
        if not lo < hi:
            raise ValueError("range_m must be [lower, upper] with lower < upper")
        if not lo <= self.value_m <= hi:
            raise ValueError(f"value_m {self.value_m:g} is outside range_m [{lo:g}, {hi:g}]")
        if float(np.linalg.norm(self.axis)) < 1e-9:
            raise ValueError("axis must be a non-zero vector")
        return self

    @property
    def offset_m(self) -> np.ndarray:
        """Translation of the link's hulls from the nominal SID to ``value_m`` (link coordinates)."""
        axis = np.asarray(self.axis, dtype=float)
        return (self.value_m - self.nominal_m) * axis / np.linalg.norm(axis)


class RobotSpec(StrictModel):
    name: str
    joints: list[JointSpec] = Field(min_length=1)
    links: list[LinkSpec] = Field(min_length=1)
    end_effector: str
    source_image_distance: SourceImageDistanceSpec | None = None

    @model_validator(mode="after")
    def _consistent(self) -> "RobotSpec":
        names = [link.name for link in self.links]
        if len(set(names)) != len(names):
            raise ValueError("link names must be unique")
        if self.end_effector not in names:
            raise ValueError(f"end_effector '{self.end_effector}' is not one of the links {names}")
        sid = self.source_image_distance
        if sid is not None and sid.link not in names:
            raise ValueError(f"source_image_distance.link '{sid.link}' is not one of the links {names}")
        for link in self.links:
            if link.after_joint > len(self.joints):
                raise ValueError(
                    f"link '{link.name}' has after_joint {link.after_joint} but the robot has "
                    f"{len(self.joints)} joints"
                )
        return self


# --------------------------------------------------------------------------- scenario


class ScenarioSpec(StrictModel):
    """Static obstacles in world coordinates and the robot's start pose."""

    name: str
    obstacles: list[ShapeSpec] = Field(min_length=1)
    start_q: list[float]


# --------------------------------------------------------------------------- loading

M = TypeVar("M", bound=BaseModel)


def _format_validation_error(source: str, err: ValidationError) -> str:
    parts = []
    for e in err.errors():
        loc = ".".join(str(p) for p in e["loc"]) or "(top level)"
        msg = e["msg"].removeprefix("Value error, ")
        parts.append(f"{loc}: {msg}")
    return f"{source}: " + "; ".join(parts)


def read_yaml(path: Path | str) -> Any:
    """Read a YAML file, turning missing files and syntax errors into :class:`ConfigError`."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{p}: file not found")
    try:
        with p.open("r", encoding="utf-8") as fh:
            return yaml.safe_load(fh)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        raise ConfigError(f"{p}: not valid YAML{where}") from None


def parse_model(model: type[M], data: Any, source: str) -> M:
    """Validate ``data`` as ``model``; errors name ``source`` and the key path."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected a mapping at the top level")
    try:
        return model.model_validate(data)
    except ValidationError as err:
        raise ConfigError(_format_validation_error(source, err)) from None


def read_config(path: Path | str, _depth: int = 0) -> Any:
    """Read a config file; a top-level ``extends: other.yaml`` (relative to the file) starts from
    that file's mapping and replaces its top-level keys by the ones given here."""
    data = read_yaml(path)
    if not isinstance(data, dict) or "extends" not in data:
        return data
    base_name = data.pop("extends")
    if not isinstance(base_name, str):
        raise ConfigError(f"{path}: extends: expected a file name")
    if _depth >= 8:
        raise ConfigError(f"{path}: extends: more than 8 levels (a cycle?)")
    base = read_config(Path(path).parent / base_name, _depth + 1)
    if not isinstance(base, dict):
        raise ConfigError(f"{path}: extends: {base_name} does not hold a mapping")
    return base | data


def load_model(model: type[M], path: Path | str) -> M:
    return parse_model(model, read_config(path), str(path))


def load_robot_spec(path: Path | str | None = None) -> RobotSpec:
    return load_model(RobotSpec, path or DEFAULT_ROBOT)


def load_scenario_spec(path: Path | str | None = None) -> ScenarioSpec:
    return load_model(ScenarioSpec, path or DEFAULT_SCENARIO)
