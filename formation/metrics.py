"""Metrics of finished runs: smoothness, formation keeping, leader failure and Table 2.

The paper judges its controllers in words ("smoother", "stable velocity", "rough movement",
Section 4.2 of [1]_) and in one table (Table 2). These functions turn the words into numbers
computed from what the simulator recorded (:class:`formation.sim.SimResult`) and the tidy
tables :mod:`formation.experiments` builds from it: a summary (one row per run,
:data:`formation.experiments.SUMMARY_COLUMNS`) and an events table
(:attr:`formation.sim.SimResult.events`). Robot 0 starts as the leader and the others as
followers (the simulator's convention).

Per robot (Section 4.2):

- :func:`turn_rate_statistics`: the peak of :math:`|\\omega|` (the paper's "max amplitude"),
  the total variation of :math:`\\omega` and the RMS of :math:`d\\omega/dt`;
- :func:`formation_error`: the distance of each follower's offset point from its desired point
  (Eqs 5 and 16), and :func:`formation_intact`, the samples before the formation first breaks
  (a crash or a change of roles);
- :func:`cycle_samples`: the number of samples per oscillation cycle of a signal, our reading
  of the paper's undefined "data ... for every cycle" (errata R5-3);
- :func:`robot_summary`: all of them, one row per run and robot; :func:`batch_statistics`:
  mean, spread and n over a batch, and :func:`format_mean_sd` to print them;
- :func:`path_gap`: the Hausdorff distance between two runs' paths, to compare routes
  whatever the speeds;
- :func:`wilson_interval`: the Wilson score confidence interval of a success rate, and
  :func:`success_rate`: rates with their intervals, group by group.

Leader failure (Section 4.3):

- :func:`failure_outcomes` sorts each run into the paper's cases (Fig. 14: the follower
  completes the task, leader and follower collide, the follower crashes, or it wanders until
  the run ends) and :func:`failure_recovery` counts them per group;
- :func:`claim_only_it2` checks the paper's claim that only the IT2 follower completes the
  task after its leader fails;
- why robots collide: :func:`disc_view` gives where one robot's disc lies in another's field
  of view and :func:`disc_in_view` whether any sensor ray meets it (the sensors see only
  within 45 degrees of the heading).

Table 2 (Section 4.1): :func:`load_paper_table2` reads the paper's table, :func:`data_rates`
shows what its "Data (total)" per second would be, :func:`table2_runs` reduces our runs to the
table's two quantities, :func:`table2_ours` averages them, :func:`table2_comparison` puts
ours beside the paper's, cell by cell, and :func:`table2_ratios` gives IT2 over type-1 for
both (errata R7-1 to R7-3).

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
from scipy.spatial.distance import directed_hausdorff

from formation import constants, numerics
from formation._data import data_path
from formation.kinematics import desired_follower_pose, offset_point, wrap_angle
from formation.sensors import SensorModel

__all__ = [
    "FAILURE_OUTCOMES",
    "RAD_S_TO_RPM",
    "alternation",
    "avoidance_commands",
    "batch_statistics",
    "claim_only_it2",
    "cycle_samples",
    "data_rates",
    "disc_in_view",
    "disc_view",
    "failure_outcomes",
    "failure_recovery",
    "first_collision_time",
    "format_mean_sd",
    "formation_error",
    "formation_intact",
    "load_paper_table2",
    "path_gap",
    "robot_summary",
    "success_rate",
    "table2_comparison",
    "table2_ours",
    "table2_ratios",
    "table2_runs",
    "turn_rate_statistics",
    "wilson_interval",
    "window_summary",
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


def alternation(values):
    """Measure how a recorded command alternates from one control period to the next.

    Parameters
    ----------
    values : (T, ...) array_like
        A command over ``T >= 3`` consecutive control periods, time first.

    Returns
    -------
    reversal_share : ndarray, shape (...)
        The share of the ``T - 2`` pairs of consecutive steps whose changes have opposite
        signs: 1 for a command that goes up and down every period (a period-2 oscillation),
        whatever its mean; about 0 for a smooth one.
    median_step : ndarray, shape (...)
        The median of ``|values[k + 1] - values[k]|``.

    Raises
    ------
    ValueError
        If there are fewer than three samples.

    Examples
    --------
    >>> share, step = alternation([10.4, 8.0, 10.2, 7.8, 10.0])
    >>> float(share), round(float(step), 2)
    (1.0, 2.3)
    """
    x = _time_first("values", values, min_len=3)
    step = np.diff(x, axis=0)
    reversals = step[1:] * step[:-1] < 0
    return reversals.mean(axis=0), np.median(np.abs(step), axis=0)


def avoidance_commands(result, *, robot, below_px, fast_px_s):
    """Tabulate a robot's commanded velocity while an obstacle is within ``below_px``.

    Parameters
    ----------
    result : formation.sim.SimResult
        A recorded simulation.
    robot : int
        The robot.
    below_px : float
        A step counts when the robot's nearest reading is below this, px (pure avoidance:
        one robot diameter, 35 px, is where the arbitration's goal weight is 0).
    fast_px_s : float
        The velocity counted as fast, px/s.

    Returns
    -------
    pandas.DataFrame
        One row per run: ``steps`` (the steps that count, while the robot could move),
        ``median_v_px_s`` and ``max_v_px_s`` (its commanded velocity over them; NaN when
        none counts) and ``fast_share`` (the share of them with a command of at least
        ``fast_px_s``).

    Raises
    ------
    ValueError
        If ``result`` holds no trajectories or ``robot`` is out of range.
    """
    if result.poses.size == 0:
        raise ValueError("`result` must hold trajectories (record=True)")
    n = result.commands.shape[2]
    if not (isinstance(robot, int) and 0 <= robot < n):
        raise ValueError(f"`robot` must be an index below {n}, got {robot!r}")
    t = result.commands.shape[0]
    nearest = result.ranges[:t, :, robot].min(axis=-1)
    moving = result.present[:t, :, robot] & ~result.crashed[:t, :, robot]
    live = np.arange(t)[:, None] < result.steps[None, :]
    keep = (nearest < below_px) & moving & live
    v = result.commands[:, :, robot, 0]
    rows = []
    for r in range(v.shape[1]):
        sel = v[keep[:, r], r]
        rows.append(
            {
                "run": r,
                "steps": len(sel),
                "median_v_px_s": float(np.median(sel)) if len(sel) else math.nan,
                "max_v_px_s": float(sel.max()) if len(sel) else math.nan,
                "fast_share": float(np.mean(sel >= fast_px_s)) if len(sel) else math.nan,
            }
        )
    return pd.DataFrame(rows)


def window_summary(result, *, run, robot, start_s, end_s):
    """Summarise what one robot read and did over a window of a recorded run.

    Parameters
    ----------
    result : formation.sim.SimResult
        A recorded simulation.
    run, robot : int
        The run and the robot.
    start_s, end_s : float
        The window, s: the samples at ``start_s <= t <= end_s``.

    Returns
    -------
    pandas.DataFrame
        One row per quantity, indexed by ``quantity``: ``v (px/s)``, ``omega (rad/s)`` (what
        the robot applied over the step ending at each sample) and ``left``, ``front``,
        ``right (px)`` (its readings); columns ``min``, ``median``, ``max`` and ``samples``.

    Raises
    ------
    ValueError
        If the result holds no trajectories, an index is out of range or the window holds
        no sample of the run.
    """
    if result.poses.size == 0:
        raise ValueError("`result` must hold trajectories (record=True)")
    _, r_n, n = result.poses.shape[:3]
    for name, value, size in (("run", run, r_n), ("robot", robot, n)):
        if not (isinstance(value, int) and 0 <= value < size):
            raise ValueError(f"`{name}` must be an index below {size}, got {value!r}")
    t = np.arange(result.steps[run] + 1) * result.dt
    k = np.flatnonzero((t >= start_s - 1e-9) & (t <= end_s + 1e-9))
    if not len(k):
        raise ValueError(f"the window [{start_s}, {end_s}] s holds no sample of run {run}")
    series = {"v (px/s)": result.velocity[k, run, robot, 0],
              "omega (rad/s)": result.velocity[k, run, robot, 1]}  # fmt: skip
    names = ("left", "front", "right")
    for i in range(result.ranges.shape[-1]):
        label = names[i] if result.ranges.shape[-1] == 3 else f"sensor {i}"
        series[f"{label} (px)"] = result.ranges[k, run, robot, i]
    rows = [{"quantity": q, "min": float(x.min()), "median": float(np.median(x)),
             "max": float(x.max()), "samples": len(x)} for q, x in series.items()]  # fmt: skip
    return pd.DataFrame(rows).set_index("quantity")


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
        rate = step / dt
        rate_rms = np.sqrt(np.where(active, rate * rate, 0.0).sum(axis=0) / n)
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
    error = numerics.hypot(*np.moveaxis(offset_point(poses, b=b) - desired, -1, 0))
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
        rmse = np.sqrt(np.where(keep, error * error, 0.0).sum(axis=0) / keep.sum(axis=0))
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


#: The cases of a run after a leader failure, in the order :func:`failure_recovery` reports.
FAILURE_OUTCOMES = ("completed", "robots collided", "follower crashed", "wandered")

_COLLISION_KINDS = ("crash", "robot-collision")
_RUN_END_KINDS = ("arrived", "timeout", "stalled", "collision-end")


def _require(table, name, columns):
    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise ValueError(f"`{name}` must have the columns {missing}, got {list(table.columns)}")


def first_collision_time(events, n_runs):
    """Return each run's first collision time (a robot hitting the world or a robot), s.

    Parameters
    ----------
    events : pandas.DataFrame
        Columns ``run``, ``t``, ``kind`` (:attr:`formation.sim.SimResult.events`).
    n_runs : int
        Number of runs, >= 1 (runs without an event still get a value).

    Returns
    -------
    (n_runs,) ndarray of float
        The earliest ``t`` of a ``"crash"`` or ``"robot-collision"`` event per run, NaN for a
        run without one.

    Raises
    ------
    ValueError
        If a column is missing or ``n_runs`` is not a positive integer.

    Examples
    --------
    >>> ev = pd.DataFrame({"run": [0, 0, 1], "t": [5.0, 2.5, 7.0],
    ...                    "kind": ["crash", "robot-collision", "timeout"]})
    >>> first_collision_time(ev, 3).tolist()
    [2.5, nan, nan]
    """
    _require(events, "events", ("run", "t", "kind"))
    if not (isinstance(n_runs, int | np.integer) and n_runs >= 1):
        raise ValueError(f"`n_runs` must be a positive integer, got {n_runs!r}")
    out = np.full(int(n_runs), np.nan)
    hits = events[events["kind"].isin(_COLLISION_KINDS)]
    first = hits.groupby("run")["t"].min()
    out[first.index.to_numpy(dtype=int)] = first.to_numpy(dtype=float)
    return out


def failure_outcomes(summary, events):
    """Sort each run into what happened after its leader failed (the cases of Fig. 14).

    Parameters
    ----------
    summary : pandas.DataFrame
        One row per run, in run order, with ``run``, ``arrived`` and ``leader_failed``
        (:meth:`formation.experiments.Scenario.summary`).
    events : pandas.DataFrame
        The same runs' events, columns ``run``, ``robot``, ``kind``.

    Returns
    -------
    pandas.Series of str
        Indexed like ``summary``. For a run whose leader failed (a scheduled failure or a
        leader crash), the first that applies of:

        - ``"completed"``: the run succeeded, so a follower that took over reached the target
          (Fig. 14(d));
        - ``"robots collided"``: two robots collided (Fig. 14(b));
        - ``"follower crashed"``: a robot that started as a follower hit the world;
        - ``"wandered"``: none of these; the follower drove on until the run timed out or
          stalled (Fig. 14(a), (c): "unstable", "moves in a new direction").

        ``"no failure"`` for a run whose leader never failed.

    Raises
    ------
    ValueError
        If a column is missing.

    Examples
    --------
    >>> s = pd.DataFrame({"run": [0, 1, 2], "arrived": [True, False, False],
    ...                   "leader_failed": [True, True, False]})
    >>> ev = pd.DataFrame({"run": [1, 1], "robot": [0, 1],
    ...                    "kind": ["robot-collision", "robot-collision"]})
    >>> failure_outcomes(s, ev).tolist()
    ['completed', 'robots collided', 'no failure']
    """
    _require(summary, "summary", ("run", "arrived", "leader_failed"))
    _require(events, "events", ("run", "robot", "kind"))
    runs = summary["run"].to_numpy()
    collided = np.isin(runs, events.loc[events["kind"] == "robot-collision", "run"])
    follower_hit = (events["kind"] == "crash") & (events["robot"] >= 1)
    crashed = np.isin(runs, events.loc[follower_hit, "run"])
    success = summary["arrived"].to_numpy(dtype=bool)
    failed = summary["leader_failed"].to_numpy(dtype=bool)
    label = np.select(
        [~failed, success, collided, crashed],
        ["no failure", "completed", "robots collided", "follower crashed"],
        default="wandered",
    )
    return pd.Series(label, index=summary.index, name="after_failure")


def failure_recovery(summary, events, *, by=("env", "leader")):
    """Count, per group, how runs ended after a leader failure.

    Parameters
    ----------
    summary : pandas.DataFrame
        One row per run (see :func:`failure_outcomes`) with the ``by`` columns.
    events : pandas.DataFrame
        The same runs' events.
    by : sequence of str
        Columns to group by.

    Returns
    -------
    pandas.DataFrame
        One row per group: ``runs``; ``leader_failed``, runs whose leader failed;
        ``took_over``, runs where a follower became the leader (``takeover_time_s`` not NaN);
        one count per case of :data:`FAILURE_OUTCOMES`; and ``completed_share``, completed
        over ``leader_failed`` (NaN when no leader failed): the share of runs in which the
        follower completed the task after the leader failed.

    Raises
    ------
    ValueError
        If a column is missing.

    Examples
    --------
    >>> s = pd.DataFrame({"run": [0, 1], "env": ["open", "open"], "leader": ["it2", "it2"],
    ...                   "arrived": [True, False], "leader_failed": [True, True],
    ...                   "takeover_time_s": [22.0, float("nan")]})
    >>> ev = pd.DataFrame({"run": [1], "robot": [1], "kind": ["crash"]})
    >>> r = failure_recovery(s, ev)
    >>> cols = ["runs", "leader_failed", "completed", "follower crashed", "completed_share"]
    >>> r[cols].values.tolist()
    [[2.0, 2.0, 1.0, 1.0, 0.5]]
    """
    by = list(by)
    _require(summary, "summary", [*by, "takeover_time_s"])
    outcome = failure_outcomes(summary, events)
    table = summary[by].assign(
        runs=1,
        leader_failed=summary["leader_failed"].astype(int),
        took_over=summary["takeover_time_s"].notna().astype(int),
        **{case: (outcome == case).astype(int) for case in FAILURE_OUTCOMES},
    )
    out = table.groupby(by, sort=False).sum().reset_index()
    with np.errstate(invalid="ignore", divide="ignore"):
        share = out["completed"] / out["leader_failed"].where(out["leader_failed"] > 0)
    return out.assign(completed_share=share.astype(float))


def claim_only_it2(recovery, *, t1=("t1-8", "t1-27"), majority=0.5):
    """Check, per world, the paper's claim that only the IT2 follower completes the task.

    Parameters
    ----------
    recovery : pandas.DataFrame
        Rows of :func:`failure_recovery` grouped by ``env`` and ``leader``, with a row for
        ``"it2"`` and for each of ``t1`` in every world.
    t1 : sequence of str
        The type-1 controllers.
    majority : float
        A follower *completes the task* in a world when it did so in more than this share of
        the runs whose leader failed, in [0, 1).

    Returns
    -------
    pandas.DataFrame
        One row per world (in order of appearance): ``<kind> share`` and ``<kind> n`` (runs
        whose leader failed) per controller, ``ours`` (which followers complete the task:
        "IT2 only", "IT2 and type-1", "type-1 only" or "none") and ``claim`` ("agree" when
        ours is "IT2 only", the paper's Section 4.3 and Fig. 15, else "differs"). A world where
        some controller's leader never failed has NaN shares and claim "n/a".

    Raises
    ------
    ValueError
        If a column or a controller's row is missing, or ``majority`` is out of range.

    Examples
    --------
    >>> r = pd.DataFrame({"env": ["open"] * 3, "leader": ["t1-8", "t1-27", "it2"],
    ...                   "leader_failed": [20, 20, 20], "completed_share": [0.9, 0.0, 1.0]})
    >>> claim_only_it2(r)[["ours", "claim"]].values.tolist()
    [['IT2 and type-1', 'differs']]
    """
    _require(recovery, "recovery", ("env", "leader", "leader_failed", "completed_share"))
    if not (0.0 <= majority < 1.0):
        raise ValueError(f"`majority` must be in [0, 1), got {majority!r}")
    kinds = [*t1, "it2"]
    table = recovery.set_index(["env", "leader"])
    rows = {}
    for env in dict.fromkeys(recovery["env"]):
        missing = [k for k in kinds if (env, k) not in table.index]
        if missing:
            raise ValueError(f"`recovery` must have rows for {env!r} and {missing}, got none")
        row = {}
        for k in kinds:
            row[f"{k} share"] = float(table.loc[(env, k), "completed_share"])
            row[f"{k} n"] = int(table.loc[(env, k), "leader_failed"])
        shares = [row[f"{k} share"] for k in kinds]
        if any(np.isnan(shares)):
            row["ours"], row["claim"] = "n/a", "n/a"
        else:
            it2 = row["it2 share"] > majority
            type1 = any(row[f"{k} share"] > majority for k in t1)
            row["ours"] = {(True, False): "IT2 only", (True, True): "IT2 and type-1",
                           (False, True): "type-1 only"}.get((it2, type1), "none")  # fmt: skip
            row["claim"] = "agree" if row["ours"] == "IT2 only" else "differs"
        rows[env] = row
    return pd.DataFrame.from_dict(rows, orient="index").rename_axis("env")


def disc_in_view(bearing, half_width, *, sensor=SensorModel()):
    """Return whether any sensor ray points at a disc (range and occlusion aside).

    Parameters
    ----------
    bearing, half_width : array_like
        The disc's bearing and half-width from the observer's heading, rad
        (:func:`disc_view`), broadcast against each other.
    sensor : formation.sensors.SensorModel
        The observer's sensors; every ray of :attr:`~formation.sensors.SensorModel.ray_angles`
        counts.

    Returns
    -------
    ndarray of bool
        True where some ray's direction lies within ``half_width`` of ``bearing``.

    Examples
    --------
    >>> disc_in_view(np.radians([0.0, -70.0, -76.0]), np.radians(30.0)).tolist()
    [True, True, False]
    """
    rays = np.asarray(sensor.ray_angles, dtype=float)
    b = np.asarray(bearing, dtype=float)[..., None]
    h = np.asarray(half_width, dtype=float)[..., None]
    return np.any(np.abs(wrap_angle(rays - b)) <= h, axis=-1)


def disc_view(observer, other, *, radius=constants.ROBOT_RADIUS_PX):
    """Return where another robot's disc lies as seen from a robot: gap, bearing, half-width.

    Parameters
    ----------
    observer, other : (..., 3) array_like
        Poses ``(x, y, theta)`` in px and rad, broadcast against each other.
    radius : float
        Both robots' radius, px (> 0).

    Returns
    -------
    gap : ndarray
        Rim-to-rim distance, px (0 at contact), shape ``broadcast(...)``.
    bearing : ndarray
        Direction of the other robot's centre from the observer's heading, rad, in
        :math:`(-\\pi, \\pi]`, positive to the left.
    half_width : ndarray
        Half the angle the other disc spans seen from the observer's centre, rad.

    Raises
    ------
    ValueError
        If ``radius`` is not positive or a pose does not end in 3 components.

    Notes
    -----
    With :math:`d` the distance between the centres, the gap is :math:`d - 2r`, the bearing
    :math:`\\operatorname{atan2}(\\Delta y, \\Delta x) - \\theta` and the half-width
    :math:`\\arcsin(r / d)` (the tangents from the observer's centre). A ray from the
    observer at angle :math:`\\alpha` from its heading meets the disc exactly when
    :math:`|\\alpha - \\text{bearing}| \\le` half-width, so a disc whose extent lies outside
    every sensor ray is invisible however near it is.

    Examples
    --------
    >>> gap, bearing, half = disc_view([0.0, 0.0, 0.0], [0.0, 70.0, 0.0], radius=17.5)
    >>> float(gap), round(float(np.degrees(bearing))), round(float(np.degrees(half)), 1)
    (35.0, 90, 14.5)
    """
    if not (np.isfinite(radius) and radius > 0):
        raise ValueError(f"`radius` must be finite and positive, got {radius!r}")
    a, b = np.asarray(observer, dtype=float), np.asarray(other, dtype=float)
    for name, pose in (("observer", a), ("other", b)):
        if pose.shape[-1:] != (3,):
            raise ValueError(f"`{name}` must have shape (..., 3), got {pose.shape}")
    dx, dy = b[..., 0] - a[..., 0], b[..., 1] - a[..., 1]
    d = numerics.hypot(dx, dy)
    bearing = wrap_angle(numerics.arctan2(dy, dx) - a[..., 2])
    sine = np.clip(radius / np.maximum(d, radius), 0.0, 1.0)
    half = numerics.arctan2(sine, np.sqrt((1.0 - sine) * (1.0 + sine)))  # arcsin(sine)
    return d - 2.0 * radius, bearing, half


def load_paper_table2():
    """Return the paper's Table 2 as printed (``data/paper/table2.csv``).

    Returns
    -------
    pandas.DataFrame
        Columns ``environment`` (our world's name), ``paper_label``, ``controller``
        (``"t1"`` or ``"it2"``), ``data_total`` (the paper's undefined "Data (total)"),
        ``time_s`` ("Time (sec)") and ``failed`` (True where the paper prints "Fail in").

    Examples
    --------
    >>> t = load_paper_table2()
    >>> t.loc[t["environment"] == "circle", ["controller", "data_total", "failed"]].values.tolist()
    [['t1', 1169, True], ['it2', 486, False]]
    """
    return pd.read_csv(data_path("paper", "table2.csv"), comment="#")


def data_rates(table):
    """Return each row's "data" per second, the check that rules out a fixed logging period.

    Parameters
    ----------
    table : pandas.DataFrame
        Rows with ``data_total`` and ``time_s`` (s, > 0), such as :func:`load_paper_table2`.

    Returns
    -------
    pandas.DataFrame
        The table with ``data_per_s = data_total / time_s``.

    Raises
    ------
    ValueError
        If a column is missing or a time is not positive.

    Notes
    -----
    Data logged at a fixed period :math:`T` number :math:`t / T` after :math:`t` seconds,
    so every row of such a table has the same rate :math:`1 / T`. The paper's rows range from
    2.6 to 18.3 per second (errata R7-1).

    Examples
    --------
    >>> r = data_rates(load_paper_table2())
    >>> r["data_per_s"].round(2).tolist()[:2]
    [18.29, 4.35]
    """
    _require(table, "table", ("data_total", "time_s"))
    time = table["time_s"].to_numpy(dtype=float)
    if not np.all(time > 0):
        raise ValueError(f"`table` times must be positive, got {time.tolist()}")
    return table.assign(data_per_s=table["data_total"].to_numpy(dtype=float) / time)


def table2_runs(summary, events):
    """Reduce each run to Table 2's quantities: "data (total)", time, and whether it failed.

    Parameters
    ----------
    summary : pandas.DataFrame
        One row per run, in run order: ``run``, ``env``, ``leader``, ``seed``, ``arrived``,
        ``collisions``, ``data_total``, ``time_to_target_s``, ``takeover_time_s``
        (:meth:`formation.experiments.Scenario.summary`).
    events : pandas.DataFrame
        The same runs' events (columns ``run``, ``t``, ``kind``).

    Returns
    -------
    pandas.DataFrame
        One row per run: ``environment``, ``controller`` (the leader's kind; in Table 2 both
        robots run the same controller), ``seed``, ``data_total`` (control cycles until the
        run ended, errata R7-1), ``failed``, ``time_s`` and ``fail_time_s``,
        ``follower_finished``.

    Notes
    -----
    A run *fails* unless its leader reached the target without any robot crashing (the
    paper's "Fail in 63.9" rows are the controllers that "crash the wall", Section 4.1). For
    a run that did not fail, ``time_s`` is its time to the target; for one that did,
    ``fail_time_s`` and ``time_s`` are the time of its first collision, or of its end when it
    timed out without one. ``follower_finished`` marks failed runs that a follower still
    completed after taking over (errata R7-3).

    Raises
    ------
    ValueError
        If a column is missing.

    Examples
    --------
    >>> s = pd.DataFrame({"run": [0, 1], "env": ["open"] * 2, "leader": ["it2"] * 2,
    ...                   "seed": [0, 1], "arrived": [True, True], "collisions": [0, 1],
    ...                   "data_total": [504, 700], "time_to_target_s": [50.4, 70.0],
    ...                   "takeover_time_s": [float("nan"), 40.0]})
    >>> ev = pd.DataFrame({"run": [1], "t": [38.1], "kind": ["crash"]})
    >>> table2_runs(s, ev)[["failed", "time_s", "follower_finished"]].values.tolist()
    [[False, 50.4, False], [True, 38.1, True]]
    """
    _require(summary, "summary", ("run", "env", "leader", "seed", "arrived", "collisions",
                                  "data_total", "time_to_target_s",
                                  "takeover_time_s"))  # fmt: skip
    _require(events, "events", ("run", "t", "kind"))
    runs = summary["run"].to_numpy(dtype=int)
    n = int(runs.max()) + 1 if len(runs) else 1
    hit = first_collision_time(events, n)[runs]
    ends = events[events["kind"].isin(_RUN_END_KINDS)].groupby("run")["t"].max()
    end = ends.reindex(runs).to_numpy(dtype=float)
    success = summary["arrived"].to_numpy(dtype=bool)
    failed = ~(success & (summary["collisions"].to_numpy() == 0))
    fail_time = np.where(failed, np.where(np.isnan(hit), end, hit), np.nan)
    time = np.where(failed, fail_time, summary["time_to_target_s"].to_numpy(dtype=float))
    return pd.DataFrame({
        "environment": summary["env"].to_numpy(), "controller": summary["leader"].to_numpy(),
        "seed": summary["seed"].to_numpy(), "data_total": summary["data_total"].to_numpy(),
        "failed": failed, "time_s": time, "fail_time_s": fail_time,
        "follower_finished": failed & success & summary["takeover_time_s"].notna().to_numpy(),
    })  # fmt: skip


def table2_ours(runs):
    """Average :func:`table2_runs` per environment and controller.

    Parameters
    ----------
    runs : pandas.DataFrame
        Rows of :func:`table2_runs`.

    Returns
    -------
    pandas.DataFrame
        One row per (environment, controller), in order of first appearance: ``n`` runs,
        ``data_total`` (mean), ``fail_share``, ``time_s`` (mean time to the target of the
        runs that did not fail, NaN if all failed), ``fail_time_s`` (mean failure time of
        those that failed, NaN if none did) and ``follower_finished`` (runs).

    Raises
    ------
    ValueError
        If a column is missing.

    Examples
    --------
    >>> runs = pd.DataFrame({"environment": ["open"] * 2, "controller": ["it2"] * 2,
    ...                      "data_total": [500, 700], "failed": [False, True],
    ...                      "time_s": [50.0, 38.0], "fail_time_s": [np.nan, 38.0],
    ...                      "follower_finished": [False, True]})
    >>> row = table2_ours(runs).iloc[0]
    >>> int(row["n"]), float(row["fail_share"]), float(row["time_s"]), float(row["fail_time_s"])
    (2, 0.5, 50.0, 38.0)
    """
    _require(runs, "runs", ("environment", "controller", "data_total", "failed", "time_s",
                            "fail_time_s", "follower_finished"))  # fmt: skip
    failed = runs["failed"].astype(bool)
    table = runs.assign(
        n=1,
        ok_time=runs["time_s"].where(~failed),
        fail_share=failed.astype(float),
        follower_finished=runs["follower_finished"].astype(int),
    )
    out = table.groupby(["environment", "controller"], sort=False).agg(
        n=("n", "sum"), data_total=("data_total", "mean"), fail_share=("fail_share", "mean"),
        time_s=("ok_time", "mean"), fail_time_s=("fail_time_s", "mean"),
        follower_finished=("follower_finished", "sum"),
    )  # fmt: skip
    return out.reset_index()


def _who_fails(t1_failed, it2_failed):
    return {(True, True): "both", (True, False): "T1", (False, True): "IT2"}.get(
        (bool(t1_failed), bool(it2_failed)), "none"
    )


def _lower(t1, it2, *, neither="neither"):
    """Which of two values is lower ("T1", "IT2", "equal"); NaN counts as infinite."""
    t1 = np.inf if np.isnan(t1) else t1
    it2 = np.inf if np.isnan(it2) else it2
    if np.isinf(t1) and np.isinf(it2):
        return neither
    return "equal" if t1 == it2 else ("T1" if t1 < it2 else "IT2")


def _time_cell(failed, time_s, fail_time_s):
    return f"fail in {fail_time_s:.1f}" if failed else f"{time_s:.1f}"


def _table2_pairs(paper, ours, *, t1, majority):
    """Yield, per environment of ``paper`` in its order, its T1 and IT2 rows and ours."""
    _require(paper, "paper", ("environment", "controller", "data_total", "time_s", "failed"))
    _require(ours, "ours", ("environment", "controller", "data_total", "fail_share", "time_s",
                            "fail_time_s"))  # fmt: skip
    if not (0.0 <= majority < 1.0):
        raise ValueError(f"`majority` must be in [0, 1), got {majority!r}")
    mine = ours.set_index(["environment", "controller"])
    theirs = paper.set_index(["environment", "controller"])
    for env in dict.fromkeys(paper["environment"]):
        missing = [c for c in (t1, "it2") if (env, c) not in mine.index]
        if missing:
            raise ValueError(f"`ours` must have rows for {env!r} and {missing}, got none")
        yield (
            env,
            (theirs.loc[(env, "t1")], theirs.loc[(env, "it2")]),
            (mine.loc[(env, t1)], mine.loc[(env, "it2")]),
        )


def table2_comparison(paper, ours, *, t1="t1-8", majority=0.5):
    """Put our Table 2 beside the paper's, with agree/differs per comparable cell.

    Parameters
    ----------
    paper : pandas.DataFrame
        The paper's table (:func:`load_paper_table2`).
    ours : pandas.DataFrame
        Our table (:func:`table2_ours`), with a row per environment for ``t1`` and ``"it2"``.
    t1 : str
        Which of our type-1 controllers stands for the paper's "T1FLC" (errata R7-2).
    majority : float
        A controller *fails* in our table when more than this share of its runs failed
        (with one run: when it failed), in [0, 1).

    Returns
    -------
    pandas.DataFrame
        One row per environment of ``paper``, in its order, indexed by environment:

        - ``data T1``, ``data IT2``: paper's, ours (mean), side by side;
        - ``time T1``, ``time IT2``: "111.7" or "fail in 63.9", paper's and ours (ours: the
          mean time to the target, or the mean failure time when the controller fails);
        - ``fail share T1 ours``, ``fail share IT2 ours``;
        - ``who fails`` ("T1", "IT2", "both", "none"), ``fewer data`` and ``faster``
          ("T1", "IT2", "equal"; a failing controller never arrives, so "neither" when
          both fail), each as ``<name> paper``, ``<name> ours`` and ``<name>`` = "agree" or
          "differs".

    Raises
    ------
    ValueError
        If a column is missing, ``majority`` is out of range, or ``ours`` lacks a row the
        paper has.

    Examples
    --------
    >>> paper = load_paper_table2()
    >>> paper = paper[paper["environment"] == "circle"]
    >>> ours = pd.DataFrame({"environment": ["circle"] * 2, "controller": ["t1-8", "it2"],
    ...                      "n": [1, 1], "data_total": [2093.0, 1983.0],
    ...                      "fail_share": [0.0, 0.0], "time_s": [209.3, 198.3],
    ...                      "fail_time_s": [np.nan, np.nan], "follower_finished": [0, 0]})
    >>> row = table2_comparison(paper, ours).loc["circle"]
    >>> row[["who fails paper", "who fails ours", "who fails", "faster"]].tolist()
    ['T1', 'none', 'differs', 'agree']
    """
    rows = {}
    for env, (p1, p2), (o1, o2) in _table2_pairs(paper, ours, t1=t1, majority=majority):
        f1, f2 = o1["fail_share"] > majority, o2["fail_share"] > majority
        cells = {
            "data T1 paper": int(p1["data_total"]), "data T1 ours": round(o1["data_total"]),
            "data IT2 paper": int(p2["data_total"]), "data IT2 ours": round(o2["data_total"]),
            "time T1 paper": _time_cell(p1["failed"], p1["time_s"], p1["time_s"]),
            "time T1 ours": _time_cell(f1, o1["time_s"], o1["fail_time_s"]),
            "time IT2 paper": _time_cell(p2["failed"], p2["time_s"], p2["time_s"]),
            "time IT2 ours": _time_cell(f2, o2["time_s"], o2["fail_time_s"]),
            "fail share T1 ours": float(o1["fail_share"]),
            "fail share IT2 ours": float(o2["fail_share"]),
            "who fails paper": _who_fails(p1["failed"], p2["failed"]),
            "who fails ours": _who_fails(f1, f2),
            "fewer data paper": _lower(float(p1["data_total"]), float(p2["data_total"])),
            "fewer data ours": _lower(float(o1["data_total"]), float(o2["data_total"])),
            "faster paper": _lower(np.nan if p1["failed"] else float(p1["time_s"]),
                                   np.nan if p2["failed"] else float(p2["time_s"])),
            "faster ours": _lower(np.nan if f1 else float(o1["time_s"]),
                                  np.nan if f2 else float(o2["time_s"])),
        }  # fmt: skip
        for name in ("who fails", "fewer data", "faster"):
            same = cells[f"{name} paper"] == cells[f"{name} ours"]
            cells[name] = "agree" if same else "differs"
        rows[env] = cells
    return pd.DataFrame.from_dict(rows, orient="index").rename_axis("environment")


def table2_ratios(paper, ours, *, t1="t1-8", majority=0.5):
    """Return Table 2's IT2 / type-1 ratios, the paper's beside ours, per environment.

    Parameters
    ----------
    paper, ours, t1, majority
        As in :func:`table2_comparison`.

    Returns
    -------
    pandas.DataFrame
        Indexed by environment in the paper's order: ``data paper``, ``data ours`` (IT2's
        "data (total)" over type-1's) and ``time paper``, ``time ours`` (IT2's time to the
        target over type-1's; NaN where either controller fails, since a failure time is no
        time to the target).

    Raises
    ------
    ValueError
        If a column is missing, ``majority`` is out of range, or ``ours`` lacks a row the
        paper has.

    Notes
    -----
    A ratio below 1 means IT2 needs less: :math:`r = q_{IT2} / q_{T1}` for ``q`` the data
    or the time. The paper's own data ratios run from 0.38 (six obstacles) to 0.85 (oval).

    Examples
    --------
    >>> paper = load_paper_table2()
    >>> paper = paper[paper["environment"] == "six-obstacles"]
    >>> ours = pd.DataFrame({"environment": ["six-obstacles"] * 2, "controller": ["t1-8", "it2"],
    ...                      "data_total": [1000.0, 500.0], "fail_share": [0.0, 0.0],
    ...                      "time_s": [100.0, 50.0], "fail_time_s": [np.nan, np.nan]})
    >>> table2_ratios(paper, ours).round(2).values.tolist()
    [[0.38, 0.5, 2.5, 0.5]]
    """
    rows = {}
    for env, (p1, p2), (o1, o2) in _table2_pairs(paper, ours, t1=t1, majority=majority):
        ours_failed = o1["fail_share"] > majority or o2["fail_share"] > majority
        rows[env] = {
            "data paper": float(p2["data_total"]) / float(p1["data_total"]),
            "data ours": float(o2["data_total"]) / float(o1["data_total"]),
            "time paper": np.nan if p1["failed"] or p2["failed"]
            else float(p2["time_s"]) / float(p1["time_s"]),
            "time ours": np.nan if ours_failed else float(o2["time_s"]) / float(o1["time_s"]),
        }  # fmt: skip
    return pd.DataFrame.from_dict(rows, orient="index").rename_axis("environment")


def _path(name, value):
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] < 2:
        raise ValueError(f"`{name}` must have shape (n, 2) or (n, 3) with n >= 1, got {arr.shape}")
    if not np.all(np.isfinite(arr[:, :2])):
        raise ValueError(f"`{name}` must hold finite positions")
    return arr[:, :2]


def path_gap(a, b):
    """Return the Hausdorff distance between two sampled paths, px.

    Parameters
    ----------
    a, b : (n, 2) or (n, 3) array_like
        Positions (or poses, whose heading is ignored) along each path, px; the two may have
        different numbers of samples.

    Returns
    -------
    float
        The largest distance from a sample of either path to the nearest sample of the other.

    Raises
    ------
    ValueError
        If a path is not a non-empty (n, 2) or (n, 3) array of finite numbers.

    Notes
    -----
    :math:`H(A, B) = \\max\\{\\max_{a \\in A} \\min_{b \\in B} \\lVert a - b \\rVert,\\;
    \\max_{b \\in B} \\min_{a \\in A} \\lVert a - b \\rVert\\}`, over the samples
    (:func:`scipy.spatial.distance.directed_hausdorff`). It compares the *shapes* of two paths
    whatever their speeds: two robots on the same route at different speeds have a small gap,
    two routes around different sides of an obstacle a large one. Between samples of a robot
    moving at most 12 px/s every 0.1 s (at most 1.2 px apart), the sampled value is within
    1.2 px of the value for the continuous paths (0.6 px for each path's sampling).

    Examples
    --------
    >>> path_gap([[0, 0], [10, 0]], [[0, 3], [10, 4]])
    4.0
    """
    a, b = _path("a", a), _path("b", b)
    return float(max(directed_hausdorff(a, b)[0], directed_hausdorff(b, a)[0]))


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


def success_rate(table, *, by, column="arrived", confidence=0.95):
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
    >>> t = pd.DataFrame({"ctrl": ["a", "a", "a", "b"], "arrived": [True, True, False, True]})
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
