"""What every controller shares: output scaling, arbitration, dropped readings, goal heading.

The paper's fuzzy controllers speak rpm and degrees (Section 3); the simulator speaks px/s and
rad/s. :class:`OutputScaling` is the one documented bridge. :class:`Arbitration` is the one
rule, applied to every controller alike, that decides how much a robot avoids obstacles and
how much it pursues its goal (the target for a leader, its formation spot for a follower),
because Table 1 has no goal input. See "Assumptions and errata" (rows C1-C6).

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
"""

import math
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from formation import constants, numerics
from formation.fuzzy.paper import paper_flc
from formation.fuzzy.systems import IT2System, T1System
from formation.kinematics import wrap_angle
from formation.sensors import SensorModel

__all__ = [
    "Arbitration",
    "OutputScaling",
    "goal_heading_error",
    "hold_dropped",
    "leader_ranges",
    "paper_scaling",
]

_RPM_TO_RAD_S = 2.0 * math.pi / 60.0


def _positive(name, value):
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"`{name}` must be finite and positive, got {value!r}")
    return value


@dataclass(frozen=True)
class OutputScaling:
    """Convert the fuzzy outputs (rpm, degrees) to unicycle commands (px/s, rad/s).

    Parameters
    ----------
    px_s_per_rpm : float
        Linear velocity per rpm of the velocity output, px/s per rpm, positive.
    steering_gain : float
        Turn rate per radian of steering, 1/s, positive: a steering output of ``s`` degrees
        asks the robot to turn ``s`` degrees in one second.

    Notes
    -----
    ``v = px_s_per_rpm * velocity_rpm`` and ``omega = -steering_gain * radians(steering_deg)``.
    The sign: the paper lists the steering terms LF, ST, RG across -180..180 degrees, so LF
    is negative (errata F6); in this package's y-up frame a left turn is a positive
    (counter-clockwise) omega, hence the minus. A "wheel model" with this gain would need a
    wheel radius of ``px_s_per_rpm / (2 pi / 60)`` px, far below a real wheel's: the paper's
    rpm cannot be literal wheel revolutions at its 9 px/s speeds (errata C1).

    Examples
    --------
    >>> s = OutputScaling(px_s_per_rpm=0.03)
    >>> float(s.velocity(300.0)), round(float(s.omega(-90.0)), 4)
    (9.0, 1.5708)
    """

    px_s_per_rpm: float
    steering_gain: float = 1.0

    def __post_init__(self):
        _positive("px_s_per_rpm", self.px_s_per_rpm)
        _positive("steering_gain", self.steering_gain)

    @classmethod
    def from_cruise(cls, flc, *, cruise_px_s, steering_gain=1.0):
        """Choose the velocity gain so that ``flc`` cruises at ``cruise_px_s`` in open space.

        Parameters
        ----------
        flc : fuzzy system
            An obstacle controller whose ``infer`` maps ``(left, front, right)`` px to
            ``(velocity rpm, steering deg)``.
        cruise_px_s : float
            The velocity, px/s, that its output with every sensor at its maximum (nothing in
            range) should give.
        steering_gain : float
            As in the class.

        Returns
        -------
        OutputScaling
            The scaling.
        """
        cruise_px_s = _positive("cruise_px_s", cruise_px_s)
        rpm = float(flc.infer(np.full(3, constants.SENSOR_MAX_RANGE_PX))[0])
        return cls(px_s_per_rpm=cruise_px_s / rpm, steering_gain=steering_gain)

    def velocity(self, rpm):
        """Return the linear velocity, px/s, of a velocity output in rpm."""
        return self.px_s_per_rpm * np.asarray(rpm, dtype=float)

    def omega(self, steering_deg):
        """Return the turn rate, rad/s, of a steering output in degrees (LF negative)."""
        return -self.steering_gain * np.radians(np.asarray(steering_deg, dtype=float))

    def rpm(self, v):
        """Return the velocity output, rpm, that gives a linear velocity ``v`` px/s."""
        return np.asarray(v, dtype=float) / self.px_s_per_rpm

    def omega_rpm(self, omega):
        """Return a turn rate given in rad/s in revolutions per minute (Figs 10-11)."""
        return np.asarray(omega, dtype=float) / _RPM_TO_RAD_S


def paper_scaling(*, steering_gain=1.0):
    """Return the scaling under which the IT2 controller cruises at the paper's 9.16 px/s.

    Section 3 gives the IT2 controller's reference velocity as 9.16 px/s; the velocity gain
    is chosen so that its output with nothing in sensor range maps to exactly that. The same
    scaling serves every controller, so the type-1 controllers' cruise follows from their own
    outputs (the paper reports 8.99 px/s).

    Examples
    --------
    >>> round(paper_scaling().px_s_per_rpm, 6)
    0.027832
    """
    return OutputScaling.from_cruise(
        paper_flc("it2"),
        cruise_px_s=constants.REFERENCE_VELOCITY_IT2_PX_S,
        steering_gain=steering_gain,
    )


@dataclass(frozen=True)
class Arbitration:
    """How much a robot avoids obstacles and how much it pursues its goal.

    Parameters
    ----------
    near_px : float
        Nearest reading, px, at and below which the robot only avoids.
    clear_px : float
        Nearest reading, px, at and above which it only pursues its goal; > ``near_px``.

    Notes
    -----
    With :math:`d` the nearest of the three readings, the goal's weight is
    :math:`w = \\mathrm{clip}((d - d_{near}) / (d_{clear} - d_{near}), 0, 1)` and a robot's
    command is :math:`(1 - w)\\,u_{avoid} + w\\,u_{goal}`, for velocity and turn rate alike.
    The defaults are one and three robot diameters: 35 px, touching distance for two robots
    side by side, and 105 px, where the paper controllers' Near and Far sets cross
    (``data/fuzzy/paper_controllers.toml``). The same rule serves every controller (errata C2).

    Examples
    --------
    >>> Arbitration().goal_weight([[300.0, 70.0, 300.0]]).round(3).tolist()
    [0.5]
    """

    near_px: float = constants.ROBOT_DIAMETER_PX
    clear_px: float = 3.0 * constants.ROBOT_DIAMETER_PX

    def __post_init__(self):
        _positive("near_px", self.near_px)
        _positive("clear_px", self.clear_px)
        if self.clear_px <= self.near_px:
            raise ValueError(
                f"`clear_px` must exceed `near_px` ({self.near_px}), got {self.clear_px}"
            )

    def goal_weight(self, ranges):
        """Return the goal's weight in [0, 1] for readings ``(..., 3)``, shape ``(...)``."""
        ranges = np.asarray(ranges, dtype=float)
        # The nearest reading, sensor by sensor: exact, and quicker than np.min over the short
        # last axis of a batch.
        nearest = ranges[..., 0].copy()
        for k in range(1, ranges.shape[-1]):
            np.minimum(nearest, ranges[..., k], out=nearest)
        return np.clip((nearest - self.near_px) / (self.clear_px - self.near_px), 0.0, 1.0)


def goal_heading_error(pose, target):
    """Return the angle from each robot's heading to the target, rad in (-pi, pi].

    Parameters
    ----------
    pose : (..., 3) array_like
        Robot poses.
    target : (..., 2) array_like
        Target points, broadcast against ``pose[..., :2]``.

    Examples
    --------
    >>> float(goal_heading_error([0.0, 0.0, 0.0], [0.0, 10.0])) == np.pi / 2
    True
    """
    pose = np.asarray(pose, dtype=float)
    d = np.asarray(target, dtype=float) - pose[..., :2]
    return wrap_angle(numerics.arctan2(d[..., 1], d[..., 0]) - pose[..., 2])


def hold_dropped(ranges, valid, last):
    """Replace dropped readings by the last valid reading of the same sensor.

    Parameters
    ----------
    ranges, valid : (..., 3) array_like
        Readings and their validity (the simulator marks a dropped reading invalid).
    last : (..., 3) array_like
        The last valid readings (the sensor maximum before any reading arrived).

    Returns
    -------
    used : ndarray
        The readings a controller should use.
    last : ndarray
        The updated last valid readings (equal to ``used``).

    Examples
    --------
    >>> hold_dropped([10.0, 300.0], [True, False], [50.0, 40.0])[0].tolist()
    [10.0, 40.0]
    """
    used = np.where(valid, np.asarray(ranges, dtype=float), np.asarray(last, dtype=float))
    return used, used


def leader_ranges(
    pose, leader_pose, visible, *, sensor=SensorModel(), radius=constants.ROBOT_RADIUS_PX
):
    """Return the readings each robot's sensors would give of its own leader's disc alone.

    A follower knows where its leader is (it observes it), so it can tell which of its
    readings is its leader rather than an obstacle: this is the reading it would expect.

    Parameters
    ----------
    pose, leader_pose : (..., 3) array_like
        The robots' poses and their leaders' poses.
    visible : (...) array_like of bool
        Whether each robot sees a leader; where not, the result is ``inf``.
    sensor : SensorModel
        Sensor layout.
    radius : float
        Robot radius, px (rays start on the rim and hit the leader's rim).

    Returns
    -------
    ndarray, shape (..., n_sensors)
        Expected rim-to-rim reading along each sensor ray, ``inf`` where the ray misses.

    Examples
    --------
    >>> ray = SensorModel(beam_width=0.0, rays_per_beam=1)
    >>> leader_ranges([0.0, 0.0, 0.0], [100.0, 0.0, 0.0], True, sensor=ray).round(2).tolist()
    [inf, 65.0, inf]
    """
    pose = np.asarray(pose, dtype=float)
    rel = (np.asarray(leader_pose, dtype=float) - pose)[..., None, :2]
    rays = pose[..., 2, None] + np.asarray(sensor.ray_angles)
    d = np.stack([numerics.cos(rays), numerics.sin(rays)], axis=-1)
    along = np.sum(rel * d, axis=-1)
    miss2 = np.sum(rel * rel, axis=-1) - along * along
    with np.errstate(invalid="ignore"):
        t = along - np.sqrt(radius * radius - miss2)
    hit = (miss2 <= radius * radius) & (along > 0) & np.asarray(visible, dtype=bool)[..., None]
    t = np.where(hit, np.maximum(t - radius, 0.0), np.inf)
    return t.reshape(*t.shape[:-1], len(sensor.angles), sensor.rays_per_beam).min(axis=-1)


def leader_ranges_compiled(
    pose, leader_pose, visible, *, sensor, radius=constants.ROBOT_RADIUS_PX
):
    """:func:`leader_ranges` of float ``pose``, ``leader_pose`` and bool ``visible``, bit for
    bit, by the compiled kernel :func:`formation.world.kernels.leader_echo`.

    The kernel casts each distinct ray direction once (neighbouring beams share their edge
    rays: the same angles give the same bits) and takes the beam minimum ray by ray (exact in
    any order); ``tests/test_controllers.py`` checks it against :func:`leader_ranges`.
    """
    from formation.world.kernels import leader_echo  # numba: imported on first use only

    unique, index = sensor._exact_rays
    shape = np.broadcast_shapes(pose.shape[:-1], leader_pose.shape[:-1], visible.shape)

    def flat(a):
        if a.shape != shape:  # the simulator's arrays already have the shape: no broadcast
            a = np.broadcast_to(a, shape)
        return np.ascontiguousarray(a.reshape(-1))

    out = np.empty((math.prod(shape), index.shape[0]))
    leader_echo(flat(pose[..., 0]), flat(pose[..., 1]), flat(pose[..., 2]),
                flat(leader_pose[..., 0]), flat(leader_pose[..., 1]), flat(visible), unique,
                index, float(radius), out)  # fmt: skip
    return out.reshape(*shape, index.shape[0])


# --- the simulator's fast path: computing only the robots whose command is used ------------


def used_rows(obs, used, names):
    """The robots ``used`` of an observation, as an observation-like namespace.

    Each (R, N, ...) array named in ``names`` is gathered to (n, ...), row ``j`` being robot
    ``robots[j]`` of run ``runs[j]`` with ``runs, robots = np.nonzero(used)``; ``target``
    (one per run) is gathered likewise to (n, 2). Every function of the controllers works
    elementwise over robots, so on these rows it gives the values it gives them in the batch.
    """
    runs, robots = np.nonzero(used)
    rows = {name: getattr(obs, name)[runs, robots] for name in names if name != "target"}
    if "target" in names:
        rows["target"] = obs.target[runs]
    return SimpleNamespace(**rows)


def rows_safe(*systems):
    """Whether :func:`infer_clipped` on gathered rows gives every system's batch results (our
    systems' centre-of-sets paths, whose products are fixed-order sums; the type-1 centroid
    defuzzifier and foreign systems are not checked)."""
    return all(
        isinstance(s, IT2System) or (isinstance(s, T1System) and s.defuzzifier == "cos")
        for s in systems
    )


def infer_clipped(flc, x):
    """``flc.infer`` of a batch or of rows gathered from one, inputs beyond the domains clipped.

    Our systems give a row the same bits in any batch (their products are
    :func:`formation.numerics.matmul`'s fixed-order sums), so the simulator's fast path may
    infer only the robots whose command is used (:func:`used_rows`).
    """
    return flc.infer(x, out_of_domain="clip")
