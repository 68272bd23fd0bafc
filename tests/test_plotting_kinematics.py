"""Tests of formation.plotting.kinematics: what is drawn sits where the geometry says."""

import matplotlib.pyplot as plt
import numpy as np
import pytest
from numpy.testing import assert_allclose

from formation.constants import ROBOT_DIAMETER_PX
from formation.plotting import draw_robot, plot_formation_geometry, plot_paths


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def test_draw_robot_disc_and_heading_tick():
    pose = np.array([120.0, 80.0, np.pi / 3])
    drawn = draw_robot(pose)
    (body,), (tick,) = drawn["bodies"], drawn["headings"]
    assert_allclose(body.center, pose[:2])
    assert_allclose(2 * body.radius, ROBOT_DIAMETER_PX)  # the paper's 35 px robot
    x, y = tick.get_data()
    # The tick runs from the centre to the rim, along the heading (60 degrees).
    assert_allclose([x[0], y[0]], pose[:2])
    assert_allclose([x[1] - x[0], y[1] - y[0]], 17.5 * np.array([0.5, np.sqrt(3) / 2]))


def test_plot_formation_geometry_draws_the_offset_point_and_the_desired_pose():
    leader, follower, b = [300.0, 250.0, 0.0], [200.0, 240.0, np.pi / 2], 20.0
    drawn = plot_formation_geometry(leader, follower, b=b, a_d=60.0, phi_d=np.pi)
    # Hand-worked: P_n = (200, 260); from (300, 250) that is a = sqrt(100^2 + 10^2).
    assert_allclose(np.ravel(drawn["offset_point"].get_data()), [200.0, 260.0])
    assert_allclose(drawn["a"], np.hypot(100.0, 10.0))
    x, y = drawn["separation"].get_data()
    assert_allclose([x[0], y[0], x[1], y[1]], [300.0, 250.0, 200.0, 260.0])
    # Desired (Eq. 5): offset point 60 px straight behind, centre b further back.
    assert_allclose(drawn["desired"]["body"].center, [220.0, 250.0])
    assert_allclose(np.ravel(drawn["desired"]["point"].get_data()), [240.0, 250.0])


def test_plot_paths_draws_both_paths():
    t = np.linspace(0.0, 2.0, 21)
    leader = np.stack([100 + 10 * t, 200 + 0 * t, 0 * t], axis=-1)
    drawn = plot_paths(leader, leader - [40.0, 0.0, 0.0], every=10)
    assert_allclose(drawn["leader"].get_xdata(), leader[:, 0])
    assert len(drawn["robots"]) == 2 * 3  # samples 0, 10, 20
    x, y = drawn["links"][
        1
    ].get_data()  # sample 10, t = 1 s: leader (110, 200), follower 40 behind
    assert_allclose([x[0], y[0], x[1], y[1]], [110.0, 200.0, 70.0, 200.0])
