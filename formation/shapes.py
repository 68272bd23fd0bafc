"""Moved to :mod:`formation.sim.config` (the shapes), :mod:`formation.world.files` (the large
fields) and :mod:`formation.studies.formations` (driving them); this module keeps the old names
for one release.

Importing it warns (``DeprecationWarning``).
"""

import warnings

from formation.sim.config import SHAPES, V_HALF_ANGLE_RAD, formation_shape, shape_layout
from formation.studies.formations import link_changes, run_shapes
from formation.world.files import FIELD_WORLDS, field_world

__all__ = ["FIELD_WORLDS", "SHAPES", "V_HALF_ANGLE_RAD", "field_world", "formation_shape",
           "link_changes", "run_shapes", "shape_layout"]  # fmt: skip

warnings.warn("formation.shapes moved to formation.sim, formation.world and "
              "formation.studies.formations; the old name goes in the next release",
              DeprecationWarning, stacklevel=2)  # fmt: skip
