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

import numpy as np
import pandas as pd

from formation._data import data_path
from formation.controllers import ControllerSet, make_controllers
from formation.metrics import RAD_S_TO_RPM, robot_summary
from formation.sim import Formation, SimConfig, SimResult, simulate
from formation.world import World, load_world

__all__ = [
    "ROLE_COLUMNS",
    "SUMMARY_COLUMNS",
    "Scenario",
    "paper_claims",
    "run_batch",
    "run_scenario",
    "run_table",
]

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
        The world.
    leader, follower : str
        The controller kinds.
    controllers : ControllerSet
        The controllers that ran.
    result : formation.sim.SimResult
        Everything the simulator recorded.
    """

    world: World
    leader: str
    follower: str
    controllers: ControllerSet
    result: SimResult

    def summary(self) -> pd.DataFrame:
        """Return one row per run, with the columns of :data:`SUMMARY_COLUMNS`.

        Besides the simulator's columns (:meth:`formation.sim.SimResult.summary`):
        ``env``, ``leader``, ``follower``; ``data_total``, our reading of Table 2's undefined
        "Data (total)": the number of control cycles until the run ended (errata T1);
        ``max_abs_omega_rpm`` and ``omega_total_variation_rpm``, the turn-rate statistics in
        revolutions per minute as the paper's Figs 10-11 give them.
        """
        s = self.result.summary()
        out = s.rename(columns={"world": "env"}).assign(
            env=self.world.name,
            leader=self.leader,
            follower=self.follower,
            data_total=s["steps"],
            max_abs_omega_rpm=s["max_abs_omega_rad_s"] * RAD_S_TO_RPM,
            omega_total_variation_rpm=s["omega_total_variation_rad_s"] * RAD_S_TO_RPM,
        )
        return out[list(SUMMARY_COLUMNS)]

    def robot_summary(self) -> pd.DataFrame:
        """Return one row per run and robot: per-robot smoothness and formation keeping.

        The columns of :func:`formation.metrics.robot_summary`, preceded by ``env``,
        ``leader``, ``follower`` and ``seed``. Needs the trajectories (``record=True``).
        """
        res = self.result
        table = robot_summary(res, Formation.from_world(self.world, res.poses.shape[2] - 1))
        front = {"env": self.world.name, "leader": self.leader, "follower": self.follower,
                 "seed": res.seeds[table["run"].to_numpy()]}  # fmt: skip
        for i, (name, value) in enumerate(front.items()):
            table.insert(i, name, value)
        return table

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


def paper_claims() -> pd.DataFrame:
    """Return the numbers the paper states in its text (``data/paper/claims.csv``).

    Returns
    -------
    pandas.DataFrame
        Indexed by ``quantity``, with columns ``value``, ``unit`` and ``where`` (the section
        of [1]_ that states it).

    Examples
    --------
    >>> claims = paper_claims()
    >>> float(claims.loc["peak_abs_omega_it2", "value"]), claims.loc["peak_abs_omega_it2", "unit"]
    (23.0, 'rpm')
    """
    return pd.read_csv(data_path("paper", "claims.csv"), comment="#").set_index("quantity")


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
    env : str, path or World
        A world name (``formation.world.world_names()``), a path to a ``.toml`` file, or a
        World.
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

    Examples
    --------
    >>> sc = run_scenario("open", leader="it2", follower="it2", seeds=[0])
    >>> sc.summary()[["env", "success", "collisions"]].values.tolist()
    [['open', True, 0]]
    """
    world = _world(env)
    config = _config(config, sensor_noise=sensor_noise, actuator_noise=actuator_noise,
                     leader_fails_at=leader_fails_at, leader_failure=leader_failure)  # fmt: skip
    controllers = make_controllers(
        leader,
        follower,
        config=config,
        b=world.formation.b,
        takeover=takeover,
        fou_scale=fou_scale,
        rules=rules,
    )
    result = simulate(world, leader=controllers.leader, follower=controllers.follower,
                      supervisor=controllers.supervisor, seeds=list(seeds), config=config,
                      formation=n_followers, record=record)  # fmt: skip
    return Scenario(world=world, leader=leader, follower=follower, controllers=controllers,
                    result=result)  # fmt: skip


def _config(config, *, sensor_noise, actuator_noise, leader_fails_at, leader_failure):
    """``config`` (``SimConfig()`` by default) with the scenario's noise and failure."""
    config = SimConfig() if config is None else config
    for name, value in (("sensor_noise", sensor_noise), ("actuator_noise", actuator_noise)):
        if not (math.isfinite(value) and value >= 0):
            raise ValueError(f"`{name}` must be finite and non-negative, got {value!r}")
    overrides = {}
    if sensor_noise:
        overrides["sensor"] = replace(config.sensor, noise_sigma=float(sensor_noise))
    if actuator_noise:
        overrides["actuator_noise"] = float(actuator_noise)
    if leader_fails_at is not None:
        overrides.update(leader_fails_at=float(leader_fails_at), leader_failure=leader_failure)
    return replace(config, **overrides)


def run_batch(envs, *, leader, follower, seeds=(0,), config=None, sensor_noise=0.0,
              actuator_noise=0.0, rules="corrected", fou_scale=1.0,
              takeover=True) -> tuple[pd.DataFrame, pd.DataFrame]:  # fmt: skip
    """Run one leader and follower kind in several worlds, every seed in every world, at once.

    One batched simulation holds ``len(envs) * len(seeds)`` runs, so the cost is that of the
    longest run rather than the sum; each run is the same, bit for bit, as the same world
    and seed under :func:`run_scenario` (each run draws its noise from its own seed).

    Parameters
    ----------
    envs : sequence of str, path or World
        The worlds; they must share their ``[formation]`` settings (one follower behind the
        leader at the same ``a_d``, ``phi_d``, ``b``).
    leader, follower, seeds, config, sensor_noise, actuator_noise, rules, fou_scale, takeover
        As in :func:`run_scenario` (one follower).

    Returns
    -------
    summary : pandas.DataFrame
        One row per world and seed, world by world in the order of ``envs``, with the
        columns of :data:`SUMMARY_COLUMNS` (``run`` numbers the runs of the batch).
    robots : pandas.DataFrame
        One row per run and robot: ``env``, ``leader``, ``follower``, ``seed`` and the columns
        of :func:`formation.metrics.robot_summary`.

    Raises
    ------
    ValueError
        If ``envs`` or ``seeds`` is empty or the worlds' formation settings differ.

    Examples
    --------
    >>> summary, robots = run_batch(["open", "open"], leader="it2", follower="it2",
    ...                             config=SimConfig(t_max=2.0))
    >>> summary[["env", "outcome"]].values.tolist(), len(robots)
    ([['open', 'timeout'], ['open', 'timeout']], 4)
    """
    worlds = [_world(env) for env in envs]
    seeds = [int(s) for s in seeds]
    if not worlds or not seeds:
        raise ValueError(f"`envs` and `seeds` must not be empty, got {len(worlds)} and {seeds}")
    shared = worlds[0].formation
    for w in worlds[1:]:
        if w.formation != shared:
            raise ValueError(
                f"`envs` must share their formation settings: {worlds[0].name!r} has "
                f"{shared}, {w.name!r} has {w.formation}"
            )
    config = _config(config, sensor_noise=sensor_noise, actuator_noise=actuator_noise,
                     leader_fails_at=None, leader_failure="stop")  # fmt: skip
    controllers = make_controllers(leader, follower, config=config, b=shared.b,
                                   takeover=takeover, fou_scale=fou_scale,
                                   rules=rules)  # fmt: skip
    runs = [(w, s) for w in worlds for s in seeds]
    result = simulate([w for w, _ in runs], leader=controllers.leader,
                      follower=controllers.follower, supervisor=controllers.supervisor,
                      seeds=[s for _, s in runs], config=config, formation=1,
                      record=True)  # fmt: skip
    batch = Scenario(world=worlds[0], leader=leader, follower=follower,
                     controllers=controllers, result=result)  # fmt: skip
    summary = batch.summary().assign(env=[w.name for w, _ in runs])
    robots = batch.robot_summary().assign(env=np.repeat([w.name for w, _ in runs], 2))
    return summary, robots


#: Per-robot columns that :func:`run_table` adds once per role.
ROLE_COLUMNS = ("max_abs_omega_rpm", "omega_total_variation_rpm", "omega_rate_rms_rad_s2",
                "turn_cycle_samples")  # fmt: skip


def run_table(summary, robots) -> pd.DataFrame:
    """Join run summaries with their per-robot metrics: one row per run, one column per role.

    Parameters
    ----------
    summary : pandas.DataFrame
        Run summaries (:meth:`Scenario.summary` or :func:`run_batch`), possibly concatenated
        from several scenarios.
    robots : pandas.DataFrame
        The matching per-robot rows (:meth:`Scenario.robot_summary` or :func:`run_batch`),
        one leader and one follower per run.

    Returns
    -------
    pandas.DataFrame
        ``summary``'s columns, then ``leader_<c>`` and ``follower_<c>`` for every ``c`` of
        :data:`ROLE_COLUMNS`, then the follower's ``intact_s`` and
        ``formation_rmse_intact_px``. Runs are matched on ``env``, ``leader``, ``follower``
        and ``seed``.

    Raises
    ------
    ValueError
        If a run has other than one leader and one follower, or a run of ``summary`` has no
        robots.

    Examples
    --------
    >>> sc = run_scenario("open", leader="it2", follower="it2", config=SimConfig(t_max=2.0))
    >>> t = run_table(sc.summary(), sc.robot_summary())
    >>> [c for c in t.columns if c.startswith("follower_")][:2]
    ['follower_max_abs_omega_rpm', 'follower_omega_total_variation_rpm']
    """
    keys = ["env", "leader", "follower", "seed"]
    counts = robots.groupby([*keys, "role"]).size().unstack("role")
    if not ({"leader", "follower"} <= set(counts.columns)) or (counts != 1).to_numpy().any():
        raise ValueError("`robots` must hold one leader and one follower per run")
    wide = robots.pivot(index=keys, columns="role", values=list(ROLE_COLUMNS))
    wide.columns = [f"{role}_{name}" for name, role in wide.columns]
    order = [f"{role}_{c}" for c in ROLE_COLUMNS for role in ("leader", "follower")]
    intact = robots[robots["role"] == "follower"].set_index(keys)
    wide = wide[order].join(intact[["intact_s", "formation_rmse_intact_px"]])
    out = summary.merge(wide, left_on=keys, right_index=True, how="left", validate="one_to_one")
    if out[order[0]].isna().any():
        raise ValueError("`summary` has runs without robots in `robots`")
    return out
