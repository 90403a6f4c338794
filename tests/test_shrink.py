"""Future closest points by shrinking (Alg. 2) and point smoothing (Alg. 3), on hand-computed cases."""

from __future__ import annotations

import numpy as np
import pytest

from igtbench.control.shrink import (
    ShrinkError,
    shrink_closest_point,
    smooth_future_points,
)
from igtbench.model.geometry import convex_hull, rpy_matrix


def box(size, centre=(0.0, 0.0, 0.0)) -> np.ndarray:
    half = 0.5 * np.asarray(size, dtype=float)
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    return signs * half + np.asarray(centre, dtype=float)


def pose(rot: np.ndarray, trans) -> np.ndarray:
    h = np.eye(4)
    h[:3, :3] = rot
    h[:3, 3] = trans
    return h


# --------------------------------------------------------------------------- shrinking (Alg. 2)


def test_unit_cubes_identity_pose():
    """Robot cube at the origin, obstacle cube at (0.8, 0, 0): they overlap by 0.2 m along x.

    Shrunk by gamma about their centres the cubes span [-g/2, g/2] and [0.8 - g/2, 0.8 + g/2],
    so they separate iff g < 0.8: gamma = 0.9 (overlap 0.1), 0.81 (overlap 0.01), then
    0.6561 = 0.9^4 separates (gap 0.1439) on the third try. The witness on the shrunk robot cube
    has x = 0.6561 / 2, and expanding by 1 / 0.6561 about the centre gives x = 0.5.
    """
    robot = convex_hull(box((1, 1, 1)))
    obstacle = convex_hull(box((1, 1, 1), (0.8, 0.0, 0.0)))
    res = shrink_closest_point(robot, np.eye(4), obstacle, gamma0=0.9)
    assert res.iterations == 3
    assert res.gamma == pytest.approx(0.9**4, abs=1e-15)
    assert res.gamma == pytest.approx(0.6561, abs=1e-15)
    assert res.point_link[0] == pytest.approx(0.5, abs=1e-9)
    assert np.all(np.abs(res.point_link[1:]) <= 0.5 + 1e-9)


@pytest.mark.parametrize("offset, iterations, gamma", [
    (0.95, 1, 0.9),  # overlap 0.05: gamma0 = 0.9 < 0.95 already separates
    (0.85, 2, 0.81),  # 0.9 > 0.85, 0.81 < 0.85
    (0.7, 3, 0.6561),  # 0.81 > 0.7, 0.6561 < 0.7
    (0.5, 4, 0.6561**2),  # 0.6561 > 0.5, 0.43046721 < 0.5
])
def test_iterations_and_gamma_actually_used(offset, iterations, gamma):
    """gamma is the factor the hull was shrunk by when the pair separated (not its square)."""
    robot = convex_hull(box((1, 1, 1)))
    obstacle = convex_hull(box((1, 1, 1), (offset, 0.0, 0.0)))
    res = shrink_closest_point(robot, np.eye(4), obstacle, gamma0=0.9)
    assert res.iterations == iterations
    assert res.gamma == pytest.approx(gamma, abs=1e-15)
    assert res.point_link[0] == pytest.approx(0.5, abs=1e-9)


def test_non_identity_link_pose_and_off_centre_hull():
    """The same situation along the link's x axis, with the hull away from the link origin.

    The robot box (1.0 x 0.6 x 0.4) is centred at c = (0.1, 0.2, -0.3) in link coordinates and the
    obstacle is the same box 0.8 m further along link x, placed in the world by the link pose.
    Shrinking about the hull's centre (not the frame origin) and expanding back, the point lies on
    the robot box's +x face: x = c_x + 0.5, |y - c_y| <= 0.3, |z - c_z| <= 0.2.
    """
    c = np.array([0.1, 0.2, -0.3])
    size = (1.0, 0.6, 0.4)
    rot = rpy_matrix((0.3, -0.2, 1.1))
    trans = np.array([0.4, -1.2, 0.7])
    link_pose = pose(rot, trans)
    robot = convex_hull(box(size, c))  # link coordinates
    obstacle_link = box(size, c + [0.8, 0.0, 0.0])
    obstacle = convex_hull(obstacle_link @ rot.T + trans)  # world coordinates
    res = shrink_closest_point(robot, link_pose, obstacle, gamma0=0.9)
    assert res.iterations == 3
    assert res.gamma == pytest.approx(0.6561, abs=1e-15)
    p = res.point_link
    assert p[0] == pytest.approx(c[0] + 0.5, abs=1e-9)
    assert abs(p[1] - c[1]) <= 0.3 + 1e-9
    assert abs(p[2] - c[2]) <= 0.2 + 1e-9


def test_shrinking_about_the_origin_would_differ():
    """A hull far from its frame origin: scaling about the origin would move it off the obstacle."""
    c = np.array([3.0, -2.0, 1.0])
    robot = convex_hull(box((1, 1, 1), c))
    obstacle = convex_hull(box((1, 1, 1), c + [0.0, 0.0, -0.8]))
    res = shrink_closest_point(robot, np.eye(4), obstacle, gamma0=0.9)
    assert res.iterations == 3
    assert res.point_link[2] == pytest.approx(c[2] - 0.5, abs=1e-9)  # on the robot's bottom face
    assert np.all(np.abs(res.point_link[:2] - c[:2]) <= 0.5 + 1e-9)


SHARED_CENTRE = [
    pytest.param((1.0, 1.0, 1.0), id="identical_cubes"),
    pytest.param((2.0, 0.5, 0.5), id="box_through_cube", marks=pytest.mark.xfail(
        strict=True, raises=pytest.fail.Exception,
        reason="at gamma = 0.9^128 = 1.4e-6 the boxes are 1.4 um small and fcl reports them 4.4e-7 m apart "
               "(its GJK tolerance is ~1e-6 m), so a point inside the hull is returned instead of ShrinkError")),
]


@pytest.mark.parametrize("obstacle_size", SHARED_CENTRE)
def test_shrink_error_when_hulls_share_a_centre(obstacle_size):
    robot = convex_hull(box((1, 1, 1)))
    obstacle = convex_hull(box(obstacle_size))  # same centre: they intersect at every scale
    with pytest.raises(ShrinkError, match="after 3 shrinking steps"):
        shrink_closest_point(robot, np.eye(4), obstacle, max_iterations=3)  # gamma down to 0.66
    with pytest.raises(ShrinkError, match="after 8 shrinking steps"):
        shrink_closest_point(robot, np.eye(4), obstacle)  # the default: gamma down to 0.9^128


def test_shrink_error_when_too_few_iterations():
    robot = convex_hull(box((1, 1, 1)))
    obstacle = convex_hull(box((1, 1, 1), (0.5, 0.0, 0.0)))  # needs 4 tries (see above)
    with pytest.raises(ShrinkError):
        shrink_closest_point(robot, np.eye(4), obstacle, gamma0=0.9, max_iterations=3)


@pytest.mark.parametrize("gamma0", [0.0, 1.0, -0.5, 1.5])
def test_gamma0_must_be_in_open_unit_interval(gamma0):
    robot = convex_hull(box((1, 1, 1)))
    obstacle = convex_hull(box((1, 1, 1), (0.8, 0.0, 0.0)))
    with pytest.raises(ValueError, match="gamma0"):
        shrink_closest_point(robot, np.eye(4), obstacle, gamma0=gamma0)


# --------------------------------------------------------------------------- smoothing (Alg. 3)

D_MIN = 0.05


def smooth_one(future, current, prev_current, prev_future):
    """Alg. 3 for a single link: the vectorised function on one row."""
    rows = [None if x is None else np.asarray(x, dtype=float)[None] for x in (future, current, prev_current, prev_future)]
    return smooth_future_points(*rows, D_MIN)[0]


def test_first_step_returns_future_point():
    future = np.array([0.1, 0.0, 0.0])
    current = np.array([0.11, 0.0, 0.0])  # close, but there is no history yet
    np.testing.assert_array_equal(smooth_one(future, current, None, None), future)
    np.testing.assert_array_equal(smooth_one(future, current, np.zeros(3), None), future)
    np.testing.assert_array_equal(smooth_one(future, current, None, np.zeros(3)), future)


def test_no_smoothing_when_future_point_is_far_from_current():
    future = np.array([0.3, 0.0, 0.0])
    current = np.array([0.0, 0.0, 0.0])
    prev_current, prev_future = np.array([0.0, 0.01, 0.0]), np.array([0.0, 0.5, 0.0])
    np.testing.assert_array_equal(smooth_one(future, current, prev_current, prev_future), future)
    # exactly d_min apart is "far" (the check is distance >= d_min)
    at_d_min = np.array([D_MIN, 0.0, 0.0])
    np.testing.assert_array_equal(smooth_one(at_d_min, current, prev_current, prev_future), at_d_min)


# (future, current, previous current, previous future) -> which point Alg. 3 keeps
JUMPED_FUTURE = ([0.02, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.01, 0.0], [0.4, 0.0, 0.0])  # future moved 0.38, current 0.01
JUMPED_CURRENT = ([0.4, 0.0, 0.0], [0.42, 0.0, 0.0], [0.0, 0.0, 0.0], [0.39, 0.0, 0.0])  # current moved 0.42, future 0.01
EQUAL_SHIFTS = ([0.01, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.1, 0.0], [0.01, 0.1, 0.0])  # both moved 0.1
FAR = ([0.3, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.5, 0.0])


def test_future_point_jumped_keeps_previous_future_point():
    """The future point jumped onto the current point: keep where the future point was."""
    future, current, prev_current, prev_future = JUMPED_FUTURE
    np.testing.assert_array_equal(smooth_one(future, current, prev_current, prev_future), prev_future)


def test_current_point_jumped_keeps_previous_current_point():
    """The current point jumped next to the future point: keep where the current point was."""
    future, current, prev_current, prev_future = JUMPED_CURRENT
    np.testing.assert_array_equal(smooth_one(future, current, prev_current, prev_future), prev_current)


def test_equal_shifts_keep_previous_current_point():
    """Equal shifts are not "more", so the previous current point is kept."""
    future, current, prev_current, prev_future = EQUAL_SHIFTS
    np.testing.assert_array_equal(smooth_one(future, current, prev_current, prev_future), prev_current)


def test_links_are_smoothed_independently():
    """One call for several links: each row gets its own branch, as if smoothed alone."""
    cases = [JUMPED_FUTURE, FAR, JUMPED_CURRENT, EQUAL_SHIFTS]
    future, current, prev_current, prev_future = (np.array([c[k] for c in cases]) for k in range(4))
    out = smooth_future_points(future, current, prev_current, prev_future, D_MIN)
    np.testing.assert_array_equal(out, [prev_future[0], future[1], prev_current[2], prev_current[3]])
    for row, case in zip(out, cases, strict=False):
        np.testing.assert_array_equal(row, smooth_one(*case))
