"""The numba kernels of :mod:`igtbench.model.distance_kernels` (see its doc for what they are and
why their products are written as they are). Importing this module imports numba; the kernels
compile on their first call and are cached on disk where the package folder is writable."""

from __future__ import annotations

from typing import Any

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic


def _jit(fn: Any) -> Any:
    return njit(cache=True, nogil=True)(fn)


def _fma_typing(typingctx: Any, a: Any, b: Any, c: Any) -> Any:
    """The typing and code of ``fma(a, b, c)``: ``a * b + c`` rounded once, LLVM's fused
    multiply-add (exact on every CPU, in software where the hardware has none)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        d = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [d], ir.FunctionType(d, [d, d, d]))
        return builder.call(fn, args)

    return sig, codegen


fma: Any = intrinsic(_fma_typing)


@_jit
def mv(r: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """``out = r @ x`` for one 3 x 3 matrix (numpy's matrix-vector product's order)."""
    for a in range(3):
        out[a] = fma(r[a, 2], x[2], fma(r[a, 0], x[0], r[a, 1] * x[1]))


@_jit
def mtv(r: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """``out = r.T @ x`` (numpy's product of a transposed view: plain, left to right)."""
    for a in range(3):
        out[a] = (r[0, a] * x[0] + r[1, a] * x[1]) + r[2, a] * x[2]


@_jit
def mm4(x: np.ndarray, y: np.ndarray, out: np.ndarray) -> None:
    """``out = x @ y`` for 4 x 4 matrices (numpy's matrix product's order)."""
    for i in range(4):
        for j in range(4):
            s = x[i, 0] * y[0, j]
            s = fma(x[i, 1], y[1, j], s)
            s = fma(x[i, 2], y[2, j], s)
            out[i, j] = fma(x[i, 3], y[3, j], s)


@_jit
def link_poses(sin_q: np.ndarray, omc_q: np.ndarray, q: np.ndarray, k: np.ndarray, k2: np.ndarray,
               origins: np.ndarray, axes: np.ndarray, prismatic_f: np.ndarray, revolute_f: np.ndarray,
               any_prismatic: bool, link_frames: np.ndarray, poses: np.ndarray) -> None:
    """:meth:`Robot.link_poses` at the (K, n) configurations ``q`` (``sin_q``, ``omc_q``:
    numpy's sin q and 1 - cos q) into ``poses`` (K, n_links, 4, 4)."""
    n = q.shape[1]
    chain = np.zeros((n + 1, 4, 4))
    local = np.zeros((4, 4))
    rt = np.empty(3)
    for c in range(q.shape[0]):
        chain[0] = 0.0
        for a in range(4):
            chain[0, a, a] = 1.0
        for j in range(n):
            s, om = sin_q[c, j], omc_q[c, j]
            if any_prismatic:
                s, om = s * revolute_f[j], om * revolute_f[j]
            for a in range(3):
                for b in range(3):
                    local[a, b] = ((1.0 if a == b else 0.0) + s * k[j, a, b]) + om * k2[j, a, b]
            mv(local, origins[j], rt)
            for a in range(3):
                t = origins[j, a] - rt[a]
                if any_prismatic:
                    t = t + (prismatic_f[j] * q[c, j]) * axes[j, a]
                local[a, 3] = t
            local[3, 0] = local[3, 1] = local[3, 2] = 0.0
            local[3, 3] = 1.0
            mm4(chain[j], local, chain[j + 1])
        for li in range(len(link_frames)):
            poses[c, li] = chain[link_frames[li]]


@_jit
def signed(g0: float, g1: float, g2: float) -> float:
    """:func:`igtbench.model.pair_bounds._signed_from_gaps` of one pair."""
    p0, p1, p2 = max(g0, 0.0), max(g1, 0.0), max(g2, 0.0)
    outside = np.sqrt((p0 * p0 + p1 * p1) + p2 * p2)
    return outside + min(max(max(g0, g1), g2), 0.0)


@_jit
def body_bounds(poses: np.ndarray, body_links: np.ndarray, n_hulls: int, centres: np.ndarray,
                halves: np.ndarray, radii: np.ndarray, box: bool, lo: np.ndarray, hi: np.ndarray,
                out: np.ndarray) -> None:
    """Every body's bound against every obstacle into ``out`` (n_bodies, M), its link's pose
    ``poses[body_links[b]]`` ((n, 4, 4)): the box pruning's
    (:meth:`LinkBoxes.bounds`; ``centres``, ``halves``, ``radii`` of the link boxes) or the ball
    pruning's (``halves`` unused; ``centres``, ``radii``: the vertex means' balls)."""
    c = np.empty(3)
    h = np.empty(3)
    ra = np.empty((3, 3))
    for b in range(len(body_links)):
        li, hull = body_links[b], b % n_hulls
        r = poses[li]
        mv(r, centres[hull], c)
        for a in range(3):
            c[a] += r[a, 3]
        if box:
            for a in range(3):
                for e in range(3):
                    ra[a, e] = abs(r[a, e])
            mv(ra, halves[hull], h)
        for m in range(lo.shape[0]):
            g0 = max(lo[m, 0] - c[0], c[0] - hi[m, 0])
            g1 = max(lo[m, 1] - c[1], c[1] - hi[m, 1])
            g2 = max(lo[m, 2] - c[2], c[2] - hi[m, 2])
            ball = signed(g0, g1, g2) - radii[hull]
            if box:
                out[b, m] = max(signed(g0 - h[0], g1 - h[1], g2 - h[2]), ball)
            else:
                out[b, m] = ball


@_jit
def point_bounds(pts: np.ndarray, radius: float, lo: np.ndarray, hi: np.ndarray, out: np.ndarray) -> None:
    """:func:`ball_bounds` of points (balls of ``radius``) against the obstacle boxes."""
    for p in range(pts.shape[0]):
        for m in range(lo.shape[0]):
            g0 = max(lo[m, 0] - pts[p, 0], pts[p, 0] - hi[m, 0])
            g1 = max(lo[m, 1] - pts[p, 1], pts[p, 1] - hi[m, 1])
            g2 = max(lo[m, 2] - pts[p, 2], pts[p, 2] - hi[m, 2])
            out[p, m] = signed(g0, g1, g2) - radius


@_jit
def first_pass(bounds: np.ndarray, candidates: np.ndarray, cand: np.ndarray, bound: np.ndarray,
               first_a: np.ndarray, first_m: np.ndarray) -> None:
    """Each group's candidates in the order of their bounds (stable, as numpy's argsort) into
    ``cand`` and ``bound`` (G, width); the first one's pair (a, obstacle) per group."""
    n_obs = bounds.shape[1]
    flat = bounds.ravel()
    pad = flat.size
    for g in range(candidates.shape[0]):
        for j in range(candidates.shape[1]):  # insertion sort: stable
            idx = candidates[g, j]
            v = flat[idx] if idx < pad else np.inf
            i = j
            while i > 0 and bound[g, i - 1] > v:
                bound[g, i] = bound[g, i - 1]
                cand[g, i] = cand[g, i - 1]
                i -= 1
            bound[g, i] = v
            cand[g, i] = idx
        first_a[g], first_m[g] = cand[g, 0] // n_obs, cand[g, 0] % n_obs


@_jit
def second_pass(cand: np.ndarray, bound: np.ndarray, d: np.ndarray, margin: float, n_obs: int,
                more: np.ndarray, a: np.ndarray, m: np.ndarray) -> int:
    """The pairs whose bound is below their group's first answer (plus ``margin``), row by row,
    into ``a`` and ``m``; ``more`` (G, width - 1) marks them; their number."""
    k = 0
    for g in range(cand.shape[0]):
        limit = d[g] + margin
        for j in range(1, cand.shape[1]):
            hit = bound[g, j] < limit
            more[g, j - 1] = hit
            if hit:
                a[k], m[k] = cand[g, j] // n_obs, cand[g, j] % n_obs
                k += 1
    return k


@_jit
def to_redo(d: np.ndarray, pa: np.ndarray, pb: np.ndarray, own_t: np.ndarray, own_index: np.ndarray,
            poses: np.ndarray, own_links: np.ndarray, obstacle_neg_t: np.ndarray,
            obstacles: np.ndarray, tol: float, redo: np.ndarray) -> int:
    """:meth:`DistanceModel._to_redo` into ``redo``: the positive answers whose slab certificate
    fails, then the touching ones; their number. ``own_t`` (n, 3, V): the bodies' vertices
    (``own_index`` picks one per answer), carried to the world by ``poses[own_links]``
    ((n, 4, 4); a point: the identity, ``own_links`` < 0)."""
    k = 0
    nv = np.empty(3)
    w = np.empty(3)
    for i in range(len(d)):
        if not d[i] > tol:
            continue
        for a in range(3):
            nv[a] = (pa[i, a] - pb[i, a]) / d[i]
        own = own_t[own_index[i]]
        li = own_links[i]
        low = np.inf
        for v in range(own.shape[1]):
            if li >= 0:
                r = poses[li]
                for a in range(3):
                    w[a] = fma(r[a, 2], own[2, v], fma(r[a, 1], own[1, v], r[a, 0] * own[0, v])) + r[a, 3]
            else:
                for a in range(3):
                    w[a] = own[a, v]
            low = min(low, (nv[0] * w[0] + nv[1] * w[1]) + nv[2] * w[2])
        obs = obstacle_neg_t[obstacles[i]]
        low_o = np.inf
        for v in range(obs.shape[1]):
            low_o = min(low_o, (nv[0] * obs[0, v] + nv[1] * obs[1, v]) + nv[2] * obs[2, v])
        if low + low_o < d[i] - tol:
            redo[k] = i
            k += 1
    for i in range(len(d)):
        if not d[i] > tol and d[i] > -tol:
            redo[k] = i
            k += 1
    return k


@_jit
def select(d: np.ndarray, more: np.ndarray, sel: np.ndarray) -> bool:
    """Each group's nearest visited pair, the first in bound order, into ``sel`` (indices of
    ``d``: the first pass's G answers, then the second pass's row by row); True if a group
    has an exact tie (the caller then applies the tie rule)."""
    n_groups = more.shape[0]
    k = n_groups
    ties = False
    for g in range(n_groups):
        best, at, equal = d[g], g, 1
        for j in range(more.shape[1]):
            if more[g, j]:
                if d[k] < best:
                    best, at, equal = d[k], k, 1
                elif d[k] == best:
                    equal += 1
                k += 1
        sel[g] = at
        ties = ties or equal > 1
    return ties


@_jit
def normals(p_rob: np.ndarray, p_obs: np.ndarray, dist: np.ndarray, eps: float, out: np.ndarray,
            ok: np.ndarray) -> bool:
    """:meth:`DistanceModel._normals` into ``out`` for the rows ``ok`` marks; False if some row
    needs the centre-to-centre fallback."""
    all_ok = True
    for i in range(len(dist)):
        d0, d1, d2 = p_rob[i, 0] - p_obs[i, 0], p_rob[i, 1] - p_obs[i, 1], p_rob[i, 2] - p_obs[i, 2]
        good = abs(dist[i]) > eps and np.sqrt((d0 * d0 + d1 * d1) + d2 * d2) > eps
        ok[i] = good
        if not good:
            all_ok = False
            continue
        n0, n1, n2 = d0 / dist[i], d1 / dist[i], d2 / dist[i]
        norm = np.sqrt((n0 * n0 + n1 * n1) + n2 * n2)
        out[i, 0], out[i, 1], out[i, 2] = n0 / norm, n1 / norm, n2 / norm
    return all_ok


@_jit
def to_link(poses: np.ndarray, points: np.ndarray, out: np.ndarray) -> None:
    """:func:`igtbench.control.points.to_link` into ``out``."""
    v = np.empty(3)
    for i in range(points.shape[0]):
        for a in range(3):
            v[a] = points[i, a] - poses[i, a, 3]
        mtv(poses[i], v, out[i])


@_jit
def to_world(poses: np.ndarray, points: np.ndarray, out: np.ndarray) -> None:
    """:func:`igtbench.control.points.to_world` into ``out``."""
    for i in range(points.shape[0]):
        mv(poses[i], points[i], out[i])
        for a in range(3):
            out[i, a] += poses[i, a, 3]


@_jit
def row_dist(x: np.ndarray, y: np.ndarray, i: int) -> float:
    d0, d1, d2 = x[i, 0] - y[i, 0], x[i, 1] - y[i, 1], x[i, 2] - y[i, 2]
    return np.sqrt((d0 * d0 + d1 * d1) + d2 * d2)


@_jit
def smooth(found: np.ndarray, current: np.ndarray, prev_current: np.ndarray, prev_future: np.ndarray,
           threshold: float, out: np.ndarray) -> None:
    """:func:`igtbench.control.shrink.smooth_future_points` (with previous points) into ``out``."""
    for i in range(found.shape[0]):
        src = found
        if row_dist(found, current, i) < threshold:
            src = prev_future if row_dist(found, prev_future, i) > row_dist(current, prev_current, i) \
                else prev_current
        for a in range(3):
            out[i, a] = src[i, a]


@_jit
def dot_rows(n: np.ndarray, x: np.ndarray, y: np.ndarray, out: np.ndarray) -> None:
    """``out += einsum("ij,ij->i", n, x - y)`` (numpy's einsum's order)."""
    for i in range(n.shape[0]):
        e0, e1, e2 = x[i, 0] - y[i, 0], x[i, 1] - y[i, 1], x[i, 2] - y[i, 2]
        out[i] = out[i] + ((n[i, 0] * e0 + n[i, 2] * e2) + n[i, 1] * e1)


@_jit
def self_gaps(frames: np.ndarray, frame_a: np.ndarray, frame_b: np.ndarray, centre_a: np.ndarray,
              centre_b: np.ndarray, radius_a: np.ndarray, radius_b: np.ndarray, starts: np.ndarray,
              gaps: np.ndarray, order: np.ndarray) -> None:
    """The balls' gap of every hull pair of the self pairs at the joint frames ``frames``
    (:meth:`SelfCollision.pair_distances`' order of operations) into ``gaps``, and each block
    ``starts[p] .. starts[p + 1]`` of rows in the order of its gaps (stable) into ``order``."""
    wa, wb = np.empty(3), np.empty(3)
    for r in range(len(gaps)):
        fa, fb = frames[frame_a[r]], frames[frame_b[r]]
        mv(fa, centre_a[r], wa)
        mv(fb, centre_b[r], wb)
        x0 = ((wa[0] + fa[0, 3]) - wb[0]) - fb[0, 3]
        x1 = ((wa[1] + fa[1, 3]) - wb[1]) - fb[1, 3]
        x2 = ((wa[2] + fa[2, 3]) - wb[2]) - fb[2, 3]
        gaps[r] = (np.sqrt((x0 * x0 + x1 * x1) + x2 * x2) - radius_a[r]) - radius_b[r]
    for p in range(len(starts) - 1):
        lo = starts[p]
        for j in range(lo, starts[p + 1]):  # insertion sort: stable
            v = gaps[j]
            i = j
            while i > lo and gaps[order[i - 1]] > v:
                order[i] = order[i - 1]
                i -= 1
            order[i] = j


@_jit
def slab_gap(vertices_a: np.ndarray, rot_a: np.ndarray, trans_a: np.ndarray, vertices_b: np.ndarray,
             rot_b: np.ndarray, trans_b: np.ndarray, pa: np.ndarray, pb: np.ndarray, d: float) -> float:
    """The width of the slab between bodies a and b normal to ``n = (pa - pb) / d``:
    :func:`support_min` of a along n plus that of b along -n (``_certified``'s sums)."""
    n = np.empty(3)
    for a in range(3):
        n[a] = (pa[a] - pb[a]) / d
    low_a = support_min(vertices_a, rot_a, trans_a, n)
    for a in range(3):
        n[a] = -n[a]
    return low_a + support_min(vertices_b, rot_b, trans_b, n)


@_jit
def support_min(vertices: np.ndarray, rot: np.ndarray, trans: np.ndarray, n: np.ndarray) -> float:
    """:meth:`Body.support_min`: min over the body's vertices of ``n . x`` in the world."""
    w0 = (rot[0, 0] * n[0] + rot[1, 0] * n[1]) + rot[2, 0] * n[2]
    w1 = (rot[0, 1] * n[0] + rot[1, 1] * n[1]) + rot[2, 1] * n[2]
    w2 = (rot[0, 2] * n[0] + rot[1, 2] * n[1]) + rot[2, 2] * n[2]
    low = np.inf
    for v in range(vertices.shape[0]):
        low = min(low, fma(vertices[v, 2], w2, fma(vertices[v, 0], w0, vertices[v, 1] * w1)))
    return low + ((n[0] * trans[0] + n[1] * trans[1]) + n[2] * trans[2])


@_jit
def plan_configs(q: np.ndarray, plan: np.ndarray, ts: float, steps: np.ndarray, out: np.ndarray) -> None:
    """x(k), then x_{n_i|k} = x(k) + ts * (the plan's running sum to step n_i) for every n_i in
    ``steps``, into the rows of ``out`` (numpy's cumsum: one running sum per joint)."""
    cum = np.empty_like(plan)
    for j in range(plan.shape[1]):
        s = plan[0, j]
        cum[0, j] = s
        for i in range(1, plan.shape[0]):
            s = s + plan[i, j]
            cum[i, j] = s
    for j in range(len(q)):
        out[0, j] = q[j]
    for f in range(len(steps)):
        for j in range(len(q)):
            out[1 + f, j] = q[j] + ts * cum[steps[f] - 1, j]
