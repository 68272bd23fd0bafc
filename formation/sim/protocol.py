"""The controller protocol: what a controller sees each step, and two simple controllers.

A controller is any object with ``init_state(n_runs, n_robots) -> state`` and
``__call__(obs, state) -> (v, omega, state)``: ``obs`` is an :class:`Observation` (arrays with
the live runs first), ``v`` and ``omega`` are (runs, robots) in px/s and rad/s, and ``state``
is a dict of arrays whose first axis is the run axis. Every robot is offered the command of
the controller of its current :class:`Role`. :class:`ConstantController` and
:class:`GoToTarget` are the smallest examples of the protocol.
"""

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from formation import numerics
from formation.kinematics import wrap_angle

__all__ = ["ConstantController", "GoToTarget", "Observation", "Role"]


class Role(IntEnum):
    """A robot's role in its formation."""

    LEADER = 0
    FOLLOWER = 1


@dataclass(frozen=True)
class Observation:
    """What the controllers see at one control step; every array has the runs first.

    Every array is read-only: a controller cannot change the simulator's state through it.

    Attributes
    ----------
    t : (R,) ndarray
        Time, s.
    dt : float
        Control period, s.
    pose : (R, N, 3) ndarray
        Each robot's own pose (odometry; exact in this simulator), px, px, rad.
    velocity : (R, N, 2) ndarray
        Each robot's current ``(v, omega)``, px/s and rad/s (what it applied last step).
    ranges : (R, N, 3) ndarray
        Range readings (left, front, right) from the rim, px, in ``[0, max_range]``.
    valid : (R, N, 3) ndarray of bool
        False for a dropped reading, whose value in ``ranges`` is then ``max_range`` (never NaN).
    target : (R, 2) ndarray
        The target's centre, px.
    target_radius : (R,) ndarray
        The target's radius, px.
    role : (R, N) ndarray of int
        :class:`Role` values: 0 leader, 1 follower.
    leader_index : (R, N) ndarray of int
        The robot each robot follows, -1 for none.
    leader_pose : (R, N, 3) ndarray
        Pose of each robot's assigned leader (what a follower receives); zeros when it has
        none or the leader is not visible.
    leader_velocity : (R, N, 2) ndarray
        ``(v, omega)`` of that leader; zeros likewise.
    leader_visible : (R, N) ndarray of bool
        False when a robot has no leader or its leader has disappeared.
    a_d, phi_d, b : (R, N) ndarray
        Formation targets: desired distance (px) and bearing (rad) of each follower's offset
        point from its leader, and the offset point's distance ahead of the centre (px).
    alive : (R, N) ndarray of bool
        Robots that can move: present, not crashed, not stopped by a failure.
    crashed : (R, N) ndarray of bool
        Robots that have collided (they stay where they hit).
    present : (R, N) ndarray of bool
        Robots that exist (False after a "disappear" failure).
    """

    t: np.ndarray
    dt: float
    pose: np.ndarray
    velocity: np.ndarray
    ranges: np.ndarray
    valid: np.ndarray
    target: np.ndarray
    target_radius: np.ndarray
    role: np.ndarray
    leader_index: np.ndarray
    leader_pose: np.ndarray
    leader_velocity: np.ndarray
    leader_visible: np.ndarray
    a_d: np.ndarray
    phi_d: np.ndarray
    b: np.ndarray
    alive: np.ndarray
    crashed: np.ndarray
    present: np.ndarray

    def __post_init__(self):
        for name, value in vars(self).items():
            if isinstance(value, np.ndarray):
                view = value.view()
                view.flags.writeable = False
                object.__setattr__(self, name, view)

    @property
    def n_runs(self) -> int:
        """Number of runs in this observation (live runs only)."""
        return self.pose.shape[0]


class ConstantController:
    """A trivial controller: every robot gets the same constant ``(v, omega)``.

    Parameters
    ----------
    v : float
        Velocity, px/s.
    omega : float
        Turn rate, rad/s.

    Examples
    --------
    >>> c = ConstantController(9.0, 0.0)
    >>> c.init_state(2, 2)
    {}
    """

    def __init__(self, v=0.0, omega=0.0):
        self.v = float(v)
        self.omega = float(omega)

    def init_state(self, n_runs, n_robots):
        """Return the (empty) per-run state."""
        return {}

    def __call__(self, obs: Observation, state):
        """Return ``(v, omega, state)`` with ``v`` and ``omega`` of shape (R, N)."""
        shape = obs.role.shape
        return np.full(shape, self.v), np.full(shape, self.omega), state


class GoToTarget:
    """A simple demonstration controller: turn towards the target and drive (no avoidance).

    Parameters
    ----------
    v : float
        Cruise velocity, px/s, scaled by ``max(cos(heading error), 0)``.
    gain : float
        Turn rate per radian of heading error, 1/s.

    Examples
    --------
    >>> GoToTarget().init_state(3, 2)
    {}
    """

    def __init__(self, v=9.0, gain=2.0):
        self.v = float(v)
        self.gain = float(gain)

    def init_state(self, n_runs, n_robots):
        """Return the (empty) per-run state."""
        return {}

    def __call__(self, obs: Observation, state):
        """Return ``(v, omega, state)`` steering each robot at ``obs.target``."""
        d = obs.target[:, None, :] - obs.pose[..., :2]
        err = wrap_angle(numerics.arctan2(d[..., 1], d[..., 0]) - obs.pose[..., 2])
        return self.v * np.maximum(numerics.cos(err), 0.0), self.gain * err, state
