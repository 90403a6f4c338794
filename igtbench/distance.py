"""Distances between the robot's convex hulls and the obstacles (Eq. 1), with python-fcl.

Every hull becomes one ``fcl.Convex`` built once; a query only moves the robot's objects with
``setTransform``. Distances are signed: negative (penetration depth) when two hulls intersect.
Normals are unit vectors from the obstacle's witness point toward the robot's.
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


def distance_between(vertices_a: np.ndarray, vertices_b: np.ndarray) -> PairDistance:
    """Signed distance between the convex hulls of two (n, 3) point sets in world coordinates."""
    mesh_a, mesh_b = convex_hull(vertices_a), convex_hull(vertices_b)
    obj_a = fcl.CollisionObject(_fcl_convex(mesh_a), fcl.Transform())
    obj_b = fcl.CollisionObject(_fcl_convex(mesh_b), fcl.Transform())
    d, pa, pb = _query(obj_a, obj_b, _request())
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
    """The robot's and the scenario's hulls as fcl objects, and the queries on them."""

    def __init__(self, robot: Robot, scenario: Scenario) -> None:
        self.robot = robot
        self.scenario = scenario
        self._request = _request()
        self._robot_objects = [fcl.CollisionObject(_fcl_convex(h.mesh), fcl.Transform()) for h in robot.hulls]
        self._obstacle_objects = [fcl.CollisionObject(_fcl_convex(m), fcl.Transform()) for m in scenario.meshes]
        self._point = fcl.CollisionObject(fcl.Sphere(_POINT_RADIUS_M), fcl.Transform())
        self._hull_centres_link = np.array([h.mesh.centre for h in robot.hulls])
        self._hull_radii = np.array([np.linalg.norm(h.mesh.vertices - h.mesh.centre, axis=1).max() for h in robot.hulls])
        self._obstacle_centres = np.array([m.centre for m in scenario.meshes])
        self._aabb_lo = np.array([m.vertices.min(axis=0) for m in scenario.meshes])
        self._aabb_hi = np.array([m.vertices.max(axis=0) for m in scenario.meshes])
        self._hull_links = robot.hull_links
        self._link_hulls = [np.flatnonzero(robot.hull_links == li) for li in range(len(robot.link_names))]

    def _lower_bounds(self, centres: np.ndarray, radii: np.ndarray | float) -> np.ndarray:
        """Lower bounds (n, n_obstacles) on the signed distance of balls around the hulls to the
        obstacles' bounding boxes; pairs whose bound exceeds a distance already found are skipped."""
        lo = self._aabb_lo[None] - centres[:, None]
        hi = centres[:, None] - self._aabb_hi[None]
        outside = np.linalg.norm(np.maximum(np.maximum(lo, hi), 0.0), axis=2)
        inside = np.minimum(np.max(np.maximum(lo, hi), axis=2), 0.0)  # -depth when the centre is inside
        return outside + inside - np.reshape(radii, (-1, 1))

    def _hull_centres(self, poses: np.ndarray) -> np.ndarray:
        rot = poses[self._hull_links, :3, :3]
        return np.einsum("hab,hb->ha", rot, self._hull_centres_link) + poses[self._hull_links, :3, 3]

    @property
    def n_hulls(self) -> int:
        return len(self._robot_objects)

    def _place(self, q: np.ndarray) -> np.ndarray:
        poses = self.robot.link_poses(q)
        transforms = [fcl.Transform(pose[:3, :3], pose[:3, 3]) for pose in poses]
        for obj, li in zip(self._robot_objects, self._hull_links):
            obj.setTransform(transforms[li])
        return poses

    def hull_distances(self, q: np.ndarray) -> HullDistances:
        """Every robot hull against its nearest obstacle at configuration ``q``."""
        poses = self._place(q)
        n = self.n_hulls
        dist = np.empty(n)
        p_rob = np.empty((n, 3))
        p_obs = np.empty((n, 3))
        normal = np.empty((n, 3))
        which = np.empty(n, dtype=int)
        centres = self._hull_centres(poses)
        bounds = self._lower_bounds(centres, self._hull_radii)
        order = np.argsort(bounds, axis=1, kind="stable").tolist()
        bounds_l = bounds.tolist()
        request, obstacles = self._request, self._obstacle_objects
        for h, obj in enumerate(self._robot_objects):
            best_d, best_res, best_m = np.inf, None, -1
            b = bounds_l[h]
            for m in order[h]:
                if b[m] >= best_d:
                    break  # sorted: no later obstacle can be nearer
                res = fcl.DistanceResult()
                d = fcl.distance(obj, obstacles[m], request, res)
                if d < best_d:
                    best_d, best_res, best_m = d, res, m
            dist[h], which[h] = best_d, best_m
            p_rob[h], p_obs[h] = best_res.nearest_points
        diff = p_rob - p_obs
        ok = (np.abs(dist) > _EPS_NORMAL) & (np.linalg.norm(diff, axis=1) > _EPS_NORMAL)
        normal[ok] = diff[ok] / dist[ok, None]
        for h in np.flatnonzero(~ok):  # touching: fall back to the centre-to-centre direction
            normal[h] = _normal(p_rob[h], p_obs[h], dist[h], centres[h] - self._obstacle_centres[which[h]])
        normal[ok] /= np.linalg.norm(normal[ok], axis=1, keepdims=True)
        return HullDistances(dist, p_rob, p_obs, normal, which)

    def min_distance(self, q: np.ndarray) -> float:
        """Whole-robot minimum signed distance at ``q``."""
        poses = self._place(q)
        bounds = self._lower_bounds(self._hull_centres(poses), self._hull_radii)
        flat = np.argsort(bounds, axis=None, kind="stable")
        n_obs = bounds.shape[1]
        best = np.inf
        for idx in flat:
            h, m = divmod(int(idx), n_obs)
            if bounds[h, m] >= best:
                break  # sorted: no remaining pair can be nearer
            best = min(best, _query(self._robot_objects[h], self._obstacle_objects[m], self._request)[0])
        return float(best)

    def link_distances(self, q: np.ndarray) -> tuple[HullDistances, np.ndarray]:
        """Per link: its closest hull to its nearest obstacle (entries indexed by link), and the
        link poses. Pairs whose lower bound exceeds the link's best distance so far are skipped,
        so this costs far fewer queries than :meth:`hull_distances`."""
        poses = self._place(q)
        centres = self._hull_centres(poses)
        bounds = self._lower_bounds(centres, self._hull_radii)
        n_links = len(self.robot.link_names)
        n_obs = bounds.shape[1]
        dist = np.empty(n_links)
        p_rob = np.empty((n_links, 3))
        p_obs = np.empty((n_links, 3))
        which = np.empty(n_links, dtype=int)
        hulls = np.empty(n_links, dtype=int)
        request, obstacles, objects = self._request, self._obstacle_objects, self._robot_objects
        for li, idx in enumerate(self._link_hulls):
            sub = bounds[idx]
            flat = np.argsort(sub, axis=None, kind="stable").tolist()
            sub_l = sub.ravel().tolist()
            best_d, best_res, best_h, best_m = np.inf, None, -1, -1
            for f in flat:
                if sub_l[f] >= best_d:
                    break
                h, m = int(idx[f // n_obs]), f % n_obs
                res = fcl.DistanceResult()
                d = fcl.distance(objects[h], obstacles[m], request, res)
                if d < best_d:
                    best_d, best_res, best_h, best_m = d, res, h, m
            dist[li], which[li], hulls[li] = best_d, best_m, best_h
            p_rob[li], p_obs[li] = best_res.nearest_points
        normal = np.array([
            _normal(p_rob[li], p_obs[li], dist[li], centres[hulls[li]] - self._obstacle_centres[which[li]])
            for li in range(n_links)
        ])
        return HullDistances(dist, p_rob, p_obs, normal, which, hulls), poses

    def point_distances(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed distances (n,) and unit normals (n, 3) of points to their nearest obstacle."""
        pts = np.asarray(points, dtype=float)
        bounds = self._lower_bounds(pts, _POINT_RADIUS_M)
        order = np.argsort(bounds, axis=1, kind="stable").tolist()
        bounds_l = bounds.tolist()
        dist = np.empty(len(pts))
        normal = np.empty((len(pts), 3))
        for i, p in enumerate(pts):
            self._point.setTransform(fcl.Transform(np.eye(3), p))
            best_d, best_pb, best_m = np.inf, None, -1
            for m in order[i]:
                if bounds_l[i][m] >= best_d:
                    break
                res = fcl.DistanceResult()
                d = fcl.distance(self._point, self._obstacle_objects[m], self._request, res)
                if d < best_d:
                    best_d, best_pb, best_m = d, res.nearest_points[1], m
            dist[i] = best_d + _POINT_RADIUS_M
            normal[i] = _normal(p, best_pb, dist[i], p - self._obstacle_centres[best_m])
        return dist, normal

    def link_min_distances(self, q: np.ndarray) -> np.ndarray:
        """Minimum signed distance of each link (shape (n_links,))."""
        d = self.hull_distances(q).distance_m
        return np.array([d[self._hull_links == li].min() for li in range(len(self.robot.link_names))])

    def point_distance(self, p_world: np.ndarray, obstacle: int | None = None) -> PairDistance:
        """Signed distance from a point to the nearest obstacle (or to ``obstacle``)."""
        p = np.asarray(p_world, dtype=float)
        self._point.setTransform(fcl.Transform(np.eye(3), p))
        if obstacle is None:
            bounds = self._lower_bounds(p[None], _POINT_RADIUS_M)[0]
            candidates = [int(m) for m in np.argsort(bounds, kind="stable")]
        else:
            bounds, candidates = None, [obstacle]
        best: tuple[float, np.ndarray, int] | None = None
        for m in candidates:
            if best is not None and bounds is not None and bounds[m] >= best[0]:
                break
            d, _, pb = _query(self._point, self._obstacle_objects[m], self._request)
            if best is None or d < best[0]:
                best = (d, pb, m)
        assert best is not None
        d, pb, m = best
        d += _POINT_RADIUS_M
        return PairDistance(d, p, pb, _normal(p, pb, d, p - self._obstacle_centres[m]))
