"""Shared fixtures for the test suite."""

from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def repo_root() -> Path:
    """The repository's root folder."""
    return ROOT


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded generator: every random test is repeatable."""
    return np.random.default_rng(20261214)
