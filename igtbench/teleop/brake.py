"""The braking override of the live loop: the fastest stop the joint limits allow.

When the stick is released (all axes zero) or the driver falls silent (the dead-man), the robot
is brought to rest as fast as its acceleration and jerk limits allow, per joint, within every
limit from the first braking sample on: every joint keeps the sign of its velocity (it never
reverses), and a joint still speeding up at the release sheds its acceleration at the jerk limit,
so its speed grows for those few samples (never beyond v_max) before it falls; the robot only
travels on along the path it is already on. (Cutting that acceleration to zero at once, as a
first version did, broke the jerk limit by up to 2.5 times at the switch.) From every state from
which such a stop exists (:func:`stop_within_limits_exists`), the shipped joints' limits bring it
to rest within 0.9 s and 0.170 rad (``benchmarks/teleop_braking.py``, sweep 1). The one
exception: a joint the controller was already braking so hard that no jerk-limited stop avoids
passing zero is landed at rest at once (never reversed), outside the jerk limit for that sample
(and the next, at rest); a joint too fast to shed its acceleration below v_max is held at v_max. Before a braking
step is applied, the whole stopping path (to rest, with the sampled intervals in between) is
checked against the true geometry (:func:`check_stopping_path`); a path that would come closer
than allowed is used only if the controller's own step (whose constraints steer away), followed
by the fastest stop, would come closer still; otherwise the controller keeps the robot for that
sample.

Discrete model, the one of the MPC's constraints (input u held over a sample of Ts):
acceleration ``a_k = (u_k - u_{k-1}) / Ts`` with ``|a_k| <= a_max`` and jerk
``|a_k - a_{k-1}| <= j_max Ts``.
"""

from __future__ import annotations

import numpy as np

from igtbench.model.robot import JointLimits
from igtbench.model.world import World

_TOL = 1e-12


def _can_land(u: float, a: float, da: float, a_max: float, ts: float) -> bool:
    """From speed u >= 0 and acceleration a, can the next sample be at rest (u = 0) and the one
    after it stay there (acceleration back to 0 within the jerk limit)?"""
    a_land = -u / ts
    return a_land >= max(a - da, -a_max) - _TOL and a_land <= min(a + da, a_max) + _TOL and -a_land <= da + _TOL


def stops_without_reversing(u: float, a: float, da: float, a_max: float, ts: float) -> bool:
    """From speed u >= 0 and acceleration a, is a stop without reversing still possible? Ramps
    the acceleration up by the jerk limit every sample (the gentlest braking from here) until it
    can land at rest or no longer decelerates; the speed must not go below zero on the way."""
    for _ in range(100_000):
        if u < -_TOL:
            return False
        if _can_land(u, a, da, a_max, ts):
            return True
        if a >= 0.0:
            return True  # no longer decelerating: the stop can start later
        a = min(a + da, a_max)
        u += ts * a
    return False


def stop_within_limits_exists(u: float, a: float, da: float, a_max: float, v_max: float, ts: float) -> bool:
    """From speed u and acceleration a (signed alike or not), can the joint stop within every
    limit (acceleration, jerk, speed) and without reversing? A joint still speeding up sheds its
    acceleration at the jerk limit first; it must stay within ``v_max`` on the way."""
    if u == 0.0:  # landed at rest: staying there is within the jerk limit only after a gentle landing
        return abs(a) <= da + _TOL
    if u < 0.0:
        u, a = -u, -a
    peak, ramp = u, a
    while ramp > 0.0:
        ramp = min(ramp - da, a_max)
        if ramp > 0.0:
            peak += ts * ramp
    return peak <= v_max + _TOL and stops_without_reversing(u, a, da, a_max, ts)


def brake_joint(u: float, u_prev: float, a_max: float, j_max: float, ts: float, v_max: float = np.inf) -> float:
    """The next input of one joint: the strongest deceleration within the acceleration and jerk
    limits from which it still comes to rest without reversing. A joint still speeding up sheds
    its acceleration at the jerk limit (its speed grows for those samples, never beyond
    ``v_max``); only a joint braking so hard that it would pass zero lands at rest at once."""
    if u == 0.0:
        return 0.0  # at rest (or landed there): stay there
    sgn = 1.0 if u > 0.0 else -1.0
    a = (u - u_prev) / ts
    u, a = sgn * u, sgn * a  # work with u >= 0; braking means a < 0
    da = j_max * ts
    lo, hi = max(a - da, -a_max), min(a + da, a_max)
    if _can_land(u, a, da, a_max, ts):
        return 0.0
    if not stops_without_reversing(u + ts * lo, lo, da, a_max, ts):
        # Bisect for the strongest deceleration that still stops without reversing (the
        # property is monotone: braking less never makes it harder to stop without reversing).
        low, high = lo, hi
        for _ in range(60):
            mid = 0.5 * (low + high)
            if stops_without_reversing(u + ts * mid, mid, da, a_max, ts):
                high = mid
            else:
                low = mid
        lo = high
    # Jerk-limited from the first sample: a joint still speeding up ramps its acceleration down
    # (cutting it to zero at once broke the jerk limit by up to 2.5 times at the switch).
    return sgn * min(max(u + ts * lo, 0.0), v_max)


def brake_plan(u_last: np.ndarray, u_last2: np.ndarray, limits: JointLimits, ts: float, max_steps: int = 200) -> np.ndarray:
    """(K, n) the inputs from now until every joint is at rest (the last row is all zeros),
    braking as fast as the limits allow; ``u_last``, ``u_last2``: the inputs of the last two samples."""
    prev, cur = np.asarray(u_last2, float).copy(), np.asarray(u_last, float).copy()
    rows = []
    for _ in range(max_steps):
        nxt = np.array([brake_joint(cur[j], prev[j], limits.a_max[j], limits.j_max[j], ts, limits.v_max[j])
                        for j in range(len(cur))])
        rows.append(nxt)
        prev, cur = cur, nxt
        if not nxt.any() and not prev.any():
            break
        if not nxt.any() and np.all(np.abs(prev) <= limits.j_max * ts * ts + _TOL):
            break
    return np.array(rows).reshape(-1, len(cur))


def stopping_path(q: np.ndarray, plan: np.ndarray, ts: float, substeps: int = 4) -> np.ndarray:
    """The poses the robot passes through under ``plan`` from ``q``: every sample and ``substeps``
    points per sampled interval (the last one is the pose at rest)."""
    poses = [q + ts * np.cumsum(plan, axis=0)]
    starts = np.vstack([q[None], poses[0][:-1]])
    inner = [starts + (poses[0] - starts) * s / substeps for s in range(1, substeps)]
    return np.vstack([*inner, poses[0]]) if len(plan) else q[None]


def check_stopping_path(world: World, q: np.ndarray, plan: np.ndarray, ts: float, d_now_m: float, d_lb_m: float,
                        substeps: int = 4) -> tuple[bool, float]:
    """Is braking along ``plan`` safe: does the true distance stay at or above the smaller of the
    present distance and the bound ``d_lb_m`` (the live loop: d_min) all the way to rest?
    Returns the verdict and the path's smallest true distance."""
    d_path = float(world.distances.min_distances_at(stopping_path(q, plan, ts, substeps)).min())
    return d_path >= min(d_now_m, d_lb_m) - 1e-6, d_path


def time_to_rest(plan: np.ndarray, ts: float) -> float:
    """Seconds until the plan is at rest for good (the index of its first zero row after which
    every row is zero, times Ts)."""
    moving = np.flatnonzero(np.abs(plan).max(axis=1) > 0.0)
    return 0.0 if not len(moving) else float((moving[-1] + 1) * ts)
