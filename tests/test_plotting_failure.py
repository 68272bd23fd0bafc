"""Tests of formation.plotting.failure: bars and bands sit where the numbers say."""

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from formation.metrics import FAILURE_OUTCOMES
from formation.plotting import plot_disc_view, plot_failure_outcomes
from formation.sensors import SensorModel


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def test_plot_failure_outcomes_stacks_the_shares_of_each_row():
    t = pd.DataFrame({"env": ["open", "oval", "circle"], "leader": ["it2", "t1-8", "it2"],
                      "leader_failed": [4, 5, 0], "completed": [1, 0, 0],
                      "robots collided": [2, 5, 0], "follower crashed": [0, 0, 0],
                      "wandered": [1, 0, 0]})  # fmt: skip
    bars = plot_failure_outcomes(t)
    widths = np.array([[b.get_width() for b in bars[c]] for c in FAILURE_OUTCOMES])
    assert_allclose(widths[:, 0], [0.25, 0.5, 0.0, 0.25])
    assert_allclose(widths.sum(axis=0), [1.0, 1.0, 0.0])  # a row without failures is empty
    lefts = np.array([[b.get_x() for b in bars[c]] for c in FAILURE_OUTCOMES])
    assert_allclose(lefts[:, 0], [0.0, 0.25, 0.75, 0.75])  # each case starts where the last ended
    labels = [tick.get_text() for tick in plt.gca().get_yticklabels()]
    assert "open / it2 (n=4)" in labels


def test_plot_disc_view_band_spans_bearing_plus_minus_half_width():
    t, bearing, half = (
        np.array([0.0, 1.0, 2.0]),
        np.radians([-70.0, 10.0, 60.0]),
        np.radians([20, 15, 30]),
    )
    band = plot_disc_view(t, bearing, half)
    verts = band.get_paths()[0].vertices
    for ti, b, h in zip(t, np.degrees(bearing), np.degrees(half), strict=True):
        ys = verts[np.isclose(verts[:, 0], ti), 1]
        assert_allclose([ys.min(), ys.max()], [b - h, b + h], atol=1e-9)
    rays = np.degrees(SensorModel().ray_angles)
    lines = [ln.get_ydata()[0] for ln in plt.gca().get_lines()]
    assert_allclose(sorted(lines), np.unique(np.round(rays, 9)))
