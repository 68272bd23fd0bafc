"""Open reproduction of IT2 fuzzy leader-follower formation control.

The package follows the paper's sections: ``constants`` (the paper's numbers), and, as they
land, ``kinematics`` (Eqs 1-16), ``fuzzy`` (Eqs 17-23, Table 1), ``world`` and ``sensors``
(Section 4's environments), ``sim``, ``controllers``, ``metrics``, ``sweep``, ``plotting``
and ``cli``.
This module re-exports the public names and does nothing else.
"""

from formation import (
    constants,
    controllers,
    experiments,
    faults,
    fuzzy,
    kinematics,
    metrics,
    sensors,
    shapes,
    sim,
    sweep,
    world,
)

__all__ = [
    "__version__",
    "constants",
    "controllers",
    "experiments",
    "faults",
    "fuzzy",
    "kinematics",
    "metrics",
    "sensors",
    "shapes",
    "sim",
    "sweep",
    "world",
]
__version__ = "0.1.0"
