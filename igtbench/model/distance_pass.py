"""A distance query's work around the GJK calls in compiled kernels: the same steps as the numpy
forms of :class:`~igtbench.model.distance.DistanceModel`, with the same numbers.

One query is a few kernel calls between the fcl calls: the link poses and every pair's bound
(one call), each group's candidates in bound order and its first pair (one call), the pairs the
first answers cannot rule out (one call), the certificates (one call) and the choice of each
group's nearest pair (one call), then the normals. The fcl calls, the robust recomputation of an
answer that fails its certificate and the tie rule of exact ties (both rare) stay the model's.
The kernels are in :mod:`igtbench.model.distance_kernels`; :func:`~igtbench.model.distance_kernels.enabled`
says whether they serve.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

from igtbench.model import distance_kernels
from igtbench.model.pair_bounds import PRUNE_MARGIN_M, LinkBoxes
from igtbench.model.pair_distance import CERT_TOL_M, EPS_NORMAL
from igtbench.model.robot import Robot

PairAnswers = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]  # a, obstacle, d, p_a, p_b
QueryFn = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]
TieKey = Callable[[np.ndarray, np.ndarray], np.ndarray]


class Groups(Protocol):
    """A query's candidate pairs in groups (``DistanceModel``'s ``_Pairs``)."""

    @property
    def candidates(self) -> np.ndarray: ...
    @property
    def n_obstacles(self) -> int: ...


class Model(Protocol):
    """What the pass reads of its :class:`~igtbench.model.distance.DistanceModel`: the data the
    kernels take, the placed poses' bookkeeping and the tie rule."""

    @property
    def robot(self) -> Robot: ...
    @property
    def pruning(self) -> str: ...
    @property
    def _link_boxes(self) -> LinkBoxes: ...
    @property
    def _hull_centres_link(self) -> np.ndarray: ...
    @property
    def _hull_radii(self) -> np.ndarray: ...
    @property
    def _hull_vertices_t(self) -> np.ndarray: ...
    @property
    def _obstacle_vertices_neg_t(self) -> np.ndarray: ...
    @property
    def _aabb_lo(self) -> np.ndarray: ...
    @property
    def _aabb_hi(self) -> np.ndarray: ...
    @property
    def _body_links(self) -> np.ndarray: ...
    @property
    def n_obstacles(self) -> int: ...

    def _set_poses(self, flat: np.ndarray, n_slots: int) -> None: ...

    def _pick(self, more: np.ndarray, a: np.ndarray, m: np.ndarray, d: np.ndarray, pa: np.ndarray, pb: np.ndarray,
              tie_key: TieKey | None, n_obs: int) -> PairAnswers: ...


class CompiledPass:
    """The compiled steps of one :class:`DistanceModel`'s queries, with the model's data laid out
    for the kernels once."""

    def __init__(self, model: Model) -> None:
        robot = model.robot
        self.model = model
        self.k = distance_kernels.compiled()
        self._robot_args = (robot._k, robot._k2, robot.origins, robot.axes, robot.prismatic.astype(float),
                            robot._revolute_f, robot.any_prismatic, robot.link_frames.astype(np.intp))
        self.n_links = len(robot.link_names)
        self.n_hulls = len(robot.hulls)
        boxes = model._link_boxes
        if model.pruning == "box":
            self._bound_args = (boxes.centres, boxes.halves, boxes.radii, True)
        else:
            self._bound_args = (model._hull_centres_link, boxes.halves, model._hull_radii, False)
        self.poses = np.zeros((0, 4, 4))  # the placed link poses, (K * n_links, 4, 4)
        self._no_poses = np.zeros((1, 4, 4))

    def place(self, qs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`DistanceModel._place`: the link poses (K, n_links, 4, 4) and every body's bound."""
        m = self.model
        poses = np.empty((len(qs), self.n_links, 4, 4))
        c = np.ascontiguousarray
        sin_q, omc_q = np.sin(qs), 1.0 - np.cos(qs)  # of the array numpy's form takes them of
        self.k.link_poses(c(sin_q), c(omc_q), c(qs), *self._robot_args, poses)
        flat = self.poses = poses.reshape(-1, 4, 4)
        m._set_poses(flat, len(qs))
        bounds = np.empty((len(m._body_links), m.n_obstacles))
        self.k.body_bounds(flat, m._body_links, self.n_hulls, *self._bound_args, m._aabb_lo, m._aabb_hi, bounds)
        return poses, bounds

    def point_bounds(self, pts: np.ndarray, radius: float) -> np.ndarray:
        """:func:`~igtbench.model.pair_bounds.ball_bounds` of points against the obstacles."""
        m = self.model
        out = np.empty((len(pts), m.n_obstacles))
        self.k.point_bounds(np.ascontiguousarray(pts), radius, m._aabb_lo, m._aabb_hi, out)
        return out

    def nearest(self, pairs: Groups, bounds: np.ndarray, run: QueryFn, certify: Callable[..., None],
                tie_key: TieKey | None) -> PairAnswers:
        """:meth:`DistanceModel._nearest` with its bookkeeping compiled."""
        k, n_obs = self.k, pairs.n_obstacles
        n_groups, width = pairs.candidates.shape
        cand = np.empty((n_groups, width), dtype=np.intp)
        bound = np.empty((n_groups, width))
        a, m = np.empty(n_groups, dtype=np.intp), np.empty(n_groups, dtype=np.intp)
        k.first_pass(bounds, pairs.candidates, cand, bound, a, m)
        d, pa, pb = run(a, m)
        more = np.empty((n_groups, width - 1), dtype=np.bool_)
        a2, m2 = np.empty(more.size, dtype=np.intp), np.empty(more.size, dtype=np.intp)
        n_more = k.second_pass(cand, bound, d, PRUNE_MARGIN_M, n_obs, more, a2, m2)
        if n_more:
            a2, m2 = a2[:n_more], m2[:n_more]
            d2, pa2, pb2 = run(a2, m2)
            a, m = np.concatenate([a, a2]), np.concatenate([m, m2])
            d, pa, pb = np.concatenate([d, d2]), np.concatenate([pa, pa2]), np.concatenate([pb, pb2])
        certify(a, m, d, pa, pb)
        if len(d) == n_groups:
            return a, m, d, pa, pb
        sel = np.empty(n_groups, dtype=np.intp)
        if k.select(d, more, sel) and tie_key is not None:
            return self.model._pick(more, a, m, d, pa, pb, tie_key, n_obs)
        return a[sel], m[sel], d[sel], pa[sel], pb[sel]

    def redo_hulls(self, bodies: np.ndarray, obstacles: np.ndarray, d: np.ndarray, pa: np.ndarray,
                   pb: np.ndarray) -> list[int]:
        """:meth:`DistanceModel._to_redo` of the hull answers at the placed poses."""
        m = self.model
        redo = np.empty(len(d), dtype=np.intp)
        n = self.k.to_redo(d, pa, pb, m._hull_vertices_t, bodies % self.n_hulls, self.poses, m._body_links[bodies],
                           m._obstacle_vertices_neg_t, obstacles, CERT_TOL_M, redo)
        return redo[:n].tolist()

    def redo_points(self, points: np.ndarray, obstacles: np.ndarray, d: np.ndarray, pa: np.ndarray,
                    pb: np.ndarray) -> list[int]:
        """:meth:`DistanceModel._to_redo` of the point answers."""
        m = self.model
        redo = np.empty(len(d), dtype=np.intp)
        own = np.ascontiguousarray(points[:, :, None])
        n = self.k.to_redo(d, pa, pb, own, np.arange(len(d)), self._no_poses, np.full(len(d), -1, dtype=np.intp),
                           m._obstacle_vertices_neg_t, obstacles, CERT_TOL_M, redo)
        return redo[:n].tolist()

    def normals(self, p_rob: np.ndarray, p_obs: np.ndarray, dist: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """The unit normals of the rows whose witness points are apart, and the rows (None: none)
        that need the centre-to-centre fallback."""
        out = np.empty((len(dist), 3))
        ok = np.empty(len(dist), dtype=np.bool_)
        c = np.ascontiguousarray
        if self.k.normals(c(p_rob), c(p_obs), c(dist), EPS_NORMAL, out, ok):
            return out, None
        return out, np.flatnonzero(~ok)
