"""Shared fixtures for the test suite, the hypothesis profile and the property-case count."""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

ROOT = Path(__file__).resolve().parents[1]

# Every hypothesis test runs the same examples on every machine and in every run (CI cannot
# flake on a new draw; no example database replays old failures, so the case count is the
# same each time) and has no deadline (a loaded 2-core machine would trip it). A test's own
# @settings(max_examples=...) keeps these.
settings.register_profile(
    "formation", derandomize=True, database=None, deadline=None, print_blob=True
)
settings.load_profile("formation")

_CASES = pytest.StashKey[dict]()


class CaseCounter:
    """Counts the cases property-based tests check (one hypothesis example may check many)."""

    def __init__(self, counts):
        self.counts = counts

    def add(self, group, n):
        """Record that ``n`` more cases of ``group`` were checked."""
        self.counts[group] = self.counts.get(group, 0) + int(n)

    @property
    def total(self):
        """Cases checked so far, all groups together."""
        return sum(self.counts.values())


def pytest_configure(config):
    config.stash[_CASES] = {}


def pytest_terminal_summary(terminalreporter, config):
    counts = config.stash.get(_CASES, {})
    if counts:
        parts = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
        terminalreporter.write_line(
            f"property-based cases checked: {sum(counts.values())} ({parts})"
        )


@pytest.fixture(scope="session")
def cases(request) -> CaseCounter:
    """The session's property-case counter: ``cases.add("group", n)``."""
    return CaseCounter(request.config.stash[_CASES])


@pytest.fixture
def repo_root() -> Path:
    """The repository's root folder."""
    return ROOT


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded generator: every random test is repeatable."""
    return np.random.default_rng(20261214)
