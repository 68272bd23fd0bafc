"""Tests of formation.numerics: accuracy, agreement with numpy, special values, ufunc behaviour,
normal draws, and the same bits whatever the CPU settings (with no FMA instruction emitted).

Accuracy is measured against mpmath at 256 bits, the correctly rounded reference: the error of
a result in ulps is ``|ours - exact| / np.spacing(round(exact))``. Inputs are built from
``rng.random`` with separate numpy multiplications and additions (never ``rng.uniform`` or
``10.0 ** u`` in the subprocess scripts, which could go through libm or a fused multiply-add).
"""

import json
import math
import os
import re
import subprocess
import sys
import textwrap

import mpmath
import numpy as np
import pytest
from numba import njit
from numpy.testing import assert_allclose
from scipy import stats

from formation import numerics as nm

INF = np.inf
NAN = np.nan
TINY = 5e-324  # the smallest subnormal
MIN_NORMAL = 2.2250738585072014e-308
MAX = 1.7976931348623157e308


def _u(rng, lo, hi, n):
    # uniform on [lo, hi): two correctly rounded numpy operations on exact uniforms
    return lo + (hi - lo) * rng.random(n)


def _loguniform(rng, lo_exp, hi_exp, n, signed=False):
    x = 10.0 ** _u(rng, lo_exp, hi_exp, n)
    return x * rng.choice([-1.0, 1.0], n) if signed else x


def _near_one(rng, n):
    # half within 0.3 of 1, half 1 ± 10^U(-15, -1)
    a = 1.0 + _u(rng, -0.3, 0.3, n // 2)
    b = 1.0 + _loguniform(rng, -15, -1, n - n // 2, signed=True)
    return np.concatenate([a, b])


def _angle_pairs(rng, n):
    # (y, x) in all four quadrants: half on circles of radius 10^U(-300, 300) (|y/x| spread
    # over the interesting range), half with independent magnitudes 10^U(-20, 20)
    m = n // 2
    r = _loguniform(rng, -300, 300, m)
    theta = _u(rng, -np.pi, np.pi, m)
    y1, x1 = r * np.sin(theta), r * np.cos(theta)
    y2 = _loguniform(rng, -20, 20, n - m, signed=True)
    x2 = _loguniform(rng, -20, 20, n - m, signed=True)
    return np.concatenate([y1, y2]), np.concatenate([x1, x2])


def _leg_pairs(rng, n):
    # (x, y): half with |y/x| in 10^U(-3, 3) and |x| up to 1e300, half independent
    m = n // 2
    x1 = _loguniform(rng, -300, 300, m, signed=True)
    y1 = x1 * _loguniform(rng, -3, 3, m, signed=True)
    x2 = _loguniform(rng, -300, 300, n - m, signed=True)
    y2 = _loguniform(rng, -300, 300, n - m, signed=True)
    return np.concatenate([x1, x2]), np.concatenate([y1, y2])


def _tiny_leg_pairs(rng, n):
    # legs below 1e-300, many subnormal (where fdlibm's own hypot errs by up to 1.01 ulp)
    x = _loguniform(rng, -323, -300, n)
    return x, x * _loguniform(rng, -3, 3, n, signed=True)


def _hypot_exact(x, y):
    return mpmath.sqrt(x * x + y * y)


# name: (our ufunc, numpy's, mpmath's, inputs(rng, n) -> tuple of arrays)
CASES = {
    "sin-4pi": (nm.sin, np.sin, mpmath.sin, lambda r, n: (_u(r, -4 * np.pi, 4 * np.pi, n),)),
    "sin-1e5": (nm.sin, np.sin, mpmath.sin, lambda r, n: (_u(r, -1e5, 1e5, n),)),
    "sin-huge": (nm.sin, np.sin, mpmath.sin, lambda r, n: (_loguniform(r, 6, 308, n, True),)),
    "cos-4pi": (nm.cos, np.cos, mpmath.cos, lambda r, n: (_u(r, -4 * np.pi, 4 * np.pi, n),)),
    "cos-1e5": (nm.cos, np.cos, mpmath.cos, lambda r, n: (_u(r, -1e5, 1e5, n),)),
    "cos-huge": (nm.cos, np.cos, mpmath.cos, lambda r, n: (_loguniform(r, 6, 308, n, True),)),
    "exp": (nm.exp, np.exp, mpmath.exp, lambda r, n: (_u(r, -745.0, 709.0, n),)),
    "exp-1": (nm.exp, np.exp, mpmath.exp, lambda r, n: (_u(r, -1.0, 1.0, n),)),
    "log-loguniform": (nm.log, np.log, mpmath.log, lambda r, n: (_loguniform(r, -300, 300, n),)),
    "log-near-1": (nm.log, np.log, mpmath.log, lambda r, n: (_near_one(r, n),)),
    "log-subnormal": (nm.log, np.log, mpmath.log, lambda r, n: (_loguniform(r, -323, -308, n),)),
    "arctan": (
        nm.arctan,
        np.arctan,
        mpmath.atan,
        lambda r, n: (_loguniform(r, -10, 10, n, True),),
    ),
    "arctan-4": (nm.arctan, np.arctan, mpmath.atan, lambda r, n: (_u(r, -4.0, 4.0, n),)),
    "arctan2": (nm.arctan2, np.arctan2, mpmath.atan2, _angle_pairs),
    "arctan2-box": (
        nm.arctan2,
        np.arctan2,
        mpmath.atan2,
        lambda r, n: (_u(r, -10.0, 10.0, n), _u(r, -10.0, 10.0, n)),
    ),
    "hypot": (nm.hypot, np.hypot, _hypot_exact, _leg_pairs),
    "hypot-subnormal": (nm.hypot, np.hypot, _hypot_exact, _tiny_leg_pairs),
}


def _numpy_has_avx512():
    try:
        from numpy._core._multiarray_umath import __cpu_features__
    except ImportError:  # pragma: no cover
        return False
    return bool(__cpu_features__.get("X86_V4") or __cpu_features__.get("AVX512_SKX"))


#: The comparisons with numpy are with glibc's libm; with AVX-512 numpy uses SVML instead.
against_libm = pytest.mark.skipif(
    _numpy_has_avx512(), reason="numpy calls SVML, not libm, on this AVX-512 CPU"
)


def _ulps_vs_mpmath(ours, exact_fn, args):
    """Error of each of ``ours`` in ulps of the correctly rounded exact value."""
    errors = np.empty(ours.size)
    with mpmath.workprec(256):
        for i in range(ours.size):
            exact = exact_fn(*(mpmath.mpf(float(a[i])) for a in args))
            ulp = np.spacing(abs(float(exact)))
            errors[i] = float(abs(mpmath.mpf(float(ours[i])) - exact) / mpmath.mpf(float(ulp)))
    return errors


def _ordinal(a):
    # float64 -> integers in the same order, consecutive floats consecutive (-0.0 == +0.0)
    i = np.asarray(a, dtype=np.float64).view(np.int64)
    return np.where(i < 0, np.int64(-(2**63)) - i, i)


def _ulp_distance(a, b):
    return np.abs(_ordinal(a) - _ordinal(b))


def _assert_same_bits(ours, ref, label=""):
    """The same float64 bits (so signed zeros too) wherever ``ref`` is not NaN, NaN where it is."""
    ours = np.asarray(ours, dtype=np.float64)
    ref = np.asarray(ref, dtype=np.float64)
    assert ours.shape == ref.shape
    nan = np.isnan(ref)
    np.testing.assert_array_equal(np.isnan(ours), nan, err_msg=f"{label}: NaN positions")
    bad = ours.view(np.int64)[~nan] != ref.view(np.int64)[~nan]
    assert not bad.any(), (
        f"{label}: differ at {np.flatnonzero(~nan)[bad][:5]}: "
        f"ours {ours[~nan][bad][:5]!r}, reference {ref[~nan][bad][:5]!r}"
    )


# ---------------------------------------------------------------------------------------------
# Accuracy against mpmath and agreement with numpy (glibc)
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("case", list(CASES), ids=list(CASES))
def test_error_below_one_ulp_against_mpmath(case):
    ours_fn, _, exact_fn, inputs = CASES[case]
    args = inputs(np.random.default_rng(list(CASES).index(case)), 2000)
    errors = _ulps_vs_mpmath(ours_fn(*args), exact_fn, args)
    worst = int(np.argmax(errors))
    assert errors.max() < 1.0, (
        f"{case}: max error {errors.max():.3f} ulp at {[float(a[worst]) for a in args]}"
    )


# Fraction of 100,000 results identical to numpy's (glibc 2.36 here, whose sin, cos, exp, log,
# atan, atan2 and hypot are within 0.52 ulp, nearly correctly rounded). fdlibm is not: its
# polynomials alone are off by up to 2^-58 (1/32 ulp) and its last additions by more, so a
# few percent of its results round the other way (never by more than 1 ulp). The thresholds
# are the measured fractions less about one percentage point (more than 30 standard errors
# of a fraction on 100,000 draws), so they catch a change of algorithm, not sampling noise.
AGREEMENT = {
    "sin-4pi": 0.96,
    "sin-1e5": 0.96,
    "sin-huge": 0.96,
    "cos-4pi": 0.96,
    "cos-1e5": 0.96,
    "cos-huge": 0.96,
    "exp": 0.89,
    "exp-1": 0.89,
    "log-loguniform": 0.99,
    "log-near-1": 0.965,
    "log-subnormal": 0.99,
    "arctan": 0.985,
    "arctan-4": 0.915,
    "arctan2": 0.985,
    "arctan2-box": 0.96,
    "hypot": 0.92,
    "hypot-subnormal": 0.94,
}


@against_libm
@pytest.mark.parametrize("case", list(CASES), ids=list(CASES))
def test_within_one_ulp_of_numpy(case):
    ours_fn, numpy_fn, _, inputs = CASES[case]
    args = inputs(np.random.default_rng(100 + list(CASES).index(case)), 100_000)
    ours, ref = ours_fn(*args), numpy_fn(*args)
    distance = _ulp_distance(ours, ref)
    same = np.mean(distance == 0)
    assert distance.max() <= 1, f"{case}: {distance.max()} ulp from numpy"
    assert same >= AGREEMENT[case], f"{case}: identical to numpy for {same:.2%}"


@against_libm
def test_sinc_is_numpys_formula_with_our_sine():
    x = np.concatenate([_u(np.random.default_rng(7), -10.0, 10.0, 10_000), [0.0, -0.0, 1.0]])
    y = np.pi * np.where(x == 0, 1.0e-20, x)
    _assert_same_bits(nm.sinc(x), nm.sin(y) / y, "sinc")
    # the sines differ by at most 1 ulp; after the division (its ulp sits elsewhere in the
    # mantissa) that is at most 2 ulps of the quotient
    distance = _ulp_distance(nm.sinc(x), np.sinc(x))
    assert distance.max() <= 2
    assert np.mean(distance == 0) > 0.95


# ---------------------------------------------------------------------------------------------
# Special values, bit for bit with numpy
# ---------------------------------------------------------------------------------------------

_TRIG = [0.0, -0.0, INF, -INF, NAN, TINY, -TINY, MIN_NORMAL, 1e-300, -1e-8, 2.0**-27, 0.5,
         np.pi / 4, np.pi / 2, np.pi, -np.pi, 3 * np.pi / 2, 2 * np.pi, 1e5, 1e22, 1e300,
         -1e300, MAX, 2.0**20 * np.pi / 2]  # fmt: skip
_EXP = [0.0, -0.0, INF, -INF, NAN, TINY, -TINY, 1e-300, 2.0**-29, -(2.0**-29), -1.0,
        np.log(2.0), 709.7, 709.78, 710.0, -708.0, -740.0, -745.0, -745.2, -1000.0, MAX,
        -MAX]  # fmt: skip
_LOG = [0.0, -0.0, INF, -INF, NAN, TINY, -TINY, MIN_NORMAL, 1e-310, 1.0, -1.0, 2.0, 0.5,
        np.e, 10.0, 1.0 + 2.0**-52, 1.0 - 2.0**-53, 1e300, MAX]  # fmt: skip
_ATAN = [0.0, -0.0, INF, -INF, NAN, TINY, -TINY, 1e-300, 2.0**-29, 0.4375, 1.0, -1.0, 2.4375,
         2.0**66, -(2.0**66), 1e300, MAX]  # fmt: skip
SPECIAL_1 = {
    "sin": (nm.sin, np.sin, _TRIG),
    "cos": (nm.cos, np.cos, _TRIG),
    "exp": (nm.exp, np.exp, _EXP),
    "log": (nm.log, np.log, _LOG),
    "arctan": (nm.arctan, np.arctan, _ATAN),
}

_Y = [0.0, -0.0, 0.0, -0.0, 0.0, -0.0, 1.0, -1.0, 1.0, -1.0, INF, -INF, INF, -INF, INF, -INF,
      1.0, -1.0, NAN, 1.0, NAN, TINY, -TINY, 1e300, 1e-300, 3.0, -3.0, 1e-20, 1e-20]  # fmt: skip
_X = [1.0, 1.0, -1.0, -1.0, 0.0, -0.0, 0.0, -0.0, INF, INF, INF, INF, -INF, -INF, 2.0, -2.0,
      -INF, -INF, 1.0, NAN, NAN, 1.0, -1.0, 1e-300, 1e300, 1.0, -1.0, -1.0, 1.0]  # fmt: skip
_A = [3.0, 0.0, -0.0, 5.0, INF, -INF, INF, NAN, NAN, 1.0, TINY, 3 * TINY, MAX, MAX, 1e300,
      1e-300, 1e-320, MIN_NORMAL, 1.0, 2.0**-30]  # fmt: skip
_B = [4.0, 0.0, 0.0, -12.0, NAN, NAN, 1.0, INF, -INF, NAN, TINY, 4 * TINY, 1.0, 0.0, 1e300,
      1e-300, 3e-320, MIN_NORMAL, 2.0**60, 1.0]  # fmt: skip
SPECIAL_2 = {
    "arctan2": (nm.arctan2, np.arctan2, _Y, _X),
    "hypot": (nm.hypot, np.hypot, _A, _B),
}


@against_libm
@pytest.mark.parametrize("name", list(SPECIAL_1), ids=list(SPECIAL_1))
def test_special_values_match_numpy_bit_for_bit(name):
    ours_fn, numpy_fn, values = SPECIAL_1[name]
    x = np.array(values)
    with np.errstate(all="ignore"):  # numpy warns of log(0), exp overflow, sin(inf) ...
        ref = numpy_fn(x)
    _assert_same_bits(ours_fn(x), ref, name)


@against_libm
@pytest.mark.parametrize("name", list(SPECIAL_2), ids=list(SPECIAL_2))
def test_special_values_of_two_arguments_match_numpy_bit_for_bit(name):
    ours_fn, numpy_fn, a, b = SPECIAL_2[name]
    a, b = np.array(a), np.array(b)
    with np.errstate(all="ignore"):
        ref = numpy_fn(a, b)
    _assert_same_bits(ours_fn(a, b), ref, name)


def test_exact_cases():
    assert nm.exp(0.0) == 1.0 and nm.exp(-0.0) == 1.0
    # fdlibm's e is 1 ulp above the float64 nearest e, 0.67 ulp from e (Java's StrictMath,
    # also fdlibm, gives the same); glibc gives the nearest
    assert nm.exp(1.0) == 2.7182818284590455 == np.nextafter(np.e, INF)
    assert nm.log(1.0) == 0.0 and not np.signbit(nm.log(1.0))
    assert nm.arctan2(0.0, -1.0) == np.pi and nm.arctan2(-0.0, -1.0) == -np.pi
    assert nm.hypot(3.0, 4.0) == 5.0 and nm.hypot(-5.0, 12.0) == 13.0
    assert nm.hypot(3 * TINY, 4 * TINY) == 5 * TINY  # subnormal legs, exact
    assert nm.hypot(INF, NAN) == INF and nm.hypot(NAN, -INF) == INF
    assert nm.hypot(1e308, 1e308) == np.hypot(1e308, 1e308)  # no overflow: 1.414e308
    for f in (nm.sin, nm.arctan):
        assert np.signbit(f(-0.0)) and f(-0.0) == 0.0
        assert not np.signbit(f(0.0))
    assert nm.cos(-0.0) == 1.0 and nm.sinc(0.0) == 1.0 and nm.sinc(-0.0) == 1.0
    assert nm.exp(-INF) == 0.0 and nm.exp(INF) == INF and nm.log(INF) == INF
    assert nm.log(0.0) == -INF and nm.log(-0.0) == -INF
    assert nm.arctan(INF) == np.pi / 2 and nm.arctan(-INF) == -np.pi / 2


def test_every_nan_is_the_canonical_quiet_nan():
    canonical = np.float64(NAN).view(np.int64)
    negative_nan = np.array([-NAN])
    results = [
        nm.sin(np.array([INF, -INF, NAN, -NAN])),
        nm.cos(np.array([INF, -INF, NAN, -NAN])),
        nm.exp(negative_nan),
        nm.log(np.array([-1.0, -INF, NAN, -NAN])),
        nm.arctan(negative_nan),
        nm.arctan2(negative_nan, 1.0),
        nm.arctan2(1.0, negative_nan),
        nm.hypot(negative_nan, 1.0),
        nm.sinc(np.array([INF, NAN])),
    ]
    for r in results:
        assert (r.view(np.int64) == canonical).all(), r.view(np.int64)


def test_subnormal_results_of_exp():
    # e^x for -745.13 < x < -708.4 is subnormal: scaled exactly, rounded once
    x = _u(np.random.default_rng(3), -745.1, -708.5, 2000)
    errors = _ulps_vs_mpmath(nm.exp(x), mpmath.exp, (x,))
    assert errors.max() < 1.0
    assert (nm.exp(x) < MIN_NORMAL).all() and (nm.exp(x) > 0).all()


# ---------------------------------------------------------------------------------------------
# The ufuncs behave like numpy's; the scalar kernels give the same bits
# ---------------------------------------------------------------------------------------------

UNARY = {"sin": nm.sin, "cos": nm.cos, "exp": nm.exp, "log": nm.log, "arctan": nm.arctan,
         "sinc": nm.sinc}  # fmt: skip
BINARY = {"arctan2": nm.arctan2, "hypot": nm.hypot}


@pytest.mark.parametrize("name", list(UNARY), ids=list(UNARY))
def test_unary_function_behaves_like_a_numpy_ufunc(name):
    f = UNARY[name]
    assert f.__name__ == name
    x = np.linspace(0.1, 3.0, 12).reshape(3, 4)
    y = f(x)
    assert y.shape == (3, 4) and y.dtype == np.float64
    out = np.empty_like(x)
    assert f(x, out=out) is out
    _assert_same_bits(out, y)
    assert type(f(0.5)) is np.float64 and type(f(np.float64(0.5))) is np.float64
    assert f(2) == f(2.0) and type(f(2)) is np.float64  # Python int
    _assert_same_bits(f([0.5, 1.5]), f(np.array([0.5, 1.5])))  # list
    x32 = x.astype(np.float32)
    assert f(x32).dtype == np.float64
    _assert_same_bits(f(x32), f(x32.astype(np.float64)))  # float32 cast to float64
    xi = np.arange(1, 6)
    _assert_same_bits(f(xi), f(xi.astype(np.float64)))  # ints cast to float64
    _assert_same_bits(f(x[:, ::2]), y[:, ::2])  # strided
    assert f(np.empty(0)).shape == (0,)
    out_t = np.empty((4, 3)).T  # a non-contiguous out is filled too
    assert f(x, out=out_t) is out_t
    _assert_same_bits(out_t, y)
    with pytest.raises(ValueError, match="`out` must be a float64 array of shape"):
        f(x, out=np.empty(3))


@pytest.mark.parametrize("name", list(BINARY), ids=list(BINARY))
def test_binary_function_broadcasts_like_a_numpy_ufunc(name):
    f = BINARY[name]
    assert f.__name__ == name
    a = np.linspace(-2.0, 2.0, 5)
    b = np.linspace(-3.0, 3.0, 4)
    grid = f(a[:, None], b[None, :])
    assert grid.shape == (5, 4)
    for i in range(5):
        _assert_same_bits(grid[i], f(np.full(4, a[i]), b))
    out = np.empty((5, 4))
    assert f(a[:, None], b, out=out) is out
    _assert_same_bits(out, grid)
    assert type(f(1.0, 2.0)) is np.float64
    _assert_same_bits(f(np.float32(1.5), 2), f(1.5, 2.0))


@njit(cache=True, error_model="numpy")
def _kernels(x, y):
    out = np.empty((9, x.size))
    for i in range(x.size):
        out[0, i] = nm.sin_(x[i])
        out[1, i] = nm.cos_(x[i])
        out[2, i], out[3, i] = nm.sincos_(x[i])
        out[4, i] = nm.exp_(x[i])
        out[5, i] = nm.log_(y[i])
        out[6, i] = nm.atan_(x[i])
        out[7, i] = nm.atan2_(y[i], x[i])
        out[8, i] = nm.hypot_(x[i], y[i])
    return out


def test_scalar_kernels_in_numba_code_give_the_ufuncs_bits():
    rng = np.random.default_rng(11)
    x = np.concatenate([_u(rng, -30.0, 30.0, 5000), _loguniform(rng, -300, 300, 5000, True),
                        [0.0, -0.0, INF, -INF, NAN, TINY, 1e300]])  # fmt: skip
    y = np.concatenate([_loguniform(rng, -300, 300, 10_000), [0.0, 1.0, INF, NAN, -1.0, 3.0, 1]])
    out = _kernels(x, y)
    expected = [nm.sin(x), nm.cos(x), nm.sin(x), nm.cos(x), nm.exp(x), nm.log(y), nm.arctan(x),
                nm.arctan2(y, x), nm.hypot(x, y)]  # fmt: skip
    for k, e in enumerate(expected):
        _assert_same_bits(out[k], e, f"row {k}")
    assert nm.sin_(0.5) == nm.sin(0.5) and nm.hypot_(3.0, 4.0) == 5.0  # from Python too


# ---------------------------------------------------------------------------------------------
# Normal draws
# ---------------------------------------------------------------------------------------------


def test_standard_normal_is_repeatable_and_follows_the_seed():
    a = nm.standard_normal(np.random.default_rng(5), 1001)
    b = nm.standard_normal(np.random.default_rng(5), 1001)
    c = nm.standard_normal(np.random.default_rng(6), 1001)
    _assert_same_bits(a, b)
    assert not np.array_equal(a, c)


@pytest.mark.parametrize(
    ("size", "shape"),
    [(None, ()), (0, (0,)), (1, (1,)), (7, (7,)), ((3, 4), (3, 4)), ((2, 3, 5), (2, 3, 5)),
     (np.int64(4), (4,)), ([2, 2], (2, 2))],
    ids=["none", "zero", "one", "odd", "tuple", "3d", "numpy-int", "list"],
)  # fmt: skip
def test_standard_normal_shapes(size, shape):
    z = nm.standard_normal(np.random.default_rng(0), size)
    assert np.shape(z) == shape
    if size is None:
        assert type(z) is np.float64
    else:
        assert isinstance(z, np.ndarray) and z.dtype == np.float64


def test_standard_normal_pairs_and_trimming():
    # n values use ceil(n/2) pairs: an odd n is the even n + 1 with the last value dropped,
    # and leaves the generator where the even one does
    r7, r8 = np.random.default_rng(9), np.random.default_rng(9)
    z7 = nm.standard_normal(r7, 7)
    z8 = nm.standard_normal(r8, 8)
    _assert_same_bits(z7, z8[:7])
    assert r7.random() == r8.random()
    _assert_same_bits(nm.standard_normal(np.random.default_rng(9), (2, 4)), z8.reshape(2, 4))
    # the Box-Muller formula, value by value
    u = np.random.default_rng(9).random((4, 2))
    radius = np.sqrt(-2.0 * nm.log(1.0 - u[:, 0]))
    angle = (2.0 * np.pi) * u[:, 1]
    _assert_same_bits(z8[0::2], radius * nm.cos(angle))
    _assert_same_bits(z8[1::2], radius * nm.sin(angle))


def test_standard_normal_rejects_negative_sizes():
    with pytest.raises(ValueError, match="negative"):
        nm.standard_normal(np.random.default_rng(0), -1)


def test_standard_normal_is_standard_normal():
    n = 100_000
    z = nm.standard_normal(np.random.default_rng(20261214), n)
    assert stats.kstest(z, stats.norm.cdf).pvalue > 1e-3
    # 5 standard errors: sd 1/sqrt(n) of the mean, about 1/sqrt(2n) of the standard deviation
    assert abs(z.mean()) < 5 / math.sqrt(n)
    assert abs(z.std() - 1.0) < 5 / math.sqrt(2 * n)
    # the two values of a pair are independent: correlation within 5/sqrt(pairs)
    pairs = z.reshape(-1, 2)
    assert abs(np.corrcoef(pairs[:, 0], pairs[:, 1])[0, 1]) < 5 / math.sqrt(n // 2)


def test_normal_is_loc_plus_scale_times_standard_normal():
    loc = np.array([0.0, 10.0, -5.0])
    scale = np.array([[1.0], [2.0]])
    x = nm.normal(np.random.default_rng(4), loc, scale)
    z = nm.standard_normal(np.random.default_rng(4), (2, 3))
    assert x.shape == (2, 3)
    _assert_same_bits(x, loc + scale * z)
    y = nm.normal(np.random.default_rng(4), 1.0, 3.0, size=(2, 3))
    _assert_same_bits(y, 1.0 + 3.0 * z)
    assert type(nm.normal(np.random.default_rng(4))) is np.float64
    with pytest.raises(ValueError, match="scale"):
        nm.normal(np.random.default_rng(4), 0.0, -1.0)
    with pytest.raises(ValueError, match="broadcast"):
        nm.normal(np.random.default_rng(4), loc, 1.0, size=(2, 2))


# ---------------------------------------------------------------------------------------------
# The same bits under other CPU settings; no FMA in the machine code
# ---------------------------------------------------------------------------------------------

_DIGEST_SCRIPT = textwrap.dedent(
    """
    import hashlib, json
    import numpy as np
    from formation import numerics as nm

    rng = np.random.default_rng(2024)
    def u(lo, hi, n):
        return lo + (hi - lo) * rng.random(n)

    angles = np.concatenate([u(-4 * np.pi, 4 * np.pi, 100_000), u(-1e5, 1e5, 100_000),
                             nm.exp(u(13.8, 700.0, 10_000)) * np.sign(u(-1, 1, 10_000)),
                             [0.0, -0.0, np.inf, -np.inf, np.nan, 5e-324]])
    exponents = u(-745.2, 709.8, 200_000)
    positives = nm.exp(u(-744.0, 709.0, 200_000))
    y, x = u(-1e3, 1e3, 200_000), u(-1e3, 1e3, 200_000)
    results = [nm.sin(angles), nm.cos(angles), nm.arctan(angles), nm.sinc(angles[:200_000]),
               nm.exp(exponents), nm.log(positives), nm.arctan2(y, x), nm.hypot(y, x),
               nm.hypot(positives, positives[::-1]),
               nm.standard_normal(np.random.default_rng(7), 200_001)]
    ours = hashlib.sha256(b"".join(np.ascontiguousarray(r).tobytes() for r in results))
    with np.errstate(all="ignore"):
        np_sin = hashlib.sha256(np.sin(angles).tobytes())
    print(json.dumps({"ours": ours.hexdigest(), "np_sin": np_sin.hexdigest()}))
    """
)

_SETTINGS = {
    "default": {},
    "numba-generic-cpu": {"NUMBA_CPU_NAME": "generic"},
    "numpy-no-avx2": {"NPY_DISABLE_CPU_FEATURES": "X86_V3"},
    "glibc-no-fma": {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX"},
}
_OWN_VARIABLES = ("NUMBA_CPU_NAME", "NUMBA_CPU_FEATURES", "NPY_DISABLE_CPU_FEATURES",
                  "GLIBC_TUNABLES", "NUMBA_CACHE_DIR")  # fmt: skip


def _run(script, settings, timeout=900):
    env = {k: v for k, v in os.environ.items() if k not in _OWN_VARIABLES}
    env.update(settings)
    result = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=timeout
    )
    assert result.returncode == 0, result.stderr[-3000:]
    return result


@pytest.fixture(scope="module")
def digests(tmp_path_factory):
    """Each setting's digests of our results and of np.sin (one subprocess each)."""
    out = {}
    for name, settings in _SETTINGS.items():
        settings = dict(settings)
        if "NUMBA_CPU_NAME" in settings:  # its own cache: a generic compile stays out of ours
            settings["NUMBA_CACHE_DIR"] = str(tmp_path_factory.mktemp("numba-cache"))
        out[name] = json.loads(_run(_DIGEST_SCRIPT, settings).stdout)
    return out


@pytest.mark.slow
def test_same_bits_under_every_cpu_setting(digests):
    ours = {name: d["ours"] for name, d in digests.items()}
    assert len(set(ours.values())) == 1, ours


@pytest.mark.slow
def test_the_digest_check_can_tell_numpys_sine_changes(digests):
    # the same mechanism sees np.sin change when glibc is denied its FMA variants
    if digests["glibc-no-fma"]["np_sin"] == digests["default"]["np_sin"]:
        pytest.skip("np.sin gives the same bits without glibc's FMA variants on this CPU")
    assert digests["glibc-no-fma"]["np_sin"] != digests["default"]["np_sin"]


_ASM_SCRIPT = textwrap.dedent(
    """
    import json
    import numba
    from numba import njit
    from formation import numerics as nm  # compiles the ufuncs for the CPU named (not run)

    @njit(error_model="numpy")
    def kernels(x, y, out):
        for i in range(x.size):
            s, c = nm.sincos_(x[i])
            out[i] = (nm.sin_(x[i]) + nm.cos_(y[i]) * s + c * nm.exp_(x[i])
                      - nm.log_(y[i]) * nm.atan_(x[i])
                      + nm.atan2_(y[i], x[i]) * nm.hypot_(x[i], y[i]))

    @njit(fastmath={"contract"})
    def fused(a, b, c, out):  # the positive control: a * b + c with contraction allowed
        for i in range(a.size):
            out[i] = a[i] * b[i] + c[i]

    array = numba.float64[::1]
    asm = {}
    for name, f in [("kernels", kernels), ("fused", fused)]:
        f.compile((array,) * (3 if name == "kernels" else 4))
        asm[name] = f.inspect_asm(f.signatures[0])
    # the kernels' own non-inlined helpers and the normal sampler, compiled afresh here
    for name in ("_k_rem_pio2", "_rem_pio2_large", "_box_muller"):
        f = getattr(nm, name)
        if not f.signatures:
            f.compile(dict(_k_rem_pio2=(array, numba.int64, numba.int64),
                           _rem_pio2_large=(numba.float64,),
                           _box_muller=(numba.float64[:, ::1],))[name])
        asm[name] = "\\n".join(f.inspect_asm(s) for s in f.signatures)
    print(json.dumps({"cpu": numba.config.CPU_NAME, "asm": asm}))
    """
)

_FMA = ("vfmadd", "vfmsub", "vfnmadd", "vfnmsub")


@pytest.mark.slow
def test_no_fused_multiply_add_in_the_machine_code(tmp_path):
    settings = {"NUMBA_CPU_NAME": "skylake-avx512", "NUMBA_CACHE_DIR": str(tmp_path)}
    result = _run(_ASM_SCRIPT, settings)
    assert "not a recognized processor" not in result.stderr, result.stderr[-2000:]
    report = json.loads(result.stdout)
    assert report["cpu"] == "skylake-avx512"
    asm = report["asm"]
    # the control shows the CPU name took effect and that the search can see an FMA
    assert any(op in asm["fused"] for op in _FMA), "no FMA even where contraction is allowed"
    for name, text in asm.items():
        if name != "fused":
            assert len(text) > 1000, name
            found = [line.strip() for line in text.splitlines() if any(op in line for op in _FMA)]
            assert not found, f"{name}: {found[:5]}"
    # and no call into the C library's elementary functions (numba calls by `movabsq $name`)
    assert "vsqrtsd" in asm["kernels"]  # sqrt is the instruction
    for libm in ("sin", "cos", "exp", "log", "atan", "atan2", "hypot", "pow", "log1p"):
        for text in asm.values():
            assert not re.search(rf"\${libm}\b|call\w*\s+{libm}\b", text), libm


# ---------------------------------------------------------------------------------------------
# Products summed in a fixed order
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("shape", [(7,), (1, 16), (5, 16), (3, 4, 16), (1025, 16), (0, 16)],
                         ids=["one-row", "1x16", "5x16", "stack", "1025x16", "empty"])  # fmt: skip
def test_matmul_equals_its_numpy_twin_bit_for_bit(shape):
    rng = np.random.default_rng(len(shape) + shape[-1])
    a = rng.normal(size=shape) * rng.choice([1e-3, 1.0, 1e3], size=shape)
    b = rng.normal(size=(shape[-1], 6))
    b[rng.random(b.shape) < 0.3] = 0.0  # zeros, as in the fuzzy systems' incidence matrices
    got = nm.matmul(a, b)
    assert got.shape == (*shape[:-1], 6)
    _assert_same_bits(got, nm.matmul_reference(a, b))
    if a.size:
        assert_allclose(got, a @ b, rtol=1e-12, atol=1e-12 * np.abs(a).max() * np.abs(b).max())


def test_matmul_rows_do_not_depend_on_the_batch():
    # BLAS may give a row other bits in a matrix of another height; this sum never does
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=(37, 16)), rng.normal(size=(16, 24))
    full = nm.matmul(a, b)
    for rows in (slice(0, 1), slice(3, 4), slice(5, 17), slice(20, 37)):
        _assert_same_bits(nm.matmul(a[rows], b), full[rows])


def test_matmul_refuses_shapes_that_do_not_fit():
    with pytest.raises(ValueError, match="must fit with k >= 1"):
        nm.matmul(np.ones((2, 3)), np.ones((4, 2)))
    with pytest.raises(ValueError, match="must fit with k >= 1"):
        nm.matmul(np.ones(3), np.ones(3))
