"""Formation shapes for one leader and N followers: line, column, V and wedge.

The paper flies one leader and one follower; its Section 2 geometry (Eqs 5-16 of [1]_) holds
for any follower that keeps a desired distance ``a_d`` and bearing ``phi_d`` of its offset
point from *its own* leader. A shape is therefore two things: where each robot's centre
should be, in the formation leader's frame, when the formation drives straight and steady,
and who follows whom (a chain or a tree, every robot following one of lower index). From
those, :func:`formation_shape` derives each follower's ``(a_d, phi_d)`` to its leader and
returns a :class:`formation.sim.Formation`.

The layouts, with ``s`` the spacing (centre to centre, px) and the formation frame ``x``
ahead of the leader, ``y`` to its left (errata M1):

- ``"column"``: robot ``k`` at ``(-k s, 0)``, following robot ``k - 1`` (one chain);
- ``"line"`` (abreast): odd robots to the left, even to the right, the ``j``-th on each side
  at ``(0, +-j s)``, each following the previous robot on its side (two chains);
- ``"v"``: two arms trailing back from the leader at :data:`V_HALF_ANGLE_RAD` from its
  heading, the ``j``-th robot of an arm at ``j s`` from the leader, each following the
  previous robot on its arm (two chains);
- ``"wedge"``: a filled triangle, rows behind the leader on a triangular lattice of side
  ``s`` (row ``r`` at ``x = -r s sqrt(3)/2`` with up to ``r + 1`` robots ``s`` apart), rows
  filled from the centre line outwards (left before right), each robot following the
  nearest robot of the row ahead, towards the centre line (a tree).

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
"""

import math
from dataclasses import replace

import numpy as np
import pandas as pd

from formation import constants, numerics
from formation._data import data_path
from formation.controllers import make_controllers
from formation.sim import Formation, SimConfig, simulate
from formation.world import World, load_world

__all__ = [
    "FIELD_WORLDS",
    "SHAPES",
    "V_HALF_ANGLE_RAD",
    "field_world",
    "formation_shape",
    "link_changes",
    "run_shapes",
    "shape_layout",
]

#: The shapes :func:`formation_shape` knows.
SHAPES = ("line", "column", "v", "wedge")

#: Worlds large enough for nine robots (``data/many/``; errata M3).
FIELD_WORLDS = ("field-open", "field-obstacles")

#: Angle between each arm of the V and the line straight behind the leader, rad (45 deg).
V_HALF_ANGLE_RAD = math.pi / 4


def _check(shape, n_followers, spacing):
    if shape not in SHAPES:
        raise ValueError(f"`shape` must be one of {', '.join(SHAPES)}, got {shape!r}")
    if not (isinstance(n_followers, int | np.integer) and not isinstance(n_followers, bool)
            and n_followers >= 0):  # fmt: skip
        raise ValueError(f"`n_followers` must be a non-negative integer, got {n_followers!r}")
    if not (isinstance(spacing, int | float) and math.isfinite(spacing)
            and spacing > constants.ROBOT_DIAMETER_PX):  # fmt: skip
        raise ValueError(
            f"`spacing` must be finite and larger than the robot diameter "
            f"({constants.ROBOT_DIAMETER_PX} px), got {spacing!r}"
        )


def _wedge(n_followers, s):
    """Slots of the filled triangle, row by row, centre line outwards (left first)."""
    xy, parent, row_of = [(0.0, 0.0)], [-1], {(0, 0.0): 0}
    r = 0
    while len(xy) < n_followers + 1:
        r += 1
        ys = [(r / 2 - j) for j in range(r + 1)]  # in units of s, left positive
        ys.sort(key=lambda y: (abs(y), -y))
        for y in ys:
            if len(xy) == n_followers + 1:
                break
            # The row ahead has slots at y +- 1/2: take the one towards the centre line.
            up = y - 0.5 if y > 0 else y + 0.5
            row_of[(r, y)] = len(xy)
            parent.append(row_of[(r - 1, up)])
            xy.append((-r * s * math.sqrt(3) / 2, y * s))
    return xy, parent


def shape_layout(shape, n_followers, *, spacing):
    """Return the desired centres of a shape, in the leader's frame, and who follows whom.

    Parameters
    ----------
    shape : {"line", "column", "v", "wedge"}
        The shape (see the module's description).
    n_followers : int
        Followers, >= 0.
    spacing : float
        Distance between neighbouring robots' centres, px; larger than the robot diameter
        (35 px).

    Returns
    -------
    offsets : ndarray, shape (N + 1, 2)
        Desired centre of every robot, px, in the formation leader's frame (``x`` ahead,
        ``y`` to its left); row 0 is the leader, at the origin.
    leader_index : tuple of int
        For every robot, the robot it follows (-1 for the leader), always of lower index.

    Raises
    ------
    ValueError
        On an unknown shape, a negative or non-integer ``n_followers`` or a spacing at most
        one robot diameter.

    Notes
    -----
    Neighbours are ``spacing`` apart; the V's two arms start ``2 s sin(pi/4) = 1.41 s``
    apart, so no two spots of any shape are closer than ``spacing``.

    Examples
    --------
    >>> xy, parents = shape_layout("v", 4, spacing=70.0)
    >>> xy.round(1).tolist(), parents
    ([[0.0, 0.0], [-49.5, 49.5], [-49.5, -49.5], [-99.0, 99.0], [-99.0, -99.0]], (-1, 0, 0, 1, 2))
    """
    _check(shape, n_followers, spacing)
    s = float(spacing)
    if shape == "wedge":
        xy, parent = _wedge(n_followers, s)
        return np.array(xy, dtype=float).reshape(-1, 2), tuple(parent)
    xy, parent = [(0.0, 0.0)], [-1]
    for k in range(1, n_followers + 1):
        if shape == "column":
            xy.append((-k * s, 0.0))
            parent.append(k - 1)
            continue
        j, side = (k + 1) // 2, (1.0 if k % 2 else -1.0)  # odd to the left, even to the right
        if shape == "line":
            xy.append((0.0, side * j * s))
        else:  # "v"
            c, n = numerics.cos_(V_HALF_ANGLE_RAD), numerics.sin_(V_HALF_ANGLE_RAD)
            xy.append((-j * s * c, side * j * s * n))
        parent.append(k - 2 if k > 2 else 0)
    return np.array(xy, dtype=float), tuple(parent)


def formation_shape(shape, n_followers, *, spacing, b):
    """Build the :class:`~formation.sim.Formation` of a shape: each follower's ``(a_d, phi_d)``.

    Parameters
    ----------
    shape : {"line", "column", "v", "wedge"}
        The shape (see the module's description).
    n_followers : int
        Followers, >= 0.
    spacing : float
        Distance between neighbouring robots' centres, px (> 35 px, the robot diameter).
    b : float
        Offset point distance ahead of every robot's centre, px (>= 0).

    Returns
    -------
    Formation
        One entry per robot; robot 0 leads.

    Raises
    ------
    ValueError
        As :func:`shape_layout`, or on a negative or non-finite ``b``.

    Notes
    -----
    When every robot drives with the formation leader's heading :math:`\\theta`, follower
    :math:`k`'s offset point is :math:`p_k + b\\,u(\\theta)`, with :math:`p_k` its centre and
    :math:`u(\\theta) = (\\cos\\theta, \\sin\\theta)`. Its desired posture (Eqs 5-6 of [1]_)
    puts that point at :math:`p_m + a_d\\,u(\\theta + \\phi_d)` from its leader :math:`m`, so
    in the leader's frame, with :math:`d = p_k + (b, 0) - p_m`,

    .. math:: a_d = \\lVert d \\rVert, \\qquad \\phi_d = \\operatorname{atan2}(d_y, d_x).

    A column at spacing :math:`s` thus has :math:`a_d = s - b` and :math:`\\phi_d = \\pi`,
    the world files' 60 px and 180 degrees at :math:`s` = 70 px and :math:`b` = 10 px.

    Examples
    --------
    >>> f = formation_shape("line", 2, spacing=70.0, b=10.0)
    >>> f.leader_index, [round(a, 2) for a in f.a_d], [round(math.degrees(p), 2) for p in f.phi_d]
    ((-1, 0, 0), [0.0, 70.71, 70.71], [0.0, 81.87, -81.87])
    """
    if not (isinstance(b, int | float) and math.isfinite(b) and b >= 0):
        raise ValueError(f"`b` must be finite and non-negative, got {b!r}")
    xy, parent = shape_layout(shape, n_followers, spacing=spacing)
    a_d, phi_d = [0.0], [0.0]
    for k in range(1, len(parent)):
        d = xy[k] + (float(b), 0.0) - xy[parent[k]]
        a_d.append(float(numerics.hypot_(d[0], d[1])))
        phi_d.append(float(numerics.atan2_(d[1], d[0])))
    return Formation(leader_index=parent, a_d=tuple(a_d), phi_d=tuple(phi_d),
                     b=(float(b),) * len(parent))  # fmt: skip


def field_world(name="field-open") -> World:
    """Load a world large enough for a leader and eight followers (not in the paper).

    Parameters
    ----------
    name : {"field-open", "field-obstacles"}
        Open space, or the same with four round obstacles (``data/many/NAME.toml``).

    Returns
    -------
    World
        1000 by 700 px, start at (600, 380) heading east, target 364 px away.

    Raises
    ------
    ValueError
        On an unknown name.

    Examples
    --------
    >>> w = field_world("field-obstacles")
    >>> w.size, w.start.tolist(), len(w.circles)
    ((1000.0, 700.0), [600.0, 380.0, 0.0], 4)
    """
    if name not in FIELD_WORLDS:
        raise ValueError(f"`name` must be one of {', '.join(FIELD_WORLDS)}, got {name!r}")
    return load_world(data_path("many", f"{name}.toml"))


def run_shapes(worlds, *, leader, follower, shapes=SHAPES, n_followers=(4, 8), seeds=(0,),
               config=None, sensor_noise=0.0, actuator_noise=0.0) -> pd.DataFrame:  # fmt: skip
    """Run every shape and size in every world for every seed: one batch per shape and size.

    Parameters
    ----------
    worlds : sequence of World
        Worlds of one size, sharing their ``[formation]`` settings (``b`` and the spacing
        ``a_d + b``, as in :func:`formation.experiments.run_scenario`).
    leader, follower : str
        Controller kinds (:func:`formation.controllers.make_controllers`).
    shapes : sequence of str
        Shapes from :data:`SHAPES`.
    n_followers : sequence of int
        Formation sizes.
    seeds : sequence of int
        One run per seed in each world.
    config : SimConfig, optional
        Simulation settings; the noise arguments override its sensor noise and actuator noise.
    sensor_noise : float
        Standard deviation of the range readings' Gaussian noise, px (>= 0).
    actuator_noise : float
        Relative standard deviation of the actuators' noise (>= 0).

    Returns
    -------
    pandas.DataFrame
        One row per shape, size, world and seed: ``shape``, ``n_followers`` and the columns
        of :meth:`formation.sim.SimResult.summary` (``world`` names the world). Each run is
        the same, bit for bit, as it would be alone (each run draws from its own seed).

    Raises
    ------
    ValueError
        On empty ``worlds`` or ``seeds``, worlds whose formation settings differ, or a shape
        that does not fit a world at its start.

    Examples
    --------
    >>> t = run_shapes([field_world()], leader="it2", follower="it2", shapes=["v"],
    ...                n_followers=[2], config=SimConfig(t_max=1.0))
    >>> t[["shape", "n_followers", "world", "outcome"]].values.tolist()
    [['v', 2, 'field-open', 'timeout']]
    """
    worlds, seeds = list(worlds), [int(x) for x in seeds]
    if not worlds or not seeds:
        raise ValueError(f"`worlds` and `seeds` must not be empty, got {len(worlds)} and {seeds}")
    d = worlds[0].formation
    if any(w.formation != d for w in worlds):
        raise ValueError(f"`worlds` must share their formation settings, got "
                         f"{sorted({str(w.formation) for w in worlds})}")  # fmt: skip
    config = SimConfig() if config is None else config
    config = replace(config, sensor=replace(config.sensor, noise_sigma=float(sensor_noise)),
                     actuator_noise=float(actuator_noise))  # fmt: skip
    cs = make_controllers(leader, follower, config=config, b=d.b)
    runs = [(w, x) for w in worlds for x in seeds]
    tables = []
    for shape in shapes:
        for n in n_followers:
            f = (Formation.from_world(worlds[0], n) if shape == "column"
                 else formation_shape(shape, n, spacing=d.a_d + d.b, b=d.b))  # fmt: skip
            res = simulate([w for w, _ in runs], leader=cs.leader, follower=cs.follower,
                           supervisor=cs.supervisor, seeds=[x for _, x in runs], config=config,
                           formation=f, record=False)  # fmt: skip
            table = res.summary()
            table.insert(0, "n_followers", n)
            table.insert(0, "shape", shape)
            tables.append(table)
    return pd.concat(tables, ignore_index=True)


def link_changes(result) -> pd.DataFrame:
    """List every change of who follows whom in a recorded simulation.

    A take-over at the top changes roles (``"role-change"`` events); one in the middle of a
    chain or a tree changes only links, which this table shows.

    Parameters
    ----------
    result : formation.sim.SimResult
        A simulation run with ``record=True``.

    Returns
    -------
    pandas.DataFrame
        One row per run, robot and sample at which its leader changed: ``run``, ``t`` (s),
        ``robot``, ``old_leader``, ``new_leader`` (-1: none, i.e. it leads), sorted by run
        and time.

    Raises
    ------
    ValueError
        If the simulation ran with ``record=False``.

    Examples
    --------
    >>> from formation.sim import ConstantController
    >>> from formation.controllers import TakeOver
    >>> f = formation_shape("column", 2, spacing=70.0, b=10.0)
    >>> res = simulate(field_world(), leader=ConstantController(5.0), seeds=[0],
    ...                follower=ConstantController(5.0), formation=f,
    ...                supervisor=TakeOver(dt=0.1, detect_after_s=1.0),
    ...                config=SimConfig(t_max=3.0, leader_fails_at=0.5, failing_robots=(1,)))
    >>> link_changes(res)[["robot", "old_leader", "new_leader"]].values.tolist()
    [[1, 0, 2], [2, 1, 0]]
    """
    if result.leader_index.size == 0:
        raise ValueError("`result` was run with record=False: it holds no links")
    li = result.leader_index
    k, r, i = np.nonzero(li[1:] != li[:-1])
    order = np.lexsort((i, k, r))
    k, r, i = k[order] + 1, r[order], i[order]
    return pd.DataFrame({"run": r, "t": k * result.dt, "robot": i,
                         "old_leader": li[k - 1, r, i].astype(int),
                         "new_leader": li[k, r, i].astype(int)})  # fmt: skip
