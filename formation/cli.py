"""Command-line interface: ``python -m formation``.

``python -m formation run --env ENV --leader KIND --follower KIND --out DIR`` runs a batch of
seeded simulations of one scenario (``--formation SHAPE --followers N`` for more robots) and
writes ``DIR/summary.csv`` (one row per run), for a single run ``DIR/trajectory.csv``, and
``DIR/run.json`` (the options that made them). The folder's files appear together or not at
all; a folder that holds another command's outputs is replaced only with ``--replace``. The
same arguments give the same files, byte for byte. A bad argument exits with status 2
and a one-line message naming it; a finished command exits 0 whether or not the robots
succeeded.

``python -m formation sweep CONFIG.toml --out DIR`` runs a sweep (:mod:`formation.studies.sweep`)
on
a local process pool with a progress bar; run again, it finishes the missing chunks. An
interrupted sweep (Ctrl-C) keeps its finished chunks and exits 130. ``python -m formation
plot DIR`` writes a sweep's standard figures into DIR as PNG files. ``python -m formation
grids GRIDS.toml`` runs the robustness grids of a grid file in full and stores their tables
beside it (:mod:`formation.studies.stored`).
"""

import argparse
import contextlib
import io
import json
import math
import os
import sys
from pathlib import Path

from formation._version import __version__
from formation.controllers import FOLLOWER_KINDS, LEADER_KINDS
from formation.fuzzy import RULE_READINGS
from formation.sim.config import SEED_LIMIT, SHAPES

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
        help="environment name (e.g. six-obstacles) or path to a .toml file",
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

    plot = sub.add_parser("plot", help="write a sweep folder's standard figures (PNG)")
    plot.add_argument("directory", type=Path, metavar="DIR", help="sweep folder")
    plot.add_argument(
        "--x",
        default=None,
        metavar="FIELD",
        help="x axis: sensor_noise, sensor_dropout, actuator_noise or fou_scale "
        "(default: the first that varies)",
    )
    plot.set_defaults(subparser=plot)

    grids = sub.add_parser("grids", help="run a grid file's robustness grids in full and store "
                                         "their tables (formation.studies.stored)")  # fmt: skip
    grids.add_argument("config", type=Path, metavar="GRIDS.toml",
                       help="grid file (see data/robustness/grids.toml)")  # fmt: skip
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


#: The files of a run folder; a folder holding anything else is never replaced.
RUN_FILES = ("run.json", "summary.csv", "trajectory.csv")
_RECORDED = ("env", "leader", "follower", "runs", "seed", "sensor_noise", "actuator_noise",
             "leader_fails_at", "leader_failure", "rules", "no_takeover", "t_max", "formation",
             "followers")  # fmt: skip


def _run_options(args) -> dict:
    """What ``run.json`` records: every option but where the files go."""
    return {name: getattr(args, name) for name in _RECORDED}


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
    others = [n for n in names if n not in RUN_FILES]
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


def _run(args, parser) -> int:
    from formation.studies._execution import write_folder_atomically
    from formation.studies.scenario import Scenario

    try:
        scenario = Scenario(
            env=args.env, leader=args.leader, follower=args.follower,
            sensor_noise=args.sensor_noise, actuator_noise=args.actuator_noise,
            leader_fails_at=args.leader_fails_at, leader_failure=args.leader_failure,
            rules=args.rules, takeover=not args.no_takeover, n_followers=args.followers,
            shape=args.formation, t_max=args.t_max,
        )  # fmt: skip
    except (TypeError, ValueError) as err:  # the same message as sweep files and the API
        parser.error(_scenario_error(err))
    if args.seed + args.runs > SEED_LIMIT:
        parser.error(f"argument --runs: seeds {args.seed}..{args.seed + args.runs - 1} go "
                     "beyond 2**63 - 1")  # fmt: skip
    options = _run_options(args)
    _check_out(args, parser, options)
    try:
        result = scenario.run(range(args.seed, args.seed + args.runs), record=args.runs == 1)
    except ValueError as err:  # a malformed environment file, or a bad combination
        if "`start_poses`" in str(err):  # the formation does not fit the world at its start
            parser.error(f"argument --followers: the {args.formation} of {args.followers} "
                         f"does not fit {args.env!r}: {err}")  # fmt: skip
        # the limits of a run and a batch (Scenario.run checks them before anything runs)
        parser.error(f"argument --env: {err}" if ".toml" in str(err) else _scenario_error(err))
    out = args.out

    def csv(frame):
        return frame.to_csv(index=False, lineterminator="\n")

    files = {"summary.csv": csv(result.summary())}
    if args.runs == 1:
        files["trajectory.csv"] = csv(result.trajectory(0))
    record = {"command": "python -m formation run", "formation": __version__,
              "options": options, "files": sorted(files)}  # fmt: skip
    files["run.json"] = json.dumps(record, indent=1) + "\n"
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        write_folder_atomically(out, files)
    except OSError as err:
        parser.error(f"argument --out: cannot write to {str(out)!r}: {err.strerror or err}")
    s = result.summary()
    print(f"{args.runs} run(s) of {args.env}: {int(s.arrived.sum())} reached the target; "
          f"wrote {out / 'summary.csv'}")  # fmt: skip
    return 0


def _one_line(err) -> str:
    return " ".join(str(err).split())


def _sweep(args, parser) -> int:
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


def _plot(args, parser) -> int:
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


def _grids(args, parser) -> int:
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
        paths = compute_grids(args.config, names=args.only, out=args.out, executor=pool,
                              progress=not args.no_progress)  # fmt: skip
    except KeyboardInterrupt:
        print("interrupted: the grids written before are kept; the one running is not",
              file=sys.stderr)  # fmt: skip
        return 130
    except OSError as err:
        parser.error(f"argument --out: cannot write the tables: {err.strerror}")
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)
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
        0 when the command finished (whatever the robots did), 130 when interrupted (Ctrl-C;
        no output file is left half-written); a bad argument exits with 2 and one line on
        stderr naming it.
    """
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
