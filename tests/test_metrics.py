"""Tests of formation.metrics: smoothness, formation error, cycles, batch statistics, path gaps."""

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from formation.metrics import (
    RAD_S_TO_RPM,
    batch_statistics,
    cycle_samples,
    format_mean_sd,
    formation_error,
    formation_intact,
    path_gap,
    robot_summary,
    turn_rate_statistics,
)
from formation.sensors import SensorModel
from formation.sim import ConstantController, Formation, GoToTarget, SimConfig, simulate
from formation.world import load_world


def test_turn_rate_statistics_by_hand():
    # omega = 0, 1, -1, -1, 2 with the step 3 -> 4 inactive: it must not count at all.
    omega = [0.0, 1.0, -1.0, -1.0, 2.0]
    active = [True, True, True, False]
    s = turn_rate_statistics(omega, active, dt=0.5)
    assert float(s["max_abs"]) == 1.0  # the 2.0 came over an inactive step
    assert float(s["total_variation"]) == 1.0 + 2.0 + 0.0
    # Rates 2, -4, 0 per s: RMS sqrt((4 + 16 + 0) / 3).
    assert_allclose(float(s["rate_rms"]), np.sqrt(20.0 / 3.0))
    assert int(s["steps"]) == 3


def test_turn_rate_statistics_no_active_step_gives_nan_rate():
    s = turn_rate_statistics(np.ones((4, 2)), np.zeros((3, 2), dtype=bool), dt=0.1)
    assert_allclose(s["max_abs"], [0.0, 0.0])
    assert np.all(np.isnan(s["rate_rms"]))


@pytest.mark.parametrize(
    ("omega", "active", "dt", "match"),
    [
        ([0.0, 1.0], [True], 0.0, "`dt`"),
        ([0.0, 1.0, 2.0], [True], 0.1, "`active` must have shape"),
        ([0.0], [], 0.1, "`omega` must have a time axis"),
    ],
    ids=["zero-dt", "short-mask", "one-sample"],
)
def test_turn_rate_statistics_rejects_bad_input(omega, active, dt, match):
    with pytest.raises(ValueError, match=match):
        turn_rate_statistics(omega, active, dt=dt)


@pytest.fixture(scope="module")
def noisy_crash_run():
    # Independent reference: the simulator accumulates the same statistics pooled over the
    # robots of each run, step by step, in its own code. GoToTarget robots crash into the
    # six-obstacle world's first bar, so crashes and stopped robots are covered too.
    world = load_world("six-obstacles")
    cfg = SimConfig(t_max=40.0, actuator_noise=0.1, sensor=SensorModel(noise_sigma=3.0))
    res = simulate(world, leader=GoToTarget(), follower=GoToTarget(), seeds=[1, 2, 3],
                   config=cfg)  # fmt: skip
    return world, res


def test_robot_summary_pools_to_the_simulators_summary(noisy_crash_run):
    world, res = noisy_crash_run
    robots = robot_summary(res, Formation.from_world(world))
    summary = res.summary()
    assert summary.collisions.gt(0).all()  # the case with crashes is exercised
    by_run = robots.groupby("run")
    assert_allclose(by_run.max_abs_omega_rpm.max(), summary.max_abs_omega_rad_s * RAD_S_TO_RPM)
    # The simulator divides the summed variation by the number of robots.
    assert_allclose(by_run.omega_total_variation_rpm.sum() / 2,
                    summary.omega_total_variation_rad_s * RAD_S_TO_RPM)  # fmt: skip
    # Pooled over two robots, the RMS rate lies between the robots' own.
    rms = robots.omega_rate_rms_rad_s2.to_numpy().reshape(-1, 2)
    assert np.all((rms.min(axis=1) <= summary.omega_rate_rms_rad_s2 + 1e-12)
                  & (summary.omega_rate_rms_rad_s2 <= rms.max(axis=1) + 1e-12))  # fmt: skip


def test_robot_summary_equals_the_simulators_summary_for_one_robot():
    # With one robot nothing is pooled: all three statistics must agree exactly.
    world = load_world("six-obstacles")
    cfg = SimConfig(t_max=40.0, actuator_noise=0.1, sensor=SensorModel(noise_sigma=3.0))
    res = simulate(world, leader=GoToTarget(), follower=GoToTarget(), seeds=[4, 5],
                   config=cfg, formation=0)  # fmt: skip
    robots = robot_summary(res, Formation.from_world(world, 0))
    summary = res.summary()
    assert (summary.omega_total_variation_rad_s > 0.1).all()  # not a trivial signal
    assert_allclose(robots.max_abs_omega_rpm, summary.max_abs_omega_rad_s * RAD_S_TO_RPM)
    assert_allclose(robots.omega_total_variation_rpm,
                    summary.omega_total_variation_rad_s * RAD_S_TO_RPM)  # fmt: skip
    assert_allclose(robots.omega_rate_rms_rad_s2, summary.omega_rate_rms_rad_s2)


def test_formation_error_is_the_offset_points_displacement(rng):
    # Independent geometry in complex numbers: put the follower's offset point at the desired
    # point plus a known shift d; its centre then sits b behind it along its own heading.
    n = 200
    leader = np.column_stack([rng.uniform(0, 500, n), rng.uniform(0, 450, n),
                              rng.uniform(-np.pi, np.pi, n)])  # fmt: skip
    a_d, phi_d, b = 60.0, 2.5, 10.0
    theta_n = rng.uniform(-np.pi, np.pi, n)
    shift = rng.normal(scale=20.0, size=n) + 1j * rng.normal(scale=20.0, size=n)
    desired = leader[:, 0] + 1j * leader[:, 1] + a_d * np.exp(1j * (leader[:, 2] + phi_d))
    centre = desired + shift - b * np.exp(1j * theta_n)
    follower = np.column_stack([centre.real, centre.imag, theta_n])
    poses = np.stack([leader, follower], axis=1)
    err = formation_error(poses, [-1, 0], a_d=[0.0, a_d], phi_d=[0.0, phi_d], b=b)
    assert np.all(np.isnan(err[:, 0]))
    assert_allclose(err[:, 1], np.abs(shift), atol=1e-9)


def test_formation_error_matches_the_simulators_rmse_while_intact():
    # No crash, no take-over: the simulator's formation RMSE is over the same samples.
    world = load_world("open")
    res = simulate(world, leader=ConstantController(8.0, 0.05),
                   follower=ConstantController(7.0, 0.0), seeds=[0],
                   config=SimConfig(t_max=20.0))  # fmt: skip
    assert res.summary().collisions.iloc[0] == 0
    robots = robot_summary(res, Formation.from_world(world))
    follower = robots[robots.role == "follower"].iloc[0]
    assert follower.formation_rmse_intact_px > 10  # the constant follower drifts off its spot
    assert_allclose(follower.formation_rmse_intact_px, res.summary().formation_rmse_px.iloc[0])
    assert_allclose(follower.intact_s, 20.0)


def test_formation_error_rejects_bad_leader_index():
    with pytest.raises(ValueError, match="`leader_index`"):
        formation_error(np.zeros((2, 3)), [-1, 2], a_d=60.0, phi_d=np.pi, b=10.0)


def test_formation_intact_stays_broken():
    roles = [[0, 1]] * 3 + [[1, 0]] + [[0, 1]] * 2  # a role change that is undone later
    crashed = [[False, False]] * 6
    assert formation_intact(roles, crashed).tolist() == [True] * 3 + [False] * 3
    crashed = [[False, False], [False, True]] + [[False, False]] * 4
    assert formation_intact([[0, 1]] * 6, crashed).tolist() == [True] + [False] * 5


@pytest.mark.parametrize("period", [7, 37, 106], ids=["short", "odd", "paper-it2"])
def test_cycle_samples_recovers_the_period_of_a_sine(period, rng):
    # A noisy sine: the noise (0.05) stays inside the band (0.2), so only true cycles count.
    t = np.arange(20 * period)
    x = np.sin(2 * np.pi * t / period + 0.3) + rng.uniform(-0.05, 0.05, t.size)
    assert_allclose(float(cycle_samples(x, band=0.2)), period, atol=0.1)


def test_cycle_samples_ignores_chatter_inside_the_band_and_batches():
    t = np.arange(600)
    slow = np.sign(np.sin(2 * np.pi * t / 100))  # a square wave of period 100
    chatter = 0.04 * (-1.0) ** t  # flips sign every sample, inside a 0.05 band
    x = np.stack([slow + chatter, chatter, np.zeros(600)], axis=1)
    got = cycle_samples(x, band=0.05)
    assert_allclose(got[0], 100.0)
    assert np.isnan(got[1]) and np.isnan(got[2])  # no rise through the band at all
    assert_allclose(float(cycle_samples(chatter, band=0.0)), 2.0)  # without a band it counts


def test_cycle_samples_rejects_negative_band():
    with pytest.raises(ValueError, match="`band`"):
        cycle_samples(np.zeros(5), band=-1.0)


def test_robot_summary_needs_trajectories():
    world = load_world("open")
    res = simulate(world, leader=GoToTarget(), follower=GoToTarget(), seeds=[0],
                   config=SimConfig(t_max=1.0), record=False)  # fmt: skip
    with pytest.raises(ValueError, match="record=True"):
        robot_summary(res, Formation.from_world(world))


def test_batch_statistics_against_numpy(rng):
    values = rng.normal(size=30)
    table = pd.DataFrame({"g": ["a"] * 10 + ["b"] * 20, "x": values,
                          "ok": rng.random(30) < 0.5})  # fmt: skip
    table.loc[3, "x"] = np.nan  # left out of the statistics and the count
    stats = batch_statistics(table, by=["g"], columns=["x", "ok"])
    a = np.delete(values[:10], 3)
    assert_allclose(stats.loc["a", "x"].tolist(),
                    [a.mean(), a.std(ddof=1), a.min(), a.max(), 9])  # fmt: skip
    assert_allclose(stats.loc["b", ("ok", "mean")], table.ok[10:].mean())


def test_batch_statistics_rejects_unknown_columns():
    with pytest.raises(ValueError, match="no columns"):
        batch_statistics(pd.DataFrame({"g": [1]}), by=["g"], columns=["x"])


def test_format_mean_sd_one_value_and_none():
    table = pd.DataFrame({"g": ["a", "a", "b"], "x": [1.0, 2.0, 5.0], "y": [np.nan, np.nan, 1.0]})
    out = format_mean_sd(batch_statistics(table, by=["g"], columns=["x", "y"]), decimals=2)
    assert out.loc["a"].tolist() == ["1.50 ± 0.71", "-", 2]
    assert out.loc["b"].tolist() == ["5.00", "1.00", 1]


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
