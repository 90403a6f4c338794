"""The self pairs an MPC constrains: their current witness points and, for a point selection with
future points, the pairs' future witness points, as the point selection does per link.

At each predicted step n_i the pair's nearest points are found at x_{n_i|k} (the previous plan
rolled forward, as for the obstacle points) and carried back to x(k) on their own links (Alg. 1:
``p = H(x(k)) H(x_{n_i|k})^-1 p_f``). Their distance is linearised where they were found, at
x_{n_i|k}: ``d_f + n_f^T ((p_a - p_a,f) - (p_b - p_b,f))`` written about the carried points, so
the row predicts d_f when the plan reaches x_{n_i|k}. Two choices differ from the obstacle
points, both because a pair has no fixed obstacle to measure a carried point against: the
linearisation is always the predicted configuration's, and neither shrinking (Alg. 2) nor
smoothing (Alg. 3) is applied (a penetrating pair's witness points come from the certified
penetration query).
"""

from __future__ import annotations

import numpy as np

from igtbench.control.points import to_world
from igtbench.control.problem import PairSet
from igtbench.model.self_collision import SelfCollision


class PairSelection:
    """Current (and future) witness points of the constrained self pairs.

    ``pair_links`` gives each row's two links (-1: the static base): the current pairs first,
    then the same pairs per future step (n_i-major), the order of :class:`PairSet`'s rows.
    """

    def __init__(self, self_collision: SelfCollision, future_steps: list[int], ts_s: float) -> None:
        self.self_collision, self.future_steps, self.ts_s = self_collision, list(future_steps), ts_s
        n_links = len(self_collision.robot.link_names)
        current = np.array([[a if a < n_links else -1 for a in pair] for pair in self_collision.pairs],
                           dtype=int).reshape(-1, 2)
        self.n_current_pairs = len(current)
        self.pair_links = np.vstack([current] * (1 + len(self.future_steps)))
        self._pair_frames = self_collision.body_frames[np.array(self_collision.pairs, dtype=int).reshape(-1, 2)]

    def select(self, q: np.ndarray, plan_shifted: np.ndarray) -> PairSet:
        """The pairs at ``q``, then at every x_{n_i|k} along ``plan_shifted`` carried back to ``q``."""
        sc = self.self_collision
        if not self.future_steps:
            now = sc.pair_distances(q)
            return PairSet(now.point_a, now.point_b, now.distance_m, now.normal)
        q_plan = q + self.ts_s * np.cumsum(plan_shifted, axis=0)  # x_{i|k}, i = 1..N
        configs = np.vstack([q[None], q_plan[np.asarray(self.future_steps) - 1]])
        frames = sc.robot.joint_frames(configs)  # each pose's frames once, for the query and the carry
        now = sc.pair_distances(q, frames[0])
        parts = [(now.point_a, now.point_b, now.distance_m, now.normal)]
        for q_f, frames_f in zip(configs[1:], frames[1:], strict=True):
            fut = sc.pair_distances(q_f, frames_f)
            # ``carry`` is the rigid motion of each witness point's frame from x_{n_i|k} to x(k).
            carry = frames[0] @ np.linalg.inv(frames_f)
            pa = to_world(carry[self._pair_frames[:, 0]], fut.point_a)
            pb = to_world(carry[self._pair_frames[:, 1]], fut.point_b)
            d = fut.distance_m + np.einsum("ij,ij->i", fut.normal, (pa - fut.point_a) - (pb - fut.point_b))
            parts.append((pa, pb, d, fut.normal))
        pa, pb, d, nrm = (np.concatenate(x) for x in zip(*parts, strict=True))
        return PairSet(pa, pb, d, nrm)
