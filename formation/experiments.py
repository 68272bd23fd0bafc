"""Run the paper's scenarios: one world, a leader and a follower kind, seeds and noise.

This is the layer between the simulator and what the book and the command line show: it
builds the controllers by kind (:func:`formation.controllers.make_controllers`), runs the batch
and returns the simulation with a summary in the paper's terms (turn rates in rpm, Table 2's
"data (total)").

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
"""

import math
from dataclasses import dataclass, replace
from pathlib import Path

import pandas as pd

from formation.controllers import ControllerSet, make_controllers
from formation.sim import SimConfig, SimResult, simulate
from formation.world import World, load_world

__all__ = ["SUMMARY_COLUMNS", "Scenario", "run_scenario"]

_RAD_S_TO_RPM = 60.0 / (2.0 * math.pi)

#: Summary columns, in order (see :meth:`Scenario.summary`).
SUMMARY_COLUMNS = (
    "run", "seed", "env", "leader", "follower", "success", "outcome", "time_to_target_s",
    "steps", "data_total", "collisions", "robot_collisions", "min_clearance_px",
    "formation_rmse_px", "path_length_px", "max_abs_omega_rpm", "omega_total_variation_rpm",
    "omega_rate_rms_rad_s2", "leader_failed", "takeover_time_s", "nonfinite_commands",
)  # fmt: skip


@dataclass(frozen=True, eq=False)
class Scenario:
    """A finished batch of runs of one scenario.

    Attributes
    ----------
    world : World
        The world of the first run (of every run unless ``worlds`` says otherwise).
    leader, follower : str
        The controller kinds.
    controllers : ControllerSet
        The controllers that ran.
    result : formation.sim.SimResult
        Everything the simulator recorded.
    worlds : tuple of World
        One world per run when the runs had different worlds; empty when every run had
        ``world``.
    """

    world: World
    leader: str
    follower: str
    controllers: ControllerSet
    result: SimResult
    worlds: tuple = ()

    def run_world(self, run=0) -> World:
        """Return the world of one run."""
        return self.worlds[run] if self.worlds else self.world

    def summary(self) -> pd.DataFrame:
        """Return one row per run, with the columns of :data:`SUMMARY_COLUMNS`.

        Besides the simulator's columns (:meth:`formation.sim.SimResult.summary`):
        ``env`` (each run's world), ``leader``, ``follower``; ``data_total``, our reading of
        Table 2's undefined "Data (total)": the number of control cycles until the run ended
        (errata T1); ``max_abs_omega_rpm`` and ``omega_total_variation_rpm``, the turn-rate
        statistics in revolutions per minute as the paper's Figs 10-11 give them.
        """
        s = self.result.summary()
        out = s.rename(columns={"world": "env"}).assign(
            leader=self.leader,
            follower=self.follower,
            data_total=s["steps"],
            max_abs_omega_rpm=s["max_abs_omega_rad_s"] * _RAD_S_TO_RPM,
            omega_total_variation_rpm=s["omega_total_variation_rad_s"] * _RAD_S_TO_RPM,
        )
        return out[list(SUMMARY_COLUMNS)]

    def trajectory(self, run=0) -> pd.DataFrame:
        """Return one run's trajectory: ``t, robot, role, x, y, theta, v, omega`` per sample.

        ``role`` is ``"leader"`` or ``"follower"``; ``v`` (px/s) and ``omega`` (rad/s) were
        applied over the step that ended at ``t``.
        """
        rec = self.result.records()
        rec = rec[rec["run"] == run]
        return pd.DataFrame({
            "t": rec["t"].to_numpy(), "robot": rec["robot"].to_numpy(),
            "role": rec["role"].astype(str).to_numpy(),
            "x": rec["x"].to_numpy(), "y": rec["y"].to_numpy(),
            "theta": rec["theta"].to_numpy(), "v": rec["v"].to_numpy(),
            "omega": rec["omega"].to_numpy(),
        })  # fmt: skip


def _world(env) -> World:
    if isinstance(env, World):
        return env
    return load_world(Path(env) if str(env).endswith(".toml") else env)


def run_scenario(env, *, leader, follower, seeds=(0,), config=None, sensor_noise=0.0,
                 actuator_noise=0.0, leader_fails_at=None, leader_failure="stop",
                 rules="corrected", fou_scale=1.0, takeover=True, n_followers=1,
                 record=True) -> Scenario:  # fmt: skip
    """Run one scenario for every seed, as one batch.

    Parameters
    ----------
    env : str, path, World or sequence of them
        A world name (``formation.world.world_names()``), a path to a ``.toml`` file, or a
        World; or one of those per seed (worlds of the same size and formation), so that
        several worlds run as one batch.
    leader : {"it2", "t1-8", "t1-27", "pid"}
        The leader's controller.
    follower : {"it2", "t1-8", "t1-27", "pid", "desai"}
        The followers' controller.
    seeds : sequence of int
        One run per seed.
    config : SimConfig, optional
        Simulation settings; the keyword arguments below override its fields.
    sensor_noise : float
        Standard deviation of the range readings' Gaussian noise, px.
    actuator_noise : float
        Relative standard deviation of the actuators' noise.
    leader_fails_at : float, optional
        Time of a leader failure, s.
    leader_failure : {"stop", "disappear"}
        What the failed leader does.
    rules : {"corrected", "printed"}
        The reading of Table 1 (errata F12).
    fou_scale : float
        Width of the IT2 controllers' footprints of uncertainty (0: type-1 sets).
    takeover : bool
        Whether followers take over from a failed leader (:class:`formation.controllers.TakeOver`).
    n_followers : int
        Followers in a column behind the leader.
    record : bool
        Keep the trajectories.

    Returns
    -------
    Scenario
        The world, the controllers and the simulation.

    Raises
    ------
    ValueError
        If a sequence of worlds does not hold one world per seed.

    Examples
    --------
    >>> sc = run_scenario("open", leader="it2", follower="it2", seeds=[0])
    >>> sc.summary()[["env", "success", "collisions"]].values.tolist()
    [['open', True, 0]]
    >>> sc = run_scenario(["open", "open"], leader="it2", follower="it2", seeds=[0, 1],
    ...                   config=SimConfig(t_max=1.0), record=False)
    >>> sc.summary()["env"].tolist()
    ['open', 'open']
    """
    seeds = list(seeds)
    several = not isinstance(env, str | Path | World)
    loaded = {}  # a name given twice is one World: the simulator sets each world up once
    worlds = tuple(e if isinstance(e, World) else loaded.setdefault(str(e), _world(e))
                   for e in env) if several else ()  # fmt: skip
    if several and len(worlds) != len(seeds):
        raise ValueError(
            f"`env` must hold one world per seed ({len(seeds)}), got {len(worlds)} worlds"
        )
    world = worlds[0] if several else _world(env)
    config = SimConfig() if config is None else config
    overrides = {}
    if sensor_noise:
        overrides["sensor"] = replace(config.sensor, noise_sigma=float(sensor_noise))
    if actuator_noise:
        overrides["actuator_noise"] = float(actuator_noise)
    if leader_fails_at is not None:
        overrides.update(leader_fails_at=float(leader_fails_at), leader_failure=leader_failure)
    config = replace(config, **overrides)
    controllers = make_controllers(
        leader,
        follower,
        config=config,
        b=world.formation.b,
        takeover=takeover,
        fou_scale=fou_scale,
        rules=rules,
    )
    result = simulate(list(worlds) if several else world, leader=controllers.leader,
                      follower=controllers.follower, supervisor=controllers.supervisor,
                      seeds=seeds, config=config, formation=n_followers,
                      record=record)  # fmt: skip
    return Scenario(world=world, leader=leader, follower=follower, controllers=controllers,
                    result=result, worlds=worlds)  # fmt: skip
