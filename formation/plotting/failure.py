"""Plots for the leader-failure chapter: outcome shares and what a robot's sensors can see.

Every function takes ``ax=None`` and returns what it drew.
"""

import math

import numpy as np

from formation.metrics import FAILURE_OUTCOMES
from formation.plotting.style import axes_or_new
from formation.sensors import SensorModel

__all__ = ["OUTCOME_COLOURS", "plot_disc_view", "plot_failure_outcomes"]

#: Colour of each case of :data:`formation.metrics.FAILURE_OUTCOMES`.
OUTCOME_COLOURS = {
    "completed": "tab:green",
    "robots collided": "tab:purple",
    "follower crashed": "tab:red",
    "wandered": "tab:gray",
}


def plot_failure_outcomes(recovery, ax=None, *, label=("env", "leader"), title=None):
    """Draw, per row of a recovery table, the shares of the cases after a leader failure.

    Parameters
    ----------
    recovery : pandas.DataFrame
        Rows of :func:`formation.metrics.failure_recovery`.
    ax : matplotlib.axes.Axes, optional
        Where to draw.
    label : sequence of str
        Columns joined into each bar's label; the number of runs whose leader failed is added.
    title : str, optional
        Title.

    Returns
    -------
    dict of str to matplotlib.container.BarContainer
        One horizontal stacked bar series per case; rows without a failure are left empty.

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"env": ["open"], "leader": ["it2"], "leader_failed": [4],
    ...                   "completed": [3], "robots collided": [1], "follower crashed": [0],
    ...                   "wandered": [0]})
    >>> bars = plot_failure_outcomes(t)
    >>> [round(float(b.get_width()), 2) for b in bars["completed"]]
    [0.75]
    """
    ax = axes_or_new(ax)
    n = recovery["leader_failed"].to_numpy(dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        shares = {c: np.where(n > 0, recovery[c].to_numpy() / n, 0.0) for c in FAILURE_OUTCOMES}
    y = np.arange(len(recovery))[::-1]
    left = np.zeros(len(recovery))
    bars = {}
    for case in FAILURE_OUTCOMES:
        bars[case] = ax.barh(y, shares[case], left=left, color=OUTCOME_COLOURS[case],
                             label=case, height=0.8)  # fmt: skip
        left = left + shares[case]
    names = [" / ".join(str(row[c]) for c in label) for _, row in recovery.iterrows()]
    ax.set_yticks(y, [f"{s} (n={int(k)})" for s, k in zip(names, n, strict=True)], fontsize=10)
    ax.set_xlim(0, 1)
    ax.set_xlabel("share of runs whose leader failed")
    if title is not None:
        ax.set_title(title)
    return bars


def plot_disc_view(t, bearing, half_width, ax=None, *, sensor=SensorModel(), label=None):
    """Draw, over time, the angles another robot's disc covers, beside the sensor rays.

    Parameters
    ----------
    t : (T,) array_like
        Times, s.
    bearing, half_width : (T,) array_like
        The disc's bearing and half-width from the observer, rad
        (:func:`formation.sensors.disc_view`).
    ax : matplotlib.axes.Axes, optional
        Where to draw.
    sensor : formation.sensors.SensorModel
        The observer's sensors: their rays are drawn as horizontal lines and their field of
        view shaded.
    label : str, optional
        Legend label of the disc's band.

    Returns
    -------
    matplotlib.collections.PolyCollection
        The band of angles the disc covers.

    Examples
    --------
    >>> band = plot_disc_view([0.0, 1.0], [0.0, 0.5], [0.2, 0.2])
    >>> band.get_label()
    'other robot'
    """
    ax = axes_or_new(ax)
    t = np.asarray(t, dtype=float)
    lo = np.degrees(np.asarray(bearing, dtype=float) - np.asarray(half_width, dtype=float))
    hi = np.degrees(np.asarray(bearing, dtype=float) + np.asarray(half_width, dtype=float))
    rays = np.degrees(sensor.ray_angles)
    ax.axhspan(rays.min(), rays.max(), color="tab:blue", alpha=0.08, label="field of view")
    for a in np.unique(np.round(rays, 9)):
        ax.axhline(a, color="tab:blue", lw=0.6, alpha=0.6)
    band = ax.fill_between(t, lo, hi, color="tab:red", alpha=0.5, label=label or "other robot")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("angle from heading (deg)")
    top = max(90.0, math.ceil(np.nanmax(np.abs(np.r_[lo, hi, 90.0])) / 30) * 30)
    ax.set_ylim(-top, top)
    return band
