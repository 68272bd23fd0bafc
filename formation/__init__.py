"""Open reproduction of IT2 fuzzy leader-follower formation control.

The package follows the paper's sections: ``constants`` (the paper's numbers), ``numerics``
and ``stats`` (maths), ``kinematics`` (Eqs 1-16), ``fuzzy`` (Eqs 17-23, Table 1), ``world`` and
``sensors`` (Section 4's environments), ``sim`` (the batched simulator) and ``controllers``,
``metrics``, ``studies`` (scenarios, Monte Carlo sweeps and the robustness study), ``plotting``
and ``cli``; ``ARCHITECTURE.md`` at the repository's root says what lives where. This module
re-exports the rooms and does nothing else: each is imported when first used, so that
``import formation`` stays fast.
"""

import importlib

from formation._version import __version__

#: The rooms, imported on first access (``formation.sim``...).
_ROOMS = ("constants", "controllers", "faults", "fuzzy", "kinematics", "metrics", "numerics",
          "plotting", "sensors", "sim", "stats", "studies", "world")  # fmt: skip
#: Old names of rooms that moved, kept for one release (importing one warns).
_MOVED = ("bench", "experiments", "limits", "robustness", "shapes", "stored", "sweep")

__all__ = ["__version__", *sorted(_ROOMS)]


def __getattr__(name):
    if name in _ROOMS or name in _MOVED:
        return importlib.import_module(f"formation.{name}")
    raise AttributeError(f"module 'formation' has no attribute {name!r}")


def __dir__():
    return __all__
