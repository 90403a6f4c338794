"""The robot and scenario file schemas, and where the shipped ones are.

Each is a :class:`~igtbench.config.StrictModel`, read by :func:`~igtbench.config.load_model`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from igtbench.config import StrictModel, load_model
from igtbench.defaults import CONFIG_DIR
from igtbench.limits import (
    MAX_ANGLE_DEG,
    MAX_COORD_M,
    MAX_HULL_VERTICES,
    MAX_HULLS,
    MAX_HULLS_PER_LINK,
    MAX_JOINTS,
    MAX_OBSTACLES,
)

DEFAULT_ROBOT = CONFIG_DIR / "robot" / "carm.yaml"
DEFAULT_SCENARIO = CONFIG_DIR / "scenario" / "clinical.yaml"
# The earlier default scene, kept as a named alternative: the detector at its largest SID over the
# bare table (nothing with a large flat face comes near an obstacle there).
TABLE_ROBOT = CONFIG_DIR / "robot" / "carm_sid_max.yaml"
TABLE_SCENARIO = CONFIG_DIR / "scenario" / "table.yaml"

# Limits on sizes and magnitudes (igtbench/limits.py): a scene of a medical robot fits in
# 100 m; beyond, a value is a typo (and coordinates of 1e300 broke the hull computation).
Coord = Annotated[float, Field(ge=-MAX_COORD_M, le=MAX_COORD_M)]
Vec3 = tuple[Coord, Coord, Coord]
PositiveFloat = Annotated[float, Field(gt=0.0, le=MAX_COORD_M)]


# --------------------------------------------------------------------------- shapes


class BoxSpec(StrictModel):
    """Axis-aligned box centred on the shape's origin; ``chamfer`` cuts every edge."""

    size: tuple[PositiveFloat, PositiveFloat, PositiveFloat]
    chamfer: float = Field(0.0, ge=0.0)

    @model_validator(mode="after")
    def _chamfer_fits(self) -> BoxSpec:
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
    angle_start_deg: Annotated[float, Field(ge=-MAX_ANGLE_DEG, le=MAX_ANGLE_DEG)]
    angle_end_deg: Annotated[float, Field(ge=-MAX_ANGLE_DEG, le=MAX_ANGLE_DEG)]

    @model_validator(mode="after")
    def _ordered(self) -> ArcSegmentSpec:
        if self.radius_outer <= self.radius_inner:
            raise ValueError("radius_outer must exceed radius_inner")
        span = self.angle_end_deg - self.angle_start_deg
        if not 0.0 < span <= 90.0:
            raise ValueError("angle_end_deg - angle_start_deg must be in (0, 90] for a convex segment")
        return self


class HullSpec(StrictModel):
    """Raw vertices; the shape is their convex hull."""

    vertices: list[Vec3] = Field(max_length=MAX_HULL_VERTICES)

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
    colour: str | None = Field(None, pattern=r"^#[0-9a-fA-F]{6}$",
                               description="an obstacle's colour in pictures (#rrggbb); default: one per obstacle by index")

    @model_validator(mode="after")
    def _one_primitive(self) -> ShapeSpec:
        given = [k for k in ("box", "cylinder", "arc_segment", "hull") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(
                f"give exactly one of box, cylinder, arc_segment, hull (got {', '.join(given) or 'none'})"
            )
        return self


# --------------------------------------------------------------------------- robot


class JointSpec(StrictModel):
    """A joint: its axis and a point on it, both in world coordinates at q = 0.

    ``type: revolute`` turns about the axis (q in rad); ``type: prismatic`` slides along it (q
    in m; the ``_rad`` limits below are then metres, metres per second and so on).

    ``held: VALUE`` holds the joint at VALUE (inside its position limits): it stays in the chain
    but is no input of the controllers, e.g. a C-arm's source-image distance, a prismatic joint
    set before the procedure. ``home_q`` and ``start_q`` then list only the joints that move."""

    name: str
    type: Literal["revolute", "prismatic"] = "revolute"
    axis: Vec3
    origin: Vec3 = (0.0, 0.0, 0.0)
    position_limits_rad: tuple[Annotated[float, Field(ge=-10.0, le=10.0)], Annotated[float, Field(ge=-10.0, le=10.0)]]
    velocity_limit_rad_s: Annotated[float, Field(gt=0.0, le=10.0)]
    acceleration_limit_rad_s2: Annotated[float, Field(gt=0.0, le=100.0)]
    jerk_limit_rad_s3: Annotated[float, Field(gt=0.0, le=1000.0)]
    held: Annotated[float, Field(ge=-10.0, le=10.0)] | None = None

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

    @model_validator(mode="after")
    def _held_within_limits(self) -> JointSpec:
        lo, hi = self.position_limits_rad
        if self.held is not None and not lo <= self.held <= hi:
            raise ValueError(f"held: {self.held:g} is outside position_limits_rad [{lo:g}, {hi:g}]")
        return self


class LinkSpec(StrictModel):
    """A rigid body moved by the first ``after_joint`` joints; its hulls are given at q = 0.

    ``after_joint: 0`` is the robot's static base (the root link and anything above the first
    moving joint): it never moves, so it is no obstacle constraint, but the moving links can hit
    it (``self_collision``)."""

    name: str
    after_joint: int = Field(ge=0)
    hulls: list[ShapeSpec] = Field(min_length=1)

    @model_validator(mode="after")
    def _unique(self) -> LinkSpec:
        if len(self.hulls) > MAX_HULLS_PER_LINK:
            raise ValueError(f"hulls: {len(self.hulls)} hulls, more than MAX_HULLS_PER_LINK = {MAX_HULLS_PER_LINK}")
        _refuse_duplicates([h.name for h in self.hulls], "hull names")
        return self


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
    def _in_range(self) -> SourceImageDistanceSpec:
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


class TaskSpec(StrictModel):
    """What the operator commands, x_e_dot = J(q) u: the ``link``'s angular velocity, the linear
    velocity of a ``point`` fixed on it (link coordinates = world coordinates at q = 0), or the
    twist of that point (linear then angular, 6 axes). ``posture_weight`` > 0 adds the cost
    ``posture_weight * ||q_i - home_q||^2`` at every predicted step: a redundant arm's null space
    is then held by its home pose, not by the input-rate penalty alone.

    ``tracking_weight`` multiplies the controller's Q: it states the task's units against the
    paper's (the detector's rad/s, whose Jacobian is about the identity), so that one set of
    controller parameters tracks as fast on every robot. A tool point's m/s, about 0.45 m from
    the joints, weighs about 1 / 0.45^2 = 5 (docs/robots.md, "calibration")."""

    kind: Literal["angular_velocity", "linear_velocity", "twist"] = "angular_velocity"
    link: str | None = Field(None, description="default: the end effector")
    point: Vec3 = (0.0, 0.0, 0.0)
    posture_weight: float = Field(0.0, ge=0.0, le=1e6)
    tracking_weight: float = Field(1.0, gt=0.0, le=1e6, description="multiplies the controller's Q")

    @property
    def dim(self) -> int:
        return 6 if self.kind == "twist" else 3

    @property
    def axis_names(self) -> list[str]:
        """Names of the task's axes (columns of recorded x_d and x_e_dot)."""
        lin, ang = ["vx", "vy", "vz"], ["wx", "wy", "wz"]
        return {"angular_velocity": ang, "linear_velocity": lin, "twist": lin + ang}[self.kind]


class SelfCollisionSpec(StrictModel):
    """The robot's link pairs that can hit each other. ``pairs: auto`` checks every pair of
    links that neither moves rigidly together (same ``after_joint``) nor is adjacent (after
    consecutive joints), minus the ``allow`` list (an SRDF's ``disable_collisions``) and minus
    pairs already in contact at the home pose; or give the pairs to check as a list. The
    simulator counts a self-collision as a collision; ``constrain: true`` also gives the MPC a
    distance row per pair (both witness points move)."""

    pairs: Literal["auto"] | list[tuple[str, str]] = "auto"
    allow: list[tuple[str, str]] = Field(default_factory=list)
    constrain: bool = False


class RobotSpec(StrictModel):
    name: str
    joints: list[JointSpec] = Field(min_length=1)
    links: list[LinkSpec] = Field(min_length=1)
    end_effector: str
    source_image_distance: SourceImageDistanceSpec | None = None
    task: TaskSpec = TaskSpec()
    home_q: list[Annotated[float, Field(ge=-10.0, le=10.0)]] | None = Field(
        None, description="the home pose (inside the limits): a scenario's default start")
    self_collision: SelfCollisionSpec | None = None
    provenance: dict[str, Any] | None = Field(None, description="where the file came from (robot import writes it)")

    @property
    def moving_joints(self) -> list[JointSpec]:
        """The joints the controllers drive (every joint not ``held``)."""
        return [j for j in self.joints if j.held is None]

    @model_validator(mode="after")
    def _consistent(self) -> RobotSpec:
        names = [link.name for link in self.links]
        if len(set(names)) != len(names):
            raise ValueError("link names must be unique")
        _refuse_duplicates([j.name for j in self.joints], "joint names")
        if len(self.joints) > MAX_JOINTS:
            raise ValueError(f"joints: {len(self.joints)} joints, more than MAX_JOINTS = {MAX_JOINTS}")
        total = sum(len(link.hulls) for link in self.links)
        if total > MAX_HULLS:
            raise ValueError(f"links: {total} hulls in all, more than MAX_HULLS = {MAX_HULLS}")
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
        moving = [link.name for link in self.links if link.after_joint > 0]
        if not moving:
            raise ValueError("links: every link has after_joint 0 (a static base); nothing moves")
        if self.end_effector not in moving:
            raise ValueError(f"end_effector '{self.end_effector}' is part of the static base (after_joint 0)")
        if self.task.link is not None and self.task.link not in moving:
            raise ValueError(f"task.link '{self.task.link}' is not one of the moving links {moving}")
        moving_joints = self.moving_joints
        if not moving_joints:
            raise ValueError("joints: every joint is held; nothing moves")
        if self.home_q is not None:
            if len(self.home_q) != len(moving_joints):
                raise ValueError(f"home_q: expected {len(moving_joints)} values of the joints that move, got {len(self.home_q)}")
            for j, v in zip(moving_joints, self.home_q, strict=True):
                lo, hi = j.position_limits_rad
                if not lo <= v <= hi:
                    raise ValueError(f"home_q: {j.name} = {v:g} is outside its limits [{lo:g}, {hi:g}]")
        sc = self.self_collision
        if sc is not None:
            named = list(sc.allow) + (list(sc.pairs) if isinstance(sc.pairs, list) else [])
            for a, b in named:
                for n in (a, b):
                    if n not in names:
                        raise ValueError(f"self_collision: '{n}' is not one of the links {names}")
                if a == b:
                    raise ValueError(f"self_collision: pair ({a}, {b}) names one link twice")
        return self

    @property
    def task_link(self) -> str:
        return self.task.link or self.end_effector


# --------------------------------------------------------------------------- scenario


class ScenarioSpec(StrictModel):
    """Static obstacles in world coordinates and the robot's start pose."""

    name: str
    obstacles: list[ShapeSpec] = Field(min_length=1)
    start_q: list[Annotated[float, Field(ge=-10.0, le=10.0)]] | None = Field(
        None, description="default: the robot's home_q")

    @model_validator(mode="after")
    def _unique(self) -> ScenarioSpec:
        if len(self.obstacles) > MAX_OBSTACLES:
            raise ValueError(f"obstacles: {len(self.obstacles)} obstacles, more than MAX_OBSTACLES = {MAX_OBSTACLES}")
        _refuse_duplicates([o.name for o in self.obstacles], "obstacle names")
        return self


def _refuse_duplicates(names: list[str], what: str) -> None:
    seen, twice = set(), []
    for n in names:
        if n in seen and n not in twice:
            twice.append(n)
        seen.add(n)
    if twice:
        raise ValueError(f"{what} must be unique ({', '.join(repr(n) for n in twice)} given twice)")


def load_robot_spec(path: Path | str | None = None) -> RobotSpec:
    return load_model(RobotSpec, path or DEFAULT_ROBOT)


def load_scenario_spec(path: Path | str | None = None) -> ScenarioSpec:
    return load_model(ScenarioSpec, path or DEFAULT_SCENARIO)
