"""Rule firing: t-norms and the firing intervals of interval type-2 rules (Eq. 19 of [1]_).

With singleton fuzzification the input is a crisp point, so the sup-star composition of Eq. 19
collapses to the t-norm of the antecedent grades at that point [2]_: a rule's lower firing
strength is the t-norm of its antecedents' lower grades, its upper firing strength that of their
upper grades. Grades of one rule's antecedents sit on the last axis, rules on the one before.

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
.. [2] J. M. Mendel, *Uncertain Rule-Based Fuzzy Logic Systems*, Prentice-Hall, 2001,
   Theorem 10-1 (firing interval of an interval singleton type-2 FLS).
"""

import numpy as np

from formation._validation import choice, finite_array, first_bad

__all__ = ["T_NORMS", "firing_interval", "t_norm"]

#: The t-norms the package implements, by name.
T_NORMS = ("product", "minimum")


def t_norm(grades, *, kind="product"):
    """Combine membership grades along the last axis with a t-norm.

    Parameters
    ----------
    grades : (..., p) array_like
        Grades in [0, 1]; the last axis holds the ``p`` grades to combine.
    kind : {"product", "minimum"}
        The t-norm: the algebraic product or the minimum.

    Returns
    -------
    ndarray, shape (...)
        The combined grades.

    Raises
    ------
    ValueError
        If ``kind`` is unknown or ``grades`` is a scalar, not finite, or outside [0, 1].

    Examples
    --------
    >>> t_norm([[0.5, 0.4], [1.0, 0.2]])
    array([0.2, 0.2])
    >>> t_norm([0.5, 0.4], kind="minimum")
    array(0.4)
    """
    choice("kind", kind, T_NORMS)
    grades = _checked_grades("grades", grades)
    return _combine(grades, kind)


def firing_interval(lower_grades, upper_grades, *, t_norm="product"):
    """Return the firing interval of each rule from its antecedent grades (Eq. 19).

    Parameters
    ----------
    lower_grades, upper_grades : (..., M, p) array_like
        Lower and upper grades of each of the ``M`` rules' ``p`` antecedents at the crisp
        input (singleton fuzzification); they broadcast against each other, and
        ``0 <= lower <= upper <= 1``.
    t_norm : {"product", "minimum"}
        The t-norm that combines a rule's antecedents.

    Returns
    -------
    f_lower, f_upper : ndarray, shape (..., M)
        Lower and upper firing strengths, ``f_lower <= f_upper``.

    Raises
    ------
    ValueError
        If the grades do not broadcast, are not finite, leave [0, 1], or a lower grade
        exceeds its upper grade; or if ``t_norm`` is unknown.

    Notes
    -----
    Eq. 19 of [1]_ with singleton fuzzification reduces to [2]_

    .. math:: \\underline f^i = \\underline\\mu_{F^i_1}(x_1) \\star \\cdots \\star
              \\underline\\mu_{F^i_p}(x_p), \\qquad
              \\bar f^i = \\bar\\mu_{F^i_1}(x_1) \\star \\cdots \\star \\bar\\mu_{F^i_p}(x_p).

    Both t-norms are monotone, so ``f_lower <= f_upper`` follows from the grades.

    Examples
    --------
    >>> fl, fu = firing_interval([[0.2, 0.5]], [[0.4, 1.0]])
    >>> fl, fu
    (array([0.1]), array([0.4]))
    """
    choice("t_norm", t_norm, T_NORMS)
    lower = _checked_grades("lower_grades", lower_grades)
    upper = _checked_grades("upper_grades", upper_grades)
    try:
        lower, upper = np.broadcast_arrays(lower, upper)
    except ValueError:
        raise ValueError(
            f"`lower_grades` and `upper_grades` must broadcast, got shapes "
            f"{np.shape(lower)} and {np.shape(upper)}"
        ) from None
    if lower.ndim < 2:
        raise ValueError(f"the grades must have shape (..., M, p), got shape {lower.shape}")
    if np.any(lower > upper):
        where = first_bad(lower > upper)
        raise ValueError(
            f"`lower_grades` must not exceed `upper_grades`, got {lower[where]} > "
            f"{upper[where]} at index {where}"
        )
    return _combine(lower, t_norm), _combine(upper, t_norm)


def _combine(grades, kind):
    return np.asarray(np.prod(grades, axis=-1) if kind == "product" else np.min(grades, axis=-1))


def _checked_grades(name, grades):
    grades = finite_array(name, grades)
    if grades.ndim == 0:
        raise ValueError(f"`{name}` must have at least one axis, got a scalar {float(grades)}")
    outside = (grades < 0.0) | (grades > 1.0)
    if np.any(outside):
        where = first_bad(outside)
        raise ValueError(f"`{name}` must lie in [0, 1], got {grades[where]} at index {where}")
    return grades
