"""The compiled kernels (numba) behind the fast paths of the world's geometry and the sensors.

:func:`formation.sensors.cast_ranges` casts each robot's rays against the world (box, circles and
segments, see :func:`formation.world.geometry.cast_rays` with ``fast=True``) and against the other
robots
(:func:`formation.sensors.robot_hits`), then reads each beam as its nearest ray. In numpy that
takes about fifteen passes over (segments, robots, rays, runs) temporaries; here it is one loop
nest that keeps a ray batch's partial results in the L1 cache.

*Bit for bit the numpy path.* Every operation is the numpy path's, in the same order, in the
same precision: float64 for the box and the robots, float32 for circles and segments (the
numpy code's ``astype(np.float32)`` casts become ``np.float32(...)``), no fused multiply-add
(numba enables no fast-math flag unless asked, so LLVM never contracts ``a * b + c``), and
the minimum over primitives is exact whatever its order. ``tests/test_sensors.py`` checks the
kernel against :func:`formation.sensors.cast_ranges_reference` bit for bit.

*Layout.* Runs are the innermost axis, as in the numpy path: the loops over runs carry no
dependency, so LLVM vectorises them (16 float32 lanes with AVX-512).

This module imports numba; :mod:`formation.sensors` imports it on first use only, and
``cache=True`` keeps the compiled code in ``__pycache__`` (the first call of a fresh checkout
compiles for a few seconds; later processes load it in well under a second).
"""

import numpy as np
from numba import njit

from formation.numerics import cos_, hypot_, sin_

_INF32 = np.float32(np.inf)


@njit(cache=True, error_model="numpy", inline="always")
def _segment_hit(ax, ay, ex, ey, axe, px, py, dx, dy, pd):
    # formation.world.geometry._segment_hits, float32, for one segment and one ray; pd = px dy -
    # py dx.
    tn = axe - (px * ey - py * ex)
    den = dx * ey - dy * ex
    sn = (dy * ax - dx * ay) - pd
    t = tn / den
    q = (den - sn) * sn
    # np.minimum(q, t) >= 0, NaN failing; then t where it holds.
    if q >= 0 and t >= 0:
        return t
    return _INF32


@njit(cache=True, error_model="numpy", inline="always")
def _circle_hit(cx, cy, cr, px, py, dx, dy):
    # formation.world.geometry._cast_circles, float32, for one circle and one ray.
    rx = cx - px
    ry = cy - py
    b = rx * dx + ry * dy
    cc = rx * rx + ry * ry - cr * cr
    t = b - np.sqrt(b * b - cc)
    if t >= 0:
        return t
    return _INF32


@njit(cache=True, error_model="numpy", inline="always")
def _fmax(a, b):
    # np.fmax: the larger, ignoring a NaN.
    if a != a:
        return b
    if b != b:
        return a
    return a if a > b else b


@njit(cache=True, error_model="numpy", inline="always")
def _fmin(a, b):
    # np.fmin: the smaller, ignoring a NaN.
    if a != a:
        return b
    if b != b:
        return a
    return a if a < b else b


@njit(cache=True, error_model="numpy", inline="always")
def _box_exit(xmin, xmax, ymin, ymax, px, py, dx, dy):
    # formation.world.geometry._cast_box, float64: exit distance from the area for a ray inside it.
    tx = _fmax((xmin - px) / dx, (xmax - px) / dx)
    ty = _fmax((ymin - py) / dy, (ymax - py) / dy)
    return max(_fmin(tx, ty), 0.0)


@njit(cache=True, error_model="numpy")
def sense(px, py, cos_th, sin_th, present, ray_cos, ray_sin, beam_rays, radius, max_range,
          ox, oy, box, seg, circ, out):  # fmt: skip
    """Fill ``out`` (N, B, R) with the readings of N robots in R runs.

    Every array puts runs last, as in :func:`formation.sensors.cast_ranges`.

    Parameters
    ----------
    px, py, cos_th, sin_th : (N, R) float64
        Robot centres and the cos and sin of their headings.
    present : (N, R) bool
        Robots that exist (only they are seen).
    ray_cos, ray_sin : (K,) float64
        cos and sin of the distinct ray angles, relative to the heading.
    beam_rays : (B, Q) int64
        For each beam, the indices (into the K rays) of its Q rays.
    radius, max_range : float
        Robot radius and sensor range, px.
    ox, oy : (W,) float64
        The area's centre of each world (W is 1 for a shared world, else R).
    box : (4, W) float64
        ``xmin, xmax, ymin, ymax`` of each world's area.
    seg : (5, S, W) float32
        ``ax, ay, ex, ey, cross(a, e)`` of each segment (relative to the area's centre).
    circ : (3, C, W) float32
        ``cx, cy, r`` of each circle (relative to the area's centre).
    out : (N, B, R) float64
        The readings, ``clip(t - radius, 0, max_range)``.
    """
    n, r_runs = px.shape
    k_rays = ray_cos.shape[0]
    shared = box.shape[1] == 1
    n_seg, n_circ = seg.shape[1], circ.shape[1]
    r2 = radius * radius
    # Per ray batch (one robot, one direction, every run).
    dx = np.empty(r_runs)
    dy = np.empty(r_runs)
    px32 = np.empty(r_runs, np.float32)
    py32 = np.empty(r_runs, np.float32)
    dx32 = np.empty(r_runs, np.float32)
    dy32 = np.empty(r_runs, np.float32)
    pd32 = np.empty(r_runs, np.float32)
    t32 = np.empty(r_runs, np.float32)
    t = np.empty((k_rays, r_runs))
    for i in range(n):
        for k in range(k_rays):
            ca, sa = ray_cos[k], ray_sin[k]
            tk = t[k]
            for r in range(r_runs):
                # The ray's direction: the heading rotated by the ray's angle (float64).
                c, s = cos_th[i, r], sin_th[i, r]
                dx[r] = c * ca - s * sa
                dy[r] = s * ca + c * sa
                dx32[r] = np.float32(dx[r])
                dy32[r] = np.float32(dy[r])
                t32[r] = _INF32
            if shared:
                x0, x1, y0, y1 = box[0, 0], box[1, 0], box[2, 0], box[3, 0]
                cx0, cy0 = ox[0], oy[0]
                for r in range(r_runs):
                    x, y = px[i, r], py[i, r]
                    tk[r] = _box_exit(x0, x1, y0, y1, x, y, dx[r], dy[r])
                    px32[r] = np.float32(x - cx0)
                    py32[r] = np.float32(y - cy0)
            else:
                for r in range(r_runs):
                    x, y = px[i, r], py[i, r]
                    tk[r] = _box_exit(box[0, r], box[1, r], box[2, r], box[3, r], x, y, dx[r],
                                      dy[r])  # fmt: skip
                    px32[r] = np.float32(x - ox[r])
                    py32[r] = np.float32(y - oy[r])
            for r in range(r_runs):
                pd32[r] = px32[r] * dy32[r] - py32[r] * dx32[r]
            if shared:  # one world: its primitives are loop constants
                for m in range(n_circ):
                    cx, cy, cr = circ[0, m, 0], circ[1, m, 0], circ[2, m, 0]
                    for r in range(r_runs):
                        h = _circle_hit(cx, cy, cr, px32[r], py32[r], dx32[r], dy32[r])
                        if h < t32[r]:
                            t32[r] = h
                for m in range(n_seg):
                    ax, ay, ex, ey, axe = (seg[0, m, 0], seg[1, m, 0], seg[2, m, 0],
                                           seg[3, m, 0], seg[4, m, 0])  # fmt: skip
                    for r in range(r_runs):
                        h = _segment_hit(ax, ay, ex, ey, axe, px32[r], py32[r], dx32[r],
                                         dy32[r], pd32[r])  # fmt: skip
                        if h < t32[r]:
                            t32[r] = h
            else:  # one world per run
                for m in range(n_circ):
                    for r in range(r_runs):
                        h = _circle_hit(circ[0, m, r], circ[1, m, r], circ[2, m, r], px32[r],
                                        py32[r], dx32[r], dy32[r])  # fmt: skip
                        if h < t32[r]:
                            t32[r] = h
                for m in range(n_seg):
                    for r in range(r_runs):
                        h = _segment_hit(seg[0, m, r], seg[1, m, r], seg[2, m, r],
                                         seg[3, m, r], seg[4, m, r], px32[r], py32[r],
                                         dx32[r], dy32[r], pd32[r])  # fmt: skip
                        if h < t32[r]:
                            t32[r] = h
            for r in range(r_runs):
                tk[r] = min(tk[r], np.float64(t32[r]))
            # The other robots' discs, float64 (formation.sensors.robot_hits).
            for j in range(n):
                if j == i:
                    continue
                for r in range(r_runs):
                    rx = px[j, r] - px[i, r]
                    ry = py[j, r] - py[i, r]
                    b = rx * dx[r] + ry * dy[r]
                    cc = rx * rx + ry * ry - r2
                    h = b - np.sqrt(b * b - cc)
                    if h >= 0 and present[j, r] and h < tk[r]:
                        tk[r] = h
        # Each beam reads its nearest ray, from the rim, within the range.
        for m in range(beam_rays.shape[0]):
            for r in range(r_runs):
                best = t[beam_rays[m, 0], r]
                for q in range(1, beam_rays.shape[1]):
                    best = min(best, t[beam_rays[m, q], r])
                out[i, m, r] = min(max(best - radius, 0.0), max_range)


@njit(cache=True, error_model="numpy")
def leader_echo(px, py, theta, lx, ly, visible, rays, beam_rays, radius, out):
    """Fill ``out`` (n, B) with the readings each robot's leader alone would give.

    The compiled :func:`formation.controllers.common.leader_ranges` (the follower's model of
    its leader's echo), operation for operation: numpy's ``cos``, ``sin`` and ``sqrt`` of
    float64 are the C library's, as numba's are, and the arithmetic is unfused float64.

    Parameters
    ----------
    px, py, theta : (n,) float64
        The robots' poses.
    lx, ly : (n,) float64
        Their leaders' centres.
    visible : (n,) bool
        Whether each robot sees its leader (no echo otherwise).
    rays : (U,) float64
        The distinct ray angles, relative to the heading.
    beam_rays : (B, Q) int64
        For each beam, the indices (into ``rays``) of its Q rays.
    radius : float
        The leader's radius, px.
    out : (n, B) float64
        Distance from the robot's centre along each beam to the leader's rim minus
        ``radius``, at least 0; inf where no ray hits.
    """
    r2 = radius * radius
    t = np.empty(rays.shape[0])
    for i in range(px.shape[0]):
        rel_x = lx[i] - px[i]
        rel_y = ly[i] - py[i]
        d2 = rel_x * rel_x + rel_y * rel_y
        for u in range(rays.shape[0]):
            a = theta[i] + rays[u]
            along = rel_x * cos_(a) + rel_y * sin_(a)
            miss2 = d2 - along * along
            h = along - np.sqrt(r2 - miss2)
            if miss2 <= r2 and along > 0 and visible[i]:
                t[u] = max(h - radius, 0.0)
            else:
                t[u] = np.inf
        for m in range(beam_rays.shape[0]):
            best = t[beam_rays[m, 0]]
            for q in range(1, beam_rays.shape[1]):
                best = min(best, t[beam_rays[m, q]])
            out[i, m] = best


@njit(cache=True, error_model="numpy")
def distance(px, py, cols, xmin, xmax, ymin, ymax, ax, ay, ex, ey, cx, cy, cr, out):
    """Fill ``out`` (M,) with the unsigned distance from M points to the geometry (float64).

    Bit for bit :func:`formation.world.geometry.distance_to_geometry_reference`, without its
    (primitives, M)
    temporaries: the box ``xmin, xmax, ymin, ymax`` (W,), segments ``ax, ay, ex, ey`` (S, W)
    and circles ``cx, cy, cr`` (C, W); point ``j`` is measured in world ``cols[j]`` (W is 1
    for one world for every point). The minimum over primitives is exact whatever its order;
    a degenerate segment's projection parameter is clipped as ``np.clip`` then ``isfinite``
    do (NaN to 0).
    """
    m = px.shape[0]
    shared = xmin.shape[0] == 1
    for j in range(m):
        w = 0 if shared else cols[j]
        x, y = px[j], py[j]
        out[j] = min(min(x - xmin[w], xmax[w] - x), min(y - ymin[w], ymax[w] - y))
    for k in range(cx.shape[0]):
        for j in range(m):
            w = 0 if shared else cols[j]
            v = abs(hypot_(cx[k, w] - px[j], cy[k, w] - py[j]) - cr[k, w])
            if v < out[j]:
                out[j] = v
    for k in range(ax.shape[0]):
        for j in range(m):
            w = 0 if shared else cols[j]
            exk, eyk = ex[k, w], ey[k, w]
            rx, ry = px[j] - ax[k, w], py[j] - ay[k, w]
            ee = exk * exk + eyk * eyk
            s = (rx * exk + ry * eyk) / ee
            if s != s or s < 0.0:
                s = 0.0
            elif s > 1.0:
                s = 1.0
            v = hypot_(rx - s * exk, ry - s * eyk)
            if v < out[j]:
                out[j] = v
