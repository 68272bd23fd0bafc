"""Animated trajectories of a finished run, for pages that embed them as HTML and JavaScript.

:func:`animate_run` returns a :class:`matplotlib.animation.FuncAnimation`; its
``to_jshtml()`` is a self-contained page fragment (frames inline as PNG, no network), which a
notebook shows with ``IPython.display.HTML``. Keep the frames few and the resolution low: each
frame is an image in the page.
"""

import math
import re
import tempfile
from pathlib import Path

import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from formation.plotting.style import ROBOT_COLOURS
from formation.plotting.world import draw_world
from formation.sensors import sensor_directions

__all__ = ["animate_run", "animation_gif", "animation_html", "frame_samples"]

#: Text for matplotlib's player buttons, which otherwise draw Font Awesome icons from a CDN.
_BUTTON_TEXT = {
    "fa-minus": "&minus;", "fa-fast-backward": "|&#x25C0;&#x25C0;",
    "fa-step-backward": "|&#x25C0;", "fa-play fa-flip-horizontal": "&#x25C0;",
    "fa-pause": "||", "fa-play": "&#x25B6;", "fa-step-forward": "&#x25B6;|",
    "fa-fast-forward": "&#x25B6;&#x25B6;|", "fa-plus": "+",
}  # fmt: skip


def frame_samples(n_samples, frames):
    """Return the sample indices of an animation's frames: evenly spread, first and last kept.

    Parameters
    ----------
    n_samples : int
        Samples in the run (its ``steps + 1``), >= 1.
    frames : int
        Frames wanted, >= 1; fewer when the run has fewer samples.

    Returns
    -------
    ndarray of int
        Increasing, distinct sample indices from 0 to ``n_samples - 1``.

    Raises
    ------
    ValueError
        If either count is not a positive integer.

    Examples
    --------
    >>> frame_samples(11, 3).tolist(), frame_samples(3, 10).tolist()
    ([0, 5, 10], [0, 1, 2])
    """
    for name, value in (("n_samples", n_samples), ("frames", frames)):
        if not (isinstance(value, int | np.integer) and value >= 1):
            raise ValueError(f"`{name}` must be a positive integer, got {value!r}")
    if frames == 1:
        return np.zeros(1, dtype=int)
    return np.unique(np.rint(np.linspace(0, n_samples - 1, min(frames, n_samples))).astype(int))


def animate_run(scenario, run=0, *, frames=40, ax=None, interval_ms=100, dpi=50, title=None,
                beams=False, width=5.0):  # fmt: skip
    """Animate one run: robots, their trails, and who follows whom, frame by frame.

    Each frame shows every robot as its disc with a heading tick (the current leader with a
    thick black rim, a failed robot grey, a crashed robot with a red rim), its path so far,
    and a dashed line from every follower to the robot it follows *at that time*, so a
    take-over shows as links that move. With ``beams``, each sensor's axis too, from the rim
    out to the reading the robot had at that time (red where it saw something, grey at the
    maximum range or dropped).

    Parameters
    ----------
    scenario : formation.studies.scenario.Scenario
        A finished scenario, run with ``record=True``.
    run : int
        Which run of the batch.
    frames : int
        Number of frames, >= 1, spread evenly over the run (first and last samples included).
    ax : matplotlib.axes.Axes, optional
        Where to draw; by default a new figure outside pyplot (nothing is shown twice in a
        notebook), about 5 inches wide.
    interval_ms : float
        Delay between frames when played, ms (> 0).
    dpi : float
        Resolution of the frames that ``to_jshtml`` embeds, dots per inch (> 0).
    title : str, optional
        Title prefix; the controller kinds by default. The time is appended.
    beams : bool
        Draw the range sensors' readings (``ranges`` of :class:`~formation.sim.result.SimResult`).
    width : float
        Width of the new figure, inches (> 0), when ``ax`` is None; the world fills it, with
        room for the title above. A frame is ``width * dpi`` pixels wide: 6.5 inches at dpi
        100 fill the book's column.

    Returns
    -------
    matplotlib.animation.FuncAnimation
        The animation; ``.to_jshtml()`` gives the HTML. Its frames are the sample indices
        ``animation.samples``, its figure ``animation.figure``.

    Raises
    ------
    ValueError
        If the scenario holds no trajectories, ``run`` is out of range, or a count or rate
        is not positive.

    Examples
    --------
    >>> from formation.studies.scenario import run_scenario
    >>> from formation.sim import SimConfig
    >>> sc = run_scenario("open", leader="it2", follower="it2", config=SimConfig(t_max=2.0))
    >>> anim = animate_run(sc, frames=5, dpi=20)
    >>> anim.samples.tolist(), anim.to_jshtml().count("data:image/png")
    ([0, 5, 10, 15, 20], 5)
    """
    res = scenario.result
    if res.poses.size == 0:
        raise ValueError("`scenario` was run with record=False: it holds no trajectories")
    if not (isinstance(run, int | np.integer) and 0 <= run < len(res.steps)):
        raise ValueError(f"`run` must be in [0, {len(res.steps) - 1}], got {run!r}")
    for name, value in (("interval_ms", interval_ms), ("dpi", dpi), ("width", width)):
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise ValueError(f"`{name}` must be finite and positive, got {value!r}")
    n = int(res.steps[run]) + 1
    samples = frame_samples(n, frames)
    poses = res.poses[:n, run]
    k_robots = poses.shape[1]
    radius = res.config.robot_radius
    colours = [ROBOT_COLOURS[i % len(ROBOT_COLOURS)] for i in range(k_robots)]
    failed_at = np.full(k_robots, np.inf)
    ev = res.events[(res.events["run"] == run) & (res.events["kind"] == "leader-failure")]
    for row in ev.itertuples():
        failed_at[row.robot] = min(failed_at[row.robot], row.t)

    if ax is None:
        world = scenario.world
        height = width * world.height / world.width + 0.4
        fig = Figure(figsize=(width, height), dpi=dpi)
        ax = fig.add_axes((0.01, 0.01, 0.98, 1 - 0.42 / height))
    fig = ax.figure
    fig.set_dpi(dpi)
    draw_world(scenario.world, ax=ax, title="")
    ax.set_xticks([])
    ax.set_yticks([])
    prefix = f"{scenario.leader} / {scenario.follower}" if title is None else title
    trails = [ax.plot([], [], "-", color=c, lw=1.0, alpha=0.7)[0] for c in colours]
    links = [ax.plot([], [], "--", color="k", lw=0.8)[0] for _ in range(k_robots)]
    discs = [ax.add_patch(Circle((0, 0), radius, fc=c, ec="k", alpha=0.85, zorder=5))
             for c in colours]  # fmt: skip
    ticks = [ax.plot([], [], "-", color="k", lw=1.2, zorder=6)[0] for _ in range(k_robots)]
    label = ax.set_title(prefix)
    sensor = res.config.sensor
    rays = ax.add_collection(LineCollection([], lw=1.0, zorder=4, visible=beams))

    def draw_beams(k):
        pose = poses[k]
        d = sensor_directions(pose, sensor=sensor)  # (N, 3, 2)
        reach = res.ranges[k, run]
        seen = (reach < sensor.max_range) & res.valid[k, run].astype(bool)
        start = pose[:, None, :2] + radius * d
        shown = np.repeat(res.present[k, run], reach.shape[-1])
        segments = np.stack([start, start + reach[..., None] * d], axis=-2).reshape(-1, 2, 2)
        rays.set_segments(segments[shown])
        rays.set_color(np.where(seen.reshape(-1), "tab:red", "0.55")[shown])

    def draw(k):
        t = k * res.dt
        lidx, roles = res.leader_index[k, run], res.roles[k, run]
        present, crashed = res.present[k, run], res.crashed[k, run]
        for i in range(k_robots):
            x, y, th = poses[k, i]
            trails[i].set_data(poses[: k + 1, i, 0], poses[: k + 1, i, 1])
            discs[i].center = (x, y)
            discs[i].set_visible(bool(present[i]))
            discs[i].set_facecolor("0.6" if t >= failed_at[i] - 1e-9 else colours[i])
            discs[i].set_edgecolor("tab:red" if crashed[i] else "k")
            discs[i].set_linewidth(2.5 if roles[i] == 0 else 0.8)
            ticks[i].set_data([x, x + radius * math.cos(th)], [y, y + radius * math.sin(th)])
            ticks[i].set_visible(bool(present[i]))
            m = int(lidx[i])
            show = m >= 0 and present[i] and present[m]
            links[i].set_data(([x, poses[k, m, 0]], [y, poses[k, m, 1]]) if show else ([], []))
        if beams:
            draw_beams(k)
        label.set_text(f"{prefix}, t = {t:.1f} s")
        return [*trails, *links, *discs, *ticks, rays, label]

    anim = FuncAnimation(fig, draw, frames=samples.tolist(), interval=interval_ms, blit=False,
                         repeat=False)  # fmt: skip
    anim.samples = samples
    anim.figure = fig
    return anim


def animation_gif(animation, *, fps=10):
    """Return an animation as the bytes of an animated GIF (Pillow), which any viewer plays.

    Parameters
    ----------
    animation : matplotlib.animation.Animation
        E.g. from :func:`animate_run`; its figure's dpi sets the frames' size.
    fps : float
        Frames per second when played, > 0.

    Returns
    -------
    bytes
        The GIF file, looping.

    Raises
    ------
    ValueError
        If ``fps`` is not finite and positive.

    Examples
    --------
    >>> from formation.studies.scenario import run_scenario
    >>> from formation.sim import SimConfig
    >>> sc = run_scenario("open", leader="it2", follower="it2", config=SimConfig(t_max=0.5))
    >>> animation_gif(animate_run(sc, frames=3, dpi=20))[:6]
    b'GIF89a'
    """
    if not (isinstance(fps, int | float) and math.isfinite(fps) and fps > 0):
        raise ValueError(f"`fps` must be finite and positive, got {fps!r}")
    with tempfile.TemporaryDirectory() as folder:  # Pillow's writer needs a file name
        path = Path(folder) / "animation.gif"
        animation.save(path, writer=PillowWriter(fps=fps))
        return path.read_bytes()


def animation_html(animation):
    """Return an animation as a self-contained HTML fragment: inline frames, no network.

    Parameters
    ----------
    animation : matplotlib.animation.Animation
        E.g. from :func:`animate_run`.

    Returns
    -------
    str
        ``animation.to_jshtml()`` without its one network reference, the Font Awesome style
        sheet matplotlib's player loads from a CDN for its button icons; the buttons show
        text symbols instead.

    Examples
    --------
    >>> from formation.studies.scenario import run_scenario
    >>> from formation.sim import SimConfig
    >>> sc = run_scenario("open", leader="it2", follower="it2", config=SimConfig(t_max=0.5))
    >>> html = animation_html(animate_run(sc, frames=3, dpi=20))
    >>> html.count("data:image/png;base64"), "https:" in html
    (3, False)
    """
    html = animation.to_jshtml()
    html = re.sub(r'<link rel="stylesheet"\s+href="https?://[^"]*font-awesome[^"]*">', "", html)

    def text(match):
        return _BUTTON_TEXT.get(match.group(1).removeprefix("fa ").strip(), "?")

    return re.sub(r'<i class="(fa [^"]*)"></i>', text, html)
