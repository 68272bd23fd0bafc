"""Moved to :mod:`formation.studies.sweep`; this module keeps the old name for one release.

Importing it warns (``DeprecationWarning``); import :mod:`formation.studies.sweep` instead.
"""

import warnings

from formation.studies.sweep import *  # noqa: F403
from formation.studies.sweep import __all__  # noqa: F401

warnings.warn(
    "formation.sweep moved to formation.studies.sweep; the old name goes in the next release",
    DeprecationWarning,
    stacklevel=2,
)
