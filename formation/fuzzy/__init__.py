"""Interval type-2 fuzzy logic: sets, inference, type reduction, systems (Eqs 17-23 of [1]_).

One module per concept: ``sets`` (membership functions), ``inference`` (t-norms, firing
intervals), ``reduction`` (type reduction, centroids, defuzzification), ``systems`` (rule
tables, the type-1 and interval type-2 systems) and ``paper`` (the paper's controllers). This
module re-exports their public names.

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
"""

from formation.fuzzy.inference import T_NORMS, firing_interval, t_norm
from formation.fuzzy.paper import (
    FORMATION_KINDS,
    PAPER_KINDS,
    PARAMETERS_PATH,
    RULE_READINGS,
    formation_flc,
    formation_parameters,
    paper_flc,
    paper_parameters,
    paper_rules,
)
from formation.fuzzy.reduction import (
    CENTROID_METHODS,
    TYPE_REDUCTION_METHODS,
    centroid,
    karnik_mendel_trace,
    midpoint,
    nie_tan,
    type_reduce,
    uncertainty_bounds,
    wu_mendel,
)
from formation.fuzzy.sets import (
    FuzzySet,
    GaussianSet,
    IT2GaussianSet,
    IT2GaussianStdSet,
    IT2TrapezoidalSet,
    IT2TriangularSet,
    TrapezoidalSet,
    TriangularSet,
    gaussian,
    trapezoidal,
    triangular,
)
from formation.fuzzy.systems import (
    ANY,
    DEFUZZIFIERS,
    OUT_OF_DOMAIN,
    InputVariable,
    IT2System,
    OutputVariable,
    RuleTable,
    T1System,
    control_surface,
)

__all__ = [
    "ANY",
    "CENTROID_METHODS",
    "DEFUZZIFIERS",
    "FORMATION_KINDS",
    "OUT_OF_DOMAIN",
    "PAPER_KINDS",
    "PARAMETERS_PATH",
    "RULE_READINGS",
    "TYPE_REDUCTION_METHODS",
    "T_NORMS",
    "FuzzySet",
    "GaussianSet",
    "IT2GaussianSet",
    "IT2GaussianStdSet",
    "IT2System",
    "IT2TrapezoidalSet",
    "IT2TriangularSet",
    "InputVariable",
    "OutputVariable",
    "RuleTable",
    "T1System",
    "TrapezoidalSet",
    "TriangularSet",
    "centroid",
    "control_surface",
    "firing_interval",
    "formation_flc",
    "formation_parameters",
    "gaussian",
    "karnik_mendel_trace",
    "midpoint",
    "nie_tan",
    "paper_flc",
    "paper_parameters",
    "paper_rules",
    "t_norm",
    "trapezoidal",
    "triangular",
    "type_reduce",
    "uncertainty_bounds",
    "wu_mendel",
]
