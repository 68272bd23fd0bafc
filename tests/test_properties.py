"""Property-based tests (hypothesis) across the public API, vectorised.

Each hypothesis example draws a seed (and a few shape or parameter choices), builds a whole
array of cases from it, and checks every invariant on every case; the ``cases`` fixture counts
the cases honestly (one per element checked, not per example), and the session prints the
total (``property-based cases checked: N``). The profile in ``conftest.py`` is derandomised, so
the same examples run everywhere. The invariants are written out in each test's docstring.
These tests extend, and do not repeat, the property tests of test_fuzzy_sets.py (embedded
Gaussians inside the FOU), test_fuzzy_reduction.py (interval widening and collapse on single
cases) and test_kinematics.py (rigid-motion invariance of the separation-bearing geometry).
"""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from formation import constants
from formation.fuzzy import (
    TYPE_REDUCTION_METHODS,
    GaussianSet,
    IT2GaussianSet,
    IT2GaussianStdSet,
    IT2TrapezoidalSet,
    IT2TriangularSet,
    TrapezoidalSet,
    TriangularSet,
    firing_interval,
    gaussian,
    nie_tan,
    paper_flc,
    trapezoidal,
    type_reduce,
    uncertainty_bounds,
    wu_mendel,
)
from formation.kinematics import unicycle_step, wrap_angle
from formation.world import World, disc_clearance, point_in_obstacle, ray_cast, swept_disc_toi

SEEDS = st.integers(0, 2**32 - 1)
FEW = settings(max_examples=25)
SOME = settings(max_examples=40)


# --- membership functions ---------------------------------------------------------------------


@SOME
@given(seed=SEEDS)
def test_gaussian_is_bounded_symmetric_and_unimodal(cases, seed):
    """Invariants of ``gaussian(x, mean=m, sigma=s)`` on 500 points per example.

    - bounds: ``0 <= mu(x) <= 1``, and ``mu(m) = 1``;
    - symmetry: ``mu(m + d) = mu(m - d)``;
    - monotonicity: non-decreasing left of ``m``, non-increasing right of it;
    - reference: ``-2 s^2 log mu(x) = (x - m)^2`` (the Gaussian's definition, checked
      through the logarithm where ``mu > 1e-300``).
    """
    rng = np.random.default_rng(seed)
    m, s = rng.uniform(-100, 100), rng.uniform(0.05, 50)
    d = np.sort(rng.uniform(0, 6 * s, 500))
    right, left = gaussian(m + d, mean=m, sigma=s), gaussian(m - d, mean=m, sigma=s)
    assert np.all((right >= 0) & (right <= 1))
    assert gaussian(m, mean=m, sigma=s) == 1.0
    assert_allclose(left, right, rtol=1e-12, atol=1e-300)
    assert np.all(np.diff(right) <= 0)
    ok = right > 1e-300
    assert_allclose(-2 * s * s * np.log(right[ok]), d[ok] ** 2, rtol=1e-9, atol=1e-9)
    cases.add("membership", 3 * d.size)


@SOME
@given(seed=SEEDS)
def test_trapezoid_plateau_support_and_slopes(cases, seed):
    """Invariants of ``trapezoidal`` and ``TriangularSet`` on 600 points per example.

    - bounds: ``0 <= mu <= height``; ``mu = height`` on ``[b, c]``; ``mu = 0`` outside
      ``(a, d)``;
    - monotonicity: non-decreasing up to ``b``, non-increasing from ``c``;
    - reference: ``numpy.interp`` through the four corners (an independent piecewise-linear
      interpolant); a triangle is the trapezoid with ``b = c``.
    """
    rng = np.random.default_rng(seed)
    a, b, c, d = np.sort(rng.uniform(-50, 50, 4))
    d += 1e-3  # a non-empty support
    h = rng.uniform(0.1, 1.0)
    x = np.sort(rng.uniform(a - 20, d + 20, 600))
    mu = trapezoidal(x, a=a, b=b, c=c, d=d, height=h)
    assert np.all((mu >= 0) & (mu <= h))
    assert np.all(mu[(x >= b) & (x <= c)] == h)
    assert np.all(mu[(x <= a) | (x >= d)] == 0)
    assert np.all(np.diff(mu[x <= b]) >= -1e-15) and np.all(np.diff(mu[x >= c]) <= 1e-15)
    assert_allclose(mu, np.interp(x, [a, b, c, d], [0, h, h, 0]), atol=1e-12)
    tri = TriangularSet(a, b, d).membership(x)
    assert_allclose(tri, np.interp(x, [a, b, d], [0, 1, 0]), atol=1e-12)
    cases.add("membership", 2 * x.size)


def _it2_sets(rng):
    m = rng.uniform(-10, 10)
    half, s = rng.uniform(0, 3), rng.uniform(0.2, 5)
    s1 = rng.uniform(0.2, 5)
    a, b, c, d = np.sort(rng.uniform(-10, 10, 4))
    d += 0.5
    shrink = rng.uniform(0, 1) * min(b - a, d - c)  # the lower support inside the upper one
    lower = (a + shrink, b, c, d - shrink)
    return [
        IT2GaussianSet(m - half, m + half, s),
        IT2GaussianStdSet(m, s1, s1 + rng.uniform(0, 3)),
        IT2TrapezoidalSet((a, b, c, d), lower, rng.uniform(0.2, 1)),
        IT2TriangularSet(
            (a, (a + d) / 2, d), (lower[0], (a + d) / 2, lower[3]), rng.uniform(0.2, 1)
        ),
    ]


@SOME
@given(seed=SEEDS)
def test_it2_sets_lower_never_exceeds_upper(cases, seed):
    """Invariants of every IT2 set kind on 400 points per example.

    - bounds: ``0 <= lower(x) <= upper(x) <= 1`` (a footprint of uncertainty);
    - shape rule: ``interval(x)`` has shape ``x.shape + (2,)`` and stacks lower, upper;
    - IT2 Gaussian with uncertain mean: ``upper = 1`` on ``[c1, c2]``, and ``upper`` (resp.
      ``lower``) is the larger (resp. smaller) of the two end Gaussians outside it (Mendel
      2001, Eq. 3-10, written with :func:`gaussian` as the reference);
    - symmetry: the Gaussian kinds are symmetric about their centre.
    """
    rng = np.random.default_rng(seed)
    x = rng.uniform(-25, 25, (4, 100))
    for s in _it2_sets(rng):
        lo, up = s.lower(x), s.upper(x)
        assert np.all((lo >= 0) & (lo <= up + 1e-15) & (up <= 1))
        iv = s.interval(x)
        assert iv.shape == (*x.shape, 2)
        assert_allclose(iv[..., 0], lo) and assert_allclose(iv[..., 1], up)
        cases.add("membership", x.size)
    g = _it2_sets(np.random.default_rng(seed))[0]
    e1, e2 = gaussian(x, mean=g.c1, sigma=g.sigma), gaussian(x, mean=g.c2, sigma=g.sigma)
    inside = (x >= g.c1) & (x <= g.c2)
    assert np.all(g.upper(x)[inside] == 1)
    assert_allclose(g.upper(x)[~inside], np.maximum(e1, e2)[~inside], rtol=1e-12)
    assert_allclose(g.lower(x), np.minimum(e1, e2), rtol=1e-12, atol=1e-300)
    centre = (g.c1 + g.c2) / 2
    assert_allclose(g.upper(2 * centre - x), g.upper(x), rtol=1e-9, atol=1e-300)
    assert_allclose(g.lower(2 * centre - x), g.lower(x), rtol=1e-9, atol=1e-300)


@SOME
@given(seed=SEEDS)
def test_type1_sets_are_their_own_interval(cases, seed):
    """A type-1 set is an IT2 set with no FOU: ``lower = upper = membership`` (500 points)."""
    rng = np.random.default_rng(seed)
    a, b, c, d = np.sort(rng.uniform(-10, 10, 4)) + np.array([0, 0.1, 0.2, 0.3])
    x = rng.uniform(-15, 15, 125)
    for s in (GaussianSet(a, rng.uniform(0.1, 4)), TrapezoidalSet(a, b, c, d),
              TriangularSet(a, b, d), GaussianSet(d, 1.0)):  # fmt: skip
        mu = s.membership(x)
        assert np.array_equal(s.lower(x), mu) and np.array_equal(s.upper(x), mu)
        cases.add("membership", x.size)


# --- firing intervals -----------------------------------------------------------------------


@SOME
@given(seed=SEEDS, m=st.integers(1, 9), p=st.integers(1, 4))
def test_firing_interval_bounds_order_and_references(cases, seed, m, p):
    """Invariants of ``firing_interval`` on a batch of 64 inputs x M rules x p antecedents.

    - shape rule: ``(..., M, p)`` grades give ``(..., M)`` strengths;
    - bounds and order: ``0 <= f_lower <= f_upper <= 1``;
    - references: the product t-norm equals ``numpy.prod`` and the minimum ``numpy.min``
      over the antecedent axis; product <= minimum;
    - monotonicity: raising every grade never lowers a firing strength.
    """
    rng = np.random.default_rng(seed)
    lower = rng.uniform(0, 1, (64, m, p)) ** rng.uniform(0.2, 3)
    upper = lower + (1 - lower) * rng.uniform(0, 1, lower.shape)
    fl, fu = firing_interval(lower, upper, t_norm="product")
    assert fl.shape == fu.shape == (64, m)
    assert np.all((fl >= 0) & (fl <= fu) & (fu <= 1))
    assert_allclose(fl, np.prod(lower, axis=-1), rtol=1e-13)
    assert_allclose(fu, np.prod(upper, axis=-1), rtol=1e-13)
    ml, mu = firing_interval(lower, upper, t_norm="minimum")
    assert np.array_equal(ml, lower.min(-1)) and np.array_equal(mu, upper.min(-1))
    assert np.all(fl <= ml + 1e-15) and np.all(fu <= mu + 1e-15)
    fl2, fu2 = firing_interval(lower, np.minimum(upper * 1.1, 1.0))
    assert np.all(fu2 >= fu) and np.array_equal(fl2, fl)
    cases.add("firing", 2 * fl.size)


# --- type reduction -------------------------------------------------------------------------


def _corner_oracle(y_left, y_right, f_lower, f_upper):
    """The exact [yl, yr] by brute force over all 2**M corner firings, vectorised over cases.

    A ratio of linear forms over a box takes its extremes at corners (Mendel 2001, Sec. 9.5),
    so min/max over the corners is the exact answer. Corners with no firing at all are
    skipped (they would divide by zero).
    """
    m = y_left.shape[-1]
    corners = np.array(list(itertools.product((0, 1), repeat=m)), dtype=bool)  # (2**M, M)
    f = np.where(corners[:, None, :], f_upper[None], f_lower[None])  # (2**M, n, M)
    total = f.sum(-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        left = np.where(total > 0, (f * y_left).sum(-1) / total, np.inf)
        right = np.where(total > 0, (f * y_right).sum(-1) / total, -np.inf)
    return left.min(0), right.max(0)


@settings(max_examples=30)
@given(seed=SEEDS, m=st.integers(1, 9), ties=st.booleans())
def test_every_type_reducer_equals_the_corner_search(cases, seed, m, ties):
    """Every exact reducer of ``type_reduce`` on 200 cases of M rules per example.

    - reference: ``[yl, yr]`` equals the brute-force search over the ``2**M`` corners
      (written here, independent of the package), to 1e-9 of the output range, for every
      method in ``TYPE_REDUCTION_METHODS``;
    - bounds: ``min y_left <= yl <= yr <= max y_right`` over the rules that fire;
    - order invariance: permuting the rules changes nothing;
    - shape rule: ``(n, M)`` inputs give ``(n,)`` outputs.
    Some examples draw tied centroids and zero-width intervals (``ties``), and firing strengths
    spread over many orders of magnitude.
    """
    rng = np.random.default_rng(seed)
    n = 200
    y = rng.uniform(-50, 50, (n, m))
    if ties:
        y = np.round(y / 25) * 25
    width = rng.uniform(0, 10, (n, m)) * (rng.random((n, m)) < 0.8)
    fu = rng.uniform(0, 1, (n, m)) ** rng.uniform(1, 12)
    fl = fu * rng.uniform(0, 1, (n, m)) * (rng.random((n, m)) < 0.9)
    fu[:, 0] = np.maximum(fu[:, 0], 1e-6)  # at least one rule fires in every case
    yl_ref, yr_ref = _corner_oracle(y, y + width, fl, fu)
    perm = rng.permutation(m)
    for method in TYPE_REDUCTION_METHODS:
        yl, yr = type_reduce(y, y + width, fl, fu, method=method)
        assert yl.shape == yr.shape == (n,)
        assert_allclose(yl, yl_ref, atol=1e-9, err_msg=method)
        assert_allclose(yr, yr_ref, atol=1e-9, err_msg=method)
        assert np.all(yl <= yr + 1e-12)
        yl_p, yr_p = type_reduce(y[:, perm], (y + width)[:, perm], fl[:, perm], fu[:, perm],
                                 method=method)  # fmt: skip
        assert_allclose(yl_p, yl, atol=1e-9) and assert_allclose(yr_p, yr, atol=1e-9)
        cases.add("type-reduction", 2 * n)
    fires = fu > 0
    lo = np.where(fires, y, np.inf).min(-1)
    hi = np.where(fires, y + width, -np.inf).max(-1)
    assert np.all((lo - 1e-9 <= yl_ref) & (yr_ref <= hi + 1e-9))


@FEW
@given(seed=SEEDS, m=st.integers(2, 8))
def test_approximate_reducers_respect_their_bounds(cases, seed, m):
    """The closed-form approximations against the exact interval, 300 cases per example.

    - Wu-Mendel (2002) uncertainty bounds bracket each exact end,
      ``yl_low <= yl <= yl_high`` and ``yr_low <= yr <= yr_high``, and the Wu-Mendel
      approximation lies inside them;
    - Nie-Tan: its crisp output lies inside the hull ``[min y_left, max y_right]`` of the
      firing rules, and equals the exact midpoint when every interval is a point and the
      firing is type-1 (``f_lower = f_upper``).
    """
    rng = np.random.default_rng(seed)
    n = 300
    y = np.sort(rng.uniform(-20, 20, (n, m)), axis=-1)
    width = rng.uniform(0, 5, (n, m))
    fu = rng.uniform(0.05, 1, (n, m))
    fl = fu * rng.uniform(0, 1, (n, m))
    yl, yr = type_reduce(y, y + width, fl, fu, method="switch")
    yl_low, yl_high, yr_low, yr_high = uncertainty_bounds(y, y + width, fl, fu)
    tol = 1e-9
    assert np.all((yl_low <= yl + tol) & (yl <= yl_high + tol))
    assert np.all((yr_low <= yr + tol) & (yr <= yr_high + tol))
    wl, wr = wu_mendel(y, y + width, fl, fu)
    assert np.all((yl_low - tol <= wl) & (wl <= yl_high + tol))
    assert np.all((yr_low - tol <= wr) & (wr <= yr_high + tol))
    crisp = nie_tan(y, y + width, fl, fu)
    assert np.all((crisp >= y.min(-1) - tol) & (crisp <= (y + width).max(-1) + tol))
    assert_allclose(nie_tan(y, y, fu, fu), np.average(y, weights=fu, axis=-1), rtol=1e-12)
    cases.add("type-reduction", 4 * n)


# --- the systems' infer ---------------------------------------------------------------------


@FEW
@given(seed=SEEDS, kind=st.sampled_from(["it2", "t1-8", "t1-27"]),
       t_norm=st.sampled_from(["product", "minimum"]))  # fmt: skip
def test_paper_systems_infer_bounds_shapes_and_batching(cases, seed, kind, t_norm):
    """Invariants of the paper's systems' ``infer`` on 400 readings per example.

    - shape rule: ``(..., 3)`` readings give ``(..., 2)`` outputs, for any leading shape, and
      a batch equals the same inputs reshaped (batched inference is elementwise);
    - bounds: every output is finite and inside its variable's domain;
    - IT2 only: the crisp output is the midpoint of the type-reduced interval ``[yl, yr]``
      (Eq. 23) and ``yl <= yr``;
    - clipping: ``out_of_domain="clip"`` equals inferring the clipped input.
    """
    rng = np.random.default_rng(seed)
    system = paper_flc(kind, t_norm=t_norm)
    x = rng.uniform(0, constants.SENSOR_MAX_RANGE_PX, (4, 100, 3))
    y = system.infer(x)
    assert y.shape == (4, 100, 2)
    assert_allclose(system.infer(x.reshape(-1, 3)).reshape(y.shape), y, rtol=0, atol=1e-12)
    assert np.isfinite(y).all()
    for o, var in enumerate(system.outputs):
        assert np.all((y[..., o] >= var.domain[0] - 1e-9) & (y[..., o] <= var.domain[1] + 1e-9))
    if kind == "it2":
        iv = system.intervals(x)
        assert np.all(iv[..., 0] <= iv[..., 1] + 1e-12)
        assert_allclose(y, iv.mean(-1), rtol=1e-12, atol=1e-12)
    wide = x * 1.5 - 50
    low = np.array([v.domain[0] for v in system.inputs])
    high = np.array([v.domain[1] for v in system.inputs])
    assert_allclose(system.infer(wide, out_of_domain="clip"),
                    system.infer(np.clip(wide, low, high)), rtol=0, atol=0)  # fmt: skip
    cases.add("infer", 2 * x[..., 0].size)


# --- kinematics -----------------------------------------------------------------------------


@SOME
@given(seed=SEEDS)
def test_wrap_angle_range_idempotence_and_congruence(cases, seed):
    """``wrap_angle`` on 1000 angles per example, up to 1e4 rad.

    - bounds: the result lies in ``[-pi, pi]``;
    - congruence: it differs from the input by a multiple of ``2 pi``;
    - idempotence: wrapping twice changes nothing; ``cos`` and ``sin`` are unchanged.
    """
    rng = np.random.default_rng(seed)
    a = rng.uniform(-1e4, 1e4, 1000) * rng.choice([1e-3, 1, 1], 1000)
    w = wrap_angle(a)
    assert np.all((w >= -np.pi) & (w <= np.pi))
    k = (a - w) / (2 * np.pi)
    assert_allclose(k, np.round(k), atol=1e-9)
    assert_allclose(wrap_angle(w), w, atol=1e-15)
    assert_allclose(np.cos(w), np.cos(a), atol=1e-9) and assert_allclose(np.sin(w), np.sin(a),
                                                                          atol=1e-9)  # fmt: skip
    cases.add("kinematics", a.size)


@SOME
@given(seed=SEEDS)
def test_unicycle_step_semigroup_speed_and_turn(cases, seed):
    """``unicycle_step`` on 500 poses per example with constant ``(v, omega)``.

    - semigroup: two steps of ``dt/2`` equal one step of ``dt`` (the arc is exact);
    - zero time: ``dt = 0`` leaves the pose unchanged;
    - speed: the chord is no longer than the arc, ``|dp| <= |v| dt``, with equality for
      ``omega = 0``;
    - turn: the heading changes by ``omega dt`` (modulo ``2 pi``);
    - reference: integrating ``(v cos theta, v sin theta)`` by the midpoint rule on 1000
      sub-steps gives the same end point, to 1e-5 px per px travelled.
    """
    rng = np.random.default_rng(seed)
    n = 500
    pose = np.column_stack([rng.uniform(-500, 500, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
    v = rng.uniform(-20, 20, n)
    w = rng.uniform(-3, 3, n) * (rng.random(n) < 0.9)
    dt = rng.uniform(0.01, 2.0, n)
    one = unicycle_step(pose, v=v, omega=w, dt=dt)
    half = unicycle_step(pose, v=v, omega=w, dt=dt / 2)
    two = unicycle_step(half, v=v, omega=w, dt=dt / 2)
    assert_allclose(two[:, :2], one[:, :2], atol=1e-9)
    assert_allclose(wrap_angle(two[:, 2] - one[:, 2]), 0, atol=1e-12)
    assert_allclose(unicycle_step(pose, v=v, omega=w, dt=0.0), pose, atol=0)
    chord = np.hypot(*(one[:, :2] - pose[:, :2]).T)
    assert np.all(chord <= np.abs(v) * dt * (1 + 1e-12) + 1e-12)
    straight = w == 0
    assert_allclose(chord[straight], (np.abs(v) * dt)[straight], rtol=1e-12, atol=1e-10)
    assert_allclose(wrap_angle(one[:, 2] - pose[:, 2] - w * dt), 0, atol=1e-9)
    k = 1000  # midpoint rule on the heading: x' = v cos(theta0 + w s)
    s = (np.arange(k) + 0.5) / k
    th = pose[:, 2, None] + w[:, None] * dt[:, None] * s
    ref = pose[:, :2] + (v * dt)[:, None] * np.stack([np.cos(th).mean(-1),
                                                      np.sin(th).mean(-1)], -1)  # fmt: skip
    assert_allclose(one[:, :2], ref, atol=1e-5 * (1 + np.abs(v * dt)).max())
    cases.add("kinematics", 5 * n)


# --- worlds: clearance, ray casting, swept collisions ---------------------------------------


def _random_world(rng):
    """A 300 x 200 px world with random circles, rotated rectangles and thin walls."""
    circles = np.column_stack([rng.uniform(30, 270, 3), rng.uniform(30, 170, 3),
                               rng.uniform(5, 25, 3)])  # fmt: skip
    polygons = []
    for _ in range(2):
        c, (w, h), a = rng.uniform([40, 40], [260, 160]), rng.uniform(5, 40, 2), rng.uniform(0, 3)
        corners = np.array([[-w, -h], [w, -h], [w, h], [-w, h]]) / 2
        rot = np.array([[np.cos(a), np.sin(a)], [-np.sin(a), np.cos(a)]])
        polygons.append(corners @ rot + c)
    walls = [rng.uniform([10, 10], [290, 190], (rng.integers(2, 4), 2)) for _ in range(2)]
    return World(name="random", description="", width=300.0, height=200.0, px_per_cm=1.8,
                 start=[0.0, 0.0, 0.0], target=[1.0, 1.0], target_radius=1.0,
                 walls=tuple(walls), circles=circles, polygons=tuple(polygons))  # fmt: skip


def _free_points(world, rng, n, margin):
    p = rng.uniform([0, 0], [world.width, world.height], (4 * n, 2))
    return p[disc_clearance(world, p, radius=0.0) > margin][:n]


@FEW
@given(seed=SEEDS)
def test_disc_clearance_is_1_lipschitz_and_signs_the_inside(cases, seed):
    """``disc_clearance`` on 1000 point pairs per example in a random world.

    - Lipschitz: ``|c(p) - c(q)| <= |p - q|`` (a signed distance moves no faster than the
      point);
    - radius: ``c(p; r) = c(p; 0) - r``;
    - sign: points inside a solid obstacle have ``c(p; 0) < 0``.
    """
    rng = np.random.default_rng(seed)
    w = _random_world(rng)
    p = rng.uniform([0, 0], [300, 200], (1000, 2))
    q = p + rng.normal(0, 5, p.shape)
    cp, cq = disc_clearance(w, p, radius=0.0), disc_clearance(w, q, radius=0.0)
    assert np.all(np.abs(cp - cq) <= np.hypot(*(p - q).T) + 1e-9)
    assert_allclose(disc_clearance(w, p, radius=7.5), cp - 7.5, atol=1e-12)
    assert np.all(cp[point_in_obstacle(w, p)] <= 0)
    cases.add("geometry", 3 * len(p))


@settings(max_examples=12)
@given(seed=SEEDS, radius=st.sampled_from([0.0, 3.0, constants.ROBOT_RADIUS_PX]))
def test_ray_cast_hits_geometry_and_the_way_is_free(cases, seed, radius):
    """``ray_cast`` in a random world, 200 rays per example, disc radius 0, 3 or 17.5 px.

    - bounds: ``0 <= t <= max_range``;
    - on geometry: a disc of the radius at the hit point touches the world,
      ``|clearance| < 1e-6`` (reference: :func:`disc_clearance`, a separate code path);
    - free way: a disc at 100 points before the hit has clearance ``>= -1e-9``;
    - monotonicity: a larger disc never travels further; a shorter ``max_range`` caps.
    """
    rng = np.random.default_rng(seed)
    w = _random_world(rng)
    p = _free_points(w, rng, 200, radius + 2.5)
    ang = rng.uniform(-np.pi, np.pi, len(p))
    t = ray_cast(w, p, ang, radius=radius)
    assert np.all((t >= 0) & np.isfinite(t))
    d = np.stack([np.cos(ang), np.sin(ang)], -1)
    assert_allclose(disc_clearance(w, p + t[:, None] * d, radius=radius), 0, atol=1e-6)
    frac = np.linspace(0, 1, 100, endpoint=False)[:, None]
    march = p + (frac * np.maximum(t - 1e-7, 0))[..., None] * d
    assert np.all(disc_clearance(w, march, radius=radius) >= -1e-9)
    assert np.all(ray_cast(w, p, ang, radius=radius + 2.0) <= t + 1e-9)
    assert_allclose(ray_cast(w, p, ang, radius=radius, max_range=20.0), np.minimum(t, 20.0))
    cases.add("ray-cast", 4 * len(p))


@settings(max_examples=12)
@given(seed=SEEDS)
def test_swept_disc_stops_at_first_contact(cases, seed):
    """``swept_disc_toi`` for 200 robot-sized discs per example, moves up to 150 px.

    - bounds: ``0 <= tau <= 1``;
    - contact: for ``tau < 1`` the disc at ``start + tau move`` touches the world (clearance
      within 1e-6 of 0); for ``tau = 1`` the end is free;
    - no tunnelling: every sampled disc along ``[0, tau)`` is free, whatever the move length
      (thin walls included);
    - reference: ``tau |move|`` equals ``ray_cast`` with the disc's radius, capped at the move.
    """
    rng = np.random.default_rng(seed)
    w = _random_world(rng)
    r = constants.ROBOT_RADIUS_PX
    p = _free_points(w, rng, 200, r + 0.5)
    move = rng.normal(0, 1, p.shape) * rng.uniform(0, 150, (len(p), 1))
    tau = swept_disc_toi(w, p, p + move, radius=r)
    assert np.all((tau >= 0) & (tau <= 1))
    end = disc_clearance(w, p + tau[:, None] * move, radius=r)
    assert_allclose(end[tau < 1], 0, atol=1e-6)
    assert np.all(end[tau == 1] >= -1e-9)
    frac = np.linspace(0, 1, 100, endpoint=False)[:, None]
    length = np.hypot(*move.T)
    back = np.where(length > 0, 1e-7 / np.maximum(length, 1e-300), 0)
    march = p + (frac * np.maximum(tau - back, 0))[..., None] * move
    assert np.all(disc_clearance(w, march, radius=r) >= -1e-9)
    t = ray_cast(w, p, np.arctan2(move[:, 1], move[:, 0]), radius=r)
    assert_allclose(tau * length, np.minimum(t, length), atol=1e-9)
    cases.add("collision", 4 * len(p))


def test_property_case_budget_is_met(cases, request):
    """The property tests of this module checked at least 10,000 cases in this session.

    Runs last in the module (pytest keeps file order). When only some of the module's tests
    were selected (``-k``) the budget does not apply, and the test is skipped saying so.
    """
    mine = [i for i in request.session.items if getattr(i, "module", None) is request.module]
    if len(mine) < sum(name.startswith("test_") for name in vars(request.module)):
        pytest.skip("only part of the property tests was selected: no budget to check")
    assert cases.total >= 10_000, f"only {cases.total} property cases checked"
