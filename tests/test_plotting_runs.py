"""Tests of formation.plotting.runs: drawing finished runs."""

import matplotlib.pyplot as plt
import pytest

from formation.plotting import plot_runs
from formation.sim import SimConfig
from formation.studies.scenario import run_on_worlds
from formation.world import load_world


@pytest.fixture(scope="module")
def pair():
    worlds = [load_world("open"), load_world("four-obstacles")]
    return [run_on_worlds(worlds, leader=k, follower=k, config=SimConfig(t_max=3.0))
            for k in ("it2", "t1-27")]  # fmt: skip


def test_plot_runs_draws_each_scenario_in_the_runs_own_world(pair):
    # Run 1 is the four-obstacle world: each axes must show its obstacles (the open world
    # has none), drawn as patches besides the boundary and the target.
    _, axes = plt.subplots(1, 2)
    open_axes = plot_runs(pair, 0, axes=plt.subplots(1, 2)[1], titles=["a", "b"])
    four_axes = plot_runs(pair, 1, axes=axes)
    assert [ax.get_title() for ax in open_axes] == ["a", "b"]
    assert all(len(f.patches) > len(o.patches) for f, o in zip(four_axes, open_axes, strict=True))
    assert four_axes[1].get_title() == "t1-27 / t1-27: timeout at 3.0 s"
    plt.close("all")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"titles": ["only one"]}, "`titles` must hold one entry per scenario \\(2\\), got 1")],
    ids=["titles"],
)
def test_plot_runs_rejects_mismatched_lists(pair, kwargs, message):
    with pytest.raises(ValueError, match=message):
        plot_runs(pair, **kwargs)
    plt.close("all")


def test_plot_runs_rejects_too_few_axes(pair):
    _, ax = plt.subplots()
    with pytest.raises(ValueError, match="`axes` must hold one entry per scenario \\(2\\), got 1"):
        plot_runs(pair, axes=[ax])
    plt.close("all")
