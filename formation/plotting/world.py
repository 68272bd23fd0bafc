"""Draw worlds, robots, sensor rays and trajectories.

Every function takes ``ax=None`` (a new figure when omitted) and returns what it drew. The
axes use the package's frame: x to the right, y up, equal aspect, pixels.
"""

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon, Rectangle, Wedge

from formation import constants
from formation.plotting.style import axes_or_new
from formation.sensors import SensorModel, read_ranges, sensor_directions

__all__ = [
    "draw_grid",
    "draw_robots",
    "draw_sensor_rays",
    "draw_trajectories",
    "draw_world",
    "world_figure",
]


def draw_world(world, ax=None, *, show_target=True, show_start=True, title=None):
    """Draw a segment world: boundary, walls, obstacles, start and target.

    Parameters
    ----------
    world : formation.world.World
        The world.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure when omitted.
    show_target, show_start : bool
        Draw the target disc and the leader's start pose.
    title : str, optional
        Axes title; the world's name when omitted.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on.

    Examples
    --------
    >>> from formation.world import load_world
    >>> ax = draw_world(load_world("open"))
    >>> ax.get_title()
    'open'
    """
    ax = axes_or_new(ax)
    ax.add_patch(
        Rectangle((0, 0), world.width, world.height, fill=False, lw=2.0, ec="k", zorder=3)
    )
    for poly in world.polygons:
        ax.add_patch(Polygon(poly, closed=True, fc="0.55", ec="k", lw=0.8, zorder=2))
    for x, y, r in world.circles:
        ax.add_patch(Circle((x, y), r, fc="0.55", ec="k", lw=0.8, zorder=2))
    if world.walls:
        ax.add_collection(LineCollection(list(world.walls), colors="k", lw=2.0, zorder=3))
    if show_target:
        tx, ty = world.target
        ax.add_patch(
            Circle((tx, ty), world.target_radius, fc="tab:green", alpha=0.35, ec="tab:green")
        )
        ax.plot([tx], [ty], marker="x", color="tab:green", zorder=4)
    if show_start:
        x, y, th = world.start
        ax.annotate(
            "", xy=(x + 25 * np.cos(th), y + 25 * np.sin(th)), xytext=(x, y),
            arrowprops={"arrowstyle": "->", "color": "tab:blue"}, zorder=5,
        )  # fmt: skip
    ax.set_xlim(-5, world.width + 5)
    ax.set_ylim(-5, world.height + 5)
    ax.set_aspect("equal")
    ax.set_title(world.name if title is None else title)
    return ax


def draw_robots(poses, ax=None, *, radius=constants.ROBOT_RADIUS_PX, colors=None, labels=None):
    """Draw robots as discs with a heading tick.

    Parameters
    ----------
    poses : (N, 3) array_like
        Poses ``(x, y, theta)`` in px, px, rad.
    ax : matplotlib.axes.Axes, optional
        Where to draw.
    radius : float
        Disc radius in px.
    colors : sequence of colours, optional
        One per robot; leader blue, followers orange by default.
    labels : sequence of str, optional
        Legend labels, one per robot.

    Returns
    -------
    list of matplotlib.patches.Circle
        The discs drawn.

    Examples
    --------
    >>> len(draw_robots([[100.0, 300.0, 0.0], [30.0, 300.0, 0.0]]))
    2
    """
    ax = axes_or_new(ax)
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    discs = []
    for i, (x, y, th) in enumerate(poses):
        c = colors[i] if colors is not None else ("tab:blue" if i == 0 else "tab:orange")
        disc = Circle((x, y), radius, fc=c, alpha=0.6, ec=c, zorder=6)
        if labels is not None:
            disc.set_label(labels[i])
        ax.add_patch(disc)
        ax.plot([x, x + radius * np.cos(th)], [y, y + radius * np.sin(th)], color="k", lw=1.2,
                zorder=7)  # fmt: skip
        discs.append(disc)
    return discs


def draw_sensor_rays(world, poses, ax=None, *, sensor=None, radius=constants.ROBOT_RADIUS_PX):
    """Draw each robot's range sensors: beam axes from the rim to the reading, and the beams.

    Parameters
    ----------
    world : formation.world.World
        The world the rays are cast in (robots in ``poses`` see each other).
    poses : (N, 3) array_like
        Robot poses.
    ax : matplotlib.axes.Axes, optional
        Where to draw.
    sensor : formation.sensors.SensorModel, optional
        The sensor layout; the paper's when omitted. A beam of non-zero width is drawn as a
        shaded sector out to its reading.
    radius : float
        Robot radius in px (the rays start on the rim).

    Returns
    -------
    ndarray, shape (N, 3)
        The noise-free readings drawn (left, front, right), px.

    Examples
    --------
    >>> from formation.world import load_world
    >>> w = load_world("open")
    >>> draw_sensor_rays(w, [w.start]).round(1).tolist()
    [[194.6, 300.0, 300.0]]
    """
    ax = axes_or_new(ax)
    sensor = SensorModel() if sensor is None else sensor
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    readings = read_ranges(world, poses, sensor=sensor, radius=radius)
    d = sensor_directions(poses, sensor=sensor)  # (N, 3, 2)
    start = poses[:, None, :2] + radius * d
    end = start + readings[..., None] * d
    hit = readings < sensor.max_range
    if sensor.beam_width > 0:
        half = np.degrees(sensor.beam_width) / 2
        for pose, reach, ok in zip(poses, readings, hit, strict=True):
            for a, r, h in zip(sensor.angles, reach, ok, strict=True):
                axis = np.degrees(pose[2] + a)
                ax.add_patch(Wedge(pose[:2], radius + r, axis - half, axis + half, width=r,
                                   color="tab:red" if h else "0.6", alpha=0.12, lw=0,
                                   zorder=4))  # fmt: skip
    lines = np.stack([start, end], axis=-2).reshape(-1, 2, 2)
    colors = np.where(hit.reshape(-1), "tab:red", "0.6")
    ax.add_collection(LineCollection(lines, colors=colors, lw=1.0, zorder=5))
    ends = end[hit]
    ax.plot(ends[:, 0], ends[:, 1], ".", color="tab:red", ms=4, zorder=5)
    return readings


def draw_trajectories(poses, ax=None, *, colors=None, labels=None, every=None):
    """Draw robot trajectories.

    Parameters
    ----------
    poses : (T, N, 3) array_like
        Time-first poses of N robots (one run of a simulation result).
    ax : matplotlib.axes.Axes, optional
        Where to draw.
    colors, labels : sequence, optional
        One per robot.
    every : int, optional
        Also draw the robots' discs every this many samples.

    Returns
    -------
    list of matplotlib.lines.Line2D
        One line per robot.

    Examples
    --------
    >>> p = np.zeros((5, 2, 3)); p[:, 0, 0] = np.arange(5)
    >>> len(draw_trajectories(p))
    2
    """
    ax = axes_or_new(ax)
    poses = np.asarray(poses, dtype=float)
    lines = []
    for i in range(poses.shape[1]):
        c = colors[i] if colors is not None else ("tab:blue" if i == 0 else "tab:orange")
        lab = labels[i] if labels is not None else None
        (line,) = ax.plot(poses[:, i, 0], poses[:, i, 1], color=c, lw=1.2, label=lab, zorder=4)
        lines.append(line)
        if every:
            for x, y, _ in poses[::every, i]:
                ax.add_patch(
                    Circle((x, y), constants.ROBOT_RADIUS_PX, fill=False, ec=c, lw=0.5, alpha=0.5)
                )
    return lines


def draw_grid(grid, ax=None, *, title=None):
    """Draw an occupancy grid (occupied cells dark), in the world frame.

    Parameters
    ----------
    grid : formation.world.GridWorld
        The grid.
    ax : matplotlib.axes.Axes, optional
        Where to draw.
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.image.AxesImage
        The image drawn.

    Examples
    --------
    >>> from formation.world import GridWorld
    >>> im = draw_grid(GridWorld(np.eye(5, dtype=bool)))
    >>> im.get_array().shape
    (5, 5)
    """
    ax = axes_or_new(ax)
    w, h = grid.size
    im = ax.imshow(
        grid.occupied, origin="lower", extent=(0, w, 0, h), cmap="Greys", vmin=0, vmax=1.4,
        interpolation="nearest",
    )  # fmt: skip
    ax.set_aspect("equal")
    if title is not None:
        ax.set_title(title)
    return im


def world_figure(world, *, poses=None, dpi=100):
    """Return a figure of a world with its robots at their start and their sensors' readings.

    Parameters
    ----------
    world : formation.world.World
        The world (:func:`draw_world`).
    poses : (N, 3) array_like, optional
        The robots to draw (:func:`draw_robots`, with :func:`draw_sensor_rays`): the leader
        first. None draws the world alone.
    dpi : float
        The figure's resolution, dots per inch (it is 5.5 inches wide).

    Returns
    -------
    matplotlib.figure.Figure
        One axes, titled with the world's name, size and obstacles. Made outside pyplot
        (nothing to close), for ``savefig``.

    Examples
    --------
    >>> from formation.world import load_world
    >>> world_figure(load_world("six-obstacles")).axes[0].get_title()
    'six-obstacles: 500 x 450 px, 6 obstacles'
    """
    fig = Figure(figsize=(5.5, 5.5 * world.height / world.width + 0.5), dpi=dpi,
                 layout="constrained")  # fmt: skip
    ax = fig.add_subplot()
    n = len(world.polygons) + len(world.circles)
    walls = f", {len(world.walls)} walls" if world.walls else ""
    title = f"{world.name}: {world.width:g} x {world.height:g} px, {n} obstacles{walls}"
    draw_world(world, ax=ax, title=title)
    if poses is not None:
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        draw_sensor_rays(world, poses, ax=ax)
        draw_robots(poses, ax=ax)
    return fig
