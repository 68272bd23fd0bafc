"""Metrics of finished runs: turn-rate smoothness, formation error, oscillation cycles.

The paper judges its controllers in words ("smoother", "stable velocity", "rough movement",
Section 4.2 of [1]_). These functions turn the words into numbers computed from what the
simulator recorded (:class:`formation.sim.SimResult`), per robot:

- :func:`turn_rate_statistics`: the peak of :math:`|\\omega|` (the paper's "max amplitude"),
  the total variation of :math:`\\omega` and the RMS of :math:`d\\omega/dt`;
- :func:`formation_error`: the distance of each follower's offset point from its desired point
  (Eqs 5 and 16), and :func:`formation_intact`, the samples before the formation first breaks
  (a crash or a change of roles);
- :func:`cycle_samples`: the number of samples per oscillation cycle of a signal, our reading
  of the paper's undefined "data ... for every cycle" (errata R5-3);
- :func:`robot_summary`: all of them, one row per run and robot; :func:`batch_statistics`:
  mean, spread and n over a batch, and :func:`format_mean_sd` to print them;
- :func:`wilson_interval`: the Wilson score confidence interval of a success rate, and
  :func:`success_rate`: rates with their intervals, group by group.

Arrays put time first, as the simulator records them: ``(T + 1, runs, robots, ...)``.

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
"""

import math
from statistics import NormalDist

import numpy as np
import pandas as pd

from formation.kinematics import desired_follower_pose, offset_point

__all__ = [
    "RAD_S_TO_RPM",
    "batch_statistics",
    "cycle_samples",
    "format_mean_sd",
    "formation_error",
    "formation_intact",
    "robot_summary",
    "success_rate",
    "turn_rate_statistics",
    "wilson_interval",
]

#: Revolutions per minute in one radian per second: rpm = rad/s * 60 / (2 pi).
RAD_S_TO_RPM = 60.0 / (2.0 * math.pi)


def _time_first(name, value, *, dtype=float, min_len=1):
    arr = np.asarray(value, dtype=dtype)
    if arr.ndim < 1 or arr.shape[0] < min_len:
        raise ValueError(
            f"`{name}` must have a time axis first with at least {min_len} samples, "
            f"got shape {arr.shape}"
        )
    return arr


def turn_rate_statistics(omega, active, *, dt):
    """Peak, total variation and rate of change of a recorded turn rate.

    Parameters
    ----------
    omega : (T + 1, ...) array_like
        Applied turn rate at each sample, rad/s; ``omega[k + 1]`` was applied over step
        ``k`` (the simulator's ``velocity[..., 1]``, with ``omega[0]`` the rate before the
        first step).
    active : (T, ...) array_like of bool
        Whether the robot could move over step ``k`` (present, not crashed, run not over).
        Only active steps count.
    dt : float
        Control period, s, positive.

    Returns
    -------
    dict of str to ndarray
        Each of shape ``omega.shape[1:]``:

        - ``"max_abs"``: :math:`\\max_k |\\omega_{k+1}|` over active steps, rad/s (0 if none);
        - ``"total_variation"``: :math:`\\sum_k |\\omega_{k+1} - \\omega_k|`, rad/s;
        - ``"rate_rms"``: :math:`\\sqrt{\\mathrm{mean}_k ((\\omega_{k+1} - \\omega_k)/dt)^2}`,
          rad/s^2 (NaN with no active step);
        - ``"steps"``: the number of active steps.

    Raises
    ------
    ValueError
        If ``dt`` is not positive or the shapes do not match.

    Notes
    -----
    The same three numbers as the simulator's run summary (``max_abs_omega_rad_s``,
    ``omega_total_variation_rad_s``, ``omega_rate_rms_rad_s2`` of
    :meth:`formation.sim.SimResult.summary`), but per robot instead of pooled over the
    robots of a run. The total variation grows with the run's length; the RMS rate does not.
    A turn rate that chatters between two values every step has a large total variation and
    a large RMS rate even when its peak is small.

    Examples
    --------
    >>> s = turn_rate_statistics([0.0, 1.0, -1.0, -1.0], [True, True, True], dt=0.5)
    >>> float(s["max_abs"]), float(s["total_variation"]), round(float(s["rate_rms"]), 4)
    (1.0, 3.0, 2.582)
    """
    dt = float(dt)
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"`dt` must be finite and positive, got {dt!r}")
    omega = _time_first("omega", omega, min_len=2)
    active = _time_first("active", active, dtype=bool)
    if active.shape != (omega.shape[0] - 1, *omega.shape[1:]):
        raise ValueError(
            f"`active` must have shape {(omega.shape[0] - 1, *omega.shape[1:])} (one entry per "
            f"step of `omega` {omega.shape}), got {active.shape}"
        )
    step = np.diff(omega, axis=0)
    n = active.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        rate_rms = np.sqrt(np.where(active, (step / dt) ** 2, 0.0).sum(axis=0) / n)
    return {
        "max_abs": np.where(active, np.abs(omega[1:]), 0.0).max(axis=0),
        "total_variation": np.where(active, np.abs(step), 0.0).sum(axis=0),
        "rate_rms": rate_rms,
        "steps": n,
    }


def formation_error(poses, leader_index, *, a_d, phi_d, b):
    """Distance of each follower's offset point from its desired point, px.

    Parameters
    ----------
    poses : (..., N, 3) array_like
        Poses of the N robots, px, px, rad.
    leader_index : (..., N) array_like of int
        The robot each robot follows, -1 for none; broadcast against ``poses[..., 0]``.
    a_d, phi_d : (N,) array_like or float
        Each robot's desired separation (px) and bearing (rad) from its leader.
    b : (N,) array_like or float
        Each robot's offset-point distance ahead of its centre, px.

    Returns
    -------
    ndarray, shape (..., N)
        :math:`|P_n - P_n^d|` for every robot that follows, NaN for a robot without a leader.

    Raises
    ------
    ValueError
        If a leader index is out of range.

    Notes
    -----
    The follower's offset point :math:`P_n = C_n + b\\,e(\\theta_n)` and its desired point
    :math:`P_n^d = C_m + a^d e(\\theta_m + \\phi^d)` (Eq. 5 of [1]_, with the desired pose
    from :func:`formation.kinematics.desired_follower_pose`). This is the norm of the
    position part of Eq. 16's tracking error, and it is what the simulator's
    ``formation_rmse_px`` averages.

    Examples
    --------
    >>> poses = np.array([[100.0, 300.0, 0.0], [30.0, 296.0, 0.0]])  # follower 4 px low
    >>> formation_error(poses, [-1, 0], a_d=60.0, phi_d=np.pi, b=10.0).round(6).tolist()
    [nan, 4.0]
    """
    poses = np.asarray(poses, dtype=float)
    n = poses.shape[-2]
    index = np.broadcast_to(np.asarray(leader_index), poses.shape[:-1])
    if np.any((index < -1) | (index >= n)):
        raise ValueError(
            f"`leader_index` must be -1 or a robot index below {n}, got {np.unique(index)}"
        )
    a_d, phi_d, b = (np.broadcast_to(np.asarray(x, dtype=float), (n,)) for x in (a_d, phi_d, b))
    leader = np.take_along_axis(poses, np.maximum(index, 0)[..., None], axis=-2)
    desired = offset_point(desired_follower_pose(leader, a_d=a_d, phi_d=phi_d, b=b), b=b)
    error = np.hypot(*np.moveaxis(offset_point(poses, b=b) - desired, -1, 0))
    return np.where(index >= 0, error, np.nan)


def formation_intact(roles, crashed):
    """Mark the samples before a formation first breaks: a crash or a change of roles.

    Parameters
    ----------
    roles : (T + 1, ..., N) array_like of int
        Every robot's role at each sample.
    crashed : (T + 1, ..., N) array_like of bool
        Every robot's crash flag at each sample.

    Returns
    -------
    ndarray of bool, shape (T + 1, ...)
        True while no robot has crashed and every robot still has its first role.

    Notes
    -----
    After a take-over the simulator records the crashed former leader as following the new
    leader (``TakeOver``), so errors measured after the break mix formation keeping with that
    bookkeeping; formation keeping proper is measured over the intact samples.

    Examples
    --------
    >>> roles = [[0, 1], [0, 1], [1, 0], [1, 0]]
    >>> crashed = [[False, False], [False, False], [True, False], [True, False]]
    >>> formation_intact(roles, crashed).tolist()
    [True, True, False, False]
    """
    roles = _time_first("roles", roles, dtype=int)
    crashed = _time_first("crashed", crashed, dtype=bool)
    if roles.shape != crashed.shape:
        raise ValueError(
            f"`roles` and `crashed` must have the same shape, got {roles.shape} and "
            f"{crashed.shape}"
        )
    broken = np.any((roles != roles[:1]) | crashed, axis=-1)
    return ~np.logical_or.accumulate(broken, axis=0)


def cycle_samples(signal, *, band):
    """Mean number of samples per oscillation cycle of a signal, with a dead band.

    Parameters
    ----------
    signal : (T, ...) array_like
        The signal over time (NaN samples are read as inside the band).
    band : float
        Half-width of the dead band around zero, in the signal's unit, non-negative: a cycle
        starts each time the signal rises from below ``-band`` to above ``+band``.

    Returns
    -------
    ndarray, shape ``signal.shape[1:]``
        The mean spacing, in samples, of successive upward crossings; NaN with fewer than two.

    Notes
    -----
    A Schmitt trigger: each sample is +1 above the band, -1 below it and keeps the last
    state inside it; a cycle begins where the state turns from -1 to +1. For a turn rate,
    one cycle is one swing of the heading left and back right: the paper's "data ... for
    every cycle changes in :math:`x(t)`, :math:`y(t)` and :math:`\\theta(t)`" (Section 4.2
    of [1]_), read as samples per cycle (errata R5-3).

    Examples
    --------
    >>> t = np.arange(400)
    >>> float(cycle_samples(np.sin(2 * np.pi * t / 50), band=0.1))
    50.0
    """
    band = float(band)
    if not (math.isfinite(band) and band >= 0):
        raise ValueError(f"`band` must be finite and non-negative, got {band!r}")
    x = _time_first("signal", signal)
    state = np.where(x > band, 1, np.where(x < -band, -1, 0))
    # Forward-fill the last non-zero state along time.
    idx = np.where(state != 0, np.arange(x.shape[0]).reshape(-1, *([1] * (x.ndim - 1))), 0)
    held = np.take_along_axis(state, np.maximum.accumulate(idx, axis=0), axis=0)
    rise = (held[1:] == 1) & (held[:-1] == -1)
    count = rise.sum(axis=0)
    k = np.arange(1, x.shape[0]).reshape(-1, *([1] * (x.ndim - 1)))
    first = np.where(rise, k, x.shape[0]).min(axis=0)
    last = np.where(rise, k, -1).max(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count >= 2, (last - first) / (count - 1.0), np.nan)


def robot_summary(result, formation, *, cycle_band_rad_s=0.05):
    """Return per-robot metrics of every run: smoothness, formation keeping, cycles.

    Parameters
    ----------
    result : formation.sim.SimResult
        A finished simulation, run with ``record=True``.
    formation : formation.sim.Formation
        The formation that ran (its ``a_d``, ``phi_d`` and ``b``).
    cycle_band_rad_s : float
        Dead band of :func:`cycle_samples` for the turn rate, rad/s (0.05 rad/s is 0.5 rpm).

    Returns
    -------
    pandas.DataFrame
        One row per run and robot: ``run``, ``robot``, ``role`` (the robot's first role,
        ``"leader"`` or ``"follower"``); ``max_abs_omega_rpm``, ``omega_total_variation_rpm``
        and ``omega_rate_rms_rad_s2`` (:func:`turn_rate_statistics` over the steps the robot
        could move); ``intact_s``, how long the formation stayed intact
        (:func:`formation_intact`); ``formation_rmse_intact_px``, the RMS of
        :func:`formation_error` over the intact samples (NaN for the leader);
        ``turn_cycle_samples``, :func:`cycle_samples` of the turn rate while the robot could
        move.

    Raises
    ------
    ValueError
        If the result holds no trajectories.

    Examples
    --------
    >>> from formation.sim import ConstantController, Formation, SimConfig, simulate
    >>> from formation.world import load_world
    >>> w = load_world("open")
    >>> res = simulate(w, leader=ConstantController(9.0, 0.0),
    ...                follower=ConstantController(9.0, 0.0), seeds=[0],
    ...                config=SimConfig(t_max=5.0))
    >>> table = robot_summary(res, Formation.from_world(w))
    >>> table[["role", "formation_rmse_intact_px"]].values.tolist()
    [['leader', nan], ['follower', 0.0]]
    """
    if result.poses.shape[0] == 0:
        raise ValueError("`result` holds no trajectories: simulate with record=True")
    t1, n_runs, n_robots = result.poses.shape[:3]
    k = np.arange(t1)[:, None]
    in_run = k <= result.steps[None, :]  # (T + 1, R): samples of the run
    alive = result.present & ~result.crashed & in_run[..., None]
    active = alive[:-1] & in_run[1:, :, None]  # could move over step k
    stats = turn_rate_statistics(result.velocity[..., 1], active, dt=result.dt)
    intact = formation_intact(result.roles, result.crashed) & in_run
    error = formation_error(result.poses, result.leader_index, a_d=formation.a_d,
                            phi_d=formation.phi_d, b=formation.b)  # fmt: skip
    keep = intact[..., None] & np.isfinite(error)
    with np.errstate(invalid="ignore", divide="ignore"):
        rmse = np.sqrt(np.where(keep, error**2, 0.0).sum(axis=0) / keep.sum(axis=0))
    omega = np.where(np.concatenate([alive[:1], active]), result.velocity[..., 1], np.nan)
    cycles = cycle_samples(omega, band=cycle_band_rad_s)
    intact_s = (intact.sum(axis=0) - 1).clip(min=0) * result.dt
    first_role = np.where(result.roles[0] == 0, "leader", "follower")
    return pd.DataFrame({
        "run": np.repeat(np.arange(n_runs), n_robots),
        "robot": np.tile(np.arange(n_robots), n_runs),
        "role": first_role.reshape(-1),
        "max_abs_omega_rpm": (stats["max_abs"] * RAD_S_TO_RPM).reshape(-1),
        "omega_total_variation_rpm": (stats["total_variation"] * RAD_S_TO_RPM).reshape(-1),
        "omega_rate_rms_rad_s2": stats["rate_rms"].reshape(-1),
        "intact_s": np.repeat(intact_s, n_robots),
        "formation_rmse_intact_px": rmse.reshape(-1),
        "turn_cycle_samples": cycles.reshape(-1),
    })  # fmt: skip


def batch_statistics(table, *, by, columns):
    """Mean, standard deviation, minimum, maximum and count of columns over a batch.

    Parameters
    ----------
    table : pandas.DataFrame
        One row per run (and robot).
    by : list of str
        Columns that name a group (e.g. world and controllers).
    columns : list of str
        Numeric (or boolean) columns to summarise; NaN entries are left out of each column's
        statistics, and ``n`` counts the values that remain.

    Returns
    -------
    pandas.DataFrame
        Indexed by ``by``, with a two-level column index ``(column, statistic)`` and the
        statistics ``mean``, ``std`` (sample standard deviation, ``ddof=1``), ``min``,
        ``max`` and ``n``.

    Examples
    --------
    >>> t = pd.DataFrame({"ctrl": ["a", "a", "b"], "x": [1.0, 3.0, 5.0]})
    >>> batch_statistics(t, by=["ctrl"], columns=["x"]).loc["a", "x"].tolist()
    [2.0, 1.4142135623730951, 1.0, 3.0, 2.0]
    """
    missing = [c for c in [*by, *columns] if c not in table.columns]
    if missing:
        raise ValueError(f"`table` has no columns {missing}")
    numeric = table[list(by)].join(table[list(columns)].astype(float))
    out = numeric.groupby(list(by), sort=False)[list(columns)].agg(
        ["mean", "std", "min", "max", "count"]
    )
    return out.rename(columns={"count": "n"}, level=1)


def format_mean_sd(stats, *, decimals=1):
    """Format :func:`batch_statistics` output as ``"mean ± sd"`` strings, one column each.

    Parameters
    ----------
    stats : pandas.DataFrame
        From :func:`batch_statistics`.
    decimals : int or dict of str to int
        Decimals, for every column or per column (others default to 1).

    Returns
    -------
    pandas.DataFrame
        Same index, one string column per summarised column: ``"mean ± sd"``, the mean
        alone where one value defines no spread, ``"-"`` where no value was defined; and
        ``n``, the largest count of the row.

    Examples
    --------
    >>> t = pd.DataFrame({"ctrl": ["a", "a"], "x": [1.0, 3.0]})
    >>> row = format_mean_sd(batch_statistics(t, by=["ctrl"], columns=["x"])).loc["a"]
    >>> row["x"], int(row["n"])
    ('2.0 ± 1.4', 2)
    """
    columns = list(dict.fromkeys(stats.columns.get_level_values(0)))
    out = {}
    for c in columns:
        d = decimals.get(c, 1) if isinstance(decimals, dict) else int(decimals)
        mean, sd = stats[(c, "mean")], stats[(c, "std")]
        text = mean.map(f"{{:.{d}f}}".format)
        spread = text + " ± " + sd.map(f"{{:.{d}f}}".format)
        out[c] = spread.where(sd.notna(), text).where(mean.notna(), "-")
    table = pd.DataFrame(out, index=stats.index)
    table["n"] = stats.xs("n", axis=1, level=1).max(axis=1).astype(int)
    return table


def wilson_interval(successes, n, *, confidence=0.95):
    """Wilson score confidence interval of a binomial proportion.

    Parameters
    ----------
    successes : (...) array_like of int
        Number of successes, ``0 <= successes <= n``.
    n : (...) array_like of int
        Number of trials, >= 0; broadcast against ``successes``.
    confidence : float
        Confidence level, in (0, 1); 0.95 by default.

    Returns
    -------
    lower, upper : ndarray
        The interval's ends, of the broadcast shape, within [0, 1]; NaN where ``n`` is 0.

    Raises
    ------
    ValueError
        If a count is not a whole number, ``successes`` is outside ``[0, n]``, or
        ``confidence`` is outside (0, 1).

    Notes
    -----
    With :math:`\\hat p = k / n` and :math:`z` the standard normal quantile of
    :math:`1 - (1 - c)/2` (1.95996 for :math:`c = 0.95`), the interval is the set of
    :math:`p` with :math:`|\\hat p - p| \\le z \\sqrt{p (1 - p) / n}` [2]_:

    .. math::

        \\frac{k + z^2/2}{n + z^2} \\pm \\frac{z}{n + z^2} \\sqrt{\\frac{k (n - k)}{n}
        + \\frac{z^2}{4}}.

    Unlike the normal ("Wald") interval :math:`\\hat p \\pm z \\sqrt{\\hat p (1 - \\hat p)/n}`, it
    keeps its coverage near 0 and 1 and never leaves [0, 1]: 0 successes out of 20 give
    [0, 0.161], not [0, 0]. Newcombe [3]_ compares it with six other intervals and
    recommends it.

    References
    ----------
    .. [2] E. B. Wilson, "Probable inference, the law of succession, and statistical
       inference", J. Am. Stat. Assoc. 22 (1927) 209-212.
    .. [3] R. G. Newcombe, "Two-sided confidence intervals for the single proportion:
       comparison of seven methods", Statistics in Medicine 17 (1998) 857-872.

    Examples
    --------
    >>> lo, hi = wilson_interval([0, 81], [20, 263])
    >>> lo.round(4).tolist(), hi.round(4).tolist()
    ([0.0, 0.2553], [0.1611, 0.3662])
    """
    confidence = float(confidence)
    if not (0.0 < confidence < 1.0):
        raise ValueError(f"`confidence` must be in (0, 1), got {confidence!r}")
    k, n = np.broadcast_arrays(np.asarray(successes, dtype=float), np.asarray(n, dtype=float))
    for name, value in (("successes", k), ("n", n)):
        if not np.all(np.isfinite(value) & (value == np.round(value))):
            raise ValueError(f"`{name}` must hold whole numbers, got {value.tolist()}")
    if np.any((k < 0) | (k > n)):
        raise ValueError(f"`successes` must be in [0, n], got {k.tolist()} with `n` {n.tolist()}")
    z = NormalDist().inv_cdf(1.0 - (1.0 - confidence) / 2.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        centre = (k + z * z / 2.0) / (n + z * z)
        half = z / (n + z * z) * np.sqrt(k * (n - k) / n + z * z / 4.0)
    lower = np.where(n > 0, np.clip(centre - half, 0.0, 1.0), np.nan)
    upper = np.where(n > 0, np.clip(centre + half, 0.0, 1.0), np.nan)
    return lower, upper


def success_rate(table, *, by, column="success", confidence=0.95):
    """Success rate of each group of runs, with its Wilson confidence interval.

    Parameters
    ----------
    table : pandas.DataFrame
        One row per run.
    by : list of str
        Columns that name a group (e.g. controllers and noise level).
    column : str
        The boolean column that says whether a run succeeded.
    confidence : float
        Confidence level of the interval, in (0, 1).

    Returns
    -------
    pandas.DataFrame
        One row per group, in the order the groups first appear, with the ``by`` columns and
        ``n`` (runs), ``successes``, ``rate`` (``successes / n``), ``lower`` and ``upper``
        (:func:`wilson_interval`).

    Raises
    ------
    ValueError
        If a column is missing or ``column`` is not boolean.

    Examples
    --------
    >>> t = pd.DataFrame({"ctrl": ["a", "a", "a", "b"], "success": [True, True, False, True]})
    >>> r = success_rate(t, by=["ctrl"])
    >>> r[["ctrl", "n", "successes"]].values.tolist(), r["lower"].round(3).tolist()
    ([['a', 3, 2], ['b', 1, 1]], [0.208, 0.207])
    """
    missing = [c for c in [*by, column] if c not in table.columns]
    if missing:
        raise ValueError(f"`table` has no columns {missing}")
    if table[column].dtype != bool:
        raise ValueError(f"`column` {column!r} must be boolean, got dtype {table[column].dtype}")
    groups = table.groupby(list(by), sort=False)[column]
    out = pd.DataFrame({"n": groups.size(), "successes": groups.sum().astype(int)}).reset_index()
    out["rate"] = out["successes"] / out["n"]
    out["lower"], out["upper"] = wilson_interval(out["successes"], out["n"], confidence=confidence)
    return out
