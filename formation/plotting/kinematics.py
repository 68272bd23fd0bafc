"""Plots of the leader-follower geometry: robots, offset point, separation and bearing (Fig. 1).

Every function takes ``ax=None`` (a new figure when omitted) and returns the artists it drew.
"""

import numpy as np
from matplotlib.patches import Arc, Circle

from formation import kinematics
from formation.constants import ROBOT_RADIUS_PX
from formation.plotting.style import axes_or_new

__all__ = ["draw_robot", "plot_formation_geometry", "plot_paths"]


def draw_robot(pose, *, ax=None, radius=ROBOT_RADIUS_PX, color="C0", label=None):
    """Draw robots as discs with a heading tick from the centre to the rim.

    Parameters
    ----------
    pose : (..., 3) array_like
        Poses ``(x, y, theta)`` in px, px, rad; every pose in the batch is drawn.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure when omitted.
    radius : float
        Disc radius in px; the paper's robot is 35 px across (Section 4).
    color : str
        Matplotlib colour of the discs and ticks.
    label : str, optional
        Legend label, given to the first disc only.

    Returns
    -------
    dict
        ``"bodies"``: list of :class:`~matplotlib.patches.Circle`; ``"headings"``: list of
        :class:`~matplotlib.lines.Line2D`.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> drawn = draw_robot([[100.0, 300.0, 0.0], [50.0, 280.0, 0.3]])
    >>> len(drawn["bodies"]), len(drawn["headings"])
    (2, 2)
    >>> plt.close("all")
    """
    ax = axes_or_new(ax, (6, 5))
    poses = np.asarray(pose, dtype=float).reshape(-1, 3)
    bodies, headings = [], []
    for i, (x, y, theta) in enumerate(poses):
        body = Circle(
            (x, y),
            radius,
            facecolor=color,
            edgecolor=color,
            alpha=0.25,
            lw=1.5,
            label=label if i == 0 else None,
        )
        bodies.append(ax.add_patch(body))
        tip = (x + radius * np.cos(theta), y + radius * np.sin(theta))
        (line,) = ax.plot([x, tip[0]], [y, tip[1]], color=color, lw=2)
        headings.append(line)
    ax.set_aspect("equal")
    ax.autoscale_view()
    return {"bodies": bodies, "headings": headings}


def _angle_arc(ax, centre, radius, start, sweep, *, color, label, label_radius):
    """An arc from angle ``start`` sweeping ``sweep`` rad (either sign), with a label."""
    lo, hi = sorted([start, start + sweep])
    arc = Arc(
        centre,
        2 * radius,
        2 * radius,
        theta1=np.degrees(lo),
        theta2=np.degrees(hi),
        color=color,
        lw=1.2,
    )
    ax.add_patch(arc)
    mid = start + 0.5 * sweep
    text = ax.text(
        centre[0] + label_radius * np.cos(mid),
        centre[1] + label_radius * np.sin(mid),
        label,
        color=color,
        ha="center",
        va="center",
        fontsize=11,
    )
    return arc, text


def plot_formation_geometry(leader_pose, follower_pose, *, b, a_d=None, phi_d=None, ax=None):
    """Draw Fig. 1 of the paper from the code: two robots, the offset point, ``a``, ``phi``, ``b``.

    Parameters
    ----------
    leader_pose, follower_pose : (3,) array_like
        The leader's and the follower's pose ``(x, y, theta)`` in px, px, rad.
    b : float
        The follower's offset in px, non-negative.
    a_d, phi_d : float, optional
        When both are given, the desired follower pose (Eq. 5) is drawn as a dashed outline.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure when omitted.

    Returns
    -------
    dict
        The artists by role: ``"leader"``, ``"follower"`` (see :func:`draw_robot`),
        ``"offset_point"``, ``"separation"``, ``"offset"``, ``"bearing"``, ``"theta_m"``,
        ``"theta_n"``, ``"labels"`` and, when asked for, ``"desired"``; and the measured
        ``"a"`` and ``"phi"`` (from :func:`formation.kinematics.separation_bearing`).

    Notes
    -----
    Every position drawn is computed by :mod:`formation.kinematics`: the offset point by
    :func:`~formation.kinematics.offset_point`, ``(a, phi)`` by
    :func:`~formation.kinematics.separation_bearing` and the desired pose by
    :func:`~formation.kinematics.desired_follower_pose`. The bearing ``phi`` is drawn from the
    leader's heading to the leader-to-offset-point line, the headings from the world's +x.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> drawn = plot_formation_geometry([300.0, 250.0, 0.0], [200.0, 250.0, 0.0], b=20.0)
    >>> round(float(drawn["a"]), 2), round(float(drawn["phi"]), 3)
    (80.0, 3.142)
    >>> plt.close("all")
    """
    ax = axes_or_new(ax, (6, 5))
    leader = np.asarray(leader_pose, dtype=float)
    follower = np.asarray(follower_pose, dtype=float)
    a, phi = kinematics.separation_bearing(leader, follower, b=b)
    point = kinematics.offset_point(follower, b=b)
    drawn = {"a": a, "phi": phi}
    drawn["leader"] = draw_robot(leader, ax=ax, color="C0", label="leader $R_m$")
    drawn["follower"] = draw_robot(follower, ax=ax, color="C1", label="follower $R_n$")
    if a_d is not None and phi_d is not None:
        desired = kinematics.desired_follower_pose(leader, a_d=a_d, phi_d=phi_d, b=b)
        ring = Circle(
            desired[:2], ROBOT_RADIUS_PX, fill=False, ls="--", color="C2", label="desired $Q_n^d$"
        )
        target = kinematics.offset_point(desired, b=b)
        drawn["desired"] = {
            "body": ax.add_patch(ring),
            "offset": ax.plot(*np.stack([desired[:2], target], axis=1), color="C2", ls="--")[0],
            "point": ax.plot(*target, "o", mfc="none", color="C2", ms=6)[0],
        }
    (drawn["offset_point"],) = ax.plot(*point, "o", color="C3", ms=5, label="offset point $P_n$")
    (drawn["separation"],) = ax.plot(*np.stack([leader[:2], point], axis=1), color="C3", lw=1.5)
    (drawn["offset"],) = ax.plot(*np.stack([follower[:2], point], axis=1), color="k", lw=1.5)
    # Reference lines: the leader's heading (for phi) and the world's +x (for the thetas).
    reach = max(float(a), 3 * ROBOT_RADIUS_PX)
    heading = leader[:2] + reach * np.array([np.cos(leader[2]), np.sin(leader[2])])
    ax.plot(*np.stack([leader[:2], heading], axis=1), color="C0", lw=0.8, ls=":")
    for pose in (leader, follower):
        ax.plot(
            [pose[0], pose[0] + 2.2 * ROBOT_RADIUS_PX], [pose[1]] * 2, color="0.5", lw=0.8, ls=":"
        )
    drawn["bearing"] = _angle_arc(
        ax,
        leader[:2],
        0.45 * reach,
        leader[2],
        float(phi),
        color="C3",
        label=r"$\phi$",
        label_radius=0.55 * reach,
    )
    r = 1.5 * ROBOT_RADIUS_PX
    for key, pose, color in [("theta_m", leader, "C0"), ("theta_n", follower, "C1")]:
        label = rf"$\theta_{key[-1]}$"
        drawn[key] = _angle_arc(
            ax, pose[:2], r, 0.0, float(pose[2]), color=color, label=label, label_radius=1.35 * r
        )
    # Labels beside the middles of the a and b segments, on their left-hand sides.
    along_a = np.asarray(point - leader[:2]) / max(float(a), 1e-9)
    normal_a = np.array([-along_a[1], along_a[0]])
    normal_b = np.array([-np.sin(follower[2]), np.cos(follower[2])])
    middle_a = 0.5 * (leader[:2] + point) + 10 * normal_a
    middle_b = 0.5 * (follower[:2] + point) + 10 * normal_b
    drawn["labels"] = [
        ax.text(*middle_a, "$a$", color="C3", fontsize=12, ha="center", va="center"),
        ax.text(*middle_b, "$b$", color="k", fontsize=12, ha="center", va="center"),
    ]
    ax.set_xlabel("x (px)")
    ax.set_ylabel("y (px)")
    ax.set_aspect("equal")
    ax.margins(0.15)
    ax.autoscale_view()
    ax.legend(loc="best", fontsize=10)
    return drawn


def plot_paths(leader_path, follower_path, *, ax=None, every=None):
    """Draw the paths of a leader and a follower, with the robots at a few instants.

    Parameters
    ----------
    leader_path, follower_path : (n_steps, 3) array_like
        Poses over time, time first, in px, px, rad.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure when omitted.
    every : int, optional
        Draw the robots every ``every`` samples (and at the last one), a dashed link joining
        the two at each such instant; default a fifth of the path.

    Returns
    -------
    dict
        ``"leader"`` and ``"follower"``: the path lines; ``"robots"``: the
        :func:`draw_robot` results; ``"links"``: the lines joining simultaneous robots.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> t = np.linspace(0.0, 1.0, 11)
    >>> path = np.stack([10 * t, 0 * t, 0 * t], axis=-1)
    >>> drawn = plot_paths(path, path - [30.0, 0.0, 0.0])
    >>> len(drawn["robots"])
    12
    >>> plt.close("all")
    """
    ax = axes_or_new(ax, (6, 5))
    leader = np.asarray(leader_path, dtype=float)
    follower = np.asarray(follower_path, dtype=float)
    every = every or max(1, len(leader) // 5)
    (leader_line,) = ax.plot(leader[:, 0], leader[:, 1], color="C0", lw=1.2, label="leader")
    (follower_line,) = ax.plot(
        follower[:, 0], follower[:, 1], color="C1", lw=1.2, label="follower"
    )
    instants = sorted({*range(0, len(leader), every), len(leader) - 1})
    robots, links = [], []
    for k in instants:
        robots.append(draw_robot(leader[k], ax=ax, color="C0"))
        robots.append(draw_robot(follower[k], ax=ax, color="C1"))
        pair = np.stack([leader[k, :2], follower[k, :2]], axis=1)
        links.append(ax.plot(*pair, color="0.4", lw=0.8, ls="--")[0])
    ax.set_xlabel("x (px)")
    ax.set_ylabel("y (px)")
    ax.set_aspect("equal")
    ax.legend(loc="best", fontsize=10)
    return {"leader": leader_line, "follower": follower_line, "robots": robots, "links": links}
