"""Future closest points on colliding hulls (Alg. 2) and point smoothing (Alg. 3)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from igtbench.model import distance_kernels
from igtbench.model.geometry import HullMesh
from igtbench.model.pair_distance import distance_between


class ShrinkError(RuntimeError):
    """The hulls still intersect after the allowed number of shrinking steps."""


@dataclass(frozen=True)
class ShrinkResult:
    point_link: np.ndarray  # closest point on the original hull, link coordinates
    gamma: float  # the factor the hull was actually shrunk by when they separated
    iterations: int


def shrink_closest_point(
    hull: HullMesh,
    link_pose: np.ndarray,
    obstacle: HullMesh,
    gamma0: float = 0.9,
    max_iterations: int = 8,
) -> ShrinkResult:
    """Closest point (link coordinates) of a hull that intersects an obstacle, by shrinking.

    Both hulls are shrunk about their own vertex centres by gamma (gamma <- gamma^2 after every
    failed try, Alg. 2) until they separate; the witness point on the shrunken robot hull is then
    expanded with the factor actually used, about the same centre, so it lies on the original
    hull. Two corrections to the paper's listing: it squares gamma after its last distance call
    (so expanding by the final gamma would be wrong), and it scales about the frame origin rather
    than the hull's centre. Raises :class:`ShrinkError` after ``max_iterations`` tries.
    """
    if not 0.0 < gamma0 < 1.0:
        raise ValueError(f"gamma0 must be in (0, 1), got {gamma0}")
    rot, trans = link_pose[:3, :3], link_pose[:3, 3]
    centre = hull.centre
    obs_centre = obstacle.centre
    gamma = gamma0
    for it in range(1, max_iterations + 1):
        shrunk_link = centre + gamma * (hull.vertices - centre)
        shrunk_obstacle = obs_centre + gamma * (obstacle.vertices - obs_centre)
        pair = distance_between(shrunk_link @ rot.T + trans, shrunk_obstacle)
        if pair.distance_m > 0.0:
            r_shrunk = rot.T @ (pair.point_a - trans)
            return ShrinkResult(centre + (r_shrunk - centre) / gamma, gamma, it)
        gamma = gamma * gamma
    raise ShrinkError(
        f"hull and obstacle still intersect after {max_iterations} shrinking steps (gamma = {gamma:.3g})"
    )


def smooth_future_points(
    future_points: np.ndarray,
    current_points: np.ndarray,
    previous_current_points: np.ndarray | None,
    previous_future_points: np.ndarray | None,
    threshold_m: float,
) -> np.ndarray:
    """Point smoothing (Alg. 3) for every link at once: row l of each (n, 3) array is link l's
    point, in its link's coordinates.

    Where the new future point is within ``threshold_m`` of the current closest point, keep the
    previous point of whichever of the two moved more: the previous future point if the future
    point jumped (to the current point's place), else the previous current point. Without
    previous points (the first step) the future points are used as found.
    """
    if previous_current_points is None or previous_future_points is None:
        return future_points
    if distance_kernels.enabled():  # the same choices, compiled (igtbench.model.distance_kernels)
        out = np.empty((len(future_points), 3))
        c = np.ascontiguousarray
        distance_kernels.compiled().smooth(c(future_points, dtype=float), c(current_points, dtype=float),
                                           c(previous_current_points, dtype=float),
                                           c(previous_future_points, dtype=float), float(threshold_m), out)
        return out
    near = _row_norms(future_points - current_points) < threshold_m
    if not near.any():
        return future_points
    jumped = _row_norms(future_points - previous_future_points) > _row_norms(current_points - previous_current_points)
    kept = np.where(jumped[:, None], previous_future_points, previous_current_points)
    return np.where(near[:, None], kept, future_points)


def _row_norms(rows: np.ndarray) -> np.ndarray:
    return np.sqrt((rows * rows).sum(axis=1))
