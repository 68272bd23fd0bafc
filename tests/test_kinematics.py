"""Tests of formation.kinematics against independent references."""

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from formation.kinematics import unicycle_step, wrap_angle


def test_wrap_angle_range_and_equivalence(rng):
    angles = rng.uniform(-50.0, 50.0, size=10_000)
    wrapped = wrap_angle(angles)
    assert np.all(wrapped > -np.pi) and np.all(wrapped <= np.pi)
    # Same direction: the difference is a whole number of turns.
    turns = (angles - wrapped) / (2 * np.pi)
    assert_allclose(turns, np.round(turns), atol=1e-9)


@pytest.mark.parametrize("omega", [0.5, -1.0, 3.0])
def test_unicycle_step_closes_a_circle(omega):
    # Constant (v, omega) traces a circle of radius v/omega (Eq. 2): one period returns home.
    start = np.array([100.0, 300.0, 0.3])
    pose, n = start, 50
    for _ in range(n):
        pose = unicycle_step(pose, v=9.0, omega=omega, dt=2 * np.pi / abs(omega) / n)
    assert_allclose(pose, start, atol=1e-9)


def test_unicycle_step_matches_solve_ivp(rng):
    # Reference: scipy's adaptive integrator on Eq. 2 with tight tolerances.
    for case in range(20):
        pose = rng.uniform([0, 0, -np.pi], [500, 450, np.pi])
        v, omega, dt = rng.uniform(0, 20), rng.choice([0.0, 1e-9, *rng.normal(0, 2, 3)]), 0.7

        def rhs(_t, q, v=v, omega=omega):
            return [v * np.cos(q[2]), v * np.sin(q[2]), omega]

        ref = solve_ivp(rhs, (0, dt), pose, rtol=1e-12, atol=1e-12).y[:, -1]
        got = unicycle_step(pose, v=v, omega=omega, dt=dt)
        assert_allclose(got[:2], ref[:2], atol=1e-8, err_msg=f"case {case}")
        assert_allclose(wrap_angle(got[2] - ref[2]), 0.0, atol=1e-9, err_msg=f"case {case}")


def test_unicycle_step_batched_equals_loop(rng):
    poses = rng.uniform([0, 0, -np.pi], [500, 450, np.pi], size=(4, 5, 3))
    v = rng.uniform(0, 10, size=(4, 5))
    omega = rng.normal(0, 1, size=(4, 5))
    batched = unicycle_step(poses, v=v, omega=omega, dt=0.1)
    for i in np.ndindex(4, 5):
        assert_allclose(batched[i], unicycle_step(poses[i], v=v[i], omega=omega[i], dt=0.1))


def test_unicycle_step_straight_line_limit_is_continuous():
    pose = np.array([0.0, 0.0, 0.2])
    straight = unicycle_step(pose, v=5.0, omega=0.0, dt=1.0)
    assert_allclose(straight[:2], 5.0 * np.array([np.cos(0.2), np.sin(0.2)]), atol=1e-12)
    nearly = unicycle_step(pose, v=5.0, omega=1e-10, dt=1.0)
    assert_allclose(nearly, straight, atol=1e-9)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"pose": [0.0, 0.0], "v": 1.0, "omega": 0.0, "dt": 0.1}, "`pose`"),
        ({"pose": [0.0, 0.0, 0.0], "v": 1.0, "omega": 0.0, "dt": -0.1}, "`dt`"),
        ({"pose": [0.0, 0.0, 0.0], "v": 1.0, "omega": 0.0, "dt": np.nan}, "`dt`"),
    ],
    ids=["short-pose", "negative-dt", "nan-dt"],
)
def test_unicycle_step_rejects_bad_input(kwargs, message):
    pose = kwargs.pop("pose")
    with pytest.raises(ValueError, match=message):
        unicycle_step(pose, **kwargs)
