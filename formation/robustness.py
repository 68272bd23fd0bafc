"""Moved to :mod:`formation.studies.robustness`; this module keeps the old name for one release.

Importing it warns (``DeprecationWarning``); import :mod:`formation.studies.robustness` instead.
"""

import warnings

from formation.studies.robustness import *  # noqa: F403
from formation.studies.robustness import __all__  # noqa: F401

warnings.warn(
    "formation.robustness moved to formation.studies.robustness; the old name goes in the next "
    "release",
    DeprecationWarning,
    stacklevel=2,
)
