"""Follower controllers: keep the desired separation and bearing, avoid obstacles.

A follower keeps its offset point at ``(a_d, phi_d)`` from its leader (Section 2 of [1]_),
driven by the tracking error of Eq. 16 in its own frame, ``(e_x, e_y, e_theta)``
(:func:`formation.kinematics.follower_error`), and avoids obstacles with its own three
sensors. Every follower blends avoidance and formation keeping through the same
:class:`~formation.controllers.common.Arbitration` as the leaders, computed on its readings
with its own leader's echo removed (:func:`~formation.controllers.common.leader_ranges`), and
every follower receives its leader's velocity (errata C3):

- :class:`FuzzyFollower` (IT2, type-1 8 and 27 rules): avoidance by the paper's obstacle
  controller of the same kind; formation keeping by the 9-rule controller of
  ``data/fuzzy/formation_controllers.toml`` (:func:`formation.fuzzy.formation_flc`, ours: the
  paper gives none), IT2 for the IT2 follower and type-1 for both type-1 followers.
- :class:`PIDFollower`: Eqs 24-26, one Ziegler-Nichols PID per error channel.
- :class:`DOKFollower`: Desai, Ostrowski and Kumar's feedback-linearising l-psi law
  (:func:`formation.kinematics.dok_control`), the textbook baseline the paper does not include.

A follower that cannot see its leader stops and waits (a take-over rule, if any, acts at the
next step: :class:`formation.controllers.TakeOver`).

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
.. [2] J. P. Desai, J. P. Ostrowski, V. Kumar, "Modeling and control of formations of
   nonholonomic mobile robots", IEEE Trans. Robot. Autom. 17(6), 905-908, 2001.
"""

import math

import numpy as np

from formation import constants
from formation.controllers.common import (
    Arbitration,
    OutputScaling,
    hold_dropped,
    infer_clipped,
    leader_ranges_compiled,
    rows_safe,
    used_rows,
)
from formation.controllers.leader import avoidance_error, turn_side
from formation.controllers.pid import PIDGains, pid_init, pid_step
from formation.kinematics import (
    dok_control,
    follower_error,
    follower_error_unchecked,
    separation_bearing,
    separation_bearing_unchecked,
)
from formation.sensors import SensorModel
from formation.sim.protocol import Role

__all__ = [
    "DOKFollower",
    "FuzzyFollower",
    "PIDFollower",
    "formation_errors",
    "obstacle_ranges",
]


_PID_KEYS = ("integral", "previous", "derivative", "primed")


def _pid_state(state, name):
    """The PID memory ``name`` out of a flat state (the simulator indexes every entry)."""
    return {k: state[f"{name}.{k}"] for k in _PID_KEYS}


def _pid_advance(name, error, state, *, gains, dt, limit, active):
    """One PID step; the memory stays zero where ``active`` is False. Returns (u, entries)."""
    u, new = pid_step(error, _pid_state(state, name), gains=gains, dt=dt, limit=limit)
    fresh = pid_init(active.shape)
    return u, {f"{name}.{k}": np.where(active, new[k], fresh[k]) for k in _PID_KEYS}


def _pid_entries(name, shape):
    return {f"{name}.{k}": v for k, v in pid_init(shape).items()}


def formation_errors(obs):
    """Return the Eq. 16 tracking error of every robot to its leader, shape (runs, robots, 3).

    Where a robot sees no leader the error is 0 (callers mask those robots).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> obs = SimpleNamespace(pose=np.array([[[30.0, 300.0, 0.0]]]),
    ...                       leader_pose=np.array([[[100.0, 300.0, 0.0]]]),
    ...                       leader_visible=np.array([[True]]), b=np.array([[10.0]]),
    ...                       a_d=np.array([[60.0]]), phi_d=np.array([[np.pi]]))
    >>> formation_errors(obs).round(9).tolist()  # exactly on its spot
    [[[0.0, 0.0, 0.0]]]
    """
    a, phi = separation_bearing(obs.leader_pose, obs.pose, b=obs.b)
    err = follower_error(
        a=a,
        phi=phi,
        a_d=obs.a_d,
        phi_d=obs.phi_d,
        theta_m=obs.leader_pose[..., 2],
        theta_n=obs.pose[..., 2],
    )
    return np.where(obs.leader_visible[..., None], err, 0.0)


def _formation_errors(obs):
    """:func:`formation_errors` with the unchecked kinematics (the simulator's arrays)."""
    a, phi = separation_bearing_unchecked(obs.leader_pose, obs.pose, obs.b)
    err = follower_error_unchecked(
        a, phi, obs.a_d, obs.phi_d, obs.leader_pose[..., 2], obs.pose[..., 2]
    )
    return np.where(obs.leader_visible[..., None], err, 0.0)


def obstacle_ranges(obs, ranges, *, sensor, tolerance_px, keep_below_px=0.0,
                    radius=constants.ROBOT_RADIUS_PX):  # fmt: skip
    """Return readings with the robot's own leader removed (read as "nothing in range").

    A reading within ``tolerance_px`` of what the sensor would read of the leader's disc alone
    is the leader's echo: a follower expects its leader there and does not avoid it, unless
    the echo is nearer than ``keep_below_px``, when the leader is an obstacle like any other
    (a follower must not run into a leader that stops or turns back).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> obs = SimpleNamespace(pose=np.array([[[30.0, 300.0, 0.0]]]),
    ...                       leader_pose=np.array([[[100.0, 300.0, 0.0]]]),
    ...                       leader_visible=np.array([[True]]))
    >>> r = np.array([[[120.0, 35.0, 80.0]]])
    >>> obstacle_ranges(obs, r, sensor=SensorModel(), tolerance_px=5.0).tolist()
    [[[120.0, 300.0, 80.0]]]
    """
    pose, leader_pose = np.asarray(obs.pose, dtype=float), np.asarray(obs.leader_pose, dtype=float)
    visible = np.asarray(obs.leader_visible, dtype=bool)
    expected = leader_ranges_compiled(
        pose, leader_pose, visible, sensor=sensor, radius=radius
    )  # = leader_ranges
    echo = (np.abs(ranges - expected) <= tolerance_px) & (ranges >= keep_below_px)
    return np.where(echo, sensor.max_range, ranges)


class _FollowerBase:
    """Shared plumbing: held readings, the leader's echo removed, the goal weight."""

    def __init__(self, *, arbitration, sensor, leader_tolerance_px, radius):
        if not isinstance(arbitration, Arbitration):
            raise TypeError(
                f"`arbitration` must be an Arbitration, got {type(arbitration).__name__}"
            )
        if not isinstance(sensor, SensorModel):
            raise TypeError(f"`sensor` must be a SensorModel, got {type(sensor).__name__}")
        tol = float(leader_tolerance_px)
        if not (math.isfinite(tol) and tol >= 0):
            raise ValueError(f"`leader_tolerance_px` must be finite and >= 0, got {tol}")
        self.arbitration, self.sensor, self.tolerance = arbitration, sensor, tol
        radius = float(radius)
        if not (math.isfinite(radius) and radius > 0):
            raise ValueError(f"`radius` must be finite and positive, got {radius}")
        self.radius = radius
        #: A leader nearer than this (rim to rim, px) is avoided like an obstacle: half the
        #: rim gap at the default formation spot (a_d + b - 2 r = 35 px for the paper's robot).
        self.leader_clearance = radius

    def _base_state(self, n_runs, n_robots):
        return {
            "last_ranges": np.full(
                (n_runs, n_robots, len(self.sensor.angles)), self.sensor.max_range
            )
        }

    def _perceive(self, obs, state):
        """Held readings with the leader's echo removed, the goal weight, the Eq. 16 error."""
        ranges, last = hold_dropped(obs.ranges, obs.valid, state["last_ranges"])
        obstacles, weight = self._obstacles(obs, ranges)
        return obstacles, weight, _formation_errors(obs), last

    def _obstacles(self, obs, ranges):
        """The readings with the leader's echo removed, and the goal weight they give."""
        obstacles = obstacle_ranges(obs, ranges, sensor=self.sensor, tolerance_px=self.tolerance,
                                    keep_below_px=self.leader_clearance,
                                    radius=self.radius)  # fmt: skip
        return obstacles, self.arbitration.goal_weight(obstacles)


class FuzzyFollower(_FollowerBase):
    """A follower driven by fuzzy controllers: the paper's for avoidance, ours for formation.

    Parameters
    ----------
    avoid_flc : fuzzy system
        The paper's obstacle controller, ``(left, front, right) -> (rpm, deg)``.
    formation_flc : fuzzy system
        ``(e_x, e_y) -> (rpm, deg)`` (:func:`formation.fuzzy.formation_flc`).
    scaling : OutputScaling
        rpm and degrees to px/s and rad/s (the same as the leaders').
    arbitration : Arbitration
        Avoidance/formation blending.
    sensor : SensorModel
        The sensor layout, to recognise the leader's echo.
    leader_tolerance_px : float
        How close a reading must be to the expected echo of the leader to be read as it, px.
    radius : float
        The robots' radius, px (``SimConfig.robot_radius``): the leader's expected echo, and the
        rim gap below which the leader is avoided like an obstacle.

    Notes
    -----
    With :math:`(u_v, u_s)` the formation controller's outputs for the clipped errors
    :math:`(e_x, e_y)`, :math:`u_v^0` its velocity output at zero error (200 rpm, MD) and
    :math:`v_m` the leader's velocity, the formation command is
    :math:`v = v_m + k_v (u_v - u_v^0)`, :math:`\\omega = -k_s u_s`: MD means "as fast as the
    leader", SL slower, FS faster. The avoidance command is the obstacle controller's, and the
    two blend as :math:`(1 - w) u_{avoid} + w u_{formation}`.

    Examples
    --------
    >>> from formation.fuzzy import formation_flc
    >>> from formation.fuzzy import paper_flc
    >>> from formation.controllers.common import paper_scaling
    >>> f = FuzzyFollower(paper_flc("it2"), formation_flc("it2"), scaling=paper_scaling())
    >>> round(f.zero_error_rpm, 6)
    200.0
    """

    def __init__(
        self,
        avoid_flc,
        formation_flc,
        *,
        scaling: OutputScaling,
        arbitration=Arbitration(),
        sensor=SensorModel(),
        leader_tolerance_px=10.0,
        radius=constants.ROBOT_RADIUS_PX,
    ):
        super().__init__(arbitration=arbitration, sensor=sensor,
                         leader_tolerance_px=leader_tolerance_px, radius=radius)  # fmt: skip
        if not isinstance(scaling, OutputScaling):
            raise TypeError(f"`scaling` must be an OutputScaling, got {type(scaling).__name__}")
        self.avoid_flc, self.formation_flc, self.scaling = avoid_flc, formation_flc, scaling
        self.zero_error_rpm = float(formation_flc.infer(np.zeros(2))[0])
        self._rows_ok = rows_safe(avoid_flc, formation_flc)

    def init_state(self, n_runs, n_robots):
        """Return the per-run state: the last valid readings."""
        return self._base_state(n_runs, n_robots)

    def _commands(self, obs, ranges):
        """``(v, omega)`` from an observation (or its rows) and the held readings."""
        obstacles, weight = self._obstacles(obs, ranges)
        err = _formation_errors(obs)
        avoid = infer_clipped(self.avoid_flc, obstacles)
        keep = infer_clipped(self.formation_flc, err[..., :2])
        k = self.scaling
        v_m = obs.leader_velocity[..., 0]
        v = (1 - weight) * k.velocity(avoid[..., 0]) + weight * (
            v_m + k.velocity(keep[..., 0] - self.zero_error_rpm)
        )
        omega = (1 - weight) * k.omega(avoid[..., 1]) + weight * k.omega(keep[..., 1])
        seen = obs.leader_visible
        return np.where(seen, v, 0.0), np.where(seen, omega, 0.0)

    def __call__(self, obs, state):
        """Return ``(v, omega, state)`` for every robot, shape (runs, robots)."""
        ranges, last = hold_dropped(obs.ranges, obs.valid, state["last_ranges"])
        v, omega = self._commands(obs, ranges)
        return v, omega, {"last_ranges": last}

    def masked(self, obs, state, used):
        """Return what ``__call__`` returns, computing the commands of ``used`` robots only.

        The simulator's fast path, as :meth:`formation.controllers.FuzzyLeader.masked`: the
        state for every robot, the commands bit for bit where ``used`` is True, 0 elsewhere.
        """
        if not self._rows_ok:
            return self(obs, state)
        ranges, last = hold_dropped(obs.ranges, obs.valid, state["last_ranges"])
        v, omega = np.zeros(used.shape), np.zeros(used.shape)
        if used.any():
            names = ("pose", "leader_pose", "leader_visible", "leader_velocity", "a_d",
                     "phi_d", "b")  # fmt: skip
            v[used], omega[used] = self._commands(used_rows(obs, used, names), ranges[used])
        return v, omega, {"last_ranges": last}


class PIDFollower(_FollowerBase):
    """A follower with one PID per error channel of Eq. 16 (Eqs 24-26 of [1]_).

    Parameters
    ----------
    gains_x, gains_y, gains_theta : PIDGains
        For ``e_x`` (velocity), ``e_y`` and ``e_theta`` (turn rate).
    gains_avoid : PIDGains
        For the avoidance heading error (:func:`~formation.controllers.leader.avoidance_error`).
    cruise_px_s : float
        Avoidance velocity with a clear front, px/s.
    dt : float
        Control period, s.
    v_limit, omega_limit : float
        Actuator limits, px/s and rad/s (anti-windup limits of the PIDs).
    arbitration, sensor, leader_tolerance_px, radius
        As in :class:`FuzzyFollower`.

    Notes
    -----
    With :math:`w` the formation weight, the PIDs act on the blended errors:

    .. math::

        v = (1 - w) v_{avoid} + w v_m + \\mathrm{PID}_x(w e_x), \\qquad
        \\omega = \\mathrm{PID}_a((1 - w) e_{avoid}) + \\mathrm{PID}_y(w e_y)
                  + \\mathrm{PID}_\\theta(w e_\\theta).

    Eqs 24-26 give a PID per channel and nothing on how their outputs combine; this reads
    Eq. 24 as the velocity correction and Eqs 25-26 as two terms of the turn rate (errata C5).
    Their Ziegler-Nichols gains come from one loop model per channel
    (:func:`formation.controllers.ziegler_nichols_design`). The PIDs integrate only while the
    robot follows and sees its leader.

    Examples
    --------
    >>> g = PIDGains(kp=1.0)
    >>> f = PIDFollower(g, g, g, g, cruise_px_s=9.16, dt=0.1)
    >>> sorted(f.init_state(1, 2))[:2]
    ['avoid.derivative', 'avoid.integral']
    """

    def __init__(
        self,
        gains_x,
        gains_y,
        gains_theta,
        gains_avoid,
        *,
        cruise_px_s,
        dt,
        v_limit=np.inf,
        omega_limit=np.inf,
        arbitration=Arbitration(),
        sensor=SensorModel(),
        leader_tolerance_px=10.0,
        radius=constants.ROBOT_RADIUS_PX,
    ):
        super().__init__(arbitration=arbitration, sensor=sensor,
                         leader_tolerance_px=leader_tolerance_px, radius=radius)  # fmt: skip
        self.gains = {"x": gains_x, "y": gains_y, "theta": gains_theta, "avoid": gains_avoid}
        for name, g in self.gains.items():
            if not isinstance(g, PIDGains):
                raise TypeError(f"`gains_{name}` must be PIDGains, got {type(g).__name__}")
        self.cruise, self.dt = float(cruise_px_s), float(dt)
        self.limits = {
            "x": float(v_limit),
            "y": float(omega_limit),
            "theta": float(omega_limit),
            "avoid": float(omega_limit),
        }

    def init_state(self, n_runs, n_robots):
        """Return the per-run state: one PID memory per channel and the last valid readings."""
        state = {**self._base_state(n_runs, n_robots), "side": np.ones((n_runs, n_robots))}
        for name in self.gains:
            state.update(_pid_entries(name, (n_runs, n_robots)))
        return state

    def __call__(self, obs, state):
        """Return ``(v, omega, state)`` for every robot, shape (runs, robots)."""
        obstacles, weight, err, last = self._perceive(obs, state)
        side = turn_side(obstacles, state["side"])
        errors = {
            "x": weight * err[..., 0],
            "y": weight * err[..., 1],
            "theta": weight * err[..., 2],
            "avoid": (1 - weight)
            * avoidance_error(obstacles, side=side, max_range=self.sensor.max_range),
        }
        active = (obs.role == Role.FOLLOWER) & obs.leader_visible
        out, new_state = {}, {"last_ranges": last, "side": side}
        for name, gains in self.gains.items():
            out[name], entries = _pid_advance(
                name,
                errors[name],
                state,
                gains=gains,
                dt=self.dt,
                limit=self.limits[name],
                active=active,
            )
            new_state.update(entries)
        v_avoid = self.cruise * np.clip(obstacles[..., 1] / self.arbitration.clear_px, 0, 1)
        v = (1 - weight) * v_avoid + weight * obs.leader_velocity[..., 0] + out["x"]
        omega = out["avoid"] + out["y"] + out["theta"]
        seen = obs.leader_visible
        return np.where(seen, v, 0.0), np.where(seen, omega, 0.0), new_state


class DOKFollower(_FollowerBase):
    """A follower under Desai, Ostrowski and Kumar's l-psi law, with crisp avoidance.

    Parameters
    ----------
    k_a, k_phi : float
        Convergence rates of the separation and the bearing, 1/s (positive).
    gains_avoid : PIDGains
        The avoidance heading PID (as the PID leader's).
    cruise_px_s : float
        Avoidance velocity with a clear front, px/s.
    dt : float
        Control period, s.
    omega_limit : float
        Turn-rate limit, rad/s (anti-windup limit of the avoidance PID).
    arbitration, sensor, leader_tolerance_px, radius
        As in :class:`FuzzyFollower`.

    Notes
    -----
    :math:`(v_f, \\omega_f)` from :func:`formation.kinematics.dok_control` [2]_ with the leader's
    velocity (DOK assume it is known); then
    :math:`v = (1 - w) v_{avoid} + w v_f` and
    :math:`\\omega = \\mathrm{PID}_a((1 - w) e_{avoid}) + w\\,\\omega_f`.

    Examples
    --------
    >>> f = DOKFollower(k_a=1.0, k_phi=1.0, gains_avoid=PIDGains(kp=1.0), cruise_px_s=9.16,
    ...                 dt=0.1)
    >>> len(f.init_state(1, 2))
    6
    """

    def __init__(
        self,
        *,
        k_a,
        k_phi,
        gains_avoid,
        cruise_px_s,
        dt,
        omega_limit=np.inf,
        arbitration=Arbitration(),
        sensor=SensorModel(),
        leader_tolerance_px=10.0,
        radius=constants.ROBOT_RADIUS_PX,
    ):
        super().__init__(arbitration=arbitration, sensor=sensor,
                         leader_tolerance_px=leader_tolerance_px, radius=radius)  # fmt: skip
        for name, value in (("k_a", k_a), ("k_phi", k_phi)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"`{name}` must be finite and positive, got {value!r}")
        self.k_a, self.k_phi, self.gains_avoid = float(k_a), float(k_phi), gains_avoid
        self.cruise, self.dt, self.omega_limit = float(cruise_px_s), float(dt), float(omega_limit)

    def init_state(self, n_runs, n_robots):
        """Return the per-run state: the avoidance PID memory and the last valid readings."""
        return {
            **self._base_state(n_runs, n_robots),
            **_pid_entries("avoid", (n_runs, n_robots)),
            "side": np.ones((n_runs, n_robots)),
        }

    def __call__(self, obs, state):
        """Return ``(v, omega, state)`` for every robot, shape (runs, robots)."""
        obstacles, weight, _err, last = self._perceive(obs, state)
        a, phi = separation_bearing(obs.leader_pose, obs.pose, b=obs.b)
        v_f, w_f = dok_control(
            a=np.maximum(a, 1e-9),
            phi=phi,
            theta_m=obs.leader_pose[..., 2],
            theta_n=obs.pose[..., 2],
            v_m=obs.leader_velocity[..., 0],
            w_m=obs.leader_velocity[..., 1],
            a_d=obs.a_d,
            phi_d=obs.phi_d,
            b=np.maximum(obs.b, 1e-9),
            k_a=self.k_a,
            k_phi=self.k_phi,
        )
        side = turn_side(obstacles, state["side"])
        e_avoid = (1 - weight) * avoidance_error(
            obstacles, side=side, max_range=self.sensor.max_range
        )
        u, entries = _pid_advance(
            "avoid",
            e_avoid,
            state,
            gains=self.gains_avoid,
            dt=self.dt,
            limit=self.omega_limit,
            active=obs.role == Role.FOLLOWER,
        )
        v_avoid = self.cruise * np.clip(obstacles[..., 1] / self.arbitration.clear_px, 0, 1)
        v = (1 - weight) * v_avoid + weight * v_f
        omega = u + weight * w_f
        seen = obs.leader_visible
        new_state = {"last_ranges": last, "side": side, **entries}
        return np.where(seen, v, 0.0), np.where(seen, omega, 0.0), new_state
