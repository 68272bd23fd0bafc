"""Unicycle and separation-bearing leader-follower kinematics (Eqs 1-16 of [1]_).

Poses are ``(..., 3)`` arrays ``(x, y, theta)`` in pixels and radians, in a right-handed world
frame (x to the right, y up, theta counter-clockwise from +x); ``(x, y)`` is the robot's centre,
the point Eq. 2 moves. Every function broadcasts over leading batch axes.

The formation geometry is Desai, Ostrowski and Kumar's l-psi model [2]_, which the paper's
Eqs 12-13 match. The follower ``n`` carries an *offset point* ``P_n`` at distance ``b`` ahead
of its centre along its heading; the *separation* ``a`` is the distance from the leader's
centre to ``P_n`` and the *bearing* ``phi`` is the angle of that leader-to-point vector,
measured counter-clockwise from the leader's heading:

.. math::

    P_n = C_n + b\\,e(\\theta_n) = C_m + a\\,e(\\theta_m + \\phi),
    \\qquad e(\\alpha) = (\\cos\\alpha, \\sin\\alpha).

Where the paper's printed equations had to be read rather than copied (Eqs 3, 5, 6, 8-11, 16),
the reading is derived in the docstring and listed in the book's "Assumptions and errata".

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
.. [2] J. P. Desai, J. P. Ostrowski, V. Kumar, "Modeling and control of formations of
   nonholonomic mobile robots", IEEE Transactions on Robotics and Automation 17(6),
   pp. 905-908, 2001.
"""

import numpy as np

from formation import numerics

__all__ = [
    "desired_follower_pose",
    "dok_control",
    "dok_rollout",
    "follower_error",
    "follower_error_unchecked",
    "follower_pose_from_separation_bearing",
    "follower_start_pose",
    "formation_rates",
    "offset_point",
    "offset_point_velocity",
    "relative_offset",
    "relative_offset_rate",
    "separation_bearing",
    "separation_bearing_unchecked",
    "unicycle_step",
    "unicycle_step_unchecked",
    "unicycle_velocity",
    "wrap_angle",
]


# --- validation helpers (public functions validate, then trust) -------------------------------


def _show(arr):
    return np.array2string(np.asarray(arr), threshold=6, precision=6)


def _finite(name, value):
    """``value`` as a float array; ValueError naming ``name`` unless every entry is finite."""
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"`{name}` must be finite, got {_show(arr)}")
    return arr


def _pose(name, value):
    """``value`` as a finite ``(..., 3)`` pose array."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"`{name}` must have shape (..., 3), got shape {arr.shape}")
    return _finite(name, arr)


def _at_least(name, arr, bound, *, strict):
    bad = arr <= bound if strict else arr < bound
    if np.any(bad):
        rule = "positive" if (strict and bound == 0) else f">= {bound}"
        raise ValueError(f"`{name}` must be {rule}, got {_show(arr)}")
    return arr


def _batch_shape(shapes):
    """Broadcast the named batch shapes; ValueError naming the first one that does not fit."""
    shape, seen = (), []
    for name, arr_shape in shapes.items():
        try:
            shape = np.broadcast_shapes(shape, arr_shape)
        except ValueError:
            raise ValueError(
                f"`{name}` has batch shape {arr_shape}, which does not broadcast against "
                f"{', '.join(f'`{s}`' for s in seen)} (batch shape {shape})"
            ) from None
        seen.append(name)
    return shape


def _broadcast(arrays):
    """Broadcast a dict of named arrays together, naming the first misfit on failure."""
    shape = _batch_shape({name: arr.shape for name, arr in arrays.items()})
    return [np.broadcast_to(arr, shape) for arr in arrays.values()]


def _unit(angle):
    """The unit vectors ``e(angle) = (cos, sin)`` on a new last axis."""
    return np.stack([numerics.cos(angle), numerics.sin(angle)], axis=-1)


# --- one robot: Eqs 1-4 ---------------------------------------------------------------------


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
    return _wrap(np.asarray(angle, dtype=float))


def _wrap(angle):
    """:func:`wrap_angle` of a float array (no conversion)."""
    return np.pi - np.mod(np.pi - angle, 2.0 * np.pi)


def unicycle_velocity(pose, *, v, omega):
    """Evaluate the unicycle model, the pose's time derivative under ``(v, omega)`` (Eq. 2).

    Parameters
    ----------
    pose : (..., 3) array_like
        Poses ``(x, y, theta)`` in px, px, rad; finite.
    v : array_like
        Linear velocity in px/s, broadcast against ``pose[..., 0]``; finite.
    omega : array_like
        Angular velocity in rad/s, broadcast against ``pose[..., 0]``; finite.

    Returns
    -------
    ndarray, shape (..., 3)
        ``(x_dot, y_dot, theta_dot)`` in px/s, px/s, rad/s.

    Raises
    ------
    ValueError
        If ``pose`` is not ``(..., 3)``, an input is not finite, or the shapes do not broadcast.

    Notes
    -----
    Eq. 2 of [1]_ (Eq. 1 with :math:`T_{NH}(q)` written out):

    .. math::

        \\dot x = v\\cos\\theta, \\qquad \\dot y = v\\sin\\theta, \\qquad
        \\dot\\theta = \\omega .

    The centre's velocity is along the heading, so its sideways component vanishes: this is
    the non-holonomic constraint :math:`\\dot y\\cos\\theta - \\dot x\\sin\\theta = 0`. (The
    paper's Eq. 3 prints :math:`b\\dot\\theta_m` on the right-hand side, which is the sideways
    velocity of the offset point, see :func:`offset_point_velocity`.)

    Examples
    --------
    >>> unicycle_velocity([0.0, 0.0, np.pi / 2], v=2.0, omega=0.5).round(6)
    array([0. , 2. , 0.5])
    """
    pose = _pose("pose", pose)
    v, omega = _finite("v", v), _finite("omega", omega)
    theta, v, omega = _broadcast({"pose": pose[..., 2], "v": v, "omega": omega})
    return np.stack([v * numerics.cos(theta), v * numerics.sin(theta), omega], axis=-1)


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
        If ``pose`` has no last axis of length 3, ``dt`` is negative or not finite, or the
        shapes of ``pose``, ``v``, ``omega`` and ``dt`` do not broadcast.

    Notes
    -----
    Eq. 2 of [1]_, :math:`\\dot x = v\\cos\\theta`, :math:`\\dot y = v\\sin\\theta`,
    :math:`\\dot\\theta = \\omega`, integrates in closed form for constant inputs: the robot
    moves along a circular arc whose chord has length
    :math:`v\\,\\Delta t\\,\\mathrm{sinc}(\\omega\\Delta t/2)` and direction
    :math:`\\theta + \\omega\\Delta t/2`. Written with ``sinc``, the formula has no division by
    ``omega`` and stays exact and stable in the straight-line limit ``omega -> 0``.

    Non-finite poses or velocities are passed through (they come out non-finite), so that a
    caller may mark absent robots with NaN.

    Examples
    --------
    >>> unicycle_step([0.0, 0.0, 0.0], v=1.0, omega=np.pi / 2, dt=1.0).round(6)
    array([0.63662 , 0.63662 , 1.570796])
    """
    pose = _pose("pose", pose)
    dt = np.asarray(dt, dtype=float)
    if not np.all(np.isfinite(dt)) or np.any(dt < 0):
        raise ValueError(f"`dt` must be finite and non-negative, got {dt}")
    v = _finite("v", v)
    omega = _finite("omega", omega)
    _batch_shape({"pose": pose.shape[:-1], "v": v.shape, "omega": omega.shape, "dt": dt.shape})
    return unicycle_step_unchecked(pose, v, omega, dt)


def unicycle_step_unchecked(pose, v, omega, dt):
    """Return :func:`unicycle_step` of float arrays already checked (the simulator's hot loop).

    The same exact arc (Eq. 2 of [1]_) without validation: ``pose (..., 3)``, ``v``, ``omega``
    broadcast against ``pose[..., 0]``, ``dt`` in s.
    """
    x, y, theta = pose[..., 0], pose[..., 1], pose[..., 2]
    half_turn = 0.5 * omega * dt
    chord = v * dt * numerics.sinc(half_turn / np.pi)  # numerics.sinc(u) = sin(pi u) / (pi u)
    heading = theta + half_turn
    return np.stack(
        [
            x + chord * numerics.cos(heading),
            y + chord * numerics.sin(heading),
            _wrap(theta + omega * dt),
        ],
        axis=-1,
    )


def offset_point(pose, *, b):
    """Locate the offset point, ``b`` ahead of the robot's centre along its heading.

    Parameters
    ----------
    pose : (..., 3) array_like
        Poses ``(x, y, theta)`` in px, px, rad; finite.
    b : float or array_like
        Offset in px, broadcast against ``pose[..., 0]``; finite and non-negative.

    Returns
    -------
    ndarray, shape (..., 2)
        The offset points ``(x + b cos theta, y + b sin theta)`` in px.

    Raises
    ------
    ValueError
        If ``pose`` is not ``(..., 3)``, an input is not finite, ``b`` is negative, or the
        shapes do not broadcast.

    Notes
    -----
    :math:`P = C + b\\,e(\\theta)` with :math:`e(\\theta) = (\\cos\\theta, \\sin\\theta)`. Its
    velocity is Eq. 4 of [1]_ (:func:`offset_point_velocity`).

    Examples
    --------
    >>> offset_point([10.0, 20.0, np.pi / 2], b=5.0).round(6)
    array([10., 25.])
    """
    pose = _pose("pose", pose)
    b = _at_least("b", _finite("b", b), 0.0, strict=False)
    _batch_shape({"pose": pose.shape[:-1], "b": b.shape})
    return pose[..., :2] + b[..., None] * _unit(pose[..., 2])


def offset_point_velocity(pose, *, v, omega, b):
    """Compute the offset point's world velocity under ``(v, omega)`` (Eq. 4).

    Parameters
    ----------
    pose : (..., 3) array_like
        Poses ``(x, y, theta)`` in px, px, rad; finite.
    v : array_like
        Linear velocity in px/s, broadcast against ``pose[..., 0]``; finite.
    omega : array_like
        Angular velocity in rad/s, broadcast against ``pose[..., 0]``; finite.
    b : float or array_like
        Offset in px, broadcast against ``pose[..., 0]``; finite and non-negative.

    Returns
    -------
    ndarray, shape (..., 2)
        The velocity of :func:`offset_point` in px/s.

    Raises
    ------
    ValueError
        If ``pose`` is not ``(..., 3)``, an input is not finite, ``b`` is negative, or the
        shapes do not broadcast.

    Notes
    -----
    Differentiating :math:`P = C + b\\,e(\\theta)` along Eq. 2 gives the first two rows of
    Eq. 4 of [1]_:

    .. math::

        \\dot P = \\begin{bmatrix} \\cos\\theta & -b\\sin\\theta \\\\
                                  \\sin\\theta & b\\cos\\theta \\end{bmatrix}
                 \\begin{bmatrix} v \\\\ \\omega \\end{bmatrix}.

    The matrix has determinant ``b``: for ``b > 0`` the offset point is fully actuated,
    which is why formation laws control it rather than the centre. Its sideways velocity is
    :math:`\\dot P_y\\cos\\theta - \\dot P_x\\sin\\theta = b\\omega`, the right-hand side the
    paper prints in its Eq. 3.

    Examples
    --------
    >>> offset_point_velocity([0.0, 0.0, 0.0], v=3.0, omega=0.5, b=10.0).round(6)
    array([3., 5.])
    """
    pose = _pose("pose", pose)
    v, omega = _finite("v", v), _finite("omega", omega)
    b = _at_least("b", _finite("b", b), 0.0, strict=False)
    theta, v, omega, b = _broadcast({"pose": pose[..., 2], "v": v, "omega": omega, "b": b})
    c, s = numerics.cos(theta), numerics.sin(theta)
    return np.stack([v * c - b * omega * s, v * s + b * omega * c], axis=-1)


# --- two robots: Eqs 5-11 -------------------------------------------------------------------


def separation_bearing(leader_pose, follower_pose, *, b):
    """Measure a follower's separation ``a`` and bearing ``phi`` from its leader (Eqs 7-8, 10).

    Parameters
    ----------
    leader_pose : (..., 3) array_like
        The leader's pose ``(x_m, y_m, theta_m)`` in px, px, rad; finite.
    follower_pose : (..., 3) array_like
        The follower's pose ``(x_n, y_n, theta_n)``, broadcast against ``leader_pose``; finite.
    b : float or array_like
        The follower's offset in px, broadcast against the batch shape; finite, non-negative.

    Returns
    -------
    a : ndarray
        Distance in px from the leader's centre to the follower's offset point.
    phi : ndarray
        Angle in rad of the leader-to-offset-point vector, counter-clockwise from the leader's
        heading, wrapped to (-pi, pi]. Where ``a == 0`` the angle is undefined and reads
        ``wrap_angle(-theta_m)``.

    Raises
    ------
    ValueError
        If a pose is not ``(..., 3)``, an input is not finite, ``b`` is negative, or the
        shapes do not broadcast.

    Notes
    -----
    With the follower's offset point :math:`P_n = C_n + b\\,e(\\theta_n)`, Eqs 8 and 10 of [1]_
    read (with :math:`\\theta_n` where the paper prints :math:`\\theta_m` in the ``b`` term, see
    the errata)

    .. math::

        a_{mnx} = x_m - x_n - b\\cos\\theta_n = -a\\cos(\\phi + \\theta_m), \\qquad
        a_{mny} = y_m - y_n - b\\sin\\theta_n = -a\\sin(\\phi + \\theta_m),

    so :math:`a = \\sqrt{a_{mnx}^2 + a_{mny}^2}` (Eq. 7) and
    :math:`\\phi = \\operatorname{atan2}(-a_{mny}, -a_{mnx}) - \\theta_m`.

    Examples
    --------
    >>> a, phi = separation_bearing([0.0, 0.0, 0.0], [-50.0, 0.0, 0.0], b=10.0)
    >>> float(a), float(phi)
    (40.0, 3.141592653589793)
    """
    return separation_bearing_unchecked(*_pair_args(leader_pose, follower_pose, b))


def separation_bearing_unchecked(leader_pose, follower_pose, b):
    """:func:`separation_bearing` (Eqs 7-10) without validation, for the simulator's arrays.

    Parameters
    ----------
    leader_pose, follower_pose : ndarray
        Float arrays of shape ``(..., 3)`` that broadcast together; not checked.
    b : ndarray
        Offset in px, broadcast against the leading axes; not checked.

    Returns
    -------
    a, phi : ndarray
        As :func:`separation_bearing`, bit for bit; garbage in, garbage out.
    """
    # (-a_mnx, -a_mny): from the leader's centre to the follower's offset point.
    d = -_relative_offset(leader_pose, follower_pose, b)
    a = numerics.hypot(d[..., 0], d[..., 1])
    phi = _wrap(numerics.arctan2(d[..., 1], d[..., 0]) - leader_pose[..., 2])
    return a, phi


def follower_pose_from_separation_bearing(leader_pose, *, a, phi, theta_n, b):
    """Place the follower whose offset point sits at ``(a, phi)`` from the leader (Eq. 6).

    Parameters
    ----------
    leader_pose : (..., 3) array_like
        The leader's pose ``(x_m, y_m, theta_m)`` in px, px, rad; finite.
    a : array_like
        Separation in px, broadcast against the batch shape; finite, non-negative.
    phi : array_like
        Bearing in rad from the leader's heading; finite.
    theta_n : array_like
        The follower's heading in rad; finite.
    b : float or array_like
        The follower's offset in px; finite, non-negative.

    Returns
    -------
    ndarray, shape (..., 3)
        The follower's pose ``(x_n, y_n, theta_n)``, theta wrapped to (-pi, pi].

    Raises
    ------
    ValueError
        If ``leader_pose`` is not ``(..., 3)``, an input is not finite, ``a`` or ``b`` is
        negative, or the shapes do not broadcast.

    Notes
    -----
    Eq. 6 of [1]_ as derived from :math:`C_n + b\\,e(\\theta_n) = C_m + a\\,e(\\theta_m + \\phi)`:

    .. math::

        x_n = x_m + a\\cos(\\phi + \\theta_m) - b\\cos\\theta_n, \\qquad
        y_n = y_m + a\\sin(\\phi + \\theta_m) - b\\sin\\theta_n .

    The paper prints :math:`b\\cos\\theta_m` and :math:`b\\sin\\theta_m`; they agree only when
    :math:`\\theta_n = \\theta_m` (see the errata). This is the inverse of
    :func:`separation_bearing` for any ``theta_n``.

    Examples
    --------
    >>> follower_pose_from_separation_bearing(
    ...     [0.0, 0.0, 0.0], a=40.0, phi=np.pi, theta_n=np.pi / 2, b=10.0
    ... ).round(6)
    array([-40.      , -10.      ,   1.570796])
    """
    leader_pose = _pose("leader_pose", leader_pose)
    a = _at_least("a", _finite("a", a), 0.0, strict=False)
    phi, theta_n = _finite("phi", phi), _finite("theta_n", theta_n)
    b = _at_least("b", _finite("b", b), 0.0, strict=False)
    theta_m, a, phi, theta_n, b = _broadcast(
        {"leader_pose": leader_pose[..., 2], "a": a, "phi": phi, "theta_n": theta_n, "b": b}
    )
    centre = _follower_centre(leader_pose, a, phi, theta_m, theta_n, b)
    return np.concatenate([centre, wrap_angle(theta_n)[..., None]], axis=-1)


def _follower_centre(leader_pose, a, phi, theta_m, theta_n, b):
    """The follower's centre of Eq. 6 (Eq. 5 at ``theta_n = theta_m``), checked inputs."""
    return (
        leader_pose[..., :2] + a[..., None] * _unit(phi + theta_m) - b[..., None] * _unit(theta_n)
    )


def follower_start_pose(leader_pose, *, a, phi, b):
    """Place a follower so that its offset point sits at ``(a, phi)`` from its leader.

    Parameters
    ----------
    leader_pose : (..., 3) array_like
        The leader's pose ``(x, y, theta_m)`` in px, px, rad.
    a : array_like
        Distance from the leader's centre to the follower's offset point, px.
    phi : array_like
        Bearing of that point from the leader's heading, rad.
    b : array_like
        How far the offset point lies ahead of the follower's centre, px.

    Returns
    -------
    ndarray, shape (..., 3)
        The follower's pose, its heading the leader's, unwrapped (the simulator's start
        poses and the world files' checks place followers with it).

    Notes
    -----
    Eq. 5 of [1]_, the same centre as :func:`desired_follower_pose` (one formula,
    :func:`follower_pose_from_separation_bearing` at :math:`\\theta_n = \\theta_m`), without
    validation and with the leader's heading as given rather than wrapped.

    Examples
    --------
    >>> follower_start_pose([100.0, 300.0, 0.0], a=60.0, phi=np.pi, b=10.0).round(9)
    array([ 30., 300.,   0.])
    """
    pose = np.asarray(leader_pose, dtype=float)
    a, phi, b = (np.asarray(v, dtype=float) for v in (a, phi, b))
    th = pose[..., 2]
    th = np.broadcast_to(th, np.broadcast_shapes(th.shape, a.shape, phi.shape, b.shape))
    centre = _follower_centre(pose, a, phi, th, th, b)
    return np.concatenate([centre, th[..., None]], axis=-1)


def desired_follower_pose(leader_pose, *, a_d, phi_d, b):
    """Compute the desired follower pose: offset point at ``(a_d, phi_d)``, heading ``theta_m``.

    Parameters
    ----------
    leader_pose : (..., 3) array_like
        The leader's pose ``(x_m, y_m, theta_m)`` in px, px, rad; finite.
    a_d : array_like
        Desired separation in px, broadcast against the batch shape; finite, non-negative.
    phi_d : array_like
        Desired bearing in rad from the leader's heading; finite.
    b : float or array_like
        The follower's offset in px; finite, non-negative.

    Returns
    -------
    ndarray, shape (..., 3)
        The desired follower pose ``(x_n^d, y_n^d, theta_n^d)`` with ``theta_n^d = theta_m``.

    Raises
    ------
    ValueError
        If ``leader_pose`` is not ``(..., 3)``, an input is not finite, ``a_d`` or ``b`` is
        negative, or the shapes do not broadcast.

    Notes
    -----
    Eq. 5 of [1]_: the desired follower heads like its leader, :math:`\\theta_n^d = \\theta_m`,
    and its centre sits ``b`` *behind* its offset point:

    .. math::

        x_n^d = x_m - b\\cos\\theta_m + a^d\\cos(\\phi^d + \\theta_m), \\qquad
        y_n^d = y_m - b\\sin\\theta_m + a^d\\sin(\\phi^d + \\theta_m).

    Because :math:`\\theta_n^d = \\theta_m`, the paper's ``b`` term is right here (and in
    Eq. 6 it is not); it is :func:`follower_pose_from_separation_bearing` at
    ``theta_n = theta_m``.

    Examples
    --------
    >>> desired_follower_pose([100.0, 300.0, 0.0], a_d=60.0, phi_d=np.pi, b=10.0).round(6)
    array([ 30., 300.,   0.])
    """
    leader_pose = _pose("leader_pose", leader_pose)
    a_d = _at_least("a_d", _finite("a_d", a_d), 0.0, strict=False)
    phi_d = _finite("phi_d", phi_d)
    _batch_shape({"leader_pose": leader_pose.shape[:-1], "a_d": a_d.shape, "phi_d": phi_d.shape})
    return follower_pose_from_separation_bearing(
        leader_pose, a=a_d, phi=phi_d, theta_n=leader_pose[..., 2], b=b
    )


def relative_offset(leader_pose, follower_pose, *, b):
    """Compute ``(a_mnx, a_mny)``, the follower's offset point to the leader's centre (Eqs 8, 10).

    Parameters
    ----------
    leader_pose : (..., 3) array_like
        The leader's pose ``(x_m, y_m, theta_m)`` in px, px, rad; finite.
    follower_pose : (..., 3) array_like
        The follower's pose, broadcast against ``leader_pose``; finite.
    b : float or array_like
        The follower's offset in px; finite, non-negative.

    Returns
    -------
    ndarray, shape (..., 2)
        ``(a_mnx, a_mny) = C_m - P_n`` in px, world frame.

    Raises
    ------
    ValueError
        If a pose is not ``(..., 3)``, an input is not finite, ``b`` is negative, or the
        shapes do not broadcast.

    Notes
    -----
    Eqs 8 and 10 of [1]_, read with :math:`\\theta_n` in the ``b`` term:
    :math:`a_{mnx} = x_m - x_n - b\\cos\\theta_n = -a\\cos(\\phi + \\theta_m)` and
    :math:`a_{mny} = y_m - y_n - b\\sin\\theta_n = -a\\sin(\\phi + \\theta_m)`.

    Examples
    --------
    >>> relative_offset([0.0, 0.0, 0.0], [-50.0, 0.0, 0.0], b=10.0).round(6)
    array([40.,  0.])
    """
    return _relative_offset(*_pair_args(leader_pose, follower_pose, b))


def _pair_args(leader_pose, follower_pose, b):
    """Validated float ``leader_pose``, ``follower_pose`` and ``b`` of compatible batch shapes."""
    leader_pose = _pose("leader_pose", leader_pose)
    follower_pose = _pose("follower_pose", follower_pose)
    b = _at_least("b", _finite("b", b), 0.0, strict=False)
    _batch_shape(
        {
            "leader_pose": leader_pose.shape[:-1],
            "follower_pose": follower_pose.shape[:-1],
            "b": b.shape,
        }
    )
    return leader_pose, follower_pose, b


def _relative_offset(leader_pose, follower_pose, b):
    """:func:`relative_offset` of float arrays already checked (no validation)."""
    offset = follower_pose[..., :2] + b[..., None] * _unit(follower_pose[..., 2])
    return leader_pose[..., :2] - offset


def relative_offset_rate(*, theta_m, theta_n, v_m, v_n, w_n, b):
    """Compute the time derivative of ``(a_mnx, a_mny)`` (Eqs 9, 11).

    Parameters
    ----------
    theta_m, theta_n : array_like
        Headings of the leader and the follower in rad; finite.
    v_m, v_n : array_like
        Linear velocities of the leader and the follower in px/s; finite.
    w_n : array_like
        The follower's angular velocity in rad/s; finite.
    b : float or array_like
        The follower's offset in px; finite, non-negative.

    Returns
    -------
    ndarray, shape (..., 2)
        ``(a_mnx_dot, a_mny_dot)`` in px/s; all inputs broadcast together.

    Raises
    ------
    ValueError
        If an input is not finite, ``b`` is negative, or the shapes do not broadcast.

    Notes
    -----
    Differentiating Eqs 8 and 10 along Eq. 2 for both robots, with
    :math:`\\dot P_n` from Eq. 4, gives the last lines of Eqs 9 and 11 of [1]_:

    .. math::

        \\dot a_{mnx} = v_m\\cos\\theta_m - v_n\\cos\\theta_n + b\\omega_n\\sin\\theta_n, \\qquad
        \\dot a_{mny} = v_m\\sin\\theta_m - v_n\\sin\\theta_n - b\\omega_n\\cos\\theta_n .

    The leader's angular velocity does not appear: the leader's centre, not an offset point
    of the leader, is the reference.

    Examples
    --------
    >>> relative_offset_rate(theta_m=0.0, theta_n=0.0, v_m=5.0, v_n=3.0, w_n=0.1, b=10.0)
    array([ 2., -1.])
    """
    theta_m, theta_n, v_m, v_n, w_n, b = _broadcast(
        {
            "theta_m": _finite("theta_m", theta_m),
            "theta_n": _finite("theta_n", theta_n),
            "v_m": _finite("v_m", v_m),
            "v_n": _finite("v_n", v_n),
            "w_n": _finite("w_n", w_n),
            "b": _at_least("b", _finite("b", b), 0.0, strict=False),
        }
    )
    return (
        v_m[..., None] * _unit(theta_m)
        - v_n[..., None] * _unit(theta_n)
        + (b * w_n)[..., None] * np.stack([numerics.sin(theta_n), -numerics.cos(theta_n)], axis=-1)
    )


# --- separation-bearing rates and the tracking error: Eqs 12-16 --------------------------------


def formation_rates(*, a, phi, theta_m, theta_n, v_m, w_m, v_n, w_n, b):
    """Compute the separation-bearing rates ``(a_dot, phi_dot, theta_n_dot)`` (Eqs 12-14).

    Parameters
    ----------
    a : array_like
        Separation in px, from the leader's centre to the follower's offset point; positive.
    phi : array_like
        Bearing in rad of that vector, from the leader's heading; finite.
    theta_m, theta_n : array_like
        Headings of the leader and the follower in rad; finite.
    v_m, v_n : array_like
        Linear velocities of the leader and the follower in px/s; finite.
    w_m, w_n : array_like
        Angular velocities of the leader and the follower in rad/s; finite.
    b : float or array_like
        The follower's offset in px; finite, non-negative.

    Returns
    -------
    a_dot : ndarray
        :math:`\\dot a` in px/s.
    phi_dot : ndarray
        :math:`\\dot\\phi` in rad/s.
    theta_n_dot : ndarray
        :math:`\\dot\\theta_n = \\omega_n` in rad/s.

    All three have the broadcast shape of the inputs.

    Raises
    ------
    ValueError
        If an input is not finite, ``a`` is not positive (``phi_dot`` divides by it), ``b``
        is negative, or the shapes do not broadcast.

    Notes
    -----
    Write :math:`\\alpha = \\theta_m + \\phi` and
    :math:`D = P_n - C_m = a\\,e(\\alpha)`. Then
    :math:`\\dot D = \\dot P_n - \\dot C_m` with :math:`\\dot C_m = v_m e(\\theta_m)` (Eq. 2)
    and :math:`\\dot P_n = v_n e(\\theta_n) + b\\omega_n e^\\perp(\\theta_n)` (Eq. 4), where
    :math:`e^\\perp(\\theta) = (-\\sin\\theta, \\cos\\theta)`. Projecting on :math:`e(\\alpha)`
    and :math:`e^\\perp(\\alpha)` gives :math:`\\dot a` and :math:`a\\dot\\alpha`; with
    :math:`\\beta = \\phi + \\theta_m - \\theta_n`, Eqs 12-14 of [1]_ (and Eqs 1-2 of [2]_):

    .. math::

        \\dot a &= -v_m\\cos\\phi + v_n\\cos\\beta + b\\omega_n\\sin\\beta, \\\\
        \\dot\\phi &= \\frac{1}{a}\\left(v_m\\sin\\phi - v_n\\sin\\beta
                     + b\\omega_n\\cos\\beta\\right) - \\omega_m, \\\\
        \\dot\\theta_n &= \\omega_n .

    Examples
    --------
    >>> rates = formation_rates(
    ...     a=50.0, phi=np.pi, theta_m=0.0, theta_n=0.0,
    ...     v_m=10.0, w_m=0.0, v_n=10.0, w_n=0.0, b=5.0,
    ... )
    >>> [float(r) for r in rates]
    [0.0, 0.0, 0.0]
    """
    a = _at_least("a", _finite("a", a), 0.0, strict=True)
    a, phi, theta_m, theta_n, v_m, w_m, v_n, w_n, b = _broadcast(
        {
            "a": a,
            "phi": _finite("phi", phi),
            "theta_m": _finite("theta_m", theta_m),
            "theta_n": _finite("theta_n", theta_n),
            "v_m": _finite("v_m", v_m),
            "w_m": _finite("w_m", w_m),
            "v_n": _finite("v_n", v_n),
            "w_n": _finite("w_n", w_n),
            "b": _at_least("b", _finite("b", b), 0.0, strict=False),
        }
    )
    beta = phi + theta_m - theta_n
    cos_beta, sin_beta = numerics.cos(beta), numerics.sin(beta)
    a_dot = -v_m * numerics.cos(phi) + v_n * cos_beta + b * w_n * sin_beta  # Eq. 12
    phi_dot = (v_m * numerics.sin(phi) - v_n * sin_beta + b * w_n * cos_beta) / a - w_m  # Eq. 13
    theta_n_dot = np.array(w_n)  # Eq. 14 (a copy of the broadcast view)
    return a_dot, phi_dot, theta_n_dot


def follower_error(*, a, phi, a_d, phi_d, theta_m, theta_n):
    """Compute the follower's tracking error ``(e_x, e_y, e_theta)`` in its own frame (Eq. 16).

    Parameters
    ----------
    a, a_d : array_like
        Actual and desired separation in px; finite, non-negative.
    phi, phi_d : array_like
        Actual and desired bearing in rad, from the leader's heading; finite.
    theta_m, theta_n : array_like
        Headings of the leader and the follower in rad; finite.

    Returns
    -------
    ndarray, shape (..., 3)
        ``(e_x, e_y, e_theta)``: the desired minus the actual offset point, in px, along the
        follower's heading (``e_x``) and to its left (``e_y``), and
        ``e_theta = wrap_angle(theta_m - theta_n)`` in rad. The leading shape is the inputs'
        broadcast shape.

    Raises
    ------
    ValueError
        If an input is not finite, ``a`` or ``a_d`` is negative, or the shapes do not
        broadcast.

    Notes
    -----
    Eq. 15 of [1]_ applied to the follower's offset point: the world-frame error, desired
    minus actual, :math:`P_n^d - P_n = a^d e(\\phi^d + \\theta_m) - a\\,e(\\phi + \\theta_m)`
    (the leader's centre cancels), rotated into the follower's frame by
    :math:`R(\\theta_n)^\\top`, with :math:`e_\\theta = \\theta_n^d - \\theta_n =
    \\theta_m - \\theta_n`. Since :math:`R(\\theta_n)^\\top e(\\alpha) = e(\\alpha - \\theta_n)`,
    the two forms printed in Eq. 16 are equal:

    .. math::

        e_{nx} &= a^d\\cos(\\phi^d + \\Delta) - a\\cos(\\phi + \\Delta),\\\\
        e_{ny} &= a^d\\sin(\\phi^d + \\Delta) - a\\sin(\\phi + \\Delta),\\\\
        e_{n\\theta} &= \\Delta, \\qquad \\Delta = \\theta_m - \\theta_n .

    The error vanishes exactly when the offset point is at ``(a_d, phi_d)`` and
    ``theta_n = theta_m``, that is, at :func:`desired_follower_pose`.

    Examples
    --------
    >>> follower_error(a=50.0, phi=np.pi, a_d=60.0, phi_d=np.pi, theta_m=0.0, theta_n=0.0)
    array([-10.,   0.,   0.])
    """
    theta_m, theta_n, a, phi, a_d, phi_d = _broadcast(
        {
            "theta_m": _finite("theta_m", theta_m),
            "theta_n": _finite("theta_n", theta_n),
            "a": _at_least("a", _finite("a", a), 0.0, strict=False),
            "phi": _finite("phi", phi),
            "a_d": _at_least("a_d", _finite("a_d", a_d), 0.0, strict=False),
            "phi_d": _finite("phi_d", phi_d),
        }
    )
    return follower_error_unchecked(a, phi, a_d, phi_d, theta_m, theta_n)


def follower_error_unchecked(a, phi, a_d, phi_d, theta_m, theta_n):
    """:func:`follower_error` (Eqs 15-16) without validation, for the simulator's arrays.

    Parameters
    ----------
    a, phi, a_d, phi_d, theta_m, theta_n : ndarray
        Float arrays of one shape; not checked nor broadcast.

    Returns
    -------
    ndarray
        Shape ``(..., 3)``, as :func:`follower_error` bit for bit.
    """
    rel = theta_m - theta_n
    # Eq. 16, second form: R(theta_n)^T e(alpha) = e(alpha - theta_n).
    e_xy = a_d[..., None] * _unit(phi_d + rel) - a[..., None] * _unit(phi + rel)
    return np.concatenate([e_xy, _wrap(rel)[..., None]], axis=-1)


# --- a textbook follower: Desai, Ostrowski and Kumar's l-psi control ---------------------------


def dok_control(*, a, phi, theta_m, theta_n, v_m, w_m, a_d, phi_d, b, k_a, k_phi):
    """Compute follower inputs ``(v_n, w_n)`` that drive ``(a, phi)`` to ``(a_d, phi_d)`` (DOK).

    Desai, Ostrowski and Kumar's separation-bearing (l-psi) control [2]_: input-output
    feedback linearisation of Eqs 12-13.

    Parameters
    ----------
    a : array_like
        Separation in px; positive.
    phi : array_like
        Bearing in rad; finite.
    theta_m, theta_n : array_like
        Headings of the leader and the follower in rad; finite.
    v_m : array_like
        The leader's linear velocity in px/s; finite.
    w_m : array_like
        The leader's angular velocity in rad/s; finite.
    a_d : array_like
        Desired separation in px; finite, non-negative.
    phi_d : array_like
        Desired bearing in rad; finite.
    b : float or array_like
        The follower's offset in px; positive (the law divides by it).
    k_a, k_phi : float or array_like
        Convergence rates of ``a`` and ``phi`` in 1/s; positive.

    Returns
    -------
    v_n : ndarray
        The follower's linear velocity in px/s.
    w_n : ndarray
        The follower's angular velocity in rad/s.

    Raises
    ------
    ValueError
        If an input is not finite, ``a``, ``b``, ``k_a`` or ``k_phi`` is not positive,
        ``a_d`` is negative, or the shapes do not broadcast.

    Notes
    -----
    Eqs 12-13 are affine in the follower's inputs,

    .. math::

        \\begin{bmatrix} \\cos\\beta & b\\sin\\beta \\\\ -\\sin\\beta & b\\cos\\beta
        \\end{bmatrix}
        \\begin{bmatrix} v_n \\\\ \\omega_n \\end{bmatrix} =
        \\begin{bmatrix} \\dot a + v_m\\cos\\phi \\\\
                         a(\\dot\\phi + \\omega_m) - v_m\\sin\\phi \\end{bmatrix},

    with a matrix of determinant ``b``. Asking for :math:`\\dot a = k_a(a^d - a)` and
    :math:`\\dot\\phi = k_\\phi\\,\\mathrm{wrap}(\\phi^d - \\phi)` and inverting,

    .. math::

        v_n = r_1\\cos\\beta - r_2\\sin\\beta, \\qquad
        \\omega_n = (r_1\\sin\\beta + r_2\\cos\\beta) / b,

    with :math:`r_1 = k_a(a^d - a) + v_m\\cos\\phi` and
    :math:`r_2 = a\\,(k_\\phi\\,\\mathrm{wrap}(\\phi^d - \\phi) + \\omega_m) - v_m\\sin\\phi`.
    This is the law of Section III-A of [2]_ written without its removable division by
    :math:`\\cos\\gamma`. Under it, ``a - a_d`` and ``phi - phi_d`` decay as
    :math:`e^{-k_a t}` and :math:`e^{-k_\\phi t}`; the follower's heading is the internal
    dynamics, stable when the leader moves forward [2]_. The law has no actuator limits.

    Examples
    --------
    >>> v_n, w_n = dok_control(
    ...     a=50.0, phi=np.pi, theta_m=0.0, theta_n=0.0, v_m=10.0, w_m=0.0,
    ...     a_d=50.0, phi_d=np.pi, b=5.0, k_a=1.0, k_phi=1.0,
    ... )
    >>> round(float(v_n), 6), round(float(w_n), 6)
    (10.0, 0.0)
    """
    a = _at_least("a", _finite("a", a), 0.0, strict=True)
    a, phi, theta_m, theta_n, v_m, w_m, a_d, phi_d, b, k_a, k_phi = _broadcast(
        {
            "a": a,
            "phi": _finite("phi", phi),
            "theta_m": _finite("theta_m", theta_m),
            "theta_n": _finite("theta_n", theta_n),
            "v_m": _finite("v_m", v_m),
            "w_m": _finite("w_m", w_m),
            "a_d": _at_least("a_d", _finite("a_d", a_d), 0.0, strict=False),
            "phi_d": _finite("phi_d", phi_d),
            "b": _at_least("b", _finite("b", b), 0.0, strict=True),
            "k_a": _at_least("k_a", _finite("k_a", k_a), 0.0, strict=True),
            "k_phi": _at_least("k_phi", _finite("k_phi", k_phi), 0.0, strict=True),
        }
    )
    beta = phi + theta_m - theta_n
    r1 = k_a * (a_d - a) + v_m * numerics.cos(phi)
    r2 = a * (k_phi * wrap_angle(phi_d - phi) + w_m) - v_m * numerics.sin(phi)
    cos_beta, sin_beta = numerics.cos(beta), numerics.sin(beta)
    return r1 * cos_beta - r2 * sin_beta, (r1 * sin_beta + r2 * cos_beta) / b


def dok_rollout(leader_pose, follower_pose, *, v_m, w_m, a_d, phi_d, b, k_a, k_phi, dt, n_steps):
    """Roll out a leader at constant ``(v_m, w_m)`` and a follower under :func:`dok_control`.

    An ideal closed loop for illustration and as a reference: exact poses, no sensors, no
    actuator limits, the follower's command held over each step of ``dt`` (zero-order hold)
    and both robots advanced by :func:`unicycle_step`. The simulator proper is ``formation.sim``.

    Parameters
    ----------
    leader_pose, follower_pose : (..., 3) array_like
        Initial poses in px, px, rad; finite, broadcast together.
    v_m : array_like
        The leader's constant linear velocity in px/s; finite.
    w_m : array_like
        The leader's constant angular velocity in rad/s; finite.
    a_d, phi_d, b, k_a, k_phi : array_like
        As in :func:`dok_control`.
    dt : float
        Step length in s; positive.
    n_steps : int
        Number of steps; non-negative.

    Returns
    -------
    leader_path, follower_path : ndarray, shape (n_steps + 1, ..., 3)
        Poses at times ``0, dt, ..., n_steps * dt``, time first.

    Raises
    ------
    ValueError
        If ``dt`` is not positive and finite, ``n_steps`` is negative or not an integer, or
        an input fails :func:`dok_control`'s or :func:`separation_bearing`'s checks.

    Notes
    -----
    With a hold of ``dt`` the decay of ``a - a_d`` matches :math:`e^{-k_a t}` to
    :math:`O(k\\,dt)`; the exact rates hold in continuous time (:func:`dok_control`).

    Examples
    --------
    >>> leader, follower = dok_rollout(
    ...     [0.0, 0.0, 0.0], [-80.0, 10.0, 0.0], v_m=10.0, w_m=0.0, a_d=60.0, phi_d=np.pi,
    ...     b=10.0, k_a=1.0, k_phi=1.0, dt=0.05, n_steps=200,
    ... )
    >>> a, phi = separation_bearing(leader[-1], follower[-1], b=10.0)
    >>> round(float(a), 3), round(float(phi), 3)
    (60.0, 3.142)
    """
    dt = _finite("dt", dt)
    if dt.ndim != 0 or dt <= 0:
        raise ValueError(f"`dt` must be a positive number, got {_show(dt)}")
    if isinstance(n_steps, bool) or not isinstance(n_steps, int | np.integer) or n_steps < 0:
        raise ValueError(f"`n_steps` must be a non-negative integer, got {n_steps!r}")
    leader = _pose("leader_pose", leader_pose)
    follower = _pose("follower_pose", follower_pose)
    params = {"v_m": v_m, "w_m": w_m, "a_d": a_d, "phi_d": phi_d, "b": b, "k_a": k_a}
    shape = _batch_shape(
        {"leader_pose": leader.shape[:-1], "follower_pose": follower.shape[:-1]}
        | {name: np.shape(value) for name, value in (params | {"k_phi": k_phi}).items()}
    )
    leader, follower = np.broadcast_to(leader, (*shape, 3)), np.broadcast_to(follower, (*shape, 3))
    leader_path, follower_path = [leader], [follower]
    for _ in range(n_steps):
        a, phi = separation_bearing(leader, follower, b=b)
        v_n, w_n = dok_control(
            a=a, phi=phi, theta_m=leader[..., 2], theta_n=follower[..., 2], v_m=v_m, w_m=w_m,
            a_d=a_d, phi_d=phi_d, b=b, k_a=k_a, k_phi=k_phi,
        )  # fmt: skip
        leader = unicycle_step(leader, v=v_m, omega=w_m, dt=dt)
        follower = unicycle_step(follower, v=v_n, omega=w_n, dt=dt)
        leader_path.append(leader)
        follower_path.append(follower)
    return np.stack(leader_path), np.stack(follower_path)
