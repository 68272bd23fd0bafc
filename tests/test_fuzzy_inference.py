"""Tests of formation.fuzzy.inference: t-norms and firing intervals (Eq. 19)."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from formation.fuzzy.inference import firing_interval, t_norm


@pytest.mark.parametrize(("kind", "combine"), [("product", math.prod), ("minimum", min)])
def test_firing_interval_combines_each_rule(kind, combine, rng):
    upper = rng.uniform(0.0, 1.0, size=(5, 8, 3))
    lower = upper * rng.uniform(0.0, 1.0, size=upper.shape)
    f_lower, f_upper = firing_interval(lower, upper, t_norm=kind)
    assert f_lower.shape == f_upper.shape == (5, 8)
    for i in np.ndindex(5, 8):
        assert f_lower[i] == pytest.approx(combine(lower[i].tolist()), rel=1e-15)
        assert f_upper[i] == pytest.approx(combine(upper[i].tolist()), rel=1e-15)
    assert np.all(f_lower <= f_upper)


def test_t_norm_identities():
    # 1 is the identity of every t-norm, 0 absorbs.
    for kind in ("product", "minimum"):
        assert_allclose(t_norm([[0.3, 1.0], [0.3, 0.0]], kind=kind), [0.3, 0.0])
        assert isinstance(t_norm([0.5, 0.5], kind=kind), np.ndarray)


@pytest.mark.parametrize(
    ("lower", "upper", "match"),
    [
        ([[0.5, 0.2]], [[0.4, 0.3]], "must not exceed"),
        ([[0.5, np.nan]], [[0.6, 0.7]], "finite"),
        ([[0.5, 0.2]], [[1.2, 0.3]], r"\[0, 1\]"),
        ([[0.1, 0.2]], [[0.3, 0.3, 0.3]], "broadcast"),
    ],
    ids=["lower-above-upper", "nan", "above-one", "shapes"],
)
def test_firing_interval_rejects_bad_grades(lower, upper, match):
    with pytest.raises(ValueError, match=match):
        firing_interval(lower, upper)


def test_firing_interval_rejects_unknown_t_norm():
    with pytest.raises(ValueError, match="`t_norm` must be one of"):
        firing_interval([[0.1]], [[0.2]], t_norm="lukasiewicz")
