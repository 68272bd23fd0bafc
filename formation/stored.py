"""Moved to :mod:`formation.studies.stored`; this module keeps the old name for one release.

Importing it warns (``DeprecationWarning``); import :mod:`formation.studies.stored` instead.
"""

import warnings

from formation.studies.stored import *  # noqa: F403
from formation.studies.stored import __all__  # noqa: F401

warnings.warn(
    "formation.stored moved to formation.studies.stored; the old name goes in the next release",
    DeprecationWarning,
    stacklevel=2,
)
