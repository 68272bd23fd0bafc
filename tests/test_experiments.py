"""Tests of formation.experiments: mixed-world scenarios, batches across worlds, per-robot
tables, the paper's claims."""

from dataclasses import replace

import matplotlib.pyplot as plt
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from formation.experiments import ROLE_COLUMNS, paper_claims, run_batch, run_scenario, run_table
from formation.plotting import plot_run
from formation.sim import Formation, SimConfig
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


@pytest.mark.parametrize("shape", ["line", "v", "wedge"])
def test_run_scenario_shape_builds_the_formation_at_the_column_spacing(shape):
    # The shape's spots are 70 px apart (the world's a_d + b), as the column's are.
    from formation.shapes import field_world, formation_shape

    w = field_world("field-open")
    sc = run_scenario(w, leader="it2", follower="it2", shape=shape, n_followers=4,
                      config=SimConfig(t_max=1.0))  # fmt: skip
    assert sc.formation == formation_shape(shape, 4, spacing=70.0, b=10.0)
    assert sc.result.poses.shape[2] == 5
    assert len(sc.robot_summary()) == 5


def test_run_scenario_column_is_the_world_column():
    from formation.shapes import field_world

    w = field_world("field-open")
    sc = run_scenario(w, leader="it2", follower="it2", n_followers=3,
                      config=SimConfig(t_max=1.0))  # fmt: skip
    assert sc.formation == Formation.from_world(w, 3)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"shape": "ring"}, "`shape`"), ({"n_followers": -1}, "`n_followers`")],
    ids=["shape", "n"],
)
def test_run_scenario_rejects_bad_shapes(kwargs, match):
    with pytest.raises(ValueError, match=match):
        run_scenario("open", leader="it2", follower="it2", **kwargs)


KW = dict(leader="it2", follower="it2", config=SHORT, sensor_noise=2.0, actuator_noise=0.05)


def test_run_scenario_several_worlds_equals_one_batch_per_world():
    # The simulator draws each run's noise from its own seed, so a run is the same in a
    # mixed batch as alone (the simulator's contract); the summary names each run's world.
    envs, seeds = ["open", "circle", "open"], [3, 4, 5]
    mixed = run_scenario(envs, seeds=seeds, record=False, **KW).summary()
    alone = pd.concat([run_scenario(e, seeds=[s], record=False, **KW).summary()
                       for e, s in zip(envs, seeds, strict=True)])  # fmt: skip
    assert mixed["env"].tolist() == envs
    cols = ["env", "seed", "steps", "path_length_px", "min_clearance_px", "formation_rmse_px"]
    pd.testing.assert_frame_equal(mixed[cols].reset_index(drop=True),
                                  alone[cols].reset_index(drop=True))  # fmt: skip


def test_run_scenario_loads_a_repeated_name_once():
    sc = run_scenario(["open", "open", load_world("circle")], seeds=[0, 1, 2], record=False, **KW)
    assert sc.worlds[0] is sc.worlds[1] and sc.worlds[2].name == "circle"
    assert sc.run_world(2) is sc.worlds[2] and sc.world is sc.worlds[0]


def test_run_scenario_one_world_keeps_no_per_run_list():
    sc = run_scenario("open", seeds=[0, 1], record=False, **KW)
    assert sc.worlds == () and sc.run_world(1) is sc.world


def test_run_scenario_rejects_a_world_count_unlike_the_seeds():
    with pytest.raises(ValueError, match=r"`env` must hold one world per seed \(2\), got 3"):
        run_scenario(["open"] * 3, seeds=[0, 1], **KW)


def test_plot_run_draws_the_world_of_the_run():
    sc = run_scenario(["open", "circle"], seeds=[0, 0], config=SimConfig(t_max=2.0),
                      leader="it2", follower="it2")  # fmt: skip
    _, (a, b) = plt.subplots(1, 2)
    plot_run(sc, run=0, ax=a, legend=False)
    plot_run(sc, run=1, ax=b, legend=False)
    # The circle world has obstacles the open world does not.
    assert len(b.patches) - len(a.patches) == len(load_world("circle").circles)
    plt.close("all")


def test_run_scenario_rejects_worlds_of_different_formations():
    w = load_world("open")
    wider = replace(w, name="open-wider", formation=replace(w.formation, a_d=80.0))
    with pytest.raises(ValueError, match=r"`env`'s worlds must share their formation"):
        run_scenario([w, wider], seeds=[0, 1], **KW)
