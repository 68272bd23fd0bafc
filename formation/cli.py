"""Command-line interface: ``python -m formation``.

Subcommands are added by the issues that build what they run; for now the interface only
reports the version.
"""

import argparse
import sys

from formation import __version__


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``python -m formation``."""
    parser = argparse.ArgumentParser(
        prog="python -m formation",
        description="Leader-follower formation control with interval type-2 fuzzy logic.",
    )
    parser.add_argument("--version", action="version", version=f"formation {__version__}")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line and return its exit status.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name; ``sys.argv[1:]`` when omitted.

    Returns
    -------
    int
        0 on success; argparse exits with 2 on a bad argument.
    """
    parser = build_parser()
    parser.parse_args(sys.argv[1:] if argv is None else argv)
    parser.print_help()
    return 0
