"""Moved to :mod:`formation.studies.bench`; this module keeps the old name for one release.

Importing it warns (``DeprecationWarning``); import :mod:`formation.studies.bench` instead.
"""

import warnings

from formation.studies.bench import *  # noqa: F403
from formation.studies.bench import __all__  # noqa: F401

warnings.warn(
    "formation.bench moved to formation.studies.bench; the old name goes in the next release",
    DeprecationWarning,
    stacklevel=2,
)
