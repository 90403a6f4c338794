"""Distances between the robot's convex hulls and the obstacles (Eq. 1), with python-fcl.

Every hull becomes one ``fcl.Convex`` built once; a query only moves the robot's objects with
``setTransform``. Distances are signed: negative (penetration depth) when two hulls intersect.
Normals are unit vectors from the obstacle's witness point toward the robot's.

python-fcl 0.7's GJK (libccd) sometimes stops early when features are exactly parallel (fcl
issue #508; the solver-type switch of the C++ library is not reachable from Python): for the
tube under the table during a pure angulation it reported 0.38 m for a true 0.20 m. Every
positive answer that is about to be used is therefore *certified*: with ``n`` the unit vector
between the witness points, the slab between the two supporting planes normal to ``n`` must be
as wide as the distance (a lower bound equal to the upper bound ``|p_a - p_b|``). An answer that
fails is recomputed with the arguments swapped (GJK then starts elsewhere) and, failing that,
with fcl's exact triangle-mesh distance (BVH models of the same hulls).
"""

from __future__ import annotations

from dataclasses import dataclass

import fcl
import numpy as np

from igtbench.geometry import HullMesh, convex_hull
from igtbench.robot import Robot
from igtbench.scenario import Scenario

_EPS_NORMAL = 1e-9
_POINT_RADIUS_M = 1e-6  # a point is queried as a tiny sphere; its radius is added back


def _fcl_convex(mesh: HullMesh) -> fcl.Convex:
    return fcl.Convex(mesh.vertices, len(mesh.triangles), mesh.fcl_faces())


def _request() -> fcl.DistanceRequest:
    return fcl.DistanceRequest(enable_nearest_points=True, enable_signed_distance=True)


@dataclass(frozen=True)
class PairDistance:
    """Signed distance between two convex sets with witness points and normal (b toward a)."""

    distance_m: float
    point_a: np.ndarray
    point_b: np.ndarray
    normal: np.ndarray

    @property
    def collision(self) -> bool:
        return self.distance_m < 0.0


def _normal(point_a: np.ndarray, point_b: np.ndarray, distance_m: float, fallback: np.ndarray) -> np.ndarray:
    """Unit normal from b to a: ``(p_a - p_b) / d`` (also right when d < 0), else ``fallback``."""
    diff = point_a - point_b
    if abs(distance_m) > _EPS_NORMAL and np.linalg.norm(diff) > _EPS_NORMAL:
        n = diff / distance_m
        return n / np.linalg.norm(n)
    norm = np.linalg.norm(fallback)
    return fallback / norm if norm > _EPS_NORMAL else np.array([0.0, 0.0, 1.0])


def _query(obj_a: fcl.CollisionObject, obj_b: fcl.CollisionObject, request: fcl.DistanceRequest) -> tuple[float, np.ndarray, np.ndarray]:
    result = fcl.DistanceResult()
    d = fcl.distance(obj_a, obj_b, request, result)
    return float(d), np.asarray(result.nearest_points[0], dtype=float), np.asarray(result.nearest_points[1], dtype=float)


_CERT_TOL_M = 1e-6  # fcl's GJK tolerance: answers within it of the certified bound are accepted
_PLAIN_REQUEST = fcl.DistanceRequest(enable_nearest_points=True)


def _bvh(mesh: HullMesh) -> fcl.BVHModel:
    model = fcl.BVHModel()
    model.beginModel(len(mesh.vertices), len(mesh.triangles))
    model.addSubModel(mesh.vertices, mesh.triangles)
    model.endModel()
    return model


@dataclass
class _Body:
    """A hull as fcl objects (GJK convex, and a triangle mesh for the exact fallback) and its pose."""

    convex: fcl.CollisionObject
    mesh: HullMesh  # vertices in the body's own frame
    rot: np.ndarray
    trans: np.ndarray
    bvh: fcl.CollisionObject | None = None

    @classmethod
    def of(cls, mesh: HullMesh) -> "_Body":
        return cls(fcl.CollisionObject(_fcl_convex(mesh), fcl.Transform()), mesh, np.eye(3), np.zeros(3))

    def place(self, tf: fcl.Transform, rot: np.ndarray, trans: np.ndarray) -> None:
        self.convex.setTransform(tf)
        self.rot, self.trans = rot, trans

    def support_min(self, n: np.ndarray) -> float:
        """min over the body of n . x (world coordinates)."""
        return float((self.mesh.vertices @ (self.rot.T @ n)).min() + n @ self.trans)

    def exact_object(self) -> fcl.CollisionObject:
        if self.bvh is None:
            self.bvh = fcl.CollisionObject(_bvh(self.mesh), fcl.Transform())
        self.bvh.setTransform(fcl.Transform(self.rot, self.trans))
        return self.bvh


def _certified(d: float, pa: np.ndarray, pb: np.ndarray, a: _Body, b: _Body) -> bool:
    """Is a positive answer exact? The slab normal to p_a - p_b must separate a and b by d."""
    n = (pa - pb) / d
    gap = a.support_min(n) + b.support_min(-n)
    return gap >= d - _CERT_TOL_M


def _robust_query(a: _Body, b: _Body, request: fcl.DistanceRequest) -> tuple[float, np.ndarray, np.ndarray]:
    """fcl's signed distance between two placed bodies, certified when positive (module doc)."""
    d, pa, pb = _query(a.convex, b.convex, request)
    if d <= _CERT_TOL_M:
        if d > -_CERT_TOL_M:  # touching, or a penetration GJK reported as touching: ask again
            d2, pb2, pa2 = _query(b.convex, a.convex, request)
            if d2 < d:
                return d2, pa2, pb2
        return d, pa, pb
    if _certified(d, pa, pb, a, b):
        return d, pa, pb
    d2, pb2, pa2 = _query(b.convex, a.convex, request)
    if 0.0 < d2 < d and _certified(d2, pa2, pb2, a, b):
        return d2, pa2, pb2
    d3, pa3, pb3 = _query(a.exact_object(), b.exact_object(), _PLAIN_REQUEST)  # exact when separated
    return (d3, pa3, pb3) if d3 < d else (d, pa, pb)


def distance_between(vertices_a: np.ndarray, vertices_b: np.ndarray) -> PairDistance:
    """Signed distance between the convex hulls of two (n, 3) point sets in world coordinates."""
    mesh_a, mesh_b = convex_hull(vertices_a), convex_hull(vertices_b)
    d, pa, pb = _robust_query(_Body.of(mesh_a), _Body.of(mesh_b), _request())
    return PairDistance(d, pa, pb, _normal(pa, pb, d, mesh_a.centre - mesh_b.centre))


@dataclass(frozen=True)
class HullDistances:
    """Per robot hull: signed distance to its nearest obstacle, witness points and normal."""

    distance_m: np.ndarray  # (H,)
    robot_point: np.ndarray  # (H, 3) world
    obstacle_point: np.ndarray  # (H, 3) world
    normal: np.ndarray  # (H, 3) unit, obstacle toward robot
    obstacle_index: np.ndarray  # (H,)
    hull_index: np.ndarray | None = None  # per-link results: which hull of the link is closest

    @property
    def min_distance_m(self) -> float:
        return float(self.distance_m.min())

    def link_argmin(self, hull_links: np.ndarray, n_links: int) -> np.ndarray:
        """Index of the closest hull of each link (shape (n_links,))."""
        out = np.empty(n_links, dtype=int)
        for li in range(n_links):
            idx = np.flatnonzero(hull_links == li)
            out[li] = idx[np.argmin(self.distance_m[idx])]
        return out


class DistanceModel:
    """The robot's and the scenario's hulls as fcl objects, and the queries on them.

    Pairs are visited in the order of a cheap lower bound (a ball around the hull against the
    obstacle's bounding box) and skipped once the bound exceeds the best distance found, which
    changes no answer and saves most queries.
    """

    def __init__(self, robot: Robot, scenario: Scenario) -> None:
        self.robot = robot
        self.scenario = scenario
        self._request = _request()
        self._bodies = [_Body.of(h.mesh) for h in robot.hulls]
        self._obstacles = [_Body.of(m) for m in scenario.meshes]
        self._point = _Body(fcl.CollisionObject(fcl.Sphere(_POINT_RADIUS_M), fcl.Transform()),
                            HullMesh(np.zeros((1, 3)), np.zeros((0, 3), dtype=int)), np.eye(3), np.zeros(3),
                            bvh=fcl.CollisionObject(fcl.Sphere(_POINT_RADIUS_M), fcl.Transform()))
        self._hull_centres_link = np.array([h.mesh.centre for h in robot.hulls])
        self._hull_radii = np.array([np.linalg.norm(h.mesh.vertices - h.mesh.centre, axis=1).max() for h in robot.hulls])
        self._obstacle_centres = np.array([m.centre for m in scenario.meshes])
        self._aabb_lo = np.array([m.vertices.min(axis=0) for m in scenario.meshes])
        self._aabb_hi = np.array([m.vertices.max(axis=0) for m in scenario.meshes])
        self._hull_links = robot.hull_links
        self._link_hulls = [np.flatnonzero(robot.hull_links == li) for li in range(len(robot.link_names))]

    @property
    def n_hulls(self) -> int:
        return len(self._bodies)

    def _lower_bounds(self, centres: np.ndarray, radii: np.ndarray | float) -> np.ndarray:
        """Lower bounds (n, n_obstacles) on the signed distance of balls around the hulls to the
        obstacles' bounding boxes."""
        lo = self._aabb_lo[None] - centres[:, None]
        hi = centres[:, None] - self._aabb_hi[None]
        outside = np.linalg.norm(np.maximum(np.maximum(lo, hi), 0.0), axis=2)
        inside = np.minimum(np.max(np.maximum(lo, hi), axis=2), 0.0)  # -depth when the centre is inside
        return outside + inside - np.reshape(radii, (-1, 1))

    def _hull_centres(self, poses: np.ndarray) -> np.ndarray:
        rot = poses[self._hull_links, :3, :3]
        return np.einsum("hab,hb->ha", rot, self._hull_centres_link) + poses[self._hull_links, :3, 3]

    def _place(self, q: np.ndarray) -> np.ndarray:
        poses = self.robot.link_poses(q)
        placed = [(fcl.Transform(pose[:3, :3], pose[:3, 3]), pose[:3, :3], pose[:3, 3]) for pose in poses]
        for body, li in zip(self._bodies, self._hull_links):
            body.place(*placed[li])
        return poses

    def _nearest(self, pairs: list[tuple[int, int]], bounds: list[float]) -> tuple[float, np.ndarray, np.ndarray, int, int]:
        """The nearest of ``pairs`` (hull, obstacle), visited in order of their lower ``bounds``."""
        best = (np.inf, np.zeros(3), np.zeros(3), -1, -1)
        for (h, m), bound in zip(pairs, bounds):
            if bound >= best[0]:
                break  # sorted: no later pair can be nearer
            d, pa, pb = _robust_query(self._bodies[h], self._obstacles[m], self._request)
            if d < best[0]:
                best = (d, pa, pb, h, m)
        return best

    def _sorted_pairs(self, hulls: np.ndarray, bounds: np.ndarray) -> tuple[list[tuple[int, int]], list[float]]:
        sub = bounds[hulls]
        n_obs = sub.shape[1]
        order = np.argsort(sub, axis=None, kind="stable")
        flat = sub.ravel()
        return [(int(hulls[f // n_obs]), int(f % n_obs)) for f in order], flat[order].tolist()

    def _normals(self, p_rob: np.ndarray, p_obs: np.ndarray, dist: np.ndarray, fallback: np.ndarray) -> np.ndarray:
        diff = p_rob - p_obs
        ok = (np.abs(dist) > _EPS_NORMAL) & (np.linalg.norm(diff, axis=1) > _EPS_NORMAL)
        normal = np.empty_like(diff)
        normal[ok] = diff[ok] / dist[ok, None]
        normal[ok] /= np.linalg.norm(normal[ok], axis=1, keepdims=True)
        for i in np.flatnonzero(~ok):  # touching: fall back to the centre-to-centre direction
            normal[i] = _normal(p_rob[i], p_obs[i], dist[i], fallback[i])
        return normal

    def hull_distances(self, q: np.ndarray) -> HullDistances:
        """Every robot hull against its nearest obstacle at configuration ``q``."""
        poses = self._place(q)
        centres = self._hull_centres(poses)
        bounds = self._lower_bounds(centres, self._hull_radii)
        n = self.n_hulls
        dist = np.empty(n)
        p_rob = np.empty((n, 3))
        p_obs = np.empty((n, 3))
        which = np.empty(n, dtype=int)
        for h in range(n):
            d, pa, pb, _, m = self._nearest(*self._sorted_pairs(np.array([h]), bounds))
            dist[h], p_rob[h], p_obs[h], which[h] = d, pa, pb, m
        normal = self._normals(p_rob, p_obs, dist, centres - self._obstacle_centres[which])
        return HullDistances(dist, p_rob, p_obs, normal, which)

    def link_distances(self, q: np.ndarray) -> tuple[HullDistances, np.ndarray]:
        """Per link: its closest hull to its nearest obstacle (entries indexed by link), and the
        link poses; far fewer queries than :meth:`hull_distances`."""
        poses = self._place(q)
        centres = self._hull_centres(poses)
        bounds = self._lower_bounds(centres, self._hull_radii)
        n_links = len(self._link_hulls)
        dist = np.empty(n_links)
        p_rob = np.empty((n_links, 3))
        p_obs = np.empty((n_links, 3))
        which = np.empty(n_links, dtype=int)
        hulls = np.empty(n_links, dtype=int)
        for li, idx in enumerate(self._link_hulls):
            d, pa, pb, h, m = self._nearest(*self._sorted_pairs(idx, bounds))
            dist[li], p_rob[li], p_obs[li], which[li], hulls[li] = d, pa, pb, m, h
        normal = self._normals(p_rob, p_obs, dist, centres[hulls] - self._obstacle_centres[which])
        return HullDistances(dist, p_rob, p_obs, normal, which, hulls), poses

    def min_distance(self, q: np.ndarray) -> float:
        """Whole-robot minimum signed distance at ``q``."""
        poses = self._place(q)
        bounds = self._lower_bounds(self._hull_centres(poses), self._hull_radii)
        return float(self._nearest(*self._sorted_pairs(np.arange(self.n_hulls), bounds))[0])

    def link_min_distances(self, q: np.ndarray) -> np.ndarray:
        """Minimum signed distance of each link (shape (n_links,))."""
        return self.link_distances(q)[0].distance_m

    def _point_query(self, p: np.ndarray, candidates: list[int], bounds: list[float] | None) -> tuple[float, np.ndarray, int]:
        self._point.place(fcl.Transform(np.eye(3), p), np.eye(3), p)
        best_d, best_pb, best_m = np.inf, np.zeros(3), -1
        for k, m in enumerate(candidates):
            if bounds is not None and bounds[k] >= best_d:
                break
            d, _, pb = _robust_query(self._point, self._obstacles[m], self._request)
            if d < best_d:
                best_d, best_pb, best_m = d, pb, m
        return best_d + _POINT_RADIUS_M, best_pb, best_m

    def point_distances(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed distances (n,) and unit normals (n, 3) of points to their nearest obstacle."""
        pts = np.asarray(points, dtype=float)
        bounds = self._lower_bounds(pts, _POINT_RADIUS_M)
        order = np.argsort(bounds, axis=1, kind="stable")
        dist = np.empty(len(pts))
        normal = np.empty((len(pts), 3))
        for i, p in enumerate(pts):
            d, pb, m = self._point_query(p, order[i].tolist(), bounds[i, order[i]].tolist())
            dist[i] = d
            normal[i] = _normal(p, pb, d, p - self._obstacle_centres[m])
        return dist, normal

    def point_distance(self, p_world: np.ndarray, obstacle: int | None = None) -> PairDistance:
        """Signed distance from a point to the nearest obstacle (or to ``obstacle``)."""
        p = np.asarray(p_world, dtype=float)
        if obstacle is None:
            bounds = self._lower_bounds(p[None], _POINT_RADIUS_M)[0]
            order = np.argsort(bounds, kind="stable")
            d, pb, m = self._point_query(p, order.tolist(), bounds[order].tolist())
        else:
            d, pb, m = self._point_query(p, [obstacle], None)
        return PairDistance(d, p, pb, _normal(p, pb, d, p - self._obstacle_centres[m]))
