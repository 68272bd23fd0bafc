"""Tests of formation.fuzzy.sets against definitions written out independently and pyit2fls."""

import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.stats import norm

from formation.fuzzy.sets import (
    GaussianSet,
    IT2GaussianSet,
    IT2GaussianStdSet,
    IT2TrapezoidalSet,
    IT2TriangularSet,
    TrapezoidalSet,
    TriangularSet,
    gaussian,
    trapezoidal,
    triangular,
)


def _eq18_corrected(x, c1, c2, sigma):
    """Eq. 18 of the paper, piecewise as printed but with x - c (see errata F1)."""

    def n(c):
        return np.exp(-0.5 * ((x - c) / sigma) ** 2)

    upper = np.where(x < c1, n(c1), np.where(x > c2, n(c2), 1.0))
    lower = np.where(x <= 0.5 * (c1 + c2), n(c2), n(c1))
    return lower, upper


@pytest.mark.parametrize(
    ("c1", "c2", "sigma"),
    [(4.0, 6.0, 1.0), (-17.5, 17.5, 89.2), (282.5, 317.5, 165.6), (3.0, 3.0, 0.5)],
    ids=["mendel", "paper-near", "paper-far", "zero-fou"],
)
def test_it2_gaussian_set_matches_eq18_piecewise(c1, c2, sigma):
    # The grid hits c1, c2 and the midpoint exactly, where the pieces switch.
    x = np.unique(np.concatenate([np.linspace(c1 - 4 * sigma, c2 + 4 * sigma, 801), [c1, c2]]))
    lower, upper = _eq18_corrected(x, c1, c2, sigma)
    s = IT2GaussianSet(c1, c2, sigma)
    assert_allclose(s.upper(x), upper, rtol=1e-14, atol=0)
    assert_allclose(s.lower(x), lower, rtol=1e-14, atol=0)


def test_it2_gaussian_set_matches_pyit2fls():
    pyit2fls = pytest.importorskip("pyit2fls")
    x = np.linspace(-100.0, 400.0, 2001)
    s = IT2GaussianSet(-17.5, 17.5, 89.2)
    params = [s.c1, s.c2, s.sigma, 1.0]
    assert_allclose(s.upper(x), pyit2fls.gauss_uncert_mean_umf(x, params), rtol=1e-14)
    assert_allclose(s.lower(x), pyit2fls.gauss_uncert_mean_lmf(x, params), rtol=1e-14)


@settings(max_examples=200, deadline=None)
@given(
    centre=st.floats(-100, 100),
    half=st.floats(0, 20),
    sigma=st.floats(0.1, 50),
    x=st.floats(-300, 300),
)
def test_it2_gaussian_set_brackets_its_embedded_gaussians(centre, half, sigma, x):
    # Every Gaussian with a mean in [c1, c2] lies inside the FOU (Mendel 2001, Sec. 3.3).
    s = IT2GaussianSet(centre - half, centre + half, sigma)
    for mean in np.linspace(s.c1, s.c2, 7):
        g = norm.pdf(x, mean, sigma) * sigma * np.sqrt(2 * np.pi)
        assert s.lower(x) <= g * (1 + 1e-12) + 1e-300
        assert g <= s.upper(x) * (1 + 1e-12)


def test_gaussian_matches_scipy_normal_density():
    x = np.linspace(-5.0, 9.0, 57)
    expected = norm.pdf(x, 2.0, 1.5) * 1.5 * np.sqrt(2 * np.pi)  # peak scaled to 1
    assert_allclose(gaussian(x, mean=2.0, sigma=1.5), expected, rtol=1e-13)
    assert_allclose(GaussianSet(2.0, 1.5).membership(x), expected, rtol=1e-13)


def test_it2_gaussian_std_set_bounds_are_the_two_gaussians():
    x = np.linspace(-6.0, 6.0, 49)
    s = IT2GaussianStdSet(mean=0.5, sigma1=1.0, sigma2=2.0)
    assert_allclose(s.lower(x), norm.pdf(x, 0.5, 1.0) * np.sqrt(2 * np.pi), rtol=1e-13)
    assert_allclose(s.upper(x), norm.pdf(x, 0.5, 2.0) * 2.0 * np.sqrt(2 * np.pi), rtol=1e-13)


@pytest.mark.parametrize(
    "corners",
    [(0.0, 2.0, 3.0, 5.0), (1.0, 1.0, 3.0, 4.0), (0.0, 2.0, 4.0, 4.0), (0.0, 1.0, 1.0, 3.0)],
    ids=["trapezoid", "vertical-left", "vertical-right", "triangle"],
)
def test_trapezoidal_matches_linear_interpolation(corners):
    a, b, c, d = corners
    x = np.linspace(-1.0, 6.0, 701)
    # Reference: straight lines through the corners; vertical edges take the plateau value.
    expected = np.interp(x, [a, b, c, d], [0.0, 1.0, 1.0, 0.0], left=0.0, right=0.0)
    expected[(x >= b) & (x <= c)] = 1.0
    assert_allclose(trapezoidal(x, a=a, b=b, c=c, d=d), expected, atol=1e-15)
    assert_allclose(TrapezoidalSet(a, b, c, d).membership(x), expected, atol=1e-15)
    if b == c:
        assert_allclose(triangular(x, a=a, b=b, c=d), expected, atol=1e-15)
        assert_allclose(TriangularSet(a, b, d).membership(x), expected, atol=1e-15)


def test_it2_trapezoidal_set_grades_match_interpolation():
    s = IT2TrapezoidalSet((0.0, 2.0, 4.0, 6.0), (1.0, 2.5, 3.5, 5.0), lower_height=0.8)
    x = np.linspace(-1.0, 7.0, 321)
    assert_allclose(s.upper(x), np.interp(x, [0, 2, 4, 6], [0, 1, 1, 0]), atol=1e-15)
    assert_allclose(s.lower(x), np.interp(x, [1, 2.5, 3.5, 5], [0, 0.8, 0.8, 0]), atol=1e-15)
    t = IT2TriangularSet((0.0, 2.0, 4.0), (1.0, 2.0, 3.0), lower_height=0.5)
    assert_allclose(t.upper(x), np.interp(x, [0, 2, 4], [0, 1, 0]), atol=1e-15)
    assert_allclose(t.lower(x), np.interp(x, [1, 2, 3], [0, 0.5, 0]), atol=1e-15)


@pytest.mark.parametrize(
    ("upper", "lower", "height"),
    [
        ((0.0, 2.0, 4.0, 6.0), (-1.0, 2.0, 4.0, 5.0), 1.0),  # lower support sticks out left
        ((0.0, 2.0, 4.0, 6.0), (1.0, 2.0, 4.0, 7.0), 1.0),  # ... and right
        ((0.0, 2.0, 4.0, 6.0), (0.5, 0.8, 4.0, 6.0), 1.0),  # lower shoulder above upper edge
        ((0.0, 3.0, 3.0, 6.0), (1.0, 2.0, 4.0, 5.0), 0.9),  # lower plateau above the triangle
    ],
    ids=["left-support", "right-support", "steep-lower", "plateau"],
)
def test_it2_trapezoidal_set_rejects_lower_above_upper(upper, lower, height):
    # Each case has a point where the lower MF exceeds the upper one; check that independently.
    x = np.linspace(-2.0, 8.0, 100_001)
    lo = trapezoidal(x, a=lower[0], b=lower[1], c=lower[2], d=lower[3], height=height)
    up = trapezoidal(x, a=upper[0], b=upper[1], c=upper[2], d=upper[3])
    assert np.any(lo > up + 1e-9), "the case must really violate lower <= upper"
    with pytest.raises(ValueError, match="lower"):
        IT2TrapezoidalSet(upper, lower, lower_height=height)


def test_it2_trapezoidal_set_accepts_lower_touching_upper():
    # Equal shapes, and a lower set reaching the upper edge exactly at its shoulder, are valid.
    IT2TrapezoidalSet((0.0, 2.0, 4.0, 6.0), (0.0, 2.0, 4.0, 6.0))
    IT2TrapezoidalSet((0.0, 2.0, 4.0, 6.0), (0.0, 1.0, 5.0, 6.0), lower_height=0.5)


@pytest.mark.parametrize(
    "make",
    [
        lambda: GaussianSet(1.0, 2.0),
        lambda: IT2GaussianSet(0.0, 1.0, 2.0),
        lambda: IT2GaussianStdSet(0.0, 1.0, 2.0),
        lambda: TriangularSet(0.0, 1.0, 2.0),
        lambda: TrapezoidalSet(0.0, 1.0, 2.0, 3.0),
        lambda: IT2TriangularSet((0.0, 1.0, 2.0), (0.5, 1.0, 1.5), 0.5),
        lambda: IT2TrapezoidalSet((0.0, 1.0, 2.0, 3.0), (0.5, 1.0, 2.0, 2.5)),
    ],
    ids=["gauss", "it2-mean", "it2-std", "tri", "trap", "it2-tri", "it2-trap"],
)
def test_sets_evaluate_arrays_of_any_shape(make, rng):
    s = make()
    x = rng.uniform(-1.0, 4.0, size=(2, 3, 4))
    lower, upper = s.lower(x), s.upper(x)
    assert lower.shape == upper.shape == x.shape
    assert np.all((lower >= 0) & (lower <= upper) & (upper <= 1))
    assert s.interval(x).shape == (2, 3, 4, 2)
    assert isinstance(s.upper(1.0), np.ndarray)  # scalars in, arrays out
    for i in np.ndindex(x.shape):
        assert upper[i] == s.upper(x[i])


@pytest.mark.parametrize(
    ("make", "name"),
    [
        (lambda: GaussianSet(0.0, 0.0), "sigma"),
        (lambda: GaussianSet(0.0, -0.5), "sigma"),
        (lambda: GaussianSet(np.nan, 1.0), "mean"),
        (lambda: IT2GaussianSet(2.0, 1.0, 1.0), "c1"),
        (lambda: IT2GaussianSet(0.0, np.inf, 1.0), "c2"),
        (lambda: IT2GaussianSet(0.0, 1.0, -1.0), "sigma"),
        (lambda: IT2GaussianStdSet(0.0, 2.0, 1.0), "sigma1"),
        (lambda: TriangularSet(0.0, 3.0, 2.0), "b"),
        (lambda: TriangularSet(1.0, 1.0, 1.0), "a"),
        (lambda: TrapezoidalSet(0.0, 1.0, 2.0, np.nan), "d"),
        (lambda: IT2TriangularSet((0.0, 1.0, 2.0), (0.5, 1.0, 1.5), 1.5), "lower_height"),
    ],
    ids=[
        "sigma-zero",
        "sigma-negative",
        "mean-nan",
        "c1-above-c2",
        "c2-inf",
        "it2-sigma",
        "sigma1-above-sigma2",
        "corners-order",
        "zero-support",
        "corner-nan",
        "height",
    ],
)
def test_sets_reject_bad_parameters(make, name):
    with pytest.raises(ValueError, match=f"`{name}`"):
        make()


def test_gaussian_function_rejects_bad_sigma():
    with pytest.raises(ValueError, match=r"`sigma` must be positive, got -0\.5"):
        gaussian(0.0, mean=0.0, sigma=-0.5)


def test_it2_gaussian_set_scaled_and_principal():
    s = IT2GaussianSet(-17.5, 17.5, 89.2)
    assert s.scaled(0.0) == IT2GaussianSet(0.0, 0.0, 89.2)
    assert s.scaled(2.0) == IT2GaussianSet(-35.0, 35.0, 89.2)
    x = np.linspace(0.0, 300.0, 31)
    assert_allclose(s.scaled(0.0).upper(x), s.principal().membership(x), rtol=1e-15)
    assert_allclose(s.scaled(0.0).lower(x), s.principal().membership(x), rtol=1e-15)
    with pytest.raises(ValueError, match="`fou_scale`"):
        s.scaled(-1.0)


@pytest.mark.parametrize(
    ("make", "named"),
    [
        (lambda: GaussianSet("0", 1.0), "`mean` must be a number, got '0' (str)"),
        (lambda: GaussianSet(0.0, "1"), "`sigma` must be a number, got '1' (str)"),
        (lambda: GaussianSet(True, 1.0), "`mean` must be a number, got True (bool)"),
        (lambda: IT2GaussianSet(0.0, 1.0, "2"), "`sigma` must be a number"),
        (lambda: TriangularSet("0", 1.0, 2.0), "`a` must be a number"),
    ],
    ids=["mean-str", "sigma-str", "mean-bool", "it2-sigma-str", "triangle-str"],
)
def test_a_string_or_a_bool_is_not_a_number(make, named):
    with pytest.raises(ValueError, match=re.escape(named)):
        make()
