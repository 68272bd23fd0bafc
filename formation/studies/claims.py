"""The paper's four claims tested on the world benchmark, with the world as the unit.

The claims (chapter 8 tests them in the hand-drawn worlds) are read from the paper's text:

- **(a)** "IT2FLC has advantages in ... sensor imprecision" (abstract), against type-1 with
  the same 8 rules: IT2's clean arrival changes less than type-1's when sensor noise is added;
- **(b)** IT2 with 8 rules performs at least as well as type-1 with 27 rules (section 4);
- **(c)** IT2 moves more smoothly than PID ("the trajectory becomes smoother", Figs 9-13);
- **(d)** "when a leader robot crashes or stops ... the follower robot still continue move to
  the target without a collision" (abstract), better with IT2 than with type-1 (Figs 14-15).

The design was fixed before the benchmark's runs were made (``data/benchmark/benchmark.toml``)
and is written here and in the benchmark chapter:

- *Success* is ``arrived_clean``: the current leader reached the target and no robot ever
  collided (the paper's "reach the target without a crash"). ``arrived`` (collisions allowed)
  is reported beside it, and is not a verdict's outcome.
- *Unit*: the world. A benchmark run is one run per world and condition, with the world's
  seed as the run's seed, so every comparison is paired world by world.
- *Tests* (:func:`formation.stats.paired_world_test`, the exact sign test over worlds;
  McNemar's on success indicators), two-sided, so a verdict can go either way: (a) per level
  and noise level, each world's change of success from no noise (IT2's minus type-1's);
  (c) per level, each world's RMS rate of change of the turn rate (``omega_rate_rms_rad_s2``,
  IT2 against PID); (d') per level, IT2 against each type-1 on the worlds where both leaders
  failed. All the tests of a call are one family: Holm's adjustment (:func:`formation.stats.holm`)
  at ``alpha``.
- *Intervals* (:func:`formation.stats.cluster_bootstrap` over worlds, percentile): (b) per
  level, the mean paired difference of success, IT2 minus type-1 27, non-inferior when the
  interval lies above ``-margin``; (d) per level and pair, the success rate over the worlds
  whose leader failed, against one half. All the intervals of a call are one family: each is
  at the Bonferroni level ``1 - alpha / k`` for ``k`` intervals.
- *Verdict*: "supported" when the adjusted test rejects in the claim's direction (or the
  interval clears the threshold on the claim's side), "contradicted" when it rejects the other
  way (or the interval clears the threshold on the other side), "not supported" otherwise.
"""

import math

import numpy as np
import pandas as pd

from formation._validation import short_repr
from formation.stats import cluster_bootstrap, holm, paired_world_test
from formation.world import LEVELS

__all__ = [
    "CLAIM_TEXTS",
    "LEVEL_FEATURES",
    "MARGIN",
    "SUCCESS",
    "VERDICT_COLUMNS",
    "benchmark_verdicts",
    "nearest_level",
    "noise_change",
]

#: The outcome every verdict counts as success: arrival with no collision at all.
SUCCESS = "arrived_clean"
#: The non-inferiority margin of claim (b), on the success rate.
MARGIN = 0.05
#: Each claim as tested here.
CLAIM_TEXTS = {
    "a": "IT2 copes better with sensor noise than type-1 (8 rules)",
    "b": "IT2 with 8 rules is not worse than type-1 with 27 rules",
    "c": "IT2 is smoother than PID",
    "d": "the follower completes the task after the leader fails",
    "d'": "after the leader fails, IT2 completes the task more often than type-1",
}
#: The columns of :func:`benchmark_verdicts`.
VERDICT_COLUMNS = (
    "claim", "level", "condition", "unit", "n_worlds", "statistic", "ci_low", "ci_high",
    "confidence", "p", "p_holm", "verdict", "test",
)  # fmt: skip

_TESTS = {
    "a": "exact sign test over worlds of the change of success from 0 px (IT2's minus "
         "type-1 8's), two-sided, Holm",
    "b": "world bootstrap interval (percentile, Bonferroni level) of the mean paired "
         "difference of success (IT2 minus type-1 27) against -{margin}",
    "c": "exact sign test over worlds of omega_rate_rms_rad_s2 (IT2 against PID), two-sided, "
         "Holm",
    "d": "world bootstrap interval (percentile, Bonferroni level) of the success rate over "
         "the worlds whose leader failed, against 0.5",
    "d'": "exact McNemar (sign) test over the worlds where both leaders failed, two-sided, "
          "Holm",
}  # fmt: skip


#: The columns of :func:`nearest_level`'s table.
LEVEL_FEATURES = ("env", "obstacles", "walls", "area_px", "level", "level_obstacles")


def nearest_level(worlds) -> pd.DataFrame:
    """Say which benchmark level each world resembles, by its obstacles and its size.

    The rule: among the rectangular levels (a world without a closed round wall; every
    world of ``data/environments`` is one), the level whose ``n_obstacles`` is nearest to
    the world's count of obstacles (circles, polygons and wall polylines), the harder on a
    tie.

    Parameters
    ----------
    worlds : sequence of World
        The worlds (hand-drawn or generated).

    Returns
    -------
    pandas.DataFrame
        One row per world with :data:`LEVEL_FEATURES`: ``env`` (the world's name),
        ``obstacles``, ``walls`` (wall polylines, counted among the obstacles), ``area_px``
        (``"W x H"``), ``level`` and ``level_obstacles`` (that level's ``n_obstacles``).

    Examples
    --------
    >>> from formation.world import load_world
    >>> nearest_level([load_world("four-obstacles")])[["obstacles", "level"]].values.tolist()
    [[4, 'easy']]
    """
    rectangles = [(name, k["n_obstacles"]) for name, k in LEVELS.items()
                  if k["shape"] == "rectangle"]  # fmt: skip
    rows = []
    for world in worlds:
        n = len(world.circles) + len(world.polygons) + len(world.walls)
        level, count = min(reversed(rectangles), key=lambda lk: abs(lk[1] - n))
        rows.append({"env": world.name, "obstacles": n, "walls": len(world.walls),
                     "area_px": f"{world.width:g} x {world.height:g}", "level": level,
                     "level_obstacles": count})  # fmt: skip
    return pd.DataFrame(rows, columns=list(LEVEL_FEATURES))


def _label(pair) -> str:
    return "/".join(pair)


def _values(results, pair, level, sigma, column, *, name="results",
            empty=False) -> pd.Series:  # fmt: skip
    """Each world's ``column`` for one pair, level and noise level, indexed by world seed
    (no world at all is an error unless ``empty``)."""
    rows = results[(results["leader"] == pair[0]) & (results["follower"] == pair[1])
                   & (results["level"] == level)
                   & (results["sensor_noise"] == sigma)]  # fmt: skip
    if rows.empty and not empty:
        raise ValueError(f"`{name}` has no run of {_label(pair)} at level {level!r}, "
                         f"sensor_noise {sigma!r}")  # fmt: skip
    if rows["world_seed"].duplicated().any():
        raise ValueError(f"`{name}` has more than one run per world for {_label(pair)} at "
                         f"level {level!r}, sensor_noise {sigma!r} (one run per world: a "
                         "run_benchmark table)")  # fmt: skip
    return rows.set_index("world_seed")[column].astype(float).sort_index()


def _check_table(name, table, columns):
    if not isinstance(table, pd.DataFrame):
        raise ValueError(f"`{name}` must be a DataFrame (run_benchmark's), got "
                         f"{type(table).__name__}")  # fmt: skip
    missing = [c for c in ("level", "leader", "follower", "sensor_noise", "world_seed",
                           *columns) if c not in table.columns]  # fmt: skip
    if missing:
        raise ValueError(f"`{name}` must have the columns {missing} (run_benchmark's table)")
    if table.empty:
        raise ValueError(f"`{name}` must hold at least one run")


def noise_change(results, pair, level, sigma, *, reference=0.0, outcome=SUCCESS) -> pd.Series:
    """Each world's change of an outcome when sensor noise is added.

    Parameters
    ----------
    results : pandas.DataFrame
        A :func:`formation.studies.benchmark.run_benchmark` table (one run per world).
    pair : (str, str)
        The ``(leader, follower)`` pair.
    level : str
        The benchmark level.
    sigma, reference : float
        The noise levels compared, px: the change is ``outcome(sigma) - outcome(reference)``.
    outcome : str
        The column (success by default, :data:`SUCCESS`).

    Returns
    -------
    pandas.Series
        Indexed by world seed (the worlds with a finite value at both levels), in -1, 0 and 1
        for a success indicator.

    Examples
    --------
    >>> t = pd.DataFrame({"level": "easy", "leader": "it2", "follower": "it2",
    ...     "world_seed": [0, 1, 0, 1], "sensor_noise": [0.0, 0.0, 5.0, 5.0],
    ...     "arrived_clean": [True, True, False, True]})
    >>> noise_change(t, ("it2", "it2"), "easy", 5.0).tolist()
    [-1.0, 0.0]
    """
    _check_table("results", results, (outcome,))
    at, base = (_values(results, pair, level, s, outcome) for s in (sigma, reference))
    at, base = at.align(base, join="inner")
    change = at - base
    return change[np.isfinite(change.to_numpy())]


def _sign_row(claim, level, condition, a, b, *, direction, statistic):
    """A test row: the sign test of ``a`` against ``b`` (aligned per world); the claim holds
    in ``direction`` (``"greater"``: ``a`` above ``b``)."""
    a, b = a.align(b, join="inner")
    keep = np.isfinite(a.to_numpy()) & np.isfinite(b.to_numpy())
    x, y = a.to_numpy()[keep], b.to_numpy()[keep]
    if not x.size:
        raise ValueError(f"claim ({claim}) at level {level!r}, {condition}: no world has a value "
                         "for both pairs")  # fmt: skip
    test = paired_world_test(x, y, alternative="two-sided")
    towards = test.n_greater > test.n_less if direction == "greater" else (
        test.n_less > test.n_greater)  # fmt: skip
    return {"claim": claim, "level": level, "condition": condition, "n_worlds": test.n_worlds,
            "statistic": float(statistic(x, y)), "ci_low": math.nan, "ci_high": math.nan,
            "confidence": math.nan, "p": test.p_value, "_towards": towards}  # fmt: skip


def _interval_row(claim, level, condition, values, *, threshold):
    return {"claim": claim, "level": level, "condition": condition,
            "n_worlds": int(values.size), "_values": values, "_threshold": threshold,
            "p": math.nan}  # fmt: skip


def benchmark_verdicts(runs, fail, *, alpha=0.05, margin=MARGIN, n_resamples=20_000,
                       seed=0) -> pd.DataFrame:  # fmt: skip
    """Test the paper's four claims on the world benchmark (see the module for the design).

    Parameters
    ----------
    runs : pandas.DataFrame
        :func:`formation.studies.benchmark.run_benchmark` tables with no leader failure:
        ``it2/it2`` and ``t1-8/t1-8`` at ``sensor_noise`` 0 and at least one other level
        (claim a), ``t1-27/t1-27`` (b) and ``pid/pid`` (c) at 0 px, on the same worlds.
    fail : pandas.DataFrame
        A run_benchmark table whose leaders fail (``leader_fails_at``), with
        ``leader_failed``: ``it2/it2`` and any type-1 pairs, at 0 px (claim d).
    alpha : float
        Family-wise error rate of the tests (Holm) and of the intervals (Bonferroni).
    margin : float
        Claim (b)'s non-inferiority margin on the success rate.
    n_resamples : int
        Bootstrap resamples of each interval.
    seed : int
        The bootstrap's seed (every interval draws from it).

    Returns
    -------
    pandas.DataFrame
        One row per verdict with :data:`VERDICT_COLUMNS`: the claim (``"a"``, ``"b"``,
        ``"c"``, ``"d"``, ``"d'"``, texts in :data:`CLAIM_TEXTS`), the level, the condition
        (noise level or pair), ``unit`` ("world"), ``n_worlds``, ``statistic`` ((a) mean
        change of success, IT2's minus type-1's; (b) mean difference of success; (c) median
        difference of ``omega_rate_rms_rad_s2``, rad/s², IT2 minus PID; (d) success rate;
        (d') mean difference of success, IT2 minus type-1), ``ci_low`` and ``ci_high`` with
        their ``confidence`` (intervals), ``p`` and ``p_holm`` (tests), the ``verdict`` and
        the ``test`` in words. Levels in order of appearance in ``runs``.

    Raises
    ------
    ValueError
        If a table misses a column, a pair or a level, holds two runs of one world and
        condition, or an option is out of range.
    """
    if not (isinstance(alpha, float | int) and 0 < alpha < 1):
        raise ValueError(f"`alpha` must be in (0, 1), got {short_repr(alpha)}")
    if not (isinstance(margin, float | int) and 0 <= margin < 1):
        raise ValueError(f"`margin` must be in [0, 1), got {short_repr(margin)}")
    _check_table("runs", runs, (SUCCESS, "omega_rate_rms_rad_s2"))
    _check_table("fail", fail, (SUCCESS, "leader_failed"))
    it2, t1, t27, pid = ("it2", "it2"), ("t1-8", "t1-8"), ("t1-27", "t1-27"), ("pid", "pid")
    levels = list(dict.fromkeys(runs["level"]))
    is_it2 = (runs["leader"] == "it2") & (runs["follower"] == "it2")
    sigmas = sorted(s for s in runs.loc[is_it2, "sensor_noise"].unique() if s != 0.0)
    if not sigmas:
        raise ValueError("`runs` must hold it2/it2 at a sensor_noise other than 0 (claim a)")
    fail_pairs = list(dict.fromkeys(zip(fail["leader"], fail["follower"], strict=True)))
    if it2 not in fail_pairs:
        raise ValueError("`fail` must hold it2/it2 runs (claim d)")
    rows = []

    def diff_mean(x, y):
        return np.mean(x - y)

    def diff_median(x, y):
        return np.median(x - y)

    for level in levels:
        for sigma in sigmas:
            change = [noise_change(runs, p, level, sigma) for p in (it2, t1)]
            rows.append(_sign_row("a", level, f"{sigma:g} px", *change, direction="greater",
                                  statistic=diff_mean))  # fmt: skip
    for level in levels:
        a = _values(runs, it2, level, 0.0, SUCCESS)
        b = _values(runs, t27, level, 0.0, SUCCESS)
        a, b = a.align(b, join="inner")
        rows.append(_interval_row("b", level, "0 px", (a - b).to_numpy(), threshold=-margin))
    for level in levels:
        rows.append(_sign_row("c", level, "0 px",
                              _values(runs, it2, level, 0.0, "omega_rate_rms_rad_s2"),
                              _values(runs, pid, level, 0.0, "omega_rate_rms_rad_s2"),
                              direction="less", statistic=diff_median))  # fmt: skip
    failed = fail[fail["leader_failed"].astype(bool)]
    for pair in fail_pairs:
        for level in levels:
            ok = _values(failed, pair, level, 0.0, SUCCESS, name="fail", empty=True).to_numpy()
            rows.append(_interval_row("d", level, _label(pair), ok, threshold=0.5))
    for pair in fail_pairs:
        if pair == it2:
            continue
        for level in levels:
            rows.append(_sign_row("d'", level, f"it2/it2 vs {_label(pair)}",
                                  _values(failed, it2, level, 0.0, SUCCESS),
                                  _values(failed, pair, level, 0.0, SUCCESS),
                                  direction="greater", statistic=diff_mean))  # fmt: skip
    n_intervals = sum("_values" in r for r in rows)
    confidence = 1.0 - alpha / n_intervals
    tests = [r for r in rows if "_values" not in r]
    for r, adjusted in zip(tests, holm(np.array([r["p"] for r in tests])), strict=True):
        r["p_holm"] = float(adjusted)
        if adjusted > alpha:
            r["verdict"] = "not supported"
        else:
            r["verdict"] = "supported" if r.pop("_towards") else "contradicted"
        r.pop("_towards", None)
    for r in rows:
        if "_values" not in r:
            continue
        values, threshold = r.pop("_values"), r.pop("_threshold")
        r["p_holm"] = math.nan
        r["confidence"] = confidence
        if not values.size:  # no world whose leader failed
            r.update(statistic=math.nan, ci_low=math.nan, ci_high=math.nan,
                     verdict="not supported")  # fmt: skip
            continue
        boot = cluster_bootstrap(values, np.arange(values.size), n_resamples=n_resamples,
                                 confidence=confidence, seed=seed)  # fmt: skip
        r.update(statistic=boot.estimate, ci_low=boot.lower, ci_high=boot.upper)
        r["verdict"] = ("supported" if boot.lower > threshold else
                        "contradicted" if boot.upper < threshold else "not supported")  # fmt: skip
    for r in rows:
        r["unit"] = "world"
        r["test"] = _TESTS[r["claim"]].format(margin=f"{margin:g}")
    return pd.DataFrame(rows, columns=list(VERDICT_COLUMNS))
