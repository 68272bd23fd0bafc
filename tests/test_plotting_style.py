"""Tests of formation.plotting.style: the size of a figure's text as the book's page shows it.

The reference values are the arithmetic of the page (a CSS px is 0.75 pt; an image wider than
the column is scaled down to it, a narrower one is shown at its own size), checked on figures
whose saved width is known; the book's figure functions, drawn at their default sizes, must
show no text under :data:`MIN_TEXT_PT`.
"""

import io

import matplotlib.pyplot as plt
import pandas as pd
import pytest
from matplotlib.image import imread
from numpy.testing import assert_allclose

from formation.fuzzy import paper_flc
from formation.plotting import (
    MIN_TEXT_PT,
    draw_world,
    legend_below,
    plot_failure_outcomes,
    plot_firing_boxes,
    plot_formation,
    plot_formation_geometry,
    plot_fuzzy_variable,
    plot_level_success,
    plot_noise_success,
    plot_run,
    plot_runs,
    plot_time_series,
    rendered_text_pt,
)
from formation.sim import SimConfig, formation_shape
from formation.studies.scenario import run_scenario
from formation.world import load_world


def _saved_width_px(fig):
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", bbox_inches="tight")
    buffer.seek(0)
    return imread(buffer).shape[1]


@pytest.mark.parametrize("width_in", [4.0, 7.0, 15.0], ids=["narrow", "column", "wide"])
def test_rendered_text_pt_follows_the_saved_image_width(width_in):
    # 10 pt at 100 dpi is 13.9 px of the PNG; the page shows min(W, 676) of its W px.
    fig, ax = plt.subplots(figsize=(width_in, 3.0), dpi=100)
    ax.set_xlabel("x (px)", fontsize=10)
    saved = _saved_width_px(fig)
    expected = 10 * 100 / 72 * min(1.0, 676 / saved) * 0.75
    size = dict((t, s) for s, t in rendered_text_pt(fig))["x (px)"]
    plt.close(fig)
    assert_allclose(size, expected, rtol=0.01)


def test_a_wide_figure_with_a_small_label_fails_the_minimum():
    fig, ax = plt.subplots(figsize=(15.0, 4.0))
    ax.set_title("legend-sized", fontsize=7)
    smallest = rendered_text_pt(fig)[0]
    plt.close(fig)
    assert smallest[0] < MIN_TEXT_PT and smallest[1] in {"legend-sized", "0.0", "0.2"}


def test_hidden_and_empty_texts_are_not_counted():
    fig, ax = plt.subplots()
    ax.set_title("")
    ax.text(0.5, 0.5, "hidden", fontsize=2).set_visible(False)
    texts = [t for _, t in rendered_text_pt(fig)]
    plt.close(fig)
    assert "hidden" not in texts and "" not in texts


@pytest.mark.parametrize("kwargs", [{"column_px": 0}, {"dpi": -1}], ids=["column", "dpi"])
def test_rendered_text_pt_rejects_non_positive_sizes(kwargs):
    fig = plt.figure()
    with pytest.raises(ValueError, match="must be positive"):
        rendered_text_pt(fig, **kwargs)
    plt.close(fig)


@pytest.fixture(scope="module")
def short_run():
    config = SimConfig(t_max=8.0)
    return run_scenario("four-obstacles", leader="it2", follower="it2", config=config)


def _failure_table():
    return pd.DataFrame({"env": ["open", "circle"], "leader": ["it2", "t1-8"],
                         "leader_failed": [4, 2], "completed": [3, 1], "robots collided": [1, 0],
                         "follower crashed": [0, 1], "wandered": [0, 0]})  # fmt: skip


def _benchmark_table():
    """A benchmark_table's columns: five levels, two pairs, two noise levels."""
    rows = [{"level": level, "leader": pair, "follower": pair, "sensor_noise": sigma,
             "n_worlds": 500, **{f"{r}_{k}": v for r in ("clean_arrival", "arrival")
                                 for k, v in (("rate", 0.5), ("lower", 0.4), ("upper", 0.6))}}
            for level in ("easy", "medium", "hard", "arena-circle", "arena-oval")
            for pair in ("it2", "t1-8") for sigma in (0.0, 20.0)]  # fmt: skip
    return pd.DataFrame(rows)


FIGURES = {
    "plot_run": lambda run: plot_run(run),
    "plot_runs (3)": lambda run: plot_runs([run, run, run]),
    "plot_time_series": lambda run: plot_time_series(run),
    "draw_world": lambda run: draw_world(load_world("complex")),
    "plot_formation_geometry": lambda run: plot_formation_geometry(
        [300.0, 250.0, 0.35], [190.0, 170.0, 0.9], b=25.0, a_d=90.0, phi_d=-2.5
    ),
    "plot_fuzzy_variable": lambda run: plot_fuzzy_variable(paper_flc("it2").inputs[0]),
    "plot_firing_boxes": lambda run: plot_firing_boxes(
        [0.0, 1.0], [0.2, 1.3], [0.1, 0.3], [0.4, 0.6], labels=["1: LF", "2: RG"]
    ),
    "plot_formation": lambda run: plot_formation(
        formation_shape("wedge", 8, spacing=70.0, b=10.0)
    ),
    "plot_failure_outcomes": lambda run: plot_failure_outcomes(_failure_table()),
    "plot_level_success": lambda run: plot_level_success(_benchmark_table()),
    "plot_noise_success": lambda run: plot_noise_success(_benchmark_table()),
}


@pytest.mark.parametrize("make", list(FIGURES.values()), ids=list(FIGURES))
def test_book_figures_show_no_text_under_9_pt(make, short_run):
    plt.close("all")
    make(short_run)
    fig = plt.gcf()
    smallest = rendered_text_pt(fig)[0]
    plt.close("all")
    assert smallest[0] >= MIN_TEXT_PT, f"{smallest[1]!r} is shown at {smallest[0]:.1f} pt"


def test_legend_below_gathers_each_entry_once_and_removes_the_axes_legends():
    fig, axes = plt.subplots(1, 2, layout="constrained")
    for ax in axes:
        ax.plot([0, 1], label="leader")
        ax.legend()
    axes[1].plot([1, 0], label="crash")
    legend = legend_below(fig, axes)
    assert [t.get_text() for t in legend.get_texts()] == ["leader", "crash"]
    assert all(ax.get_legend() is None for ax in axes)
    plt.close(fig)
