"""Type reduction and defuzzification of interval type-2 fuzzy sets (Eqs 20-23 of [1]_).

Centre-of-sets type reduction turns the firing intervals ``[f_lower_i, f_upper_i]`` of ``M``
rules and the centroid intervals ``[y_left_i, y_right_i]`` of their consequents into one
interval ``[yl, yr]``:

.. math::

    y_l = \\min_{f_i \\in [\\underline f_i, \\bar f_i]}
          \\frac{\\sum_i y^i_l f_i}{\\sum_i f_i}, \\qquad
    y_r = \\max_{f_i \\in [\\underline f_i, \\bar f_i]}
          \\frac{\\sum_i y^i_r f_i}{\\sum_i f_i}.

A ratio of linear forms takes its extremes over a box at corners, so both are found among the
``2**M`` corner firing patterns (``method="exhaustive"``, the slow and obviously correct
reference). With the ``y`` sorted, the optimal corner gives the upper firing to every rule
below a switch point and the lower firing to the rest (the reverse for ``yr``), so only
``M + 1`` candidates remain (``method="switch"``, the exact, iteration-free engine of the
systems). The published iterative algorithms find the same switch point: Karnik-Mendel
(``"km"``, Eqs 20-22, [2]_), enhanced KM (``"ekm"``, [3]_) and EIASC (``"eiasc"``, [4]_). The
Nie-Tan and Wu-Mendel formulas are closed-form *approximations* (:func:`nie_tan`,
:func:`wu_mendel`). The midpoint of the interval is the crisp output (Eq. 23,
:func:`midpoint`).

Every function broadcasts its four inputs; the last axis holds the rules and is dropped from
the outputs. Where no rule fires (every upper firing strength is 0) the result is ``fallback``.

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
.. [2] N. N. Karnik and J. M. Mendel, "Centroid of a type-2 fuzzy set", *Information
   Sciences* 132 (2001) 195-220; J. M. Mendel, *Uncertain Rule-Based Fuzzy Logic Systems*,
   Prentice-Hall, 2001, Section 9.5 and Example 9-4.
.. [3] D. Wu and J. M. Mendel, "Enhanced Karnik-Mendel algorithms", *IEEE Transactions on
   Fuzzy Systems* 17(4) (2009) 923-934.
.. [4] D. Wu and M. Nie, "Comparison and practical implementation of type-reduction
   algorithms for type-2 fuzzy sets and systems", *Proc. FUZZ-IEEE* (2011) 2131-2138.
.. [5] M. Nie and W. W. Tan, "Towards an efficient type-reduction method for interval type-2
   fuzzy logic systems", *Proc. FUZZ-IEEE* (2008) 1425-1432.
.. [6] H. Wu and J. M. Mendel, "Uncertainty bounds and their use in the design of interval
   type-2 fuzzy logic systems", *IEEE Transactions on Fuzzy Systems* 10(5) (2002) 622-639.
"""

import math

import numpy as np

from formation import numerics
from formation._validation import choice, finite_array, first_bad, real_number

__all__ = [
    "CENTROID_METHODS",
    "TYPE_REDUCTION_METHODS",
    "centroid",
    "divide_where_positive",
    "karnik_mendel_trace",
    "midpoint",
    "nie_tan",
    "switch_point_matrix",
    "type_reduce",
    "uncertainty_bounds",
    "wu_mendel",
]

#: Exact type reducers accepted by :func:`type_reduce`.
TYPE_REDUCTION_METHODS = ("km", "ekm", "eiasc", "exhaustive", "switch")
#: Methods accepted by :func:`centroid` (the exhaustive search is hopeless on a fine grid).
CENTROID_METHODS = ("km", "ekm", "eiasc", "switch")
#: Largest rule count the exhaustive search accepts (2**20 corners per case).
MAX_EXHAUSTIVE_RULES = 20


def type_reduce(y_left, y_right, f_lower, f_upper, *, method="km", fallback=np.nan):
    """Centre-of-sets type reduction: the interval ``[yl, yr]`` of Eqs 20-22.

    Parameters
    ----------
    y_left, y_right : (..., M) array_like
        Left and right ends of each rule consequent's centroid interval,
        ``y_left <= y_right``, in the output's unit; any order of the rules.
    f_lower, f_upper : (..., M) array_like
        Lower and upper firing strengths, ``0 <= f_lower <= f_upper``.
    method : {"km", "ekm", "eiasc", "exhaustive", "switch"}
        Karnik-Mendel (Eqs 20-22 of [1]_, [2]_), enhanced KM [3]_, EIASC [4]_, the search
        over all ``2**M`` corners (``M <= 20``), or the evaluation of all ``M + 1`` switch
        points. All are exact; they differ only in speed.
    fallback : float, default nan
        Returned for both ends where no rule fires (all ``f_upper`` are 0). NaN by default,
        so that "no rule fired" cannot pass for an answer; systems pass a finite value.

    Returns
    -------
    yl, yr : ndarray, shape (...)
        Ends of the type-reduced interval, ``yl <= yr``.

    Raises
    ------
    ValueError
        If the inputs do not broadcast, have no rule axis, are not finite, or break
        ``y_left <= y_right`` or ``0 <= f_lower <= f_upper``; if ``method`` is unknown, or
        ``"exhaustive"`` with more than 20 rules.

    Notes
    -----
    KM, as printed in Eqs 20-22 of [1]_ for ``yl`` (``yr`` mirrors it): sort the ``y``;
    start from the midpoint firing ``f_i = (f_lower_i + f_upper_i) / 2`` and its weighted
    average ``y'``; find the switch point ``k`` with ``y_k <= y' <= y_{k+1}``; give the upper
    firing to rules ``1..k`` and the lower firing to the rest, giving ``y''``; repeat until
    ``y''`` equals ``y'``. EKM starts at ``k = round(M / 2.4)`` (``M / 1.7`` for ``yr``) and
    stops when ``k`` repeats; EIASC moves the switch point one rule at a time from the end.
    Each stops at the exact optimum: where ``y_k <= y <= y_{k+1}`` no single change of firing
    lowers the average, and for a ratio of linear forms on a box that local test is global
    [2]_. ``yr`` is computed as ``-yl`` of the mirrored problem (``-y``, rules reversed), which
    is the published right-end iteration step for step.

    Departures from the printed algorithms, none of which changes an exact result: EKM
    recomputes its two sums at each move instead of updating them incrementally (vectorised
    this costs nothing, and it avoids cancellation when firing strengths differ by many orders
    of magnitude); KM and EKM decide the side of the rules next to the switch point from the
    sign of ``sum_i (y_i - y_k) w_i`` rather than by comparing ``y_k`` with a rounded average
    (rule ``k`` adds exactly 0 to it, so a rule that carries most of the weight and sits at the
    average cannot hide the others), and they return the smallest average met (each one is
    attained inside the box, so none is below ``yl``).

    Degenerate inputs are handled explicitly. Ties and zero-width intervals need nothing
    special: any tie order gives the same value, and a rule whose ``y`` equals the average
    takes its lower firing. Rules with ``f_upper = 0`` contribute to no corner; the switch
    point is never placed before the first firing rule (after the last, for ``yr``), which
    the exact iteration satisfies anyway, so no step divides by zero. The
    firing strengths of each case are first divided by their largest value, which leaves the
    result unchanged and keeps tiny strengths from losing precision.

    Examples
    --------
    >>> yl, yr = type_reduce([0.0, 1.0], [0.0, 1.0], [0.5, 0.5], [1.0, 1.0])
    >>> float(yl), float(yr)
    (0.3333333333333333, 0.6666666666666666)
    """
    choice("method", method, TYPE_REDUCTION_METHODS)
    names = ("y_left", "y_right", "f_lower", "f_upper")
    y_left, y_right, f_lower, f_upper = _checked(names, (y_left, y_right, f_lower, f_upper))
    if method == "exhaustive" and y_left.shape[-1] > MAX_EXHAUSTIVE_RULES:
        raise ValueError(
            f"`method` 'exhaustive' enumerates 2**M corners and accepts at most "
            f"{MAX_EXHAUSTIVE_RULES} rules, got M = {y_left.shape[-1]}"
        )
    real_number("fallback", fallback)
    return _type_reduce(y_left, y_right, f_lower, f_upper, method, fallback)


def centroid(x, lower, upper, *, method="km"):
    """Centroid ``[cl, cr]`` of an interval type-2 set sampled on a discretised domain.

    Parameters
    ----------
    x : (..., N) array_like
        Points of the domain, any order, in the variable's unit.
    lower, upper : (..., N) array_like
        Lower and upper membership grades at ``x``, ``0 <= lower <= upper``; they broadcast
        against ``x``.
    method : {"km", "ekm", "eiasc", "switch"}
        The algorithm (all exact on the grid; see :func:`type_reduce`).

    Returns
    -------
    cl, cr : ndarray, shape (...)
        Left and right ends of the centroid.

    Raises
    ------
    ValueError
        As :func:`type_reduce`, with the parameters named ``x``, ``lower``, ``upper``; and if
        ``upper`` is zero at every point (the set has no centroid).

    Notes
    -----
    The centroid of an IT2 set is the type reduction of its vertical slices [2]_:
    :math:`c_l = \\min \\sum_j x_j \\theta_j / \\sum_j \\theta_j` over
    :math:`\\theta_j \\in [\\underline\\mu(x_j), \\bar\\mu(x_j)]`, and :math:`c_r` the maximum.
    Systems compute each consequent's centroid once, when they are built.

    Examples
    --------
    Mendel (2001), Example 9-4: uncertain mean in [4, 6], sigma 1, on ``linspace(0, 10, 101)``.

    >>> from formation.fuzzy.sets import IT2GaussianSet
    >>> s, x = IT2GaussianSet(4.0, 6.0, 1.0), np.linspace(0.0, 10.0, 101)
    >>> cl, cr = centroid(x, s.lower(x), s.upper(x))
    >>> round(float(cl), 5), round(float(cr), 5)
    (3.90697, 6.09303)
    """
    choice("method", method, CENTROID_METHODS)
    x, _, lower, upper = _checked(("x", "x", "lower", "upper"), (x, x, lower, upper))
    empty = ~np.any(upper > 0, axis=-1)
    if np.any(empty):
        raise ValueError(f"`upper` is zero at every point of `x` (index {first_bad(empty)})")
    return _type_reduce(x, x, lower, upper, method, np.nan)


def midpoint(yl, yr):
    """Defuzzify a type-reduced interval by its midpoint (Eq. 23).

    Parameters
    ----------
    yl, yr : array_like
        Ends of the interval, broadcasting against each other.

    Returns
    -------
    ndarray
        :math:`y = (y_l + y_r) / 2`.

    Examples
    --------
    >>> midpoint(1.0, 2.0)
    array(1.5)
    """
    return np.asarray(0.5 * (np.asarray(yl, dtype=float) + np.asarray(yr, dtype=float)))


def nie_tan(y_left, y_right, f_lower, f_upper, *, fallback=np.nan):
    """Nie-Tan closed-form output: an approximation of KM type reduction plus Eq. 23.

    Parameters
    ----------
    y_left, y_right, f_lower, f_upper : (..., M) array_like
        As for :func:`type_reduce`.
    fallback : float, default nan
        Returned where no rule fires.

    Returns
    -------
    ndarray, shape (...)
        The crisp output.

    Raises
    ------
    ValueError
        As for :func:`type_reduce`.

    Notes
    -----
    Nie and Tan [5]_ replace the type-reduced interval by the weighted average with the
    average of the lower and upper firing, here with each consequent at its centroid's
    midpoint: :math:`y = \\sum_i \\tfrac12(y^i_l + y^i_r)(\\underline f_i + \\bar f_i) /
    \\sum_i (\\underline f_i + \\bar f_i)`. It is *not* equal to the midpoint of the KM
    interval in general; it is cheaper and has no iterations.

    Examples
    --------
    >>> float(nie_tan([0.0, 1.0], [0.0, 1.0], [0.5, 0.0], [1.0, 1.0]))
    0.4
    """
    names = ("y_left", "y_right", "f_lower", "f_upper")
    y_left, y_right, f_lower, f_upper = _checked(names, (y_left, y_right, f_lower, f_upper))
    weight = f_lower + f_upper
    den = weight.sum(axis=-1)
    num = (0.5 * (y_left + y_right) * weight).sum(axis=-1)
    real_number("fallback", fallback)
    return _safe_ratio(num, den, fallback)


def uncertainty_bounds(y_left, y_right, f_lower, f_upper):
    """Wu-Mendel inner and outer bounds on the type-reduced interval, without iterating.

    Parameters
    ----------
    y_left, y_right, f_lower, f_upper : (..., M) array_like
        As for :func:`type_reduce`.

    Returns
    -------
    yl_low, yl_high, yr_low, yr_high : ndarray, shape (...)
        Bounds with ``yl_low <= yl <= yl_high`` and ``yr_low <= yr <= yr_high``, where
        ``[yl, yr]`` is the exact interval; NaN where no rule fires.

    Raises
    ------
    ValueError
        As for :func:`type_reduce`.

    Notes
    -----
    Theorem 1 of [6]_. With the rules that fire, :math:`y^{(0)}_l = \\sum \\underline f_i
    y^i_l / \\sum \\underline f_i`, :math:`y^{(M)}_l = \\sum \\bar f_i y^i_l / \\sum \\bar f_i`
    (likewise for ``r``), and :math:`y^1, y^M` the smallest and largest consequent ends:

    .. math::

        \\bar y_l = \\min(y^{(0)}_l, y^{(M)}_l), \\quad
        \\underline y_l = \\bar y_l - \\frac{\\sum(\\bar f_i - \\underline f_i)}
        {\\sum \\bar f_i \\sum \\underline f_i}
        \\frac{\\sum \\underline f_i (y^i_l - y^1_l) \\sum \\bar f_i (y^M_l - y^i_l)}
        {\\sum \\underline f_i (y^i_l - y^1_l) + \\sum \\bar f_i (y^M_l - y^i_l)},

    .. math::

        \\underline y_r = \\max(y^{(0)}_r, y^{(M)}_r), \\quad
        \\bar y_r = \\underline y_r + \\frac{\\sum(\\bar f_i - \\underline f_i)}
        {\\sum \\bar f_i \\sum \\underline f_i}
        \\frac{\\sum \\bar f_i (y^i_r - y^1_r) \\sum \\underline f_i (y^M_r - y^i_r)}
        {\\sum \\bar f_i (y^i_r - y^1_r) + \\sum \\underline f_i (y^M_r - y^i_r)}.

    Rules that do not fire are left out of :math:`y^1, y^M` (they are in no weighted average),
    which only tightens the bounds. Where every lower firing is 0 the theorem does not apply,
    but the interval is then known exactly: all weight may sit on one firing rule, so
    ``yl`` is the smallest ``y_left`` and ``yr`` the largest ``y_right`` of the firing rules;
    both bounds are set to it. A zero fraction (all firing rules at one ``y``) adds nothing.

    Examples
    --------
    >>> b = uncertainty_bounds([0.0, 1.0], [0.0, 1.0], [0.5, 0.5], [1.0, 1.0])
    >>> [round(float(v), 4) for v in b]
    [0.3333, 0.5, 0.5, 0.6667]
    """
    names = ("y_left", "y_right", "f_lower", "f_upper")
    y_left, y_right, f_lower, f_upper = _checked(names, (y_left, y_right, f_lower, f_upper))
    active = f_upper > 0
    fired = active.any(axis=-1)
    sum_lo, sum_up = f_lower.sum(axis=-1), f_upper.sum(axis=-1)
    spread = (f_upper - f_lower).sum(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        factor = spread / (sum_up * sum_lo)
        bounds = []
        for y, left in ((y_left, True), (y_right, False)):
            y_first = np.where(active, y, np.inf).min(axis=-1)
            y_last = np.where(active, y, -np.inf).max(axis=-1)
            first, last = y_first[..., None], y_last[..., None]
            avg_lo = (f_lower * y).sum(axis=-1) / sum_lo
            avg_up = (f_upper * y).sum(axis=-1) / sum_up
            if left:
                p = (f_lower * np.where(active, y - first, 0.0)).sum(axis=-1)
                q = (f_upper * np.where(active, last - y, 0.0)).sum(axis=-1)
                inner = np.minimum(avg_lo, avg_up)
            else:
                p = (f_upper * np.where(active, y - first, 0.0)).sum(axis=-1)
                q = (f_lower * np.where(active, last - y, 0.0)).sum(axis=-1)
                inner = np.maximum(avg_lo, avg_up)
            gap = np.where(p + q > 0, factor * p * q / (p + q), 0.0)
            outer = inner - gap if left else inner + gap
            exact = y_first if left else y_last  # every lower firing is 0
            inner = np.where(sum_lo > 0, inner, exact)
            outer = np.where(sum_lo > 0, outer, exact)
            bounds += [outer, inner] if left else [inner, outer]
    return tuple(np.where(fired, b, np.nan) for b in bounds)


def wu_mendel(y_left, y_right, f_lower, f_upper):
    """Wu-Mendel approximation of ``[yl, yr]``: the midpoints of the uncertainty bounds.

    Parameters
    ----------
    y_left, y_right, f_lower, f_upper : (..., M) array_like
        As for :func:`type_reduce`.

    Returns
    -------
    yl, yr : ndarray, shape (...)
        Approximate ends, ``(yl_low + yl_high) / 2`` and ``(yr_low + yr_high) / 2`` of
        :func:`uncertainty_bounds`; an *approximation*, within half the bounds' width of the
        exact ends. NaN where no rule fires.

    Raises
    ------
    ValueError
        As for :func:`type_reduce`.

    Notes
    -----
    Eq. 23 of [1]_ on this interval gives the Wu-Mendel crisp output of [6]_.

    Examples
    --------
    >>> yl, yr = wu_mendel([0.0, 1.0], [0.0, 1.0], [0.5, 0.5], [1.0, 1.0])
    >>> round(float(yl), 4), round(float(yr), 4)
    (0.4167, 0.5833)
    """
    yl_low, yl_high, yr_low, yr_high = uncertainty_bounds(y_left, y_right, f_lower, f_upper)
    return np.asarray(0.5 * (yl_low + yl_high)), np.asarray(0.5 * (yr_low + yr_high))


def karnik_mendel_trace(y_left, y_right, f_lower, f_upper):
    """Record the Karnik-Mendel iterations of one type reduction, step by step.

    Parameters
    ----------
    y_left, y_right, f_lower, f_upper : (M,) array_like
        One case, as for :func:`type_reduce`; at least one rule must fire.

    Returns
    -------
    pandas.DataFrame
        One row per iteration and end, with columns ``end`` ("left" or "right"),
        ``iteration`` (0 is the start from the midpoint firing, Eqs 20-21; each later ``y`` is
        Eq. 22 with the previous row's switch point), ``y``, and ``switch_point``, the ``k``
        found from that ``y`` (``y_k <= y <= y_{k+1}`` in the sorted list; rules ``1..k``
        take the upper firing for ``yl``, the lower firing for ``yr``). The iteration stops
        when the switch point repeats; the last ``y`` is the end of the interval.

    Raises
    ------
    ValueError
        As for :func:`type_reduce`; and if the inputs are not one-dimensional or no rule
        fires.

    Examples
    --------
    >>> t = karnik_mendel_trace([0.0, 1.0, 2.0], [0.0, 1.0, 2.0], [0.2, 0.2, 0.2], [1.0, 1.0, 1.0])
    >>> t.groupby("end")["switch_point"].apply(list).to_dict()
    {'left': [1, 1], 'right': [2, 2]}
    >>> t.groupby("end")["y"].last().round(4).to_dict()
    {'left': 0.4286, 'right': 1.5714}
    """
    import pandas as pd

    names = ("y_left", "y_right", "f_lower", "f_upper")
    y_left, y_right, f_lower, f_upper = _checked(names, (y_left, y_right, f_lower, f_upper))
    if y_left.ndim != 1:
        raise ValueError(f"the inputs must be one case of shape (M,), got shape {y_left.shape}")
    if not np.any(f_upper > 0):
        raise ValueError("no rule fires: every `f_upper` is 0")
    rows = []
    m = y_left.shape[-1]
    for end, y_in in (("left", y_left), ("right", y_right)):
        trace = []
        if end == "left":
            _km_left(*_sorted(y_in, f_lower, f_upper), trace=trace)
        else:  # computed on the mirror problem: translate back
            _km_right(*_sorted(y_in, f_lower, f_upper), trace=trace)
            trace = [(m - k, -y) for k, y in trace]
        rows += [
            {"end": end, "iteration": i, "y": float(y), "switch_point": int(k)}
            for i, (k, y) in enumerate(trace)
        ]
    return pd.DataFrame(rows)


# --- the algorithms, on validated arrays -----------------------------------------------------


def _type_reduce(y_left, y_right, f_lower, f_upper, method, fallback):
    fired = np.any(f_upper > 0, axis=-1)
    if not np.all(fired):
        # Give rows where nothing fires a harmless firing pattern, so that no algorithm meets
        # 0/0; their results are replaced by `fallback` below.
        f_lower = np.where(fired[..., None], f_lower, 1.0)
        f_upper = np.where(fired[..., None], f_upper, 1.0)
    # The result is invariant to scaling all firing strengths of a case; scaling the largest to
    # 1 keeps tiny (subnormal) strengths from losing their precision.
    scale = f_upper.max(axis=-1, keepdims=True)
    f_lower, f_upper = f_lower / scale, f_upper / scale
    if method == "exhaustive":
        yl, yr = _exhaustive(y_left, y_right, f_lower, f_upper)
    else:
        left, right = _ALGORITHMS[method]
        yl = left(*_sorted(y_left, f_lower, f_upper))
        yr = right(*_sorted(y_right, f_lower, f_upper))
    return np.where(fired, yl, fallback), np.where(fired, yr, fallback)


def _sorted(y, f_lower, f_upper):
    """The rules in ascending order of ``y`` (stable), with their firing strengths."""
    y, f_lower, f_upper = np.broadcast_arrays(y, f_lower, f_upper)
    order = np.argsort(y, axis=-1, kind="stable")
    take = np.take_along_axis
    return take(y, order, -1), take(f_lower, order, -1), take(f_upper, order, -1)


def _weighted_average(y, w):
    return (y * w).sum(axis=-1) / w.sum(axis=-1)


def _first_firing(f_upper):
    """Position of the first rule that fires (sorted order)."""
    return np.argmax(f_upper > 0, axis=-1)


def _last_firing(f_upper):
    """Position of the last rule that fires (sorted order)."""
    m = f_upper.shape[-1]
    return m - 1 - np.argmax(f_upper[..., ::-1] > 0, axis=-1)


def _descend(y, f_lower, f_upper, weights, k_previous, trace=None):
    """The Karnik-Mendel iteration for ``yl`` on sorted ``y``, from the firing ``weights``.

    Repeats: find the switch point ``k`` of the current average (``y_k < y <= y_{k+1}``: the
    rules below take the upper firing; a rule equal to the average takes the lower one, which
    cannot move an average equal to its own ``y``), then the average of that pattern (Eq. 22).
    It stops when ``k`` repeats, the exact test of Karnik and Mendel. Against rounding, the
    side of the rules at the boundary is decided from ``sum_i (y_i - y_k) w_i``, the sign of
    ``y - y_k`` to which rule ``k`` itself adds exactly 0: a dominant weight on a rule that
    sits at the average cannot then hide the others. The smallest average seen is returned;
    each is attained by a firing in the box, so none lies below the true ``yl``.
    """
    m = y.shape[-1]
    position = np.arange(m)
    k_min = _first_firing(f_upper) + 1  # never leave the first firing rule on its lower firing
    current = _weighted_average(y, weights)
    best, done = current, np.zeros(np.shape(current), dtype=bool)
    for _ in range(m + 2):  # KM converges in at most M iterations [3]
        k = _switch_point(y, weights, current)
        k = np.maximum(k, k_min)
        done = done | (k == k_previous)
        if trace is not None:
            trace.append((k, current))
        if np.all(done):
            break
        weights = np.where(position < k[..., None], f_upper, f_lower)
        new = _weighted_average(y, weights)
        best = np.where(done, best, np.minimum(best, new))
        current, k_previous = new, k
    return best


def _switch_point(y, weights, current):
    """Number of rules strictly below the weighted average, boundary rules checked exactly."""
    m = y.shape[-1]
    k = (y < current[..., None]).sum(axis=-1)

    def below(j):  # is rule j strictly below the average? sign of sum_i (y_i - y_j) w_i
        yj = np.take_along_axis(y, np.clip(j, 0, m - 1)[..., None], axis=-1)
        return ((y - yj) * weights).sum(axis=-1) > 0

    for _ in range(m):  # rounding misplaces at most the rules within rounding of the average
        down = (k > 0) & ~below(k - 1)
        up = (k < m) & below(k)
        if not np.any(down | up):
            break
        k = k - down + (up & ~down)
    return k


def _reflected(y, f_lower, f_upper):
    """The mirror problem: ``yr`` of ``y`` is ``-yl`` of ``-y``, rules in reversed order."""
    return -y[..., ::-1], f_lower[..., ::-1], f_upper[..., ::-1]


def _km_left(y, f_lower, f_upper, trace=None):
    """Karnik-Mendel (Eqs 20-22) for ``yl``: start from the midpoint firing."""
    return _descend(y, f_lower, f_upper, 0.5 * (f_lower + f_upper), -1, trace)  # Eqs 20-21


def _km_right(y, f_lower, f_upper, trace=None):
    """Karnik-Mendel for ``yr``, the mirror image of ``yl`` step for step."""
    return -_km_left(*_reflected(y, f_lower, f_upper), trace)


def _ekm_start(y, f_lower, f_upper, k):
    k = np.maximum(k, _first_firing(f_upper) + 1)
    return np.where(np.arange(y.shape[-1]) < k[..., None], f_upper, f_lower), k


def _ekm_left(y, f_lower, f_upper):
    """Enhanced KM (Wu and Mendel 2009) for ``yl``: start at ``k = round(M / 2.4)``."""
    m = y.shape[-1]
    start, k = _ekm_start(y, f_lower, f_upper, np.clip(math.floor(m / 2.4 + 0.5), 1, m))
    return _descend(y, f_lower, f_upper, start, k)


def _ekm_right(y, f_lower, f_upper):
    """Enhanced KM for ``yr``: ``round(M / 1.7)`` leading rules on their lower firing."""
    m = y.shape[-1]
    z, f_lower, f_upper = _reflected(y, f_lower, f_upper)
    k_right = np.clip(math.floor(m / 1.7 + 0.5), 0, m - 1)
    start, k = _ekm_start(z, f_lower, f_upper, np.asarray(m - k_right))
    return -_descend(z, f_lower, f_upper, start, k)


def _eiasc_left(y, f_lower, f_upper):
    """EIASC (Wu and Nie 2011) for ``yl``: raise the rules to the upper firing from the left."""
    m = y.shape[-1]
    delta = f_upper - f_lower
    a, b = (y * f_lower).sum(axis=-1), f_lower.sum(axis=-1)
    result = np.full(a.shape, np.nan)
    done = np.zeros(a.shape, dtype=bool)
    for i in range(m):
        a = a + np.where(done, 0.0, y[..., i] * delta[..., i])
        b = b + np.where(done, 0.0, delta[..., i])
        current = divide_where_positive(a, b, np.nan)  # 0/0 while no firing rule is counted: go on
        stop = ~done & ((i == m - 1) | (current <= y[..., min(i + 1, m - 1)]))
        result = np.where(stop, current, result)
        done |= stop
        if np.all(done):
            break
    return result


def _eiasc_right(y, f_lower, f_upper):
    """EIASC for ``yr``, from the right: the mirror image of ``yl`` step for step."""
    return -_eiasc_left(*_reflected(y, f_lower, f_upper))


def _switch_left(y, f_lower, f_upper):
    """Evaluate all ``M + 1`` switch points for ``yl`` on sorted ``y``; keep the smallest."""
    num = _prefix(y * f_upper) + _suffix(y * f_lower)
    den = _prefix(f_upper) + _suffix(f_lower)  # sums of non-negative terms: 0 only if all are
    return divide_where_positive(num, den, np.inf).min(axis=-1)


def _switch_right(y, f_lower, f_upper):
    """All switch points for ``yr``: the mirror image of ``yl``."""
    return -_switch_left(*_reflected(y, f_lower, f_upper))


def _prefix(v):
    """``out[..., k] = sum(v[..., :k])`` for k = 0..M."""
    out = np.zeros((*v.shape[:-1], v.shape[-1] + 1))
    np.cumsum(v, axis=-1, out=out[..., 1:])
    return out


def _suffix(v):
    """``out[..., k] = sum(v[..., k:])`` for k = 0..M."""
    return _prefix(v[..., ::-1])[..., ::-1]


def _exhaustive(y_left, y_right, f_lower, f_upper):
    """Search all ``2**M`` corner firing patterns: the reference for every other method."""
    m = y_left.shape[-1]
    corners = (np.arange(2**m)[:, None] >> np.arange(m)) & 1  # (2**M, M): 1 = upper firing
    up, lo = corners.T.astype(float), (1 - corners).T.astype(float)  # (M, 2**M)
    den = numerics.matmul(f_lower, lo) + numerics.matmul(f_upper, up)
    yl = divide_where_positive(
        numerics.matmul((y_left * f_lower), lo) + numerics.matmul((y_left * f_upper), up),
        den,
        np.inf,
    ).min(axis=-1)
    yr = divide_where_positive(
        numerics.matmul((y_right * f_lower), lo) + numerics.matmul((y_right * f_upper), up),
        den,
        -np.inf,
    ).max(axis=-1)
    return yl, yr


def divide_where_positive(num, den, empty):
    """Return ``num / den`` where ``den > 0`` and ``empty`` elsewhere, without warnings.

    Parameters
    ----------
    num, den : array_like
        Numerator and denominator; broadcast together.
    empty : float
        The value where ``den <= 0`` (a rule base that fires nothing, Eqs 20-21).

    Returns
    -------
    ndarray
        The broadcast shape of ``num`` and ``den``.
    """
    out = np.full(np.broadcast_shapes(np.shape(num), np.shape(den)), empty)
    return np.divide(num, den, out=out, where=den > 0)


def _safe_ratio(num, den, fallback):
    return np.where(den > 0, divide_where_positive(num, den, 0.0), fallback)


_ALGORITHMS = {
    "km": (_km_left, _km_right),
    "ekm": (_ekm_left, _ekm_right),
    "eiasc": (_eiasc_left, _eiasc_right),
    "switch": (_switch_left, _switch_right),
}


# --- the systems' engine ------------------------------------------------------------------


def switch_point_matrix(z):
    """Linear maps giving the weighted average of ``z`` at every distinct switch point.

    For fixed consequents the switch-point sums are linear in the firing strengths. Rules with
    equal ``z`` always fall on the same side of the optimum (or do not matter, when equal to
    it), so the candidates are the ``G + 1`` switch points between the ``G`` distinct values
    of ``z``, not all ``M + 1``. Returns ``(num, den)``, each ``(2M, G + 1)``: with
    ``f = concat(f_lower, f_upper)``, ``f @ num`` and ``f @ den`` are the numerator and
    denominator at switch point ``k`` (the rules in the ``k`` smallest value groups take the
    upper firing), so that the smallest ratio is the minimum of the weighted average of ``z``.
    A denominator is 0 only when every firing it sums is 0, and then so is its numerator.
    """
    z = np.asarray(z, dtype=float)
    group = np.unique(z, return_inverse=True)[1]  # rank of each rule's distinct value
    upper = (group[:, None] < np.arange(group.max() + 2)[None, :]).astype(float)  # (M, G + 1)
    den = np.concatenate([1.0 - upper, upper], axis=0)
    num = den * np.concatenate([z, z])[:, None]
    return num, den


# --- validation -------------------------------------------------------------------------------


def _checked(names, arrays):
    arrays = [finite_array(name, a) for name, a in zip(names, arrays, strict=True)]
    try:
        arrays = np.broadcast_arrays(*arrays)
    except ValueError:
        shapes = ", ".join(f"`{n}` {a.shape}" for n, a in zip(names, arrays, strict=True))
        raise ValueError(f"the inputs must broadcast to one shape, got {shapes}") from None
    y_left, y_right, f_lower, f_upper = arrays
    if y_left.ndim == 0 or y_left.shape[-1] == 0:
        raise ValueError(f"the inputs need a last axis of at least one rule, got {y_left.shape}")
    for bad, message in (
        (y_left > y_right, f"`{names[0]}` must not exceed `{names[1]}`"),
        (f_lower < 0, f"`{names[2]}` must be non-negative"),
        (f_lower > f_upper, f"`{names[2]}` must not exceed `{names[3]}`"),
    ):
        if np.any(bad):
            where = first_bad(bad)
            named = dict(zip(names, arrays, strict=True))  # centroid passes `x` twice
            got = ", ".join(f"{n}={a[where]}" for n, a in named.items())
            raise ValueError(f"{message}, got {got} at index {where}")
    return [np.asarray(a, dtype=float) for a in arrays]
