"""Studies: scenarios, the Monte Carlo engine, and the book's studies built on them.

Rooms: :mod:`~formation.studies.scenario` (:class:`~formation.studies.scenario.Scenario`, the one
description of what to run, and running it), :mod:`~formation.studies.sweep` (the one Monte
Carlo engine: cells, batches, executors, resumable sweeps), :mod:`~formation.studies.robustness`
(grids of paired runs and the paper's claims as tests), :mod:`~formation.studies.table2` (Table 2),
:mod:`~formation.studies.stored` (stored grids, re-checked), :mod:`~formation.studies.bench`
(speed), :mod:`~formation.studies.limits` (the limits chapter's tables),
:mod:`~formation.studies.formations` (formations of several robots) and
:mod:`~formation.studies.benchmark` (the world benchmark: design and test worlds, one run per
world, tables and paired tests with the world as the unit) and :mod:`~formation.studies.claims`
(the paper's claims tested on the benchmark). Each is imported when first used.
"""

import importlib

_ROOMS = ("bench", "benchmark", "claims", "formations", "limits", "robustness", "scenario",
          "stored", "sweep", "table2")  # fmt: skip

__all__ = list(_ROOMS)


def __getattr__(name):
    if name in _ROOMS:
        return importlib.import_module(f"formation.studies.{name}")
    raise AttributeError(f"module 'formation.studies' has no attribute {name!r}")


def __dir__():
    return __all__
