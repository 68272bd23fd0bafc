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


def test_run_figure_draws_the_paths_and_every_robots_time_series():
    from formation.plotting import run_figure
    from formation.studies.scenario import run_scenario

    sc = run_scenario("open", leader="it2", follower="it2", config=SimConfig(t_max=4.0))
    fig = run_figure(sc, every=0, dpi=50)
    paths, v, omega = fig.axes
    assert paths.get_title() == "it2 / it2: timeout at 4.0 s"
    assert (v.get_ylabel(), omega.get_ylabel()) == ("v (px/s)", "omega (rpm)")
    assert [ln.get_label() for ln in v.lines] == ["leader", "follower"]
    n = int(sc.result.steps[0]) + 1
    for i, line in enumerate(v.lines):
        assert line.get_ydata().tolist() == sc.result.velocity[:n, 0, i, 0].tolist()
    assert tuple(fig.get_size_inches() * fig.dpi) == (550, 240)


def test_world_figure_draws_the_world_and_the_robots_sensors():
    from formation.plotting import world_figure

    world = load_world("complex")
    bare = world_figure(world).axes[0]
    drawn = world_figure(world, poses=[world.start, [30.0, 300.0, 0.0]]).axes[0]
    assert bare.get_title() == "complex: 500 x 450 px, 4 obstacles, 3 walls"
    # two robots' discs, and one LineCollection of their 6 sensor axes
    assert len(drawn.patches) - len(bare.patches) >= 2
    rays = [c for c in drawn.collections if len(c.get_segments()) == 6]
    assert len(rays) == 1
