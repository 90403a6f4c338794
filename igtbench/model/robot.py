"""The robot: a serial chain of revolute and prismatic joints carrying links made of convex hulls.

Kinematics are defined once by the joint axes and origins (world coordinates at q = 0) and
evaluated either in numpy (simulation, distance queries) or symbolically in CasADi (the MPC).
Joint ``j``'s frame is ``H_j(q) = H_{j-1}(q) T(o_j) Rot(a_j, q_j) T(-o_j)`` for a revolute joint
and ``H_j(q) = H_{j-1}(q) T(q_j a_j)`` for a prismatic one; a link moved by the first
``after_joint`` joints has pose ``H_after_joint(q)``, and at q = 0 every frame is the world.
Links with ``after_joint: 0`` are the static base: kept apart (:attr:`Robot.base_hulls`), never an
obstacle constraint, only a partner of self-collision pairs.

The task Jacobian ``J(q)`` (:meth:`Robot.jacobian`) maps u to what the operator commands: the
task link's angular velocity (the C-arm's detector), a tool point's linear velocity, or both.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from igtbench.config import ConfigError
from igtbench.model.geometry import HullMesh, convex_hull, shape_vertices
from igtbench.model.specs import DEFAULT_ROBOT, RobotSpec, load_robot_spec

# world_axes_sym's last answer: (robot, the SX q it was asked for, (axes, origins)).
_AXES_MEMO: tuple[Robot, ca.SX, tuple[tuple[ca.SX, ...], tuple[ca.SX, ...]]] | None = None


def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


@dataclass(frozen=True)
class HeldFolding:
    """A chain with its held joints folded away (:func:`fold_held_joints`): the moving joints'
    axes and origins, each link's ``after_joint`` among them, and the fixed transform the held
    joints upstream of each link apply to its geometry (all at q = 0, world coordinates)."""

    axes: np.ndarray  # (n, 3) unit axes of the moving joints
    origins: np.ndarray  # (n, 3)
    after_joint: list[int]  # per spec link
    link_transforms: list[np.ndarray]  # per spec link, (4, 4)


def _held_transform(axis: np.ndarray, origin: np.ndarray, kind: str, value: float) -> np.ndarray:
    """A joint's motion at ``value`` (world coordinates at q = 0): a rotation about its axis
    through ``origin``, or a slide along it."""
    tf = np.eye(4)
    if kind == "prismatic":
        tf[:3, 3] = value * axis
        return tf
    k = _skew(axis)
    tf[:3, :3] = np.eye(3) + np.sin(value) * k + (1.0 - np.cos(value)) * (k @ k)
    tf[:3, 3] = origin - tf[:3, :3] @ origin
    return tf


def fold_held_joints(spec: RobotSpec) -> HeldFolding:
    """The chain without its held joints. Holding joint h at v turns every later joint's screw
    into its image under h's motion T_h (``T_h exp(xi q) T_h^-1 = exp(Ad_T_h xi q)``) and moves
    the geometry of the links after h by T_h, so each link's pose is unchanged at every q."""
    axes = [np.asarray(j.axis, dtype=float) / np.linalg.norm(j.axis) for j in spec.joints]
    origins = [np.asarray(j.origin, dtype=float) for j in spec.joints]
    link_tf = [np.eye(4) for _ in spec.links]
    for h, joint in enumerate(spec.joints):
        if joint.held is None:
            continue
        tf = _held_transform(axes[h], origins[h], joint.type, joint.held)
        for i in range(h + 1, len(spec.joints)):
            axes[i], origins[i] = tf[:3, :3] @ axes[i], tf[:3, :3] @ origins[i] + tf[:3, 3]
        for li, link in enumerate(spec.links):
            if link.after_joint > h:  # moved by joint h (after_joint counts from 1)
                link_tf[li] = tf @ link_tf[li]
    moving = [i for i, j in enumerate(spec.joints) if j.held is None]
    return HeldFolding(np.array([axes[i] for i in moving]), np.array([origins[i] for i in moving]),
                       [sum(1 for i in moving if i < link.after_joint) for link in spec.links], link_tf)


@dataclass(frozen=True)
class RobotHull:
    """One convex hull of the robot, fixed in the frame of link ``link_index``."""

    name: str
    link_index: int
    mesh: HullMesh  # vertices in link coordinates


@dataclass(frozen=True)
class JointLimits:
    q_min: np.ndarray
    q_max: np.ndarray
    v_max: np.ndarray
    a_max: np.ndarray
    j_max: np.ndarray


class Robot:
    """Kinematics and geometry of the robot (immutable after construction)."""

    def __init__(self, spec: RobotSpec) -> None:
        self.spec = spec
        self.name = spec.name
        joints = spec.moving_joints  # a held joint is folded into the geometry (fold_held_joints)
        self.held_joint_names = [j.name for j in spec.joints if j.held is not None]
        self.joint_names = [j.name for j in joints]
        self.n_joints = len(joints)
        self.prismatic = np.array([j.type == "prismatic" for j in joints], dtype=bool)
        self.any_prismatic = bool(self.prismatic.any())
        self._revolute_f = (~self.prismatic).astype(float)
        folding = fold_held_joints(spec) if self.held_joint_names else None
        if folding is None:
            axes = np.array([j.axis for j in joints], dtype=float)
            self.axes = axes / np.linalg.norm(axes, axis=1, keepdims=True)
            self.origins = np.array([j.origin for j in joints], dtype=float)
            after = [link.after_joint for link in spec.links]
        else:
            self.axes, self.origins, after = folding.axes, folding.origins, folding.after_joint
        self._k = np.array([_skew(a) for a in self.axes])
        self._k2 = np.array([k @ k for k in self._k])
        self._eye3, self._eye4 = np.eye(3), np.eye(4)
        self._local_template = np.tile(np.eye(4), (self.n_joints, 1, 1))
        self.limits = JointLimits(
            q_min=np.array([j.position_limits_rad[0] for j in joints]),
            q_max=np.array([j.position_limits_rad[1] for j in joints]),
            v_max=np.array([j.velocity_limit_rad_s for j in joints]),
            a_max=np.array([j.acceleration_limit_rad_s2 for j in joints]),
            j_max=np.array([j.jerk_limit_rad_s3 for j in joints]),
        )
        spec_index = {link.name: i for i, link in enumerate(spec.links)}
        moving = [link for link, a in zip(spec.links, after, strict=True) if a > 0]
        base = [link for link, a in zip(spec.links, after, strict=True) if a == 0]
        self.link_names = [link.name for link in moving]
        self.link_frames = np.array([after[spec_index[link.name]] for link in moving], dtype=int)
        if spec.end_effector not in self.link_names:
            raise ConfigError(f"end_effector '{spec.end_effector}' is moved by held joints only: it never moves")
        self.base_link_names = [link.name for link in base]
        self.ee_link = self.link_names.index(spec.end_effector)
        self.task = spec.task
        self.task_dim = spec.task.dim
        self.task_link = self.link_names.index(spec.task_link)
        self.task_point = np.asarray(spec.task.point, dtype=float)
        if folding is not None:  # the tool point rides on its link's held joints
            tf = folding.link_transforms[spec_index[spec.task_link]]
            self.task_point = tf[:3, :3] @ self.task_point + tf[:3, 3]
        self.home_q: np.ndarray | None = None if spec.home_q is None else np.asarray(spec.home_q, dtype=float)
        sid = spec.source_image_distance
        self.sid_m: float | None = sid.value_m if sid is not None else None

        def link_hulls(links: list) -> list[RobotHull]:
            """Each link's hulls as given at q = 0 (``link_index``: the position in ``links``),
            moved by the held joints upstream of it."""
            out: list[RobotHull] = []
            for li, link in enumerate(links):
                shift = sid.offset_m if sid is not None and sid.link == link.name else np.zeros(3)
                tf = None if folding is None else folding.link_transforms[spec_index[link.name]]
                for shape in link.hulls:
                    try:
                        vertices = shape_vertices(shape) + shift
                        if tf is not None:
                            vertices = vertices @ tf[:3, :3].T + tf[:3, 3]
                        mesh = convex_hull(vertices)
                    except ValueError as exc:
                        raise ConfigError(f"links.{spec_index[link.name]}.hulls: '{shape.name}': {exc}") from None
                    out.append(RobotHull(f"{link.name}/{shape.name}", li, mesh))
            return out

        self.hulls = link_hulls(moving)
        self.hull_links = np.array([h.link_index for h in self.hulls], dtype=int)
        # The static base's hulls, in world coordinates (link_index: into base_link_names).
        self.base_hulls = link_hulls(base)

    @classmethod
    def from_file(cls, path: Path | str | None = None) -> Robot:
        spec = load_robot_spec(path)
        try:
            return cls(spec)
        except ConfigError as exc:
            raise ConfigError(f"{path or DEFAULT_ROBOT}: {exc}") from None

    # ------------------------------------------------------------------ numpy kinematics

    def joint_frames(self, q: np.ndarray) -> np.ndarray:
        """Homogeneous transforms ``H_0 .. H_n`` (shape (n + 1, 4, 4)); ``H_0`` is the identity.
        ``q`` may also be (K, n) configurations: then (K, n + 1, 4, 4), each exactly as alone."""
        q = np.asarray(q, dtype=float)
        s, c = np.sin(q)[..., None, None], (1.0 - np.cos(q))[..., None, None]
        if self.any_prismatic:  # a prismatic joint's rotation is the identity
            s, c = s * self._revolute_f[:, None, None], c * self._revolute_f[:, None, None]
        rot = self._eye3 + s * self._k + c * self._k2
        batch = q.shape[:-1]
        local = np.tile(self._local_template, batch + (1, 1, 1)) if batch else self._local_template.copy()  # last row 0 0 0 1
        local[..., :3, :3] = rot
        local[..., :3, 3] = self.origins - (rot @ self.origins[:, :, None])[..., 0]
        if self.any_prismatic:
            local[..., :3, 3] += (self.prismatic * q)[..., None] * self.axes
        frames = np.empty(batch + (self.n_joints + 1, 4, 4))
        chain, steps = frames.reshape(-1, self.n_joints + 1, 4, 4), local.reshape(-1, self.n_joints, 4, 4)  # views
        chain[:, 0] = self._eye4
        for j in range(self.n_joints):
            chain[:, j + 1] = chain[:, j] @ steps[:, j]
        return frames

    def link_pose(self, q: np.ndarray, link: int | str) -> np.ndarray:
        """``H_link(q)``: link coordinates to world coordinates."""
        li = self.link_names.index(link) if isinstance(link, str) else link
        return self.joint_frames(q)[self.link_frames[li]]

    def link_poses(self, q: np.ndarray) -> np.ndarray:
        """Poses of all links, shape (n_links, 4, 4); for (K, n) configurations (K, n_links, 4, 4)."""
        frames = self.joint_frames(q)
        return frames[self.link_frames] if frames.ndim == 3 else frames[:, self.link_frames]

    def world_axes(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint axes and axis points in world coordinates at ``q`` (each (n, 3))."""
        frames = self.joint_frames(q)
        axes = np.einsum("jab,jb->ja", frames[:-1, :3, :3], self.axes)
        points = np.einsum("jab,jb->ja", frames[:-1, :3, :3], self.origins) + frames[:-1, :3, 3]
        return axes, points

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """The task Jacobian ``J(q)`` (task_dim x n): ``x_e_dot = J(q) u`` (module doc)."""
        kind = self.task.kind
        parts = []
        if kind != "angular_velocity":
            pose = self.link_pose(q, self.task_link)
            parts.append(self.point_jacobian(q, self.task_link, pose[:3, :3] @ self.task_point + pose[:3, 3]))
        if kind != "linear_velocity":
            parts.append(self.angular_jacobian(q, self.task_link))
        return parts[0] if len(parts) == 1 else np.vstack(parts)

    def angular_jacobian(self, q: np.ndarray, link: int) -> np.ndarray:
        """Angular-velocity Jacobian (3 x n) of ``link``."""
        axes, _ = self.world_axes(q)
        jac = axes.T.copy()
        if self.any_prismatic:
            jac[:, self.prismatic] = 0.0
        jac[:, self.link_frames[link]:] = 0.0
        return jac

    def point_jacobian(self, q: np.ndarray, link: int, p_world: np.ndarray) -> np.ndarray:
        """Jacobian (3 x n) of a point fixed on ``link`` currently at ``p_world``."""
        axes, points = self.world_axes(q)
        jac = np.cross(axes, np.asarray(p_world, dtype=float) - points).T
        if self.any_prismatic:
            jac[:, self.prismatic] = axes[self.prismatic].T
        jac[:, self.link_frames[link]:] = 0.0
        return jac

    def hull_world_vertices(self, q: np.ndarray, hull_index: int) -> np.ndarray:
        hull = self.hulls[hull_index]
        pose = self.link_pose(q, hull.link_index)
        return hull.mesh.vertices @ pose[:3, :3].T + pose[:3, 3]

    def all_hull_world_vertices(self, q: np.ndarray) -> list[np.ndarray]:
        """World vertices of every hull at ``q`` (one pose computation for all)."""
        poses = self.link_poses(q)
        return [h.mesh.vertices @ poses[h.link_index, :3, :3].T + poses[h.link_index, :3, 3] for h in self.hulls]

    def within_limits(self, q: np.ndarray, tol: float = 1e-9) -> bool:
        q = np.asarray(q, dtype=float)
        return bool(np.all(q >= self.limits.q_min - tol) and np.all(q <= self.limits.q_max + tol))

    # ------------------------------------------------------------------ CasADi kinematics

    def joint_frames_sym(self, q: ca.SX) -> list[tuple[ca.SX, ca.SX]]:
        """Symbolic ``(R_j, t_j)`` for frames 0..n, mirroring :meth:`joint_frames`."""
        frames = [(ca.SX.eye(3), ca.SX.zeros(3))]
        for j in range(self.n_joints):
            r_prev, t_prev = frames[-1]
            if self.prismatic[j]:
                frames.append((r_prev, ca.mtimes(r_prev, q[j] * ca.DM(self.axes[j])) + t_prev))
                continue
            rot = ca.DM.eye(3) + ca.sin(q[j]) * ca.DM(self._k[j]) + (1.0 - ca.cos(q[j])) * ca.DM(self._k2[j])
            t_local = ca.DM(self.origins[j]) - ca.mtimes(rot, ca.DM(self.origins[j]))
            frames.append((ca.mtimes(r_prev, rot), ca.mtimes(r_prev, t_local) + t_prev))
        return frames

    def world_axes_sym(self, q: ca.SX) -> tuple[list[ca.SX], list[ca.SX]]:
        """Symbolic joint axes and joint origins in world coordinates at ``q``.

        The answer for the last ``q`` object is kept: a horizon's prediction asks for the same
        step's axes once per tracked point, and sharing them (rather than building the same
        expressions again) makes a controller's build faster with the same numbers."""
        global _AXES_MEMO
        if _AXES_MEMO is not None and _AXES_MEMO[0] is self and _AXES_MEMO[1] is q:
            kept_axes, kept_points = _AXES_MEMO[2]
            return list(kept_axes), list(kept_points)
        frames = self.joint_frames_sym(q)
        axes = [ca.mtimes(frames[j][0], ca.DM(self.axes[j])) for j in range(self.n_joints)]
        points = [ca.mtimes(frames[j][0], ca.DM(self.origins[j])) + frames[j][1] for j in range(self.n_joints)]
        _AXES_MEMO = (self, q, (tuple(axes), tuple(points)))
        return axes, points

    def jacobian_sym(self, q: ca.SX) -> ca.SX:
        """Symbolic task Jacobian, mirroring :meth:`jacobian`."""
        kind = self.task.kind
        parts = []
        if kind != "angular_velocity":
            r, t = self.joint_frames_sym(q)[self.link_frames[self.task_link]]
            parts.append(self.point_jacobian_sym(q, self.task_link, ca.mtimes(r, ca.DM(self.task_point)) + t))
        if kind != "linear_velocity":
            axes, _ = self.world_axes_sym(q)
            n_active = int(self.link_frames[self.task_link])
            parts.append(ca.horzcat(*[axes[j] if j < n_active and not self.prismatic[j] else ca.SX.zeros(3)
                                      for j in range(self.n_joints)]))
        return parts[0] if len(parts) == 1 else ca.vertcat(*parts)

    def point_jacobian_sym(self, q: ca.SX, link: int, p_world: ca.SX) -> ca.SX:
        axes, points = self.world_axes_sym(q)
        n_active = int(self.link_frames[link])
        cols = [(axes[j] if self.prismatic[j] else ca.cross(axes[j], p_world - points[j])) if j < n_active
                else ca.SX.zeros(3) for j in range(self.n_joints)]
        return ca.horzcat(*cols)

    def casadi_functions(self) -> dict[str, ca.Function]:
        """CasADi functions ``H_<link>(q)``, ``J(q)`` and ``Jp_<link>(q, p)`` (for tests and users)."""
        q = ca.SX.sym("q", self.n_joints)
        p = ca.SX.sym("p", 3)
        frames = self.joint_frames_sym(q)
        out: dict[str, ca.Function] = {"J": ca.Function("J", [q], [self.jacobian_sym(q)])}
        for li, name in enumerate(self.link_names):
            r, t = frames[self.link_frames[li]]
            h = ca.vertcat(ca.horzcat(r, t), ca.DM([[0.0, 0.0, 0.0, 1.0]]))
            out[f"H_{name}"] = ca.Function(f"H_{name}", [q], [h])
            out[f"Jp_{name}"] = ca.Function(f"Jp_{name}", [q, p], [self.point_jacobian_sym(q, li, p)])
        return out
