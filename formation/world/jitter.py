"""Perturbed copies of worlds and of start poses (the robustness study's randomness).

:func:`jitter_world` moves a world's obstacles (and optionally its start) at random and keeps
only draws that still pass the file checks; :func:`jittered_worlds` draws several copies from
one seed; :func:`start_jitter` draws a start pose per run (errata B-1).

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
"""

import math
from dataclasses import replace

import numpy as np

from formation.kinematics import wrap_angle
from formation.world.files import WorldChecker, check_placements, load_world
from formation.world.model import World

__all__ = ["HEADING_JITTER_RAD", "START_JITTER_PX", "jitter_world", "jittered_worlds",
           "start_jitter"]  # fmt: skip


def jitter_world(world: World, rng: np.random.Generator, *, obstacle_px=10.0, start_px=0.0,
                 heading_rad=0.0, tries=100):  # fmt: skip
    """Return a copy of a world with its obstacles (and optionally its start) moved at random.

    Parameters
    ----------
    world : World
        The world to perturb.
    rng : numpy.random.Generator
        The only source of randomness.
    obstacle_px : float
        Each circle and polygon moves by a vector uniform in ``[-obstacle_px, obstacle_px]^2``.
        Walls and the target stay.
    start_px : float
        The leader's start moves by a vector uniform in ``[-start_px, start_px]^2`` (the
        follower's start follows, from the ``[formation]`` table).
    heading_rad : float
        The start heading turns by an angle uniform in ``[-heading_rad, heading_rad]``.
    tries : int
        Draws to attempt before giving up; a draw is kept only if the world still validates.

    Returns
    -------
    World
        The perturbed world, named ``"<name>~jitter"``.

    Raises
    ------
    ValueError
        If a jitter size is negative or no valid draw was found in ``tries`` attempts.

    Examples
    --------
    >>> w = jitter_world(load_world("four-obstacles"), np.random.default_rng(0))
    >>> w.name
    'four-obstacles~jitter'
    """
    for name, value in (("obstacle_px", obstacle_px), ("start_px", start_px),
                        ("heading_rad", heading_rad)):  # fmt: skip
        if not (math.isfinite(value) and value >= 0):
            raise ValueError(f"`{name}` must be finite and non-negative, got {value}")
    ck = WorldChecker(f"{world.source} (jittered)")
    for _ in range(int(tries)):
        shifts = rng.uniform(-obstacle_px, obstacle_px, size=(len(world.circles), 2))
        circles = world.circles.copy()
        circles[:, :2] += shifts
        polygons = tuple(
            p + rng.uniform(-obstacle_px, obstacle_px, size=2) for p in world.polygons
        )
        start = world.start + np.concatenate(
            [rng.uniform(-start_px, start_px, size=2), rng.uniform(-heading_rad, heading_rad, 1)]
        )
        start[2] = wrap_angle(start[2])
        candidate = replace(world, name=f"{world.name}~jitter", circles=circles,
                            polygons=polygons, start=start)  # fmt: skip
        if not (0 <= start[0] <= world.width and 0 <= start[1] <= world.height):
            continue
        try:
            check_placements(candidate, ck)
        except ValueError:
            continue
        return candidate
    raise ValueError(f"`tries`: no valid jitter of {world.name!r} found in {tries} draws")


#: Default start-heading jitter of :func:`jittered_worlds` and :func:`start_jitter`: 5 degrees,
#: in rad.
HEADING_JITTER_RAD = math.radians(5.0)

#: Default start-position jitter of :func:`start_jitter`, px along each axis.
START_JITTER_PX = 5.0


def jittered_worlds(env, *, n_worlds, seed, obstacle_px=10.0, start_px=5.0,
                    heading_rad=HEADING_JITTER_RAD) -> tuple:  # fmt: skip
    """Return ``n_worlds`` randomly perturbed copies of one world (errata B-1).

    Parameters
    ----------
    env : str or World
        A world name (:func:`formation.world.world_names`) or a World.
    n_worlds : int
        How many copies, >= 1.
    seed : int or sequence of int
        Seed of the :class:`numpy.random.Generator` that draws every copy.
    obstacle_px, start_px, heading_rad : float
        The jitter sizes of :func:`formation.world.jitter_world`: obstacles and the start move
        by up to this many px along each axis, the start heading turns by up to
        ``heading_rad``.

    Returns
    -------
    tuple of World
        The copies, in the order drawn.

    Raises
    ------
    ValueError
        If ``n_worlds`` is not a positive integer (or a jitter size is negative).

    Examples
    --------
    >>> ws = jittered_worlds("open", n_worlds=2, seed=0)
    >>> [w.name for w in ws], bool(np.all(ws[0].start == ws[1].start))
    (['open~jitter', 'open~jitter'], False)
    """
    if not (isinstance(n_worlds, int) and not isinstance(n_worlds, bool) and n_worlds >= 1):
        raise ValueError(f"`n_worlds` must be a positive integer, got {n_worlds!r}")
    world = env if isinstance(env, World) else load_world(env)
    rng = np.random.default_rng(seed)
    return tuple(jitter_world(world, rng, obstacle_px=obstacle_px, start_px=start_px,
                              heading_rad=heading_rad) for _ in range(n_worlds))  # fmt: skip


def start_jitter(world, runs, *, seed, start_px=START_JITTER_PX,
                 heading_rad=HEADING_JITTER_RAD) -> np.ndarray:  # fmt: skip
    """Draw a randomised leader start pose for each of ``runs`` runs (errata B-1).

    Parameters
    ----------
    world : World
        The world whose ``start`` is perturbed.
    runs : int
        How many poses, >= 1.
    seed : int or sequence of int
        Seed of the :class:`numpy.random.Generator` that draws them.
    start_px, heading_rad : float
        The start moves by a vector uniform in ``[-start_px, start_px]^2`` and its heading
        turns by an angle uniform in ``[-heading_rad, heading_rad]``.

    Returns
    -------
    ndarray, shape (runs, 3)
        Leader start poses ``(x, y, theta)``, theta wrapped to ``[-pi, pi)``.

    Raises
    ------
    ValueError
        If ``runs`` is not a positive integer or a jitter size is negative or not finite.

    Examples
    --------
    >>> w = load_world("open")
    >>> p = start_jitter(w, 3, seed=0)
    >>> p.shape, bool(np.all(np.abs(p[:, :2] - w.start[:2]) <= START_JITTER_PX))
    ((3, 3), True)
    """
    if not (isinstance(runs, int) and not isinstance(runs, bool) and runs >= 1):
        raise ValueError(f"`runs` must be a positive integer, got {runs!r}")
    for name, value in (("start_px", start_px), ("heading_rad", heading_rad)):
        if not (math.isfinite(value) and value >= 0):
            raise ValueError(f"`{name}` must be finite and non-negative, got {value!r}")
    rng = np.random.default_rng(seed)
    offset = np.column_stack([rng.uniform(-start_px, start_px, size=(runs, 2)),
                              rng.uniform(-heading_rad, heading_rad, size=runs)])  # fmt: skip
    poses = world.start + offset
    poses[:, 2] = wrap_angle(poses[:, 2])
    return poses
