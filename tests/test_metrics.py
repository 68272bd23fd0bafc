"""Tests of formation.metrics."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from formation.metrics import path_gap


def _brute_hausdorff(a, b):
    # Oracle: the full distance matrix, no shortcuts.
    d = np.sqrt(((a[:, None, :2] - b[None, :, :2]) ** 2).sum(-1))
    return max(d.min(axis=1).max(), d.min(axis=0).max())


@pytest.mark.parametrize(
    ("na", "nb"), [(1, 1), (7, 300), (250, 40)], ids=["1x1", "7x300", "250x40"]
)
def test_path_gap_matches_the_distance_matrix(rng, na, nb):
    a, b = rng.uniform(0, 500, (na, 2)), rng.uniform(0, 450, (nb, 2))
    assert_allclose(path_gap(a, b), _brute_hausdorff(a, b), rtol=1e-12)


def test_path_gap_ignores_speed_and_heading():
    # The same straight route sampled at two speeds (0.5 and 2 px apart), different headings:
    # the gap is only the sampling, half the coarser spacing.
    slow = np.column_stack([np.linspace(0, 100, 201), np.zeros(201), np.zeros(201)])
    fast = np.column_stack([np.linspace(0, 100, 51), np.zeros(51), np.full(51, 2.0)])
    assert_allclose(path_gap(slow, fast), 1.0, rtol=1e-12)
    # Around the two sides of a circle of radius r = 30: points at angles t (above) and s
    # (below) are r sqrt(2 (1 - cos(t + s))) apart; the top (t = pi/2) is farthest from the
    # lower arc, nearest to its ends (s = 0 or pi): the gap is r sqrt(2).
    t = np.linspace(0, np.pi, 181)
    above = np.column_stack([50 - 30 * np.cos(t), 30 * np.sin(t)])
    below = above * [1, -1]
    assert_allclose(path_gap(above, below), 30 * np.sqrt(2), rtol=1e-12)


def test_path_gap_is_symmetric(rng):
    a, b = rng.normal(size=(30, 2)), rng.normal(size=(12, 2))
    assert path_gap(a, b) == path_gap(b, a)


@pytest.mark.parametrize(
    ("a", "message"),
    [
        (np.zeros((0, 2)), "`a` must have shape"),
        (np.zeros(4), "`a` must have shape"),
        (np.array([[0.0, np.nan]]), "`a` must hold finite positions"),
    ],
    ids=["empty", "flat", "nan"],
)
def test_path_gap_rejects_bad_paths(a, message):
    with pytest.raises(ValueError, match=message):
        path_gap(a, np.zeros((3, 2)))
