"""What a simulation produced: :class:`SimResult`, its arrays, tidy records and summary.

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
"""

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from formation.sensors import SENSOR_NAMES
from formation.sim.config import SimConfig

__all__ = ["COLLISION_KINDS", "RUN_END_KINDS", "TRACK_NAMES", "SimResult"]

#: Event kinds of a collision: a robot met a wall or an obstacle, or another robot.
COLLISION_KINDS = ("crash", "robot-collision")
#: Event kinds that end a run (one per run, robot -1).
RUN_END_KINDS = ("arrived", "timeout", "stalled", "collision-end")

#: The time-first arrays of a recorded :class:`SimResult`.
TRACK_NAMES = ("poses", "velocity", "commands", "ranges", "valid", "roles", "leader_index",
           "crashed", "present")  # fmt: skip


@dataclass(frozen=True, eq=False)
class SimResult:
    """Everything a batched simulation produced.

    Attributes
    ----------
    config : SimConfig
        The settings.
    seeds : (R,) ndarray of int
        One seed per run.
    world_names : tuple of str
        Each run's world.
    dt : float
        Control period, s.
    steps : (R,) ndarray of int
        Control steps each run took before it ended.
    poses : (T + 1, R, N, 3) ndarray
        Poses at ``t = k dt``; after a run ends its last pose repeats. Empty when
        ``record=False``.
    velocity : (T + 1, R, N, 2) ndarray
        ``(v, omega)`` applied over the step that ended at ``t`` (0 at ``t = 0``).
    commands : (T, R, N, 2) ndarray
        The controllers' commands at ``t`` (non-finite ones replaced by 0), before the limits.
    ranges, valid : (T + 1, R, N, 3) ndarray
        Readings the robots had at ``t`` (what their controllers saw), and the dropout mask.
    roles, leader_index : (T + 1, R, N) ndarray of int
        Roles and assignments at ``t``.
    crashed, present : (T + 1, R, N) ndarray of bool
        Crash and presence flags at ``t``.
    events : pandas.DataFrame
        One row per event: run, t, robot (-1 for run-level events), kind (``"crash"``,
        ``"robot-collision"``, ``"leader-failure"``, ``"role-change"``, ``"arrived"``,
        ``"timeout"``, ``"stalled"``, ``"collision-end"``, ``"fault"``), detail.
    """

    config: SimConfig
    seeds: np.ndarray
    world_names: tuple
    dt: float
    steps: np.ndarray
    poses: np.ndarray
    velocity: np.ndarray
    commands: np.ndarray
    ranges: np.ndarray
    valid: np.ndarray
    roles: np.ndarray
    leader_index: np.ndarray
    crashed: np.ndarray
    present: np.ndarray
    events: pd.DataFrame
    _summary: dict = field(repr=False)

    def records(self) -> pd.DataFrame:
        """Return the tidy per-sample table: one row per run, sample and robot.

        Returns
        -------
        pandas.DataFrame
            Columns ``run, step, t, robot, role, x, y, theta, v, omega, range_left,
            range_front, range_right, valid_left, valid_front, valid_right, leader_index,
            crashed, present``. Each run's rows stop at its last sample (``step <= steps``).
            ``v, omega`` are what the robot applied over the step ending at ``t``; the ranges
            are what it read at ``t``.

        Raises
        ------
        ValueError
            If the simulation ran with ``record=False``.
        """
        if self.poses.size == 0:
            raise ValueError("`record` was False: this result holds no trajectories")
        t1, r, n = self.poses.shape[:3]
        step = np.arange(t1)[:, None, None]
        keep = np.broadcast_to(step <= self.steps[None, :, None], (t1, r, n))
        order = np.argsort(
            np.broadcast_to(np.arange(r)[None, :, None], (t1, r, n))[keep], kind="stable"
        )

        def col(a):
            return np.broadcast_to(a, (t1, r, n))[keep][order]

        data = {
            "run": col(np.arange(r)[None, :, None]),
            "step": col(step),
            "t": col(step * self.dt),
            "robot": col(np.arange(n)[None, None, :]),
            "role": col(self.roles),
            "x": col(self.poses[..., 0]),
            "y": col(self.poses[..., 1]),
            "theta": col(self.poses[..., 2]),
            "v": col(self.velocity[..., 0]),
            "omega": col(self.velocity[..., 1]),
        }
        for i, name in enumerate(SENSOR_NAMES[: self.ranges.shape[-1]]):
            data[f"range_{name}"] = col(self.ranges[..., i])
        for i, name in enumerate(SENSOR_NAMES[: self.ranges.shape[-1]]):
            data[f"valid_{name}"] = col(self.valid[..., i])
        data["leader_index"] = col(self.leader_index)
        data["crashed"] = col(self.crashed)
        data["present"] = col(self.present)
        df = pd.DataFrame(data)
        df["role"] = pd.Categorical.from_codes(df["role"], ["leader", "follower"])
        return df

    def summary(self) -> pd.DataFrame:
        """Return one row per run.

        Returns
        -------
        pandas.DataFrame
            Columns:

            - ``run``, ``seed``, ``world``;
            - ``outcome``: ``"arrived"``, ``"timeout"``, ``"stalled"`` (no robot could move)
              or ``"collision"`` (only with ``end_on_collision``);
            - ``arrived`` (bool): the current leader's centre came within the target radius;
              collisions allowed (a robot may have crashed and a follower taken over);
            - ``arrived_clean`` (bool): arrived, and no robot collided with anything during
              the run;
            - ``time_to_target_s``: time of success, NaN when the run did not succeed;
            - ``steps`` and ``t_end_s``: control steps taken and the time the run ended;
            - ``collisions``: robots that crashed (world or robot contact), and
              ``robot_collisions``: those that crashed into another robot;
            - ``min_clearance_px``: smallest gap between a present robot's rim and the world
              over the run (exact below 20 px, within 1.5 px above: see Notes of
              :func:`formation.sim.simulate`), 0 at a contact;
            - ``min_robot_gap_px``: smallest rim-to-rim gap between present robots, NaN with
              one robot;
            - ``formation_rmse_px``: root mean square over samples and followers of the
              distance between a follower's offset point and its desired point
              ``(a_d, phi_d)`` from its leader, over samples where both are present; NaN
              without followers;
            - ``path_length_px``: length of the path of the robot that leads at the end;
            - ``leader_failed`` (bool): a scheduled failure happened or a leader crashed;
            - ``takeover_time_s``: first time a robot that started as a follower became a
              leader, NaN if none did;
            - ``nonfinite_commands``: commands (v or omega entries) that were NaN or infinite
              and were replaced by 0;
            - ``faults_injected``: faults of ``SimConfig.faults`` that began during the run
              (each onset is also a ``"fault"`` event);
            - ``nonfinite_readings``: readings that came out of a sensor as NaN or infinite
              and were marked invalid at the maximum range (only with injected faults);
            - ``max_abs_omega_rpm``: the largest applied turn rate of any robot, in rpm
              (rad/s x :data:`formation.constants.RAD_S_TO_RPM`, the unit of the paper's
              Figs 10-11 and of every summary of the package; every column's unit is in
              :data:`formation.studies.scenario.COLUMN_DESCRIPTIONS`);
            - ``omega_total_variation_rpm``: the total variation of the applied turn rate,
              :math:`\\sum_k |\\omega_{k+1} - \\omega_k|`, per robot (summed over robots and
              divided by their number), rpm;
            - ``omega_rate_rms_rad_s2``: the root mean square of
              :math:`(\\omega_{k+1} - \\omega_k) / dt` over every step of every moving robot,
              rad/s^2 (smoothness: lower is smoother).
        """
        return pd.DataFrame(self._summary)
