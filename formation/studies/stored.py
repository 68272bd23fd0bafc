"""Grids of the robustness study computed once, kept in ``data/``, and re-checked by fresh runs.

Chapter 8's grids in the four Table 2 worlds have 1,000 runs per cell: 158,000 simulations,
about sixteen minutes on two cores, three times the chapter's budget. They are computed
by ``python -m formation grids data/robustness/grids.toml`` (``make robustness-data``) and
stored beside that file, one table per grid (``NAME.csv.gz``, floats written exactly) with
its description (``NAME.json``: the grid's fields, the table's SHA-256, the versions that
made it).

A stored table is never taken on trust. :func:`stored_grids` reads it only if its fields equal
the grid file's and its digest matches, then re-runs the first ``check_runs`` runs of every
cell here and now with the current code and compares every column of every row, bit for bit
(run ``i`` of a cell has the same seed, jittered world and start pose whatever the number of
runs: :func:`formation.studies.robustness.run_grid`). The reproducibility contract
(:mod:`formation.numerics`) promises those bits on every CPU, so a difference means one of
two things, told apart by the engine digest stored with the table (:func:`engine_digest`,
the SHA-256 of the engine's code and data files):

- the code or the data changed since the table was made (the digests differ): the table is
  stale, and the whole grid is recomputed here, with a :class:`StaleGridWarning` that says
  why (a stale table can slow the chapter down but cannot reach it);
- the code is the one that made the table (the digests agree), so this machine breaks the
  contract: the table is used if the fresh runs agree with the stored ones *statistically*
  (exact McNemar tests of the paired arrivals, clean and not, p >= 0.001), with a
  :class:`ContractWarning`; otherwise it is recomputed as if stale.

The world benchmark's runs (``data/benchmark/benchmark.toml``, ``make benchmark-data``) are
stored and re-checked the same way. A grid with ``levels`` is a *benchmark grid*: its fields
are :data:`BENCHMARK_FIELDS`, :func:`~formation.studies.benchmark.run_benchmark`'s arguments
(``runs`` is the worlds per level, one run per world and condition), and the re-check re-runs
the first ``check_runs`` worlds of every level and condition. A benchmark grid without
``pairs`` is a *census* of its worlds (:func:`~formation.studies.benchmark.world_census`:
each world's digest and an independent solvability check); a census must be identical on
every machine, so it has no statistical fallback.

A grid file (TOML) has a ``[defaults]`` table and one ``[grids.NAME]`` table per grid, both
holding :func:`~formation.studies.robustness.run_grid` arguments: ``envs``, ``pairs`` (a list of
``[leader, follower]``), ``runs``, ``n_worlds``, ``seed``, ``sensor_noise``,
``sensor_dropout``, ``actuator_noise``, ``fou_scale``, ``leader_fails_at``, ``conditions``
(a list of ``[sensor_noise, sensor_dropout, actuator_noise]``), ``obstacle_px``,
``start_px``, ``heading_rad``, and ``t_max`` (s, the simulation's horizon; SimConfig's by
default).
"""

import ast
import gzip
import hashlib
import io
import itertools
import json
import math
import os
import platform
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from formation._data import data_path, read_toml
from formation._validation import first_repeat, short_repr
from formation._version import __version__
from formation.sim import SimConfig
from formation.stats import mcnemar_exact
from formation.studies._execution import write_atomically
from formation.studies.benchmark import MAX_SPLIT_WORLDS, SPLITS, run_benchmark, world_census
from formation.studies.robustness import check_grid_runs, run_grid
from formation.studies.scenario import check_scenario_field
from formation.world import LEVELS

__all__ = ["BENCHMARK_FIELDS", "ENGINE_ROOMS", "GRID_FIELDS", "GRID_FILES", "ContractWarning",
           "StaleGridWarning", "StoredGrid", "compute_grids", "engine_digest", "grid_file",
           "load_grids", "stored_grid", "stored_grids"]  # fmt: skip

#: The fields a grid may set (:func:`~formation.studies.robustness.run_grid`'s arguments and
#: ``t_max``).
GRID_FIELDS = ("envs", "pairs", "runs", "n_worlds", "seed", "sensor_noise", "sensor_dropout",
               "actuator_noise", "fou_scale", "leader_fails_at", "conditions", "obstacle_px",
               "start_px", "heading_rad", "t_max", "levels", "split")  # fmt: skip
#: The fields of a benchmark grid (one with ``levels``): :func:`run_benchmark`'s arguments
#: (``runs`` is the worlds per level, one run each) and ``leader_fails_at``. Without
#: ``pairs`` it is a census of the worlds (:func:`world_census`: ``levels``, ``runs``,
#: ``split``).
BENCHMARK_FIELDS = ("levels", "pairs", "runs", "split", "sensor_noise", "leader_fails_at",
                    "t_max")  # fmt: skip

_REQUIRED = ("envs", "pairs", "runs", "n_worlds")
_LISTS = ("sensor_noise", "sensor_dropout", "actuator_noise", "fou_scale")
_INTEGERS = ("runs", "n_worlds", "seed")
_CONDITION_AXES = ("sensor_noise", "sensor_dropout", "actuator_noise")
_CONDITION_FIELDS = (*_CONDITION_AXES, "conditions")
# The order of the rows compared by stored_grids: a cell's identity, then the run.
_KEYS = ["env", "pair", "fou_scale", "sensor_noise", "sensor_dropout", "actuator_noise", "run"]
# The same for a benchmark grid's rows (formation.studies.benchmark.run_benchmark's table),
# and for a census of its worlds (world_census's).
_BENCHMARK_KEYS = ["level", "leader", "follower", "sensor_noise", "world_seed"]
_CENSUS_KEYS = ["level", "world_seed"]


def _keys(table) -> list[str]:
    """The columns that name a run of a grid's table, its cell's first (the run's last)."""
    if "level" not in table.columns:
        return _KEYS
    return _BENCHMARK_KEYS if "leader" in table.columns else _CENSUS_KEYS


class StaleGridWarning(UserWarning):
    """A stored grid could not be used (missing, altered, or not what the code gives now)."""


class ContractWarning(UserWarning):
    """The code that made a stored grid gives other bits on this machine (see the module)."""


#: Smallest McNemar p-value at which fresh runs still agree with the stored ones.
CONTRACT_P = 1e-3


#: The rooms whose code makes a grid's rows (paths under ``formation/``): a change to the code
#: of any of them, docstrings and comments aside, makes every stored table stale.
ENGINE_ROOMS = ("_data.py", "_validation.py", "constants.py", "controllers", "faults.py",
                "fuzzy", "kinematics.py", "metrics.py", "numerics.py", "sensors.py", "sim",
                "studies/benchmark.py", "studies/robustness.py", "studies/scenario.py",
                "studies/sweep.py", "world")  # fmt: skip


def _code(path) -> str:
    """A module's code without its docstrings and comments (``ast.unparse``)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            first = node.body[0] if node.body else None
            if (isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant)
                    and isinstance(first.value.value, str)):  # fmt: skip
                node.body = node.body[1:] or [ast.Pass()]
    return ast.unparse(tree)


def engine_digest() -> str:
    """Return the SHA-256 of the engine's code and of the data files it reads.

    Returns
    -------
    str
        Hex digest over the code of the modules of :data:`ENGINE_ROOMS`, docstrings and
        comments aside, and the files under the data folder's ``environments/`` and
        ``fuzzy/``, in sorted order, names included.

    Notes
    -----
    Only what can change a run's row counts: drawing, the command line, the statistics of
    verdicts and this module are outside, and so are docstrings, comments and layout (the
    code is hashed as ``ast.unparse`` prints it). A change outside the digest that changed a
    row would still be caught: the stored rows are re-run and compared
    (:func:`stored_grids`).

    Examples
    --------
    >>> len(engine_digest())
    64
    """
    package = Path(__file__).resolve().parent.parent
    modules = []
    for room in ENGINE_ROOMS:
        where = package / room
        modules += [where] if where.suffix == ".py" else sorted(where.rglob("*.py"))
    h = hashlib.sha256()
    for f in sorted(modules):
        h.update(f.relative_to(package).as_posix().encode() + b"\0" + _code(f).encode() + b"\0")
    for folder in ("environments", "fuzzy"):
        for f in sorted(p for p in data_path(folder).rglob("*") if p.is_file()):
            h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


#: The repository's grid files, by name: chapter 8's grids and the world benchmark's.
GRID_FILES = {"robustness": ("robustness", "grids.toml"),
              "benchmark": ("benchmark", "benchmark.toml")}  # fmt: skip


def grid_file(name) -> Path:
    """Return the path of one of the repository's grid files.

    Parameters
    ----------
    name : {"robustness", "benchmark"}
        ``"robustness"``: chapter 8's grids (``data/robustness/grids.toml``, the default of
        :func:`stored_grids`); ``"benchmark"``: the world benchmark's runs and census
        (``data/benchmark/benchmark.toml``).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ValueError
        For another name.
    FileNotFoundError
        If the file is not there (an installed package ships neither: they stay in the
        checkout).

    Examples
    --------
    >>> grid_file("benchmark").name
    'benchmark.toml'
    """
    if name not in GRID_FILES:
        raise ValueError(f"`name` must be one of {', '.join(map(repr, GRID_FILES))}, got "
                         f"{short_repr(name)}")  # fmt: skip
    return data_path(*GRID_FILES[name])


def _number(x) -> bool:
    """A finite real number that a float holds (an integer beyond 1.8e308 is not)."""
    if isinstance(x, bool) or not isinstance(x, int | float):
        return False
    try:
        return math.isfinite(x)
    except OverflowError:
        return False


def _check_grid(name, grid, fail) -> dict:
    """Check one grid's fields; return them in a JSON-able normal form (lists, floats).

    Every value that is a scenario's (a world, a controller kind, a noise level, a time) is
    checked by :func:`formation.studies.scenario.check_scenario_field`, so a grid file, a
    sweep file, the command line and the Python API give the same message for it.
    """

    def bad(key, message):
        fail(f"[grids.{name}] `{key}`", message)

    def scenario_value(key, field, value):
        try:
            return check_scenario_field(field, value)
        except (TypeError, ValueError) as err:
            bad(key, str(err))

    if "levels" in grid:
        return _check_benchmark(name, grid, bad, scenario_value)
    for key in grid:
        if key not in GRID_FIELDS or key in ("levels", "split"):
            known = [k for k in GRID_FIELDS if k not in ("levels", "split")]
            bad(key, f"unknown field (known: {', '.join(known)}; a benchmark grid has "
                     "`levels`)")  # fmt: skip
    for key in _REQUIRED:
        if key not in grid:
            bad(key, "missing (give it here or in [defaults])")
    out = {}
    for key, value in grid.items():
        if key == "envs":
            if not (isinstance(value, list) and value):
                bad(key, f"must be a non-empty list of world names, got {value!r}")
            out[key] = [scenario_value(key, "env", v) for v in value]
        elif key == "pairs":
            out[key] = _pair_list(key, value, bad, scenario_value)
        elif key in _INTEGERS:
            least = 0 if key == "seed" else 1
            if isinstance(value, bool) or not isinstance(value, int) or value < least:
                bad(key, f"must be an integer >= {least}, got {short_repr(value)}")
            out[key] = value
        elif key in _LISTS:
            if not (isinstance(value, list) and value):
                bad(key, f"must be a non-empty list of numbers >= 0, got {value!r}")
            out[key] = [scenario_value(key, key, v) for v in value]
        elif key == "conditions":
            if not (isinstance(value, list) and value
                    and all(isinstance(c, list) and len(c) == 3 for c in value)):  # fmt: skip
                bad(key, f"must be a list of [sensor_noise, sensor_dropout, actuator_noise] "
                         f"(numbers >= 0), got {value!r}")  # fmt: skip
            out[key] = [[scenario_value(key, f, v) for f, v in zip(_CONDITION_AXES, c,
                                                                    strict=True)]
                        for c in value]  # fmt: skip
        elif key in ("leader_fails_at", "t_max"):
            out[key] = scenario_value(key, key, value)
        else:  # the jitter's sizes
            if not (_number(value) and value >= 0):
                bad(key, f"must be a number >= 0, got {short_repr(value)}")
            out[key] = float(value)
    if "conditions" in out and any(k in out for k in _CONDITION_AXES):
        bad("conditions", "replaces sensor_noise, sensor_dropout and actuator_noise: "
                          "give either, not both")  # fmt: skip
    if isinstance(out.get("runs"), int) and out.get("n_worlds", 1) > out["runs"]:
        bad("n_worlds", f"must be at most `runs` ({out['runs']:,}: each run has one world), "
                        f"got {short_repr(out['n_worlds'])}")  # fmt: skip
    for key in ("envs", "pairs"):
        again = first_repeat(str(x) for x in out.get(key, []))
        if again is not None:
            bad(key, f"must all differ, got {again} twice")
    if isinstance(out.get("runs"), int):  # every grid is checked before any runs
        try:
            check_grid_runs(out["runs"], SimConfig(**({"t_max": out["t_max"]}
                                                      if "t_max" in out else {})))  # fmt: skip
        except ValueError as err:
            bad("runs", str(err).removeprefix("`runs`: "))
    return dict(sorted(out.items()))


def _pair_list(key, value, bad, scenario_value) -> list:
    """A grid's ``pairs``: a non-empty list of ``[leader, follower]`` controller kinds."""
    if not (isinstance(value, list) and value
            and all(isinstance(p, list) and len(p) == 2 for p in value)):  # fmt: skip
        bad(key, f"must be a list of [leader, follower] kinds, got {value!r}")
    return [[scenario_value(key, "leader", p[0]), scenario_value(key, "follower", p[1])]
            for p in value]  # fmt: skip


def _check_benchmark(name, grid, bad, scenario_value) -> dict:
    """Check a benchmark grid's fields (:data:`BENCHMARK_FIELDS`); return their normal form."""
    for key in grid:
        if key not in BENCHMARK_FIELDS:
            bad(key, f"is not a field of a benchmark grid (one with `levels`; its fields: "
                     f"{', '.join(BENCHMARK_FIELDS)})")  # fmt: skip
    if "runs" not in grid:
        bad("runs", "missing (give it here or in [defaults])")
    if "pairs" not in grid:  # a census of the worlds: no runs
        for key in grid:
            if key not in ("levels", "runs", "split"):
                bad(key, "is not a field of a world census (a benchmark grid without "
                         "`pairs`; its fields: levels, runs, split)")  # fmt: skip
    out = {}
    for key, value in grid.items():
        if key == "levels":
            if not (isinstance(value, list) and value
                    and all(isinstance(v, str) and v in LEVELS for v in value)):  # fmt: skip
                bad(key, f"must be a non-empty list of levels ({', '.join(LEVELS)}), got "
                         f"{short_repr(value)}")  # fmt: skip
            out[key] = list(value)
        elif key == "split":
            if value not in SPLITS:
                bad(key, f"must be one of {', '.join(SPLITS)}, got {short_repr(value)}")
            out[key] = value
        elif key == "pairs":
            out[key] = _pair_list(key, value, bad, scenario_value)
        elif key == "runs":
            if isinstance(value, bool) or not isinstance(value, int) or not (
                    1 <= value <= MAX_SPLIT_WORLDS):  # fmt: skip
                bad(key, f"must be an integer from 1 to {MAX_SPLIT_WORLDS:,} (the worlds of "
                         f"each level, one run each), got {short_repr(value)}")  # fmt: skip
            out[key] = value
        elif key == "sensor_noise":
            if not (isinstance(value, list) and value):
                bad(key, f"must be a non-empty list of numbers >= 0, got {value!r}")
            out[key] = [scenario_value(key, key, v) for v in value]
        else:  # leader_fails_at, t_max
            out[key] = scenario_value(key, key, value)
    for key in ("levels", "pairs", "sensor_noise"):
        again = first_repeat(str(x) for x in out.get(key, []))
        if again is not None:
            bad(key, f"must all differ, got {again} twice")
    return dict(sorted(out.items()))


def load_grids(path) -> dict[str, dict]:
    """Read a grid file.

    Parameters
    ----------
    path : str or os.PathLike
        The TOML file: ``[defaults]`` (optional) and ``[grids.NAME]`` tables of
        :data:`GRID_FIELDS` (see the module's description).

    Returns
    -------
    dict of str to dict
        Each grid's fields, ``[defaults]`` filled in, in a normal form (lists and floats)
        that :func:`stored_grid` compares with a stored table's.

    Raises
    ------
    ValueError
        If the file cannot be read or is not TOML, or a table or field is unknown, missing
        or invalid; the message starts with the file's path and names the table and field.

    Examples
    --------
    >>> from formation._data import data_path
    >>> grids = load_grids(data_path("robustness", "grids.toml"))
    >>> grids["noise"]["runs"], grids["noise"]["sensor_noise"]
    (1000, [0.0, 10.0, 20.0])
    """
    path, doc = read_toml(path, "grid file")

    def fail(where, message):
        raise ValueError(f"{path}: {where}: {message}") from None

    for key in doc:
        if key not in ("defaults", "grids"):
            fail(f"`{key}`", "unknown table (known: defaults, grids)")
    defaults = doc.get("defaults", {})
    grids = doc.get("grids", {})
    if not isinstance(defaults, dict):
        fail("`defaults`", "must be a table")
    if not isinstance(grids, dict) or not grids or not all(isinstance(g, dict)
                                                           for g in grids.values()):  # fmt: skip
        fail("`grids`", "must hold one or more [grids.NAME] tables")
    for key in defaults:
        if key not in GRID_FIELDS:
            fail(f"[defaults] `{key}`", f"unknown field (known: {', '.join(GRID_FIELDS)})")
    return {name: _check_grid(name, {**defaults, **grid}, fail) for name, grid in grids.items()}


def _run(spec, *, runs=None, executor=None, progress=False) -> pd.DataFrame:
    """:func:`run_grid` (or :func:`run_benchmark`) on a grid's fields (``runs`` replaced when
    given)."""
    if "levels" in spec and "pairs" not in spec:
        return world_census(spec["levels"], split=spec.get("split", "test"),
                            n_worlds=spec["runs"] if runs is None else runs,
                            executor=executor, progress=progress)  # fmt: skip
    if "levels" in spec:
        config = SimConfig(**{k: spec[k] for k in ("leader_fails_at",) if k in spec})
        return run_benchmark(spec["levels"], [tuple(p) for p in spec["pairs"]],
                             split=spec.get("split", "test"),
                             n_worlds=spec["runs"] if runs is None else runs,
                             sensor_noise=spec.get("sensor_noise", [0.0]),
                             t_max=spec.get("t_max", SimConfig().t_max), config=config,
                             executor=executor, progress=progress)  # fmt: skip
    kwargs = {k: v for k, v in spec.items() if k != "t_max"}
    kwargs["pairs"] = [tuple(p) for p in spec["pairs"]]
    if "conditions" in spec:
        kwargs["conditions"] = [tuple(c) for c in spec["conditions"]]
    if runs is not None:
        kwargs["runs"] = runs
    config = SimConfig(t_max=spec["t_max"]) if "t_max" in spec else None
    return run_grid(**kwargs, config=config, executor=executor, progress=progress)


def _files(directory, name) -> tuple[Path, Path]:
    directory = Path(directory)
    return directory / f"{name}.csv.gz", directory / f"{name}.json"


def _named(path, names) -> tuple[dict[str, dict], list[str]]:
    """A grid file's grids (:func:`load_grids`) and the ``names`` asked for (all if None),
    each checked to be one of them."""
    grids = load_grids(path)
    names = list(grids) if names is None else list(names)
    for name in names:
        if name not in grids:
            raise ValueError(f"`names`: {name!r} is not a grid of {path} "
                             f"(its grids: {', '.join(grids)})")  # fmt: skip
    return grids, names


def compute_grids(path, *, names=None, out=None, executor=None, progress=True) -> list[Path]:
    """Run a grid file's grids in full and store their tables.

    Parameters
    ----------
    path : str or os.PathLike
        The grid file (:func:`load_grids`).
    names : sequence of str, optional
        The grids to run; all by default.
    out : str or os.PathLike, optional
        Where the tables go; the grid file's folder by default. Each grid writes
        ``NAME.csv.gz`` (byte for byte the same for the same table) and ``NAME.json``.
    executor : concurrent.futures.Executor, optional
        Passed to :func:`~formation.studies.robustness.run_grid`; in this process when omitted.
    progress : bool
        Show run_grid's progress bar.

    Returns
    -------
    list of pathlib.Path
        The files written.

    Raises
    ------
    ValueError
        For a malformed grid file, or an unknown name in ``names``.
    """
    grids, names = _named(path, names)
    out = Path(path).parent if out is None else Path(out)
    written = []
    for name in names:
        start = time.perf_counter()
        table = _run(grids[name], executor=executor, progress=progress)
        written += _store(out, name, grids[name], table, seconds=time.perf_counter() - start,
                          made_by=f"python -m formation grids {Path(path).name}")  # fmt: skip
    return written


def _store(out, name, spec, table, *, seconds, made_by) -> list[Path]:
    """Write a grid's table (``NAME.csv.gz``, the same bytes for the same table) and its
    description (``NAME.json``)."""
    text = table.to_csv(index=False, lineterminator="\n")  # floats as repr: exact
    about = {
        "grid": name, "fields": spec, "rows": len(table),
        "columns": {c: str(t) for c, t in table.dtypes.items()},
        "sha256": hashlib.sha256(text.encode()).hexdigest(), "made_by": made_by,
        "formation": __version__, "engine": engine_digest(), "numpy": np.__version__,
        "python": platform.python_version(), "machine": platform.machine(),
        "seconds": round(seconds, 1),
    }  # fmt: skip
    data, meta = _files(out, name)
    # The pair changes in one step, the description's rename: the new table is written aside
    # (the old pair stays whole), then the description that names it replaces the old one,
    # then the table takes its place. Killed before the second rename, the old pair is read;
    # after it, the new description's table is read from aside until the rename is done.
    staged = _staged(data, about["sha256"])
    try:
        write_atomically(staged, gzip.compress(text.encode(), mtime=0))
        write_atomically(meta, json.dumps(about, indent=1) + "\n")
    except BaseException:
        staged.unlink(missing_ok=True)
        raise
    os.replace(staged, data)
    for old in data.parent.glob(f".{data.name}.*.staged"):  # an earlier refresh's, killed
        old.unlink(missing_ok=True)
    return [data, meta]


def _staged(data, sha) -> Path:
    """Where a table waits for its description to be put in place (see :func:`_store`)."""
    return data.with_name(f".{data.name}.{sha[:16]}.staged")


@dataclass(frozen=True)
class StoredGrid:
    """A grid's table as :func:`stored_grids` returns it.

    Attributes
    ----------
    name : str
        The grid's name.
    table : pandas.DataFrame
        One row per run, as :func:`~formation.studies.robustness.run_grid` returns it.
    stored : bool
        True if the table is the stored one (its checked runs identical to fresh ones);
        False if it was recomputed here.
    checked : int
        Fresh runs compared with the stored table (0 if it was not usable).
    reason : str
        Why the stored table was not used, or why its check was statistical ("" when the
        checked runs were identical).
    identical : bool
        True if the checked runs were identical, bit for bit; False for a table used after a
        statistical check (this machine breaks the contract) or recomputed.
    seconds : float
        How long the stored table took to make (from its description), s; NaN if recomputed.
    """

    name: str
    table: pd.DataFrame
    stored: bool
    checked: int
    reason: str = ""
    identical: bool = True
    seconds: float = float("nan")

    def __str__(self) -> str:
        keys = _keys(self.table)
        n = self.table.groupby(keys[:-1]).size()
        what = ("levels", "worlds") if keys == _CENSUS_KEYS else ("cells", "runs")
        size = f"{self.name}: {len(n)} {what[0]} x {int(n.min()):,} {what[1]}"
        if n.min() != n.max():
            size += f" to {int(n.max()):,}"
        if self.stored and self.identical:
            return f"{size}, stored; {self.checked:,} of them re-run here: identical"
        if self.stored:
            return (f"{size}, stored; {self.checked:,} of them re-run here: statistically "
                    f"equal, not identical ({self.reason})")  # fmt: skip
        return f"{size}, computed here ({self.reason})"


def _agreement(stored, fresh) -> tuple[float, str]:
    """The smallest exact McNemar p-value of the paired arrivals (clean, and not) of two run
    tables of the same runs, and a line that says it."""
    if "arrived" not in fresh.columns:  # a census: its worlds must be the same, bit for bit
        return 0.0, "a census's worlds must be identical on every machine"
    smallest, parts = 1.0, []
    for column in ("arrived", "arrived_clean"):
        a, b = stored[column].to_numpy(dtype=bool), fresh[column].to_numpy(dtype=bool)
        only_stored, only_fresh = int(np.sum(a & ~b)), int(np.sum(~a & b))
        p = mcnemar_exact(only_stored, only_fresh)
        smallest = min(smallest, p)
        parts.append(f"{column}: {only_stored} runs only stored, {only_fresh} only now, p {p:.2g}")
    return smallest, "; ".join(parts)


def _about(directory, name) -> dict:
    """A stored table's description (``NAME.json``), or {} if unreadable."""
    try:
        about = json.loads(_files(directory, name)[1].read_text())
    except (OSError, ValueError):
        return {}
    return about if isinstance(about, dict) else {}


def _read(directory, name, spec) -> tuple[pd.DataFrame | None, str]:
    """A stored table if its fields and digest are right, else ``(None, why not)``."""
    data, meta = _files(directory, name)
    if not meta.is_file():
        return None, f"no stored table {data}"
    try:
        about = json.loads(meta.read_text())
        if isinstance(about, dict) and isinstance(about.get("sha256"), str):
            staged = _staged(data, about["sha256"])
            if staged.is_file():  # a refresh was stopped after its description went in
                data = staged
        if not data.is_file():
            return None, f"no stored table {data}"
        text = gzip.decompress(data.read_bytes()).decode()
    except (OSError, ValueError, EOFError) as err:
        return None, f"{data} or {meta.name} unreadable ({err})"
    if not isinstance(about, dict) or about.get("fields") != spec:
        old = about.get("fields", {}) if isinstance(about, dict) else {}
        old = old if isinstance(old, dict) else {}
        diff = [k for k in dict.fromkeys([*spec, *old]) if spec.get(k) != old.get(k)]
        return None, f"{meta} was made for other fields of the grid ({', '.join(diff)})"
    if hashlib.sha256(text.encode()).hexdigest() != about.get("sha256"):
        return None, f"{data} does not match the SHA-256 in {meta.name} (altered?)"
    table = pd.read_csv(io.StringIO(text), keep_default_na=False, na_values=[""])  # exact
    columns = about.get("columns", {})
    if not isinstance(columns, dict) or list(table.columns) != list(columns):
        return None, f"{data}: its columns differ from those in {meta.name}"
    try:
        return table.astype(columns), ""
    except (TypeError, ValueError) as err:
        return None, f"{data}: its values do not fit the dtypes in {meta.name} ({err})"


def _difference(stored, fresh) -> str:
    """Where two run tables first differ ("" if they are identical)."""
    if list(stored.columns) != list(fresh.columns):
        return f"columns differ: stored {list(stored.columns)}, now {list(fresh.columns)}"
    if len(stored) != len(fresh):
        return f"{len(stored)} stored runs against {len(fresh)} fresh ones"
    for column in fresh.columns:
        a, b = stored[column], fresh[column]
        if a.dtype != b.dtype:
            return f"column {column!r}: stored dtype {a.dtype}, now {b.dtype}"
        same = (a == b) | (a.isna() & b.isna())
        if not same.all():
            i = int(np.flatnonzero(~same.to_numpy())[0])
            row = fresh.iloc[i]
            cell = ", ".join(f"{k}={row[k]}" for k in _keys(fresh))
            return f"{column!r} of the run {cell}: stored {a.iloc[i]!r}, now {b.iloc[i]!r}"
    return ""


def _conditions(spec) -> list[tuple]:
    """A grid's noise cells, ``(sensor_noise, sensor_dropout, actuator_noise)``, in order."""
    if "conditions" in spec:
        return [tuple(c) for c in spec["conditions"]]
    axes = ("sensor_noise", "sensor_dropout", "actuator_noise")
    return list(itertools.product(*(spec.get(k, [0.0]) for k in axes)))


def _sorted(table) -> pd.DataFrame:
    return table.sort_values(_keys(table), kind="stable").reset_index(drop=True)


def _head(table, check_runs) -> pd.DataFrame:
    """The rows of a grid's table that :func:`_fresh_runs` re-runs: each cell's first
    ``check_runs`` runs (a benchmark's: its first ``check_runs`` worlds of every level)."""
    if "level" not in table.columns:
        return table[table["run"] < check_runs]
    first = table.groupby(_keys(table)[:-1], sort=False)["world_seed"].transform("min")
    return table[table["world_seed"] < first + check_runs]


def _fresh_runs(specs, check_runs, executor) -> dict[str, pd.DataFrame]:
    """Runs ``0 .. check_runs - 1`` of every cell of the grids ``specs``, sorted by
    :data:`_KEYS`. Grids that differ only in their noise cells run as one grid, in fewer and
    fuller batches (a run's result does not depend on its batch)."""
    groups = {}
    for name, spec in specs.items():
        rest = {k: v for k, v in spec.items() if k not in _CONDITION_FIELDS}
        groups.setdefault(json.dumps(rest, sort_keys=True), []).append(name)
    fresh = {}
    for names in groups.values():
        union = list(dict.fromkeys(c for n in names for c in _conditions(specs[n])))
        rest = {k: v for k, v in specs[names[0]].items() if k not in _CONDITION_FIELDS}
        if "levels" in rest and "pairs" not in rest:  # a census: no conditions
            table = _run(rest, runs=check_runs, executor=executor)
            cells = [(0.0, 0.0, 0.0)] * len(table)
        elif "levels" in rest:  # a benchmark grid's conditions are its noise levels
            table = _run({**rest, "sensor_noise": [c[0] for c in union]}, runs=check_runs,
                         executor=executor)  # fmt: skip
            cells = [(x, 0.0, 0.0) for x in table["sensor_noise"]]
        else:
            table = _run({**rest, "conditions": union}, runs=check_runs, executor=executor)
            cells = list(zip(table["sensor_noise"], table["sensor_dropout"],
                             table["actuator_noise"], strict=True))  # fmt: skip
        for name in names:
            keep = set(_conditions(specs[name]))
            fresh[name] = _sorted(table[[c in keep for c in cells]])
    return fresh


def stored_grids(names=None, *, path=None, check_runs=50, executor=None,
                 directory=None) -> dict[str, StoredGrid]:  # fmt: skip
    """Return grids' tables: the stored ones, re-checked by fresh runs, or fresh ones.

    Parameters
    ----------
    names : sequence of str, optional
        The grids; every grid of the file by default.
    path : str or os.PathLike, optional
        The grid file (:func:`load_grids`); the repository's ``data/robustness/grids.toml``
        (chapter 8's grids) by default.
    check_runs : int
        Runs ``0 .. check_runs - 1`` of every cell are re-run and compared with the stored
        rows, every column exactly; at most each grid's ``runs``. Grids that differ only in
        their noise cells are re-run together.
    executor : concurrent.futures.Executor, optional
        Where the runs go (:func:`~formation.studies.robustness.run_grid`).
    directory : str or os.PathLike, optional
        Where the stored tables are; the grid file's folder by default.

    Returns
    -------
    dict of str to StoredGrid
        Each grid's table and where it came from. When a stored table is missing, altered,
        made for other fields, or differs from the fresh runs in any value, that whole grid
        is run here (a :class:`StaleGridWarning` says why; ``python -m formation grids``
        refreshes the stored tables).

    Raises
    ------
    ValueError
        For a malformed grid file, an unknown name, or ``check_runs`` not in ``1 .. runs``.
    """
    path = grid_file("robustness") if path is None else path
    grids, names = _named(path, names)
    most = min(grids[n]["runs"] for n in names)
    if isinstance(check_runs, bool) or not isinstance(check_runs, int) or not (
            1 <= check_runs <= most):  # fmt: skip
        raise ValueError(f"`check_runs` must be an integer in 1..{most} (the grids' runs), "
                         f"got {check_runs!r}")  # fmt: skip
    directory = Path(path).parent if directory is None else directory
    read = {n: _read(directory, n, grids[n]) for n in names}
    fresh = _fresh_runs({n: grids[n] for n in names if read[n][0] is not None}, check_runs,
                        executor)  # fmt: skip
    engine = engine_digest()
    out = {}
    for name in names:
        table, reason = read[name]
        if table is not None:
            head = _sorted(_head(table, check_runs))
            diff = _difference(head, fresh[name])
            made_in = float(_about(directory, name).get("seconds", float("nan")))
            if not diff:
                out[name] = StoredGrid(name, table, stored=True, checked=len(fresh[name]),
                                       seconds=made_in)  # fmt: skip
                continue
            if _about(directory, name).get("engine") == engine:  # same code, other bits
                p, said = _agreement(head, fresh[name])
                if p >= CONTRACT_P:
                    why = f"first difference: {diff}; {said}"
                    warnings.warn(f"grid {name!r}: the code that made it gives other bits on "
                                  f"this machine ({why}); the stored table is used",
                                  ContractWarning, stacklevel=2)  # fmt: skip
                    out[name] = StoredGrid(name, table, stored=True, checked=len(fresh[name]),
                                           reason=why, identical=False,
                                           seconds=made_in)  # fmt: skip
                    continue
                reason = f"this machine's runs disagree with the stored ones ({said})"
            else:
                reason = f"the stored table is stale: {diff}"
        warnings.warn(f"grid {name!r}: {reason}; computing it here (`python -m formation "
                      f"grids {path}` refreshes the stored tables)",
                      StaleGridWarning, stacklevel=2)  # fmt: skip
        out[name] = StoredGrid(name, _run(grids[name], executor=executor), stored=False,
                               checked=0, reason=reason, identical=False)  # fmt: skip
    return out


def stored_grid(name, **kwargs) -> StoredGrid:
    """Return one grid's table: :func:`stored_grids` for ``[name]`` (the same arguments)."""
    return stored_grids([name], **kwargs)[name]
