"""Command-line interface: ``python -m formation``.

``python -m formation run --env ENV --leader KIND --follower KIND --out DIR`` runs a batch of
seeded simulations of one scenario (``--formation SHAPE --followers N`` for more robots) and
writes ``DIR/summary.csv`` (one row per run), for a single run ``DIR/trajectory.csv``, and
``DIR/run.json`` (the options that made them). The folder's files appear together or not at
all; a folder that holds another command's outputs is replaced only with ``--replace``. The
same arguments give the same files, byte for byte. A bad argument exits with status 2
and a one-line message naming it; a finished command exits 0 whether or not the robots
succeeded.

Beside every table it writes (``summary.csv``, ``trajectory.csv``, a sweep's
``results.csv``) the command line writes ``columns.csv``: each column's file, name, unit and
meaning, from :data:`formation.studies.scenario.COLUMN_DESCRIPTIONS`.

``python -m formation sweep CONFIG.toml --out DIR`` runs a sweep (:mod:`formation.studies.sweep`)
on a local process pool with a progress bar; run again, it finishes the missing chunks. An
interrupted sweep (Ctrl-C) keeps its finished chunks and exits 130. ``python -m formation
plot DIR`` draws a folder: a sweep folder's standard figures, or one run of a run folder
(``--run K``) as ``DIR/plot-run-K.png``; ``python -m formation animate DIR`` writes a run
of a run folder as an animated GIF (or HTML), ``DIR/animation-run-K.gif``. Both re-simulate
the run from ``run.json``'s options (the same options give the same bytes) and refuse to
draw when the result differs from the tables stored beside it. ``python -m formation
worlds`` lists the worlds and ``python -m formation worlds NAME --out FILE.png`` draws one;
``python -m formation worlds --generate LEVEL --seed N --out FILE.toml`` writes a generated
world (:mod:`formation.world.procedural`; ``--env procedural:LEVEL:N`` runs the same world).
``python -m formation grids GRIDS.toml`` runs the grids of a grid file in full (robustness
grids, or the world benchmark's: ``data/benchmark/benchmark.toml``) and stores their tables
beside it (:mod:`formation.studies.stored`).
"""

import argparse
import contextlib
import io
import json
import math
import os
import re
import signal
import sys
import threading
from pathlib import Path

from formation._choices import (
    FOLLOWER_KINDS,
    LEADER_KINDS,
    LEVEL_NAMES,
    RULE_READINGS,
    SEED_LIMIT,
    SHAPES,
    SPEC_PREFIX,
)
from formation._data import data_names, data_path
from formation._version import __version__

__all__ = ["build_parser", "main", "run_in_process"]


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr, exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _integer(text, *, minimum, what):
    """``text`` as an int of at least ``minimum``; else an argparse error saying ``what``."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}") from None
    if value < minimum:
        raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}")
    return value


def _positive_int(text):
    return _integer(text, minimum=1, what="a positive integer")


def _non_negative_int(text):
    return _integer(text, minimum=0, what="a non-negative integer")


def _seed(text):
    value = _integer(text, minimum=0, what="a non-negative integer")
    if value >= SEED_LIMIT:
        raise argparse.ArgumentTypeError(f"must be below 2**63, got {text!r}")
    return value


def _out_folder(text):
    if not text.strip():
        raise argparse.ArgumentTypeError("must name a folder, got ''")
    return Path(text)


def _out_file(text):
    if not text.strip():
        raise argparse.ArgumentTypeError("must name a file, got ''")
    return Path(text)


def _non_negative(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number >= 0, got {text!r}") from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text!r}")
    return value


def _positive(text):
    value = _non_negative(text)
    if value == 0:
        raise argparse.ArgumentTypeError(f"must be a number > 0, got {text!r}")
    return value


def _bounded_int(low, high):
    """An argparse type: an int in [low, high]."""

    def check(text):
        value = _integer(text, minimum=low, what=f"an integer from {low} to {high}")
        if value > high:
            raise argparse.ArgumentTypeError(f"must be an integer from {low} to {high}, "
                                             f"got {text!r}")  # fmt: skip
        return value

    return check


def _known_worlds() -> str:
    try:
        return ", ".join(data_names("environments"))  # world_names(), without the engine
    except OSError:  # the data folder is unreadable: `worlds` will say so
        return "see python -m formation worlds"


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``python -m formation``."""
    parser = _Parser(
        prog="python -m formation",
        description="Leader-follower formation control with interval type-2 fuzzy logic.",
    )
    parser.add_argument("--version", action="version", version=f"formation {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    run = sub.add_parser("run", help="simulate one scenario for a batch of seeds")
    run.add_argument(
        "--env",
        required=True,
        help=f"world name ({_known_worlds()}; python -m formation worlds describes them), "
        "path to a .toml world file, or a generated world procedural:LEVEL:SEED (LEVEL one of "
        f"{', '.join(LEVEL_NAMES)})",
    )
    run.add_argument("--leader", required=True, choices=LEADER_KINDS, help="leader controller")
    run.add_argument(
        "--follower", required=True, choices=FOLLOWER_KINDS, help="follower controller"
    )
    run.add_argument("--out", required=True, type=_out_folder,
                     help="output folder (created; see --replace)")  # fmt: skip
    run.add_argument("--replace", action="store_true",
                     help="replace an output folder that holds another run's outputs")  # fmt: skip
    run.add_argument(
        "--runs", type=_positive_int, default=1, help="batched runs, seeds S..S+R-1 (default 1)"
    )
    run.add_argument("--seed", type=_seed, default=0, help="first seed S (default 0)")
    run.add_argument(
        "--sensor-noise",
        type=_non_negative,
        default=0.0,
        metavar="SIGMA_PX",
        help="Gaussian noise on range readings, px (default 0)",
    )
    run.add_argument(
        "--actuator-noise",
        type=_non_negative,
        default=0.0,
        metavar="FRACTION",
        help="relative actuator noise (default 0)",
    )
    run.add_argument(
        "--leader-fails-at",
        type=_non_negative,
        default=None,
        metavar="SECONDS",
        help="the leader fails (stops) at this time",
    )
    run.add_argument(
        "--leader-failure",
        choices=("stop", "disappear"),
        default="stop",
        help="what a failed leader does (default stop)",
    )
    run.add_argument(
        "--rules",
        choices=RULE_READINGS,
        default="corrected",
        help="reading of Table 1 (default corrected; see the errata)",
    )
    run.add_argument(
        "--no-takeover", action="store_true", help="followers never take over from a failed leader"
    )
    run.add_argument("--t-max", type=_positive, default=300.0, metavar="SECONDS",
                     help="time limit of a run (default 300)")  # fmt: skip
    run.add_argument("--formation", choices=SHAPES, default="column", metavar="SHAPE",
                     help=f"formation, one of {', '.join(SHAPES)} (default column)")  # fmt: skip
    run.add_argument("--followers", type=_non_negative_int, default=1, metavar="N",
                     help="number of followers (default 1)")  # fmt: skip
    run.add_argument("--no-progress", action="store_true",
                     help="no progress bar (none off a terminal either)")  # fmt: skip
    run.set_defaults(subparser=run)

    sweep = sub.add_parser("sweep", help="run a sweep file's configurations by seeds, resumably")
    sweep.add_argument(
        "config",
        type=Path,
        metavar="CONFIG.toml",
        help="sweep file (see data/sweeps/example.toml)",
    )
    sweep.add_argument(
        "--out",
        required=True,
        type=Path,
        help="sweep folder (created; rerun with the same folder to resume)",
    )
    sweep.add_argument(
        "--workers",
        type=_positive_int,
        default=None,
        metavar="N",
        help="worker processes (default: the number of CPUs; 1: in this process)",
    )
    sweep.add_argument(
        "--max-chunks",
        type=_positive_int,
        default=None,
        metavar="N",
        help="run at most N of the missing chunks, then stop",
    )
    sweep.add_argument("--no-progress", action="store_true", help="no progress bar")
    sweep.set_defaults(subparser=sweep)

    plot = sub.add_parser("plot", help="draw a run folder's run, or a sweep folder's standard "
                                       "figures (PNG, written into the folder)")  # fmt: skip
    plot.add_argument("directory", type=Path, metavar="DIR",
                      help="a run folder (of `run`) or a sweep folder (of `sweep`)")  # fmt: skip
    plot.add_argument(
        "--x",
        default=None,
        metavar="FIELD",
        help="sweep folder: x axis, sensor_noise, sensor_dropout, actuator_noise or fou_scale "
        "(default: the first that varies)",
    )
    plot.add_argument("--run", type=_non_negative_int, default=0, metavar="K",
                      help="run folder: which run of the batch (default 0); re-simulated from "
                           "run.json's options")  # fmt: skip
    plot.add_argument("--every", type=_non_negative_int, default=40, metavar="N",
                      help="run folder: draw the robots on their paths every N samples "
                           "(default 40; 0: none)")  # fmt: skip
    plot.set_defaults(subparser=plot)

    animate = sub.add_parser("animate", help="animate a run folder's run (GIF or HTML, "
                                             "written into the folder)")  # fmt: skip
    animate.add_argument("directory", type=Path, metavar="DIR", help="a run folder (of `run`)")
    animate.add_argument("--run", type=_non_negative_int, default=0, metavar="K",
                         help="which run of the batch (default 0); re-simulated from "
                              "run.json's options")  # fmt: skip
    animate.add_argument("--frames", type=_bounded_int(2, 600), default=80, metavar="N",
                         help="frames, spread over the run (2-600, default 80)")  # fmt: skip
    animate.add_argument("--fps", type=_bounded_int(1, 50), default=10,
                         help="frames per second when played (1-50, default 10)")  # fmt: skip
    animate.add_argument("--dpi", type=_bounded_int(30, 200), default=100,
                         help="resolution: the frames are 5 x dpi pixels wide (30-200, "
                              "default 100)")  # fmt: skip
    animate.add_argument("--format", choices=("gif", "html"), default="gif",
                         help="gif (any image viewer or browser) or html (a player page, no "
                              "network; default gif)")  # fmt: skip
    animate.add_argument("--no-beams", action="store_true",
                         help="do not draw the range sensors' readings")  # fmt: skip
    animate.set_defaults(subparser=animate)

    worlds = sub.add_parser("worlds", help="list the worlds, draw one (--out FILE.png) or write "
                                           "it as a world file (--out FILE.toml)")  # fmt: skip
    worlds.add_argument("name", nargs="?", default=None, metavar="NAME",
                        help="a world's name, a .toml world file or a generated world "
                             "procedural:LEVEL:SEED: describe it (and draw or write it with "
                             "--out)")  # fmt: skip
    worlds.add_argument("--generate", default=None, metavar="LEVEL",
                        help="instead of NAME, generate a world of this level "
                             f"({', '.join(LEVEL_NAMES)}; formation.world.procedural) from "
                             "--seed")  # fmt: skip
    worlds.add_argument("--seed", type=_bounded_int(0, 2**63 - 1), default=None,
                        help="with --generate: the world's seed (default 0)")  # fmt: skip
    worlds.add_argument("--out", type=_out_file, default=None, metavar="FILE",
                        help="FILE.png: draw the world, its robots at their start and their "
                             "sensors' readings; FILE.toml: write the world in the world "
                             "file format (python -m formation run --env FILE.toml runs "
                             "it)")  # fmt: skip
    worlds.set_defaults(subparser=worlds)

    grids = sub.add_parser("grids", help="run a grid file's grids (robustness or world "
                                         "benchmark) in full and store their tables "
                                         "(formation.studies.stored)")  # fmt: skip
    grids.add_argument("config", type=Path, metavar="GRIDS.toml",
                       help="grid file (see data/robustness/grids.toml and "
                            "data/benchmark/benchmark.toml)")  # fmt: skip
    grids.add_argument("--only", action="append", default=None, metavar="NAME",
                       help="run this grid only (repeatable; default: every grid)")  # fmt: skip
    grids.add_argument("--out", type=Path, default=None,
                       help="folder of the tables (default: the grid file's)")  # fmt: skip
    grids.add_argument("--workers", type=_positive_int, default=None, metavar="N",
                       help="worker processes (default: the number of CPUs; 1: in this "
                            "process)")  # fmt: skip
    grids.add_argument("--no-progress", action="store_true", help="no progress bar")
    grids.set_defaults(subparser=grids)
    return parser


#: The command line's option for each field of a scenario (its messages name the field).
_OPTIONS = {"env": "--env", "leader": "--leader", "follower": "--follower",
            "sensor_noise": "--sensor-noise", "actuator_noise": "--actuator-noise",
            "leader_fails_at": "--leader-fails-at", "leader_failure": "--leader-failure",
            "rules": "--rules", "n_followers": "--followers", "shape": "--formation",
            "t_max": "--t-max", "seeds": "--runs"}  # fmt: skip


def _scenario_error(err) -> str:
    """A Scenario's error as the command line's: ``argument --option: <the same message>``."""
    text = _one_line(err)
    for field, option in _OPTIONS.items():
        if text.startswith(f"`{field}`"):
            return f"argument {option}: {text}"
    return text


#: The files ``run`` writes into a run folder (together, in one step).
RUN_FILES = ("run.json", "summary.csv", "trajectory.csv", "columns.csv")
#: What ``plot`` and ``animate`` add to a run folder, for its run K; ``run`` replaces them with
#: the rest (a drawing of another run's outputs would be stale).
_DRAWN = re.compile(r"(plot-run-\d+\.png|animation-run-\d+\.(gif|html))")
_RECORDED = ("env", "leader", "follower", "runs", "seed", "sensor_noise", "actuator_noise",
             "leader_fails_at", "leader_failure", "rules", "no_takeover", "t_max", "formation",
             "followers")  # fmt: skip


def _in_run_folder(name) -> bool:
    """Whether a file of this name belongs in a run folder (the folder stays replaceable)."""
    return name in RUN_FILES or _DRAWN.fullmatch(name) is not None


def _run_options(args) -> dict:
    """What ``run.json`` records: every option but where the files go."""
    return {name: getattr(args, name) for name in _RECORDED}


def _scenario(options, parser, where=""):
    """The Scenario of ``run``'s options; a bad one is a one-line error (after ``where``)."""
    from formation.studies.scenario import Scenario

    o = options
    try:
        return Scenario(
            env=o["env"], leader=o["leader"], follower=o["follower"],
            sensor_noise=o["sensor_noise"], actuator_noise=o["actuator_noise"],
            leader_fails_at=o["leader_fails_at"], leader_failure=o["leader_failure"],
            rules=o["rules"], takeover=not o["no_takeover"], n_followers=o["followers"],
            shape=o["formation"], t_max=o["t_max"],
        )  # fmt: skip
    except (TypeError, ValueError) as err:  # the same message as sweep files and the API
        parser.error(where + _scenario_error(err))


def _simulate(scenario, options, parser, seeds, *, record, where="", on_step=None):
    """``scenario.run(seeds)``; a refusal is a one-line error naming the option."""
    try:
        return scenario.run(seeds, record=record, on_step=on_step)
    except ValueError as err:  # a malformed environment file, or a bad combination
        if "`start_poses`" in str(err):  # the formation does not fit the world at its start
            shape, n, env = options["formation"], options["followers"], options["env"]
            parser.error(f"{where}argument --followers: the {shape} of {n} does not fit "
                         f"{env!r}: {err}")  # fmt: skip
        # the limits of a run and a batch (Scenario.run checks them before anything runs)
        text = f"argument --env: {err}" if ".toml" in str(err) else _scenario_error(err)
        parser.error(where + text)


def _csv(frame) -> str:
    return frame.to_csv(index=False, lineterminator="\n")


def _columns_csv(columns) -> str:
    """``columns.csv``: the file, name, unit and meaning of every column of every file.

    ``columns`` maps a file's name to its columns, in order.
    """
    import pandas as pd

    from formation.studies.scenario import describe_columns

    return _csv(pd.concat([describe_columns(c, file=name) for name, c in columns.items()],
                          ignore_index=True))  # fmt: skip


def _check_out(args, parser, options):
    """Refuse an --out we may not write or may not replace, before anything runs."""
    out = args.out
    existing = out
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if existing != out and not (existing.is_dir() and os.access(existing, os.W_OK)):
        parser.error(f"argument --out: cannot create a folder under {str(existing)!r}")
    if not out.exists():
        return
    if not out.is_dir() or out.is_symlink():
        parser.error(f"argument --out: {str(out)!r} exists and is not a folder")
    if not os.access(out.parent, os.W_OK):
        parser.error(f"argument --out: cannot replace {str(out)!r}: its parent is not writable")
    names = sorted(p.name for p in out.iterdir())
    if not names:
        return
    others = [n for n in names if not _in_run_folder(n)]
    if others:
        parser.error(f"argument --out: {str(out)!r} holds files that are not a run's outputs "
                     f"({', '.join(others[:3])}{', ...' if len(others) > 3 else ''}); "
                     "choose another folder")  # fmt: skip
    try:
        before = json.loads((out / "run.json").read_text()).get("options")
    except (OSError, ValueError, AttributeError):
        before = None
    if before != json.loads(json.dumps(options)) and not args.replace:
        what = (
            "another run's outputs" if before is not None else "a run's outputs of unknown options"
        )
        parser.error(f"argument --out: {str(out)!r} holds {what}; pass --replace to replace them")


def _step_bar(args, scenario):
    """A progress bar over control steps on stderr when it is a terminal (None otherwise)."""
    if args.no_progress or not sys.stderr.isatty():
        return None
    try:
        n_steps = scenario.sim_config().n_steps_max
    except ValueError:  # too long a run: Scenario.run refuses it, naming the option
        return None
    from tqdm import tqdm  # a display, imported only when one is shown

    return tqdm(total=n_steps, unit="step", file=sys.stderr, dynamic_ncols=True,
                desc=f"{args.runs} run(s)", leave=False)  # fmt: skip


def _run(args, parser) -> int:
    from formation.studies._execution import write_folder_atomically

    options = _run_options(args)
    scenario = _scenario(options, parser)
    if args.seed + args.runs > SEED_LIMIT:
        parser.error(f"argument --runs: seeds {args.seed}..{args.seed + args.runs - 1} go "
                     "beyond 2**63 - 1")  # fmt: skip
    _check_out(args, parser, options)
    bar = _step_bar(args, scenario)
    try:
        result = _simulate(scenario, options, parser, range(args.seed, args.seed + args.runs),
                           record=args.runs == 1,
                           on_step=None if bar is None else lambda k: bar.update())  # fmt: skip
    finally:
        if bar is not None:
            bar.close()
    out = args.out
    tables = {"summary.csv": result.summary()}
    if args.runs == 1:
        tables["trajectory.csv"] = result.trajectory(0)
    files = {name: _csv(table) for name, table in tables.items()}
    files["columns.csv"] = _columns_csv({name: t.columns for name, t in tables.items()})
    record = {"command": "python -m formation run", "formation": __version__,
              "options": options, "files": sorted(files)}  # fmt: skip
    files["run.json"] = json.dumps(record, indent=1) + "\n"
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        write_folder_atomically(out, files)
    except OSError as err:
        parser.error(f"argument --out: cannot write to {str(out)!r}: {err.strerror or err}")
    s = tables["summary.csv"]
    print(f"{args.runs} run(s) of {args.env}: {int(s.arrived.sum())} reached the target; "
          f"wrote {out / 'summary.csv'}")  # fmt: skip
    return 0


def _one_line(err) -> str:
    return " ".join(str(err).split())


def _sweep(args, parser) -> int:
    from formation.studies._execution import WorkerDied
    from formation.studies.sweep import (
        InProcessExecutor,
        SweepDirectoryError,
        load_sweep,
        missing_chunks,
        run_sweep,
    )

    try:
        sweep = load_sweep(args.config)
        sweep.check()
    except ValueError as err:
        parser.error(f"argument CONFIG.toml: {_one_line(err)}")
    total = len(sweep.chunks())
    before = len(missing_chunks(sweep, args.out))
    executor = InProcessExecutor() if args.workers == 1 else None
    workers = None if args.workers == 1 else args.workers
    try:
        run_sweep(sweep, args.out, executor=executor, workers=workers,
                  max_chunks=args.max_chunks, progress=not args.no_progress)  # fmt: skip
    except SweepDirectoryError as err:
        parser.error(f"argument --out: {_one_line(err)}")
    except WorkerDied as err:
        print(f"{parser.prog}: error: {err}; the chunks saved before are kept, rerun to finish",
              file=sys.stderr)  # fmt: skip
        return 1
    except ValueError as err:  # raised inside a chunk: the message says which
        notes = " ".join(getattr(err, "__notes__", []))
        parser.error(f"argument CONFIG.toml: {_one_line(err)} {notes}".rstrip())
    except OSError as err:
        parser.error(f"argument --out: cannot write into {str(args.out)!r}: {err.strerror}")
    except KeyboardInterrupt:
        left = len(missing_chunks(sweep, args.out))
        print(f"interrupted: {total - left} of {total} chunks are saved in {args.out}; "
              f"rerun the same command to finish", file=sys.stderr)  # fmt: skip
        return 130
    left = len(missing_chunks(sweep, args.out))
    ran = before - left
    done = f"wrote {args.out / 'results.csv'}" if not left else (
        f"{left} chunks still missing: rerun to finish")  # fmt: skip
    print(f"{sweep.n_runs} runs of {len(sweep.configs)} configurations in {total} chunks: "
          f"{ran} ran now, {total - before} were done before; {done}")  # fmt: skip
    return 0


def _folder_kind(directory, parser) -> str:
    """``"run"`` or ``"sweep"``, by the files a folder holds; else a one-line error."""
    if (directory / "manifest.csv").is_file():
        return "sweep"
    if (directory / "run.json").is_file():
        return "run"
    what = "holds neither run.json nor manifest.csv" if directory.is_dir() else "is not a folder"
    parser.error(f"argument DIR: {str(directory)!r} {what}: give a run folder (of `run`) or a "
                 "sweep folder (of `sweep`)")  # fmt: skip


def _replay(directory, run, parser):
    """Run K of a run folder, re-simulated from its run.json and checked against its tables.

    A run is byte-reproducible from its options, so the run is simulated again (seed
    ``seed + K``, alone: a run does not depend on its batch) with its trajectories kept; its
    summary row must be the stored ``summary.csv``'s row K, and for a single run its
    trajectory the stored ``trajectory.csv``, or nothing is drawn.
    """
    from formation._data import read_input
    from formation.studies.scenario import SUMMARY_COLUMNS

    record_path = directory / "run.json"
    try:
        record = json.loads(read_input(record_path, "run record"))
        options = record["options"]
        if set(options) != set(_RECORDED):
            raise ValueError("options")
    except (ValueError, KeyError, TypeError) as err:
        parser.error(f"argument DIR: {str(record_path)!r} is not a run record of `run` "
                     f"({_one_line(err)})")  # fmt: skip
    runs = options["runs"]
    if not (isinstance(runs, int) and 0 <= run < runs):
        parser.error(f"argument --run: must be from 0 to {runs - 1} (the folder holds {runs} "
                     f"run(s)), got {run}")  # fmt: skip
    stale = f"argument DIR: {str(directory)!r}"
    try:
        stored = read_input(directory / "summary.csv", "run summary").decode().splitlines()
        trajectory = directory / "trajectory.csv"
        traj = read_input(trajectory, "trajectory") if trajectory.exists() else None
    except (ValueError, UnicodeDecodeError) as err:
        parser.error(f"{stale}: {_one_line(err)}")
    header = ",".join(SUMMARY_COLUMNS)
    if len(stored) != runs + 1 or stored[0] != header:
        parser.error(f"{stale}: summary.csv is damaged ({max(len(stored) - 1, 0)} row(s) "
                     f"{'under its header' if stored[:1] == [header] else 'and not its header'}"
                     f", where run.json says {runs} run(s)); rerun `run`")  # fmt: skip
    where = f"argument DIR: {str(record_path)!r} holds options that do not run now: "
    scenario = _scenario(options, parser, where)
    result = _simulate(scenario, options, parser, [options["seed"] + run], record=True,
                       where=where)  # fmt: skip
    mine = _csv(result.summary().assign(run=run)).splitlines()
    if stored[0] != mine[0] or stored[run + 1] != mine[1]:
        parser.error(f"{stale}: summary.csv's run {run} is not what run.json's options give "
                     f"now (made by formation {record.get('formation')}, this is "
                     f"{__version__}); rerun `run` with them")  # fmt: skip
    if traj is not None and traj != _csv(result.trajectory(0)).encode():
        parser.error(f"{stale}: trajectory.csv is not what run.json's options give now; rerun "
                     "`run` with them")  # fmt: skip
    return options, result


def _write_into(directory, name, data, parser, option="DIR"):
    """Write one file into a folder atomically; a failure is a one-line error naming ``option``."""
    from formation.studies._execution import write_atomically

    path = directory / name
    try:
        write_atomically(path, data)
    except OSError as err:
        parser.error(f"argument {option}: cannot write {str(path)!r}: {err.strerror or err}")
    return path


def _png(figure) -> bytes:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png")
    return buffer.getvalue()


def _plot(args, parser) -> int:
    if _folder_kind(args.directory, parser) == "sweep":
        return _plot_sweep(args, parser)
    if args.x is not None:
        parser.error("argument --x: only for a sweep folder; this is a run folder")
    from formation.plotting import run_figure

    options, result = _replay(args.directory, args.run, parser)
    path = _write_into(args.directory, f"plot-run-{args.run}.png",
                       _png(run_figure(result, every=args.every)), parser)  # fmt: skip
    s = result.summary().iloc[0]
    print(f"run {args.run} (seed {options['seed'] + args.run}) of {options['env']}: "
          f"{s.outcome} after {s.steps} steps; wrote {path}")  # fmt: skip
    return 0


def _plot_sweep(args, parser) -> int:
    from formation.plotting.sweep import NOISE_AXES, save_sweep_figures
    from formation.studies.sweep import SweepDirectoryError, load_results, read_manifest

    if args.x is not None and args.x not in NOISE_AXES:
        parser.error(f"argument --x: must be one of {', '.join(NOISE_AXES)}, got {args.x!r}")
    try:
        table = load_results(args.directory)
        manifest = read_manifest(args.directory)
    except SweepDirectoryError as err:
        parser.error(f"argument DIR: {_one_line(err)}")
    if table.empty:
        parser.error(f"argument DIR: {str(args.directory)!r} has no finished run yet")
    paths = save_sweep_figures(table, args.directory, x=args.x)
    missing = int((~manifest["done"]).sum())
    note = f" (partial: {missing} of {len(manifest)} chunks missing)" if missing else ""
    print(f"{len(table)} runs{note}: wrote " + ", ".join(str(p) for p in paths))
    return 0


def _animate(args, parser) -> int:
    if _folder_kind(args.directory, parser) != "run":
        parser.error(f"argument DIR: {str(args.directory)!r} is a sweep folder; animate a run "
                     "folder (of `run`)")  # fmt: skip
    from formation.plotting import animate_run, animation_gif, animation_html

    options, result = _replay(args.directory, args.run, parser)
    anim = animate_run(result, frames=args.frames, dpi=args.dpi, interval_ms=1000 / args.fps,
                       beams=not args.no_beams)  # fmt: skip
    if args.format == "gif":
        data = animation_gif(anim, fps=args.fps)
    else:
        data = animation_html(anim)
    path = _write_into(args.directory, f"animation-run-{args.run}.{args.format}", data, parser)
    width, height = (round(v * args.dpi) for v in anim.figure.get_size_inches())
    print(f"run {args.run} (seed {options['seed'] + args.run}) of {options['env']}: "
          f"{len(anim.samples)} frames of {width} x {height} px at {args.fps} per second; "
          f"wrote {path}")  # fmt: skip
    return 0


def _worlds(args, parser) -> int:
    from formation.world import load_world, world_names, world_to_toml

    names = world_names()
    if args.generate is not None:
        if args.name is not None:
            parser.error(f"argument --generate: give NAME or --generate, not both (got NAME "
                         f"{args.name!r})")  # fmt: skip
        if args.generate not in LEVEL_NAMES:
            parser.error(f"argument --generate: must be one of {', '.join(LEVEL_NAMES)}, got "
                         f"{args.generate!r}")  # fmt: skip
        args.name = f"{SPEC_PREFIX}{args.generate}:{0 if args.seed is None else args.seed}"
    elif args.seed is not None:
        parser.error("argument --seed: only with --generate LEVEL")
    if args.name is None:
        if args.out is not None:
            parser.error("argument --out: name the world to draw (python -m formation worlds "
                         "NAME --out FILE.png)")  # fmt: skip
        head = (f"{'world':<16}{'size (px)':>11}{'obstacles':>11}{'walls':>7}  "
                f"{'start (x, y, heading)':<24}target (x, y, radius)")  # fmt: skip
        print("\n".join([head, *(_world_line(load_world(n)) for n in names)]))
        return 0
    if (not args.name.endswith(".toml") and not args.name.startswith(SPEC_PREFIX)
            and args.name not in names):  # fmt: skip
        parser.error(f"argument NAME: must be one of {', '.join(names)} or a .toml "
                     f"world file, got {args.name!r}")  # fmt: skip
    if args.out is not None and args.out.suffix.lower() not in (".png", ".toml"):
        parser.error(f"argument --out: must end in .png or .toml, got {str(args.out)!r}")
    option = "--generate" if args.generate is not None else "NAME"
    try:
        world = load_world(args.name)
    except (ValueError, KeyError, OSError) as err:
        parser.error(f"argument {option}: {_one_line(err)}")
    if args.out is None:
        print(_world_line(world))
        return 0
    if args.out.suffix.lower() == ".toml":
        data = world_to_toml(world).encode()
    else:
        from formation.plotting import world_figure
        from formation.sim import Formation

        starts = Formation.from_world(world, 1).start_poses(world.start)
        data = _png(world_figure(world, poses=starts))
    _write_into(args.out.parent, args.out.name, data, parser, option="--out")
    print(f"{_world_line(world)}\nwrote {args.out}")
    return 0


def _world_line(world) -> str:
    """One line of ``worlds``: name, size, obstacles, walls, start and target."""
    x, y, th = world.start
    tx, ty = world.target
    size = f"{world.width:g} x {world.height:g}"
    n = len(world.polygons) + len(world.circles)
    start = f"({x:g}, {y:g}, {math.degrees(th):g} deg)"
    return (f"{world.name:<16}{size:>11}{n:>11}{len(world.walls):>7}  {start:<24}"
            f"({tx:g}, {ty:g}, {world.target_radius:g})")  # fmt: skip


def _grids(args, parser) -> int:
    from formation.studies._execution import WorkerDied
    from formation.studies.robustness import process_pool
    from formation.studies.stored import compute_grids, load_grids

    try:
        known = load_grids(args.config)
    except ValueError as err:
        parser.error(f"argument GRIDS.toml: {_one_line(err)}")
    for name in args.only or ():
        if name not in known:
            parser.error(f"argument --only: {name!r} is not a grid of {args.config} "
                         f"(its grids: {', '.join(known)})")  # fmt: skip
    if args.out is not None and not args.out.is_dir():
        parser.error(f"argument --out: {str(args.out)!r} is not a folder")
    pool = None if args.workers == 1 else process_pool(args.workers)
    try:
        with pool or contextlib.nullcontext():
            paths = compute_grids(args.config, names=args.only, out=args.out, executor=pool,
                                  progress=not args.no_progress)  # fmt: skip
    except KeyboardInterrupt:
        print("interrupted: the grids written before are kept; the one running is not",
              file=sys.stderr)  # fmt: skip
        return 130
    except OSError as err:
        parser.error(f"argument --out: cannot write the tables: {err.strerror}")
    except WorkerDied as err:
        print(f"{parser.prog}: error: {err}; the grids written before are kept",
              file=sys.stderr)  # fmt: skip
        return 1
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0


def main(argv: list[str] | None = None) -> int:
    """Run the command line and return its exit status.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name; ``sys.argv[1:]`` when omitted.

    Returns
    -------
    int
        0 when the command finished (whatever the robots did), 130 when interrupted (Ctrl-C)
        and 143 when terminated (SIGTERM): no output file is left half-written and no worker
        left running; a bad argument exits with 2 and one line on stderr naming it.
    """
    terminated = []

    def on_sigterm(signum, frame):  # stop as Ctrl-C does: outputs whole, workers stopped
        terminated.append(signum)
        raise KeyboardInterrupt

    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, on_sigterm)
    try:
        code = _main(argv)
        return 143 if terminated and code == 130 else code  # 128 + SIGTERM, as a shell says
    except KeyboardInterrupt:  # elsewhere than a run, sweep or grid: nothing was written
        print("python -m formation: interrupted", file=sys.stderr)
        return 143 if terminated else 130
    except BrokenPipeError:  # the reader went away (``formation worlds | head``): quietly
        with contextlib.suppress(OSError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, as a shell reports a command killed by a closed pipe
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _main(argv):
    try:  # a wrong data folder (FORMATION_DATA) is one line, even for --help
        data_path("environments")
        data_path("fuzzy", "paper_controllers.toml")
    except FileNotFoundError as err:
        print(f"python -m formation: error: {err}", file=sys.stderr)
        return 2
    parser = build_parser()
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if args.command == "run":
        try:
            return _run(args, args.subparser)
        except KeyboardInterrupt:  # nothing half-written is left: every file is renamed in
            print(f"{parser.prog}: interrupted", file=sys.stderr)
            return 130
    if args.command == "sweep":
        return _sweep(args, args.subparser)
    if args.command == "plot":
        return _plot(args, args.subparser)
    if args.command == "animate":
        return _animate(args, args.subparser)
    if args.command == "worlds":
        return _worlds(args, args.subparser)
    if args.command == "grids":
        return _grids(args, args.subparser)
    parser.print_help()
    return 0


def run_in_process(argv: list[str]) -> tuple[int, str]:
    """Run the command line in this process, as a shell would, and capture what it says.

    Parameters
    ----------
    argv : list of str
        Arguments without the program name.

    Returns
    -------
    code : int
        The exit status: :func:`main`'s return value, or the code argparse exits with (2 for
        a bad argument, 0 for ``--help``).
    stderr : str
        Everything written to standard error (standard output is discarded).

    Examples
    --------
    >>> code, err = run_in_process(["run", "--env", "moon"])
    >>> code, err.splitlines()[-1].split(": ", 1)[0]
    (2, 'python -m formation run')
    """
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main(argv)
    except SystemExit as stop:
        code = stop.code
    return code, err.getvalue()
