"""The robot against itself: which link pairs can collide, and their signed distances.

The pairs come from the robot file's ``self_collision`` (:class:`~igtbench.model.config.SelfCollisionSpec`):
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

from igtbench.model.config import SelfCollisionSpec
from igtbench.model.pair_distance import Body, fcl_request, normal_between, robust_query
from igtbench.model.robot import Robot

CONTACT_AT_HOME_M = 1e-3  # a pair this close at the home pose touches by design (a joint's housing)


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

    def _place(self, q: np.ndarray) -> None:
        frames = self.robot.joint_frames(q)
        for bodies, f in zip(self._hulls, self.body_frames, strict=True):
            rot, trans = frames[f][:3, :3], frames[f][:3, 3]
            tf = fcl.Transform(rot, trans)
            for body in bodies:
                body.place(tf, rot, trans)

    def pair_distances(self, q: np.ndarray) -> SelfPairDistances:
        """Each checked pair's nearest hull pair at ``q``."""
        self._place(np.asarray(q, dtype=float))
        n = len(self.pairs)
        dist, pa, pb, nrm = np.empty(n), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
        for k, (a, b) in enumerate(self.pairs):
            best = (np.inf, np.zeros(3), np.zeros(3), np.zeros(3))
            for ha in self._hulls[a]:
                for hb in self._hulls[b]:
                    d, p1, p2 = robust_query(ha, hb, self._request)
                    if d < best[0]:
                        centre = ha.rot @ ha.mesh.centre + ha.trans - (hb.rot @ hb.mesh.centre + hb.trans)
                        best = (d, p1, p2, normal_between(p1, p2, d, centre))
            dist[k], pa[k], pb[k], nrm[k] = best
        return SelfPairDistances(dist, pa, pb, nrm)

    def min_distance(self, q: np.ndarray) -> float:
        """The smallest self distance at ``q`` (inf without pairs)."""
        return float(self.pair_distances(q).distance_m.min(initial=np.inf))

    def min_distances_at(self, qs: np.ndarray) -> np.ndarray:
        """:meth:`min_distance` at each of the (K, n) poses."""
        return np.array([self.min_distance(q) for q in np.asarray(qs, dtype=float)])
