"""Plots of the package's objects; the only part of the package that imports matplotlib.

One module per concept (``kinematics``, ``fuzzy``, ``world``, ...), re-exported here. Every plot
function takes ``ax=None`` (a new figure when omitted) and returns what it drew;
:func:`fingerprint` says in a few lines of text what a figure draws, for nbval to compare.
"""

from formation.plotting.animation import animate_run, animation_gif, animation_html, frame_samples
from formation.plotting.benchmark import plot_level_success, plot_noise_success
from formation.plotting.failure import OUTCOME_COLOURS, plot_disc_view, plot_failure_outcomes
from formation.plotting.fingerprint import fingerprint, fingerprinted_figures
from formation.plotting.formations import plot_formation
from formation.plotting.fuzzy import (
    block_diagram_stages,
    plot_block_diagram,
    plot_control_surface,
    plot_firing_boxes,
    plot_fuzzy_variable,
)
from formation.plotting.kinematics import draw_robot, plot_formation_geometry, plot_paths
from formation.plotting.pid import plot_loop_bode, plot_step_responses
from formation.plotting.runs import (
    EVENT_MARKERS,
    plot_run,
    plot_runs,
    plot_time_series,
    run_figure,
)
from formation.plotting.style import BOOK_COLUMN_PX, MIN_TEXT_PT, legend_below, rendered_text_pt
from formation.plotting.sweep import (
    NOISE_AXES,
    plot_collisions,
    plot_success_rate,
    plot_time_to_target,
    save_sweep_figures,
    sweep_axis,
)
from formation.plotting.tables import ResultTable, header_with_unit, results_table
from formation.plotting.world import (
    draw_grid,
    draw_robots,
    draw_sensor_rays,
    draw_trajectories,
    draw_world,
    world_figure,
)

__all__: list[str] = [
    "BOOK_COLUMN_PX",
    "EVENT_MARKERS",
    "MIN_TEXT_PT",
    "NOISE_AXES",
    "OUTCOME_COLOURS",
    "ResultTable",
    "animate_run",
    "animation_gif",
    "animation_html",
    "block_diagram_stages",
    "draw_grid",
    "draw_robot",
    "draw_robots",
    "draw_sensor_rays",
    "draw_trajectories",
    "draw_world",
    "fingerprint",
    "fingerprinted_figures",
    "frame_samples",
    "header_with_unit",
    "legend_below",
    "plot_block_diagram",
    "plot_collisions",
    "plot_control_surface",
    "plot_disc_view",
    "plot_failure_outcomes",
    "plot_firing_boxes",
    "plot_formation",
    "plot_formation_geometry",
    "plot_fuzzy_variable",
    "plot_level_success",
    "plot_loop_bode",
    "plot_noise_success",
    "plot_paths",
    "plot_run",
    "plot_runs",
    "plot_step_responses",
    "plot_success_rate",
    "plot_time_series",
    "plot_time_to_target",
    "rendered_text_pt",
    "results_table",
    "run_figure",
    "save_sweep_figures",
    "sweep_axis",
    "world_figure",
]
