"""The world benchmark's figures: success by level, and success against sensor noise.

Both take a :func:`formation.studies.benchmark.benchmark_table` (one row per level, pair and
noise level, with world-level intervals) and draw each rate with its interval, so a reader
sees where each controller breaks and how sure the benchmark is of it.
"""

import matplotlib.pyplot as plt
import numpy as np

from formation.plotting.style import axes_or_new, legend_below

__all__ = ["plot_level_success", "plot_noise_success"]

_RATES = {"clean_arrival": "clean arrival", "arrival": "arrival (collisions allowed)"}


def _check_rate(rate):
    if rate not in _RATES:
        raise ValueError(f"`rate` must be one of {', '.join(map(repr, _RATES))}, got {rate!r}")
    return rate


def _pairs(table, pairs):
    found = list(dict.fromkeys(zip(table["leader"], table["follower"], strict=True)))
    if pairs is None:
        return found
    pairs = [tuple(p) for p in pairs]
    for p in pairs:
        if p not in found:
            raise ValueError(f"`pairs`: {'/'.join(p)} has no row in `table`")
    return pairs


def plot_level_success(table, ax=None, *, rate="clean_arrival", sensor_noise=0.0, pairs=None):
    """Draw each pair's success rate at every level, with its world-level interval.

    Parameters
    ----------
    table : pandas.DataFrame
        A :func:`formation.studies.benchmark.benchmark_table`.
    ax : matplotlib.axes.Axes, optional
        Where to draw.
    rate : {"clean_arrival", "arrival"}
        Which rate: arrival with no collision (default), or collisions allowed.
    sensor_noise : float
        The noise level drawn, px.
    pairs : sequence of (str, str), optional
        The ``(leader, follower)`` pairs, in order; every pair at that noise level by default.

    Returns
    -------
    matplotlib.axes.Axes
        One error-bar series per pair (rates in percent), the levels on the x axis in the
        table's order.

    Raises
    ------
    ValueError
        For an unknown ``rate``, a pair without rows, or no row at ``sensor_noise``.

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"level": ["easy", "hard"], "leader": "it2", "follower": "it2",
    ...     "sensor_noise": 0.0, "n_worlds": 10, "clean_arrival_rate": [0.9, 0.5],
    ...     "clean_arrival_lower": [0.7, 0.2], "clean_arrival_upper": [1.0, 0.8]})
    >>> ax = plot_level_success(t)
    >>> ax.lines[0].get_ydata().tolist()
    [90.0, 50.0]
    >>> plt.close(ax.figure)
    """
    rate = _check_rate(rate)
    rows = table[table["sensor_noise"] == sensor_noise]
    if rows.empty:
        raise ValueError(f"`table` has no row at sensor_noise {sensor_noise!r}")
    pairs = _pairs(rows, pairs)
    levels = list(dict.fromkeys(rows["level"]))
    ax = axes_or_new(ax, figsize=(6.8, 4.0))
    width = 0.8 / max(len(pairs), 1)
    for k, pair in enumerate(pairs):
        mine = rows[(rows["leader"] == pair[0]) & (rows["follower"] == pair[1])]
        mine = mine.set_index("level").reindex(levels)
        x = np.arange(len(levels)) - 0.4 + width * (k + 0.5)
        y = 100 * mine[f"{rate}_rate"].to_numpy(dtype=float)
        low = 100 * mine[f"{rate}_lower"].to_numpy(dtype=float)
        high = 100 * mine[f"{rate}_upper"].to_numpy(dtype=float)
        ax.errorbar(x, y, yerr=np.vstack([y - low, high - y]), fmt="o", capsize=3,
                    label="/".join(pair))  # fmt: skip
    n = rows["n_worlds"]
    n_text = f"{n.min()}" if n.min() == n.max() else f"{n.min()} to {n.max()}"
    ax.set_xticks(np.arange(len(levels)), levels)
    ax.set(ylabel=f"{_RATES[rate]} (% of worlds)", ylim=(-3, 103),
           title=f"{_RATES[rate]}, σ = {sensor_noise:g} px ({n_text} worlds a point)")  # fmt: skip
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=10, ncol=min(len(pairs), 5), loc="lower left")
    return ax


def plot_noise_success(table, *, rate="clean_arrival", pairs=None, ncols=3):
    """Draw success against sensor noise, one panel per level, with world-level bands.

    Parameters
    ----------
    table : pandas.DataFrame
        A :func:`formation.studies.benchmark.benchmark_table` with several noise levels.
    rate : {"clean_arrival", "arrival"}
        Which rate (see :func:`plot_level_success`).
    pairs : sequence of (str, str), optional
        The pairs drawn; every pair with more than one noise level by default.
    ncols : int
        Panels per row.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per level (rates in percent against σ in px), one legend below.

    Raises
    ------
    ValueError
        For an unknown ``rate`` or a pair without rows.
    """
    rate = _check_rate(rate)
    if pairs is None:
        counts = table.groupby(["leader", "follower"], sort=False)["sensor_noise"].nunique()
        pairs = [p for p, n in counts.items() if n > 1]
    pairs = _pairs(table, pairs)
    levels = list(dict.fromkeys(table["level"]))
    nrows = -(-len(levels) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(2.3 * ncols, 2.2 * nrows + 0.7),
                             sharex=True, sharey=True, layout="constrained",
                             squeeze=False)  # fmt: skip
    for ax, level in zip(axes.flat, levels, strict=False):
        for pair in pairs:
            r = table[(table["level"] == level) & (table["leader"] == pair[0])
                      & (table["follower"] == pair[1])].sort_values("sensor_noise")  # fmt: skip
            (line,) = ax.plot(r["sensor_noise"], 100 * r[f"{rate}_rate"], marker="o",
                              label="/".join(pair))  # fmt: skip
            ax.fill_between(r["sensor_noise"], 100 * r[f"{rate}_lower"],
                            100 * r[f"{rate}_upper"], color=line.get_color(), alpha=0.2,
                            lw=0)  # fmt: skip
        ax.set_title(level, fontsize=11)
        ax.set_ylim(-3, 103)
        ax.grid(alpha=0.3)
    for ax in axes.flat[len(levels) :]:
        ax.set_visible(False)
    for column in axes.T:  # the lowest panel of each column shows the x axis
        shown = [ax for ax in column if ax.get_visible()]
        if shown:
            shown[-1].set_xlabel("sensor noise σ (px)")
            shown[-1].xaxis.set_tick_params(labelbottom=True)
    for ax in axes[:, 0]:
        ax.set_ylabel(f"{_RATES[rate]} (%)")
    legend_below(fig, list(axes.flat), ncol=len(pairs), fontsize=11)
    return fig
