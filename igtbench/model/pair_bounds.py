"""Cheap lower bounds on the signed distance of robot hulls to obstacles, to skip GJK calls.

A distance query only asks GJK about the pairs whose lower bound is below the best distance
found so far, so a tighter bound means fewer calls; any valid bound gives the same answers.

- ``ball``: a ball around the hull (centre, radius) against the obstacle's axis-aligned box.
- ``box``: the hull's box in its link's frame, carried to the world by the link pose and
  enclosed in an axis-aligned box there, against the obstacle's box. The signed distance can only
  fall when either set grows (it is the largest gap between the two along any direction), so the
  boxes' signed distance bounds the hulls'. On the C-arm near the table it skips about half the
  calls the ball bound makes (an arc segment's ball is far larger than its box), nearly as many as
  the box around the hull's vertices at the pose, for a few products of 3 x 3 matrices.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

PRUNE_MARGIN_M = 1e-9  # a pair is skipped only when its bound exceeds the best answer by more (rounding)
Pruning = Literal["ball", "box"]
PRUNINGS: tuple[Pruning, ...] = ("ball", "box")


def _signed_from_gaps(gaps: np.ndarray) -> np.ndarray:
    """Signed distances (n, M) from the per-axis gaps (3, n, M) between boxes: outside, the
    Euclidean norm of the positive gaps; overlapping, minus the least overlap (the largest gap).
    The three axes are combined one by one, not reduced over: numpy reduces a short first axis
    several times slower than it adds three planes."""
    pos = np.maximum(gaps, 0.0)
    pos *= pos
    outside = np.sqrt(pos[0] + pos[1] + pos[2])
    return outside + np.minimum(np.maximum(np.maximum(gaps[0], gaps[1]), gaps[2]), 0.0)


def box_bounds(lo: np.ndarray, hi: np.ndarray, obstacle_lo: np.ndarray, obstacle_hi: np.ndarray) -> np.ndarray:
    """Signed distances (n, M) between n axis-aligned boxes ``[lo, hi]`` ((n, 3) each) and the
    M obstacle boxes: outside, the Euclidean gap; overlapping, minus the least overlap along an axis.
    Computed coordinate-major (3, n, M), so that the axes are whole planes."""
    return _signed_from_gaps(np.maximum(obstacle_lo.T[:, None, :] - hi.T[:, :, None],
                                        lo.T[:, :, None] - obstacle_hi.T[:, None, :]))


def ball_bounds(centres: np.ndarray, radii: np.ndarray | float, obstacle_lo: np.ndarray,
                obstacle_hi: np.ndarray) -> np.ndarray:
    """Lower bounds (n, M) for balls (centres (n, 3), radii) around the hulls against the obstacle boxes."""
    return box_bounds(centres, centres, obstacle_lo, obstacle_hi) - np.reshape(radii, (-1, 1))


@dataclass(frozen=True)
class LinkBoxes:
    """Each hull's axis-aligned box in its link's frame: centre and half extents ((H, 3) each),
    and the radius of the ball about that centre through the farthest vertex."""

    centres: np.ndarray
    halves: np.ndarray
    radii: np.ndarray

    @classmethod
    def of(cls, vertex_sets: list[np.ndarray]) -> LinkBoxes:
        lo = np.array([v.min(axis=0) for v in vertex_sets])
        hi = np.array([v.max(axis=0) for v in vertex_sets])
        centres = 0.5 * (lo + hi)
        radii = np.array([np.linalg.norm(v - c, axis=1).max() for v, c in zip(vertex_sets, centres, strict=True)])
        return cls(centres, 0.5 * (hi - lo), radii)

    def bounds(self, rot: np.ndarray, trans: np.ndarray, obstacle_lo: np.ndarray, obstacle_hi: np.ndarray) -> np.ndarray:
        """Lower bounds (K * H, M) for the hulls at the poses (rot (K * H, 3, 3), trans
        (K * H, 3)) of K configurations' bodies (slot-major): the larger of the box bound and the
        bound of the ball about the box's centre (neither is always the tighter one)."""
        n_hulls = len(self.centres)
        stacked = rot.reshape(-1, n_hulls, 3, 3)
        centre = (stacked @ self.centres[None, :, :, None]).reshape(-1, 3) + trans
        half = (np.abs(stacked) @ self.halves[None, :, :, None]).reshape(-1, 3)
        # The gaps of the box centres to the obstacle boxes serve both bounds: the box's gaps are
        # the centre's less the half extents (equal up to rounding, which the pruning's margin
        # covers), the ball's are the centre's (bit for bit those of ball_bounds).
        centre_t = centre.T[:, :, None]
        gaps = np.maximum(obstacle_lo.T[:, None, :] - centre_t, centre_t - obstacle_hi.T[:, None, :])
        ball = _signed_from_gaps(gaps) - np.tile(self.radii, len(stacked))[:, None]
        box = _signed_from_gaps(gaps - half.T[:, :, None])
        return np.maximum(box, ball)
