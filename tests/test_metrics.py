"""Tests of formation.metrics: per-robot smoothness, formation error, cycles, batch statistics."""

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose
from scipy import optimize, stats

from formation.metrics import (
    RAD_S_TO_RPM,
    batch_statistics,
    cycle_samples,
    format_mean_sd,
    formation_error,
    formation_intact,
    robot_summary,
    success_rate,
    turn_rate_statistics,
    wilson_interval,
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


# --- Wilson interval ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("k", "n", "lower", "upper"),
    [(81, 263, 0.2553, 0.3662), (15, 148, 0.0624, 0.1605), (0, 20, 0.0, 0.1611),
     (1, 29, 0.0061, 0.1718)],
    ids=["81-of-263", "15-of-148", "0-of-20", "1-of-29"],
)  # fmt: skip
def test_wilson_interval_matches_newcombe_1998(k, n, lower, upper):
    # Newcombe (1998), Statistics in Medicine 17:857-872, Table II, method 3 (score interval
    # without continuity correction), given to 4 decimals.
    lo, hi = wilson_interval(k, n)
    assert_allclose([lo, hi], [lower, upper], atol=5e-5)


@pytest.mark.parametrize("confidence", [0.8, 0.95, 0.99], ids=["80", "95", "99"])
def test_wilson_interval_ends_are_where_the_score_test_is_on_the_edge(rng, confidence):
    # Independent definition: the interval is {p : |k/n - p| <= z sqrt(p (1 - p) / n)}. Find
    # its ends by root finding on each side of k/n, with z from scipy.
    z = stats.norm.ppf(0.5 + confidence / 2)
    n = rng.integers(1, 500, size=40)
    k = rng.integers(0, n + 1)
    lo, hi = wilson_interval(k, n, confidence=confidence)
    for ki, ni, l_, h_ in zip(k, n, lo, hi, strict=True):
        p_hat = ki / ni

        def score(p, ki=ki, ni=ni, p_hat=p_hat):
            return (p_hat - p) ** 2 - z * z * p * (1 - p) / ni

        # The score is negative strictly inside the interval, positive outside; at k = 0 (or
        # k = n) p = 0 (or 1) is itself a root, the interval's other end is the other root.
        inner = min(max(p_hat, 1e-12), 1 - 1e-12)
        want_lo = 0.0 if ki == 0 else optimize.brentq(score, 0.0, inner, xtol=1e-14)
        want_hi = 1.0 if ki == ni else optimize.brentq(score, inner, 1.0, xtol=1e-14)
        assert_allclose([l_, h_], [want_lo, want_hi], atol=1e-10, err_msg=f"{ki} of {ni}")


def test_wilson_interval_broadcasts_and_gives_nan_for_no_trials():
    lo, hi = wilson_interval([[0], [3]], [3, 10, 3])
    assert lo.shape == hi.shape == (2, 3)
    assert hi[1, 2] == 1.0 and 0 < lo[1, 2] < 1  # 3 of 3: the upper end is 1, the lower is not
    assert lo[0, 0] == 0.0 and 0 < hi[0, 0] < 1
    lo, hi = wilson_interval(0, 0)
    assert np.isnan(lo) and np.isnan(hi)


@pytest.mark.parametrize(
    ("k", "n", "confidence", "named"),
    [(5, 4, 0.95, "`successes`"), (-1, 4, 0.95, "`successes`"), (1.5, 4, 0.95, "`successes`"),
     (1, np.nan, 0.95, "`n`"), (1, 4, 1.0, "`confidence`"), (1, 4, 0.0, "`confidence`")],
    ids=["above-n", "negative", "fraction", "nan-n", "confidence-1", "confidence-0"],
)  # fmt: skip
def test_wilson_interval_rejects_bad_counts(k, n, confidence, named):
    with pytest.raises(ValueError, match=named):
        wilson_interval(k, n, confidence=confidence)


def test_success_rate_counts_groups_in_order_of_appearance():
    t = pd.DataFrame({"ctrl": ["b", "a", "b", "b", "a"],
                      "success": [True, False, False, True, False]})  # fmt: skip
    r = success_rate(t, by=["ctrl"])
    assert r["ctrl"].tolist() == ["b", "a"]
    assert r["n"].tolist() == [3, 2] and r["successes"].tolist() == [2, 0]
    assert_allclose(r["rate"], [2 / 3, 0.0])
    lo, hi = wilson_interval([2, 0], [3, 2])
    assert_allclose(r["lower"], lo) and assert_allclose(r["upper"], hi)


def test_success_rate_rejects_a_non_boolean_column():
    with pytest.raises(ValueError, match="must be boolean"):
        success_rate(pd.DataFrame({"g": [1], "success": [1]}), by=["g"])
