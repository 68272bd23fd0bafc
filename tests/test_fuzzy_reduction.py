"""Tests of formation.fuzzy.reduction: every type reducer against the exhaustive search.

References: the search over all 2**M corner firing patterns (slow and obviously correct),
Mendel (2001) Example 9-4 for centroids, pyit2fls's pure-Python KM and EIASC, and properties
that hold for any interval weighted average.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.testing import assert_allclose

from formation.fuzzy.reduction import (
    centroid,
    karnik_mendel_trace,
    midpoint,
    nie_tan,
    type_reduce,
    uncertainty_bounds,
    wu_mendel,
)
from formation.fuzzy.sets import IT2GaussianSet

EXACT = ["km", "ekm", "eiasc", "switch"]


def _random_cases(rng, n, m):
    """``n`` cases of ``m`` rules mixing every degeneracy: ties, zero widths, zero firing."""
    ties = rng.random(n) < 0.4  # consequents on a small integer lattice: many exact ties
    y_left = np.where(ties[:, None], rng.integers(-2, 3, (n, m)), rng.uniform(-10, 10, (n, m)))
    width = np.where(rng.random((n, m)) < 0.3, 0.0, rng.uniform(0, 3, (n, m)))
    width = np.where(ties[:, None], np.round(width), width)
    f_upper = rng.uniform(0, 1, (n, m))
    spread = rng.random(n) < 0.2  # strengths spanning 80 orders of magnitude: rounding traps
    f_upper[spread] *= 10.0 ** rng.integers(-80, 1, (spread.sum(), m))
    f_upper[rng.random((n, m)) < 0.2] = 0.0  # rules that do not fire
    f_lower = f_upper * rng.uniform(0, 1, (n, m))
    f_lower[rng.random((n, m)) < 0.3] = 0.0  # zero lower firing, rule by rule
    f_lower[rng.random(n) < 0.2] = 0.0  # ... and for every rule of a case
    same = rng.random(n) < 0.15
    f_lower[same] = f_upper[same]  # zero-width firing intervals
    dead = ~np.any(f_upper > 0, axis=1)
    f_upper[dead, 0] = 0.5  # one rule at least fires (the fallback is tested on its own)
    return y_left, y_left + width, f_lower, f_upper


@pytest.mark.parametrize("m", range(1, 13), ids=lambda m: f"M={m}")
def test_type_reduce_equals_exhaustive_search(m, rng):
    cases = _random_cases(rng, 400, m)
    yl_ref, yr_ref = type_reduce(*cases, method="exhaustive")
    for method in EXACT:
        yl, yr = type_reduce(*cases, method=method)
        assert_allclose(yl, yl_ref, rtol=0, atol=1e-12, err_msg=f"{method} yl, M={m}")
        assert_allclose(yr, yr_ref, rtol=0, atol=1e-12, err_msg=f"{method} yr, M={m}")


def test_exhaustive_search_brackets_every_corner(rng):
    # The reference itself: every random firing vector gives an average inside [yl, yr].
    y_left, y_right, f_lower, f_upper = _random_cases(rng, 200, 6)
    yl, yr = type_reduce(y_left, y_right, f_lower, f_upper, method="exhaustive")
    for _ in range(50):
        f = f_lower + (f_upper - f_lower) * rng.random(f_lower.shape)
        ok = f.sum(axis=1) > 0
        avg_l = (y_left * f).sum(axis=1)[ok] / f.sum(axis=1)[ok]
        avg_r = (y_right * f).sum(axis=1)[ok] / f.sum(axis=1)[ok]
        assert np.all(avg_l >= yl[ok] - 1e-12) and np.all(avg_r <= yr[ok] + 1e-12)


@pytest.mark.parametrize("method", [*EXACT, "exhaustive"])
def test_type_reduce_returns_fallback_when_no_rule_fires(method):
    y = np.array([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0]])
    f_upper = np.array([[0.0, 0.0, 0.0], [0.2, 0.0, 0.4]])
    yl, yr = type_reduce(y, y, np.zeros_like(y), f_upper, method=method, fallback=-7.0)
    assert yl[0] == yr[0] == -7.0
    assert yl[1] == pytest.approx(1.0) and yr[1] == pytest.approx(3.0)
    yl, yr = type_reduce(y, y, np.zeros_like(y), f_upper, method=method)
    assert np.isnan(yl[0]) and np.isnan(yr[0])


def test_type_reduce_broadcasts(rng):
    y_left = np.sort(rng.uniform(0, 10, 5))
    f_upper = rng.uniform(0.5, 1.0, (3, 4, 5))
    yl, yr = type_reduce(y_left, y_left + 1.0, 0.5 * f_upper, f_upper)
    assert yl.shape == yr.shape == (3, 4)
    for i in np.ndindex(3, 4):
        one = type_reduce(y_left, y_left + 1.0, 0.5 * f_upper[i], f_upper[i], method="exhaustive")
        assert_allclose([yl[i], yr[i]], one, atol=1e-12)


def _case_strategy(max_rules=8):
    return st.integers(1, max_rules).flatmap(
        lambda m: st.tuples(
            arrays(float, m, elements=st.floats(-100, 100)),
            arrays(float, m, elements=st.floats(0, 10)),
            # Subnormal weights are excluded: numpy's own reference average loses them.
            arrays(float, m, elements=st.floats(0, 1, allow_subnormal=False)),
            arrays(float, m, elements=st.floats(0, 1, allow_subnormal=False)),
            arrays(float, m, elements=st.floats(0, 1, allow_subnormal=False)),
            st.sampled_from(EXACT),
        )
    )


@settings(max_examples=150, deadline=None)
@given(_case_strategy())
def test_type_reduce_interval_properties(case):
    y, width, a, b, c, method = case
    f_upper = np.maximum(a, b)
    f_lower = np.minimum(a, b)
    if not np.any(f_upper > 0):
        f_upper[0] = 1.0
    y_left, y_right = y, y + width
    yl, yr = type_reduce(y_left, y_right, f_lower, f_upper, method=method)
    fires = f_upper > 0
    tol = 1e-9
    assert yl <= yr + tol
    assert y_left[fires].min() - tol <= yl and yr <= y_right[fires].max() + tol
    # Widening the firing intervals (lower down, upper up) never shrinks [yl, yr].
    yl_w, yr_w = type_reduce(y_left, y_right, f_lower * c, f_upper + c, method=method)
    assert yl_w <= yl + tol and yr_w >= yr - tol
    # Collapsing them (lower = upper = any point inside) gives the type-1 weighted average.
    f = f_lower + c * (f_upper - f_lower)
    if f.sum() > 0:
        yl_c, yr_c = type_reduce(y_left, y_right, f, f, method=method)
        assert yl_c == pytest.approx(np.average(y_left, weights=f), abs=1e-9)
        assert yr_c == pytest.approx(np.average(y_right, weights=f), abs=1e-9)


@pytest.mark.parametrize(
    ("c1", "c2", "expected"),
    [
        (4.5, 5.5, (4.49285, 5.50715)),
        (4.0, 6.0, (3.90697, 6.09303)),
        (3.5, 6.5, (3.15053, 6.84947)),
    ],
    ids=["means-4.5-5.5", "means-4-6", "means-3.5-6.5"],
)
@pytest.mark.parametrize("method", ["km", "ekm", "eiasc", "switch"])
def test_centroid_matches_mendel_example_9_4(c1, c2, expected, method):
    # Mendel (2001), Example 9-4: uncertain mean, sigma 1, x = linspace(0, 10, 101); the
    # book prints 5 decimals.
    s, x = IT2GaussianSet(c1, c2, 1.0), np.linspace(0.0, 10.0, 101)
    cl, cr = centroid(x, s.lower(x), s.upper(x), method=method)
    assert_allclose([cl, cr], expected, atol=5e-6)


def test_centroid_matches_pyit2fls(rng):
    pyit2fls = pytest.importorskip("pyit2fls")
    x = np.linspace(-180.0, 180.0, 1001)
    for _ in range(10):
        mean, half, sigma = rng.uniform(-180, 180), rng.uniform(0, 40), rng.uniform(20, 100)
        s = IT2GaussianSet(mean - half, mean + half, sigma)
        theirs = pyit2fls.IT2FS_Gaussian_UncertMean(x, [mean, 2 * half, sigma, 1.0])
        ref_km = pyit2fls.Centroid(theirs, pyit2fls.KM_algorithm, x)
        ref_eiasc = pyit2fls.Centroid(theirs, pyit2fls.EIASC_algorithm, x)
        ours = centroid(x, s.lower(x), s.upper(x))
        assert_allclose(ours, ref_km, atol=1e-9)
        assert_allclose(ours, ref_eiasc, atol=1e-9)


def test_centroid_is_batched_and_rejects_an_empty_set():
    x = np.linspace(0.0, 10.0, 101)
    sets = [IT2GaussianSet(c - 0.5, c + 0.5, 1.0) for c in (3.0, 5.0, 7.0)]
    lower = np.stack([s.lower(x) for s in sets])
    upper = np.stack([s.upper(x) for s in sets])
    cl, cr = centroid(x, lower, upper)
    for i, s in enumerate(sets):
        assert_allclose([cl[i], cr[i]], centroid(x, s.lower(x), s.upper(x)), atol=1e-13)
    with pytest.raises(ValueError, match="`upper` is zero"):
        centroid(x, np.zeros(101), np.zeros(101))


def test_uncertainty_bounds_contain_the_exact_interval(rng):
    for m in (1, 2, 5, 9):
        cases = _random_cases(rng, 500, m)
        yl, yr = type_reduce(*cases, method="switch")
        yl_low, yl_high, yr_low, yr_high = uncertainty_bounds(*cases)
        tol = 1e-10
        assert np.all(yl_low <= yl + tol) and np.all(yl <= yl_high + tol), f"M={m}"
        assert np.all(yr_low <= yr + tol) and np.all(yr <= yr_high + tol), f"M={m}"
        approx_l, approx_r = wu_mendel(*cases)
        assert np.all(np.abs(approx_l - yl) <= 0.5 * (yl_high - yl_low) + tol)
        assert np.all(np.abs(approx_r - yr) <= 0.5 * (yr_high - yr_low) + tol)


def test_uncertainty_bounds_are_tight_without_uncertainty(rng):
    # Zero-width firing intervals: all four bounds are the weighted average itself.
    y = rng.uniform(-5, 5, (100, 6))
    f = rng.uniform(0.1, 1, (100, 6))
    bounds = uncertainty_bounds(y, y, f, f)
    for b in bounds:
        assert_allclose(b, np.average(y, axis=1, weights=f), atol=1e-12)


def test_nie_tan_lies_inside_the_interval(rng):
    for m in (1, 3, 8):
        cases = _random_cases(rng, 500, m)
        yl, yr = type_reduce(*cases, method="switch")
        y = nie_tan(*cases)
        assert np.all((yl - 1e-12 <= y) & (y <= yr + 1e-12))


def test_karnik_mendel_trace_ends_at_the_exact_interval(rng):
    y_left, y_right, f_lower, f_upper = (a[0] for a in _random_cases(rng, 1, 8))
    trace = karnik_mendel_trace(y_left, y_right, f_lower, f_upper)
    yl, yr = type_reduce(y_left, y_right, f_lower, f_upper, method="exhaustive")
    left, right = trace[trace.end == "left"], trace[trace.end == "right"]
    assert left.y.iloc[-1] == pytest.approx(float(yl), abs=1e-12)
    assert right.y.iloc[-1] == pytest.approx(float(yr), abs=1e-12)
    # KM is monotone: yl never rises and yr never falls after the first step (Mendel 2001).
    assert np.all(np.diff(left.y.to_numpy()[1:]) <= 1e-12)
    assert np.all(np.diff(right.y.to_numpy()[1:]) >= -1e-12)


def test_midpoint_is_eq_23():
    assert_allclose(midpoint([1.0, -2.0], [3.0, 2.0]), [2.0, 0.0])


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        (([1.0, 2.0], [1.0, 2.0], [0.1, np.nan], [0.2, 0.3]), {}, "`f_lower` must be finite"),
        (([1.0, 2.0], [1.0, 2.0], [0.5, 0.1], [0.2, 0.3]), {}, "`f_lower` must not exceed"),
        (([1.0, 2.0], [1.0, 2.0], [-0.1, 0.1], [0.2, 0.3]), {}, "non-negative"),
        (([1.0, 2.0], [0.0, 2.0], [0.1, 0.1], [0.2, 0.3]), {}, "`y_left` must not exceed"),
        (([1.0, 2.0], [1.0, 2.0, 3.0], [0.1, 0.1], [0.2, 0.3]), {}, "broadcast"),
        ((1.0, 1.0, 0.1, 0.2), {}, "last axis"),
        (([1.0], [1.0], [0.1], [0.2]), {"method": "nt"}, "`method` must be one of"),
        (
            (np.zeros(21), np.zeros(21), np.zeros(21), np.ones(21)),
            {"method": "exhaustive"},
            "at most 20",
        ),
    ],
    ids=["nan", "lower-above-upper", "negative", "y-order", "shapes", "scalar", "method", "2**21"],
)
def test_type_reduce_rejects_bad_input(args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        type_reduce(*args, **kwargs)


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        (([0.0, 1.0], [0.5, 0.5], [0.4, 0.6]), {}, "`lower` must not exceed `upper`"),
        (([0.0, np.nan], [0.1, 0.1], [0.4, 0.6]), {}, "`x` must be finite"),
        (([0.0, 1.0], [0.1, 0.1], [0.4, 0.6, 0.7]), {}, "broadcast"),
        (([0.0, 1.0], [0.1, 0.1], [0.4, 0.6]), {"method": "exhaustive"}, "`method`"),
    ],
    ids=["lower-above-upper", "nan", "shapes", "method"],
)
def test_centroid_rejects_bad_input(args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        centroid(*args, **kwargs)


@pytest.mark.parametrize("fallback", ["abc", None, [0.0], True])
def test_fallback_must_be_a_number(fallback):
    with pytest.raises(ValueError, match="`fallback` must be a number"):
        type_reduce([0.0], [1.0], [0.5], [0.9], fallback=fallback)
