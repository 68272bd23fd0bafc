"""Tests of formation.experiments: batches across worlds, per-robot tables, the paper's claims."""

from dataclasses import replace

import pandas as pd
import pytest
from numpy.testing import assert_allclose

from formation.experiments import ROLE_COLUMNS, paper_claims, run_batch, run_scenario, run_table
from formation.sim import SimConfig
from formation.world import load_world

SHORT = SimConfig(t_max=15.0)


@pytest.fixture(scope="module")
def batch():
    return run_batch(["six-obstacles", "complex"], leader="pid", follower="desai", seeds=[3, 4],
                     sensor_noise=2.0, actuator_noise=0.05, config=SHORT)  # fmt: skip


def test_run_batch_runs_are_the_same_as_run_scenario(batch):
    # Each run draws its noise from its own seed, so batching across worlds changes nothing.
    summary, robots = batch
    assert summary[["env", "seed"]].values.tolist() == [
        ["six-obstacles", 3], ["six-obstacles", 4], ["complex", 3], ["complex", 4]]  # fmt: skip
    for i, (env, seed) in enumerate(summary[["env", "seed"]].itertuples(index=False)):
        sc = run_scenario(env, leader="pid", follower="desai", seeds=[seed], sensor_noise=2.0,
                          actuator_noise=0.05, config=SHORT)  # fmt: skip
        alone = sc.summary().drop(columns="run").iloc[0]
        assert alone.equals(summary.drop(columns="run").iloc[i]), f"{env} seed {seed}"
        mine = robots[robots.run == i].drop(columns="run").reset_index(drop=True)
        assert sc.robot_summary().drop(columns="run").equals(mine), f"{env} seed {seed}"


def test_run_batch_rejects_empty_and_mixed_formations():
    with pytest.raises(ValueError, match="must not be empty"):
        run_batch([], leader="it2", follower="it2")
    w = load_world("open")
    wider = replace(w, name="open-wider", formation=replace(w.formation, a_d=80.0))
    with pytest.raises(ValueError, match="share their formation"):
        run_batch([w, wider], leader="it2", follower="it2")


def test_run_table_one_row_per_run_with_both_roles(batch):
    summary, robots = batch
    table = run_table(summary, robots)
    assert len(table) == len(summary)
    for c in ROLE_COLUMNS:
        lead = robots[robots.role == "leader"][c].to_numpy()
        assert_allclose(table[f"leader_{c}"], lead)
    follow = robots[robots.role == "follower"]
    assert_allclose(table.formation_rmse_intact_px, follow.formation_rmse_intact_px)


def test_run_table_rejects_mismatched_robots(batch):
    summary, robots = batch
    with pytest.raises(ValueError, match="one leader and one follower"):
        run_table(summary, pd.concat([robots, robots.iloc[:1]]))
    with pytest.raises(ValueError, match="without robots"):
        run_table(summary, robots[robots.env == "complex"])


def test_paper_claims_are_the_papers_numbers():
    # Section 4.2: "about 23 rpm" (IT2), "around 30 rpm" (PID), "106" and "61" data per cycle.
    claims = paper_claims()["value"]
    assert claims[["peak_abs_omega_it2", "peak_abs_omega_pid"]].tolist() == [23.0, 30.0]
    assert claims[["data_per_cycle_it2", "data_per_cycle_pid"]].tolist() == [106.0, 61.0]


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"sensor_noise": -1.0}, "`sensor_noise`"),
        ({"actuator_noise": float("nan")}, "`actuator_noise`"),
        ({"seeds": [-1]}, "`seeds`"),
        ({"seeds": [1.5]}, "`seeds`"),
        ({"seeds": []}, "`seeds`"),
    ],
    ids=["sensor-noise", "actuator-noise", "negative-seed", "fractional-seed", "no-seed"],
)
def test_run_scenario_refuses_bad_values(kwargs, name):
    with pytest.raises(ValueError, match=name):
        run_scenario("open", leader="it2", follower="it2", **kwargs)
