"""Tests of formation.experiments.run_scenario beyond the command line (tests/test_cli.py)."""

import matplotlib.pyplot as plt
import pandas as pd
import pytest

from formation.experiments import run_scenario
from formation.plotting import plot_run
from formation.sim import SimConfig
from formation.world import load_world

CFG = SimConfig(t_max=15.0)
KW = dict(leader="it2", follower="it2", config=CFG, sensor_noise=2.0, actuator_noise=0.05)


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
