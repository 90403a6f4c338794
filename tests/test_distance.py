"""Signed distances between convex hulls (python-fcl) against analytic answers and an exact oracle.

The oracle below does not use fcl: for two *disjoint* convex polytopes the distance is attained
by a vertex-face or an edge-edge feature pair, so it enumerates all of them with exact
closest-point routines (point-triangle, segment-segment) on the scipy ConvexHull triangles.
Whether two hulls intersect is decided by a linear program on their half-space forms, and the
penetration depth of an intersecting pair is the distance from the origin to the boundary of the
Minkowski difference A - B (the convex hull of all vertex differences).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, seed, settings
from hypothesis import strategies as st
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

from igtbench import PairDistance, distance_between
from igtbench.model.distance import DistanceModel
from igtbench.model.geometry import rpy_matrix
from igtbench.model.robot import Robot
from igtbench.model.scenario import Scenario
from igtbench.model.specs import TABLE_ROBOT, TABLE_SCENARIO, ScenarioSpec
from igtbench.model.world import load_world

TOL = 1e-6  # required agreement with the oracle (m)
TIGHT = 1e-9  # internal consistency of one fcl answer (m)

# --------------------------------------------------------------------------- exact oracle


def _closest_on_segments(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Closest points on segments [a, b] to points p (all broadcastable (..., 3))."""
    ab = b - a
    t = np.einsum("...i,...i->...", p - a, ab) / np.einsum("...i,...i->...", ab, ab)
    return a + np.clip(t, 0.0, 1.0)[..., None] * ab


def point_triangle_closest(points: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Closest points (n, m, 3) on m triangles tri (m, 3, 3) to n points (n, 3)."""
    p = points[:, None, :]
    a, b, c = tri[None, :, 0], tri[None, :, 1], tri[None, :, 2]
    normal = np.cross(b - a, c - a)
    normal = normal / np.linalg.norm(normal, axis=-1, keepdims=True)
    proj = p - np.einsum("...i,...i->...", p - a, normal)[..., None] * normal
    inside = np.ones(proj.shape[:-1], dtype=bool)
    for u, v in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("...i,...i->...", np.cross(v - u, proj - u), normal) >= 0.0
    on_edges = np.stack([_closest_on_segments(p, u, v) for u, v in ((a, b), (b, c), (c, a))])  # (3, n, m, 3)
    d_edges = np.linalg.norm(on_edges - p[None], axis=-1)
    best_edge = np.take_along_axis(on_edges, d_edges.argmin(axis=0)[None, ..., None], axis=0)[0]
    return np.where(inside[..., None], proj, best_edge)


def segment_segment_closest(p1, q1, p2, q2) -> tuple[np.ndarray, np.ndarray]:
    """Closest points between segment sets [p1, q1] (k) and [p2, q2] (l), each (k, l, 3).

    Ericson, Real-Time Collision Detection, 5.1.9, vectorised; segments have non-zero length.
    """
    p1, q1 = p1[:, None, :], q1[:, None, :]
    p2, q2 = p2[None, :, :], q2[None, :, :]
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    dot = lambda x, y: np.einsum("...i,...i->...", x, y)  # noqa: E731
    a, e, f, c, b = dot(d1, d1), dot(d2, d2), dot(d2, r), dot(d1, r), dot(d1, d2)
    a, e, f, c, b = np.broadcast_arrays(a, e, f, c, b)
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > 1e-14 * a * e, np.clip((b * f - c * e) / denom, 0.0, 1.0), 0.0)
    t = (b * s + f) / e
    s = np.where(t < 0.0, np.clip(-c / a, 0.0, 1.0), np.where(t > 1.0, np.clip((b - c) / a, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    return p1 + s[..., None] * d1, p2 + t[..., None] * d2


def hull_features(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertices, triangles (m, 3, 3) and edges (k, 2, 3) of the convex hull of points."""
    hull = ConvexHull(points)
    pts = hull.points
    edges = {tuple(sorted((t[i], t[(i + 1) % 3]))) for t in hull.simplices for i in range(3)}
    return pts[hull.vertices], pts[hull.simplices], pts[np.array(sorted(edges))]


def oracle_separated(a: np.ndarray, b: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Exact distance and witness points of two disjoint convex hulls (not for intersecting ones)."""
    va, ta, ea = hull_features(a)
    vb, tb, eb = hull_features(b)
    cand_a, cand_b = [], []
    x = point_triangle_closest(va, tb)  # vertex of a, face of b
    cand_a.append(np.broadcast_to(va[:, None], x.shape).reshape(-1, 3))
    cand_b.append(x.reshape(-1, 3))
    y = point_triangle_closest(vb, ta)  # vertex of b, face of a
    cand_a.append(y.reshape(-1, 3))
    cand_b.append(np.broadcast_to(vb[:, None], y.shape).reshape(-1, 3))
    sa, sb = segment_segment_closest(ea[:, 0], ea[:, 1], eb[:, 0], eb[:, 1])
    cand_a.append(sa.reshape(-1, 3))
    cand_b.append(sb.reshape(-1, 3))
    pa, pb = np.vstack(cand_a), np.vstack(cand_b)
    d = np.linalg.norm(pa - pb, axis=1)
    i = int(d.argmin())
    return float(d[i]), pa[i], pb[i]


def lp_overlap(a: np.ndarray, b: np.ndarray) -> float:
    """max over x of min(slack of x in every face plane of a and b): > 0 iff the interiors meet."""
    eq = np.vstack([ConvexHull(a).equations, ConvexHull(b).equations])  # n.x + off <= 0, |n| = 1
    a_ub = np.column_stack([eq[:, :3], np.ones(len(eq))])
    res = linprog([0.0, 0.0, 0.0, -1.0], A_ub=a_ub, b_ub=-eq[:, 3], bounds=[(None, None)] * 3 + [(None, 10.0)])
    assert res.status == 0, res.message
    return float(res.x[3])


def oracle_penetration_depth(a: np.ndarray, b: np.ndarray) -> float:
    """Penetration depth of intersecting hulls: origin to the boundary of A - B."""
    mink = (a[:, None, :] - b[None, :, :]).reshape(-1, 3)
    offsets = ConvexHull(mink).equations[:, 3]  # origin inside: all offsets < 0
    assert offsets.max() < 0.0
    return float(-offsets.max())


def oracle_signed(a: np.ndarray, b: np.ndarray) -> float:
    if lp_overlap(a, b) < 0.0:
        return oracle_separated(a, b)[0]
    return -oracle_penetration_depth(a, b)


def distance_to_surface(p: np.ndarray, points: np.ndarray) -> float:
    """Distance from p to the boundary surface of the convex hull of points."""
    _, tri, _ = hull_features(points)
    return float(np.linalg.norm(point_triangle_closest(p[None], tri)[0] - p, axis=1).min())


# --------------------------------------------------------------------------- helpers


def box(size, centre=(0.0, 0.0, 0.0)) -> np.ndarray:
    half = 0.5 * np.asarray(size, dtype=float)
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    return signs * half + np.asarray(centre, dtype=float)


def aabb_signed_distance(size_a, centre_a, size_b, centre_b) -> float:
    lo_a, hi_a = np.subtract(centre_a, np.multiply(size_a, 0.5)), np.add(centre_a, np.multiply(size_a, 0.5))
    lo_b, hi_b = np.subtract(centre_b, np.multiply(size_b, 0.5)), np.add(centre_b, np.multiply(size_b, 0.5))
    gap = np.maximum(lo_a - hi_b, lo_b - hi_a)
    if np.any(gap > 0.0):
        return float(np.linalg.norm(np.clip(gap, 0.0, None)))
    return -float(np.min(np.minimum(hi_a - lo_b, hi_b - lo_a)))


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def random_hull(rng: np.random.Generator) -> np.ndarray:
    while True:
        n = int(rng.integers(4, 13))
        pts = rng.uniform(-1.0, 1.0, size=(n, 3)) * rng.uniform(0.05, 1.5, size=3) @ random_rotation(rng).T
        sv = np.linalg.svd(pts - pts.mean(axis=0), compute_uv=False)
        if sv[2] > 0.05 * sv[0]:
            return pts + rng.uniform(-1.5, 1.5, size=3)


def slab_gap(a: np.ndarray, b: np.ndarray, n: np.ndarray) -> float:
    """Signed gap between a and b along the unit direction n (b toward a).

    For every n it is at most the signed distance, and the signed distance is its maximum over n
    (separating axes when apart, the least translation when intersecting): a normal whose gap
    equals the reported distance proves the distance is not overestimated.
    """
    return float(np.min(a @ n) - np.max(b @ n))


def check_consistent(pair: PairDistance, a: np.ndarray, b: np.ndarray) -> None:
    """Witness points on the hull surfaces, |p_a - p_b| = |d|, normal = (p_a - p_b) / d, unit,
    and the normal certifies the distance (slab gap along it = d)."""
    assert distance_to_surface(pair.point_a, a) < TIGHT
    assert distance_to_surface(pair.point_b, b) < TIGHT
    assert abs(np.linalg.norm(pair.point_a - pair.point_b) - abs(pair.distance_m)) < TIGHT
    assert abs(np.linalg.norm(pair.normal) - 1.0) < 1e-12
    np.testing.assert_allclose(pair.point_a - pair.point_b, pair.distance_m * pair.normal, atol=TIGHT)
    assert slab_gap(a, b, pair.normal) > pair.distance_m - TOL


def assert_same_direction(got: np.ndarray, expected: np.ndarray, distance: float) -> None:
    """Normals of two answers, each within TOL of the distance: the angle between two directions
    whose slab gaps are both within TOL of the optimum is at most about 2 sqrt(2 TOL / |d|)."""
    angle = np.arccos(np.clip(np.dot(got, expected), -1.0, 1.0))
    assert angle < max(1e-6, 2.0 * np.sqrt(2.0 * TOL / abs(distance))), (got, expected, distance)


# --------------------------------------------------------------------------- the oracle itself


def test_oracle_on_analytic_boxes():
    rng = np.random.default_rng(10)
    n_sep = n_int = 0
    for _ in range(200):
        sa, sb = rng.uniform(0.1, 1.5, 3), rng.uniform(0.1, 1.5, 3)
        ca, cb = rng.uniform(-1.2, 1.2, 3), np.zeros(3)
        expected = aabb_signed_distance(sa, ca, sb, cb)
        if abs(expected) < 1e-6:
            continue
        if expected > 0:
            n_sep += 1
            assert lp_overlap(box(sa, ca), box(sb, cb)) < 0.0
            d, pa, pb = oracle_separated(box(sa, ca), box(sb, cb))
            assert abs(d - expected) < 1e-12
            assert abs(np.linalg.norm(pa - pb) - d) < 1e-12
        else:
            n_int += 1
            assert lp_overlap(box(sa, ca), box(sb, cb)) > 0.0
            assert abs(oracle_penetration_depth(box(sa, ca), box(sb, cb)) + expected) < 1e-12
    assert n_sep > 50 and n_int > 20


# --------------------------------------------------------------------------- analytic box-box

UNIT = (1.0, 1.0, 1.0)
S2, S3 = np.sqrt(2.0), np.sqrt(3.0)

BOX_CASES = [
    # id, size_a, centre_a, size_b, centre_b, distance, normal (b toward a)
    ("axis_x", UNIT, (2.0, 0.0, 0.0), UNIT, (0, 0, 0), 1.0, (1, 0, 0)),
    ("axis_z_unequal", (0.4, 0.6, 0.2), (0.05, -0.1, 1.0), (2.0, 2.0, 0.5), (0.1, -0.2, 0.0), 0.65, (0, 0, 1)),
    ("axis_minus_y", (0.3, 0.2, 0.5), (0.1, -1.4, 0.05), (1.0, 1.2, 0.8), (0, 0, 0), 0.7, (0, -1, 0)),
    ("edge_edge", UNIT, (2.0, 2.0, 0.0), UNIT, (0, 0, 0), S2, (1 / S2, 1 / S2, 0)),
    ("edge_edge_3_4_5", (0.2, 0.2, 0.6), (0.3 + 0.3 + 0.1, -(0.3 + 0.4 + 0.1), 0.1), (0.6, 0.6, 1.0), (0, 0, 0), 0.5,
     (0.6, -0.8, 0.0)),
    ("corner_corner", UNIT, (2.0, 2.0, 2.0), UNIT, (0, 0, 0), S3, (1 / S3, 1 / S3, 1 / S3)),
    ("corner_corner_unequal", (0.2, 0.4, 0.6), (-0.8, 0.8, -1.3), UNIT, (0, 0, 0), np.sqrt(0.04 + 0.01 + 0.25),
     np.array([-0.2, 0.1, -0.5]) / np.sqrt(0.3)),
    ("overlap_x", UNIT, (0.8, 0.0, 0.0), UNIT, (0, 0, 0), -0.2, (1, 0, 0)),
    ("overlap_xy", UNIT, (0.3, 0.1, 0.0), UNIT, (0, 0, 0), -0.7, (1, 0, 0)),
    ("overlap_z_thin", UNIT, (0.0, 0.0, 0.9), (2.0, 2.0, 1.0), (0, 0, 0), -0.1, (0, 0, 1)),
    ("overlap_minus_y", UNIT, (0.05, -0.75, 0.1), UNIT, (0, 0, 0), -0.25, (0, -1, 0)),
]


@pytest.mark.parametrize("size_a, centre_a, size_b, centre_b, expected, normal",
                         [c[1:] for c in BOX_CASES], ids=[c[0] for c in BOX_CASES])
def test_box_box_analytic(size_a, centre_a, size_b, centre_b, expected, normal):
    assert abs(aabb_signed_distance(size_a, centre_a, size_b, centre_b) - expected) < 1e-12  # my arithmetic
    a, b = box(size_a, centre_a), box(size_b, centre_b)
    pair = distance_between(a, b)
    assert abs(pair.distance_m - expected) < TOL
    assert pair.collision == (expected < 0)
    np.testing.assert_allclose(pair.normal, normal, atol=1e-9)
    check_consistent(pair, a, b)


# Raw python-fcl 0.7 (libccd GJK) gets these wrong: separated axis-aligned boxes whose closest
# features are two parallel edges come out as a vertex-vertex distance. igtbench certifies every
# positive answer and recomputes the ones that fail (igtbench/model/distance.py), so they must be exact.
FCL_GJK_TIE_CASES = [
    ("edge_edge_parallel_y", (0.5, 0.5, 0.5), (-2.0, 0.0, 2.0), (2.8, 0.06, 0.3), (0, 0, 0)),
    ("edge_edge_parallel_z", (0.5, 0.2, 0.5), (1.0, 1.0, 0.0), (0.06, 0.3, 0.3), (0, 0, 0)),
]


@pytest.mark.parametrize("size_a, centre_a, size_b, centre_b", [c[1:] for c in FCL_GJK_TIE_CASES],
                         ids=[c[0] for c in FCL_GJK_TIE_CASES])
def test_box_box_parallel_edges_certified(size_a, centre_a, size_b, centre_b):
    expected = aabb_signed_distance(size_a, centre_a, size_b, centre_b)
    assert abs(distance_between(box(size_a, centre_a), box(size_b, centre_b)).distance_m - expected) < TOL


def test_axis_aligned_box_grid_certified():
    """Every axis-aligned box pair on a coarse grid; about 1 % of the separated ones are wrong."""
    rng = np.random.default_rng(11)
    wrong = 0
    for _ in range(600):
        sa = rng.choice([0.2, 0.5, 1.0, 1.5], 3)
        sb = rng.choice([0.06, 0.3, 0.5, 2.8], 3)
        ca = rng.choice([-2.0, -1.0, -0.5, 0.0, 0.25, 0.5, 1.0, 2.0], 3)
        expected = aabb_signed_distance(sa, ca, sb, (0, 0, 0))
        if abs(expected) > 1e-9:
            wrong += abs(distance_between(box(sa, ca), box(sb)).distance_m - expected) > TOL
    assert wrong == 0, f"{wrong} of 600 axis-aligned box pairs wrong"


# --------------------------------------------------------------------------- point-box


@pytest.fixture(scope="module")
def robot() -> Robot:
    return Robot.from_file()


BOX_SIZE, BOX_CENTRE = (1.0, 0.6, 0.4), (0.2, -0.1, 0.3)


@pytest.fixture(scope="module")
def box_model(robot) -> DistanceModel:
    spec = ScenarioSpec(
        name="boxes",
        obstacles=[
            {"name": "block", "box": {"size": BOX_SIZE}, "position": BOX_CENTRE},
            {"name": "far", "box": {"size": (0.2, 0.2, 0.2)}, "position": (5.0, 5.0, 5.0)},
        ],
        start_q=[0.0, 0.0, 0.0],
    )
    return DistanceModel(robot, Scenario.from_spec(spec))


def point_box_signed(p: np.ndarray, size=BOX_SIZE, centre=BOX_CENTRE) -> float:
    rel = np.abs(np.asarray(p) - centre) - 0.5 * np.asarray(size)
    if np.any(rel > 0.0):
        return float(np.linalg.norm(np.clip(rel, 0.0, None)))
    return float(rel.max())


POINT_CASES = [
    # id, point, expected distance, expected normal
    ("face_x", (1.0, 0.05, 0.37), 0.3, (1, 0, 0)),
    ("face_minus_z", (0.31, -0.27, -0.45), 0.55, (0, 0, -1)),
    ("edge", (0.7 + 0.3, 0.2 + 0.4, 0.25), 0.5, (0.6, 0.8, 0)),
    ("corner", (-0.3 - 0.2, -0.4 - 0.1, 0.5 + 0.2), 0.3, np.array([-2, -1, 2]) / 3.0),
    ("inside_near_top", (0.1, 0.0, 0.45), -0.05, (0, 0, 1)),
    ("inside_near_minus_x", (-0.24, -0.13, 0.32), -0.06, (-1, 0, 0)),
]


@pytest.mark.parametrize("p, expected, normal", [c[1:] for c in POINT_CASES], ids=[c[0] for c in POINT_CASES])
def test_point_box_analytic(box_model, p, expected, normal):
    p = np.asarray(p, dtype=float)
    assert abs(point_box_signed(p) - expected) < 1e-12  # my arithmetic
    res = box_model.point_distance(p)
    assert abs(res.distance_m - expected) < TOL
    np.testing.assert_array_equal(res.point_a, p)
    assert distance_to_surface(res.point_b, box(BOX_SIZE, BOX_CENTRE)) < TOL
    np.testing.assert_allclose(res.normal, normal, atol=1e-4)  # the witness is only 1e-6 accurate
    # only the named obstacle
    far = box_model.point_distance(p, obstacle=1)
    assert abs(far.distance_m - point_box_signed(p, (0.2, 0.2, 0.2), (5.0, 5.0, 5.0))) < TOL
    assert abs(box_model.point_distance(p, obstacle=0).distance_m - res.distance_m) < 1e-15


def test_point_box_random(box_model):
    """fcl queries a point as a 1e-6 m sphere; its GJK tolerance is about 1e-6 m (not exact)."""
    rng = np.random.default_rng(12)
    lo, hi = np.subtract(BOX_CENTRE, 0.5 * np.array(BOX_SIZE)), np.add(BOX_CENTRE, 0.5 * np.array(BOX_SIZE))
    errors = []
    for p in rng.uniform(lo - 0.6, hi + 0.6, size=(300, 3)):
        errors.append(abs(box_model.point_distance(p).distance_m - point_box_signed(p)))
    assert max(errors) < TOL


def test_point_box_on_mid_planes_certified():
    world = load_world(TABLE_ROBOT, TABLE_SCENARIO)
    # 0.2 m beyond the end of the table top, level with its middle: the nearest point is on the end face.
    res = world.distances.point_distance(np.array([0.9, 0.0, -0.23]))
    assert abs(res.distance_m - 0.2) < TOL


# --------------------------------------------------------------------------- random hulls vs the oracle


def test_random_hull_pairs_agree_with_oracle():
    """Seeded: at least 250 separated pairs agree within 1e-6 m, and 100 intersecting pairs."""
    rng = np.random.default_rng(20)
    n_sep = n_int = 0
    worst_sep = worst_int = 0.0
    while n_sep < 250 or n_int < 100:
        a, b = random_hull(rng), random_hull(rng)
        overlap = lp_overlap(a, b)
        if abs(overlap) < 1e-9:
            continue
        pair = distance_between(a, b)
        check_consistent(pair, a, b)
        if overlap < 0.0:
            if n_sep >= 250:
                continue
            n_sep += 1
            d, _, _ = oracle_separated(a, b)
            assert pair.distance_m > 0.0
            worst_sep = max(worst_sep, abs(pair.distance_m - d))
        else:
            if n_int >= 100:
                continue
            n_int += 1
            assert pair.distance_m < 0.0
            worst_int = max(worst_int, abs(pair.distance_m + oracle_penetration_depth(a, b)))
    assert worst_sep < TOL, worst_sep
    assert worst_int < TOL, worst_int


@st.composite
def hulls(draw) -> np.ndarray:
    """A random hull: 4-12 points, random anisotropic scale, orientation and position.

    The points come from a generator seeded by hypothesis, so they are in general position.
    Hypothesis's own simple floats (0, +-1, ...) make exactly coincident vertices, coplanar faces
    and mirror-symmetric pairs, on which raw python-fcl is wrong; those cases have their own
    regression tests (*_certified, *_asked_again, *_known_fcl_bug) below.
    """
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    n = draw(st.integers(4, 12))
    scale = np.array(draw(st.tuples(*[st.floats(0.05, 1.5)] * 3)))
    centre = np.array(draw(st.tuples(*[st.floats(-1.5, 1.5)] * 3)))
    pts = rng.uniform(-1.0, 1.0, size=(n, 3)) * scale @ random_rotation(rng).T
    sv = np.linalg.svd(pts - pts.mean(axis=0), compute_uv=False)
    assume(sv[2] > 0.05 * sv[0])
    return pts + centre


@st.composite
def rigid_motions(draw) -> tuple[np.ndarray, np.ndarray]:
    rpy = draw(st.tuples(*[st.floats(-np.pi, np.pi)] * 3))
    t = np.array(draw(st.tuples(*[st.floats(-3.0, 3.0)] * 3)))
    return rpy_matrix(rpy), t


def assume_not_touching(a: np.ndarray, b: np.ndarray) -> float:
    """Skip touching pairs (sign undefined) and pairs sharing a vertex (hypothesis likes to draw
    the same hull twice; raw fcl gets those wrong, see test_missed_intersection_asked_again).
    Both have probability zero for continuous random hulls. Returns the LP overlap."""
    assume(np.linalg.norm(a[:, None, :] - b[None, :, :], axis=-1).min() > 1e-9)
    overlap = lp_overlap(a, b)
    assume(abs(overlap) > 1e-9)
    return overlap


def unique_penetration_normal(a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    """The separating direction of an intersecting pair (b toward a), or None if not unique.

    The nearest facet of A - B to the origin, with outward normal u, is where A - B leaves the
    origin fastest: moving a by -depth * u separates the pair, so the normal is -u.
    """
    eq = ConvexHull((a[:, None, :] - b[None, :, :]).reshape(-1, 3)).equations
    near = eq[eq[:, 3] > eq[:, 3].max() - 1e-7, :3]
    if np.abs(near - near[0]).max() > 1e-9:
        return None
    return -near[0]


def normals_must_agree(a: np.ndarray, b: np.ndarray, separated: bool) -> bool:
    # A separated pair's normal is unique (the minimum-norm point of A - B is); an intersecting
    # pair's may not be. Witness points need not be unique either (parallel features), so they
    # are only checked to lie on the hulls.
    return separated or unique_penetration_normal(a, b) is not None


# Fixed seeds (and no example database), so every run tests the same examples.
HYP = settings(max_examples=200, deadline=None, database=None,
               suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


@seed(101)
@HYP
@given(hulls(), hulls())
def test_property_separated_pairs_match_oracle(a, b):
    assume(lp_overlap(a, b) < -1e-9)
    pair = distance_between(a, b)
    d, _, _ = oracle_separated(a, b)
    assert abs(pair.distance_m - d) < TOL
    check_consistent(pair, a, b)


@seed(102)
@HYP
@given(hulls(), hulls())
def test_property_sign_matches_lp(a, b):
    overlap = assume_not_touching(a, b)
    pair = distance_between(a, b)
    assert (pair.distance_m > 0.0) == (overlap < 0.0)
    assert pair.collision == (overlap > 0.0)
    if overlap > 0.0:
        assert abs(pair.distance_m + oracle_penetration_depth(a, b)) < TOL
        check_consistent(pair, a, b)
        normal = unique_penetration_normal(a, b)
        if normal is not None:
            assert_same_direction(pair.normal, normal, pair.distance_m)


@seed(103)
@HYP
@given(hulls(), hulls())
def test_property_symmetry(a, b):
    overlap = assume_not_touching(a, b)
    ab, ba = distance_between(a, b), distance_between(b, a)
    assert abs(ab.distance_m - ba.distance_m) < TOL
    check_consistent(ab, a, b)
    check_consistent(ba, b, a)
    if normals_must_agree(a, b, overlap < 0.0):
        assert_same_direction(ba.normal, -ab.normal, ab.distance_m)


@seed(104)
@HYP
@given(hulls(), hulls(), rigid_motions())
def test_property_rigid_motion_invariance(a, b, motion):
    overlap = assume_not_touching(a, b)
    rot, t = motion
    a2, b2 = a @ rot.T + t, b @ rot.T + t
    before, after = distance_between(a, b), distance_between(a2, b2)
    assert abs(after.distance_m - before.distance_m) < TOL
    check_consistent(after, a2, b2)
    if normals_must_agree(a, b, overlap < 0.0):
        assert_same_direction(after.normal, rot @ before.normal, before.distance_m)


# Degenerate inputs on which python-fcl 0.7 gives wrong signed distances, found by the property
# tests above while they still drew hypothesis's own floats. Their preconditions are checked by a
# normal test, so the strict xfails can only fail for the reason they name.
TET = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
HYPOTHESIS_HULL = np.array([
    [-0.22398848, 0.57863894, 0.01511982], [0.28635828, 0.35131771, -0.01857457],
    [0.21235089, 0.42347891, 0.04390562], [0.2763384, 0.39325709, 0.13721409],
    [-0.39997079, 0.73104409, -0.08369231], [0.31980249, 0.32752705, 0.03935705],
])
_RY = rpy_matrix((0.0, 1.2, 0.0))
MISSED_INTERSECTIONS = [
    # id, a, b, penetration depth (oracle)
    ("one_shared_vertex",  # both have the vertex (-1, 1, 1)
     np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, -1.0], [-1.0, 1.0, 1.0]]),
     np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [-1.0, 1.0, 1.0]]), 0.30151134457776363),
    ("identical_hulls", HYPOTHESIS_HULL, HYPOTHESIS_HULL.copy(), 0.053283588889725876),  # ~14 % of random hulls
    ("coplanar_faces_rotated",  # both have a face in the plane x = 0, then turned about y
     np.array([[0.0, 1.0, -1.0], [0.0, 1.0, 1.0], [0.0, 3.0, -1.0], [-2.0, 1.0, -1.0]]) @ _RY.T,
     np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 2.0], [0.0, 2.0, 0.0], [-2.0, 0.0, 0.0]]) @ _RY.T, 1.0 / np.sqrt(2.0)),
]


@pytest.mark.parametrize("a, b, depth", [c[1:] for c in MISSED_INTERSECTIONS], ids=[c[0] for c in MISSED_INTERSECTIONS])
def test_degenerate_cases_are_well_posed(a, b, depth):
    assert lp_overlap(a, b) > 0.01  # a clear intersection
    assert abs(oracle_penetration_depth(a, b) - depth) < 1e-12
    assert abs(lp_overlap(TET * [-1.0, 1.0, 1.0], TET)) < 1e-12  # the face-touching pair below touches


_IDENTICAL_XFAIL = pytest.mark.xfail(
    strict=True, raises=AssertionError,
    reason="python-fcl/libccd reports identical hulls as touching (-0.0) in both argument orders; "
           "no robot hull coincides with an obstacle, so this is left alone")


@pytest.mark.parametrize("a, b, depth", [
    pytest.param(*c[1:], id=c[0], marks=[_IDENTICAL_XFAIL] if c[0] == "identical_hulls" else [])
    for c in MISSED_INTERSECTIONS])
def test_missed_intersection_asked_again(a, b, depth):
    pair = distance_between(a, b)
    assert pair.collision
    assert abs(pair.distance_m + depth) < TOL


@pytest.mark.xfail(strict=True, raises=AssertionError,
                   reason="python-fcl/libccd EPA: two tetrahedra touching face to face reported 1 m deep")
def test_face_touching_known_fcl_bug():
    assert abs(distance_between(TET * [-1.0, 1.0, 1.0], TET).distance_m) < TOL


# A pair in general position (found by test_property_symmetry with another seed) on which fcl's
# GJK stops 0.15 mm short when the hulls are passed in the order (b, a). Such misses are rare:
# about 1 in 4000 hypothesis examples, none in 6000 seeded random pairs.
GENERIC_A = np.array([
    [0.84665866, -1.11208081, -0.57710647], [0.87401846, -1.16603714, -0.50615635],
    [0.80537268, -1.13067489, -0.54543729], [0.8462568, -1.02905393, -0.5719771],
    [0.9109323, -1.07596586, -0.54985786],
])
GENERIC_B = np.array([
    [-0.93197954, -0.18412531, -0.94988292], [-1.56485838, -0.16508187, -1.32176609],
    [-1.32139776, -0.56122117, 0.93225592], [-1.37943014, -0.46230358, -1.57298896],
    [-0.74096958, -0.06423134, -0.63478615], [-0.94062644, -1.36877434, -1.6039519],
    [-1.86006088, 0.24338545, 0.11845244], [-2.60724472, 0.09675746, -1.50514348],
    [-1.53711817, -0.12089507, -0.80733903], [-1.03216761, 0.59145831, -0.78745239],
    [-1.19785645, -0.06968423, -0.35397749],
])
GENERIC_DISTANCE = 1.7786382325689518  # oracle: edge of a to edge of b


def test_generic_pair_is_well_posed():
    assert lp_overlap(GENERIC_A, GENERIC_B) < -0.1
    assert abs(oracle_separated(GENERIC_A, GENERIC_B)[0] - GENERIC_DISTANCE) < 1e-12
    assert abs(distance_between(GENERIC_A, GENERIC_B).distance_m - GENERIC_DISTANCE) < TOL  # this order is right


def test_generic_pair_swapped_certified():
    assert abs(distance_between(GENERIC_B, GENERIC_A).distance_m - GENERIC_DISTANCE) < TOL  # 1.5e-4 m off


# --------------------------------------------------------------------------- the whole robot


@pytest.fixture(scope="module")
def world():
    return load_world(TABLE_ROBOT, TABLE_SCENARIO)


def test_hull_distances_equal_pairwise_queries_at_start(world):
    robot, scen, dm = world.robot, world.scenario, world.distances
    q = scen.start_q
    hd = dm.hull_distances(q)
    assert hd.distance_m.shape == (len(robot.hulls),)
    for h in range(len(robot.hulls)):
        verts = robot.hull_world_vertices(q, h)
        pairs = [distance_between(verts, m.vertices) for m in scen.meshes]
        best = int(np.argmin([p.distance_m for p in pairs]))
        assert abs(hd.distance_m[h] - pairs[best].distance_m) < 1e-12
        assert hd.obstacle_index[h] == best
        np.testing.assert_allclose(hd.robot_point[h], pairs[best].point_a, atol=1e-12)
        np.testing.assert_allclose(hd.obstacle_point[h], pairs[best].point_b, atol=1e-12)
        np.testing.assert_allclose(hd.normal[h], pairs[best].normal, atol=1e-12)
    assert dm.min_distance(q) == hd.min_distance_m
    per_link = dm.link_distances(q)[0].distance_m
    for li in range(len(robot.link_names)):
        assert per_link[li] == hd.distance_m[robot.hull_links == li].min()
        assert robot.hull_links[hd.link_argmin(robot.hull_links, len(robot.link_names))[li]] == li
    # the detector face is 0.585 m above the table top (surface 0.20 m below the isocenter)
    det = [h.name for h in robot.hulls].index("detector/housing")
    assert abs(hd.distance_m[det] - 0.585) < TOL


def test_clinical_scene_detector_over_the_torso():
    """The default scene at its start pose: the detector face at SID 0.985 m is 0.175 m above the
    isocenter; the torso's top is a ridge of its circumscribed 16-gon (vertical semi-axis 0.11 m,
    centred 0.09 m below the isocenter), at -0.09 + 0.11 / cos(pi / 16): 0.153 m below the face.
    The closest pair of the scene is the C-arc's segment arc_03 and the table's end (0.150 m): the
    start lies outside every margin the experiments try (up to 0.12 m)."""
    world = load_world()
    hd = world.distances.hull_distances(world.scenario.start_q)
    names = [h.name for h in world.robot.hulls]
    det = names.index("detector/housing")
    assert world.scenario.obstacle_names[hd.obstacle_index[det]] == "torso"
    assert abs(hd.distance_m[det] - (0.175 - (-0.09 + 0.11 / np.cos(np.pi / 16)))) < TOL
    assert names[int(np.argmin(hd.distance_m))] == "carc/arc_03"
    assert 0.15 <= hd.min_distance_m < hd.distance_m[det]


def test_paper_scene_table_parallel_under_the_detector():
    """The paper scene: the table top (z = -0.01 + 0.03) 0.155 m below the detector face (z =
    0.175), parallel to it, is the closest obstacle at the start; the whole face is at that
    distance, so its closest point is anywhere on it."""
    from igtbench.defaults import CONFIG_DIR

    world = load_world(None, CONFIG_DIR / "scenario" / "paper.yaml")
    hd = world.distances.hull_distances(world.scenario.start_q)
    det = [h.name for h in world.robot.hulls].index("detector/housing")
    assert world.scenario.obstacle_names[hd.obstacle_index[det]] == "table_top"
    assert abs(hd.distance_m[det] - 0.155) < TOL
    assert hd.min_distance_m == hd.distance_m[det]
    assert abs(hd.normal[det] @ np.array([0.0, 0.0, 1.0]) - 1.0) < 1e-9


def test_hull_distances_match_oracle_at_random_poses(world):
    robot, scen, dm = world.robot, world.scenario, world.distances
    rng = np.random.default_rng(21)
    for q in rng.uniform(robot.limits.q_min, robot.limits.q_max, size=(4, 3)):
        hd = dm.hull_distances(q)
        assert abs(dm.min_distance(q) - hd.min_distance_m) < 1e-12
        for h in range(len(robot.hulls)):
            verts = robot.hull_world_vertices(q, h)
            expected = min(oracle_signed(verts, m.vertices) for m in scen.meshes)
            assert abs(hd.distance_m[h] - expected) < TOL, (q, robot.hulls[h].name)
            np.testing.assert_allclose(hd.robot_point[h], hd.obstacle_point[h] + hd.distance_m[h] * hd.normal[h],
                                       atol=TIGHT)


def test_hull_distances_match_oracle_at_start(world):
    robot, scen, dm = world.robot, world.scenario, world.distances
    q = scen.start_q
    hd = dm.hull_distances(q)
    wrong = []
    for h in range(len(robot.hulls)):
        verts = robot.hull_world_vertices(q, h)
        expected = min(oracle_signed(verts, m.vertices) for m in scen.meshes)
        if abs(hd.distance_m[h] - expected) > TOL:
            wrong.append(f"{robot.hulls[h].name}: fcl {hd.distance_m[h]:.4f} m, exact {expected:.4f} m")
    assert not wrong, "; ".join(wrong)
