"""Convex-hull geometry: primitives expanded to vertices, poses, and hull faces."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from igtbench.model.specs import ArcSegmentSpec, BoxSpec, CylinderSpec, ShapeSpec


def rpy_matrix(rpy: tuple[float, float, float] | np.ndarray) -> np.ndarray:
    """Rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` for roll-pitch-yaw angles in radians."""
    r, p, y = (float(a) for a in rpy)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return rz @ ry @ rx


def box_vertices(spec: BoxSpec) -> np.ndarray:
    half = 0.5 * np.asarray(spec.size, dtype=float)
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
    if spec.chamfer == 0.0:
        return signs * half
    c = spec.chamfer
    cuts = [np.array([0.0, c, c]), np.array([c, 0.0, c]), np.array([c, c, 0.0])]
    return np.vstack([signs * (half - cut) for cut in cuts])


def cylinder_vertices(spec: CylinderSpec) -> np.ndarray:
    # Circumscribed polygon: vertex radius r / cos(pi / n) so that every face touches the circle.
    n = spec.sides
    angles = 2.0 * np.pi * np.arange(n) / n
    rv = spec.radius / np.cos(np.pi / n)
    ry = rv * (spec.radius_y / spec.radius if spec.radius_y is not None else 1.0)  # affine: faces stay tangent
    ring = np.column_stack([rv * np.cos(angles), ry * np.sin(angles)])
    h = 0.5 * spec.length
    return np.vstack([np.column_stack([ring, np.full(n, z)]) for z in (-h, h)])


def arc_segment_vertices(spec: ArcSegmentSpec) -> np.ndarray:
    a0, a1 = np.deg2rad(spec.angle_start_deg), np.deg2rad(spec.angle_end_deg)
    am = 0.5 * (a0 + a1)
    half_span = 0.5 * (a1 - a0)
    # Inner corners, outer corners, and the intersection of the outer tangents at the ends.
    planar = [
        (spec.radius_inner, a0),
        (spec.radius_inner, a1),
        (spec.radius_outer, a0),
        (spec.radius_outer, a1),
        (spec.radius_outer / np.cos(half_span), am),
    ]
    w = 0.5 * spec.width
    return np.array([[r * np.cos(a), y, r * np.sin(a)] for r, a in planar for y in (-w, w)])


def local_vertices(shape: ShapeSpec) -> np.ndarray:
    """Vertices of the shape's primitive in its own frame (before its pose)."""
    if shape.box is not None:
        return box_vertices(shape.box)
    if shape.cylinder is not None:
        return cylinder_vertices(shape.cylinder)
    if shape.arc_segment is not None:
        return arc_segment_vertices(shape.arc_segment)
    assert shape.hull is not None
    return np.asarray(shape.hull.vertices, dtype=float)


def shape_vertices(shape: ShapeSpec) -> np.ndarray:
    """Vertices of the shape after its pose (in the parent frame: link frame or world)."""
    return local_vertices(shape) @ rpy_matrix(shape.rpy).T + np.asarray(shape.position, dtype=float)


@dataclass(frozen=True)
class HullMesh:
    """The convex hull of a point set: its extreme vertices and outward-wound triangles."""

    vertices: np.ndarray  # (n, 3)
    triangles: np.ndarray  # (m, 3) indices into vertices, counter-clockwise seen from outside

    @property
    def centre(self) -> np.ndarray:
        """Mean of the hull's vertices: the centre used for shrinking (Alg. 2)."""
        return self.vertices.mean(axis=0)

    def fcl_faces(self) -> np.ndarray:
        """Faces in python-fcl's flat format ``[3, i, j, k, 3, ...]``."""
        return np.column_stack([np.full(len(self.triangles), 3), self.triangles]).ravel()


def convex_hull(points: np.ndarray) -> HullMesh:
    """Convex hull of ``points`` (n >= 4, not coplanar); keeps only the extreme vertices."""
    pts = np.asarray(points, dtype=float)
    try:
        hull = ConvexHull(pts)
    except QhullError as exc:
        raise ValueError(f"no convex hull ({str(exc).strip().splitlines()[0]})") from None
    keep = np.unique(hull.vertices)
    remap = -np.ones(len(pts), dtype=int)
    remap[keep] = np.arange(len(keep))
    vertices = pts[keep]
    triangles = remap[hull.simplices]
    # Orient every triangle so that its normal agrees with qhull's outward facet normal.
    a, b, c = (vertices[triangles[:, i]] for i in range(3))
    normals = np.cross(b - a, c - a)
    flip = np.einsum("ij,ij->i", normals, hull.equations[:, :3]) < 0.0
    triangles[flip] = triangles[flip][:, ::-1]
    return HullMesh(vertices=vertices, triangles=triangles)
