"""Compiled kernels (numba) of a distance query's work around the GJK calls: the link poses, the
pair bounds, both pruning passes, the certificates, the choice of each group's nearest pair, the
normals, the link-frame bookkeeping of Alg. 1-3, and the self pairs' ball gaps and certificates.

Each kernel performs the operations of its numpy form (:mod:`igtbench.model.distance`,
:mod:`igtbench.model.robot`, :mod:`igtbench.model.self_collision`, :mod:`igtbench.control.points`)
in the same order, so both give the same numbers bit for bit: the link poses reach fcl, and a
last-bit difference there can move a witness point across a parallel contact. numpy's small
matrix products go through OpenBLAS, whose kernels fuse multiply-adds in an order of their own;
the kernels (:mod:`igtbench.model.distance_jit`) use the same fused operations in that order, and
:func:`enabled` checks once per process, on fixed random data, that each of them reproduces
numpy's product bit for bit; where one does not (another BLAS kernel, another CPU), the numpy
forms serve.

Used where numba is installed, unless ``IGTBENCH_NUMBA=0``. numba is imported and the kernels
compiled on their first use in a process (cached on disk where the package folder is writable).
"""

from __future__ import annotations

import importlib.util
import logging
import os
from functools import cache
from types import SimpleNamespace

import numpy as np

log = logging.getLogger(__name__)

_HAVE_NUMBA = importlib.util.find_spec("numba") is not None


def enabled() -> bool:
    """The compiled pass is used: numba is installed, ``IGTBENCH_NUMBA`` is not ``0`` and the
    kernels' products reproduce numpy's on this machine."""
    return _HAVE_NUMBA and os.environ.get("IGTBENCH_NUMBA", "1") != "0" and _products_match()


@cache
def compiled() -> SimpleNamespace:
    """The kernels (:mod:`igtbench.model.distance_jit`), imported and warmed up on first use."""
    from igtbench.model import distance_jit as j

    kernels = SimpleNamespace(link_poses=j.link_poses, body_bounds=j.body_bounds, point_bounds=j.point_bounds,
                              first_pass=j.first_pass, second_pass=j.second_pass, to_redo=j.to_redo, select=j.select,
                              normals=j.normals, to_link=j.to_link, to_world=j.to_world, smooth=j.smooth,
                              dot_rows=j.dot_rows, plan_configs=j.plan_configs, self_gaps=j.self_gaps, slab_gap=j.slab_gap,
                              mv=j.mv, mm4=j.mm4)
    _warm_up(kernels)
    return kernels


def _warm_up(k: SimpleNamespace) -> None:
    """Call every kernel once on tiny inputs of the types the queries pass (C-contiguous float64,
    intp and bool arrays), so that compiling, or loading the compiled code from the disk cache,
    happens here (a world's first query) and not inside a timed control step."""
    f, i = np.zeros, (lambda *shape: np.zeros(shape, dtype=np.intp))
    eye = np.tile(np.eye(4), (2, 1, 1))
    k.link_poses(f((1, 1)), f((1, 1)), f((1, 1)), f((1, 3, 3)), f((1, 3, 3)), f((1, 3)), f((1, 3)), f(1), f(1), True,
                 np.ones(1, dtype=np.intp), f((1, 1, 4, 4)))
    for box in (True, False):
        k.body_bounds(eye, i(1), 1, f((1, 3)), f((1, 3)), f(1), box, f((1, 3)), f((1, 3)), f((1, 1)))
    k.point_bounds(f((1, 3)), 0.0, f((1, 3)), f((1, 3)), f((1, 1)))
    k.first_pass(f((1, 2)), i(1, 2), i(1, 2), f((1, 2)), i(1), i(1))
    k.second_pass(i(1, 2), f((1, 2)), f(1), 0.0, 2, np.zeros((1, 1), dtype=np.bool_), i(1), i(1))
    k.to_redo(np.ones(1), f((1, 3)), f((1, 3)), f((1, 3, 1)), i(1), eye, i(1), f((1, 3, 1)), i(1), 0.0, i(1))
    k.select(f(2), np.ones((1, 1), dtype=np.bool_), i(1))
    k.normals(f((1, 3)), f((1, 3)), f(1), 0.0, f((1, 3)), np.zeros(1, dtype=np.bool_))
    k.to_link(eye, f((2, 3)), f((2, 3)))
    k.to_world(eye, f((2, 3)), f((2, 3)))
    k.smooth(f((1, 3)), f((1, 3)), f((1, 3)), f((1, 3)), 0.0, f((1, 3)))
    k.dot_rows(f((1, 3)), f((1, 3)), f((1, 3)), f(1))
    k.plan_configs(f(1), f((2, 1)), 0.1, np.ones(1, dtype=np.intp), f((2, 1)))
    k.self_gaps(eye, i(1), i(1), f((1, 3)), f((1, 3)), f(1), f(1), np.array([0, 1], dtype=np.intp), f(1), i(1))
    view, whole = (eye[0, :3, :3], eye[0, :3, 3]), (f((3, 3)), f(3))  # a pose's views, and arrays
    for a, b in ((view, whole), (view, view), (whole, whole)):  # hull and obstacle, self pair, point or shrunk
        k.slab_gap(f((1, 3)), *a, f((1, 3)), *b, f(3), np.ones(3), 1.0)
    k.mm4(eye[0], eye[1], f((4, 4)))
    k.mv(eye[0], f(3), f(3))


@cache
def _products_match() -> bool:
    """Do the kernels' small products reproduce numpy's bit for bit here (module doc)? Checked
    once per process on fixed random data: each product order differs from any other on a good
    share of such entries."""
    try:
        k = compiled()
    except Exception as exc:  # numba installed but unable to compile here (no LLVM target, a version clash)
        log.info("the distance kernels cannot be compiled here (%s); using the numpy forms", exc)
        return False
    rng = np.random.default_rng(20261224)
    x, y = rng.standard_normal((64, 4, 4)), rng.standard_normal((64, 4, 4))
    v = rng.standard_normal((64, 3))
    mm, mv = np.empty((4, 4)), np.empty(3)
    same = True
    for i in range(len(x)):
        k.mm4(x[i], y[i], mm)
        k.mv(x[i], v[i], mv)
        same = same and bool(np.array_equal(mm, x[i] @ y[i]))
        same = same and bool(np.array_equal(mv, (x[i:i + 1, :3, :3] @ v[i:i + 1, :, None])[0, :, 0]))
    out = np.empty((64, 3))
    k.to_link(x, v, out)
    same = same and bool(np.array_equal(out, (x[:, :3, :3].transpose(0, 2, 1) @ (v - x[:, :3, 3])[:, :, None])[:, :, 0]))
    acc, p, r = np.zeros(64), np.ascontiguousarray(x[:, 0, :3]), np.ascontiguousarray(x[:, 1, :3])
    k.dot_rows(v, p, r, acc)
    same = same and bool(np.array_equal(acc, 0.0 + np.einsum("ij,ij->i", v, p - r)))
    verts = rng.standard_normal((64, 9, 3))
    for i in range(len(x)):  # a body's support (Body.support_min), at a pose's views
        rot, t = x[i, :3, :3], x[i, :3, 3]
        n = (v[i] - x[i, 3, :3]) / 0.7
        slab = float((verts[i] @ (rot.T @ n)).min() + n @ t) + float((verts[i] @ (rot.T @ -n)).min() + -n @ t)
        same = same and k.slab_gap(verts[i], rot, t, verts[i], rot, t, v[i], x[i, 3, :3].copy(), 0.7) == slab
    for u in v.tolist():  # a vector's norm (the self pairs' gaps): a plain sum of squares
        same = same and float(np.linalg.norm(u)) == float(np.sqrt((u[0] * u[0] + u[1] * u[1]) + u[2] * u[2]))
    if not same:
        log.info("the compiled distance pass does not reproduce numpy's products on this machine; "
                 "using the numpy forms")
    return same
