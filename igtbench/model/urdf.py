"""A robot file from a URDF: the serial chain of its moving joints, its links as convex hulls.

The robot file's convention (:mod:`igtbench.model.specs`) is the chain at q = 0 in world
coordinates: each joint's axis and a point on it, each link's hulls. Forward kinematics of the
URDF at q = 0 gives both. Fixed joints (and joints held with ``freeze``) merge a link into its
parent; the root link and every link above the first moving joint become the static base
(``after_joint: 0``). Box, cylinder and sphere elements become primitives or covering hulls, a
mesh element its convex hull or a convex decomposition (coacd, cached by the mesh's sha256). A
hull with more than ``max_vertices`` vertices is replaced by its 26-DOP cover (it contains the
hull, so the robot is never made smaller than its geometry). URDF has no acceleration or jerk
limits: they come from a limits file or from the named defaults below, written into the file.
"""

from __future__ import annotations

import hashlib
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypedDict

import numpy as np
from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError
from scipy.spatial.transform import Rotation

from igtbench.config import ConfigError, parse_model, read_yaml
from igtbench.model.specs import RobotSpec

# URDF gives no acceleration or jerk limits; without a limits file these multiples of a joint's
# velocity limit are used (named in the warning the import prints and written into the file).
DEFAULT_ACCEL_PER_S = 4.0  # acceleration limit = 4 x velocity limit / s
DEFAULT_JERK_PER_S = 10.0  # jerk limit = 10 x acceleration limit / s
CONTINUOUS_LIMIT_RAD = 2.0 * np.pi  # a continuous joint's position limits: one turn either way
MAX_ACCEL = 100.0  # the robot schema's largest acceleration and jerk limits
MAX_JERK = 1000.0
SPHERE_SUBDIVISIONS = 1  # a sphere's cover: an icosphere of 42 vertices, scaled to contain it
CYLINDER_SIDES = 16
KDOP_DIRECTIONS = np.array([d for d in np.ndindex(3, 3, 3) if d != (1, 1, 1)], dtype=float) - 1.0  # the 26 of a 26-DOP


class ImportRecord(TypedDict):
    """:class:`ImportOptions` as the robot file's provenance records them (files by name)."""

    package_dirs: list[str]
    geometry: str
    decompose: str
    coacd_threshold: float
    max_hulls_per_link: int
    max_vertices: int
    limits_file: str | None
    home: list[float] | None
    freeze: dict[str, float]
    srdf: str | None
    task: str
    tool_link: str | None
    tool_point: list[float]
    posture_weight: float
    tracking_weight: float
    self_collision: str


class Provenance(TypedDict):
    """Where an imported robot file came from: the URDF, the versions that read it, the options."""

    urdf: str
    urdf_sha256: str
    versions: dict[str, str]
    options: ImportRecord


@dataclass
class ImportOptions:
    """What ``igtbench robot import`` was asked for (written into the file's provenance)."""

    package_dirs: Sequence[Path] = ()
    geometry: str = "collision"  # collision | visual
    decompose: str = "none"  # none | coacd
    coacd_threshold: float = 0.05
    max_hulls_per_link: int = 16
    max_vertices: int = 64
    limits_file: Path | None = None
    home: Sequence[float] | None = None
    freeze: dict[str, float] = field(default_factory=dict)
    srdf: Path | None = None
    task: str = "linear_velocity"
    tool_link: str | None = None
    tool_point: Sequence[float] = (0.0, 0.0, 0.0)
    posture_weight: float = 0.0
    tracking_weight: float = 1.0
    self_collision: str = "constrain"  # constrain (checked and an MPC row per pair) | check (counted only) | off

    def as_record(self) -> ImportRecord:
        return {
            "package_dirs": [Path(p).name for p in self.package_dirs], "geometry": self.geometry,
            "decompose": self.decompose, "coacd_threshold": self.coacd_threshold,
            "max_hulls_per_link": self.max_hulls_per_link, "max_vertices": self.max_vertices,
            "limits_file": None if self.limits_file is None else Path(self.limits_file).name,
            "home": None if self.home is None else [float(v) for v in self.home],
            "freeze": dict(self.freeze), "srdf": None if self.srdf is None else Path(self.srdf).name,
            "task": self.task, "tool_link": self.tool_link, "tool_point": [float(v) for v in self.tool_point],
            "posture_weight": self.posture_weight, "tracking_weight": self.tracking_weight,
            "self_collision": self.self_collision,
        }


class JointEntry(TypedDict):
    """One joint of the robot file."""

    name: str
    type: str  # revolute | prismatic
    axis: list[float]
    origin: list[float]
    position_limits_rad: list[float]
    velocity_limit_rad_s: float
    acceleration_limit_rad_s2: float
    jerk_limit_rad_s3: float


class HullEntry(TypedDict):
    name: str
    hull: dict[str, list[list[float]]]  # {"vertices": ...}


class LinkEntry(TypedDict):
    """One body of the robot file: its hulls, after the joint that moves it (0: the base)."""

    name: str
    after_joint: int
    hulls: list[HullEntry]


class TaskEntry(TypedDict):
    kind: str
    link: str
    point: list[float]
    posture_weight: float
    tracking_weight: float


class SelfCollisionEntry(TypedDict):
    pairs: str  # "auto": every pair of bodies not adjacent
    allow: list[list[str]]  # pairs never checked (the SRDF's disabled ones)
    constrain: bool


class SelfCollisionPart(TypedDict, total=False):
    self_collision: SelfCollisionEntry  # none with --self-collision off


class RobotFile(SelfCollisionPart):
    """The robot file an import writes (validated as a RobotSpec before it is)."""

    name: str
    end_effector: str
    task: TaskEntry
    home_q: list[float]
    joints: list[JointEntry]
    links: list[LinkEntry]
    provenance: Provenance


@dataclass
class ImportResult:
    data: RobotFile  # the robot file's content
    spec: RobotSpec
    warnings: list[str]
    hulls_per_link: dict[str, int]


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _load_urdf(path: Path) -> Any:
    import yourdfpy

    if not path.is_file():
        raise ConfigError(f"{path}: file not found")
    import logging
    import xml.etree.ElementTree as ET

    try:  # yourdfpy recovers from broken XML (and logs it): refuse it first, naming the line
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ConfigError(f"{path}: not a readable URDF ({exc})") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if root.tag != "robot":
        raise ConfigError(f"{path}: not a URDF (the top element is <{root.tag}>, not <robot>)")
    logging.getLogger("yourdfpy").setLevel(logging.CRITICAL)
    try:
        urdf = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=False,
                                  load_collision_meshes=False, build_collision_scene_graph=False)
    except Exception as exc:  # yourdfpy raises many kinds on bad XML
        line = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ConfigError(f"{path}: not a readable URDF ({line})") from None
    return urdf.robot


def _resolve_mesh(filename: str, urdf_path: Path, package_dirs: Sequence[Path], where: str) -> Path:
    """A mesh element's file: ``package://pkg/rest`` under a package directory (``DIR/pkg/rest``
    or ``DIR/rest``), ``file://`` or a path relative to the URDF."""
    candidates: list[Path] = []
    if filename.startswith("package://"):
        pkg, _, rest = filename[len("package://"):].partition("/")
        for d in package_dirs:
            candidates += [Path(d) / pkg / rest, Path(d) / rest]
        if not package_dirs:
            raise ConfigError(f"{where}: mesh '{filename}' names a ROS package: give its folder with --package-dir")
    else:
        name = filename[len("file://"):] if filename.startswith("file://") else filename
        p = Path(name)
        candidates.append(p if p.is_absolute() else urdf_path.parent / p)
    for c in candidates:
        if c.is_file():
            return c
    raise ConfigError(f"{where}: mesh file '{filename}' not found (looked in {', '.join(str(c) for c in candidates)})")


def _origin(element: Any) -> np.ndarray:
    o = getattr(element, "origin", None)
    return np.eye(4) if o is None else np.asarray(o, dtype=float)


def _axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    return Rotation.from_rotvec(axis / np.linalg.norm(axis) * angle).as_matrix()


def _joint_motion(joint: Any, value: float) -> np.ndarray:
    """The joint's own motion at ``value`` (after its origin), as a 4 x 4 transform."""
    t = np.eye(4)
    if joint.type in ("revolute", "continuous"):
        t[:3, :3] = _axis_rotation(np.asarray(joint.axis, dtype=float), value)
    elif joint.type == "prismatic":
        a = np.asarray(joint.axis, dtype=float)
        t[:3, 3] = a / np.linalg.norm(a) * value
    return t


def kdop_cover(points: np.ndarray) -> np.ndarray:
    """Vertices of the 26-DOP around ``points``: the intersection of the 26 half-spaces of the
    points' extents along the 26 directions; it contains every point."""
    normals = KDOP_DIRECTIONS / np.linalg.norm(KDOP_DIRECTIONS, axis=1, keepdims=True)
    offsets = (points @ normals.T).max(axis=0)
    inner = points.mean(axis=0)
    halfspaces = np.hstack([normals, -offsets[:, None]])
    verts = HalfspaceIntersection(halfspaces, inner).intersections
    return verts[ConvexHull(verts).vertices]


def _sphere_cover(radius: float) -> np.ndarray:
    """An icosphere scaled so that its every face lies at ``radius`` or farther from the centre."""
    import trimesh

    ico = trimesh.creation.icosphere(subdivisions=SPHERE_SUBDIVISIONS, radius=1.0)
    v = np.asarray(ico.vertices)
    faces = v[np.asarray(ico.faces)]
    n = np.cross(faces[:, 1] - faces[:, 0], faces[:, 2] - faces[:, 0])
    inradius = np.abs(np.einsum("ij,ij->i", n / np.linalg.norm(n, axis=1, keepdims=True), faces[:, 0])).min()
    return v * (radius / inradius)


def _cylinder_cover(radius: float, length: float) -> np.ndarray:
    """The prism that :func:`igtbench.model.geometry.cylinder_vertices` draws (local z axis)."""
    ang = 2.0 * np.pi * np.arange(CYLINDER_SIDES) / CYLINDER_SIDES
    rv = radius / np.cos(np.pi / CYLINDER_SIDES)
    ring = np.column_stack([rv * np.cos(ang), rv * np.sin(ang)])
    return np.vstack([np.column_stack([ring, np.full(CYLINDER_SIDES, z)]) for z in (-0.5 * length, 0.5 * length)])


def _cache_dir() -> Path:
    root = os.environ.get("IGTBENCH_CACHE_DIR") or os.path.join(os.path.expanduser("~"), ".cache", "igtbench")
    return Path(root) / "coacd"


def _decompose(mesh_path: Path, vertices: np.ndarray, faces: np.ndarray, opts: ImportOptions, where: str) -> list[np.ndarray]:
    """coacd's convex parts of a mesh (vertex sets), cached by the mesh's sha256 and the options."""
    try:
        import coacd
    except ImportError:
        raise ConfigError("--decompose coacd needs the optional package coacd (pip install 'igtbench[decompose]')") from None
    recipe = f"{_sha256(mesh_path)}:{opts.coacd_threshold}:{opts.max_hulls_per_link}:{vertices.shape}"
    key = hashlib.sha256(recipe.encode()).hexdigest()
    cached = _cache_dir() / f"{key}.npz"
    if cached.is_file():
        with np.load(cached) as z:
            return [z[f"arr_{i}"] for i in range(len(z.files))]
    coacd.set_log_level("error")
    parts = coacd.run_coacd(coacd.Mesh(vertices, faces), threshold=opts.coacd_threshold,
                            max_convex_hull=opts.max_hulls_per_link)
    hulls = [np.asarray(v, dtype=float) for v, _ in parts]
    if not hulls:
        raise ConfigError(f"{where}: coacd returned no convex part for '{mesh_path.name}'")
    cached.parent.mkdir(parents=True, exist_ok=True)
    tmp = cached.with_suffix(".tmp.npz")
    np.savez(tmp, *hulls)
    os.replace(tmp, cached)
    return hulls


def _element_hulls(geom: Any, urdf_path: Path, opts: ImportOptions, where: str) -> list[np.ndarray]:
    """Vertex sets (element coordinates) whose convex hulls cover one URDF geometry element."""
    if geom.box is not None:
        half = 0.5 * np.asarray(geom.box.size, dtype=float)
        return [np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half]
    if geom.cylinder is not None:
        return [_cylinder_cover(float(geom.cylinder.radius), float(geom.cylinder.length))]
    if geom.sphere is not None:
        return [_sphere_cover(float(geom.sphere.radius))]
    if geom.mesh is not None:
        import trimesh

        path = _resolve_mesh(geom.mesh.filename, urdf_path, opts.package_dirs, where)
        try:
            mesh: Any = trimesh.load(str(path), force="mesh", process=False)
        except Exception as exc:
            raise ConfigError(f"{where}: cannot read mesh '{path.name}' ({type(exc).__name__}: {exc})") from None
        v = np.asarray(mesh.vertices, dtype=float)
        if len(v) < 4:
            raise ConfigError(f"{where}: mesh '{path.name}' has fewer than 4 vertices")
        scale = geom.mesh.scale
        if scale is not None:
            v = v * np.broadcast_to(np.asarray(scale, dtype=float), (3,))
        if opts.decompose == "coacd":
            return _decompose(path, v, np.asarray(mesh.faces, dtype=np.int64), opts, where)
        return [v]
    raise ConfigError(f"{where}: a geometry element with no box, cylinder, sphere or mesh")


def _hull_vertices(points: np.ndarray, max_vertices: int, where: str) -> np.ndarray:
    try:
        hull = ConvexHull(points)
    except QhullError:
        raise ConfigError(f"{where}: its vertices span no volume (flat or degenerate geometry)") from None
    v = points[hull.vertices]
    return kdop_cover(v) if len(v) > max_vertices else v


def _read_limits(path: Path | None, joint_names: list[str]) -> dict[str, dict[str, float]]:
    """``{joint: {acceleration: a, jerk: j}}`` from a limits file (every key a joint of the chain)."""
    if path is None:
        return {}
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of joint names to {{acceleration, jerk}}")
    out: dict[str, dict[str, float]] = {}
    for name, lim in data.items():
        if name not in joint_names:
            raise ConfigError(f"{path}: '{name}' is not a moving joint of the chain ({', '.join(joint_names)})")
        if not isinstance(lim, dict) or set(lim) - {"acceleration", "jerk"}:
            raise ConfigError(f"{path}: {name}: expected {{acceleration: A, jerk: J}}")
        for k, v in lim.items():
            top = MAX_ACCEL if k == "acceleration" else MAX_JERK
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 < float(v) <= top:
                raise ConfigError(f"{path}: {name}.{k}: expected a number in (0, {top:g}]")
        out[name] = {k: float(v) for k, v in lim.items()}
    return out


def _srdf_disabled(path: Path) -> list[tuple[str, str]]:
    """An SRDF's ``disable_collisions`` pairs (URDF link names)."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ConfigError(f"{path}: not a readable SRDF ({exc})") from None
    return [(e.get("link1", ""), e.get("link2", "")) for e in root.iter("disable_collisions")]


def _fmt(x: np.ndarray, decimals: int = 9) -> list:
    """Coordinates as plain floats rounded to 1e-9 m (a file of readable numbers; far below any
    margin); joint axes and origins keep 12 decimals (they set every pose)."""
    return (np.round(np.asarray(x, dtype=float), decimals) + 0.0).tolist()  # + 0.0: no -0.0


def import_urdf(urdf_path: Path | str, opts: ImportOptions | None = None) -> ImportResult:
    """The robot file of a URDF (module doc); errors name the URDF element."""
    opts = opts or ImportOptions()
    urdf_path = Path(urdf_path)
    robot = _load_urdf(urdf_path)
    src = urdf_path.name
    links = {lk.name: lk for lk in robot.links}
    joints = list(robot.joints)
    by_child = {j.child: j for j in joints}
    children: dict[str, list[Any]] = {}
    for j in joints:
        if j.parent not in links or j.child not in links:
            raise ConfigError(f"{src}: joint '{j.name}': parent or child link not defined")
        children.setdefault(j.parent, []).append(j)
    roots = [n for n in links if n not in by_child]
    if len(roots) != 1:
        raise ConfigError(f"{src}: expected one root link, found {len(roots)} ({', '.join(roots[:5])})")
    root = roots[0]
    joint_by_name = {j.name: j for j in joints}
    for name in opts.freeze:
        if name not in joint_by_name:
            raise ConfigError(f"--freeze: '{name}' is not a joint of {src}")
    frozen = dict(opts.freeze)
    for j in joints:  # a mimic joint of a frozen joint is frozen too; of a moving one, refused
        if j.mimic is not None and j.type != "fixed" and j.name not in frozen:
            master = j.mimic.joint
            if master in frozen:
                frozen[j.name] = float(j.mimic.multiplier or 1.0) * frozen[master] + float(j.mimic.offset or 0.0)
            else:
                raise ConfigError(f"{src}: joint '{j.name}' mimics '{master}', which igtbench cannot couple: "
                                  f"hold both with --freeze {master}=VALUE")
    for j in joints:
        if j.type not in ("fixed", "revolute", "continuous", "prismatic"):
            if j.name not in frozen:
                raise ConfigError(f"{src}: joint '{j.name}' is of type '{j.type}' (only revolute, continuous, "
                                  "prismatic and fixed): hold it with --freeze")

    def moves(j: Any) -> bool:
        return j.type != "fixed" and j.name not in frozen

    # World poses at q = 0 (frozen joints at their values), and each link's moving joints from the root.
    pose: dict[str, np.ndarray] = {root: np.eye(4)}
    path_of: dict[str, list[str]] = {root: []}
    moving: list[Any] = []
    order = [root]
    for name in order:
        for j in children.get(name, []):
            value = frozen.get(j.name, 0.0)
            pose[j.child] = pose[name] @ _origin(j) @ _joint_motion(j, value if not moves(j) else 0.0)
            path_of[j.child] = path_of[name] + ([j.name] if moves(j) else [])
            if moves(j):
                moving.append(j)
            order.append(j.child)
    if not moving:
        raise ConfigError(f"{src}: no moving joint (all fixed or frozen)")
    chain = max(path_of.values(), key=len)
    for p in path_of.values():
        if p != chain[:len(p)]:
            other = next(n for n in p if n not in chain)
            raise ConfigError(f"{src}: joint '{other}' is on another branch than '{chain[-1]}': igtbench models one "
                              f"serial chain; hold that branch with --freeze {other}=VALUE")
    chain_joints = [joint_by_name[n] for n in chain]

    # Bodies: one per moving joint (its child link and every link fixed to it) plus the static base.
    body_name = {0: root}
    for k, j in enumerate(chain_joints, start=1):
        body_name[k] = j.child
    limits = _read_limits(opts.limits_file, chain)
    warnings: list[str] = []
    joint_data: list[JointEntry] = []
    defaulted: list[str] = []
    for j in chain_joints:
        where = f"{src}: joint '{j.name}'"
        parent_pose = pose[j.parent] @ _origin(j)
        axis_local = np.asarray(j.axis if j.axis is not None else (1.0, 0.0, 0.0), dtype=float)
        if np.linalg.norm(axis_local) < 1e-12:
            raise ConfigError(f"{where}: zero axis")
        axis = parent_pose[:3, :3] @ (axis_local / np.linalg.norm(axis_local))
        lim = j.limit
        if j.type == "continuous":
            lo, hi = -CONTINUOUS_LIMIT_RAD, CONTINUOUS_LIMIT_RAD
            warnings.append(f"joint '{j.name}' is continuous: position limits set to +-{CONTINUOUS_LIMIT_RAD:.4f} rad")
        else:
            if lim is None or lim.lower is None or lim.upper is None:
                raise ConfigError(f"{where}: <limit> with lower and upper is required for a {j.type} joint")
            lo, hi = float(lim.lower), float(lim.upper)
            if not lo < hi:
                raise ConfigError(f"{where}: <limit> lower {lo:g} is not below upper {hi:g}")
        if lim is None or lim.velocity is None or not float(lim.velocity) > 0.0:
            raise ConfigError(f"{where}: <limit velocity> must be given and positive")
        v = min(float(lim.velocity), 10.0)
        given = limits.get(j.name, {})
        a = given.get("acceleration", min(DEFAULT_ACCEL_PER_S * v, MAX_ACCEL))
        jerk = given.get("jerk", min(DEFAULT_JERK_PER_S * a, MAX_JERK))
        if set(given) != {"acceleration", "jerk"}:
            defaulted.append(j.name)
        joint_data.append({
            "name": j.name, "type": "prismatic" if j.type == "prismatic" else "revolute",
            "axis": _fmt(axis, 12), "origin": _fmt(parent_pose[:3, 3], 12),
            "position_limits_rad": [lo, hi], "velocity_limit_rad_s": v,
            "acceleration_limit_rad_s2": a, "jerk_limit_rad_s3": jerk,
        })
    if defaulted:
        warnings.append(f"URDF has no acceleration or jerk limits: {len(defaulted)} joint(s) take the defaults "
                        f"acceleration = {DEFAULT_ACCEL_PER_S:g} x velocity limit /s, jerk = {DEFAULT_JERK_PER_S:g} x "
                        "acceleration limit /s (give --limits FILE to set them)")

    # Hulls, per body, in world coordinates at q = 0.
    def body_of(link: str) -> int:
        return len(path_of[link])

    hulls: dict[int, list[HullEntry]] = {k: [] for k in body_name}
    for name in order:
        lk = links[name]
        elements = lk.collisions if opts.geometry == "collision" else lk.visuals
        for e_i, el in enumerate(elements or []):
            where = f"{src}: link '{name}' {opts.geometry} {e_i}"
            if el.geometry is None:
                raise ConfigError(f"{where}: no <geometry>")
            to_world = pose[name] @ _origin(el)
            for h_i, local in enumerate(_element_hulls(el.geometry, urdf_path, opts, where)):
                world = local @ to_world[:3, :3].T + to_world[:3, 3]
                verts = _hull_vertices(world, opts.max_vertices, where)
                hulls[body_of(name)].append({"name": f"{name}_{e_i}" + (f"_{h_i}" if h_i else ""),
                                             "hull": {"vertices": _fmt(verts)}})
    for k, hs in hulls.items():
        if len(hs) > opts.max_hulls_per_link:
            raise ConfigError(f"{src}: link '{body_name[k]}' has {len(hs)} hulls, more than --max-hulls "
                              f"{opts.max_hulls_per_link}")
    link_data: list[LinkEntry] = [{"name": body_name[k], "after_joint": k, "hulls": hs} for k, hs in hulls.items() if hs]
    moving_links = [lk["name"] for lk in link_data if lk["after_joint"] > 0]
    if not moving_links:
        raise ConfigError(f"{src}: no moving link has {opts.geometry} geometry")
    end_effector = moving_links[-1]
    ee_k = next(lk["after_joint"] for lk in link_data if lk["name"] == end_effector)
    tool_pose = pose[opts.tool_link] if opts.tool_link else pose[body_name[ee_k]]
    if opts.tool_link and opts.tool_link not in links:
        raise ConfigError(f"--tool-link: '{opts.tool_link}' is not a link of {src}")
    if opts.tool_link and body_of(opts.tool_link) != ee_k:
        raise ConfigError(f"--tool-link: '{opts.tool_link}' is not fixed to the end effector '{end_effector}'")
    tool_world = tool_pose[:3, :3] @ np.asarray(opts.tool_point, dtype=float) + tool_pose[:3, 3]
    lows = np.array([jd["position_limits_rad"][0] for jd in joint_data])
    highs = np.array([jd["position_limits_rad"][1] for jd in joint_data])
    if opts.home is not None:
        home = np.asarray(opts.home, dtype=float)
        if home.shape != (len(chain),):
            raise ConfigError(f"--home: expected {len(chain)} values (joints {', '.join(chain)}), got {home.size}")
        bad = [chain[i] for i in range(len(chain)) if not lows[i] <= home[i] <= highs[i]]
        if bad:
            raise ConfigError(f"--home: {', '.join(bad)} outside the joint limits")
    else:
        home = 0.5 * (lows + highs)
    own: SelfCollisionPart = {}
    if opts.self_collision != "off":
        allow: list[list[str]] = []
        if opts.srdf is not None:
            for la, lb in _srdf_disabled(Path(opts.srdf)):
                if la not in links or lb not in links:
                    continue
                ba, bb = body_name[body_of(la)], body_name[body_of(lb)]
                if ba != bb and [ba, bb] not in allow and [bb, ba] not in allow:
                    allow.append([ba, bb])
        present = {lk["name"] for lk in link_data}
        own["self_collision"] = {"pairs": "auto", "allow": [p for p in allow if set(p) <= present],
                                 "constrain": opts.self_collision == "constrain"}
    data: RobotFile = {
        "name": re.sub(r"[^A-Za-z0-9_.-]", "_", robot.name or urdf_path.stem),
        "end_effector": end_effector,
        "task": {"kind": opts.task, "link": end_effector, "point": _fmt(tool_world),
                 "posture_weight": float(opts.posture_weight), "tracking_weight": float(opts.tracking_weight)},
        "home_q": [float(v) for v in np.round(home, 12)],
        "joints": joint_data,
        "links": link_data,
        **own,
        "provenance": _provenance(urdf_path, opts),
    }
    spec = parse_model(RobotSpec, data, f"{src} (imported)")
    return ImportResult(data, spec, warnings, {lk["name"]: len(lk["hulls"]) for lk in link_data})


def _provenance(urdf_path: Path, opts: ImportOptions) -> Provenance:
    from importlib import metadata

    versions = {}
    for pkg in ("igtbench", "yourdfpy", "trimesh", "coacd"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            pass
    return {"urdf": urdf_path.name, "urdf_sha256": _sha256(urdf_path), "versions": versions,
            "options": opts.as_record()}
