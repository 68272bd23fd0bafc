"""The world benchmark: controllers on many generated worlds, with the world as the unit.

A benchmark level is a population of worlds (:data:`formation.world.procedural.LEVELS`,
drawn by :func:`formation.world.procedural.procedural`), and a claim about a controller
on a level is a claim about that population: the worlds, not the runs, are the independent
pieces of evidence. This module fixes which worlds may be looked at when, runs controller
pairs on them, and summarises and compares the runs world by world:

- :data:`SPLITS`, :func:`split_seeds` and :func:`benchmark_worlds`: the *design* worlds
  (seeds from :data:`DESIGN_SEED_START`), which anyone tuning a controller may look at, run
  and plot, and the *test* worlds (seeds from :data:`TEST_SEED_START`), kept for verdicts
  only. A split holds at most :data:`MAX_SPLIT_WORLDS` worlds, so the two seed ranges are
  disjoint by construction, whatever the level;
- :func:`run_benchmark`: one run per world, controller pair and noise level, in a tidy table
  (:data:`BENCHMARK_COLUMNS`);
- :func:`benchmark_table`: per level, pair and noise level, the rates of arrival with
  world-level bootstrap intervals (:func:`formation.stats.cluster_bootstrap`), the median
  time to target and the mean collisions and turn-rate measures;
- :func:`compare_pairs`: two pairs on the same worlds, level by level, by the exact sign
  (McNemar) test over worlds (:func:`formation.stats.paired_world_test`), with Holm's
  adjustment across the levels (:func:`formation.stats.holm`).

The protocol: tune on ``split="design"``; then run the test split once and report
:func:`benchmark_table` and :func:`compare_pairs` on it.
"""

import hashlib
import math

import numpy as np
import pandas as pd

from formation._validation import short_repr
from formation.controllers import FOLLOWER_KINDS, LEADER_KINDS
from formation.sim import SimConfig
from formation.sim.config import check_batch
from formation.stats import cluster_bootstrap, holm, paired_world_test
from formation.studies._execution import run_tasks
from formation.studies.scenario import SUMMARY_COLUMNS, Scenario
from formation.studies.sweep import Cell, simulate_cells
from formation.world import LEVELS, SPEC_PREFIX, disc_path_exists, world_to_toml
from formation.world.procedural import procedural

__all__ = [
    "BENCHMARK_COLUMNS",
    "CENSUS_COLUMNS",
    "CENSUS_RESOLUTION_PX",
    "COMPARISON_COLUMNS",
    "DESIGN_SEED_START",
    "GROUP_COLUMNS",
    "MAX_SPLIT_WORLDS",
    "SPLITS",
    "TABLE_COLUMNS",
    "TEST_SEED_START",
    "benchmark_table",
    "benchmark_worlds",
    "compare_pairs",
    "run_benchmark",
    "split_seeds",
    "world_census",
]

#: The two splits of every level's worlds: ``"design"`` (look, tune, plot) and ``"test"``
#: (verdicts only).
SPLITS = ("design", "test")
#: The first world seed of the design split: its worlds are seeds ``0, 1, 2, ...``.
DESIGN_SEED_START = 0
#: The first world seed of the test split: its worlds are seeds ``1_000_000, 1_000_001, ...``.
TEST_SEED_START = 1_000_000
#: The most worlds a split holds (``TEST_SEED_START - DESIGN_SEED_START``): the design seeds
#: stay below the test seeds, so no world is in both splits.
MAX_SPLIT_WORLDS = TEST_SEED_START - DESIGN_SEED_START

_SPLIT_START = {"design": DESIGN_SEED_START, "test": TEST_SEED_START}
# run_benchmark cuts a level's worlds into at least this many tasks when it can, so that
# two workers share a level (larger batches pay less of the per-step cost).
_TASKS_PER_LEVEL = 2

#: What names a group of runs in a benchmark table (one row of :func:`benchmark_table`).
GROUP_COLUMNS = ("level", "split", "leader", "follower", "sensor_noise")

#: The columns of :func:`run_benchmark`'s table: :data:`GROUP_COLUMNS` with ``world_seed``
#: (the world is ``procedural(world_seed, level)``, named ``env``), then the run's own
#: summary (:data:`formation.studies.scenario.SUMMARY_COLUMNS` but ``run``; ``seed`` is the
#: run's seed, equal to ``world_seed``).
BENCHMARK_COLUMNS = (
    "level", "split", "world_seed", "leader", "follower", "sensor_noise", "seed", "env",
    *(c for c in SUMMARY_COLUMNS if c not in ("run", "seed", "env", "leader", "follower")),
)  # fmt: skip

#: The columns of :func:`world_census`.
CENSUS_COLUMNS = ("level", "split", "world_seed", "env", "digest", "n_circles", "n_polygons",
                  "n_wall_segments", "solvable_grid")  # fmt: skip

#: Resolution of :func:`world_census`'s independent check, px (a cell side of the grid).
CENSUS_RESOLUTION_PX = 0.5

#: The columns of :func:`benchmark_table`.
TABLE_COLUMNS = (
    *GROUP_COLUMNS, "n_worlds", "n_runs",
    "clean_arrival_rate", "clean_arrival_lower", "clean_arrival_upper",
    "arrival_rate", "arrival_lower", "arrival_upper",
    "n_arrived", "median_time_to_target_s", "mean_collisions", "mean_max_abs_omega_rpm",
    "mean_omega_total_variation_rpm",
)  # fmt: skip

#: The columns of :func:`compare_pairs`.
COMPARISON_COLUMNS = (
    "level", "split", "sensor_noise", "a", "b", "outcome", "n_worlds", "n_a_greater",
    "n_b_greater", "n_ties", "mean_a", "mean_b", "median_difference", "alternative", "p",
    "p_holm",
)  # fmt: skip


def _whole(value) -> bool:
    return isinstance(value, int | np.integer) and not isinstance(value, bool | np.bool_)


def _check_split(split):
    if not isinstance(split, str) or split not in SPLITS:
        raise ValueError(f"`split` must be one of {', '.join(map(repr, SPLITS))}, got "
                         f"{short_repr(split)}")  # fmt: skip
    return split


def _check_n(name, n):
    if not _whole(n) or not 1 <= n <= MAX_SPLIT_WORLDS:
        raise ValueError(f"`{name}` must be an integer from 1 to {MAX_SPLIT_WORLDS:,} (the "
                         f"worlds of a split), got {short_repr(n)}")  # fmt: skip
    return int(n)


def _check_level(name, level):
    if not isinstance(level, str) or level not in LEVELS:
        raise ValueError(f"`{name}` must be one of {', '.join(map(repr, LEVELS))}, got "
                         f"{short_repr(level)}")  # fmt: skip
    return level


def split_seeds(split, n) -> tuple[int, ...]:
    """The world seeds of the first ``n`` worlds of a split (the same for every level).

    Parameters
    ----------
    split : {"design", "test"}
        ``"design"``: seeds ``DESIGN_SEED_START + i``; ``"test"``: ``TEST_SEED_START + i``,
        for ``i`` from 0 to ``n - 1``.
    n : int
        Worlds, from 1 to :data:`MAX_SPLIT_WORLDS`.

    Returns
    -------
    tuple of int

    Raises
    ------
    ValueError
        One line naming ``split`` or ``n``.

    Examples
    --------
    >>> split_seeds("design", 3), split_seeds("test", 2)
    ((0, 1, 2), (1000000, 1000001))
    """
    start = _SPLIT_START[_check_split(split)]
    return tuple(range(start, start + _check_n("n", n)))


def benchmark_worlds(level, split, n) -> tuple:
    """The first ``n`` worlds of a level's split.

    Parameters
    ----------
    level : str
        A level of :data:`formation.world.procedural.LEVELS`.
    split : {"design", "test"}
        See :data:`SPLITS`.
    n : int
        Worlds, from 1 to :data:`MAX_SPLIT_WORLDS`.

    Returns
    -------
    tuple of World
        ``procedural(seed, level)`` for each seed of :func:`split_seeds`, in order; a
        world's spec (``"procedural:LEVEL:SEED"``, for ``load_world`` or the command line's
        ``--env``) is its ``name``. The same worlds on every CPU
        (:func:`formation.world.procedural.procedural`).

    Raises
    ------
    ValueError
        One line naming ``level``, ``split`` or ``n``.

    Examples
    --------
    >>> [w.name for w in benchmark_worlds("easy", "test", 2)]
    ['procedural:easy:1000000', 'procedural:easy:1000001']
    """
    level = _check_level("level", level)
    return tuple(procedural(seed, level) for seed in split_seeds(split, n))


def _entries(name, values, what, check):
    """``values`` as a tuple of checked entries: a sequence, non-empty, all different."""
    try:
        values = tuple(values)
    except TypeError:
        raise ValueError(f"`{name}` must be a sequence of {what}, got "
                         f"{short_repr(values)}") from None  # fmt: skip
    if not values:
        raise ValueError(f"`{name}` must hold at least one of {what}")
    values = tuple(check(v) for v in values)
    again = next((x for i, x in enumerate(values) if x in values[:i]), None)
    if again is not None:
        raise ValueError(f"`{name}` must all differ, got {again!r} twice")
    return values


def _check_pair(name, pair):
    kinds = (LEADER_KINDS, FOLLOWER_KINDS)
    must = "hold (leader, follower) pairs" if name == "pairs" else "be a (leader, follower) pair"
    if (isinstance(pair, str) or not isinstance(pair, tuple | list) or len(pair) != 2
            or any(p not in k for p, k in zip(pair, kinds, strict=True))):  # fmt: skip
        raise ValueError(f"`{name}` must {must} of controller kinds, a leader one of "
                         f"{', '.join(LEADER_KINDS)} and a follower one of "
                         f"{', '.join(FOLLOWER_KINDS)}, got {short_repr(pair)}")  # fmt: skip
    return (str(pair[0]), str(pair[1]))


def _noise_level(value):
    if (not isinstance(value, int | float | np.integer | np.floating)
            or isinstance(value, bool | np.bool_) or not math.isfinite(value)
            or value < 0):  # fmt: skip
        raise ValueError(f"`sensor_noise` must hold finite non-negative numbers (px), got "
                         f"{short_repr(value)}")  # fmt: skip
    return float(value)


def run_benchmark(levels, pairs, *, split="test", n_worlds, sensor_noise=(0.0,), t_max=300.0,
                  config=None, executor=None, batch_runs=1000,
                  progress=False) -> pd.DataFrame:  # fmt: skip
    """Run controller pairs on the worlds of benchmark levels: one run per world.

    For each level, the first ``n_worlds`` worlds of ``split`` (:func:`benchmark_worlds`);
    for each world, each pair and each noise level, one run. The run's seed (which draws
    all its noise, :data:`formation.studies.scenario.COLUMN_DESCRIPTIONS`) is the world
    seed itself, so every pair and every noise level meets the same world with the same
    random numbers: comparisons are paired world by world.

    Parameters
    ----------
    levels : sequence of str
        Levels of :data:`formation.world.procedural.LEVELS` (one name for one level),
        all different.
    pairs : sequence of (str, str)
        ``(leader, follower)`` controller kinds
        (:func:`formation.controllers.make_controllers`), all different.
    split : {"design", "test"}
        Which worlds (:data:`SPLITS`): ``"test"`` (verdicts) by default.
    n_worlds : int
        Worlds per level, from 1 to :data:`MAX_SPLIT_WORLDS`.
    sensor_noise : sequence of float
        Standard deviations of the range readings' noise, px, all different.
    t_max : float
        Time limit of a run, s (300 s, the scenarios' default); a run still going then
        ends as a timeout.
    config : SimConfig, optional
        Every other setting of the simulation (``SimConfig()`` by default); ``t_max`` and
        ``sensor_noise`` replace its own.
    executor : concurrent.futures.Executor, optional
        Where the batches run (:func:`formation.studies.robustness.process_pool`, a Dask
        cluster's executor...); in this process when omitted. The table is the same, bit
        for bit, wherever it ran.
    batch_runs : int
        Most runs in one task of the executor: a task holds consecutive worlds of a level,
        at most ``batch_runs // (pairs x noise levels)`` of them (at least one; fewer when
        that leaves a level fewer than two tasks), and runs every pair
        and noise level on each, a batch per pair (a run's result does not depend on its
        batch, :func:`formation.studies.sweep.simulate_cells`).
    progress : bool
        Show a progress bar on stderr, counting runs.

    Returns
    -------
    pandas.DataFrame
        One row per (level, pair, noise level, world), in that order of nesting (worlds by
        seed), with :data:`BENCHMARK_COLUMNS`: ``level``, ``split``, ``world_seed``,
        ``leader``, ``follower``, ``sensor_noise``, then the run's summary (``seed``, ``env``
        the world's spec, ``arrived``, ``arrived_clean``, ``outcome``,
        ``time_to_target_s``, ``collisions``, ``max_abs_omega_rpm``,
        ``omega_total_variation_rpm``...; units in
        :data:`formation.studies.scenario.COLUMN_DESCRIPTIONS`).

    Raises
    ------
    ValueError
        One line naming the parameter: an unknown level, split or controller kind, empty
        ``levels`` or ``pairs``, ``n_worlds`` or ``batch_runs`` not a positive integer,
        a negative noise level, a repeated entry, or a batch too large for memory.

    Notes
    -----
    The worlds travel as seeds: each batch generates its own (about 0.05 to 0.3 s a world
    on our machine) where it runs, once for all its pairs and noise levels, so generation
    is spread over the executor's workers and no set-up world is pickled.

    Examples
    --------
    >>> t = run_benchmark(["easy"], [("it2", "it2")], n_worlds=2, t_max=2.0)
    >>> t[["world_seed", "seed", "outcome"]].values.tolist()
    [[1000000, 1000000, 'timeout'], [1000001, 1000001, 'timeout']]
    """
    levels = (levels,) if isinstance(levels, str) else levels
    levels = _entries("levels", levels, "level names",
                      lambda v: _check_level("levels", v))  # fmt: skip
    pairs = _entries("pairs", pairs, "(leader, follower) pairs",
                     lambda v: _check_pair("pairs", v))  # fmt: skip
    split = _check_split(split)
    n_worlds = _check_n("n_worlds", n_worlds)
    noises = _entries("sensor_noise", np.atleast_1d(sensor_noise).tolist(),
                      "noise levels (px)", _noise_level)  # fmt: skip
    config = SimConfig() if config is None else config
    if not isinstance(config, SimConfig):
        raise TypeError(f"`config` must be a SimConfig, got {type(config).__name__}")
    if not (_whole(batch_runs) and batch_runs >= 1):
        raise ValueError(f"`batch_runs` must be a positive integer, got {short_repr(batch_runs)}")
    probe = Scenario.from_config(f"{SPEC_PREFIX}{levels[0]}:0", leader=pairs[0][0],
                                 follower=pairs[0][1], config=config, t_max=t_max)  # fmt: skip
    n_conditions = len(pairs) * len(noises)
    per_task = max(1, min(batch_runs // n_conditions, -(-n_worlds // _TASKS_PER_LEVEL)))
    try:
        check_batch(min(per_task, n_worlds) * n_conditions, 2, probe.sim_config().n_steps_max,
                    record=False)  # fmt: skip
    except ValueError as err:
        said = str(err).removeprefix("`seeds`").split("; run fewer")[0]
        raise ValueError(f"`batch_runs`{said}; give a smaller batch_runs") from None
    seeds = split_seeds(split, n_worlds)
    conditions = [(leader, follower, sigma) for leader, follower in pairs for sigma in noises]
    tasks = []
    for level in levels:
        scenarios = tuple(Scenario.from_config(f"{SPEC_PREFIX}{level}:{seeds[0]}",
                                               leader=leader, follower=follower,
                                               config=config, sensor_noise=sigma,
                                               t_max=t_max)
                          for leader, follower, sigma in conditions)  # fmt: skip
        tasks += [(level, seeds[at:at + per_task], scenarios)
                  for at in range(0, n_worlds, per_task)]  # fmt: skip
    sizes = [len(part) * len(conditions) for _, part, _ in tasks]
    results = run_tasks(_run_worlds, tasks, executor=executor, sizes=sizes, cost=sizes,
                        progress=progress, desc="run_benchmark")  # fmt: skip
    tables = []
    for level in levels:
        for c, (leader, follower, sigma) in enumerate(conditions):
            for (task_level, part, _), result in zip(tasks, results, strict=True):
                if task_level != level:
                    continue
                front = {"level": level, "split": split,
                         "world_seed": np.array(part, dtype=np.int64), "leader": leader,
                         "follower": follower, "sensor_noise": sigma}  # fmt: skip
                table = result[c].drop(columns=["run", "leader", "follower"])
                for i, (name, value) in enumerate(front.items()):
                    table.insert(i, name, value)
                tables.append(table)
    out = pd.concat(tables, ignore_index=True)
    return out[list(BENCHMARK_COLUMNS)]


def _run_worlds(task) -> list[pd.DataFrame]:
    """One task of :func:`run_benchmark`, in a worker: generate its worlds, then run every
    condition on them, one batch per pair (the worlds travel as seeds, and each is generated
    and set up once for all the conditions)."""
    level, seeds, scenarios = task
    worlds = tuple(procedural(seed, level) for seed in seeds)
    out, batch = [], []
    for scenario in scenarios:  # a pair's noise levels are consecutive: one batch per pair
        if batch and (batch[0].leader, batch[0].follower) != (scenario.leader,
                                                               scenario.follower):  # fmt: skip
            out += simulate_cells([Cell(sc, seeds, worlds=worlds) for sc in batch])
            batch = []
        batch.append(scenario)
    return out + simulate_cells([Cell(sc, seeds, worlds=worlds) for sc in batch])


def world_census(levels, *, split="test", n_worlds, executor=None,
                 progress=False) -> pd.DataFrame:  # fmt: skip
    """List a benchmark's worlds: what each holds, its digest, and an independent check.

    Parameters
    ----------
    levels : sequence of str
        Levels of :data:`formation.world.procedural.LEVELS` (one name for one level).
    split : {"design", "test"}
        Which worlds (:data:`SPLITS`).
    n_worlds : int
        Worlds per level, from 1 to :data:`MAX_SPLIT_WORLDS`.
    executor : concurrent.futures.Executor, optional
        Where the worlds are generated and checked; in this process when omitted.
    progress : bool
        Show a progress bar on stderr, counting worlds.

    Returns
    -------
    pandas.DataFrame
        One row per world (levels in order, worlds by seed) with :data:`CENSUS_COLUMNS`:
        ``env`` (the world's spec), ``digest`` (the SHA-256 of the world written as TOML,
        :func:`formation.world.world_to_toml`: the same on every machine when the world is),
        ``n_circles``, ``n_polygons`` (the rectangles), ``n_wall_segments`` (the segments
        of the walls: a circular or oval arena's ring of 64, and the traps' sides; the
        edge of the area is not a wall) and
        ``solvable_grid``: :func:`formation.world.disc_path_exists` with the level's margin
        at :data:`CENSUS_RESOLUTION_PX`, an occupancy-grid search independent of the
        generator's own lattice check.

    Raises
    ------
    ValueError
        One line naming ``levels``, ``split`` or ``n_worlds``.

    Examples
    --------
    >>> t = world_census(["easy"], n_worlds=2)
    >>> t[["env", "solvable_grid"]].values.tolist()
    [['procedural:easy:1000000', True], ['procedural:easy:1000001', True]]
    """
    levels = (levels,) if isinstance(levels, str) else levels
    levels = _entries("levels", levels, "level names",
                      lambda v: _check_level("levels", v))  # fmt: skip
    split = _check_split(split)
    seeds = split_seeds(split, _check_n("n_worlds", n_worlds))
    per_task = max(1, min(50, -(-len(seeds) // _TASKS_PER_LEVEL)))
    tasks = [(level, seeds[at:at + per_task]) for level in levels
             for at in range(0, len(seeds), per_task)]  # fmt: skip
    results = run_tasks(_census, tasks, executor=executor, sizes=[len(t[1]) for t in tasks],
                        progress=progress, desc="world_census")  # fmt: skip
    out = pd.DataFrame([row for rows in results for row in rows])
    out.insert(1, "split", split)
    return out[list(CENSUS_COLUMNS)]


def _census(task) -> list[dict]:
    """One task of :func:`world_census`: its worlds' rows."""
    level, seeds = task
    margin = LEVELS[level]["margin"]
    rows = []
    for seed in seeds:
        world = procedural(seed, level)
        text = world_to_toml(world)
        solvable = disc_path_exists(world, margin=margin, resolution=CENSUS_RESOLUTION_PX)
        rows.append({"level": level, "world_seed": seed, "env": world.name,
                     "digest": hashlib.sha256(text.encode()).hexdigest(),
                     "n_circles": len(world.circles), "n_polygons": len(world.polygons),
                     "n_wall_segments": sum(len(w) - 1 for w in world.walls),
                     "solvable_grid": solvable})  # fmt: skip
    return rows


def _check_results(results, extra=()):
    if not isinstance(results, pd.DataFrame):
        raise ValueError(f"`results` must be a DataFrame (run_benchmark's), got "
                         f"{type(results).__name__}")  # fmt: skip
    missing = [c for c in (*GROUP_COLUMNS, "world_seed", *extra) if c not in results.columns]
    if missing:
        raise ValueError(f"`results` must have the columns {missing} (run_benchmark's table)")
    if results.empty:
        raise ValueError("`results` must hold at least one run")


def _world_means(group, column):
    """Each world's mean of ``column`` (NaN left out), by world seed: the world is the unit."""
    return group.groupby("world_seed", sort=True)[column].mean()


def benchmark_table(results, *, confidence=0.95, n_resamples=10_000, seed=0) -> pd.DataFrame:
    """Summarise a benchmark per level, pair and noise level, with the world as the unit.

    Parameters
    ----------
    results : pandas.DataFrame
        A :func:`run_benchmark` table (one run per world), or any table with its
        :data:`GROUP_COLUMNS`, ``world_seed`` and the summary columns used here (several
        runs per world allowed).
    confidence : float
        Level of the intervals, in (0, 1).
    n_resamples : int
        Bootstrap resamples of each interval.
    seed : int
        Seed of the bootstrap; every interval of the table draws from it (the same worlds
        resampled for both rates of a row), so the same table and seed give the same bits.

    Returns
    -------
    pandas.DataFrame
        One row per group of :data:`GROUP_COLUMNS`, in order of appearance, with
        :data:`TABLE_COLUMNS`:

        - ``n_worlds``: the distinct worlds of the group, the statistical unit; ``n_runs``
          its runs (equal for a :func:`run_benchmark` table);
        - ``clean_arrival_rate`` (the share of worlds arrived with no collision,
          ``arrived_clean``) and ``arrival_rate`` (collisions allowed, ``arrived``), each
          with ``_lower`` and ``_upper``: the percentile interval of
          :func:`formation.stats.cluster_bootstrap` over worlds (``weights="world"``: each
          world's mean first). With one run per world this is the ordinary bootstrap of a
          proportion over worlds;
        - ``n_arrived`` (runs that arrived) and ``median_time_to_target_s``, the median over
          those runs (NaN when none arrived);
        - ``mean_collisions``, ``mean_max_abs_omega_rpm`` and
          ``mean_omega_total_variation_rpm``: means over worlds of each world's mean (runs
          with a non-finite value left out), in robots, rpm and rpm.

    Raises
    ------
    ValueError
        If a column is missing, the table is empty, or an option is out of range.

    Examples
    --------
    >>> t = pd.DataFrame({"level": "easy", "split": "test", "leader": "it2",
    ...     "follower": "it2", "sensor_noise": 0.0, "world_seed": [0, 1, 2, 3],
    ...     "arrived": [True, True, True, False], "arrived_clean": [True, False, True, False],
    ...     "time_to_target_s": [10.0, 20.0, 30.0, np.nan], "collisions": [0, 1, 0, 0],
    ...     "max_abs_omega_rpm": 1.0, "omega_total_variation_rpm": 2.0})
    >>> r = benchmark_table(t, n_resamples=200)
    >>> r[["n_worlds", "n_runs", "n_arrived"]].values.tolist()
    [[4, 4, 3]]
    >>> r[["arrival_rate", "clean_arrival_rate", "median_time_to_target_s",
    ...    "mean_collisions"]].values.tolist()
    [[0.75, 0.5, 20.0, 0.25]]
    """
    needed = ("arrived", "arrived_clean", "time_to_target_s", "collisions",
              "max_abs_omega_rpm", "omega_total_variation_rpm")  # fmt: skip
    _check_results(results, needed)
    rows = []
    for key, g in results.groupby(list(GROUP_COLUMNS), sort=False):
        row = dict(zip(GROUP_COLUMNS, key, strict=True))
        worlds = g["world_seed"].to_numpy()
        row["n_worlds"] = int(np.unique(worlds).size)
        row["n_runs"] = len(g)
        for name, column in (("clean_arrival", "arrived_clean"), ("arrival", "arrived")):
            boot = cluster_bootstrap(g[column].to_numpy(dtype=float), worlds, weights="world",
                                     n_resamples=n_resamples, confidence=confidence,
                                     seed=seed)  # fmt: skip
            row[f"{name}_rate"] = boot.estimate
            row[f"{name}_lower"], row[f"{name}_upper"] = boot.lower, boot.upper
        arrived = g["arrived"].to_numpy(dtype=bool)
        row["n_arrived"] = int(arrived.sum())
        times = g["time_to_target_s"].to_numpy(dtype=float)[arrived]
        row["median_time_to_target_s"] = float(np.median(times)) if times.size else math.nan
        for column in ("collisions", "max_abs_omega_rpm", "omega_total_variation_rpm"):
            values = g[["world_seed"]].assign(v=g[column].astype(float))
            values = values[np.isfinite(values["v"])]
            row[f"mean_{column}"] = (float(_world_means(values, "v").mean()) if len(values)
                                     else math.nan)  # fmt: skip
        rows.append(row)
    return pd.DataFrame(rows, columns=list(TABLE_COLUMNS))


def compare_pairs(results, a, b, *, outcome="arrived_clean",
                  alternative="two-sided") -> pd.DataFrame:  # fmt: skip
    """Compare two controller pairs on the same worlds, level by level (a family of tests).

    Parameters
    ----------
    results : pandas.DataFrame
        A :func:`run_benchmark` table holding both pairs (or any table with its
        :data:`GROUP_COLUMNS`, ``world_seed`` and ``outcome``).
    a, b : (str, str)
        The ``(leader, follower)`` pairs compared, different.
    outcome : str
        The column compared: ``"arrived_clean"`` (default) or ``"arrived"`` (then the test
        is McNemar's over worlds), or a numeric measure (``"collisions"``,
        ``"time_to_target_s"``...). Each world's value is its mean over its runs (a
        :func:`run_benchmark` table has one run per world); worlds where either pair has no
        finite value are left out.
    alternative : {"two-sided", "greater", "less"}
        As in :func:`formation.stats.paired_world_test`: ``"greater"`` tests that ``a``
        tends to be above ``b``.

    Returns
    -------
    pandas.DataFrame
        One row per ``(level, split, sensor_noise)`` in order of appearance, with
        :data:`COMPARISON_COLUMNS`: ``a`` and ``b`` as ``"leader/follower"``, ``n_worlds``
        (the worlds both pairs ran, the unit), ``n_a_greater`` and ``n_b_greater`` (worlds
        where ``a``'s value is above ``b``'s, and below; on outcomes, the worlds only ``a``
        or only ``b`` succeeded), ``n_ties``, ``mean_a`` and ``mean_b`` (means over those
        worlds), ``median_difference`` (``a - b``), ``p`` (the exact sign test's,
        :func:`formation.stats.paired_world_test`) and ``p_holm``: the rows are one family,
        and ``p_holm`` their Holm-adjusted p-values (:func:`formation.stats.holm`);
        reject where ``p_holm`` is at most the family-wise level.

    Raises
    ------
    ValueError
        One line naming the parameter: a malformed or equal pair, a pair without runs, an
        unknown or non-numeric ``outcome``, a level with no world both pairs ran, or an
        unknown ``alternative``.

    Examples
    --------
    >>> t = pd.DataFrame({"level": "easy", "split": "test", "sensor_noise": 0.0,
    ...     "leader": ["it2"] * 6 + ["pid"] * 6, "follower": ["it2"] * 6 + ["pid"] * 6,
    ...     "world_seed": list(range(6)) * 2, "arrived_clean": [True] * 6 + [False] * 6})
    >>> r = compare_pairs(t, ("it2", "it2"), ("pid", "pid"), alternative="greater")
    >>> r[["n_worlds", "n_a_greater", "n_b_greater"]].values.tolist()
    [[6, 6, 0]]
    >>> r[["p", "p_holm"]].values.tolist()  # 2**-6, one test in the family
    [[0.015625, 0.015625]]
    """
    a, b = _check_pair("a", a), _check_pair("b", b)
    if a == b:
        raise ValueError(f"`b` must differ from `a`, got {b!r} twice")
    if alternative not in ("two-sided", "greater", "less"):
        raise ValueError(f"`alternative` must be 'two-sided', 'greater' or 'less', got "
                         f"{short_repr(alternative)}")  # fmt: skip
    if not isinstance(outcome, str):
        raise ValueError(f"`outcome` must be a column name, got {short_repr(outcome)}")
    _check_results(results, ("leader", "follower"))
    if outcome not in results.columns:
        raise ValueError(f"`outcome` must be a column of `results`, got {outcome!r}")
    column = results[outcome]
    if not (pd.api.types.is_bool_dtype(column) or pd.api.types.is_numeric_dtype(column)):
        raise ValueError(f"`outcome` {outcome!r} must be a boolean or numeric column, got "
                         f"dtype {column.dtype}")  # fmt: skip
    pair = list(zip(results["leader"], results["follower"], strict=True))
    is_a = np.array([p == a for p in pair], dtype=bool)
    is_b = np.array([p == b for p in pair], dtype=bool)
    for name, mask, p in (("a", is_a, a), ("b", is_b, b)):
        if not mask.any():
            raise ValueError(f"`{name}` {p!r} has no run in `results`")
    keys = ["level", "split", "sensor_noise"]
    data = results[[*keys, "world_seed"]].assign(v=column.astype(float))
    by_a = {k: g for k, g in data[is_a].groupby(keys, sort=False)}
    by_b = {k: g for k, g in data[is_b].groupby(keys, sort=False)}
    rows = []
    for key in dict.fromkeys([*by_a, *by_b]):
        if key not in by_a or key not in by_b:
            missing = "a" if key not in by_a else "b"
            raise ValueError(f"`{missing}` has no run at level {key[0]!r}, split {key[1]!r}, "
                             f"sensor_noise {key[2]!r}, where the other pair ran")  # fmt: skip
        va, vb = _world_means(by_a[key], "v"), _world_means(by_b[key], "v")
        va, vb = va.align(vb, join="inner")
        keep = np.isfinite(va.to_numpy()) & np.isfinite(vb.to_numpy())
        if not keep.any():
            raise ValueError(f"`results`: at level {key[0]!r}, split {key[1]!r}, "
                             f"sensor_noise {key[2]!r} no world has a finite {outcome} "
                             "for both pairs")  # fmt: skip
        xa, xb = va.to_numpy()[keep], vb.to_numpy()[keep]
        test = paired_world_test(xa, xb, alternative=alternative)
        rows.append({**dict(zip(keys, key, strict=True)), "a": "/".join(a), "b": "/".join(b),
                     "outcome": outcome, "n_worlds": test.n_worlds,
                     "n_a_greater": test.n_greater, "n_b_greater": test.n_less,
                     "n_ties": test.n_worlds - test.n_greater - test.n_less,
                     "mean_a": float(xa.mean()), "mean_b": float(xb.mean()),
                     "median_difference": test.median_difference, "alternative": alternative,
                     "p": test.p_value})  # fmt: skip
    out = pd.DataFrame(rows)
    out["p_holm"] = holm(out["p"].to_numpy())
    return out[list(COMPARISON_COLUMNS)]
