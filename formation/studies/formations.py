"""Formations of several robots (chapter 9): every shape driven, and who relinks to whom.

:func:`run_shapes` drives every shape of :func:`formation.sim.formation_shape` (line, column,
V, wedge; errata M1) with several followers in the large fields of
:func:`formation.world.field_world`; :func:`link_changes` lists who followed whom after a
take-over or a failure in the middle of a formation (errata M4).

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
"""

from dataclasses import replace

import numpy as np
import pandas as pd

from formation.controllers import make_controllers
from formation.sim import SimConfig, simulate
from formation.sim.config import SHAPES, Formation, formation_shape

__all__ = ["link_changes", "run_shapes"]


def run_shapes(worlds, *, leader, follower, shapes=SHAPES, n_followers=(4, 8), seeds=(0,),
               config=None, sensor_noise=0.0, actuator_noise=0.0) -> pd.DataFrame:  # fmt: skip
    """Run every shape and size in every world for every seed: one batch per shape and size.

    Parameters
    ----------
    worlds : sequence of World
        Worlds of one size, sharing their ``[formation]`` settings (``b`` and the spacing
        ``a_d + b``, as in :func:`formation.studies.scenario.run_scenario`).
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
    >>> from formation.world import field_world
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
    >>> from formation.world import field_world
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
