"""The robustness study: Monte Carlo grids of paired runs and tests of the paper's claims.

The paper's evidence is one run per case; its claims are about uncertainty. This module runs
grids of batched simulations (:func:`run_grid`) in which every controller pair meets the same
seeds and the same jittered worlds (:func:`jittered_worlds`), so that comparisons are paired,
and turns four of the paper's claims into hypothesis tests, each returning a tidy verdict row
(:data:`VERDICT_COLUMNS`):

- :func:`check_noise_tolerance`: "IT2 copes better with sensor imprecision than type-1";
- :func:`check_non_inferiority`: "IT2 with 8 rules matches or beats type-1 with 27 rules";
- :func:`check_smoother`: "IT2 is smoother than PID";
- :func:`check_completes_after_failure`: "the follower completes the task after the leader
  fails".

The statistics behind them are :func:`mcnemar_exact` (paired proportions) and
:func:`newcombe_interval` (a difference of two proportions); Wilcoxon's signed-rank test and
the binomial test come from :mod:`scipy.stats`.

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
.. [2] R. G. Newcombe, "Interval estimation for the difference between independent
   proportions: comparison of eleven methods", Statistics in Medicine 17 (1998) 873-890.
.. [3] Q. McNemar, "Note on the sampling error of the difference between correlated
   proportions or percentages", Psychometrika 12 (1947) 153-157.
"""

import itertools
import math
import zlib
from dataclasses import replace

import numpy as np
import pandas as pd
from scipy import stats

from formation.experiments import run_scenario
from formation.metrics import success_rate, wilson_interval
from formation.sim import SimConfig
from formation.world import World, jitter_world, load_world

__all__ = [
    "CELL_MEASURES",
    "GRID_COLUMNS",
    "HEADING_JITTER_RAD",
    "VERDICT_COLUMNS",
    "cell_table",
    "check_completes_after_failure",
    "check_noise_tolerance",
    "check_non_inferiority",
    "check_smoother",
    "jittered_worlds",
    "mcnemar_exact",
    "newcombe_interval",
    "run_grid",
    "verdict",
]

#: The condition columns :func:`run_grid` adds in front of the scenario summary.
GRID_COLUMNS = ("pair", "sensor_noise", "sensor_dropout", "actuator_noise", "fou_scale",
                "world_index")  # fmt: skip

#: The columns of a verdict row.
VERDICT_COLUMNS = ("claim", "test", "statistic", "p_value", "ci_low", "ci_high", "n", "verdict")


#: Default start-heading jitter of :func:`jittered_worlds`: 5 degrees, in rad.
HEADING_JITTER_RAD = math.radians(5.0)


def jittered_worlds(env, *, n_worlds, seed, obstacle_px=10.0, start_px=5.0,
                    heading_rad=HEADING_JITTER_RAD) -> tuple:  # fmt: skip
    """Return ``n_worlds`` randomly perturbed copies of one world (errata B-1).

    Parameters
    ----------
    env : str or World
        A world name (:func:`formation.world.world_names`) or a World.
    n_worlds : int
        How many copies, >= 1.
    seed : int or sequence of int
        Seed of the :class:`numpy.random.Generator` that draws every copy.
    obstacle_px, start_px, heading_rad : float
        The jitter sizes of :func:`formation.world.jitter_world`: obstacles and the start move
        by up to this many px along each axis, the start heading turns by up to
        ``heading_rad``.

    Returns
    -------
    tuple of World
        The copies, in the order drawn.

    Raises
    ------
    ValueError
        If ``n_worlds`` is not a positive integer (or a jitter size is negative).

    Examples
    --------
    >>> ws = jittered_worlds("open", n_worlds=2, seed=0)
    >>> [w.name for w in ws], bool(np.all(ws[0].start == ws[1].start))
    (['open~jitter', 'open~jitter'], False)
    """
    if not (isinstance(n_worlds, int) and not isinstance(n_worlds, bool) and n_worlds >= 1):
        raise ValueError(f"`n_worlds` must be a positive integer, got {n_worlds!r}")
    world = env if isinstance(env, World) else load_world(env)
    rng = np.random.default_rng(seed)
    return tuple(jitter_world(world, rng, obstacle_px=obstacle_px, start_px=start_px,
                              heading_rad=heading_rad) for _ in range(n_worlds))  # fmt: skip


def _values(name, values) -> tuple:
    values = tuple(float(v) for v in np.atleast_1d(values))
    if not values or not all(math.isfinite(v) and v >= 0 for v in values):
        raise ValueError(f"`{name}` must hold finite non-negative values, got {values!r}")
    return values


def run_grid(envs, pairs, *, runs, n_worlds, seed=0, sensor_noise=(0.0,), sensor_dropout=(0.0,),
             actuator_noise=(0.0,), fou_scale=(1.0,), leader_fails_at=None,
             config=None) -> pd.DataFrame:  # fmt: skip
    """Run every cell of a grid of conditions, with paired runs across cells.

    A cell is one world, one controller pair and one value of each noise axis, with ``runs``
    simulations; the cells of every world with the same pair and noise run as one batch
    (:func:`formation.experiments.run_scenario`), since a batch's cost is mostly per step.
    Run ``i`` of every cell of a world has the seed ``i`` and the jittered world
    ``i % n_worlds``, drawn once per world by :func:`jittered_worlds` with the seed
    ``[seed, crc32(name)]`` (the same whatever the other worlds of the grid), so that every
    controller and every noise level, in this grid or another with the same ``seed``, meets
    the same worlds and seeds.

    Parameters
    ----------
    envs : sequence of str
        World names.
    pairs : sequence of (str, str)
        ``(leader, follower)`` controller kinds (:func:`formation.controllers.make_controllers`).
    runs : int
        Runs per cell, >= 1.
    n_worlds : int
        Distinct jittered copies of each world, reused round-robin by the runs, >= 1.
    seed : int
        Seed of the jitter; the runs' seeds are ``0 .. runs - 1``.
    sensor_noise : sequence of float
        Standard deviations of the range noise, px.
    sensor_dropout : sequence of float
        Probabilities that a reading drops out (:class:`formation.sensors.SensorModel`).
    actuator_noise : sequence of float
        Relative standard deviations of the actuators' noise.
    fou_scale : sequence of float
        Widths of the IT2 footprints of uncertainty (× the paper's; 0: type-1 sets).
    leader_fails_at : float, optional
        Time of a leader failure ("stop"), s.
    config : SimConfig, optional
        Other simulation settings; ``SimConfig()`` by default.

    Returns
    -------
    pandas.DataFrame
        One row per run: :data:`GRID_COLUMNS` (``pair`` is ``"leader/follower"``) followed
        by the columns of :meth:`formation.experiments.Scenario.summary` (``env`` is the
        world's name without the ``~jitter`` suffix).

    Raises
    ------
    ValueError
        If ``runs`` or ``n_worlds`` is not a positive integer or a noise axis is empty or
        negative.

    Examples
    --------
    >>> t = run_grid(["open"], [("it2", "it2")], runs=2, n_worlds=1, sensor_noise=[0.0, 5.0],
    ...              config=SimConfig(t_max=2.0))
    >>> t[["sensor_noise", "seed", "world_index"]].values.tolist()
    [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [5.0, 0.0, 0.0], [5.0, 1.0, 0.0]]
    """
    if not (isinstance(runs, int) and not isinstance(runs, bool) and runs >= 1):
        raise ValueError(f"`runs` must be a positive integer, got {runs!r}")
    axes = [
        _values("sensor_noise", sensor_noise),
        _values("sensor_dropout", sensor_dropout),
        _values("actuator_noise", actuator_noise),
        _values("fou_scale", fou_scale),
    ]
    config = SimConfig() if config is None else config
    if not (isinstance(n_worlds, int) and not isinstance(n_worlds, bool) and n_worlds >= 1):
        raise ValueError(f"`n_worlds` must be a positive integer, got {n_worlds!r}")
    index = np.arange(runs) % n_worlds
    cell_worlds, seeds = [], []
    for env in envs:  # every world of the grid in one batch: a cell is one simulation
        worlds = jittered_worlds(env, n_worlds=n_worlds, seed=[seed, zlib.crc32(env.encode())])
        cell_worlds += [worlds[i] for i in index]
        seeds += range(runs)
    tables = []
    for (leader, follower), (noise, dropout, actuator, fou) in itertools.product(
        pairs, itertools.product(*axes)
    ):
        cfg = replace(config, sensor=replace(config.sensor, dropout_prob=dropout))
        sc = run_scenario(cell_worlds, leader=leader, follower=follower, seeds=seeds,
                          config=cfg, sensor_noise=noise, actuator_noise=actuator,
                          leader_fails_at=leader_fails_at, fou_scale=fou,
                          record=False)  # fmt: skip
        s = sc.summary()
        s["env"] = s["env"].str.removesuffix("~jitter")
        front = {"pair": f"{leader}/{follower}", "sensor_noise": noise,
                 "sensor_dropout": dropout, "actuator_noise": actuator, "fou_scale": fou,
                 "world_index": np.tile(index, len(envs))}  # fmt: skip
        for i, (name, value) in enumerate(front.items()):
            s.insert(i, name, value)
        tables.append(s)
    table = pd.concat(tables, ignore_index=True)
    order = {env: k for k, env in enumerate(envs)}  # rows by world, then as the cells ran
    key = table["env"].map(order)
    return table.iloc[np.argsort(key.to_numpy(), kind="stable")].reset_index(drop=True)


def mcnemar_exact(b, c):
    """Two-sided exact McNemar test of paired proportions.

    Parameters
    ----------
    b, c : int
        The discordant pair counts: pairs where only the first member succeeded, and pairs
        where only the second did; >= 0.

    Returns
    -------
    float
        The p-value, in (0, 1]; 1 when there is no discordant pair.

    Raises
    ------
    ValueError
        If a count is negative or not a whole number.

    Notes
    -----
    Under the null hypothesis that both members succeed equally often, each of the
    :math:`b + c` discordant pairs falls either way with probability 1/2 [3]_, so the p-value
    is the two-sided binomial test of :math:`b` out of :math:`b + c` at :math:`p = 1/2`:
    :math:`\\min(1, 2 \\sum_{i \\le \\min(b, c)} \\binom{b + c}{i} 2^{-(b + c)})`.

    Examples
    --------
    >>> round(mcnemar_exact(0, 5), 4)  # 2 / 2**5
    0.0625
    """
    for name, value in (("b", b), ("c", c)):
        if not (float(value) == round(float(value)) and value >= 0):
            raise ValueError(f"`{name}` must be a non-negative whole number, got {value!r}")
    b, c = int(b), int(c)
    if b + c == 0:
        return 1.0
    return float(stats.binomtest(b, b + c, 0.5, alternative="two-sided").pvalue)


def newcombe_interval(k1, n1, k2, n2, *, confidence=0.95):
    """Newcombe's hybrid score interval for a difference of two proportions, p1 - p2.

    Parameters
    ----------
    k1, n1 : int
        Successes and trials of the first group, ``0 <= k1 <= n1``, ``n1 >= 1``.
    k2, n2 : int
        The same for the second group.
    confidence : float
        Confidence level, in (0, 1).

    Returns
    -------
    lower, upper : float
        The interval's ends, within [-1, 1].

    Raises
    ------
    ValueError
        As :func:`formation.metrics.wilson_interval`, or if a group has no trials.

    Notes
    -----
    Method 10 of [2]_: with :math:`(l_i, u_i)` the Wilson interval of :math:`\\hat p_i`,

    .. math::

        \\hat p_1 - \\hat p_2 - \\sqrt{(\\hat p_1 - l_1)^2 + (u_2 - \\hat p_2)^2}, \\quad
        \\hat p_1 - \\hat p_2 + \\sqrt{(u_1 - \\hat p_1)^2 + (\\hat p_2 - l_2)^2}.

    It treats the groups as independent; for positively correlated paired runs it is wider
    than a paired interval would be (conservative).

    Examples
    --------
    >>> [round(v, 4) for v in newcombe_interval(56, 70, 48, 80)]  # [2]_, Table II, (a)
    [0.0524, 0.3339]
    """
    if n1 < 1 or n2 < 1:
        raise ValueError(f"`n1` and `n2` must be at least 1, got {n1!r} and {n2!r}")
    (l1, l2), (u1, u2) = wilson_interval([k1, k2], [n1, n2], confidence=confidence)
    p1, p2 = k1 / n1, k2 / n2
    d = p1 - p2
    lower = d - math.sqrt((p1 - l1) ** 2 + (u2 - p2) ** 2)
    upper = d + math.sqrt((u1 - p1) ** 2 + (p2 - l2) ** 2)
    return float(lower), float(upper)


def verdict(claim, test, *, statistic, p_value, ci, n, outcome) -> dict:
    """Return one verdict row (:data:`VERDICT_COLUMNS`).

    Parameters
    ----------
    claim, test : str
        The paper's claim and the test that settles it.
    statistic : float
        The test's statistic.
    p_value : float
        Its p-value (NaN when the test is a confidence interval).
    ci : (float, float)
        A confidence interval (NaNs when the test has none).
    n : int
        Runs (or pairs) the test used.
    outcome : {"supported", "not supported", "contradicted"}
        The verdict.

    Returns
    -------
    dict
        The row.

    Raises
    ------
    ValueError
        If ``outcome`` is not one of the three verdicts.

    Examples
    --------
    >>> verdict("c", "t", statistic=1.0, p_value=0.5, ci=(0, 1), n=3, outcome="supported")["n"]
    3
    """
    if outcome not in ("supported", "not supported", "contradicted"):
        raise ValueError(f"`outcome` must be a verdict, got {outcome!r}")
    return {"claim": claim, "test": test, "statistic": float(statistic),
            "p_value": float(p_value), "ci_low": float(ci[0]), "ci_high": float(ci[1]),
            "n": int(n), "verdict": outcome}  # fmt: skip


_PAIR_KEYS = ["env", "sensor_noise", "sensor_dropout", "actuator_noise", "fou_scale", "seed"]


def _paired(table, first, second, column):
    """Align two pairs' runs on everything but the pair: returns the two columns."""
    a = table[table["pair"] == first].set_index(_PAIR_KEYS)[column]
    b = table[table["pair"] == second].set_index(_PAIR_KEYS)[column]
    a, b = a.align(b, join="inner")
    if a.empty:
        raise ValueError(f"`table` has no paired runs of {first!r} and {second!r}")
    return a, b


def check_noise_tolerance(table, *, it2="it2/it2", t1="t1-8/t1-8", alpha=0.05) -> dict:
    """Test "IT2 copes better with sensor imprecision than type-1" on paired runs.

    Parameters
    ----------
    table : pandas.DataFrame
        A :func:`run_grid` table with both pairs at ``sensor_noise`` 0 and at least one
        higher level.
    it2, t1 : str
        The pairs compared.
    alpha : float
        Significance level.

    Returns
    -------
    dict
        A verdict row; ``statistic`` is the mean difference of the drops (type-1's minus
        IT2's) in success from no noise to the highest noise, per paired run.

    Raises
    ------
    ValueError
        If the table has no paired runs at no noise and at a higher level.

    Notes
    -----
    Each run index (world, jittered world, seed) gives each controller a drop
    :math:`d = s(0) - s(\\sigma_{max}) \\in \\{-1, 0, 1\\}`; the claim is that type-1's drop
    exceeds IT2's. The sign test of :math:`e = d_{T1} - d_{IT2}` over the runs where it is
    not zero (exact binomial at 1/2, :func:`mcnemar_exact` with ``b`` the positive and ``c``
    the negative differences) reduces to McNemar's test at the highest noise when both
    controllers succeed in the same runs without noise. Supported when the test rejects at
    ``alpha`` with a positive mean, contradicted when it rejects with a negative mean.

    Examples
    --------
    >>> t = pd.DataFrame({"pair": ["it2/it2"] * 4 + ["t1-8/t1-8"] * 4, "env": "open",
    ...     "sensor_noise": [0.0, 0.0, 9.0, 9.0] * 2, "sensor_dropout": 0.0,
    ...     "actuator_noise": 0.0, "fou_scale": 1.0, "seed": [0, 1] * 4,
    ...     "success": [True, True, True, True, True, True, False, True]})
    >>> row = check_noise_tolerance(t)
    >>> row["statistic"], row["n"], row["verdict"]
    (0.5, 2, 'not supported')
    """
    high = table["sensor_noise"].max()
    if not high > 0:
        raise ValueError(f"`table` must hold a sensor noise above 0, got at most {high!r}")
    drops = {}
    for pair in (it2, t1):
        at = {}
        for level in (0.0, high):
            rows = table[(table["pair"] == pair) & (table["sensor_noise"] == level)]
            at[level] = rows.set_index([k for k in _PAIR_KEYS if k != "sensor_noise"])[
                "success"
            ].astype(int)
        a0, ah = at[0.0].align(at[high], join="inner")
        drops[pair] = a0 - ah
    d_it2, d_t1 = drops[it2].align(drops[t1], join="inner")
    if d_it2.empty:
        raise ValueError(f"`table` has no paired runs of {it2!r} and {t1!r}")
    e = (d_t1 - d_it2).to_numpy()
    b, c = int(np.sum(e > 0)), int(np.sum(e < 0))
    p = mcnemar_exact(b, c)
    mean = float(e.mean())
    outcome = "not supported" if p >= alpha else "supported" if mean > 0 else "contradicted"
    return verdict(
        "IT2 copes better with sensor imprecision than type-1 (8 rules)",
        f"sign test (exact McNemar) of the paired drops in success, noise 0 to {high:g} px",
        statistic=mean, p_value=p, ci=(math.nan, math.nan), n=len(e), outcome=outcome,
    )  # fmt: skip


def check_non_inferiority(table, *, it2="it2/it2", t1="t1-27/t1-27", margin=0.05,
                         confidence=0.95) -> dict:  # fmt: skip
    """Test "IT2 with 8 rules matches or beats type-1 with 27 rules" (non-inferiority).

    Parameters
    ----------
    table : pandas.DataFrame
        A :func:`run_grid` table holding both pairs; every run of each counts.
    it2, t1 : str
        The pairs compared.
    margin : float
        The non-inferiority margin on the success rate, in (0, 1).
    confidence : float
        Level of the two-sided interval (0.95: a one-sided 2.5 % test).

    Returns
    -------
    dict
        A verdict row: ``statistic`` is the difference of success rates (IT2 minus type-1),
        ``ci_low`` and ``ci_high`` its :func:`newcombe_interval`.

    Raises
    ------
    ValueError
        If ``margin`` is outside (0, 1) or a pair has no runs.

    Notes
    -----
    Supported when the interval's lower end is above ``-margin`` (IT2 is at most ``margin``
    worse), contradicted when its upper end is below ``-margin`` (IT2 is worse by more than
    the margin), not supported otherwise.

    Examples
    --------
    >>> t = pd.DataFrame({"pair": ["it2/it2"] * 100 + ["t1-27/t1-27"] * 100,
    ...                   "success": [True] * 200})
    >>> check_non_inferiority(t)["verdict"]
    'supported'
    """
    if not 0 < margin < 1:
        raise ValueError(f"`margin` must be in (0, 1), got {margin!r}")
    s1 = table.loc[table["pair"] == it2, "success"]
    s2 = table.loc[table["pair"] == t1, "success"]
    if s1.empty or s2.empty:
        raise ValueError(f"`table` must hold runs of {it2!r} and {t1!r}")
    lo, hi = newcombe_interval(int(s1.sum()), len(s1), int(s2.sum()), len(s2),
                               confidence=confidence)  # fmt: skip
    outcome = "supported" if lo > -margin else "contradicted" if hi < -margin else "not supported"
    return verdict(
        "IT2 with 8 rules matches or beats type-1 with 27 rules",
        f"non-inferiority, margin {margin:g}: Newcombe {confidence:.0%} CI of the rate difference",
        statistic=s1.mean() - s2.mean(), p_value=math.nan, ci=(lo, hi),
        n=len(s1) + len(s2), outcome=outcome,
    )  # fmt: skip


def check_smoother(table, *, it2="it2/it2", pid="pid/pid", column="omega_rate_rms_rad_s2",
                  alpha=0.05) -> dict:  # fmt: skip
    """Test "IT2 is smoother than PID" on paired runs (Wilcoxon signed-rank).

    Parameters
    ----------
    table : pandas.DataFrame
        A :func:`run_grid` table holding both pairs.
    it2, pid : str
        The pairs compared.
    column : str
        The roughness of each run (lower is smoother): the RMS of the turn rate's rate of
        change by default.
    alpha : float
        Significance level.

    Returns
    -------
    dict
        A verdict row: ``statistic`` is the median paired difference (IT2 minus PID),
        ``p_value`` the two-sided signed-rank test's.

    Raises
    ------
    ValueError
        If the pairs have no paired runs with finite values.

    Notes
    -----
    :func:`scipy.stats.wilcoxon` of the paired differences. Supported when it rejects at
    ``alpha`` with a negative median (IT2 smoother), contradicted when it rejects with a
    positive one.

    Examples
    --------
    >>> t = pd.DataFrame({"pair": ["it2/it2"] * 8 + ["pid/pid"] * 8, "env": "open",
    ...     "sensor_noise": 0.0, "sensor_dropout": 0.0, "actuator_noise": 0.0,
    ...     "fou_scale": 1.0, "seed": list(range(8)) * 2,
    ...     "omega_rate_rms_rad_s2": [1.0] * 8 + [2.0 + i for i in range(8)]})
    >>> row = check_smoother(t)
    >>> row["statistic"], round(row["p_value"], 4), row["verdict"]
    (-4.5, 0.0078, 'supported')
    """
    a, b = _paired(table, it2, pid, column)
    keep = np.isfinite(a.to_numpy()) & np.isfinite(b.to_numpy())
    if not keep.any():
        raise ValueError(f"`table` has no finite paired values of {column!r}")
    d = a.to_numpy()[keep] - b.to_numpy()[keep]
    p = float(stats.wilcoxon(d).pvalue) if np.any(d != 0) else 1.0
    median = float(np.median(d))
    outcome = "not supported" if p >= alpha else "supported" if median < 0 else "contradicted"
    return verdict("IT2 is smoother than PID",
                   f"Wilcoxon signed-rank of paired {column}", statistic=median, p_value=p,
                   ci=(math.nan, math.nan), n=int(keep.sum()), outcome=outcome)  # fmt: skip


def check_completes_after_failure(table, *, pair, majority=0.5, confidence=0.95) -> dict:
    """Test "the follower completes the task after the leader fails" for one pair.

    Parameters
    ----------
    table : pandas.DataFrame
        A :func:`run_grid` table run with ``leader_fails_at``.
    pair : str
        The pair, ``"leader/follower"``.
    majority : float
        The share of runs the claim needs, in (0, 1).
    confidence : float
        Level of the Wilson interval.

    Returns
    -------
    dict
        A verdict row: ``statistic`` is the success rate over the runs whose leader failed,
        ``ci_low`` and ``ci_high`` its Wilson interval.

    Raises
    ------
    ValueError
        If no run of ``pair`` had its leader fail.

    Notes
    -----
    Supported when the interval lies above ``majority`` (the follower completes the task in
    most runs), contradicted when it lies below, not supported otherwise.

    Examples
    --------
    >>> t = pd.DataFrame({"pair": "it2/it2", "leader_failed": [True] * 20,
    ...                   "success": [True] * 19 + [False]})
    >>> row = check_completes_after_failure(t, pair="it2/it2")
    >>> row["statistic"], round(row["ci_low"], 3), row["verdict"]
    (0.95, 0.764, 'supported')
    """
    rows = table[(table["pair"] == pair) & table["leader_failed"].astype(bool)]
    if rows.empty:
        raise ValueError(f"`table` has no run of {pair!r} whose leader failed")
    k, n = int(rows["success"].sum()), len(rows)
    lo, hi = (float(v) for v in wilson_interval(k, n, confidence=confidence))
    outcome = (
        "supported" if lo > majority else "contradicted" if hi < majority else "not supported"
    )
    return verdict(f"the follower completes the task after the leader fails ({pair})",
                   f"Wilson {confidence:.0%} CI of the success rate against {majority:g}",
                   statistic=k / n, p_value=math.nan, ci=(lo, hi), n=n,
                   outcome=outcome)  # fmt: skip


#: The per-run measures :func:`cell_table` averages, besides the success rate.
CELL_MEASURES = ("time_to_target_s", "collisions", "min_clearance_px", "formation_rmse_px",
                 "omega_rate_rms_rad_s2")  # fmt: skip


def cell_table(table, *, by, confidence=0.95) -> pd.DataFrame:
    """Summarise each cell of a grid: n, success rate with its Wilson interval, mean measures.

    Parameters
    ----------
    table : pandas.DataFrame
        A :func:`run_grid` table.
    by : list of str
        The columns that name a cell.
    confidence : float
        Level of the Wilson interval.

    Returns
    -------
    pandas.DataFrame
        One row per cell, in order of appearance: the ``by`` columns, ``n``, ``successes``,
        ``rate``, ``lower``, ``upper`` (:func:`formation.metrics.success_rate`) and the mean
        of each of :data:`CELL_MEASURES` (``time_to_target_s`` over the successful runs,
        NaN when there is none; the others over every run with a finite value).

    Raises
    ------
    ValueError
        If a column is missing.

    Examples
    --------
    >>> t = pd.DataFrame({"pair": ["a", "a"], "success": [True, False],
    ...     "time_to_target_s": [10.0, np.nan], "collisions": [0, 1],
    ...     "min_clearance_px": [5.0, 0.0], "formation_rmse_px": [1.0, 3.0],
    ...     "omega_rate_rms_rad_s2": [0.5, 0.7]})
    >>> cell_table(t, by=["pair"])[["n", "rate", "time_to_target_s", "collisions"]].values.tolist()
    [[2.0, 0.5, 10.0, 0.5]]
    """
    missing = [c for c in [*by, "success", *CELL_MEASURES] if c not in table.columns]
    if missing:
        raise ValueError(f"`table` has no columns {missing}")
    rates = success_rate(table, by=list(by), confidence=confidence)
    measures = table[[*by, *CELL_MEASURES]].copy()
    measures.loc[~table["success"].astype(bool), "time_to_target_s"] = np.nan
    means = measures.groupby(list(by), sort=False).mean().reset_index()
    return rates.merge(means, on=list(by), how="left")
