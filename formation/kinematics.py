"""Unicycle and separation-bearing leader-follower kinematics (Eqs 1-16 of [1]_).

Poses are ``(..., 3)`` arrays ``(x, y, theta)`` in pixels and radians, in a right-handed world
frame (x to the right, y up, theta counter-clockwise from +x). Every function broadcasts over
leading batch axes.

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
"""

import numpy as np

__all__ = ["unicycle_step", "wrap_angle"]


def wrap_angle(angle):
    """Wrap angles to the half-open interval (-pi, pi].

    Parameters
    ----------
    angle : array_like
        Angles in radians, any shape.

    Returns
    -------
    ndarray
        The same angles, wrapped; ``pi`` and ``-pi`` both map to ``pi``.

    Examples
    --------
    >>> wrap_angle([0.0, 3 * np.pi / 2, -np.pi, np.pi])
    array([ 0.        , -1.57079633,  3.14159265,  3.14159265])
    """
    angle = np.asarray(angle, dtype=float)
    return np.pi - np.mod(np.pi - angle, 2.0 * np.pi)


def unicycle_step(pose, *, v, omega, dt):
    """Advance unicycle poses exactly over one step of constant ``(v, omega)`` (Eq. 2).

    Parameters
    ----------
    pose : (..., 3) array_like
        Poses ``(x, y, theta)`` in px, px, rad.
    v : array_like
        Linear velocity in px/s, broadcast against ``pose[..., 0]``.
    omega : array_like
        Angular velocity in rad/s, broadcast against ``pose[..., 0]``.
    dt : float or array_like
        Step length in s, non-negative.

    Returns
    -------
    ndarray, shape (..., 3)
        The poses after the step, with theta wrapped to (-pi, pi].

    Raises
    ------
    ValueError
        If ``pose`` has no last axis of length 3, or ``dt`` is negative or not finite.

    Notes
    -----
    Eq. 2 of [1]_, :math:`\\dot x = v\\cos\\theta`, :math:`\\dot y = v\\sin\\theta`,
    :math:`\\dot\\theta = \\omega`, integrates in closed form for constant inputs: the robot
    moves along a circular arc whose chord has length
    :math:`v\\,\\Delta t\\,\\mathrm{sinc}(\\omega\\Delta t/2)` and direction
    :math:`\\theta + \\omega\\Delta t/2`. Written with ``sinc``, the formula has no division by
    ``omega`` and stays exact and stable in the straight-line limit ``omega -> 0``.

    Examples
    --------
    >>> unicycle_step([0.0, 0.0, 0.0], v=1.0, omega=np.pi / 2, dt=1.0).round(6)
    array([0.63662 , 0.63662 , 1.570796])
    """
    pose = np.asarray(pose, dtype=float)
    if pose.ndim == 0 or pose.shape[-1] != 3:
        raise ValueError(f"`pose` must have shape (..., 3), got shape {pose.shape}")
    dt = np.asarray(dt, dtype=float)
    if not np.all(np.isfinite(dt)) or np.any(dt < 0):
        raise ValueError(f"`dt` must be finite and non-negative, got {dt}")
    v = np.asarray(v, dtype=float)
    omega = np.asarray(omega, dtype=float)
    x, y, theta = pose[..., 0], pose[..., 1], pose[..., 2]
    half_turn = 0.5 * omega * dt
    chord = v * dt * np.sinc(half_turn / np.pi)  # np.sinc(u) = sin(pi u) / (pi u)
    heading = theta + half_turn
    return np.stack(
        [x + chord * np.cos(heading), y + chord * np.sin(heading), wrap_angle(theta + omega * dt)],
        axis=-1,
    )
