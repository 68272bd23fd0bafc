"""Plots of finished scenarios: paths with events marked, and time series.

Every function takes ``ax=None`` (or ``axes=None``) and returns what it drew.
"""

import math

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from formation.plotting.style import ROBOT_COLOURS, axes_or_new
from formation.plotting.world import draw_trajectories, draw_world

__all__ = ["EVENT_MARKERS", "plot_run", "plot_runs", "plot_time_series", "run_figure"]

#: How :func:`plot_run` marks events: kind -> (marker, colour, label).
EVENT_MARKERS = {
    "crash": ("X", "tab:red", "crash"),
    "robot-collision": ("X", "tab:purple", "robot collision"),
    "leader-failure": ("s", "black", "leader fails"),
    "role-change": ("*", "gold", "take-over"),
}


def plot_run(scenario, run=0, ax=None, *, every=40, title=None, legend=True):
    """Draw one run like the paper's figures: world, paths, start, target, events marked.

    Parameters
    ----------
    scenario : formation.studies.scenario.Scenario
        A finished scenario, run with ``record=True``.
    run : int
        Which run of the batch.
    ax : matplotlib.axes.Axes, optional
        Where to draw.
    every : int
        Draw the robots' discs every this many samples (0: none).
    title : str, optional
        Title; by default the kinds and the outcome.
    legend : bool
        Add a legend of robots and events.

    Returns
    -------
    matplotlib.axes.Axes
        The axes.

    Examples
    --------
    >>> from formation.studies.scenario import run_scenario
    >>> from formation.sim import SimConfig
    >>> sc = run_scenario("open", leader="it2", follower="it2", config=SimConfig(t_max=5.0))
    >>> plot_run(sc).get_title()
    'it2 / it2: timeout at 5.0 s'
    """
    ax = axes_or_new(ax)
    res = scenario.result
    n = int(res.steps[run]) + 1
    draw_world(scenario.run_world(run), ax=ax, title="")
    poses = res.poses[:n, run]
    k = poses.shape[1]
    labels = ["leader"] + [f"follower {i}" if k > 2 else "follower" for i in range(1, k)]
    draw_trajectories(poses, ax=ax, colors=ROBOT_COLOURS[:k], labels=labels, every=every)
    events = res.events[res.events["run"] == run]
    seen = set()
    for row in events.itertuples():
        if row.kind not in EVENT_MARKERS or row.robot < 0:
            continue
        if row.kind == "role-change" and "-> LEADER" not in str(row.detail):
            continue
        marker, colour, label = EVENT_MARKERS[row.kind]
        step = min(math.ceil(row.t / res.dt - 1e-9), n - 1)  # a crash is mid-step
        x, y = res.poses[step, run, row.robot, :2]
        ax.plot([x], [y], marker=marker, color=colour, ms=11, mec="k", mew=0.6, ls="none",
                zorder=6, label=None if label in seen else label)  # fmt: skip
        seen.add(label)
    if title is None:
        s = scenario.summary().iloc[run]
        end = s.time_to_target_s if s.arrived else n * res.dt - res.dt
        title = f"{scenario.leader} / {scenario.follower}: {s.outcome} at {end:.1f} s"
    ax.set_title(title)
    if legend:
        ax.legend(loc="lower left", fontsize=10, framealpha=0.8)
    return ax


def plot_runs(scenarios, run=0, axes=None, *, every=40, titles=None, legend=True):
    """Draw the same run of several scenarios side by side, one axes each (:func:`plot_run`).

    Parameters
    ----------
    scenarios : sequence of formation.studies.scenario.Scenario
        Finished scenarios, run with ``record=True``, e.g. one per controller pair on the same
        worlds.
    run : int
        Which run of each batch.
    axes : sequence of matplotlib.axes.Axes, optional
        One per scenario; a new row of axes when omitted.
    every : int
        Draw the robots' discs every this many samples (0: none).
    titles : sequence of str, optional
        One per scenario; :func:`plot_run`'s default titles when omitted.
    legend : bool
        Add a legend to each axes.

    Returns
    -------
    list of matplotlib.axes.Axes
        The axes, in the order of ``scenarios``.

    Raises
    ------
    ValueError
        If ``axes`` or ``titles`` does not hold one entry per scenario.

    Examples
    --------
    >>> from formation.studies.scenario import run_scenario
    >>> from formation.sim import SimConfig
    >>> pair = [run_scenario("open", leader=k, follower=k, config=SimConfig(t_max=2.0))
    ...         for k in ("it2", "t1-8")]
    >>> [ax.get_title() for ax in plot_runs(pair)]
    ['it2 / it2: timeout at 2.0 s', 't1-8 / t1-8: timeout at 2.0 s']
    """
    scenarios = list(scenarios)
    if axes is None:
        width = min(7.0, 3.0 * len(scenarios))  # inches: the book's column (BOOK_COLUMN_PX)
        height = 0.95 * width / len(scenarios) + 0.5
        _, axes = plt.subplots(1, len(scenarios), figsize=(width, height), squeeze=False,
                               layout="constrained")  # fmt: skip
        axes = axes[0]
    axes = list(np.ravel(axes))
    titles = [None] * len(scenarios) if titles is None else list(titles)
    for name, value in (("axes", axes), ("titles", titles)):
        if len(value) != len(scenarios):
            raise ValueError(
                f"`{name}` must hold one entry per scenario ({len(scenarios)}), got {len(value)}"
            )
    for ax, scenario, title in zip(axes, scenarios, titles, strict=True):
        plot_run(scenario, run, ax=ax, every=every, title=title, legend=legend)
    return axes


def plot_time_series(scenario, run=0, robot=0, *, quantities=("v", "omega_rpm"), axes=None,
                     label=None, **line_kwargs):  # fmt: skip
    """Plot one robot's time series: velocity, turn rate (rpm as in Figs 10-11), x, y, theta.

    Parameters
    ----------
    scenario : formation.studies.scenario.Scenario
        A finished scenario, run with ``record=True``.
    run, robot : int
        Which run and robot.
    quantities : sequence of str
        Any of ``"v"`` (px/s), ``"v_rpm"`` (the fuzzy velocity units, through the scaling),
        ``"omega"`` (rad/s), ``"omega_rpm"``, ``"x"``, ``"y"``, ``"theta"``.
    axes : sequence of matplotlib.axes.Axes, optional
        One per quantity; new stacked axes when omitted.
    label : str, optional
        Legend label of the lines.
    **line_kwargs
        Passed to ``Axes.plot``.

    Returns
    -------
    list of matplotlib.lines.Line2D
        One line per quantity.
    """
    res = scenario.result
    n = int(res.steps[run]) + 1
    t = np.arange(n) * res.dt
    scaling = scenario.controllers.scaling
    series = {
        "v": (res.velocity[:n, run, robot, 0], "v (px/s)"),
        "v_rpm": (scaling.rpm(res.velocity[:n, run, robot, 0]), "v (rpm)"),
        "omega": (res.velocity[:n, run, robot, 1], "omega (rad/s)"),
        "omega_rpm": (scaling.omega_rpm(res.velocity[:n, run, robot, 1]), "omega (rpm)"),
        "x": (res.poses[:n, run, robot, 0], "x (px)"),
        "y": (res.poses[:n, run, robot, 1], "y (px)"),
        "theta": (res.poses[:n, run, robot, 2], "theta (rad)"),
    }
    unknown = [q for q in quantities if q not in series]
    if unknown:
        raise ValueError(f"`quantities` must be among {sorted(series)}, got {unknown}")
    if axes is None:
        _, axes = plt.subplots(len(quantities), 1, figsize=(6.5, 1.8 * len(quantities)),
                               sharex=True, squeeze=False)  # fmt: skip
        axes = axes[:, 0]
    lines = []
    for ax, q in zip(axes, quantities, strict=True):
        values, ylabel = series[q]
        (line,) = ax.plot(t, values, label=label, **line_kwargs)
        ax.set_ylabel(ylabel)
        lines.append(line)
    axes[-1].set_xlabel("t (s)")
    return lines


def run_figure(scenario, run=0, *, every=40, dpi=100):
    """Return one run's figure: its paths (:func:`plot_run`) beside each robot's time series.

    The left axes is :func:`plot_run`'s drawing (the paper's trajectory figures); on the right
    every robot's velocity (px/s) and turn rate (rpm, as in Figs 10-11) over time
    (:func:`plot_time_series`). The figure is made outside pyplot (nothing to close), for
    ``savefig``.

    Parameters
    ----------
    scenario, run : formation.studies.scenario.Scenario, int
        A finished scenario (``record=True``) and which run of its batch, as for
        :func:`plot_run`.
    every : int
        Draw the robots' discs on their paths every this many samples (0: none).
    dpi : float
        The figure's resolution, dots per inch (it is 11 x 4.8 inches).

    Returns
    -------
    matplotlib.figure.Figure
        Three axes: the paths, the velocities and the turn rates.

    Examples
    --------
    >>> from formation.studies.scenario import run_scenario
    >>> from formation.sim import SimConfig
    >>> sc = run_scenario("open", leader="it2", follower="it2", config=SimConfig(t_max=2.0))
    >>> [ax.get_ylabel() for ax in run_figure(sc).axes[1:]]
    ['v (px/s)', 'omega (rpm)']
    """
    fig = Figure(figsize=(11, 4.8), dpi=dpi, layout="constrained")
    left, right = fig.subfigures(1, 2, width_ratios=(1.1, 1))
    plot_run(scenario, run, ax=left.add_subplot(), every=every)
    axes = right.subplots(2, 1, sharex=True)
    k = scenario.result.poses.shape[2]
    for robot in range(k):
        name = "leader" if robot == 0 else (f"follower {robot}" if k > 2 else "follower")
        plot_time_series(scenario, run, robot, axes=axes, label=name,
                         color=ROBOT_COLOURS[robot % len(ROBOT_COLOURS)], lw=1.0)  # fmt: skip
    axes[0].legend(fontsize=7, loc="best")
    return fig
