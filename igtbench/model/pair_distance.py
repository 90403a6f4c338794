"""The signed distance of one pair of convex hulls with python-fcl, certified.

Distances are signed: negative (penetration depth) when two hulls intersect. Normals are unit
vectors from the second body's witness point toward the first's.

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

from igtbench.model import distance_kernels
from igtbench.model.geometry import HullMesh, convex_hull

EPS_NORMAL = 1e-9
POINT_RADIUS_M = 1e-6  # a point is queried as a tiny sphere; its radius is added back


def _fcl_convex(mesh: HullMesh) -> fcl.Convex:
    return fcl.Convex(mesh.vertices, len(mesh.triangles), mesh.fcl_faces())


def fcl_request() -> fcl.DistanceRequest:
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


def normal_between(point_a: np.ndarray, point_b: np.ndarray, distance_m: float, fallback: np.ndarray) -> np.ndarray:
    """Unit normal from b to a: ``(p_a - p_b) / d`` (also right when d < 0), else ``fallback``."""
    diff = point_a - point_b
    if abs(distance_m) > EPS_NORMAL and np.linalg.norm(diff) > EPS_NORMAL:
        n = diff / distance_m
        return n / np.linalg.norm(n)
    norm = np.linalg.norm(fallback)
    return fallback / norm if norm > EPS_NORMAL else np.array([0.0, 0.0, 1.0])


def _query(
    obj_a: fcl.CollisionObject, obj_b: fcl.CollisionObject, request: fcl.DistanceRequest
) -> tuple[float, np.ndarray, np.ndarray]:
    result = fcl.DistanceResult()
    d = fcl.distance(obj_a, obj_b, request, result)
    return float(d), np.asarray(result.nearest_points[0], dtype=float), np.asarray(result.nearest_points[1], dtype=float)


CERT_TOL_M = 1e-6  # fcl's GJK tolerance: answers within it of the certified bound are accepted
_PLAIN_REQUEST = fcl.DistanceRequest(enable_nearest_points=True)


def tiny_octahedron(radius: float) -> HullMesh:
    """An octahedron with vertices at ``radius`` on the axes, outward-wound (inside the point's sphere)."""
    v = radius * np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float)
    tri = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])
    return HullMesh(v, tri)


def bvh_model(mesh: HullMesh) -> fcl.BVHModel:
    model = fcl.BVHModel()
    model.beginModel(len(mesh.vertices), len(mesh.triangles))
    model.addSubModel(mesh.vertices, mesh.triangles)
    model.endModel()
    return model


@dataclass
class Body:
    """A hull as fcl objects (GJK convex, and a triangle mesh for the exact fallback) and its pose."""

    convex: fcl.CollisionObject
    mesh: HullMesh  # vertices in the body's own frame
    rot: np.ndarray
    trans: np.ndarray
    bvh: fcl.CollisionObject | None = None

    @classmethod
    def of(cls, mesh: HullMesh) -> Body:
        return cls(fcl.CollisionObject(_fcl_convex(mesh), fcl.Transform()), mesh, np.eye(3), np.zeros(3))

    def place(self, tf: fcl.Transform, rot: np.ndarray, trans: np.ndarray) -> None:
        self.convex.setTransform(tf)
        self.rot, self.trans = rot, trans

    def support_min(self, n: np.ndarray) -> float:
        """min over the body of n . x (world coordinates)."""
        return float((self.mesh.vertices @ (self.rot.T @ n)).min() + n @ self.trans)

    def exact_object(self) -> fcl.CollisionObject:
        if self.bvh is None:
            self.bvh = fcl.CollisionObject(bvh_model(self.mesh), fcl.Transform())
        self.bvh.setTransform(fcl.Transform(self.rot, self.trans))
        return self.bvh


def _certified(d: float, pa: np.ndarray, pb: np.ndarray, a: Body, b: Body) -> bool:
    """Is a positive answer exact? The slab normal to p_a - p_b must separate a and b by d."""
    if distance_kernels.enabled():  # the same sums, compiled (igtbench.model.distance_kernels)
        gap = distance_kernels.compiled().slab_gap(a.mesh.vertices, a.rot, a.trans, b.mesh.vertices, b.rot, b.trans,
                                                   pa, pb, d)
    else:
        n = (pa - pb) / d
        gap = a.support_min(n) + b.support_min(-n)
    return gap >= d - CERT_TOL_M


def robust_query(a: Body, b: Body, request: fcl.DistanceRequest) -> tuple[float, np.ndarray, np.ndarray]:
    """fcl's signed distance between two placed bodies, certified when positive (module doc)."""
    d, pa, pb = _query(a.convex, b.convex, request)
    if d <= CERT_TOL_M:
        if d > -CERT_TOL_M:  # touching, or a penetration GJK reported as touching: ask again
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
    d, pa, pb = robust_query(Body.of(mesh_a), Body.of(mesh_b), fcl_request())
    return PairDistance(d, pa, pb, normal_between(pa, pb, d, mesh_a.centre - mesh_b.centre))
