"""Tests of formation.metrics: per-robot smoothness, formation error, cycles, batch statistics,
path gaps, leader-failure outcomes and the Table 2 comparison."""

import math
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose
from scipy import optimize, stats

from formation import constants
from formation.metrics import (
    FAILURE_OUTCOMES,
    claim_only_it2,
    cycle_samples,
    failure_outcomes,
    failure_recovery,
    first_collision_time,
    formation_error,
    formation_intact,
    path_gap,
    robot_summary,
    turn_rate_statistics,
)
from formation.sensors import SensorModel, disc_in_view, disc_view
from formation.sim import ConstantController, Formation, GoToTarget, SimConfig, simulate
from formation.stats import batch_statistics, format_mean_sd, success_rate, wilson_interval
from formation.studies.scenario import run_scenario
from formation.studies.table2 import (
    data_rates,
    load_paper_table2,
    table2_comparison,
    table2_ours,
    table2_ratios,
    table2_runs,
)
from formation.world import load_world, ray_cast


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
    assert_allclose(by_run.max_abs_omega_rpm.max(), summary.max_abs_omega_rpm)
    # The simulator divides the summed variation by the number of robots.
    assert_allclose(by_run.omega_total_variation_rpm.sum() / 2,
                    summary.omega_total_variation_rpm)  # fmt: skip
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
    assert (summary.omega_total_variation_rpm > 1.0).all()  # not a trivial signal
    assert_allclose(robots.max_abs_omega_rpm, summary.max_abs_omega_rpm)
    assert_allclose(robots.omega_total_variation_rpm,
                    summary.omega_total_variation_rpm)  # fmt: skip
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


# --------------------------------------------------------------------------------------------
# Helpers: random event and summary tables, and slow row-by-row oracles
# --------------------------------------------------------------------------------------------

KINDS = ("crash", "robot-collision", "role-change", "leader-failure", "arrived", "timeout")


def _random_events(rng, n_runs, n_events=40):
    return pd.DataFrame({
        "run": rng.integers(0, n_runs, n_events),
        "t": rng.uniform(0.0, 100.0, n_events).round(1),
        "robot": rng.integers(-1, 3, n_events),
        "kind": rng.choice(KINDS, n_events),
        "detail": "",
    })  # fmt: skip


def _random_summary(rng, n_runs):
    took = rng.random(n_runs) < 0.5
    return pd.DataFrame({
        "run": np.arange(n_runs),
        "env": rng.choice(["open", "circle"], n_runs),
        "leader": rng.choice(["it2", "t1-8"], n_runs),
        "arrived": rng.random(n_runs) < 0.5,
        "leader_failed": rng.random(n_runs) < 0.7,
        "takeover_time_s": np.where(took, rng.uniform(1, 50, n_runs), np.nan),
    })  # fmt: skip


def _oracle_outcome(row, events):
    mine = [e for e in events.itertuples() if e.run == row.run]
    if not row.leader_failed:
        return "no failure"
    if row.arrived:
        return "completed"
    if any(e.kind == "robot-collision" for e in mine):
        return "robots collided"
    if any(e.kind == "crash" and e.robot >= 1 for e in mine):
        return "follower crashed"
    return "wandered"


# --------------------------------------------------------------------------------------------
# first_collision_time
# --------------------------------------------------------------------------------------------


def test_first_collision_time_matches_a_row_by_row_search(rng):
    events = _random_events(rng, n_runs=6)
    got = first_collision_time(events, 6)
    for r in range(6):
        times = [e.t for e in events.itertuples()
                 if e.run == r and e.kind in ("crash", "robot-collision")]  # fmt: skip
        if times:
            assert got[r] == min(times), f"run {r}"
        else:
            assert math.isnan(got[r]), f"run {r}"


def test_first_collision_time_of_a_robot_driving_into_the_east_wall():
    # Both robots drive straight east at 9 px/s with no acceleration limit. The leader's rim
    # touches the wall x = 500 when its centre reaches 500 - 17.5, i.e. after
    # (482.5 - 100) / 9 s; the follower then runs into the stopped leader later.
    world = load_world("open")
    res = simulate(world, leader=ConstantController(9.0, 0.0),
                   follower=ConstantController(9.0, 0.0), seeds=[0],
                   config=SimConfig(t_max=60.0, accel_max=1e6))  # fmt: skip
    expected = (world.size[0] - constants.ROBOT_RADIUS_PX - world.start[0]) / 9.0
    assert_allclose(first_collision_time(res.events, 1), [expected], atol=1e-6)


def test_first_collision_time_rejects_bad_input():
    with pytest.raises(ValueError, match="`events` must have the columns"):
        first_collision_time(pd.DataFrame({"run": [0]}), 1)
    with pytest.raises(ValueError, match="`n_runs` must be a positive integer, got 0"):
        first_collision_time(pd.DataFrame({"run": [], "t": [], "kind": []}), 0)


# --------------------------------------------------------------------------------------------
# failure_outcomes and failure_recovery
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1, 2], ids=lambda s: f"seed{s}")
def test_failure_outcomes_match_a_row_by_row_oracle(seed):
    rng = np.random.default_rng(seed)
    summary, events = _random_summary(rng, 12), _random_events(rng, 12)
    got = failure_outcomes(summary, events).tolist()
    assert got == [_oracle_outcome(row, events) for row in summary.itertuples()]


def test_failure_recovery_counts_match_a_plain_loop(rng):
    summary, events = _random_summary(rng, 30), _random_events(rng, 30, n_events=80)
    table = failure_recovery(summary, events).set_index(["env", "leader"])
    for (env, leader), row in table.iterrows():
        rows = [r for r in summary.itertuples() if r.env == env and r.leader == leader]
        cases = [_oracle_outcome(r, events) for r in rows]
        failed = sum(r.leader_failed for r in rows)
        assert row["runs"] == len(rows)
        assert row["leader_failed"] == failed
        assert row["took_over"] == sum(not math.isnan(r.takeover_time_s) for r in rows)
        for case in FAILURE_OUTCOMES:
            assert row[case] == cases.count(case), (env, leader, case)
        share = cases.count("completed") / failed if failed else math.nan
        assert_allclose(row["completed_share"], share, equal_nan=True)


def test_failure_recovery_share_is_nan_without_failures():
    summary = pd.DataFrame({"run": [0], "env": ["open"], "leader": ["it2"], "arrived": [True],
                            "leader_failed": [False], "takeover_time_s": [np.nan]})  # fmt: skip
    events = pd.DataFrame({"run": [], "robot": [], "kind": []})
    assert math.isnan(failure_recovery(summary, events)["completed_share"].iloc[0])


def test_failure_outcomes_of_real_runs():
    # Open space, the leader vanishes at 5 s: with the take-over the follower leads the way
    # to the target; without it there is no leader any more and nobody reaches the target.
    cfg = SimConfig(t_max=90.0)
    kw = dict(leader="it2", follower="it2", config=cfg, leader_fails_at=5.0,
              leader_failure="disappear", record=False)  # fmt: skip
    with_takeover = run_scenario("open", **kw)
    without = run_scenario("open", takeover=False, **kw)
    out = [failure_outcomes(sc.summary(), sc.result.events).iloc[0]
           for sc in (with_takeover, without)]  # fmt: skip
    assert out == ["completed", "wandered"]
    # Two robots driving east at a wall: the leader crashes, the follower runs into it.
    res = simulate(load_world("open"), leader=ConstantController(9.0, 0.0),
                   follower=ConstantController(9.0, 0.0), seeds=[0],
                   config=SimConfig(t_max=60.0))  # fmt: skip
    summary = res.summary()
    assert failure_outcomes(summary, res.events).tolist() == ["robots collided"]


# --------------------------------------------------------------------------------------------
# The paper's Table 2 and the data rates
# --------------------------------------------------------------------------------------------


def test_load_paper_table2_holds_the_printed_values():
    # Transcribed from the paper's Table 2: (data T1, data IT2, time T1, time IT2).
    printed = {
        "circle": (1169, 486, 63.9, 111.7),
        "oval": (360, 305, 20.7, 93.5),
        "six-obstacles": (1086, 415, 62.7, 156.8),
        "open": (1074, 836, 86.3, 107.8),
    }
    t = load_paper_table2().set_index(["environment", "controller"])
    for env, (d1, d2, t1, t2) in printed.items():
        assert (t.loc[(env, "t1"), "data_total"], t.loc[(env, "it2"), "data_total"]) == (d1, d2)
        assert (t.loc[(env, "t1"), "time_s"], t.loc[(env, "it2"), "time_s"]) == (t1, t2)
    assert sorted(t.index[t["failed"]]) == [("circle", "t1"), ("oval", "t1")]


def test_data_rates_of_the_paper_differ_fourfold_within_one_environment():
    r = data_rates(load_paper_table2()).set_index(["environment", "controller"])
    assert_allclose(r.loc[("circle", "t1"), "data_per_s"], 1169 / 63.9)
    assert_allclose(r.loc[("circle", "t1"), "data_per_s"] / r.loc[("circle", "it2"), "data_per_s"],
                    (1169 / 63.9) / (486 / 111.7))  # fmt: skip
    assert r["data_per_s"].max() / r["data_per_s"].min() > 4


def test_data_rates_of_our_runs_are_the_control_rate():
    # Our "data (total)" counts control cycles, so every run logs 1 / dt of them per second.
    sc = run_scenario("open", leader="it2", follower="it2", seeds=[0, 1], sensor_noise=2.0,
                      config=SimConfig(t_max=20.0), record=False)  # fmt: skip
    s = sc.summary()
    r = data_rates(s.assign(time_s=s["steps"] * sc.result.dt))
    assert_allclose(r["data_per_s"], 1.0 / sc.result.dt)


def test_data_rates_rejects_non_positive_times():
    with pytest.raises(ValueError, match="times must be positive"):
        data_rates(pd.DataFrame({"data_total": [1], "time_s": [0.0]}))


# --------------------------------------------------------------------------------------------
# table2_runs, table2_ours, table2_comparison
# --------------------------------------------------------------------------------------------


def test_table2_runs_of_a_success_and_of_a_crash():
    ok = run_scenario("open", leader="it2", follower="it2", record=False)
    s = ok.summary()
    row = table2_runs(s, ok.result.events).iloc[0]
    assert not row["failed"] and row["time_s"] == s["time_to_target_s"].iloc[0]
    assert row["data_total"] == s["steps"].iloc[0] and math.isnan(row["fail_time_s"])

    res = simulate(load_world("open"), leader=ConstantController(9.0, 0.0),
                   follower=ConstantController(9.0, 0.0), seeds=[0],
                   config=SimConfig(t_max=60.0, accel_max=1e6))  # fmt: skip
    crash = res.summary().assign(env="open", leader="const", data_total=res.steps)
    row = table2_runs(crash, res.events).iloc[0]
    assert row["failed"] and not row["follower_finished"]
    assert_allclose(row["fail_time_s"], (500 - 17.5 - 100) / 9.0, atol=1e-6)


def test_table2_runs_fail_time_of_a_timeout_is_the_run_end():
    sc = run_scenario("open", leader="it2", follower="it2", config=SimConfig(t_max=10.0),
                      record=False)  # fmt: skip
    row = table2_runs(sc.summary(), sc.result.events).iloc[0]
    assert row["failed"] and row["fail_time_s"] == pytest.approx(10.0)


def _paper_as_ours(paper, *, swap=False):
    """The paper's table in our format: the same values (or T1 and IT2 swapped)."""
    rows = []
    for r in paper.itertuples():
        name = {"t1": "t1-8", "it2": "it2"}[r.controller]
        if swap:
            name = {"t1-8": "it2", "it2": "t1-8"}[name]
        rows.append({"environment": r.environment, "controller": name, "n": 1,
                     "data_total": float(r.data_total), "fail_share": float(r.failed),
                     "time_s": np.nan if r.failed else r.time_s,
                     "fail_time_s": r.time_s if r.failed else np.nan,
                     "follower_finished": 0})  # fmt: skip
    return pd.DataFrame(rows)


def test_table2_comparison_of_the_paper_with_itself_agrees_everywhere():
    paper = load_paper_table2()
    cmp = table2_comparison(paper, _paper_as_ours(paper))
    assert list(cmp.index) == ["circle", "oval", "six-obstacles", "open"]
    for name in ("who fails", "fewer data", "faster"):
        assert (cmp[name] == "agree").all(), name
    assert (cmp["time T1 ours"] == cmp["time T1 paper"]).all()
    assert cmp.loc["circle", "time T1 paper"] == "fail in 63.9"
    assert cmp["who fails paper"].tolist() == ["T1", "T1", "none", "none"]
    assert cmp["faster paper"].tolist() == ["IT2", "IT2", "T1", "T1"]


def test_table2_comparison_with_controllers_swapped_differs_everywhere():
    paper = load_paper_table2()
    cmp = table2_comparison(paper, _paper_as_ours(paper, swap=True))
    assert (cmp["fewer data"] == "differs").all()
    assert (cmp["faster"] == "differs").all()
    # Where neither paper controller fails, swapping them leaves "who fails" unchanged.
    assert cmp["who fails"].tolist() == ["differs", "differs", "agree", "agree"]


def test_table2_comparison_uses_the_requested_type1_row():
    paper = load_paper_table2()
    ours = _paper_as_ours(paper)
    t27 = ours[ours["controller"] == "t1-8"].assign(controller="t1-27", data_total=1.0)
    both = pd.concat([ours, t27])
    assert (table2_comparison(paper, both, t1="t1-27")["fewer data ours"] == "T1").all()
    with pytest.raises(ValueError, match="`ours` must have rows for 'circle'"):
        table2_comparison(paper, ours, t1="t1-27")
    with pytest.raises(ValueError, match="`majority` must be in"):
        table2_comparison(paper, ours, majority=1.0)


def test_table2_ratios_of_the_paper_with_itself_are_the_printed_quotients():
    # Quotients of the printed Table 2 (IT2 over T1FLC), worked by hand from the paper.
    paper = load_paper_table2()
    r = table2_ratios(paper, _paper_as_ours(paper))
    data = [486 / 1169, 305 / 360, 415 / 1086, 836 / 1074]
    assert_allclose(r["data paper"], data)
    assert_allclose(r["data ours"], data)
    # "Fail in" rows (circle, oval) have no time to the target, so no time ratio.
    assert_allclose(r["time paper"], [np.nan, np.nan, 156.8 / 62.7, 107.8 / 86.3])
    assert_allclose(r["time ours"], r["time paper"])


def test_table2_ratios_swapped_controllers_invert_and_rejects_bad_input():
    paper = load_paper_table2()
    r = table2_ratios(paper, _paper_as_ours(paper, swap=True))
    assert_allclose(r["data ours"] * r["data paper"], 1.0)
    # Swapped, the failing controller is IT2 in circle and oval: still no time ratio there.
    assert r["time ours"].isna().tolist() == [True, True, False, False]
    with pytest.raises(ValueError, match="`ours` must have rows for 'circle'"):
        table2_ratios(paper, _paper_as_ours(paper), t1="t1-27")
    with pytest.raises(ValueError, match="`majority` must be in"):
        table2_ratios(paper, _paper_as_ours(paper), majority=-0.1)


def test_table2_ours_averages_like_pandas_by_hand(rng):
    n = 24
    failed = rng.random(n) < 0.4
    runs = pd.DataFrame({
        "environment": rng.choice(["open", "oval"], n),
        "controller": rng.choice(["it2", "t1-8"], n),
        "data_total": rng.integers(100, 2000, n), "failed": failed,
        "time_s": rng.uniform(10, 200, n),
        "fail_time_s": np.where(failed, rng.uniform(5, 90, n), np.nan),
        "follower_finished": failed & (rng.random(n) < 0.5),
    })  # fmt: skip
    got = table2_ours(runs).set_index(["environment", "controller"])
    for (env, ctrl), row in got.iterrows():
        sel = runs[(runs.environment == env) & (runs.controller == ctrl)]
        ok = [r.time_s for r in sel.itertuples() if not r.failed]
        bad = [r.fail_time_s for r in sel.itertuples() if r.failed]
        assert row["n"] == len(sel)
        assert_allclose(row["data_total"], sum(sel.data_total) / len(sel))
        assert_allclose(row["fail_share"], len(bad) / len(sel))
        assert_allclose(row["time_s"], sum(ok) / len(ok) if ok else np.nan, equal_nan=True)
        assert_allclose(row["fail_time_s"], sum(bad) / len(bad) if bad else np.nan,
                        equal_nan=True)  # fmt: skip
        assert row["follower_finished"] == sum(sel.follower_finished)


# --------------------------------------------------------------------------------------------
# disc_view
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("observer", "other"),
    [((200.0, 225.0, 0.0), (260.0, 240.0, 1.0)), ((250.0, 200.0, 2.5), (190.0, 260.0, 0.0)),
     ((240.0, 230.0, -3.0), (240.0, 151.0, 0.0))],
    ids=["ahead", "behind-left", "below"],
)  # fmt: skip
def test_disc_view_agrees_with_ray_casting(observer, other):
    # Independent reference: the exact ray caster against the other robot as a solid circle.
    r = constants.ROBOT_RADIUS_PX
    world = replace(load_world("open"), circles=np.array([[other[0], other[1], r]]))
    gap, bearing, half = disc_view(observer, other, radius=r)
    d = np.hypot(other[0] - observer[0], other[1] - observer[1])
    far = d + r  # beyond the circle: a ray reading this missed it (the walls are farther)
    heading = observer[2]
    centre = ray_cast(world, np.array(observer[:2]), heading + bearing, max_range=far)
    assert_allclose(centre, d - r, atol=1e-9)  # the centre ray stops at the disc's near rim
    assert_allclose(gap, d - 2 * r, atol=1e-12)
    origin, sides = np.array(observer[:2]), np.array([-1.0, 1.0])
    inside = ray_cast(world, origin, heading + bearing + 0.999 * half * sides, max_range=far)
    outside = ray_cast(world, origin, heading + bearing + 1.001 * half * sides, max_range=far)
    assert np.all(inside < far) and np.all(outside == far)


def test_disc_view_broadcasts_and_rejects_bad_input():
    gap, bearing, half = disc_view(np.zeros((4, 1, 3)), np.ones((5, 3)) * [50.0, 0.0, 0.0])
    assert gap.shape == bearing.shape == half.shape == (4, 5)
    with pytest.raises(ValueError, match="`radius` must be finite and positive, got -1"):
        disc_view([0, 0, 0], [1, 1, 0], radius=-1)
    with pytest.raises(ValueError, match=r"`other` must have shape \(..., 3\), got \(2,\)"):
        disc_view([0, 0, 0], [1, 1])


def test_disc_in_view_agrees_with_casting_every_sensor_ray(rng):
    # Independent reference: cast the sensor's rays at the other robot as a solid circle.
    r, sensor = constants.ROBOT_RADIUS_PX, SensorModel()
    observer = np.array([250.0, 225.0, 0.4])
    hits = 0
    for _ in range(200):
        d, phi = rng.uniform(2 * r + 1, 150.0), rng.uniform(-np.pi, np.pi)
        other = observer + np.array([d * np.cos(phi), d * np.sin(phi), 0.0])
        world = replace(load_world("open"), circles=np.array([[other[0], other[1], r]]))
        angles = observer[2] + np.asarray(sensor.ray_angles)
        seen = ray_cast(world, observer[:2], angles, max_range=d + r) < d + r
        _, bearing, half = disc_view(observer, other, radius=r)
        assert bool(disc_in_view(bearing, half, sensor=sensor)) == bool(seen.any()), (d, phi)
        hits += bool(seen.any())
    assert 20 < hits < 180  # both cases were exercised


def _recovery(shares, failed=20):
    kinds = ("t1-8", "t1-27", "it2")
    return pd.DataFrame({"env": ["w"] * 3, "leader": kinds, "leader_failed": [failed] * 3,
                         "completed_share": shares})  # fmt: skip


@pytest.mark.parametrize(
    ("shares", "ours", "claim"),
    [((0.0, 0.1, 0.9), "IT2 only", "agree"), ((0.6, 0.0, 0.9), "IT2 and type-1", "differs"),
     ((0.0, 0.7, 0.5), "type-1 only", "differs"), ((0.0, 0.0, 0.5), "none", "differs"),
     ((0.0, np.nan, 1.0), "n/a", "n/a")],
    ids=["paper", "both", "type1", "none", "no-failure"],
)  # fmt: skip
def test_claim_only_it2_cases(shares, ours, claim):
    row = claim_only_it2(_recovery(shares)).iloc[0]
    assert (row["ours"], row["claim"]) == (ours, claim)


def test_claim_only_it2_rejects_missing_rows_and_bad_majority():
    with pytest.raises(ValueError, match="`recovery` must have rows for 'w' and"):
        claim_only_it2(_recovery((0.0, 0.0, 1.0)).iloc[1:])
    with pytest.raises(ValueError, match="`majority` must be in"):
        claim_only_it2(_recovery((0.0, 0.0, 1.0)), majority=-0.1)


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
                      "arrived": [True, False, False, True, False]})  # fmt: skip
    r = success_rate(t, by=["ctrl"])
    assert r["ctrl"].tolist() == ["b", "a"]
    assert r["n"].tolist() == [3, 2] and r["successes"].tolist() == [2, 0]
    assert_allclose(r["rate"], [2 / 3, 0.0])
    lo, hi = wilson_interval([2, 0], [3, 2])
    assert_allclose(r["lower"], lo) and assert_allclose(r["upper"], hi)


def test_success_rate_rejects_a_non_boolean_column():
    with pytest.raises(ValueError, match="must be boolean"):
        success_rate(pd.DataFrame({"g": [1], "arrived": [1]}), by=["g"])
