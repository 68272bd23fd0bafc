"""Tests of formation.plotting.sweep: the standard figures show the sweep's numbers."""

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose
from scipy import stats

from formation.plotting import (
    plot_collisions,
    plot_success_rate,
    plot_time_to_target,
    save_sweep_figures,
    sweep_axis,
)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _table(rng):
    """A made-up sweep table: two controllers, three noise levels, 40 runs per point, two
    jittered worlds pooled in each point."""
    rows = []
    for leader, p0 in (("it2", 0.9), ("t1-8", 0.7)):
        for noise in (10.0, 0.0, 5.0):  # not sorted: the plot must sort
            for jitter in (0, 1):
                success = rng.random(20) < p0 - noise / 50
                rows.append(pd.DataFrame({
                    "env": "open", "leader": leader, "follower": "it2", "sensor_noise": noise,
                    "jitter_seed": jitter, "rules": "corrected", "arrived": success,
                    "time_to_target_s": np.where(success, rng.uniform(40, 80, 20), np.nan),
                    "collisions": rng.integers(0, 3, 20),
                }))  # fmt: skip
    return pd.concat(rows, ignore_index=True)


def _band(ax, i):
    """The i-th band's x values and its lower and upper edges there, from its polygon."""
    v = ax.collections[i].get_paths()[0].vertices
    xs = np.unique(v[:, 0])
    return (xs, np.array([v[v[:, 0] == x, 1].min() for x in xs]),
            np.array([v[v[:, 0] == x, 1].max() for x in xs]))  # fmt: skip


def test_plot_success_rate_draws_rates_and_wilson_bands_per_controller(rng):
    t = _table(rng)
    ax = plot_success_rate(t)
    assert [ln.get_label() for ln in ax.lines] == ["it2 / it2", "t1-8 / it2"]
    for i, leader in enumerate(("it2", "t1-8")):
        rows = t[t.leader == leader]
        k = rows.groupby("sensor_noise")["arrived"].sum()
        n = rows.groupby("sensor_noise")["arrived"].size()
        assert ax.lines[i].get_xdata().tolist() == [0.0, 5.0, 10.0]
        assert_allclose(ax.lines[i].get_ydata(), 100 * k / n)
        # Independent Wilson ends: the roots of (k/n - p)^2 = z^2 p (1 - p) / n, in closed
        # form from the quadratic (1 + z^2/n) p^2 - (2 k/n + z^2/n) p + (k/n)^2 = 0.
        z, p_hat = stats.norm.ppf(0.975), k / n
        a, b, c = 1 + z**2 / n, -(2 * p_hat + z**2 / n), p_hat**2
        roots = np.sort([(-b - np.sqrt(b * b - 4 * a * c)) / (2 * a),
                         (-b + np.sqrt(b * b - 4 * a * c)) / (2 * a)], axis=0)  # fmt: skip
        _, lower, upper = _band(ax, i)
        assert_allclose([lower, upper], 100 * roots, rtol=1e-9)
    assert "n = 40 per point" in ax.get_title()


def test_plot_success_rate_splits_lines_by_other_varied_fields_but_pools_jitter(rng):
    t = _table(rng)
    t.loc[t.leader == "t1-8", "rules"] = "printed"
    ax = plot_success_rate(t)
    assert [ln.get_label() for ln in ax.lines] == ["it2 / it2 (rules=corrected)",
                                                   "t1-8 / it2 (rules=printed)"]  # fmt: skip


def test_plot_time_to_target_uses_successful_runs_only(rng):
    t = _table(rng)
    ax = plot_time_to_target(t, x="sensor_noise")
    ok = t[t.arrived & (t.leader == "it2")]
    assert_allclose(ax.lines[0].get_ydata(), ok.groupby("sensor_noise")["time_to_target_s"]
                    .median().to_numpy())  # fmt: skip
    _, lower, upper = _band(ax, 0)
    q = ok.groupby("sensor_noise")["time_to_target_s"]
    assert_allclose(lower, q.quantile(0.25).to_numpy())
    assert_allclose(upper, q.quantile(0.75).to_numpy())


def test_plot_collisions_draws_the_mean_per_run(rng):
    t = _table(rng)
    ax = plot_collisions(t)
    mean = t[t.leader == "t1-8"].groupby("sensor_noise")["collisions"].mean()
    assert_allclose(ax.lines[1].get_ydata(), mean.to_numpy())
    _, lower, upper = _band(ax, 1)
    assert np.all(lower <= mean.to_numpy()) and np.all(upper >= mean.to_numpy())
    assert np.all(lower >= 0)


def test_sweep_axis_picks_the_first_noise_field_that_varies():
    t = pd.DataFrame({"sensor_noise": [1.0, 1.0], "sensor_dropout": [0.0, 0.0],
                      "actuator_noise": [0.0, 0.2], "fou_scale": [0.0, 1.0]})  # fmt: skip
    assert sweep_axis(t) == "actuator_noise"
    assert sweep_axis(t.iloc[:1]) == "sensor_noise"


def test_save_sweep_figures_writes_one_panel_per_world(rng, tmp_path, monkeypatch):
    t = pd.concat([_table(rng), _table(rng).assign(env="square")], ignore_index=True)
    panels = []
    real = plt.Figure.savefig

    def spy(fig, *args, **kwargs):
        panels.append([ax.get_title().split(":")[0] for ax in fig.axes])
        return real(fig, *args, **kwargs)

    monkeypatch.setattr(plt.Figure, "savefig", spy)
    paths = save_sweep_figures(t, tmp_path)
    assert [p.name for p in paths] == ["success_rate.png", "time_to_target.png",
                                       "collisions.png"]  # fmt: skip
    assert panels == [["open", "square"]] * 3
    assert all(p.stat().st_size > 0 for p in paths)


def test_save_sweep_figures_rejects_an_empty_table_and_an_unknown_axis(rng, tmp_path):
    with pytest.raises(ValueError, match="no rows"):
        save_sweep_figures(_table(rng).iloc[:0], tmp_path)
    with pytest.raises(ValueError, match="`x`"):
        save_sweep_figures(_table(rng), tmp_path, x="nothing")
