"""Moved to :mod:`formation.studies.limits`; this module keeps the old name for one release.

Importing it warns (``DeprecationWarning``); import :mod:`formation.studies.limits` instead.
"""

import warnings

from formation.studies.limits import *  # noqa: F403
from formation.studies.limits import __all__  # noqa: F401

warnings.warn(
    "formation.limits moved to formation.studies.limits; the old name goes in the next release",
    DeprecationWarning,
    stacklevel=2,
)
