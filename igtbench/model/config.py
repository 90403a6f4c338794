"""Validated configuration files: robot, scenario.

Every file is parsed into a frozen pydantic model with ``extra="forbid"``, so a wrong key or
value becomes a :class:`ConfigError` whose one-line message names the file and the key path.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal, TypeVar

import numpy as np
import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from igtbench.defaults import CONFIG_DIR
from igtbench.model.limits import (
    MAX_ANGLE_DEG,
    MAX_CONFIG_BYTES,
    MAX_COORD_M,
    MAX_HULL_VERTICES,
    MAX_HULLS,
    MAX_HULLS_PER_LINK,
    MAX_JOINTS,
    MAX_OBSTACLES,
    MAX_YAML_DEPTH,
    MAX_YAML_NODES,
)

DEFAULT_ROBOT = CONFIG_DIR / "robot" / "carm.yaml"
DEFAULT_SCENARIO = CONFIG_DIR / "scenario" / "clinical.yaml"
# The earlier default scene, kept as a named alternative: the detector at its largest SID over the
# bare table (nothing with a large flat face comes near an obstacle there).
TABLE_ROBOT = CONFIG_DIR / "robot" / "carm_sid_max.yaml"
TABLE_SCENARIO = CONFIG_DIR / "scenario" / "table.yaml"

# Limits on sizes and magnitudes (igtbench/model/limits.py): a scene of a medical robot fits in
# 100 m; beyond, a value is a typo (and coordinates of 1e300 broke the hull computation).
Coord = Annotated[float, Field(ge=-MAX_COORD_M, le=MAX_COORD_M)]
Vec3 = tuple[Coord, Coord, Coord]
PositiveFloat = Annotated[float, Field(gt=0.0, le=MAX_COORD_M)]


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


# --------------------------------------------------------------------------- loading

M = TypeVar("M", bound=BaseModel)


def validation_message(err: ValidationError, source: str, options: Mapping[str, str] | None = None) -> str:
    """The one line every validation error becomes: ``source: key.path: message; ...``. When the
    first problem is in a field that a command-line option set (``options``: field -> option
    name), the line names that option instead: ``--speed-max: ...``."""
    errors = err.errors()
    first = errors[0]
    field = str(first["loc"][0]) if first["loc"] else ""
    if options and field in options:
        return f"{options[field]}: {first['msg'].removeprefix('Value error, ')}"
    parts = []
    for e in errors:
        loc = ".".join(str(p) for p in e["loc"])
        msg = e["msg"].removeprefix("Value error, ")
        parts.append(f"{loc}: {msg}" if loc else msg)
    return f"{source}: " + "; ".join(parts)


def validated(model: type[M], data: dict[str, Any], source: str, options: Mapping[str, str] | None = None) -> M:
    """``model`` from values that are already typed (a parsed config merged with command-line
    options); a bad value is a one-line :class:`ConfigError` (see :func:`validation_message`)."""
    try:
        return model.model_validate(data)
    except ValidationError as err:
        raise ConfigError(validation_message(err, source, options)) from None


class _Refused(yaml.YAMLError):
    """A YAML file over one of the parsing limits; the message names the limit."""


# libyaml's parser where PyYAML has it (4 times the pure-Python one's speed), else the pure-Python one.
_SafeLoader: type = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _UniqueKeyLoader(_SafeLoader):
    """YAML's safe loader with YAML 1.2's core schema, refusing a mapping that repeats a key (YAML
    keeps the last silently) and, with aliases expanded, more than MAX_YAML_NODES values (an alias
    bomb); the nesting limit is checked on the events first (:func:`_check_depth`).

    Scalars follow the core schema (:func:`_core_schema`), not YAML 1.1's: ``020`` is 20 and
    ``010`` is 10 (not octal), ``1e-3`` and ``.5`` are floats, and ``1_6``, ``0b10000``, ``1:30``,
    ``yes`` and dates are strings. Every key is a string (:func:`_unique_mapping`)."""

    def get_single_node(self) -> Any:
        node = super().get_single_node()
        if node is not None:
            _count_nodes(node, {}, set())
        return node


_CORE_INT = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
_CORE_FLOAT = re.compile(r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
                         r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$")


def _core_schema(cls: Any) -> None:
    """Give a loader YAML 1.2's core-schema tags for plain scalars (null, bool, int, float; all
    else a string), in place of YAML 1.1's."""
    cls.yaml_implicit_resolvers = {}
    cls.add_implicit_resolver("tag:yaml.org,2002:null", re.compile(r"^(?:~|null|Null|NULL|)$"), ["~", "n", "N", ""])
    cls.add_implicit_resolver("tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
                              list("tTfF"))
    cls.add_implicit_resolver("tag:yaml.org,2002:int", _CORE_INT, list("-+0123456789"))
    cls.add_implicit_resolver("tag:yaml.org,2002:float", _CORE_FLOAT, list("-+0123456789."))


def _core_int(loader: _UniqueKeyLoader, node: yaml.ScalarNode) -> int:
    """A core-schema integer: decimal (leading zeros are decimal), ``0o`` octal or ``0x`` hex."""
    text = str(loader.construct_scalar(node))
    if not _CORE_INT.match(text):
        raise yaml.constructor.ConstructorError(None, None, f"'{text}' is not a YAML 1.2 integer", node.start_mark)
    if text.startswith(("0o", "0x")):
        return int(text[2:], 8 if text[1] == "o" else 16)
    return int(text, 10)


_core_schema(_UniqueKeyLoader)
_UniqueKeyLoader.add_constructor("tag:yaml.org,2002:int", _core_int)


def _check_depth(text: str) -> None:
    """Refuse lists and mappings nested deeper than MAX_YAML_DEPTH, from the parser's events,
    before any node is built (building them recurses once per level)."""
    depth = 0
    refused = f"nested more than MAX_YAML_DEPTH = {MAX_YAML_DEPTH} levels"
    try:
        for event in yaml.parse(text, Loader=_SafeLoader):
            if isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent)):
                depth += 1
                if depth > MAX_YAML_DEPTH:
                    line = event.start_mark.line + 1 if event.start_mark is not None else "?"
                    raise _Refused(f"{refused} (line {line})")
            elif isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
                depth -= 1
    except yaml.MarkedYAMLError as exc:
        if "nesting depth" in str(exc.problem):  # libyaml's own limit (1000), met while scanning ahead
            raise _Refused(refused) from None
        raise


def _count_nodes(node: yaml.Node, sizes: dict[int, int], open_: set[int]) -> int:
    """The number of values under ``node`` with every alias expanded (each shared node counted
    once per reference); over MAX_YAML_NODES it is refused."""
    key = id(node)
    if key in sizes:
        return sizes[key]
    if key in open_:
        raise _Refused("an alias refers to a value that contains it (a recursive alias)")
    open_.add(key)
    n = 1
    if isinstance(node, yaml.SequenceNode):
        n += sum(_count_nodes(child, sizes, open_) for child in node.value)
    elif isinstance(node, yaml.MappingNode):
        n += sum(_count_nodes(k, sizes, open_) + _count_nodes(v, sizes, open_) for k, v in node.value)
    open_.discard(key)
    if n > MAX_YAML_NODES:
        raise _Refused(f"more than MAX_YAML_NODES = {MAX_YAML_NODES} values with its aliases expanded (an alias bomb?)")
    sizes[key] = n
    return n


def _key_text(key: Any) -> str:
    """A mapping key as the string it becomes (JSON's form for a number, a boolean or null)."""
    return key if isinstance(key, str) else json.dumps(key)


def _unique_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False) -> dict:
    """A mapping whose keys are strings, unique after conversion: ``1`` and ``'1'`` (or ``true``
    and ``'true'``) are one key given twice, and a list or mapping is no key at all."""
    out: dict[str, Any] = {}
    loader.flatten_mapping(node)
    for key_node, value_node in node.value:
        if not isinstance(key_node, yaml.ScalarNode):
            kind = "list" if isinstance(key_node, yaml.SequenceNode) else "mapping"
            raise yaml.constructor.ConstructorError(None, None, f"a {kind} used as a key (keys are names)",
                                                    key_node.start_mark)
        key = _key_text(loader.construct_object(key_node, deep=deep))
        if key in out:
            raise yaml.constructor.ConstructorError(None, None, f"duplicate key '{key}'", key_node.start_mark)
        out[key] = loader.construct_object(value_node, deep=deep)
    return out


class _Dumper(yaml.SafeDumper):
    """YAML's safe dumper, quoting a string that :func:`read_yaml` would read as a number
    (``"1e5"``), so that what it writes reads back the same."""


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _unique_mapping)
# The dumper quotes what either schema reads as a number: YAML 1.1's forms, then YAML 1.2's.
_Dumper.add_implicit_resolver("tag:yaml.org,2002:int", _CORE_INT, list("-+0123456789"))
_Dumper.add_implicit_resolver("tag:yaml.org,2002:float", _CORE_FLOAT, list("-+0123456789."))


def dump_yaml(data: Any, flow_leaves: bool = False) -> str:
    """``data`` as YAML (keys in their order) that :func:`read_yaml` reads back as ``data``;
    ``flow_leaves`` writes lists of plain values on one line (``[0.1, 0.2, 0.3]``)."""
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=None if flow_leaves else False)


def read_yaml(path: Path | str) -> Any:
    """Read a YAML file, turning a missing, unreadable, non-UTF-8 or oversized file, a syntax
    error and a repeated key into :class:`ConfigError`."""
    p = Path(path)
    try:
        if not p.is_file():
            raise ConfigError(f"{p}: file not found")
        if p.stat().st_size > MAX_CONFIG_BYTES:
            raise ConfigError(f"{p}: {p.stat().st_size} bytes, larger than MAX_CONFIG_BYTES = {MAX_CONFIG_BYTES}; "
                              "not a config file")
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{p}: not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read ({exc.strerror or exc})") from None
    try:
        _check_depth(text)
        return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 (a SafeLoader)
    except _Refused as exc:
        raise ConfigError(f"{p}: {exc}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        problem = getattr(exc, "problem", None)
        detail = f": {problem}" if problem and ("duplicate key" in problem or "as a key" in problem
                                               or "YAML 1.2" in problem) else ""
        raise ConfigError(f"{p}: not valid YAML{where}{detail}") from None


def _plain(data: Any, where: str = "") -> Any:
    """``data`` as JSON text; YAML values JSON has no form for (dates, sets) are refused."""
    try:
        return json.dumps(data, allow_nan=True)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{where}: holds a value that is not a plain number, string, list or mapping ({exc})") from None


def parse_model(model: type[M], data: Any, source: str) -> M:
    """Validate ``data`` as ``model``, strictly: a string or a boolean is never taken for a number
    (``N: "16"``, ``start_q: [true, 0, 0]``), as in JSON; errors name ``source`` and the key path."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected a mapping at the top level")
    try:
        return model.model_validate_json(_plain(data, source), strict=True)
    except ValidationError as err:
        raise ConfigError(validation_message(err, source)) from None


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


def config_digest(path: Path | str) -> str:
    """sha256 of a config file's resolved content (``extends`` followed, keys sorted): a resumed
    run checks it, so a robot or scenario edited between an interrupted run and its resume is
    noticed whatever its path."""
    import hashlib

    text = json.dumps(read_config(path), sort_keys=True, allow_nan=True, default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def load_model(model: type[M], path: Path | str) -> M:
    return parse_model(model, read_config(path), str(path))


def load_robot_spec(path: Path | str | None = None) -> RobotSpec:
    return load_model(RobotSpec, path or DEFAULT_ROBOT)


def load_scenario_spec(path: Path | str | None = None) -> ScenarioSpec:
    return load_model(ScenarioSpec, path or DEFAULT_SCENARIO)
