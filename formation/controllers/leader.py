"""Leader controllers: obstacle avoidance from three range sensors plus goal seeking.

A leader drives to the target while avoiding what its left, front and right sensors see
(Section 4 of [1]_). Table 1 has no goal input, so every leader here combines an *avoidance*
command from its own controller with a *goal* command toward the target through the same
:class:`~formation.controllers.common.Arbitration` (errata C2):

- :class:`FuzzyLeader`: the avoidance command is one of the paper's fuzzy controllers (IT2 with
  Table 1, type-1 with 8 or 27 rules); the goal command turns toward the target with the same
  steering scale (a heading error of ``e`` asks for ``e`` of steering, turned in one second);
  the velocity is always the fuzzy controller's.
- :class:`PIDLeader`: a PID on a heading-error signal (Section 4.2), Ziegler-Nichols tuned;
  the signal blends the heading error to the target with a crisp avoidance error built from
  the same three readings, and the velocity slows in proportion to the front clearance.

Both are controllers in the simulator's sense: ``init_state(n_runs, n_robots)`` and
``__call__(obs, state) -> (v, omega, state)`` on arrays of shape (runs, robots).

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
"""

import math

import numpy as np

from formation import constants
from formation.controllers.common import (
    Arbitration,
    OutputScaling,
    goal_heading_error,
    hold_dropped,
    infer_clipped,
    rows_safe,
    used_rows,
)
from formation.controllers.pid import PIDGains, pid_init, pid_step
from formation.sensors import SensorModel
from formation.sim.protocol import Role

__all__ = ["FuzzyLeader", "PIDLeader", "avoidance_error", "turn_side"]


def _held_ranges(obs, state):
    """Readings with dropouts replaced by the last valid value (errata C4)."""
    return hold_dropped(obs.ranges, obs.valid, state["last_ranges"])


def _initial_ranges(n_runs, n_robots, sensor):
    """Nothing in range yet: every sensor at the model's maximum (the last valid readings)."""
    return np.full((n_runs, n_robots, len(sensor.angles)), sensor.max_range)


class FuzzyLeader:
    """A leader driven by one of the paper's fuzzy controllers, with goal seeking.

    Parameters
    ----------
    flc : fuzzy system
        Maps ``(left, front, right)`` readings in px, shape ``(..., 3)``, to
        ``(velocity rpm, steering deg)``; e.g. ``formation.fuzzy.paper_flc("it2")``.
    scaling : OutputScaling
        rpm and degrees to px/s and rad/s.
    arbitration : Arbitration
        Avoidance/goal blending, the same for every leader.
    sensor : SensorModel
        The sensors the readings come from (the simulation's ``SimConfig.sensor``): before a
        first valid reading, every sensor reads its maximum range.

    Notes
    -----
    With :math:`(u_v, u_s)` the fuzzy outputs, :math:`e_g` the heading error to the target
    and :math:`w` the goal weight,

    .. math::

        v = k_v u_v, \\qquad
        \\omega = (1 - w)\\,(-k_s\\,u_s) + w\\,k_s\\,\\mathrm{clip}(e_g, -\\pi, \\pi),

    where :math:`k_v, k_s` are the scaling's gains (:math:`u_s` in radians). Readings beyond
    the fuzzy input domain (a sensor longer than the paper's 300 px) saturate at its edge.

    Examples
    --------
    >>> from formation.fuzzy import paper_flc
    >>> from formation.controllers.common import paper_scaling
    >>> leader = FuzzyLeader(paper_flc("it2"), scaling=paper_scaling())
    >>> sorted(leader.init_state(2, 2))
    ['last_ranges']
    """

    def __init__(self, flc, *, scaling: OutputScaling, arbitration=Arbitration(),
                 sensor=SensorModel()):  # fmt: skip
        if not isinstance(scaling, OutputScaling):
            raise TypeError(f"`scaling` must be an OutputScaling, got {type(scaling).__name__}")
        if not isinstance(arbitration, Arbitration):
            raise TypeError(
                f"`arbitration` must be an Arbitration, got {type(arbitration).__name__}"
            )
        if not isinstance(sensor, SensorModel):
            raise TypeError(f"`sensor` must be a SensorModel, got {type(sensor).__name__}")
        self.flc, self.scaling, self.arbitration, self.sensor = flc, scaling, arbitration, sensor
        self._rows_ok = rows_safe(flc)

    def init_state(self, n_runs, n_robots):
        """Return the per-run state: the last valid readings (the sensor maximum at first)."""
        return {"last_ranges": _initial_ranges(n_runs, n_robots, self.sensor)}

    def avoid(self, ranges):
        """Return the fuzzy controller's ``(v, omega)`` for readings ``(..., 3)``."""
        out = infer_clipped(self.flc, ranges)
        return self.scaling.velocity(out[..., 0]), self.scaling.omega(out[..., 1])

    def _commands(self, ranges, pose, target):
        """``(v, omega)`` from held readings, poses and targets of matching shapes."""
        v, w_avoid = self.avoid(ranges)
        e_goal = goal_heading_error(pose, target)
        w_goal = self.scaling.steering_gain * e_goal
        weight = self.arbitration.goal_weight(ranges)
        omega = (1.0 - weight) * w_avoid + weight * w_goal
        return v, omega

    def __call__(self, obs, state):
        """Return ``(v, omega, state)`` for every robot, shape (runs, robots)."""
        ranges, last = _held_ranges(obs, state)
        v, omega = self._commands(ranges, obs.pose, obs.target[:, None, :])
        return v, omega, {"last_ranges": last}

    def masked(self, obs, state, used):
        """Return what ``__call__`` returns, computing the commands of ``used`` robots only.

        The simulator's fast path (see :func:`formation.sim.simulate`): the state is that of
        ``__call__`` for every robot, the commands are its commands where ``used`` (runs,
        robots) is True, bit for bit, and 0 elsewhere.
        """
        if not self._rows_ok:
            return self(obs, state)
        ranges, last = _held_ranges(obs, state)
        v, omega = np.zeros(used.shape), np.zeros(used.shape)
        if used.any():
            rows = used_rows(obs, used, ("pose", "target"))
            v[used], omega[used] = self._commands(ranges[used], rows.pose, rows.target)
        return v, omega, {"last_ranges": last}


def _checked_ranges(ranges):
    """``ranges`` as a float array; ValueError unless (..., 3), finite and non-negative."""
    r = np.asarray(ranges, dtype=float)
    if r.ndim == 0 or r.shape[-1] != 3:
        raise ValueError(f"`ranges` must have shape (..., 3), got shape {r.shape}")
    if not (r >= 0).all() or not np.isfinite(r).all():  # NaN fails the first test
        bad = r[~((r >= 0) & np.isfinite(r))].flat[0]
        raise ValueError(f"`ranges` must be finite and non-negative, px, got {bad} in it")
    return r


def turn_side(ranges, previous=None, *, hysteresis_px=20.0):
    """Return the side to turn away from obstacles: +1 left (the more open), -1 right.

    Parameters
    ----------
    ranges : (..., 3) array_like
        ``(left, front, right)`` readings, px.
    previous : array_like, optional
        The side chosen at the previous step. While the two sides read within
        ``hysteresis_px`` of each other the robot keeps it, so that noise between two nearly
        equal sides does not flip the turn every step. Without it, a tie turns left (Table 1's
        rule 6, F N F -> LF).
    hysteresis_px : float
        Width of the band, px, in which the previous side is kept.

    Returns
    -------
    ndarray
        +1 or -1, shape ``ranges.shape[:-1]``.

    Raises
    ------
    ValueError
        If ``ranges`` is not (..., 3), not finite or negative.

    Examples
    --------
    >>> turn_side([100.0, 50.0, 90.0], previous=-1.0).tolist()  # within the band: keep
    -1.0
    >>> turn_side([100.0, 50.0, 60.0], previous=-1.0).tolist()  # left clearly more open
    1.0
    """
    r = _checked_ranges(ranges)
    gap = r[..., 0] - r[..., 2]
    keep = np.where(gap >= 0, 1.0, -1.0) if previous is None else np.asarray(previous, float)
    return np.where(gap > hysteresis_px, 1.0, np.where(gap < -hysteresis_px, -1.0, keep))


def avoidance_error(ranges, *, side=None, max_range=constants.SENSOR_MAX_RANGE_PX):
    """Return a crisp avoidance heading error, rad, from ``(left, front, right)`` readings.

    Parameters
    ----------
    ranges : (..., 3) array_like
        Readings in px, in ``[0, max_range]``.
    side : array_like, optional
        The side to turn toward when the front is blocked, +1 left or -1 right
        (:func:`turn_side`); by default the more open side, left at a tie.
    max_range : float
        The sensors' maximum, px.

    Returns
    -------
    ndarray
        Positive to turn left. With readings normalised by ``max_range``,
        ``side (pi/2) (1 - front) + (pi/6) (left - right)``: a front obstacle turns the robot
        toward the chosen side, harder the nearer it is (Table 1's rows 2, 5 and 6), and a
        nearer side pushes it away (rows 4 and 7).

    Raises
    ------
    ValueError
        If ``ranges`` is not (..., 3), not finite or negative.

    Examples
    --------
    >>> avoidance_error([300.0, 0.0, 300.0]).round(4).tolist()  # wall ahead: hard left
    1.5708
    >>> float(avoidance_error([300.0, 300.0, 300.0]))  # nothing near: no avoidance
    0.0
    """
    r = _checked_ranges(ranges) / max_range
    left, front, right = r[..., 0], r[..., 1], r[..., 2]
    side = turn_side(ranges) if side is None else np.asarray(side, dtype=float)
    return side * (math.pi / 2) * (1.0 - front) + (math.pi / 6) * (left - right)


class PIDLeader:
    """A leader steered by a PID on its heading error, with crisp obstacle avoidance.

    Parameters
    ----------
    gains : PIDGains
        Heading-loop gains (Ziegler-Nichols: see
        :func:`formation.controllers.ziegler_nichols_design`).
    cruise_px_s : float
        Velocity with a clear front, px/s (the fuzzy leaders' open-space cruise, 9.16).
    arbitration : Arbitration
        Avoidance/goal blending, the same for every leader.
    dt : float
        Control period, s.
    omega_limit : float
        The actuator's turn-rate limit, rad/s (the PID's anti-windup limit).
    sensor : SensorModel
        The sensors the readings come from (``SimConfig.sensor``): the avoidance error
        normalises readings by its maximum range.

    Notes
    -----
    The PID acts on :math:`e = (1 - w)\\,e_{avoid} + w\\,e_g` (:func:`avoidance_error`, the
    goal heading error :math:`e_g`, the arbitration weight :math:`w`):
    :math:`\\omega = \\mathrm{PID}(e)` (Eq. 26 of [1]_ on a heading error), and
    :math:`v = v_{cruise}\\,\\mathrm{clip}(r_{front} / d_{clear}, 0, 1)`. The PID integrates
    only while the robot leads; a robot that takes over starts from a zero state.

    Examples
    --------
    >>> leader = PIDLeader(PIDGains(kp=2.0, ki=1.0, kd=0.1), cruise_px_s=9.16, dt=0.1)
    >>> sorted(leader.init_state(1, 2))
    ['blocked', 'derivative', 'integral', 'last_ranges', 'previous', 'primed', 'side']
    """

    def __init__(
        self,
        gains: PIDGains,
        *,
        cruise_px_s,
        arbitration=Arbitration(),
        dt,
        omega_limit=np.inf,
        sensor=SensorModel(),
    ):
        if not isinstance(gains, PIDGains):
            raise TypeError(f"`gains` must be PIDGains, got {type(gains).__name__}")
        cruise_px_s, dt = float(cruise_px_s), float(dt)
        if not (math.isfinite(cruise_px_s) and cruise_px_s > 0):
            raise ValueError(f"`cruise_px_s` must be finite and positive, got {cruise_px_s}")
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"`dt` must be finite and positive, got {dt}")
        if not isinstance(sensor, SensorModel):
            raise TypeError(f"`sensor` must be a SensorModel, got {type(sensor).__name__}")
        self.gains, self.cruise, self.arbitration = gains, cruise_px_s, arbitration
        self.dt, self.omega_limit, self.sensor = dt, float(omega_limit), sensor

    def init_state(self, n_runs, n_robots):
        """Return the per-run state: PID memory, turn side, blocked front, last valid readings."""
        return {
            **pid_init((n_runs, n_robots)),
            "last_ranges": _initial_ranges(n_runs, n_robots, self.sensor),
            "side": np.ones((n_runs, n_robots)),
            "blocked": np.zeros((n_runs, n_robots), dtype=bool),
        }

    def __call__(self, obs, state):
        """Return ``(v, omega, state)`` for every robot, shape (runs, robots)."""
        ranges, last = _held_ranges(obs, state)
        e_goal = goal_heading_error(obs.pose, obs.target[:, None, :])
        weight = self.arbitration.goal_weight(ranges)
        # At a tie, keep turning the way the robot turned while its front stayed blocked;
        # a newly blocked front turns it toward the target's side.
        toward_goal = np.where(e_goal >= 0, 1.0, -1.0)
        blocked = ranges[..., 1] < self.arbitration.clear_px
        side = turn_side(ranges, np.where(state["blocked"], state["side"], toward_goal))
        avoid = avoidance_error(ranges, side=side, max_range=self.sensor.max_range)
        error = (1.0 - weight) * avoid + weight * e_goal
        pid = {k: state[k] for k in ("integral", "previous", "derivative", "primed")}
        omega, new = pid_step(error, pid, gains=self.gains, dt=self.dt, limit=self.omega_limit)
        leading = obs.role == Role.LEADER
        fresh = pid_init(leading.shape)
        new = {k: np.where(leading, new[k], fresh[k]) for k in new}
        v = self.cruise * np.clip(ranges[..., 1] / self.arbitration.clear_px, 0.0, 1.0)
        return v, omega, {**new, "last_ranges": last, "side": side, "blocked": blocked}
