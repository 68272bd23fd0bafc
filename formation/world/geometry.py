"""Casting and collision in segment worlds: the geometry every other room shares.

Compiled geometry (:class:`Geometry`: one or several worlds stacked as arrays of primitives),
ray casting (:func:`ray_cast`, and :func:`cast_rays` on compiled geometry, float64 exact or
float32 fast), continuous collision of discs (:func:`swept_disc_toi`, :func:`disc_pair_toi`),
clearance and distance (:func:`disc_clearance`, :func:`distance_to_geometry` and the per-world
:class:`DistanceTable` the simulator uses as its broad phase), and point tests
(:func:`point_in_obstacle`). Every function is vectorised over leading axes of rays or points.
The compiled kernels behind the fast paths live in :mod:`formation.world.kernels`; each has a
numpy twin here it is tested against bit for bit.

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
"""

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from formation import constants, numerics
from formation._validation import check_finite
from formation.world.model import World

__all__ = [
    "DistanceTable",
    "Geometry",
    "KernelGeometry",
    "cast_rays",
    "compile_geometry",
    "disc_clearance",
    "disc_pair_toi",
    "distance_to_geometry",
    "distance_to_geometry_reference",
    "point_in_obstacle",
    "points_in_polygon",
    "ray_cast",
    "set_up_worlds",
    "swept_disc_toi",
]

#: Tolerance, px^4, on ``sn (den - sn) >= 0``, the test that a ray meets a segment between its
#: ends (``s`` in [0, 1]): a ray through a shared polygon vertex must not slip between two edges
#: by round-off. For a segment of length L it admits ``s`` outside [0, 1] by about 1e-9 / L^2.
_Q_TOL = 1e-9

#: A ray whose direction crosses a segment's with ``|d x e|`` below this (px) counts as
#: parallel to it and misses it: a ray running exactly along a wall sees the wall's end only
#: through the segment that meets it there (for polygons, the next edge).
_PARALLEL_TOL = 1e-9

#: Extension of every segment at both ends in the float32 sensing kernel, px.
_FAST_EXTEND_PX = 1e-3

#: Far-away, never-hit padding used to stack worlds with different numbers of primitives.
_FAR = 1.0e7


def points_in_polygon(xy, poly):
    """Return which points ``xy (..., 2)`` lie inside the polygon ``poly (K, 2)`` (even-odd "
    "rule)."""
    x, y = xy[..., 0, None], xy[..., 1, None]
    a, b = poly, np.roll(poly, -1, axis=0)
    crosses = (a[:, 1] > y) != (b[:, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return np.count_nonzero(crosses & (x < x_at), axis=-1) % 2 == 1


def point_in_obstacle(world: World, xy):
    """Tell whether points lie inside a solid obstacle (a circle or a polygon).

    Parameters
    ----------
    world : World
        The world.
    xy : (..., 2) array_like
        Points in px.

    Returns
    -------
    ndarray of bool, shape (...)
        True inside a circle (strictly) or a polygon (even-odd rule). Walls have no inside.

    Examples
    --------
    >>> from formation.world import load_world
    >>> w = load_world("six-obstacles")
    >>> bool(point_in_obstacle(w, w.start[:2]))
    False
    """
    xy = np.asarray(xy, dtype=float)
    inside = np.zeros(xy.shape[:-1], dtype=bool)
    if len(world.circles):
        rel = xy[..., None, :] - world.circles[:, :2]
        d2 = (rel * rel).sum(-1)
        inside |= (d2 < world.circles[:, 2] * world.circles[:, 2]).any(-1)
    for poly in world.polygons:
        inside |= points_in_polygon(xy, poly)
    return inside


def _point_segment_distance(xy, seg):
    # xy (..., 2), seg (S, 2, 2) -> (..., S)
    a, e = seg[:, 0], seg[:, 1] - seg[:, 0]
    rel = xy[..., None, :] - a
    ee = (e * e).sum(-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(ee > 0, (rel * e).sum(-1) / ee, 0.0)
    s = np.clip(s, 0.0, 1.0)
    return numerics.hypot(*np.moveaxis(rel - s[..., None] * e, -1, 0))


def disc_clearance(world: World, xy, *, radius=constants.ROBOT_RADIUS_PX):
    """Return the gap between discs and the world's geometry (negative when overlapping).

    Parameters
    ----------
    world : World
        The world.
    xy : (..., 2) array_like
        Disc centres in px.
    radius : float
        Disc radius in px (the paper's robot: 17.5).

    Returns
    -------
    ndarray, shape (...)
        ``distance(centre, geometry) - radius``, where geometry is every wall (boundary and
        interior), circle and polygon; for a centre inside a solid obstacle the distance counts
        as negative, so the result is below ``-radius``.

    Examples
    --------
    >>> from formation.world import load_world
    >>> w = load_world("open")
    >>> float(disc_clearance(w, [100.0, 300.0], radius=17.5))
    82.5
    """
    xy = check_finite("xy", np.asarray(xy, dtype=float))
    d = _point_segment_distance(xy, world.all_segments).min(-1)
    if len(world.circles):
        dc = numerics.hypot(*np.moveaxis(xy[..., None, :] - world.circles[:, :2], -1, 0))
        d = np.minimum(d, (np.abs(dc - world.circles[:, 2])).min(-1))
    outside_area = (xy[..., 0] < 0) | (xy[..., 0] > world.width)
    outside_area |= (xy[..., 1] < 0) | (xy[..., 1] > world.height)
    d = np.where(point_in_obstacle(world, xy) | outside_area, -d, d)
    return d - radius


@dataclass(frozen=True, eq=False)
class KernelGeometry:
    """Geometry arrays for :func:`formation.world.kernels.sense` (``W`` worlds: 1 or R).

    ``ox, oy`` (W,) the area's centre; ``box`` (4, W) float64 ``xmin, xmax, ymin, ymax``;
    ``seg`` (5, S, W) float32 ``ax, ay, ex, ey, cross(a, e)`` and ``circ`` (3, C, W) float32
    ``cx, cy, r``, both relative to the centre (as :attr:`Geometry.fast`).
    """

    ox: np.ndarray
    oy: np.ndarray
    box: np.ndarray
    seg: np.ndarray
    circ: np.ndarray

    @property
    def kernel(self):
        """Itself: what :func:`formation.sensors.cast_ranges` reads of a geometry."""
        return self

    def take(self, runs):
        """Select runs (only when there is one world per run): the same arrays as taking the
        :class:`Geometry` first, bit for bit (every term is computed column by column)."""
        if self.box.shape[1] == 1:
            return self
        c = np.ascontiguousarray
        return KernelGeometry(ox=c(self.ox[runs]), oy=c(self.oy[runs]),
                               box=c(self.box[:, runs]), seg=c(self.seg[:, :, runs]),
                               circ=c(self.circ[:, :, runs]))  # fmt: skip


@dataclass(frozen=True, eq=False)
class Geometry:
    """Primitive arrays of one or several stacked worlds, laid out for the casting kernels.

    Segment terms have shape (S, 1, Rw), circles (C, 1, Rw), the box (1, Rw): ``Rw`` is 1 (one
    world shared by every ray) or the number of runs (one world per run, padded with far-away
    primitives that no ray of range < 1e6 px can reach). Rays come as (m, R) arrays, runs last,
    so every kernel works on (primitives, m, R) with long contiguous inner loops.
    """

    ax: np.ndarray
    ay: np.ndarray
    ex: np.ndarray
    ey: np.ndarray
    axe: np.ndarray  # cross(a, e)
    cx: np.ndarray
    cy: np.ndarray
    cr: np.ndarray
    xmin: np.ndarray
    xmax: np.ndarray
    ymin: np.ndarray
    ymax: np.ndarray

    @cached_property
    def fast(self):
        """float32 segment and circle terms for the sensing kernel (:func:`cast_rays`, ``fast``).

        Coordinates are taken relative to the area's centre (halving their magnitude), and
        every segment is extended by ``_FAST_EXTEND_PX`` at both ends so that a ray through a
        vertex shared by two edges cannot slip between them by float32 round-off.
        """
        ox = 0.5 * (self.xmin + self.xmax)[None]
        oy = 0.5 * (self.ymin + self.ymax)[None]
        length = numerics.hypot(self.ex, self.ey)
        grow = np.where(length > 0, _FAST_EXTEND_PX / np.maximum(length, 1e-300), 0.0)
        ax, ay = self.ax - ox - grow * self.ex, self.ay - oy - grow * self.ey
        ex, ey = self.ex * (1 + 2 * grow), self.ey * (1 + 2 * grow)
        f = np.float32
        return (ox, oy, ax.astype(f), ay.astype(f), ex.astype(f), ey.astype(f),
                (ax * ey - ay * ex).astype(f), (self.cx - ox).astype(f),
                (self.cy - oy).astype(f), self.cr.astype(f))  # fmt: skip

    @cached_property
    def kernel(self):
        """:attr:`fast`'s arrays packed for the compiled sensing kernel
        (:func:`formation.world.kernels.sense`): contiguous, worlds last."""
        ox, oy, ax, ay, ex, ey, axe, cx, cy, cr = self.fast
        flat = lambda a: a.reshape(a.shape[0], a.shape[-1])  # noqa: E731  (P, 1, Rw) -> (P, Rw)
        return KernelGeometry(
            ox=np.ascontiguousarray(ox.reshape(-1)),
            oy=np.ascontiguousarray(oy.reshape(-1)),
            box=np.concatenate([self.xmin, self.xmax, self.ymin, self.ymax]),
            seg=np.ascontiguousarray(np.stack([flat(a) for a in (ax, ay, ex, ey, axe)])),
            circ=np.ascontiguousarray(np.stack([flat(a) for a in (cx, cy, cr)])),
        )

    @cached_property
    def planar(self):
        """The terms as contiguous arrays for :func:`formation.world.kernels.distance`: the
        box ``xmin, xmax, ymin, ymax`` (W,), then ``ax, ay, ex, ey, cx, cy, cr`` (P, W)."""
        box = (np.ascontiguousarray(b.reshape(-1)) for b in (self.xmin, self.xmax, self.ymin,
                                                              self.ymax))  # fmt: skip
        terms = (self.ax, self.ay, self.ex, self.ey, self.cx, self.cy, self.cr)
        return (*box, *(np.ascontiguousarray(a.reshape(a.shape[0], a.shape[-1])) for a in terms))

    def lift(self, ndim):
        """The same geometry with primitive arrays shaped (P, 1, ..., 1, Rw), ndim + 1 axes."""
        cache = self.__dict__.setdefault("_lifted", {})
        if ndim not in cache:
            cache[ndim] = self._lift(ndim)
        return cache[ndim]

    def _lift(self, ndim):
        up = lambda a: a.reshape(a.shape[0], *([1] * (ndim - 1)), a.shape[-1])  # noqa: E731
        lifted = Geometry(
            *(up(a) for a in (self.ax, self.ay, self.ex, self.ey, self.axe)),
            *(up(a) for a in (self.cx, self.cy, self.cr)),
            self.xmin, self.xmax, self.ymin, self.ymax,
        )  # fmt: skip
        ox, oy, *rest = self.fast
        lifted.__dict__["fast"] = (up(ox), up(oy), *(up(a) for a in rest))
        return lifted

    def take(self, runs):
        """Select runs (only when there is one world per run)."""
        if self.xmin.shape[1] == 1:
            return self
        return Geometry(
            *(a[:, :, runs] for a in (self.ax, self.ay, self.ex, self.ey, self.axe)),
            *(a[:, :, runs] for a in (self.cx, self.cy, self.cr)),
            *(a[:, runs] for a in (self.xmin, self.xmax, self.ymin, self.ymax)),
        )


def _primitives(world: World, inflate: float):
    """Segments (S, 2, 2) and circles (C, 3) of the interior geometry grown by ``inflate``."""
    seg = world.interior_segments
    circles = world.circles.copy()
    circles[:, 2] += inflate
    if inflate > 0 and len(seg):
        # Minkowski sum of each segment with a disc: two offset copies and two end caps.
        e = seg[:, 1] - seg[:, 0]
        n = np.stack([-e[:, 1], e[:, 0]], axis=-1) / numerics.hypot(e[:, 0], e[:, 1])[:, None]
        n = n[:, None, :] * inflate
        seg = np.concatenate([seg + n, seg - n], axis=0)
        ends = np.unique(world.interior_segments.reshape(-1, 2), axis=0)
        caps = np.column_stack([ends, np.full(len(ends), inflate)])
        circles = np.concatenate([circles, caps], axis=0)
    return seg, circles


def compile_geometry(worlds, *, inflate: float = 0.0) -> Geometry:
    """Stack one or several worlds into kernel arrays; ``inflate`` grows every obstacle."""
    worlds = list(worlds)
    prims = [_primitives(w, inflate) for w in worlds]
    n_seg = max(len(s) for s, _ in prims)
    n_cir = max(len(c) for _, c in prims)
    rw = len(worlds)
    seg = np.zeros((n_seg, rw, 2, 2))
    seg[:, :, 0] = -_FAR
    seg[:, :, 1] = -_FAR
    seg[:, :, 1, 0] += 1.0
    cir = np.zeros((n_cir, rw, 3))
    cir[:, :, :2] = -_FAR
    cir[:, :, 2] = 1.0
    for r, (s, c) in enumerate(prims):
        seg[: len(s), r] = s
        cir[: len(c), r] = c
    a, e = seg[:, :, 0], seg[:, :, 1] - seg[:, :, 0]
    col = lambda v: np.ascontiguousarray(v)[:, None, :]  # noqa: E731
    box = np.array([[inflate, w.width - inflate, inflate, w.height - inflate] for w in worlds])
    return Geometry(
        ax=col(a[..., 0]),
        ay=col(a[..., 1]),
        ex=col(e[..., 0]),
        ey=col(e[..., 1]),
        axe=col(a[..., 0] * e[..., 1] - a[..., 1] * e[..., 0]),
        cx=col(cir[..., 0]),
        cy=col(cir[..., 1]),
        cr=col(cir[..., 2]),
        xmin=box[None, :, 0],
        xmax=box[None, :, 1],
        ymin=box[None, :, 2],
        ymax=box[None, :, 3],
    )


def _cast_box(g: Geometry, px, py, dx, dy):
    # Exit distance from the box [xmin, xmax] x [ymin, ymax] for rays starting inside it.
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.fmax((g.xmin - px) / dx, (g.xmax - px) / dx)
        ty = np.fmax((g.ymin - py) / dy, (g.ymax - py) / dy)
    return np.maximum(np.fmin(tx, ty), 0.0)


def _cast_circles(g: Geometry, px, py, dx, dy, circles=None):
    # Nearest root t = b - sqrt(b^2 - |c - p|^2 + r^2) with b = d . (c - p); NaN (a miss)
    # or a negative root (behind, or the origin inside) counts as no hit.
    cx, cy, cr = (g.cx, g.cy, g.cr) if circles is None else circles
    if cx.shape[0] == 0:
        return np.full(np.broadcast_shapes(px.shape, dx.shape), np.inf)
    rx, ry = cx - px, cy - py
    b = rx * dx
    b += ry * dy
    cc = rx * rx
    cc += ry * ry
    cc -= cr * cr
    with np.errstate(invalid="ignore"):
        disc = b * b
        disc -= cc
        np.sqrt(disc, out=disc)
        t = np.subtract(b, disc, out=b)
    t[~(t >= 0)] = np.inf
    return t.min(axis=0)


def _segment_hits(ax, ay, ex, ey, axe, px, py, dx, dy):
    """Distances (S, ...) from rays to segments, inf where a ray misses.

    For a ray ``p + t d`` and a segment ``a + s e``: ``den = d x e``,
    ``t = ((a - p) x e) / den`` and ``s = ((a - p) x d) / den``; a hit needs ``0 <= s <= 1``,
    tested without division as ``q = sn (den - sn) >= 0`` on the numerator ``sn``, and
    ``t >= 0``: both at once as ``min(q, t) >= 0``, which NaN fails. In float64 a (nearly)
    parallel pair, ``|den| <= _PARALLEL_TOL``, is a miss; the float32 sensing pass skips that
    test (exactly collinear rays are of measure zero).
    ``px, py`` may have a length-1 axis where ``dx, dy`` do not (rays sharing an origin): the
    origin-only numerator is then computed once per origin.
    """
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        tn = px * ey
        tn -= py * ex
        np.subtract(axe, tn, out=tn)  # (a - p) x e, per origin
        den = dx * ey
        den -= dy * ex
        sn = dy * ax
        sn -= dx * ay
        sn -= px * dy - py * dx  # (a - p) x d
        t = np.divide(tn, den)
        exact = den.dtype == np.float64
        if exact:  # a ray (nearly) parallel to a segment misses it: no 0/0 junk
            ok = np.abs(den) > _PARALLEL_TOL
        np.subtract(den, sn, out=den)
        den *= sn  # >= 0 exactly when s in [0, 1]
        if exact:
            den += _Q_TOL
            den[~ok] = -1.0
        np.minimum(den, t, out=den)  # q >= 0 and t >= 0 at once; NaN fails below
    t[~(den >= 0.0)] = np.inf
    return t


def cast_rays(g: Geometry, px, py, dx, dy, *, fast=False):
    """First-hit distance of rays ``p + t d``.

    Ray arrays have the runs last, (..., R), broadcast against the world's ``Rw``; origins may
    keep length-1 axes where several rays share them. Everything is float64 and exact except,
    with ``fast``, segments and circles, done in float32 (coordinates relative to the area's
    centre, segments extended by ``_FAST_EXTEND_PX``): their distances differ from the exact
    ones by about 1e-4 px (float32 round-off on coordinates of a few hundred px), more only
    for rays grazing a segment or a circle, and a ray passing within 1e-3 px of a wall's free
    end counts as a hit. The area's boundary stays float64.
    """
    ndim = max(np.ndim(px), np.ndim(dx))
    if ndim != 2:  # give the primitive arrays (P, 1, ..., 1, Rw) to match the rays
        g = g.lift(ndim)
    t = _cast_box(g, px, py, dx, dy)
    if fast:
        ox, oy, ax, ay, ex, ey, axe, cx, cy, cr = g.fast
        f = np.float32
        px, py = (px - ox[0]).astype(f), (py - oy[0]).astype(f)
        dx, dy = dx.astype(f), dy.astype(f)
        t = np.minimum(t, _cast_circles(g, px, py, dx, dy, circles=(cx, cy, cr)))
        if ax.shape[0]:
            t = np.minimum(t, _segment_hits(ax, ay, ex, ey, axe, px, py, dx, dy).min(axis=0))
        return t
    t = np.minimum(t, _cast_circles(g, px, py, dx, dy))
    if g.ax.shape[0]:
        t = np.minimum(t, _segment_hits(g.ax, g.ay, g.ex, g.ey, g.axe, px, py, dx, dy).min(0))
    return t


def ray_cast(world: World, origins, angles, *, max_range=np.inf, radius=0.0):
    """Cast rays in a segment world and return the distance to the first hit.

    Parameters
    ----------
    world : World
        The world; rays see its boundary walls, interior walls, circles and polygons.
    origins : (..., 2) array_like
        Ray origins in px, inside the area and outside every obstacle (grown by ``radius``).
    angles : (...) array_like
        Ray directions in rad, counter-clockwise from +x; broadcast against ``origins[..., 0]``.
    max_range : float
        Longest distance returned, px; a ray that hits nothing nearer returns ``max_range``.
    radius : float
        Grow every obstacle by this many px (shrink the area likewise): the result is then
        the distance a disc of that radius can travel along the ray before touching anything.

    Returns
    -------
    ndarray
        Distances in px, shape ``broadcast(origins[..., 0], angles)``, in ``[0, max_range]``.

    Raises
    ------
    ValueError
        If ``origins`` has no last axis of length 2, or ``max_range`` or ``radius`` is
        negative or NaN.

    Notes
    -----
    A ray :math:`p + t d` meets a segment :math:`a + s e` at
    :math:`t = (a - p) \\times e / (d \\times e)`,
    :math:`s = (a - p) \\times d / (d \\times e)`, a hit when :math:`0 \\le s \\le 1` and
    :math:`t \\ge 0`; a circle of centre :math:`c` and radius :math:`r` at
    :math:`t = \\beta - \\sqrt{\\beta^2 - |c - p|^2 + r^2}` with :math:`\\beta = d\\cdot(c-p)`;
    the area's boundary at the exit of its box. Grown by ``radius``, a segment becomes a
    capsule (two offset segments and two end circles), a circle's radius grows and the box
    shrinks. Everything is float64 and elementwise, so a ray's result does not depend on the
    other rays cast with it.

    Examples
    --------
    >>> from formation.world import load_world
    >>> w = load_world("open")
    >>> ray_cast(w, [[100.0, 300.0], [100.0, 300.0]], [0.0, np.pi / 2]).tolist()
    [400.0, 150.0]
    >>> float(ray_cast(w, [100.0, 300.0], 0.0, max_range=300.0))
    300.0
    """
    origins = np.asarray(origins, dtype=float)
    if origins.ndim == 0 or origins.shape[-1] != 2:
        raise ValueError(f"`origins` must have shape (..., 2), got shape {origins.shape}")
    if not max_range >= 0:
        raise ValueError(f"`max_range` must be non-negative, got {max_range}")
    if not (radius >= 0 and math.isfinite(radius)):
        raise ValueError(f"`radius` must be finite and non-negative, got {radius}")
    angles = np.asarray(angles, dtype=float)
    check_finite("origins", origins)
    check_finite("angles", angles)
    shape = np.broadcast_shapes(origins.shape[:-1], angles.shape)
    px = np.broadcast_to(origins[..., 0], shape).reshape(-1, 1)
    py = np.broadcast_to(origins[..., 1], shape).reshape(-1, 1)
    ang = np.broadcast_to(angles, shape).reshape(-1, 1)
    t = cast_rays(
        compile_geometry([world], inflate=radius), px, py, numerics.cos(ang), numerics.sin(ang)
    )
    return np.minimum(t, max_range).reshape(shape)


def swept_disc_toi(world: World, start_xy, end_xy, *, radius=constants.ROBOT_RADIUS_PX):
    """Return the fraction of a straight move a disc can make before it touches the world.

    Parameters
    ----------
    world : World
        The world.
    start_xy, end_xy : (..., 2) array_like
        Start and end of each disc centre's straight move, px; the start must be free.
    radius : float
        Disc radius, px.

    Returns
    -------
    ndarray, shape (...)
        The time of impact ``tau`` in ``[0, 1]``: the disc touches geometry first at
        ``start + tau (end - start)``; 1 when the whole move is free.

    Notes
    -----
    Continuous collision detection: the disc's centre is cast as a ray against the world grown
    by ``radius`` (see :func:`ray_cast`), so a zero-thickness wall stops a disc whatever its
    speed; nothing is sampled along the way.

    Examples
    --------
    >>> from formation.world import load_world
    >>> w = load_world("open")
    >>> float(swept_disc_toi(w, [100.0, 300.0], [600.0, 300.0], radius=17.5))
    0.765
    """
    p0 = check_finite("start_xy", np.asarray(start_xy, dtype=float))
    p1 = check_finite("end_xy", np.asarray(end_xy, dtype=float))
    move = p1 - p0
    length = numerics.hypot(move[..., 0], move[..., 1])
    t = ray_cast(world, p0, numerics.arctan2(move[..., 1], move[..., 0]), radius=radius)
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(length > 0, t / length, 1.0)
    return np.clip(tau, 0.0, 1.0)


#: Spacing of the per-world distance table used as a broad phase, px.
_TABLE_STEP_PX = 2.0


def distance_to_geometry(g: Geometry, px, py, cols=None):
    """Unsigned distance (m, R) from points inside the area to the nearest geometry.

    Points of shape (1, M) with the geometry's primitives (P, 1, W), W 1 or M (the
    simulator's calls), go to the compiled :func:`formation.world.kernels.distance`, bit for
    bit :func:`distance_to_geometry_reference`; any other shape to
    :func:`distance_to_geometry_reference`. With ``cols``
    (M,), point ``j`` is measured in the geometry's world ``cols[j]`` (as
    ``distance_to_geometry(g.take(cols), px, py)``, without copying the geometry).
    """
    px, py = np.asarray(px, dtype=float), np.asarray(py, dtype=float)
    points = px.ndim == 2 and px.shape[0] == 1 and g.ax.ndim == 3 and g.ax.shape[1] == 1
    if cols is None:
        if not (points and g.xmin.shape[-1] in (1, px.shape[1])):
            return distance_to_geometry_reference(g, px, py)
        cols = np.arange(px.shape[1])  # point j in world j (ignored for one shared world)
    else:
        cols = np.ascontiguousarray(cols, dtype=np.int64)
        if not (points and cols.shape == px.shape[1:]):
            return distance_to_geometry_reference(g.take(cols), px, py)
    from formation.world.kernels import distance  # numba: imported on first use only

    out = np.empty(px.shape[1])
    distance(np.ascontiguousarray(px[0]), np.ascontiguousarray(py[0]), cols, *g.planar, out)
    return out[None]


def distance_to_geometry_reference(g: Geometry, px, py):
    """:func:`distance_to_geometry` in numpy: the reference the compiled kernel is tested "
    "against."""
    d = np.minimum(np.minimum(px - g.xmin, g.xmax - px), np.minimum(py - g.ymin, g.ymax - py))
    if g.cx.shape[0]:
        dc = np.abs(numerics.hypot(g.cx - px, g.cy - py) - g.cr).min(axis=0)
        d = np.minimum(d, dc)
    if g.ax.shape[0]:
        rx, ry = px - g.ax, py - g.ay
        ee = g.ex * g.ex + g.ey * g.ey
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.clip((rx * g.ex + ry * g.ey) / ee, 0.0, 1.0)
        s[~np.isfinite(s)] = 0.0
        d = np.minimum(d, numerics.hypot(rx - s * g.ex, ry - s * g.ey).min(axis=0))
    return d


class DistanceTable:
    """Exact distances to the geometry on a grid of nodes, one grid per distinct world.

    The distance to the geometry is 1-Lipschitz, so its value at the node nearest a point
    (at most ``h / sqrt(2)`` away) is within ``h / sqrt(2)`` of the point's own: the table
    gives lower and upper bounds anywhere in the area.
    """

    def __init__(self, worlds):
        h = _TABLE_STEP_PX
        w0 = worlds[0]
        self.nx = math.ceil(w0.width / h) + 1
        self.ny = math.ceil(w0.height / h) + 1
        gx, gy = np.meshgrid(np.arange(self.nx) * h, np.arange(self.ny) * h)
        gx = np.minimum(gx, w0.width).reshape(1, -1)
        gy = np.minimum(gy, w0.height).reshape(1, -1)

        def table(w):  # a world's own: kept on the (immutable) World, set up once per world
            g = compile_geometry([w])
            parts = [
                distance_to_geometry(g, gx[:, i : i + 4096], gy[:, i : i + 4096])
                for i in range(0, gx.shape[1], 4096)
            ]
            values = np.concatenate(parts, axis=1).reshape(self.ny, self.nx)
            values.setflags(write=False)
            return values

        key = ("sim-distance-table", h, float(w0.width), float(w0.height))
        self.values = np.stack([w.derived(key, table) for w in worlds]).reshape(-1)
        self.error = h / math.sqrt(2.0)

    def lookup(self, tables, x, y):
        """Distance at the node nearest each point (x, y) of shape (L, N); ``tables`` (L,)
        picks the world of each row (None: there is one world)."""
        inv = 1.0 / _TABLE_STEP_PX
        ix, iy = np.rint(x * inv), np.rint(y * inv)
        # clip to the grid, in place (np.clip's Python wrapper costs more than the work)
        np.minimum(np.maximum(ix, 0, out=ix), self.nx - 1, out=ix)
        np.minimum(np.maximum(iy, 0, out=iy), self.ny - 1, out=iy)
        iy *= self.nx
        iy += ix  # exact: node indices stay far below 2**53
        base = iy.astype(np.intp)
        if tables is not None:
            base += (tables * (self.ny * self.nx))[:, None]
        return np.take(self.values, base)


def set_up_worlds(worlds) -> None:
    """Compute each world's simulation set-up now and keep it on the world.

    :func:`formation.sim.simulate` builds a table of distances for every distinct world it meets
    (0.3 s for the oval world's 196 segments) and keeps it on the (immutable) World
    (:meth:`formation.world.World.derived`), so later batches reuse it. Worlds sent to other
    processes carry what they hold when pickled: calling this first makes a pool's workers
    reuse one set-up instead of each building its own.

    Parameters
    ----------
    worlds : sequence of World
        Worlds of the same size.

    Examples
    --------
    >>> from formation.world import load_world
    >>> w = load_world("open")
    >>> set_up_worlds([w])
    >>> len(w.__dict__["_derived"])
    1
    """
    worlds = list(worlds)
    if worlds:
        DistanceTable(worlds)


def disc_pair_toi(xi, yi, mxi, myi, xj, yj, mxj, myj, radius):
    """Earliest fraction in [0, 1] at which discs i and j touch; inf for none.

    Disc ``i`` moves from ``(xi, yi)`` by ``(mxi, myi)`` over the step, disc ``j`` likewise;
    with relative position ``dp`` and motion ``dm``, contact solves ``|dp + tau dm| = 2 r``,
    ``tau = (-b - sqrt(b^2 - a c)) / a`` with ``a = |dm|^2``, ``b = dp . dm`` and
    ``c = |dp|^2 - 4 r^2``. Only approaching pairs (``b < 0``) count; a pair already touching
    (``c <= 0``) and approaching touches at 0.
    """
    dpx, dpy, dmx, dmy = xj - xi, yj - yi, mxj - mxi, myj - myi
    a = dmx * dmx + dmy * dmy
    b = dpx * dmx + dpy * dmy
    c = dpx * dpx + dpy * dpy - (2.0 * radius) * (2.0 * radius)
    with np.errstate(invalid="ignore", divide="ignore"):
        tau = (-b - np.sqrt(b * b - a * c)) / a
    tau[c <= 0] = 0.0
    tau[~((tau >= 0) & (tau <= 1) & (b < 0))] = np.inf
    return tau
