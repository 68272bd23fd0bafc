"""Sweeps: many configurations by many seeds, in batched chunks, on any executor, resumable.

A sweep is a list of scenario configurations (:class:`ScenarioConfig`, what
:func:`formation.experiments.run_scenario` takes), each run for the same seeds. It is cut into
chunks, each a batch of seeds of one configuration run as one batched simulation
(:func:`run_chunk`), and the chunks go to a :class:`concurrent.futures.Executor`: a local
process pool by default, a Dask cluster's (``distributed.Client(...).get_executor()``) when a
user has one, or :class:`InProcessExecutor`.

:func:`run_sweep` writes into a sweep folder:

- ``sweep.json``: the sweep's full description; a folder made by another sweep is refused;
- ``manifest.csv``: one row per chunk, in order, keyed by a hash of the chunk's configuration
  and seeds, with the name of the chunk's file;
- ``chunks/<key>.csv``: one file per finished chunk, one row per run, written to a temporary
  name and then renamed, so that a file that exists is complete;
- ``results.csv``: once every chunk is there, all the rows in the manifest's order.

Run it again after an interruption and it runs only the missing chunks; the files it writes
are the same, byte for byte, whatever the executor and however often the sweep was
interrupted. :func:`load_sweep` reads a sweep from a TOML file (see ``data/sweeps/``) and
:func:`load_results` reads a folder's table back.
"""

import concurrent.futures as cf
import contextlib
import dataclasses
import hashlib
import itertools
import json
import math
import os
import queue
import secrets
import signal
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from formation._data import read_toml
from formation.controllers import FOLLOWER_KINDS, LEADER_KINDS
from formation.experiments import SUMMARY_COLUMNS, run_scenario
from formation.fuzzy import RULE_READINGS
from formation.sensors import SensorModel
from formation.sim import SimConfig
from formation.world import World, jitter_world, load_world, world_names

__all__ = [
    "CONFIG_COLUMNS",
    "RESULT_COLUMNS",
    "Chunk",
    "InProcessExecutor",
    "ScenarioConfig",
    "Sweep",
    "SweepDirectoryError",
    "load_results",
    "load_sweep",
    "missing_chunks",
    "read_manifest",
    "run_chunk",
    "run_sweep",
]


@dataclass(frozen=True)
class ScenarioConfig:
    """One scenario of a sweep: a world, the controllers, noise, failures and settings.

    Parameters
    ----------
    env : str
        A world name (:func:`formation.world.world_names`) or a path to a ``.toml`` world file.
    leader : {"it2", "t1-8", "t1-27", "pid"}
        The leader's controller.
    follower : {"it2", "t1-8", "t1-27", "pid", "desai"}
        The followers' controller.
    sensor_noise : float
        Standard deviation of the range readings' Gaussian noise, px, >= 0.
    sensor_dropout : float
        Probability that a range reading is dropped, in [0, 1]
        (:attr:`formation.sensors.SensorModel.dropout_prob`).
    actuator_noise : float
        Relative standard deviation of the actuators' noise, >= 0.
    leader_fails_at : float or None
        Time of a leader failure, s, >= 0; None for none.
    leader_failure : {"stop", "disappear"}
        What the failed leader does.
    rules : {"corrected", "printed"}
        The reading of Table 1 (errata F12).
    fou_scale : float
        Width of the IT2 controllers' footprints of uncertainty, >= 0 (0: type-1 sets).
    takeover : bool
        Whether followers take over from a failed leader.
    n_followers : int
        Followers in a column behind the leader, >= 1.
    dt : float
        Control period, s, > 0.
    t_max : float
        Time limit of a run, s, > 0.
    jitter_seed : int or None
        Seed, >= 0, of :func:`formation.world.jitter_world`'s generator; None runs the world
        as it is. Every seed of the configuration runs in the same jittered world: put
        ``jitter_seed`` on a grid axis to vary the world.
    jitter_obstacle_px, jitter_start_px, jitter_heading_rad : float
        The jitter's sizes (px, px, rad; >= 0), as in :func:`formation.world.jitter_world`.

    Raises
    ------
    ValueError
        If a field is out of its range, the world is unknown or its file is missing; the
        message names the field.
    TypeError
        If a field has the wrong type (a string for a number, a float for an integer...).

    Examples
    --------
    >>> c = ScenarioConfig(env="open", leader="it2", follower="it2", sensor_dropout=0.1, t_max=60)
    >>> c.t_max, c.sim_config().sensor.dropout_prob
    (60.0, 0.1)
    """

    env: str
    leader: str
    follower: str
    sensor_noise: float = 0.0
    sensor_dropout: float = 0.0
    actuator_noise: float = 0.0
    leader_fails_at: float | None = None
    leader_failure: str = "stop"
    rules: str = "corrected"
    fou_scale: float = 1.0
    takeover: bool = True
    n_followers: int = 1
    dt: float = 0.1
    t_max: float = 300.0
    jitter_seed: int | None = None
    jitter_obstacle_px: float = 10.0
    jitter_start_px: float = 0.0
    jitter_heading_rad: float = 0.0

    def __post_init__(self):
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, _check_field(f.name, getattr(self, f.name)))

    def as_dict(self) -> dict:
        """Return the fields as a plain dict (JSON-ready: str, float, int, bool or None)."""
        return dataclasses.asdict(self)

    def world(self) -> World:
        """Return the world of this configuration, loaded and, with a ``jitter_seed``, jittered.

        Raises
        ------
        ValueError
            If the world file is malformed or no valid jitter was found.
        """
        world = load_world(Path(self.env) if self.env.endswith(".toml") else self.env)
        if self.jitter_seed is None:
            return world
        return jitter_world(world, np.random.default_rng(self.jitter_seed),
                            obstacle_px=self.jitter_obstacle_px,
                            start_px=self.jitter_start_px,
                            heading_rad=self.jitter_heading_rad)  # fmt: skip

    def sim_config(self) -> SimConfig:
        """Return the simulation settings, before ``run_scenario`` adds noise and failure.

        The sensor dropout, ``dt`` and ``t_max`` are set here; the sensor and actuator noise
        and the leader's failure are :func:`formation.experiments.run_scenario`'s arguments.
        """
        return SimConfig(dt=self.dt, t_max=self.t_max,
                         sensor=SensorModel(dropout_prob=self.sensor_dropout))  # fmt: skip


#: The configuration's columns of a sweep's table, in order (the fields of ScenarioConfig).
CONFIG_COLUMNS = tuple(f.name for f in dataclasses.fields(ScenarioConfig))

#: The columns of a sweep's table: ``run`` (the run's number in the sweep), ``config`` (the
#: configuration's number), the configuration, then :data:`formation.experiments.SUMMARY_COLUMNS`
#: with the world's name (``"<env>~jitter"`` when jittered) as ``world``.
RESULT_COLUMNS = (
    "run",
    "config",
    *CONFIG_COLUMNS,
    "seed",
    "world",
    *(c for c in SUMMARY_COLUMNS if c not in ("run", "seed", "env", "leader", "follower")),
)

_CHOICES = {
    "leader": LEADER_KINDS,
    "follower": FOLLOWER_KINDS,
    "leader_failure": ("stop", "disappear"),
    "rules": RULE_READINGS,
}


def _check_field(name, value):
    """Return a ScenarioConfig field's value normalised (ints to floats), or raise."""
    if name == "env":
        if not isinstance(value, str) or not value:
            raise TypeError(f"`env` must be a world name or a .toml path, got {value!r}")
        if value.endswith(".toml"):
            if not Path(value).is_file():
                raise ValueError(f"`env` must name an existing file, got {value!r}")
        elif value not in world_names():
            raise ValueError(f"`env` must be one of {world_names()} or a .toml path, "
                             f"got {value!r}")  # fmt: skip
        return value
    if name in _CHOICES:
        if value not in _CHOICES[name]:
            raise ValueError(f"`{name}` must be one of {_CHOICES[name]}, got {value!r}")
        return value
    if name == "takeover":
        if not isinstance(value, bool):
            raise TypeError(f"`takeover` must be true or false, got {value!r}")
        return value
    if name in ("n_followers", "jitter_seed"):
        if value is None and name == "jitter_seed":
            return None
        if isinstance(value, bool) or not isinstance(value, int):
            raise TypeError(f"`{name}` must be an integer, got {value!r}")
        low = 1 if name == "n_followers" else 0
        if value < low:
            raise ValueError(f"`{name}` must be >= {low}, got {value!r}")
        return value
    if value is None and name == "leader_fails_at":
        return None
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise TypeError(f"`{name}` must be a number, got {value!r}")
    value = float(value)
    positive = name in ("dt", "t_max")
    if not (math.isfinite(value) and (value > 0 if positive else value >= 0)):
        rule = "finite and positive" if positive else "finite and non-negative"
        raise ValueError(f"`{name}` must be {rule}, got {value!r}")
    if name == "sensor_dropout" and value > 1:
        raise ValueError(f"`sensor_dropout` must be in [0, 1], got {value!r}")
    return value


def _digest(obj) -> str:
    """A stable hash of a JSON-ready object: sha256 of its canonical JSON, 16 hex digits."""
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Chunk:
    """A batch of seeds of one configuration: the unit of work of a sweep.

    Parameters
    ----------
    index : int
        The chunk's number in the sweep.
    config_index : int
        The configuration's number in the sweep.
    config : ScenarioConfig
        The configuration.
    seeds : tuple of int
        The seeds, one run each.
    first_run : int
        The sweep's run number of the first seed; the others follow.

    Examples
    --------
    >>> c = Chunk(index=0, config_index=0, first_run=0, seeds=(0, 1),
    ...           config=ScenarioConfig(env="open", leader="it2", follower="it2"))
    >>> len(c.key)
    16
    """

    index: int
    config_index: int
    config: ScenarioConfig
    seeds: tuple[int, ...]
    first_run: int

    @property
    def key(self) -> str:
        """A stable hash of the configuration and the seeds (16 hex digits)."""
        return _digest({"config": self.config.as_dict(), "seeds": list(self.seeds)})


@dataclass(frozen=True)
class Sweep:
    """Configurations by seeds, cut into chunks.

    Parameters
    ----------
    configs : tuple of ScenarioConfig
        The configurations, all different.
    seeds : tuple of int
        The seeds every configuration runs, all different, >= 0.
    chunk_size : int
        Seeds per chunk, >= 1 (the last chunk of a configuration may be smaller).
    name : str
        A name, for people.
    source : str
        Where the sweep was read from (not part of its identity).

    Raises
    ------
    ValueError
        If there is no configuration or seed, or one is repeated, or ``chunk_size`` < 1.

    Examples
    --------
    >>> c = ScenarioConfig(env="open", leader="it2", follower="it2")
    >>> s = Sweep(configs=(c,), seeds=tuple(range(10)), chunk_size=4)
    >>> [ch.seeds for ch in s.chunks()]
    [(0, 1, 2, 3), (4, 5, 6, 7), (8, 9)]
    """

    configs: tuple[ScenarioConfig, ...]
    seeds: tuple[int, ...]
    chunk_size: int = 100
    name: str = ""
    source: str = field(default="", compare=False)

    def __post_init__(self):
        configs, seeds = tuple(self.configs), tuple(self.seeds)
        if not configs or not all(isinstance(c, ScenarioConfig) for c in configs):
            raise ValueError(f"`configs` must be a non-empty sequence of ScenarioConfig, "
                             f"got {self.configs!r}")  # fmt: skip
        if len(set(configs)) != len(configs):
            first = next(i for i, c in enumerate(configs) if configs.index(c) != i)
            raise ValueError(f"`configs` must all differ: configuration {first + 1} repeats "
                             f"configuration {configs.index(configs[first]) + 1} (counted "
                             f"from 1)")  # fmt: skip
        if not seeds or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0
                                for s in seeds):  # fmt: skip
            raise ValueError(f"`seeds` must be non-empty non-negative integers, got {seeds}")
        if len(set(seeds)) != len(seeds):
            raise ValueError(f"`seeds` must all differ, got {seeds}")
        if (
            isinstance(self.chunk_size, bool)
            or not isinstance(self.chunk_size, int)
            or (self.chunk_size < 1)
        ):
            raise ValueError(f"`chunk_size` must be a positive integer, got {self.chunk_size!r}")
        object.__setattr__(self, "configs", configs)
        object.__setattr__(self, "seeds", seeds)

    @property
    def n_runs(self) -> int:
        """The number of runs: configurations times seeds."""
        return len(self.configs) * len(self.seeds)

    def chunks(self) -> tuple[Chunk, ...]:
        """Return the chunks in order: configuration by configuration, seeds in order."""
        out, size, n = [], self.chunk_size, len(self.seeds)
        for i, config in enumerate(self.configs):
            for start in range(0, n, size):
                out.append(Chunk(index=len(out), config_index=i, config=config,
                                 seeds=self.seeds[start:start + size],
                                 first_run=i * n + start))  # fmt: skip
        return tuple(out)

    def check(self) -> None:
        """Build every configuration's world once, so that a bad one fails before any run.

        Raises
        ------
        ValueError
            If a world file is malformed or a jitter finds no valid world; the message names
            the configuration (counted from 1) and its ``env``.
        """
        for i, config in enumerate(self.configs):
            try:
                config.world()
            except ValueError as err:
                raise ValueError(f"configuration {i + 1} ({config.env}): {err}") from None

    def spec(self) -> dict:
        """Return what identifies the sweep (and the package version), JSON-ready."""
        import formation  # the package's version, set once the package has loaded

        return {
            "formation": formation.__version__,
            "name": self.name,
            "chunk_size": self.chunk_size,
            "seeds": list(self.seeds),
            "configs": [c.as_dict() for c in self.configs],
        }


_TOP_KEYS = ("sweep", "base", "grid", "configs")
_SWEEP_KEYS = ("name", "seeds", "chunk_size")


def load_sweep(path) -> Sweep:
    """Read a sweep from a TOML file.

    Parameters
    ----------
    path : str or os.PathLike
        The file. Its tables:

        - ``[sweep]``: ``seeds`` (a count ``N`` for seeds 0 to N-1, a table
          ``{start = S, count = N}``, or a list of seeds), ``chunk_size`` (seeds per chunk,
          default 100) and an optional ``name``;
        - ``[base]``: fields of :class:`ScenarioConfig` shared by every configuration;
        - ``[grid]``: axes, each a field name with a list of values; the configurations are
          every combination, the first axis varying slowest;
        - ``[[configs]]``: explicit configurations, each over ``[base]``, after the grid's.

        With neither a grid nor configs, ``[base]`` is the one configuration. A relative
        ``env`` path is relative to the file's folder; ``leader_fails_at = "never"`` means
        no failure.

    Returns
    -------
    Sweep
        The sweep, with ``source`` the file's path.

    Raises
    ------
    ValueError
        If the file is missing or is not valid TOML, or a table or field is unknown, missing
        or invalid; the message starts with the file's path and names the table and the field.

    Examples
    --------
    >>> from formation._data import data_path
    >>> s = load_sweep(data_path("sweeps", "example.toml"))
    >>> len(s.configs), len(s.seeds), len(s.chunks())
    (8, 16, 16)
    """
    path, doc = read_toml(path, "sweep file")

    def fail(where, message):
        raise ValueError(f"{path}: {where}: {message}") from None

    for key in doc:
        if key not in _TOP_KEYS:
            fail(f"`{key}`", f"unknown table (known: {', '.join(_TOP_KEYS)})")
    head = _table(doc, "sweep", fail)
    for key in head:
        if key not in _SWEEP_KEYS:
            fail(f"[sweep] `{key}`", f"unknown field (known: {', '.join(_SWEEP_KEYS)})")
    if "seeds" not in head:
        fail("[sweep] `seeds`", "missing (a count, {start = S, count = N} or a list)")
    seeds = _seeds(head["seeds"], lambda m: fail("[sweep] `seeds`", m))
    chunk_size = head.get("chunk_size", 100)
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        fail("[sweep] `chunk_size`", f"must be a positive integer, got {chunk_size!r}")
    name = head.get("name", "")
    if not isinstance(name, str):
        fail("[sweep] `name`", f"must be a string, got {name!r}")

    def value(where, key, v):
        """Check one field's value, with the sweep file's conventions."""
        if key not in CONFIG_COLUMNS:
            fail(f"{where} `{key}`", f"unknown field (known: {', '.join(CONFIG_COLUMNS)})")
        if key == "leader_fails_at" and v == "never":
            return None
        if key == "env" and isinstance(v, str) and v.endswith(".toml"):
            v = str((path.parent / v).resolve())
        try:
            return _check_field(key, v)
        except (TypeError, ValueError) as err:
            fail(f"{where} `{key}`", str(err))

    base = {k: value("[base]", k, v) for k, v in _table(doc, "base", fail).items()}
    grid = _table(doc, "grid", fail)
    axes = {}
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            fail(f"[grid] `{key}`", f"must be a non-empty list, got {values!r}")
        if key in base:
            fail(f"[grid] `{key}`", "is also in [base]: give it in one place")
        axes[key] = [value("[grid]", key, v) for v in values]
    rows = [dict(zip(axes, combo, strict=True)) for combo in itertools.product(*axes.values())]
    if not axes:
        rows = []
    explicit = doc.get("configs", [])
    if not isinstance(explicit, list) or not all(isinstance(e, dict) for e in explicit):
        fail("[[configs]]", "must be an array of tables")
    for i, entry in enumerate(explicit):
        rows.append({k: value(f"[[configs]] #{i + 1}", k, v) for k, v in entry.items()})
    if not rows:
        rows = [{}]
    configs = []
    for i, row in enumerate(rows):
        merged = {**base, **row}
        for key in ("env", "leader", "follower"):
            if key not in merged:
                fail(f"configuration {i + 1} `{key}`", "missing (give it in [base], [grid] "
                                                        "or [[configs]])")  # fmt: skip
        configs.append(ScenarioConfig(**merged))
    try:
        return Sweep(configs=tuple(configs), seeds=seeds, chunk_size=chunk_size, name=name,
                     source=str(path))  # fmt: skip
    except ValueError as err:
        fail("configurations", str(err))


def _table(doc, key, fail) -> dict:
    table = doc.get(key, {})
    if not isinstance(table, dict):
        fail(f"`{key}`", f"must be a table, got {table!r}")
    return table


def _seeds(spec, fail) -> tuple[int, ...]:
    def whole(v):
        return isinstance(v, int) and not isinstance(v, bool) and v >= 0

    if whole(spec):
        if spec < 1:
            fail(f"a count must be >= 1, got {spec}")
        return tuple(range(spec))
    if isinstance(spec, dict):
        if set(spec) != {"start", "count"} or not all(whole(v) for v in spec.values()):
            fail(f"must be {{start = S, count = N}} with integers >= 0, got {spec!r}")
        if spec["count"] < 1:
            fail(f"`count` must be >= 1, got {spec['count']}")
        return tuple(range(spec["start"], spec["start"] + spec["count"]))
    if isinstance(spec, list) and spec and all(whole(v) for v in spec):
        if len(set(spec)) != len(spec):
            fail(f"must not repeat a seed, got {spec}")
        return tuple(spec)
    fail(f"must be a count, {{start = S, count = N}} or a list of integers >= 0, got {spec!r}")


def run_chunk(chunk) -> pd.DataFrame:
    """Run one chunk, every seed in one batched simulation, and return its rows.

    Parameters
    ----------
    chunk : Chunk
        The configuration and seeds.

    Returns
    -------
    pandas.DataFrame
        One row per seed, with the columns of :data:`RESULT_COLUMNS`.

    Notes
    -----
    One call of :func:`formation.experiments.run_scenario` with all the chunk's seeds
    (trajectories not kept): the batch engine, not a loop over runs. Each run draws its noise
    from its own seed, so the rows do not depend on where the chunk runs.

    Examples
    --------
    >>> c = ScenarioConfig(env="open", leader="it2", follower="it2", t_max=2.0)
    >>> rows = run_chunk(Chunk(index=0, config_index=3, config=c, seeds=(5, 6), first_run=7))
    >>> rows[["run", "config", "seed", "outcome"]].values.tolist()
    [[7, 3, 5, 'timeout'], [8, 3, 6, 'timeout']]
    """
    c = chunk.config
    scenario = run_scenario(c.world(), leader=c.leader, follower=c.follower,
                            seeds=list(chunk.seeds), config=c.sim_config(),
                            sensor_noise=c.sensor_noise, actuator_noise=c.actuator_noise,
                            leader_fails_at=c.leader_fails_at,
                            leader_failure=c.leader_failure, rules=c.rules,
                            fou_scale=c.fou_scale, takeover=c.takeover,
                            n_followers=c.n_followers, record=False)  # fmt: skip
    summary = scenario.summary().rename(columns={"env": "world"})
    n = len(summary)
    front = {"run": np.arange(chunk.first_run, chunk.first_run + n),
             "config": np.full(n, chunk.config_index)}  # fmt: skip
    for name, value in c.as_dict().items():
        front[name] = [value] * n
    rows = pd.DataFrame(front).join(summary.drop(columns=["run", "leader", "follower"]))
    return rows[list(RESULT_COLUMNS)]


class InProcessExecutor(cf.Executor):
    """An executor that runs each call at once, in the calling process and thread.

    For small sweeps, debugging and as the reference the parallel executors are checked
    against.

    Examples
    --------
    >>> InProcessExecutor().submit(sum, [1, 2]).result()
    3
    """

    def submit(self, fn, /, *args, **kwargs):
        """Run ``fn(*args, **kwargs)`` now and return a finished future holding the outcome."""
        future = cf.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as err:  # the future carries it, as a pool's future would
            future.set_exception(err)
        return future


class SweepDirectoryError(ValueError):
    """A sweep folder that cannot be used: made by another sweep, or not a sweep folder."""


def _write_atomically(path, text):
    """Write a text file to a temporary name in the same folder, then rename it into place.

    The temporary name is unique (process id and a random part) and the file is created with
    the usual permissions (the umask's), unlike :func:`tempfile.mkstemp`'s private ones.
    """
    tmp = path.parent / f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp"
    try:
        with tmp.open("x", newline="") as handle:
            handle.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _csv(frame) -> str:
    return frame.to_csv(index=False, lineterminator="\n")


def _manifest(chunks) -> pd.DataFrame:
    return pd.DataFrame({
        "chunk": [c.index for c in chunks], "key": [c.key for c in chunks],
        "config": [c.config_index for c in chunks],
        "first_seed": [c.seeds[0] for c in chunks], "last_seed": [c.seeds[-1] for c in chunks],
        "runs": [len(c.seeds) for c in chunks], "first_run": [c.first_run for c in chunks],
        "file": [f"chunks/{c.key}.csv" for c in chunks],
    })  # fmt: skip


def _differences(old, new) -> list[str]:
    keys = list(dict.fromkeys([*new, *old]))
    return [k for k in keys if old.get(k) != new.get(k)]


def _prepare(sweep, directory) -> None:
    """Create or check the sweep folder: its ``sweep.json`` and ``manifest.csv``."""
    spec_text = json.dumps(sweep.spec(), indent=1) + "\n"
    spec_path = directory / "sweep.json"
    source = sweep.source or "this sweep"
    if spec_path.exists():
        try:
            old = json.loads(spec_path.read_text())
        except (OSError, ValueError) as err:
            raise SweepDirectoryError(f"`directory` {str(directory)!r}: unreadable sweep.json "
                                      f"({err})") from None  # fmt: skip
        diff = _differences(old if isinstance(old, dict) else {}, sweep.spec())
        if diff:
            raise SweepDirectoryError(
                f"`directory` {str(directory)!r} holds another sweep: its sweep.json differs "
                f"from {source} in {', '.join(diff)}; use another folder or remove it"
            )
    elif directory.exists() and any(directory.iterdir()):
        raise SweepDirectoryError(f"`directory` {str(directory)!r} is not empty and holds no "
                                  f"sweep.json: use a new or empty folder")  # fmt: skip
    (directory / "chunks").mkdir(parents=True, exist_ok=True)
    if not spec_path.exists():
        _write_atomically(spec_path, spec_text)
    manifest = _csv(_manifest(sweep.chunks()))
    manifest_path = directory / "manifest.csv"
    if not manifest_path.exists() or manifest_path.read_text() != manifest:
        _write_atomically(manifest_path, manifest)
    for folder in (directory, directory / "chunks"):  # temporary files of a killed run
        for stale in folder.glob(".*.tmp"):
            stale.unlink(missing_ok=True)


def _ignore_sigint():
    """Pool workers leave Ctrl-C to the parent, which stops the sweep cleanly."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def run_sweep(sweep, directory, *, executor=None, workers=None, max_chunks=None,
              progress=False) -> pd.DataFrame:  # fmt: skip
    """Run a sweep's missing chunks on an executor and write them into a sweep folder.

    Parameters
    ----------
    sweep : Sweep
        What to run (:func:`load_sweep` reads one from a file).
    directory : str or os.PathLike
        The sweep folder: new, empty, or made by the same sweep (then only the missing chunks
        run).
    executor : concurrent.futures.Executor, optional
        Where the chunks run, e.g. ``distributed.Client(...).get_executor()`` or
        :class:`InProcessExecutor`; it is left running. By default a local process pool of
        ``workers`` processes, shut down at the end.
    workers : int, optional
        Processes of the default pool, >= 1 (default: the number of CPUs). Only without
        ``executor``.
    max_chunks : int, optional
        Run at most this many of the missing chunks, then stop (the rest stay missing for a
        later call); all of them by default.
    progress : bool
        Show a progress bar (tqdm) on stderr, counting runs.

    Returns
    -------
    pandas.DataFrame
        The finished rows so far (:func:`load_results`): all the sweep's runs unless
        ``max_chunks`` stopped it early.

    Raises
    ------
    SweepDirectoryError
        If ``directory`` holds another sweep or other files (a ValueError).
    ValueError
        If ``workers`` or ``max_chunks`` is not a positive integer, both ``executor`` and
        ``workers`` are given, or a configuration's world cannot be built
        (:meth:`Sweep.check`, before any chunk runs).

    Notes
    -----
    Each finished chunk is written, as it comes back, to ``chunks/<key>.csv`` under a
    temporary name and then renamed; ``results.csv`` is the concatenation of the chunk files
    in the manifest's order, written once all exist. If a chunk fails or the sweep is
    interrupted (KeyboardInterrupt), the chunks not started are cancelled, the chunks that
    finished are kept, and the exception propagates; rerunning finishes the rest. A sweep
    folder has one writer at a time.

    Examples
    --------
    >>> import tempfile
    >>> c = ScenarioConfig(env="open", leader="it2", follower="it2", t_max=2.0)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     t = run_sweep(Sweep(configs=(c,), seeds=(0, 1, 2), chunk_size=2), d,
    ...                   executor=InProcessExecutor())
    ...     sorted(p.name for p in Path(d).iterdir()), t["seed"].tolist()
    (['chunks', 'manifest.csv', 'results.csv', 'sweep.json'], [0, 1, 2])
    """
    if not isinstance(sweep, Sweep):
        raise TypeError(f"`sweep` must be a Sweep, got {type(sweep).__name__}")
    for name, value in (("workers", workers), ("max_chunks", max_chunks)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int)
                                  or value < 1):  # fmt: skip
            raise ValueError(f"`{name}` must be a positive integer, got {value!r}")
    if executor is not None and workers is not None:
        raise ValueError("give `executor` or `workers`, not both")
    if executor is not None and not isinstance(executor, cf.Executor):
        raise TypeError(f"`executor` must be a concurrent.futures.Executor, "
                        f"got {type(executor).__name__}")  # fmt: skip
    directory = Path(directory)
    sweep.check()
    _prepare(sweep, directory)
    chunks = sweep.chunks()
    todo = list(missing_chunks(sweep, directory))
    if max_chunks is not None:
        todo = todo[:max_chunks]
    own = executor is None and bool(todo)
    if own:
        executor = cf.ProcessPoolExecutor(max_workers=workers or os.cpu_count() or 1,
                                          initializer=_ignore_sigint)  # fmt: skip
    bar = None
    if progress:
        from tqdm import tqdm

        done_runs = sweep.n_runs - sum(len(c.seeds) for c in missing_chunks(sweep, directory))
        bar = tqdm(total=done_runs + sum(len(c.seeds) for c in todo), initial=done_runs,
                   unit="run", file=sys.stderr,
                   dynamic_ncols=True, desc=sweep.name or "sweep")  # fmt: skip
    futures, finished, saved = {}, queue.SimpleQueue(), set()

    def save(future, *, strict=True):
        chunk = futures[future]
        saved.add(future)
        if not strict and (future.cancelled() or future.exception() is not None):
            return
        _save(directory, chunk, future)
        if bar is not None:
            bar.update(len(chunk.seeds))

    try:
        for chunk in todo:  # save what is finished as we go (all of it, in process)
            future = executor.submit(run_chunk, chunk)
            futures[future] = chunk
            future.add_done_callback(finished.put)
            while not finished.empty():
                save(finished.get())
        while len(saved) < len(futures):
            with contextlib.suppress(queue.Empty):
                save(finished.get(timeout=0.2))
    except BaseException:
        for future in futures:
            future.cancel()
        if own:
            executor.shutdown(wait=True, cancel_futures=True)
        for future in futures:  # keep what finished meanwhile
            if future not in saved and future.done():
                save(future, strict=False)
        raise
    finally:
        if bar is not None:
            bar.close()
        if own:
            executor.shutdown(wait=True, cancel_futures=True)
    if not missing_chunks(sweep, directory):
        _write_atomically(directory / "results.csv", _combined(directory, chunks))
    return load_results(directory)


def missing_chunks(sweep, directory) -> tuple[Chunk, ...]:
    """Return the chunks of a sweep that have no file in a sweep folder yet, in order.

    Parameters
    ----------
    sweep : Sweep
        The sweep.
    directory : str or os.PathLike
        Its folder (it need not exist: then every chunk is missing).

    Returns
    -------
    tuple of Chunk
        The chunks :func:`run_sweep` would run.

    Examples
    --------
    >>> c = ScenarioConfig(env="open", leader="it2", follower="it2")
    >>> len(missing_chunks(Sweep(configs=(c,), seeds=(0, 1, 2), chunk_size=2), "nowhere"))
    2
    """
    folder = Path(directory) / "chunks"
    return tuple(c for c in sweep.chunks() if not (folder / f"{c.key}.csv").exists())


def _save(directory, chunk, future) -> None:
    path = directory / "chunks" / f"{chunk.key}.csv"
    if path.exists():
        return
    try:
        rows = future.result()
    except Exception as err:
        seeds = f"{chunk.seeds[0]}..{chunk.seeds[-1]}"
        err.add_note(f"in chunk {chunk.index} (config {chunk.config_index}, seeds {seeds}; "
                     f"numbered as in manifest.csv)")  # fmt: skip
        raise
    _write_atomically(path, _csv(rows))


def _combined(directory, chunks) -> str:
    parts = []
    for i, chunk in enumerate(chunks):
        text = (directory / "chunks" / f"{chunk.key}.csv").read_text()
        parts.append(text if i == 0 else text.split("\n", 1)[1])
    return "".join(parts)


def read_manifest(directory) -> pd.DataFrame:
    """Read a sweep folder's manifest: its chunks, in order, and which are finished.

    Parameters
    ----------
    directory : str or os.PathLike
        A folder written by :func:`run_sweep`.

    Returns
    -------
    pandas.DataFrame
        One row per chunk: ``chunk``, ``key`` (the hash of its configuration and seeds),
        ``config``, ``first_seed``, ``last_seed``, ``runs``, ``first_run``, ``file`` (relative
        to the folder) and ``done`` (whether the file exists).

    Raises
    ------
    SweepDirectoryError
        If the folder has no ``manifest.csv`` (a ValueError).

    Examples
    --------
    >>> try:
    ...     read_manifest("nowhere")
    ... except SweepDirectoryError as err:
    ...     print(err)
    `directory` 'nowhere' is not a sweep folder (no manifest.csv)
    """
    directory = Path(directory)
    path = directory / "manifest.csv"
    if not path.is_file():
        raise SweepDirectoryError(f"`directory` {str(directory)!r} is not a sweep folder "
                                  f"(no manifest.csv)")  # fmt: skip
    manifest = pd.read_csv(path, dtype={"key": str})
    manifest["done"] = [(directory / f).is_file() for f in manifest["file"]]
    return manifest


def load_results(directory) -> pd.DataFrame:
    """Read a sweep folder's table: its finished rows, in the sweep's order.

    Parameters
    ----------
    directory : str or os.PathLike
        A folder written by :func:`run_sweep`, finished or not.

    Returns
    -------
    pandas.DataFrame
        One row per finished run, with the columns of :data:`RESULT_COLUMNS`, chunks in the
        manifest's order (all of ``results.csv`` when the sweep is complete). Floats are read
        back exactly.

    Raises
    ------
    SweepDirectoryError
        If the folder has no ``manifest.csv`` (a ValueError).

    Examples
    --------
    >>> import tempfile
    >>> c = ScenarioConfig(env="open", leader="it2", follower="it2", t_max=2.0)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     _ = run_sweep(Sweep(configs=(c,), seeds=(0, 1, 2), chunk_size=2), d,
    ...                   executor=InProcessExecutor(), max_chunks=1)
    ...     load_results(d)["seed"].tolist()
    [0, 1]
    """
    directory = Path(directory)
    manifest = read_manifest(directory)
    read = {"keep_default_na": False, "na_values": [""]}
    results = directory / "results.csv"
    if results.is_file():
        return pd.read_csv(results, **read)
    frames = [pd.read_csv(directory / f, **read) for f in manifest["file"][manifest["done"]]]
    if not frames:
        return pd.DataFrame({c: [] for c in RESULT_COLUMNS})
    return pd.concat(frames, ignore_index=True)
