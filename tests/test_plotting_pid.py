"""Tests of formation.plotting.pid: the Bode marker and the step responses show the design."""

import matplotlib.pyplot as plt
import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import optimize

from formation.controllers import LoopModel, ziegler_nichols_design
from formation.plotting import plot_loop_bode, plot_step_responses
from formation.sim import SimConfig


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def test_plot_loop_bode_marks_the_phase_crossover_at_one_over_ku():
    # Independent reference: solve atan(lag w) + w delay = pi/2 for the crossover, then
    # |P(j w)| = K / (w sqrt(1 + lag^2 w^2)) there.
    model = LoopModel(gain=2.0, lag_s=0.3, delay_s=0.1, pade_order=8)
    _, axes = plt.subplots(2, 1)
    mag, phase = plot_loop_bode(model, axes=axes)
    w = optimize.brentq(lambda w: np.arctan(0.3 * w) + 0.1 * w - np.pi / 2, 1e-6, 20.0)
    (dot_mag,) = [ln for ln in axes[0].lines if ln.get_marker() == "o"]
    (dot_phase,) = [ln for ln in axes[1].lines if ln.get_marker() == "o"]
    assert_allclose(dot_mag.get_xdata(), [w], rtol=1e-6)
    assert_allclose(dot_mag.get_ydata(), [2.0 / (w * np.sqrt(1 + (0.3 * w) ** 2))], rtol=1e-6)
    assert_allclose(dot_phase.get_ydata(), [-180.0])
    # Far below the lag and the delay the plant is an integrator: |P| = K / w, phase -90.
    assert_allclose(mag.get_ydata()[0], 2.0 / mag.get_xdata()[0], rtol=1e-2)
    assert_allclose(phase.get_ydata()[0], -90.0, atol=3.0)


def test_plot_loop_bode_rejects_bad_frequencies():
    with pytest.raises(ValueError, match="`omega`"):
        plot_loop_bode(LoopModel(gain=1.0, lag_s=0.2, delay_s=0.1), omega=[0.0, 1.0])


def test_plot_step_responses_settle_on_the_reference():
    # Each loop has an integrator, so its unity-feedback closed loop has zero steady-state
    # error to a step: every curve ends at 1, starting from 0.
    design = ziegler_nichols_design(SimConfig(), b=10.0)
    lines = plot_step_responses(design, t_final=15.0)
    assert [ln.get_label() for ln in lines] == list(design.models)
    for ln in lines:
        y = ln.get_ydata()
        assert abs(y[0]) < 1e-9 and abs(y[-1] - 1.0) < 1e-3, ln.get_label()


def test_plot_step_responses_rejects_bad_time():
    design = ziegler_nichols_design(SimConfig(), b=10.0)
    with pytest.raises(ValueError, match="`t_final`"):
        plot_step_responses(design, t_final=-1.0)
