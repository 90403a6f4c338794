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

from igtbench.model.pair_distance import Body, fcl_request, normal_between, robust_query
from igtbench.model.robot import Robot
from igtbench.model.specs import SelfCollisionSpec

CONTACT_AT_HOME_M = 1e-3  # a pair this close at the home pose touches by design (a joint's housing)
PRUNE_MARGIN_M = 1e-9  # a hull pair is skipped only when its balls' gap exceeds the best answer by more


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
        spec = robot.spec.self_collision
        self.pairs: list[tuple[int, int]] = [] if spec is None else self._pairs(spec)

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
        """Each checked pair's nearest hull pair at ``q`` (``frames``: its joint frames, if known)."""
        self._place(np.asarray(q, dtype=float), frames)
        n = len(self.pairs)
        dist, pa, pb, nrm = np.empty(n), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
        for k, (a, b) in enumerate(self.pairs):
            # Hull pairs in the order of their balls' gap; stop once a gap exceeds the best answer.
            gaps = []
            for i, (ha, (ca, ra)) in enumerate(zip(self._hulls[a], self._balls[a], strict=True)):
                for j, (hb, (cb, rb)) in enumerate(zip(self._hulls[b], self._balls[b], strict=True)):
                    gap = float(np.linalg.norm(ha.rot @ ca + ha.trans - hb.rot @ cb - hb.trans)) - ra - rb
                    gaps.append((gap, i, j))
            gaps.sort()
            best = (np.inf, np.zeros(3), np.zeros(3), np.zeros(3))
            for gap, i, j in gaps:
                if gap > best[0] + PRUNE_MARGIN_M:
                    break
                ha, hb = self._hulls[a][i], self._hulls[b][j]
                d, p1, p2 = robust_query(ha, hb, self._request)
                if d < best[0]:
                    centre = ha.rot @ ha.mesh.centre + ha.trans - (hb.rot @ hb.mesh.centre + hb.trans)
                    best = (d, p1, p2, normal_between(p1, p2, d, centre))
            dist[k], pa[k], pb[k], nrm[k] = best
        return SelfPairDistances(dist, pa, pb, nrm)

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
        answer as :meth:`pair_distances`' minimum)."""
        if not self.pairs:
            return float("inf")
        q = np.asarray(q, dtype=float)
        self._place(q)
        frames = self.robot.joint_frames(q)
        idx, centres, radii = self._hull_pairs()
        fa, fb = frames[self.body_frames[idx[:, 0]]], frames[self.body_frames[idx[:, 2]]]
        wa = np.einsum("kab,kb->ka", fa[:, :3, :3], centres[0]) + fa[:, :3, 3]
        wb = np.einsum("kab,kb->ka", fb[:, :3, :3], centres[1]) + fb[:, :3, 3]
        gaps = np.linalg.norm(wa - wb, axis=1) - radii
        best = np.inf
        for r in np.argsort(gaps, kind="stable"):
            if gaps[r] > best + PRUNE_MARGIN_M:
                break
            a, i, b, j = idx[r]
            best = min(best, robust_query(self._hulls[a][i], self._hulls[b][j], self._request)[0])
        return float(best)

    def min_distances_at(self, qs: np.ndarray) -> np.ndarray:
        """:meth:`min_distance` at each of the (K, n) poses."""
        return np.array([self.min_distance(q) for q in np.asarray(qs, dtype=float)])
