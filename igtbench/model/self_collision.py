"""The robot against itself: which link pairs can collide, and their signed distances.

The pairs come from the robot file's ``self_collision`` (:class:`~igtbench.model.specs.SelfCollisionSpec`):
with ``pairs: auto``, every pair of bodies (moving links and the static base) that neither moves
rigidly together (the same ``after_joint``) nor is adjacent (after consecutive joints), minus the
``allow`` list and minus pairs already within ``CONTACT_AT_HOME_M`` at the home pose: the rule of
an SRDF's ``disable_collisions``. Both bodies move, so a pair's normal points from the second
body's witness point toward the first's, and a distance row's Jacobian is the difference of the
two points' Jacobians. Every answer goes through the certified query of
:mod:`igtbench.model.pair_distance`.
"""

from __future__ import annotations

from dataclasses import dataclass

import fcl
import numpy as np

from igtbench.model import distance_kernels
from igtbench.model.pair_distance import EPS_NORMAL, Body, fcl_request, normal_between, robust_query
from igtbench.model.robot import Robot
from igtbench.model.specs import SelfCollisionSpec

CONTACT_AT_HOME_M = 1e-3  # a pair this close at the home pose touches by design (a joint's housing)
PRUNE_MARGIN_M = 1e-9  # a hull pair is skipped only when its balls' gap exceeds the best answer by more


def _normal(p_a: np.ndarray, p_b: np.ndarray, d: float, a: Body, b: Body) -> np.ndarray:
    """:func:`normal_between` of two placed hulls' witness points, its fallback (the direction
    between the hulls' centres) computed only where it is used: at contact."""
    if abs(d) > EPS_NORMAL and np.linalg.norm(p_a - p_b) > EPS_NORMAL:
        return normal_between(p_a, p_b, d, p_a - p_b)
    return normal_between(p_a, p_b, d, a.rot @ a.mesh.centre + a.trans - (b.rot @ b.mesh.centre + b.trans))


@dataclass(frozen=True)
class _GapRows:
    """Every hull pair of the checked pairs (block p: pair p's, from ``starts[p]``): the hulls'
    indices in their bodies, their bodies' joint frames, and their balls (centres in the frames)."""

    i: np.ndarray
    j: np.ndarray
    frame_a: np.ndarray
    frame_b: np.ndarray
    centre_a: np.ndarray
    centre_b: np.ndarray
    radius_a: np.ndarray
    radius_b: np.ndarray
    starts: np.ndarray


@dataclass(frozen=True)
class SelfPairDistances:
    """Per checked link pair, at one pose: signed distance, witness points and normal (b toward a)."""

    distance_m: np.ndarray  # (P,)
    point_a: np.ndarray  # (P, 3) world, on link a
    point_b: np.ndarray  # (P, 3) world, on link b
    normal: np.ndarray  # (P, 3)


class SelfCollision:
    """The robot's self-collision pairs and the queries on them. Body indices: the moving links
    ``0 .. n_links - 1``, then the static base links."""

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.body_names = robot.link_names + robot.base_link_names
        self.body_frames = np.concatenate([robot.link_frames, np.zeros(len(robot.base_link_names), dtype=int)])
        n_moving = len(robot.link_names)
        self._hulls: list[list[Body]] = [[] for _ in self.body_names]
        for h in robot.hulls:
            self._hulls[h.link_index].append(Body.of(h.mesh))
        for h in robot.base_hulls:
            self._hulls[n_moving + h.link_index].append(Body.of(h.mesh))
        self._request = fcl_request()
        # Each hull's bounding ball (centre in its link's frame, radius): a pair of hulls whose
        # balls are farther apart than the best answer so far cannot be the nearest (pruning).
        self._balls = [[(b.mesh.vertices.mean(axis=0), float(np.linalg.norm(b.mesh.vertices - b.mesh.vertices.mean(axis=0),
                                                                              axis=1).max())) for b in bodies]
                       for bodies in self._hulls]
        self._rows: _GapRows | None = None
        spec = robot.spec.self_collision
        self.pairs: list[tuple[int, int]] = [] if spec is None else self._pairs(spec)
        self._rows = None  # the pairs measured while choosing them are not these

    def _pairs(self, spec: SelfCollisionSpec) -> list[tuple[int, int]]:
        index = {n: i for i, n in enumerate(self.body_names)}
        if isinstance(spec.pairs, list):
            return [(index[a], index[b]) for a, b in spec.pairs]
        allowed = {frozenset((index[a], index[b])) for a, b in spec.allow}
        candidates = []
        for a in range(len(self.body_names)):
            for b in range(a + 1, len(self.body_names)):
                fa, fb = self.body_frames[a], self.body_frames[b]
                if abs(int(fa) - int(fb)) <= 1 or frozenset((a, b)) in allowed:
                    continue
                candidates.append((a, b))
        home = self.robot.home_q if self.robot.home_q is not None else np.zeros(self.robot.n_joints)
        self.pairs = candidates  # measured at home, then kept if apart there
        d = self.pair_distances(home).distance_m
        return [p for p, dist in zip(candidates, d, strict=True) if dist > CONTACT_AT_HOME_M]

    @property
    def pair_names(self) -> list[tuple[str, str]]:
        return [(self.body_names[a], self.body_names[b]) for a, b in self.pairs]

    def _place(self, q: np.ndarray, frames: np.ndarray | None = None) -> None:
        """Put every hull at ``q`` (``frames``: its joint frames, when the caller has them)."""
        frames = self.robot.joint_frames(q) if frames is None else frames
        for bodies, f in zip(self._hulls, self.body_frames, strict=True):
            rot, trans = frames[f][:3, :3], frames[f][:3, 3]
            tf = fcl.Transform(rot, trans)
            for body in bodies:
                body.place(tf, rot, trans)

    def pair_distances(self, q: np.ndarray, frames: np.ndarray | None = None) -> SelfPairDistances:
        """Each checked pair's nearest hull pair at ``q`` (``frames``: its joint frames, if known):
        its hull pairs in the order of their balls' gap, until a gap exceeds the best answer; on
        exact ties the first in that order."""
        q = np.asarray(q, dtype=float)
        frames = self.robot.joint_frames(q) if frames is None else frames
        self._place(q, frames)
        n = len(self.pairs)
        dist, pa, pb, nrm = np.empty(n), np.empty((n, 3)), np.empty((n, 3)), np.zeros((n, 3))
        for k, (a, b, visits) in enumerate(self._visit_orders(frames)):
            best, ij = np.inf, (0, 0)
            p1 = p2 = np.zeros(3)
            for gap, i, j in visits:
                if gap > best + PRUNE_MARGIN_M:
                    break
                d, pi, pj = robust_query(self._hulls[a][i], self._hulls[b][j], self._request)
                if d < best:
                    best, p1, p2, ij = d, pi, pj, (i, j)
            dist[k], pa[k], pb[k] = best, p1, p2
            if best < np.inf:
                ha, hb = self._hulls[a][ij[0]], self._hulls[b][ij[1]]
                nrm[k] = _normal(p1, p2, best, ha, hb)
        return SelfPairDistances(dist, pa, pb, nrm)

    def _visit_orders(self, frames: np.ndarray) -> list[tuple[int, int, list[tuple[float, int, int]]]]:
        """Per checked pair (a, b): its hull pairs (gap, i, j) in the order of their balls' gap,
        from the placed hulls (numpy) or from ``frames`` (the compiled kernel: the same sums)."""
        if not distance_kernels.enabled():
            out = []
            for a, b in self.pairs:
                gaps = []
                for i, (ha, (ca, ra)) in enumerate(zip(self._hulls[a], self._balls[a], strict=True)):
                    for j, (hb, (cb, rb)) in enumerate(zip(self._hulls[b], self._balls[b], strict=True)):
                        gap = float(np.linalg.norm(ha.rot @ ca + ha.trans - hb.rot @ cb - hb.trans)) - ra - rb
                        gaps.append((gap, i, j))
                gaps.sort()
                out.append((a, b, gaps))
            return out
        rows = self._gap_rows()
        row_gaps, order = np.empty(len(rows.i)), np.empty(len(rows.i), dtype=np.intp)
        distance_kernels.compiled().self_gaps(np.ascontiguousarray(frames), rows.frame_a, rows.frame_b, rows.centre_a,
                                              rows.centre_b, rows.radius_a, rows.radius_b, rows.starts, row_gaps, order)
        g, o, i, j, starts = row_gaps.tolist(), order.tolist(), rows.i.tolist(), rows.j.tolist(), rows.starts.tolist()
        return [(a, b, [(g[r], i[r], j[r]) for r in o[starts[k]:starts[k + 1]]])
                for k, (a, b) in enumerate(self.pairs)]

    def _gap_rows(self) -> _GapRows:
        """The hull pairs of the checked pairs laid out for the gap kernel, built once."""
        if self._rows is None:
            rows = [(a, i, b, j) for a, b in self.pairs for i in range(len(self._hulls[a]))
                    for j in range(len(self._hulls[b]))]
            starts = np.cumsum([0] + [len(self._hulls[a]) * len(self._hulls[b]) for a, b in self.pairs])
            balls = self._balls
            self._rows = _GapRows(
                np.array([r[1] for r in rows], dtype=np.intp), np.array([r[3] for r in rows], dtype=np.intp),
                self.body_frames[[r[0] for r in rows]].astype(np.intp), self.body_frames[[r[2] for r in rows]].astype(np.intp),
                np.array([balls[a][i][0] for a, i, _, _ in rows]).reshape(-1, 3),
                np.array([balls[b][j][0] for _, _, b, j in rows]).reshape(-1, 3),
                np.array([balls[a][i][1] for a, i, _, _ in rows]), np.array([balls[b][j][1] for _, _, b, j in rows]),
                starts.astype(np.intp))
        return self._rows

    def _hull_pairs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every hull pair of every checked link pair: (body a, hull a, body b, hull b) rows, and
        the balls' centres (link frames) and radii of both sides, flat."""
        if not hasattr(self, "_flat"):
            rows = [(a, i, b, j) for a, b in self.pairs for i in range(len(self._hulls[a])) for j in range(len(self._hulls[b]))]
            idx = np.array(rows, dtype=int).reshape(-1, 4)
            ca = np.array([self._balls[a][i][0] for a, i, _, _ in rows]).reshape(-1, 3)
            cb = np.array([self._balls[b][j][0] for _, _, b, j in rows]).reshape(-1, 3)
            radii = np.array([self._balls[a][i][1] + self._balls[b][j][1] for a, i, b, j in rows])
            self._flat = (idx, np.stack([ca, cb]), radii)
        return self._flat

    def min_distance(self, q: np.ndarray) -> float:
        """The smallest self distance at ``q`` (inf without pairs): the hull pairs of all link
        pairs in the order of their balls' gap, until a gap exceeds the best answer (the same
        answer as :meth:`pair_distances`' minimum: a pair left out has a gap, and so a distance,
        above the best answer, whatever the order of the gaps' sums)."""
        if not self.pairs:
            return float("inf")
        q = np.asarray(q, dtype=float)
        frames = self.robot.joint_frames(q)
        self._place(q, frames)
        idx, centres, radii = self._hull_pairs()
        if distance_kernels.enabled():  # the balls' gaps of pair_distances, in one order
            rows = self._gap_rows()
            gaps, order = np.empty(len(idx)), np.empty(len(idx), dtype=np.intp)
            distance_kernels.compiled().self_gaps(np.ascontiguousarray(frames), rows.frame_a, rows.frame_b, rows.centre_a,
                                                  rows.centre_b, rows.radius_a, rows.radius_b,
                                                  np.array([0, len(idx)], dtype=np.intp), gaps, order)
        else:
            fa, fb = frames[self.body_frames[idx[:, 0]]], frames[self.body_frames[idx[:, 2]]]
            wa = np.einsum("kab,kb->ka", fa[:, :3, :3], centres[0]) + fa[:, :3, 3]
            wb = np.einsum("kab,kb->ka", fb[:, :3, :3], centres[1]) + fb[:, :3, 3]
            gaps = np.linalg.norm(wa - wb, axis=1) - radii
            order = np.argsort(gaps, kind="stable")
        best = np.inf
        g, rows_of = gaps.tolist(), idx.tolist()
        for r in order.tolist():
            if g[r] > best + PRUNE_MARGIN_M:
                break
            a, i, b, j = rows_of[r]
            best = min(best, robust_query(self._hulls[a][i], self._hulls[b][j], self._request)[0])
        return float(best)

    def min_distances_at(self, qs: np.ndarray) -> np.ndarray:
        """:meth:`min_distance` at each of the (K, n) poses."""
        return np.array([self.min_distance(q) for q in np.asarray(qs, dtype=float)])
