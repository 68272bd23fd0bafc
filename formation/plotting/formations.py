"""Formation layouts: each robot at its desired spot, with a link to the robot it follows."""

import numpy as np

from formation.plotting.style import axes_or_new
from formation.plotting.world import draw_robots

__all__ = ["plot_formation"]


def plot_formation(formation, ax=None, *, leader_pose=(0.0, 0.0, 0.0), title=None):
    """Draw a formation at its desired spots: discs, heading ticks, numbers and links.

    Parameters
    ----------
    formation : formation.sim.Formation
        Who follows whom, at what ``(a_d, phi_d, b)``.
    ax : matplotlib.axes.Axes, optional
        Where to draw.
    leader_pose : (3,) array_like
        The formation leader's pose, px, px, rad; every robot gets its heading
        (:meth:`formation.sim.Formation.start_poses`).
    title : str, optional
        Axes title.

    Returns
    -------
    list of matplotlib.lines.Line2D
        One dashed link per follower, from its centre to its leader's.

    Examples
    --------
    >>> from formation.sim import formation_shape
    >>> len(plot_formation(formation_shape("wedge", 5, spacing=70.0, b=10.0)))
    5
    """
    ax = axes_or_new(ax)
    poses = formation.start_poses(leader_pose)
    draw_robots(poses, ax=ax)
    links = []
    for k, m in enumerate(formation.leader_index):
        ax.annotate(str(k), poses[k, :2], ha="center", va="center", fontsize=10, zorder=8)
        if m >= 0:
            (line,) = ax.plot(*np.stack([poses[k, :2], poses[m, :2]]).T, "--", color="k",
                              lw=0.8, zorder=5)  # fmt: skip
            links.append(line)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.margins(0.15)
    if title is not None:
        ax.set_title(title)
    return links
