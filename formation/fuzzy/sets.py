"""Membership functions: type-1 and interval type-2 fuzzy sets (Eqs 17-18 of [1]_).

Every set answers ``lower(x)`` and ``upper(x)``, its lower and upper membership functions
(LMF, UMF), on arrays of any shape; ``interval(x)`` stacks them as ``(..., 2)`` = (lower,
upper). A type-1 set is the special case lower = upper and also answers ``membership(x)``, so
an interval type-2 system accepts type-1 sets unchanged. Sets are frozen dataclasses that check
their parameters when built and raise ``ValueError`` naming the bad one.

Type-1 shapes: :class:`GaussianSet` (Eq. 17), :class:`TriangularSet`, :class:`TrapezoidalSet`.
Interval type-2 shapes: :class:`IT2GaussianSet` (uncertain mean, Eq. 18 as corrected in
"Assumptions and errata"), :class:`IT2GaussianStdSet` (uncertain standard deviation),
:class:`IT2TriangularSet` and :class:`IT2TrapezoidalSet` (an upper and a lower shape).

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
.. [2] J. M. Mendel, *Uncertain Rule-Based Fuzzy Logic Systems: Introduction and New
   Directions*, Prentice-Hall, 2001, Sections 3.3 and 9.1 (Gaussian primary MFs with
   uncertain mean or standard deviation).
"""

import dataclasses
from dataclasses import dataclass

import numpy as np

from formation import numerics
from formation._validation import finite_float, ordered, positive_float

__all__ = [
    "FuzzySet",
    "GaussianSet",
    "IT2GaussianSet",
    "IT2GaussianStdSet",
    "IT2TrapezoidalSet",
    "IT2TriangularSet",
    "TrapezoidalSet",
    "TriangularSet",
    "gaussian",
    "trapezoidal",
    "triangular",
]


# --- membership functions ------------------------------------------------------------------


def gaussian(x, *, mean, sigma):
    """Evaluate the Gaussian membership function of Eq. 17.

    Parameters
    ----------
    x : array_like
        Points of the universe of discourse, any shape, in the variable's unit.
    mean : float
        Centre ``c`` of the Gaussian, same unit as ``x``; finite.
    sigma : float
        Standard deviation, same unit as ``x``; finite and positive.

    Returns
    -------
    ndarray
        Grades in (0, 1], the shape of ``x``.

    Raises
    ------
    ValueError
        If ``mean`` is not finite or ``sigma`` is not finite and positive.

    Notes
    -----
    Eq. 17 of [1]_: :math:`f(x; \\sigma, c) = \\exp(-\\tfrac12 ((x - c)/\\sigma)^2)`.

    Examples
    --------
    >>> gaussian([0.0, 1.0, 2.0], mean=1.0, sigma=1.0).round(6)
    array([0.606531, 1.      , 0.606531])
    """
    mean = finite_float("mean", mean)
    sigma = positive_float("sigma", sigma)
    return _gauss(np.asarray(x, dtype=float), mean, sigma)


def trapezoidal(x, *, a, b, c, d, height=1.0):
    """Evaluate a trapezoidal membership function.

    Parameters
    ----------
    x : array_like
        Points of the universe of discourse, any shape.
    a, b, c, d : float
        Feet and shoulders, ``a <= b <= c <= d`` and ``a < d``: the grade rises linearly on
        ``[a, b]``, equals ``height`` on ``[b, c]`` and falls on ``[c, d]``. ``a == b`` (or
        ``c == d``) gives a vertical edge, the grade at ``x == a`` being ``height``.
    height : float, default 1.0
        Grade of the plateau, in (0, 1].

    Returns
    -------
    ndarray
        Grades in [0, height], the shape of ``x``.

    Raises
    ------
    ValueError
        If a parameter is not finite, the corners are out of order, ``a == d``, or
        ``height`` is outside (0, 1].

    Examples
    --------
    >>> trapezoidal([0.0, 1.0, 2.5, 4.0, 5.0], a=0.0, b=2.0, c=3.0, d=5.0)
    array([0. , 0.5, 1. , 0.5, 0. ])
    """
    corners = _checked_corners(("a", "b", "c", "d"), (a, b, c, d))
    height = _checked_height("height", height)
    return _trapezoid(np.asarray(x, dtype=float), *corners, height)


def triangular(x, *, a, b, c, height=1.0):
    """Evaluate a triangular membership function.

    Parameters
    ----------
    x : array_like
        Points of the universe of discourse, any shape.
    a, b, c : float
        Left foot, apex and right foot, ``a <= b <= c`` and ``a < c``.
    height : float, default 1.0
        Grade at the apex, in (0, 1].

    Returns
    -------
    ndarray
        Grades in [0, height], the shape of ``x``.

    Raises
    ------
    ValueError
        If a parameter is not finite, the corners are out of order, ``a == c``, or
        ``height`` is outside (0, 1].

    Examples
    --------
    >>> triangular([0.0, 0.5, 1.0, 1.5], a=0.0, b=1.0, c=2.0)
    array([0. , 0.5, 1. , 0.5])
    """
    a, b, c = _checked_corners(("a", "b", "c"), (a, b, c))
    height = _checked_height("height", height)
    return _trapezoid(np.asarray(x, dtype=float), a, b, b, c, height)


# --- sets ----------------------------------------------------------------------------------


class FuzzySet:
    """Interface of every fuzzy set: lower and upper membership grades on arrays.

    Subclasses are frozen dataclasses; ``is_type2`` tells an interval type-2 set from a
    type-1 set, for which ``lower`` and ``upper`` coincide.

    Examples
    --------
    >>> isinstance(GaussianSet(0.0, 1.0), FuzzySet)
    True
    """

    is_type2 = False
    kind = "set"

    def lower(self, x):
        """Return the lower membership grades at ``x`` (array of the shape of ``x``)."""
        raise NotImplementedError

    def upper(self, x):
        """Return the upper membership grades at ``x`` (array of the shape of ``x``)."""
        raise NotImplementedError

    def interval(self, x):
        """Return the grades at ``x`` as an ``(..., 2)`` array of (lower, upper)."""
        return np.stack([self.lower(x), self.upper(x)], axis=-1)

    def parameters(self):
        """Return the set's parameters as a ``{name: value}`` dict (for tables)."""
        return {field.name: getattr(self, field.name) for field in dataclasses.fields(self)}

    def _gaussian_parameters(self):
        """``(c1, c2, sigma_lower, sigma_upper)`` for the systems' fast kernel, or None.

        Every Gaussian set here is the member of one family: upper grade
        ``exp(-d_u^2 / (2 sigma_u^2))`` with ``d_u`` the distance from ``x`` to ``[c1, c2]``,
        lower grade ``exp(-d_l^2 / (2 sigma_l^2))`` with ``d_l = max(x - c1, c2 - x)``.
        """
        return None


class _Type1Set(FuzzySet):
    """A type-1 set: ``membership``, with ``lower`` and ``upper`` equal to it."""

    def membership(self, x):
        """Return the membership grades at ``x`` (array of the shape of ``x``)."""
        raise NotImplementedError

    def lower(self, x):
        """Return the grades at ``x``: a type-1 set's lower MF is its MF."""
        return self.membership(x)

    def upper(self, x):
        """Return the grades at ``x``: a type-1 set's upper MF is its MF."""
        return self.membership(x)


@dataclass(frozen=True)
class GaussianSet(_Type1Set):
    """Type-1 Gaussian set of Eq. 17.

    Parameters
    ----------
    mean : float
        Centre, in the variable's unit; finite.
    sigma : float
        Standard deviation, in the variable's unit; finite and positive.

    Raises
    ------
    ValueError
        If ``mean`` is not finite or ``sigma`` is not finite and positive.

    Examples
    --------
    >>> GaussianSet(mean=0.0, sigma=2.0).membership([0.0, 2.0]).round(6)
    array([1.      , 0.606531])
    """

    mean: float
    sigma: float
    kind = "gaussian"

    def __post_init__(self):
        object.__setattr__(self, "mean", finite_float("mean", self.mean))
        object.__setattr__(self, "sigma", positive_float("sigma", self.sigma))

    def membership(self, x):
        """Return the grades at ``x`` (Eq. 17), the shape of ``x``."""
        return _gauss(np.asarray(x, dtype=float), self.mean, self.sigma)

    def _gaussian_parameters(self):
        return (self.mean, self.mean, self.sigma, self.sigma)


@dataclass(frozen=True)
class TrapezoidalSet(_Type1Set):
    """Type-1 trapezoidal set; see :func:`trapezoidal` for the shape.

    Parameters
    ----------
    a, b, c, d : float
        Feet and shoulders, ``a <= b <= c <= d``, ``a < d``.

    Raises
    ------
    ValueError
        If a corner is not finite, the corners are out of order, or ``a == d``.

    Examples
    --------
    >>> TrapezoidalSet(0.0, 1.0, 2.0, 4.0).membership([0.5, 1.5, 3.0])
    array([0.5, 1. , 0.5])
    """

    a: float
    b: float
    c: float
    d: float
    kind = "trapezoidal"

    def __post_init__(self):
        corners = _checked_corners(("a", "b", "c", "d"), (self.a, self.b, self.c, self.d))
        for name, value in zip("abcd", corners, strict=True):
            object.__setattr__(self, name, value)

    def membership(self, x):
        """Return the grades at ``x``, the shape of ``x``."""
        return _trapezoid(np.asarray(x, dtype=float), self.a, self.b, self.c, self.d, 1.0)


@dataclass(frozen=True)
class TriangularSet(_Type1Set):
    """Type-1 triangular set; see :func:`triangular` for the shape.

    Parameters
    ----------
    a, b, c : float
        Left foot, apex, right foot, ``a <= b <= c``, ``a < c``.

    Raises
    ------
    ValueError
        If a corner is not finite, the corners are out of order, or ``a == c``.

    Examples
    --------
    >>> TriangularSet(0.0, 1.0, 3.0).membership([0.5, 2.0])
    array([0.5, 0.5])
    """

    a: float
    b: float
    c: float
    kind = "triangular"

    def __post_init__(self):
        corners = _checked_corners(("a", "b", "c"), (self.a, self.b, self.c))
        for name, value in zip("abc", corners, strict=True):
            object.__setattr__(self, name, value)

    def membership(self, x):
        """Return the grades at ``x``, the shape of ``x``."""
        return _trapezoid(np.asarray(x, dtype=float), self.a, self.b, self.b, self.c, 1.0)


@dataclass(frozen=True)
class IT2GaussianSet(FuzzySet):
    """Interval type-2 Gaussian set with uncertain mean ``m in [c1, c2]`` (Eq. 18, corrected).

    Parameters
    ----------
    c1, c2 : float
        Smallest and largest mean, ``c1 <= c2``, in the variable's unit; ``c1 == c2`` is a
        type-1 Gaussian with no footprint of uncertainty (FOU).
    sigma : float
        Standard deviation shared by every embedded Gaussian; finite and positive.

    Raises
    ------
    ValueError
        If a parameter is not finite, ``c1 > c2`` or ``sigma <= 0``.

    Notes
    -----
    The upper MF is 1 between the means and the outer Gaussians outside them; the lower MF is
    the Gaussian about the *farther* mean, switching at the midpoint of the means [2]_:

    .. math::

        \\bar\\mu(x) = \\begin{cases} N(c_1, \\sigma; x) & x < c_1 \\\\ 1 & c_1 \\le x \\le c_2
        \\\\ N(c_2, \\sigma; x) & x > c_2 \\end{cases}, \\qquad
        \\underline\\mu(x) = \\begin{cases} N(c_2, \\sigma; x) & x \\le (c_1 + c_2)/2 \\\\
        N(c_1, \\sigma; x) & x > (c_1 + c_2)/2 \\end{cases}

    with :math:`N(c, \\sigma; x) = \\exp(-\\tfrac12 ((x - c)/\\sigma)^2)`. Eq. 18 of [1]_ prints
    ``x + c``; the standard set, which is what its words and Fig. 3 describe, has ``x - c``
    (see "Assumptions and errata").

    Examples
    --------
    >>> s = IT2GaussianSet(c1=4.0, c2=6.0, sigma=1.0)
    >>> s.upper([3.0, 5.0, 7.0]).round(6)
    array([0.606531, 1.      , 0.606531])
    >>> s.lower([3.0, 5.0, 7.0]).round(6)
    array([0.011109, 0.606531, 0.011109])
    """

    c1: float
    c2: float
    sigma: float
    is_type2 = True
    kind = "it2-gaussian-uncertain-mean"

    def __post_init__(self):
        c1, c2 = finite_float("c1", self.c1), finite_float("c2", self.c2)
        ordered(("c1", "c2"), (c1, c2))
        object.__setattr__(self, "c1", c1)
        object.__setattr__(self, "c2", c2)
        object.__setattr__(self, "sigma", positive_float("sigma", self.sigma))

    @property
    def centre(self):
        """Midpoint of the means, the mean of the principal MF."""
        return 0.5 * (self.c1 + self.c2)

    def upper(self, x):
        """Return the upper MF at ``x`` (Eq. 18, left), the shape of ``x``."""
        x = np.asarray(x, dtype=float)
        distance = np.maximum(np.maximum(self.c1 - x, x - self.c2), 0.0)
        return np.asarray(numerics.exp(-0.5 * _square(distance / self.sigma)))

    def lower(self, x):
        """Return the lower MF at ``x`` (Eq. 18, right), the shape of ``x``."""
        x = np.asarray(x, dtype=float)
        distance = np.maximum(x - self.c1, self.c2 - x)  # to the farther mean
        return np.asarray(numerics.exp(-0.5 * _square(distance / self.sigma)))

    def principal(self):
        """Return the principal MF: the type-1 Gaussian at the midpoint of the means."""
        return GaussianSet(mean=self.centre, sigma=self.sigma)

    def scaled(self, fou_scale):
        """Return the set with the spread of its means scaled by ``fou_scale`` (>= 0).

        The centre and ``sigma`` stay; ``fou_scale=0`` gives a zero-width FOU.
        """
        fou_scale = finite_float("fou_scale", fou_scale)
        if fou_scale < 0:
            raise ValueError(f"`fou_scale` must be non-negative, got {fou_scale!r}")
        half = 0.5 * (self.c2 - self.c1) * fou_scale
        return IT2GaussianSet(c1=self.centre - half, c2=self.centre + half, sigma=self.sigma)

    def _gaussian_parameters(self):
        return (self.c1, self.c2, self.sigma, self.sigma)


@dataclass(frozen=True)
class IT2GaussianStdSet(FuzzySet):
    """Interval type-2 Gaussian set with uncertain standard deviation ``s in [sigma1, sigma2]``.

    Parameters
    ----------
    mean : float
        Centre, in the variable's unit; finite.
    sigma1, sigma2 : float
        Smallest and largest standard deviation, ``0 < sigma1 <= sigma2``.

    Raises
    ------
    ValueError
        If a parameter is not finite, a sigma is not positive, or ``sigma1 > sigma2``.

    Notes
    -----
    Upper MF :math:`N(m, \\sigma_2; x)`, lower MF :math:`N(m, \\sigma_1; x)` [2]_.

    Examples
    --------
    >>> s = IT2GaussianStdSet(mean=0.0, sigma1=1.0, sigma2=2.0)
    >>> s.interval(2.0).round(6)
    array([0.135335, 0.606531])
    """

    mean: float
    sigma1: float
    sigma2: float
    is_type2 = True
    kind = "it2-gaussian-uncertain-std"

    def __post_init__(self):
        object.__setattr__(self, "mean", finite_float("mean", self.mean))
        s1, s2 = positive_float("sigma1", self.sigma1), positive_float("sigma2", self.sigma2)
        ordered(("sigma1", "sigma2"), (s1, s2))
        object.__setattr__(self, "sigma1", s1)
        object.__setattr__(self, "sigma2", s2)

    def upper(self, x):
        """Return the upper MF at ``x``: the Gaussian of ``sigma2``."""
        return _gauss(np.asarray(x, dtype=float), self.mean, self.sigma2)

    def lower(self, x):
        """Return the lower MF at ``x``: the Gaussian of ``sigma1``."""
        return _gauss(np.asarray(x, dtype=float), self.mean, self.sigma1)

    def scaled(self, fou_scale):
        """Return the set with ``sigma2 - sigma1`` scaled by ``fou_scale`` about their midpoint."""
        fou_scale = finite_float("fou_scale", fou_scale)
        if fou_scale < 0:
            raise ValueError(f"`fou_scale` must be non-negative, got {fou_scale!r}")
        mid, half = 0.5 * (self.sigma1 + self.sigma2), 0.5 * (self.sigma2 - self.sigma1)
        return IT2GaussianStdSet(self.mean, mid - half * fou_scale, mid + half * fou_scale)

    def _gaussian_parameters(self):
        return (self.mean, self.mean, self.sigma1, self.sigma2)


@dataclass(frozen=True)
class IT2TrapezoidalSet(FuzzySet):
    """Interval type-2 trapezoidal set: an upper and a lower trapezoid.

    Parameters
    ----------
    upper_corners : tuple of 4 floats
        ``(a, b, c, d)`` of the upper MF, of height 1 (see :func:`trapezoidal`).
    lower_corners : tuple of 4 floats
        ``(a, b, c, d)`` of the lower MF.
    lower_height : float, default 1.0
        Plateau grade of the lower MF, in (0, 1].

    Raises
    ------
    ValueError
        If a corner is not finite or out of order, ``lower_height`` is outside (0, 1], or the
        lower MF exceeds the upper MF somewhere.

    Notes
    -----
    The lower trapezoid lies under the upper one everywhere if and only if its support lies
    inside the upper support and the upper MF reaches ``lower_height`` at the lower shoulders
    ``b`` and ``c``: the upper MF is concave on its support and the lower MF is linear between
    its corners, so their difference is smallest at those corners.

    Examples
    --------
    >>> s = IT2TrapezoidalSet((0.0, 2.0, 4.0, 6.0), (1.0, 2.5, 3.5, 5.0), lower_height=0.8)
    >>> s.interval([2.0, 3.0]).round(6)
    array([[0.533333, 1.      ],
           [0.8     , 1.      ]])
    """

    upper_corners: tuple
    lower_corners: tuple
    lower_height: float = 1.0
    is_type2 = True
    kind = "it2-trapezoidal"

    def __post_init__(self):
        up = _checked_corners(("upper a", "upper b", "upper c", "upper d"), self.upper_corners)
        lo = _checked_corners(("lower a", "lower b", "lower c", "lower d"), self.lower_corners)
        height = _checked_height("lower_height", self.lower_height)
        _check_lower_inside(up, lo, height)
        object.__setattr__(self, "upper_corners", up)
        object.__setattr__(self, "lower_corners", lo)
        object.__setattr__(self, "lower_height", height)

    def upper(self, x):
        """Return the upper MF at ``x``, the shape of ``x``."""
        return _trapezoid(np.asarray(x, dtype=float), *self.upper_corners, 1.0)

    def lower(self, x):
        """Return the lower MF at ``x``, the shape of ``x``."""
        return _trapezoid(np.asarray(x, dtype=float), *self.lower_corners, self.lower_height)


@dataclass(frozen=True)
class IT2TriangularSet(FuzzySet):
    """Interval type-2 triangular set: an upper and a lower triangle.

    Parameters
    ----------
    upper_corners : tuple of 3 floats
        ``(a, b, c)`` of the upper MF, of height 1 (see :func:`triangular`).
    lower_corners : tuple of 3 floats
        ``(a, b, c)`` of the lower MF.
    lower_height : float, default 1.0
        Apex grade of the lower MF, in (0, 1].

    Raises
    ------
    ValueError
        If a corner is not finite or out of order, ``lower_height`` is outside (0, 1], or the
        lower MF exceeds the upper MF somewhere (checked as for :class:`IT2TrapezoidalSet`).

    Examples
    --------
    >>> s = IT2TriangularSet((0.0, 2.0, 4.0), (1.0, 2.0, 3.0), lower_height=0.5)
    >>> s.interval(1.5)
    array([0.25, 0.75])
    """

    upper_corners: tuple
    lower_corners: tuple
    lower_height: float = 1.0
    is_type2 = True
    kind = "it2-triangular"

    def __post_init__(self):
        up = _checked_corners(("upper a", "upper b", "upper c"), self.upper_corners)
        lo = _checked_corners(("lower a", "lower b", "lower c"), self.lower_corners)
        height = _checked_height("lower_height", self.lower_height)
        _check_lower_inside(_as_trapezoid(up), _as_trapezoid(lo), height)
        object.__setattr__(self, "upper_corners", up)
        object.__setattr__(self, "lower_corners", lo)
        object.__setattr__(self, "lower_height", height)

    def upper(self, x):
        """Return the upper MF at ``x``, the shape of ``x``."""
        return _trapezoid(np.asarray(x, dtype=float), *_as_trapezoid(self.upper_corners), 1.0)

    def lower(self, x):
        """Return the lower MF at ``x``, the shape of ``x``."""
        corners = _as_trapezoid(self.lower_corners)
        return _trapezoid(np.asarray(x, dtype=float), *corners, self.lower_height)


# --- helpers -------------------------------------------------------------------------------


def _square(z):
    # z * z, not z ** 2: for a numpy scalar ``**`` is the C library's pow (CPU-dependent bits)
    return z * z


def _gauss(x, mean, sigma):
    return np.asarray(numerics.exp(-0.5 * _square((x - mean) / sigma)))


def _trapezoid(x, a, b, c, d, height):
    """Trapezoid on [a, d] with plateau [b, c]; vertical edges where a == b or c == d."""
    rise = (x - a) / (b - a) if b > a else np.where(x >= a, 1.0, 0.0)
    fall = (d - x) / (d - c) if d > c else np.where(x <= d, 1.0, 0.0)
    return np.asarray(height * np.clip(np.minimum(rise, fall), 0.0, 1.0))


def _as_trapezoid(corners):
    a, b, c = corners
    return (a, b, b, c)


def _checked_corners(names, corners):
    corners = tuple(corners)
    if len(corners) != len(names):
        raise ValueError(f"expected {len(names)} corners {', '.join(names)}, got {corners!r}")
    values = tuple(finite_float(name, value) for name, value in zip(names, corners, strict=True))
    ordered(names, values)
    if values[0] == values[-1]:
        raise ValueError(
            f"`{names[0]}` must be below `{names[-1]}` (the support has zero width), "
            f"got {values!r}"
        )
    return values


def _checked_height(name, height):
    height = finite_float(name, height)
    if not 0.0 < height <= 1.0:
        raise ValueError(f"`{name}` must lie in (0, 1], got {height!r}")
    return height


def _check_lower_inside(upper, lower, height):
    """Raise unless the lower trapezoid lies under the upper one everywhere."""
    ua, _, _, ud = upper
    la, lb, lc, ld = lower
    if la < ua or ld > ud:
        raise ValueError(
            f"`lower_corners` support [{la}, {ld}] must lie inside the upper support "
            f"[{ua}, {ud}]: the lower MF may not exceed the upper MF"
        )
    at_shoulders = _trapezoid(np.array([lb, lc]), *upper, 1.0)
    if np.any(at_shoulders < height):
        raise ValueError(
            f"the lower MF (height {height}) exceeds the upper MF at its shoulders "
            f"{(lb, lc)}, where the upper grades are {tuple(at_shoulders.round(6))}"
        )
