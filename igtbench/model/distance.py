"""Distances between the robot's convex hulls and the obstacles (Eq. 1), batched.

Every hull becomes one ``fcl.Convex`` built once; a query only moves the robot's objects with
``setTransform``, and many configurations or points go through one call. Each fcl answer that is
about to be used is certified, and recomputed when it fails (:mod:`igtbench.model.pair_distance`).
Normals are unit vectors from the obstacle's witness point toward the robot's.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

import fcl
import numpy as np

from igtbench.model import distance_kernels
from igtbench.model.distance_pass import CompiledPass, QueryFn
from igtbench.model.geometry import HullMesh
from igtbench.model.pair_bounds import (
    PRUNE_MARGIN_M,
    PRUNINGS,
    LinkBoxes,
    Pruning,
    ball_bounds,
)
from igtbench.model.pair_distance import (
    CERT_TOL_M,
    EPS_NORMAL,
    POINT_RADIUS_M,
    Body,
    PairDistance,
    bvh_model,
    fcl_request,
    normal_between,
    robust_query,
    tiny_octahedron,
)
from igtbench.model.query_stats import QueryStats
from igtbench.model.robot import Robot
from igtbench.model.scenario import Scenario


class NonFiniteInput(ValueError):
    """A NaN or infinite pose or point on its way to fcl (which can crash on one, SIGSEGV)."""


def finite(values: np.ndarray, what: str) -> np.ndarray:
    """``values`` if every entry is finite, else :class:`NonFiniteInput`: no NaN or inf reaches
    fcl, whoever computed it (a plug-in's step, a damaged trajectory file)."""
    if not np.isfinite(values).all():
        bad = np.asarray(values).reshape(-1, np.asarray(values).shape[-1] if np.ndim(values) else 1)
        row = bad[~np.isfinite(bad).all(axis=1)][0]
        raise NonFiniteInput(f"a non-finite {what} ({', '.join(f'{v:g}' for v in row)}) cannot be measured")
    return values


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


def _padded(vertex_sets: list[np.ndarray]) -> np.ndarray:
    """Stack vertex sets of different sizes as (n, max, 3), repeating each set's first vertex
    (a repeated vertex changes no support value)."""
    width = max(len(v) for v in vertex_sets)
    return np.stack([np.vstack([v, np.repeat(v[:1], width - len(v), axis=0)]) for v in vertex_sets])


def _world_vertices_t(vertices_t: np.ndarray, rot: np.ndarray, trans: np.ndarray) -> np.ndarray:
    """Hull vertices in world coordinates, coordinate-major (n, 3, V), from their link-frame
    vertices (n, 3, V) and link poses (rot (n, 3, 3), trans (n, 3)); coordinate-major keeps the
    certificate's reductions over vertices on the last axis."""
    return rot @ vertices_t + trans[:, :, None]


_NO_ANSWER = sys.float_info.max  # a DistanceResult's initial distance: fcl only writes a smaller one


def _reset(result: fcl.DistanceResult) -> None:
    """Make a used DistanceResult take the next answer (cheaper than a new one per call); a call
    that writes nothing then fails loudly on the missing points instead of repeating the last."""
    result.min_distance = _NO_ANSWER
    result.nearest_points = None


def _answers(dist: list[float], points: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The distances and the two witness points (k, 3) each, from the calls' lists."""
    if not dist:
        return np.empty(0), np.empty((0, 3)), np.empty((0, 3))
    pts = np.array(points).reshape(-1, 2, 3)
    return np.array(dist), np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1])


@dataclass(frozen=True)
class _Pairs:
    """Candidate pairs (a, obstacle) in groups, one row per group: flat pair indices
    ``a * n_obstacles + obstacle``, padded with ``n_a * n_obstacles`` (a pair whose bound is inf)."""

    candidates: np.ndarray  # (G, K)
    n_obstacles: int
    rows: np.ndarray  # (G, 1): row index for picking one entry per row and column of ``candidates``

    @classmethod
    def of(cls, groups_of_a: np.ndarray, n_obstacles: int) -> _Pairs:
        groups_of_a = np.asarray(groups_of_a, dtype=int)
        n_groups = int(groups_of_a.max()) + 1
        rows = [np.flatnonzero(groups_of_a == g) for g in range(n_groups)]
        width = max(len(r) for r in rows) * n_obstacles
        pad = len(groups_of_a) * n_obstacles
        cand = np.full((n_groups, width), pad, dtype=np.intp)
        for g, members in enumerate(rows):
            flat = (members[:, None] * n_obstacles + np.arange(n_obstacles)).ravel()
            cand[g, :len(flat)] = flat
        return cls(cand, n_obstacles, np.arange(n_groups)[:, None])


_INF = np.array([np.inf])


class DistanceModel:
    """The robot's and the scenario's hulls as fcl objects, and the queries on them.

    A query asks, per group of candidate pairs (a hull, a link or the whole robot against every
    obstacle), for the nearest pair, in two vectorised passes over a cheap lower bound of each
    pair's distance (:mod:`igtbench.model.pair_bounds`; ``pruning`` picks it): first each
    group's pair with the lowest bound, then only the pairs whose bound is below the distance
    that pass found. The fcl answers are certified (module doc) for all visited pairs at once,
    after both passes: an uncertified answer can only be too large, so the second pass visits
    a superset of the pairs it needs. This changes no answer: each group's nearest pair, exact
    ties going to the pair with the lower ball bound (then the lower index), whatever the
    pruning, as a visit of every pair would give.

    The robot has one set of fcl objects; each GJK call first moves the one it asks about to
    its pose (``setTransform`` is a copy), and the fcl transforms are set (on a pool made once)
    only for the links asked about, so a batch of K configurations costs its GJK calls and a few
    array operations. The work around the GJK calls runs in compiled kernels where
    :func:`~igtbench.model.distance_kernels.enabled` (:mod:`igtbench.model.distance_pass`), with
    the same numbers; the numpy forms here serve otherwise.
    Attach a :class:`~igtbench.model.query_stats.QueryStats` as ``stats`` to count the calls.
    """

    def __init__(self, robot: Robot, scenario: Scenario, pruning: Pruning = "box") -> None:
        if pruning not in PRUNINGS:
            raise ValueError(f"unknown pruning '{pruning}' (choose {', '.join(PRUNINGS)})")
        self.robot = robot
        self.scenario = scenario
        self.pruning = pruning
        self.stats: QueryStats | None = None
        self.fcl_request = fcl_request()
        self._bodies = [Body.of(h.mesh) for h in robot.hulls]
        self._convex = [b.convex for b in self._bodies]
        self._obstacles = [Body.of(m) for m in scenario.meshes]
        self._obstacle_convex = [b.convex for b in self._obstacles]
        # The exact fallback measures the point as a tiny octahedron mesh: fcl's sphere-to-mesh
        # distance returns the sphere's witness in the sphere's own frame and in swapped order, so its
        # normals were wrong (mesh-to-mesh witnesses are in world coordinates, in order).
        self._point = Body(fcl.CollisionObject(fcl.Sphere(POINT_RADIUS_M), fcl.Transform()),
                            HullMesh(np.zeros((1, 3)), np.zeros((0, 3), dtype=int)), np.eye(3), np.zeros(3),
                            bvh=fcl.CollisionObject(bvh_model(tiny_octahedron(POINT_RADIUS_M)), fcl.Transform()))
        self._eye = np.eye(3)
        self._hull_vertices_t = np.ascontiguousarray(_padded([h.mesh.vertices for h in robot.hulls]).transpose(0, 2, 1))
        self._obstacle_vertices_neg_t = np.ascontiguousarray(
            -_padded([m.vertices for m in scenario.meshes]).transpose(0, 2, 1))  # world frame, negated
        self._link_boxes = LinkBoxes.of([h.mesh.vertices for h in robot.hulls])
        self._hull_centres_link = np.array([h.mesh.centre for h in robot.hulls])
        self._hull_radii = np.array([np.linalg.norm(h.mesh.vertices - h.mesh.centre, axis=1).max() for h in robot.hulls])
        self._obstacle_centres = np.array([m.centre for m in scenario.meshes])
        self._aabb_lo = np.array([m.vertices.min(axis=0) for m in scenario.meshes])
        self._aabb_hi = np.array([m.vertices.max(axis=0) for m in scenario.meshes])
        self._n_links = len(robot.link_names)
        self._hull_links_list: list[int] = robot.hull_links.tolist()
        self._pairs: dict[tuple[str, int], _Pairs] = {}  # see _pairs_of
        self._slots: dict[int, np.ndarray] = {}  # see _slot_links
        # Set by _place: the link poses ((K * n_links, ...), slot-major), the link-pose row of
        # every body in use (body b of slot k is b = k * n_hulls + h), the fcl transforms set so
        # far (by link-pose row: an entry of ``_transform_pool`` once set for this query, else None).
        self._rot = np.zeros((self._n_links, 3, 3))
        self._trans = np.zeros((self._n_links, 3))
        self._body_links = robot.hull_links
        self._transforms: list[fcl.Transform | None] = [None] * self._n_links
        # One fcl.Transform per link-pose row, made once and overwritten: setting a transform's
        # rotation and translation costs less than making one (benchmarks/bench_distance.py),
        # and fcl receives the same numbers.
        self._transform_pool: list[fcl.Transform] = []
        self._compiled_pass: CompiledPass | None = None  # made on the first compiled query
        self._pass: CompiledPass | None = None  # the current query's (see _begin)

    @property
    def n_hulls(self) -> int:
        return len(self.robot.hulls)

    @property
    def n_obstacles(self) -> int:
        return len(self._obstacles)

    def count_queries(self) -> QueryStats:
        """Start counting GJK calls (a fresh counter, attached as ``stats``) and return the counter."""
        self.stats = QueryStats()
        return self.stats

    def _begin(self) -> None:
        """Start a query: it runs the compiled pass if the kernels serve (checked at every query,
        so that ``IGTBENCH_NUMBA`` can switch them off within a process), else the numpy forms."""
        if not distance_kernels.enabled():
            self._pass = None
            return
        if self._compiled_pass is None:
            self._compiled_pass = CompiledPass(self)
        self._pass = self._compiled_pass

    def _slot_links(self, n_slots: int) -> np.ndarray:
        """The link-pose row of every body of ``n_slots`` configurations (slot-major), built once."""
        links = self._slots.get(n_slots)
        if links is None:
            links = self._slots[n_slots] = (self.robot.hull_links[None]
                                            + self._n_links * np.arange(n_slots)[:, None]).ravel()
        return links

    def _pairs_of(self, kind: str, n: int) -> _Pairs:
        """The candidate pairs of a query, built once: per ``hull``, per ``link`` or for the
        ``whole`` robot at each of ``n`` configurations, or per ``point`` of ``n``."""
        pairs = self._pairs.get((kind, n))
        if pairs is None:
            groups = {"hull": lambda: np.arange(n * self.n_hulls),
                      "link": lambda: self._slot_links(n),
                      "whole": lambda: np.repeat(np.arange(n), self.n_hulls),
                      "point": lambda: np.arange(n)}[kind]()
            pairs = self._pairs[(kind, n)] = _Pairs.of(groups, len(self._obstacles))
        return pairs

    # ------------------------------------------------------------------ building blocks

    def _centres(self, bodies: np.ndarray) -> np.ndarray:
        """World centres (n, 3) of the bodies (slot-major indices) at the placed poses."""
        links = self._body_links[bodies]
        centres_link = self._hull_centres_link[bodies % self.n_hulls]
        return (self._rot[links] @ centres_link[:, :, None])[:, :, 0] + self._trans[links]

    def _ball_bounds_of(self, bodies: np.ndarray, obstacles: np.ndarray) -> np.ndarray:
        """The ball bound of each pair (bodies[k], obstacles[k]) (the tie rule's key)."""
        m = obstacles
        full = ball_bounds(self._centres(bodies), self._hull_radii[bodies % self.n_hulls], self._aabb_lo, self._aabb_hi)
        return full[np.arange(len(m)), m]

    def _set_poses(self, flat: np.ndarray, n_slots: int) -> None:
        """Take the link poses ``flat`` ((n_slots * n_links, 4, 4)) for the bodies of the slots."""
        self._rot, self._trans = flat[:, :3, :3], flat[:, :3, 3]
        self._body_links = self._slot_links(n_slots)
        self._transforms = [None] * len(flat)
        pool = self._transform_pool
        if len(pool) < len(flat):
            pool.extend(fcl.Transform() for _ in range(len(flat) - len(pool)))

    def _place(self, qs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Take the link poses at ``qs`` ((K, n_joints)) for the bodies of K slots; return them
        (K, n_links, 4, 4) and the bounds (K * n_hulls, n_obstacles) of every body."""
        finite(qs, "configuration")
        if self._pass is not None:
            return self._pass.place(qs)
        poses = self.robot.link_poses(qs)
        self._set_poses(poses.reshape(-1, 4, 4), len(qs))
        rot, trans, links = self._rot, self._trans, self._body_links
        if self.pruning == "ball":
            radii = np.tile(self._hull_radii, len(qs))
            return poses, ball_bounds(self._centres(np.arange(len(links))), radii, self._aabb_lo, self._aabb_hi)
        return poses, self._link_boxes.bounds(rot[links], trans[links], self._aabb_lo, self._aabb_hi)

    def _fcl_hulls(self, bodies: np.ndarray, obstacles: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """fcl's (uncertified) signed distances and witness points of the pairs (bodies[k], obstacles[k])."""
        stats = self.stats
        t0 = time.perf_counter() if stats is not None else 0.0
        convex, obstacle_convex, request = self._convex, self._obstacle_convex, self.fcl_request
        transforms, pool, rot, trans = self._transforms, self._transform_pool, self._rot, self._trans
        n_hulls, n_links, hull_links = self.n_hulls, self._n_links, self._hull_links_list
        result, distance = fcl.DistanceResult(), fcl.distance
        dist: list[float] = []
        points: list[np.ndarray] = []
        for b, m in zip(bodies.tolist(), obstacles.tolist(), strict=False):
            slot, h = divmod(b, n_hulls)
            li = slot * n_links + hull_links[h]
            tf = transforms[li]
            if tf is None:
                tf = transforms[li] = pool[li]
                tf.setRotation(rot[li])
                tf.setTranslation(trans[li])
            obj = convex[h]
            obj.setTransform(tf)
            _reset(result)
            dist.append(distance(obj, obstacle_convex[m], request, result))
            points.extend(result.nearest_points)
        if stats is not None:
            stats.add_gjk(len(dist), time.perf_counter() - t0)
        return _answers(dist, points)

    def _fcl_points(self, points: np.ndarray, obstacles: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The same for the points ``points[k]`` (each a tiny sphere)."""
        stats = self.stats
        t0 = time.perf_counter() if stats is not None else 0.0
        sphere, obstacle_convex, request = self._point.convex, self._obstacle_convex, self.fcl_request
        result, distance = fcl.DistanceResult(), fcl.distance
        dist: list[float] = []
        witness: list[np.ndarray] = []
        for i, m in enumerate(obstacles.tolist()):
            sphere.setTranslation(points[i])  # the sphere's rotation is always the identity
            _reset(result)
            dist.append(distance(sphere, obstacle_convex[m], request, result))
            witness.extend(result.nearest_points)
        if stats is not None:
            stats.add_gjk(len(dist), time.perf_counter() - t0)
        return _answers(dist, witness)

    def _to_redo(self, d: np.ndarray, pa: np.ndarray, pb: np.ndarray, own_vertices_t: np.ndarray,
                 obstacles: np.ndarray) -> np.ndarray:
        """Indices whose answer needs the robust path: a positive answer whose slab certificate
        fails (``own_vertices_t`` (k, 3, V) world), or a touching one (module doc)."""
        positive = d > CERT_TOL_M
        if not positive.all():
            idx = np.flatnonzero(positive)
            touching = np.flatnonzero(~positive & (d > -CERT_TOL_M))
            return np.concatenate([idx[self._to_redo(d[idx], pa[idx], pb[idx], own_vertices_t[idx], obstacles[idx])],
                                   touching])
        n = ((pa - pb) / d[:, None])[:, None, :]
        gap = (n @ own_vertices_t).min(axis=(1, 2)) + (n @ self._obstacle_vertices_neg_t[obstacles]).min(axis=(1, 2))
        return np.flatnonzero(gap < d - CERT_TOL_M)

    def _robust(self, redo: list[int], redo_one: Callable[[int], None]) -> None:
        """Recompute the answers ``redo`` with ``redo_one``, counted when ``stats`` is attached."""
        if not redo:
            return
        t0 = time.perf_counter()
        for i in redo:
            redo_one(i)
        if self.stats is not None:
            self.stats.add_robust(len(redo), time.perf_counter() - t0)

    def _certify_hulls(self, bodies: np.ndarray, obstacles: np.ndarray, d: np.ndarray, pa: np.ndarray,
                       pb: np.ndarray) -> None:
        """Replace, in place, every answer that fails its certificate by the robust one."""
        links = self._body_links[bodies]
        compiled = self._pass
        if compiled is not None:
            redo = compiled.redo_hulls(bodies, obstacles, d, pa, pb)
        else:  # world vertices of the visited bodies only
            world = _world_vertices_t(self._hull_vertices_t[bodies % self.n_hulls], self._rot[links], self._trans[links])
            redo = self._to_redo(d, pa, pb, world, obstacles).tolist()

        def redo_one(i: int) -> None:
            body, li = self._bodies[bodies[i] % self.n_hulls], links[i]
            body.place(fcl.Transform(self._rot[li], self._trans[li]), self._rot[li], self._trans[li])
            d[i], pa[i], pb[i] = robust_query(body, self._obstacles[obstacles[i]], self.fcl_request)

        self._robust(redo, redo_one)

    def _certify_points(self, points: np.ndarray, obstacles: np.ndarray, d: np.ndarray, pa: np.ndarray,
                        pb: np.ndarray) -> None:
        def redo_one(i: int) -> None:
            self._point.place(fcl.Transform(self._eye, points[i]), self._eye, points[i])
            d[i], pa[i], pb[i] = robust_query(self._point, self._obstacles[obstacles[i]], self.fcl_request)

        compiled = self._pass
        redo = (compiled.redo_points(points, obstacles, d, pa, pb) if compiled is not None
                else self._to_redo(d, pa, pb, points[:, :, None], obstacles).tolist())
        self._robust(redo, redo_one)

    def _nearest(self, pairs: _Pairs, bounds: np.ndarray, run: QueryFn, certify: Callable[..., None],
                 tie_key: Callable[[np.ndarray, np.ndarray], np.ndarray] | None) -> tuple[np.ndarray, ...]:
        """Per group of ``pairs``: the nearest pair's (a, obstacle), certified signed distance and
        witness points, by the two passes of the class doc. ``bounds`` is (n_a, n_obstacles);
        ``tie_key`` gives the tie rule's key of pairs (None: the bounds are that key)."""
        compiled = self._pass
        if compiled is not None:
            return compiled.nearest(pairs, bounds, run, certify, tie_key)
        n_obs = pairs.n_obstacles
        flat = np.concatenate((bounds.ravel(), _INF))
        bound = flat[pairs.candidates]
        order = np.argsort(bound, axis=1, kind="stable")
        cand = pairs.candidates[pairs.rows, order]
        bound = bound[pairs.rows, order]
        a, m = np.divmod(cand[:, 0], n_obs)
        d, pa, pb = run(a, m)
        more = bound[:, 1:] < d[:, None] + PRUNE_MARGIN_M
        n_groups = len(cand)
        if more.any():
            a2, m2 = np.divmod(cand[:, 1:][more], n_obs)
            d2, pa2, pb2 = run(a2, m2)
            a, m = np.concatenate([a, a2]), np.concatenate([m, m2])
            d, pa, pb = np.concatenate([d, d2]), np.concatenate([pa, pa2]), np.concatenate([pb, pb2])
        certify(a, m, d, pa, pb)
        if len(d) == n_groups:
            return a, m, d, pa, pb
        return self._pick(more, a, m, d, pa, pb, tie_key, n_obs)

    def _pick(self, more: np.ndarray, a: np.ndarray, m: np.ndarray, d: np.ndarray, pa: np.ndarray, pb: np.ndarray,
              tie_key: Callable[[np.ndarray, np.ndarray], np.ndarray] | None, n_obs: int
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Each group's nearest visited pair, the first in bound order on ties (then the tie
        rule): ``more`` (G, width - 1) marks the second pass's pairs, whose answers follow the
        first pass's G in ``d``."""
        n_groups = len(more)
        shape = (n_groups, more.shape[1] + 1)
        grid = np.full(shape, np.inf)
        slot = np.zeros(shape, dtype=np.intp)
        grid[:, 0], slot[:, 0] = d[:n_groups], np.arange(n_groups)
        grid[:, 1:][more], slot[:, 1:][more] = d[n_groups:], np.arange(n_groups, len(d))
        col = grid.argmin(axis=1)
        if tie_key is not None:
            col = self._break_ties(grid, slot, col, a, m, tie_key, n_obs)
        sel = slot[np.arange(n_groups), col]
        return a[sel], m[sel], d[sel], pa[sel], pb[sel]

    @staticmethod
    def _break_ties(grid: np.ndarray, slot: np.ndarray, col: np.ndarray, a: np.ndarray, m: np.ndarray,
                    tie_key: Callable[[np.ndarray, np.ndarray], np.ndarray], n_obs: int) -> np.ndarray:
        """``col`` with each group's exact ties (equal distances) settled by the tie rule: the
        lower ``tie_key``, then the lower pair index (the ball bound's order, whatever the pruning)."""
        equal = grid == grid[np.arange(len(grid)), col][:, None]
        if np.count_nonzero(equal) == len(grid):  # no ties (the usual case)
            return col
        for g in np.flatnonzero(equal.sum(axis=1) > 1).tolist():
            cols = np.flatnonzero(grid[g] == grid[g, col[g]])
            s = slot[g, cols]
            key = tie_key(a[s], m[s])
            pair = a[s] * n_obs + m[s]
            col[g] = cols[np.lexsort((pair, key))[0]]
        return col

    def _tie_key(self) -> Callable[[np.ndarray, np.ndarray], np.ndarray] | None:
        return None if self.pruning == "ball" else self._ball_bounds_of

    def _normals(self, p_rob: np.ndarray, p_obs: np.ndarray, dist: np.ndarray,
                 fallback: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
        """Unit normals (obstacle toward robot); ``fallback(rows)`` gives the centre-to-centre
        directions of the touching rows (only asked for when there are any)."""
        compiled = self._pass
        if compiled is not None:
            normal, touching_rows = compiled.normals(p_rob, p_obs, dist)
            if touching_rows is not None:
                for i, direction in zip(touching_rows.tolist(), fallback(touching_rows), strict=True):
                    normal[i] = normal_between(p_rob[i], p_obs[i], dist[i], direction)
            return normal
        diff = p_rob - p_obs
        ok = (np.abs(dist) > EPS_NORMAL) & (np.sqrt((diff * diff).sum(axis=1)) > EPS_NORMAL)
        if ok.all():
            normal = diff / dist[:, None]
            return normal / np.sqrt((normal * normal).sum(axis=1))[:, None]
        normal = np.empty_like(diff)
        normal[ok] = diff[ok] / dist[ok, None]
        normal[ok] /= np.linalg.norm(normal[ok], axis=1, keepdims=True)
        touching = np.flatnonzero(~ok)  # fall back to the centre-to-centre direction
        for i, direction in zip(touching.tolist(), fallback(touching), strict=True):
            normal[i] = normal_between(p_rob[i], p_obs[i], dist[i], direction)
        return normal

    def _hull_results(self, pairs: _Pairs, qs: np.ndarray, with_hull: bool) -> list[tuple[HullDistances, np.ndarray]]:
        """Per configuration ``qs[k]``: the nearest pair of every group of ``pairs`` (groups of
        slot k are rows k * G / K ..), and the link poses."""
        self._begin()
        poses, bounds = self._place(qs)
        bodies, which, dist, p_rob, p_obs = self._nearest(pairs, bounds, self._fcl_hulls, self._certify_hulls,
                                                          self._tie_key())
        normal = self._normals(p_rob, p_obs, dist,
                               lambda rows: self._centres(bodies[rows]) - self._obstacle_centres[which[rows]])
        per = len(dist) // len(qs)
        out = []
        for k in range(len(qs)):
            sl = slice(k * per, (k + 1) * per)
            hull = bodies[sl] - k * self.n_hulls if with_hull else None
            out.append((HullDistances(dist[sl], p_rob[sl], p_obs[sl], normal[sl], which[sl], hull), poses[k]))
        return out

    # ------------------------------------------------------------------ queries

    def hull_distances(self, q: np.ndarray) -> HullDistances:
        """Every robot hull against its nearest obstacle at configuration ``q``."""
        return self._hull_results(self._pairs_of("hull", 1), np.asarray(q, dtype=float)[None], with_hull=False)[0][0]

    def hull_distances_at(self, qs: np.ndarray) -> list[tuple[HullDistances, np.ndarray]]:
        """:meth:`hull_distances` at several configurations ``qs`` ((K, n_joints)) in one query,
        each with the link poses."""
        qs = np.asarray(qs, dtype=float).reshape(-1, self.robot.n_joints)
        return self._hull_results(self._pairs_of("hull", len(qs)), qs, with_hull=False)

    def link_distances(self, q: np.ndarray) -> tuple[HullDistances, np.ndarray]:
        """Per link: its closest hull to its nearest obstacle (entries indexed by link), and the
        link poses; far fewer queries than :meth:`hull_distances`."""
        return self.link_distances_at(np.asarray(q, dtype=float)[None])[0]

    def link_distances_at(self, qs: np.ndarray) -> list[tuple[HullDistances, np.ndarray]]:
        """:meth:`link_distances` at several configurations ``qs`` ((K, n_joints)) in one
        query: each answer equals the single query's, for about the numpy overhead of one."""
        qs = np.asarray(qs, dtype=float).reshape(-1, self.robot.n_joints)
        return self._hull_results(self._pairs_of("link", len(qs)), qs, with_hull=True)

    def min_distance(self, q: np.ndarray) -> float:
        """Whole-robot minimum signed distance at ``q``."""
        return float(self.min_distances_at(np.asarray(q, dtype=float)[None])[0])

    def min_distances_at(self, qs: np.ndarray) -> np.ndarray:
        """:meth:`min_distance` at several configurations ``qs`` ((K, n_joints)) in one query,
        each exactly as alone (shape (K,))."""
        qs = np.asarray(qs, dtype=float).reshape(-1, self.robot.n_joints)
        self._begin()
        _, bounds = self._place(qs)
        return self._nearest(self._pairs_of("whole", len(qs)), bounds, self._fcl_hulls, self._certify_hulls,
                             self._tie_key())[2]

    def nearest_pair(self, q: np.ndarray) -> PairDistance:
        """The whole robot's closest pair at ``q``: signed distance, robot and obstacle witness
        points, normal."""
        self._begin()
        _, bounds = self._place(np.asarray(q, dtype=float)[None])
        (hull,), (which,), (d,), (pa,), (pb,) = self._nearest(self._pairs_of("whole", 1), bounds, self._fcl_hulls,
                                                              self._certify_hulls, self._tie_key())
        centre = self._centres(np.array([hull]))[0]
        return PairDistance(float(d), pa, pb, normal_between(pa, pb, d, centre - self._obstacle_centres[which]))

    def _points_nearest(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per point: signed distance to the nearest obstacle, the obstacle's witness point, which obstacle."""
        finite(pts, "point")
        self._begin()
        compiled = self._pass
        bounds = (compiled.point_bounds(pts, POINT_RADIUS_M) if compiled is not None  # a point's ball is its box
                  else ball_bounds(pts, POINT_RADIUS_M, self._aabb_lo, self._aabb_hi))
        _, which, dist, _, p_obs = self._nearest(
            self._pairs_of("point", len(pts)), bounds, lambda a, m: self._fcl_points(pts[a], m),
            lambda a, m, d, pa, pb: self._certify_points(pts[a], m, d, pa, pb), None)
        return dist + POINT_RADIUS_M, p_obs, which

    def point_distances(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed distances (n,) and unit normals (n, 3) of points to their nearest obstacle."""
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        dist, p_obs, which = self._points_nearest(pts)
        return dist, self._normals(pts, p_obs, dist, lambda rows: pts[rows] - self._obstacle_centres[which[rows]])

    def point_distance(self, p_world: np.ndarray, obstacle: int | None = None) -> PairDistance:
        """Signed distance from a point to the nearest obstacle (or to ``obstacle``)."""
        p = finite(np.asarray(p_world, dtype=float).reshape(3), "point")
        if obstacle is None:
            dist, p_obs, which = self._points_nearest(p[None])
            m = int(which[0])
        else:
            m = int(obstacle)
            pts, obs = p[None], np.array([m])
            self._begin()
            d_raw, pa, p_obs = self._fcl_points(pts, obs)
            self._certify_points(pts, obs, d_raw, pa, p_obs)
            dist = d_raw + POINT_RADIUS_M
        d = float(dist[0])
        return PairDistance(d, p, p_obs[0], normal_between(p, p_obs[0], d, p - self._obstacle_centres[m]))
