"""Tests of formation.plotting.formations: the layout plot puts robots and links on the spots."""

import matplotlib.pyplot as plt
import pytest
from numpy.testing import assert_allclose

from formation.plotting import plot_formation
from formation.sim import formation_shape


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def test_plot_formation_links_each_follower_to_its_leader():
    f = formation_shape("v", 4, spacing=70.0, b=10.0)
    links = plot_formation(f, leader_pose=(50.0, 20.0, 0.0))
    spots = f.start_poses((50.0, 20.0, 0.0))
    for k, line in enumerate(links, start=1):
        assert_allclose(line.get_xydata(), spots[[k, f.leader_index[k]], :2])
