"""Moved to :mod:`formation.studies.scenario`; this module keeps the old name for one release.

Importing it warns (``DeprecationWarning``); import :mod:`formation.studies.scenario` instead.
"""

import warnings

from formation.studies.scenario import *  # noqa: F403

# The result type's old name:
from formation.studies.scenario import ScenarioResult as Scenario  # noqa: F401
from formation.studies.scenario import __all__  # noqa: F401

warnings.warn(
    "formation.experiments moved to formation.studies.scenario; the old name goes in the next "
    "release",
    DeprecationWarning,
    stacklevel=2,
)
