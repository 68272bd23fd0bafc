"""Rule bases and fuzzy systems: a Mamdani type-1 system and an interval type-2 system.

A system is data: input and output variables (a domain and named fuzzy sets each) and a
:class:`RuleTable` whose rows name one antecedent set per input and one consequent set per
output. Everything that does not depend on the input is done once, when the system is built:
each consequent's centroid (on the output's discretised domain), the sorting of the
consequents, and the linear maps of the type reducer. ``infer(x)`` then evaluates batched
inputs ``(..., n_inputs)`` to crisp outputs ``(..., n_outputs)`` with no loop over inputs,
rules or outputs, and no discretisation of the output domain.

The interval type-2 system follows Eqs 17-23 of [1]_: singleton fuzzification, firing
intervals (Eq. 19), centre-of-sets type reduction (Eqs 20-22) and the midpoint (Eq. 23). Its
type reducer evaluates all ``M + 1`` switch points of each end at once (see
:mod:`formation.fuzzy.reduction`), which is exact and iteration-free. The type-1 system
defuzzifies by centre of sets (the weighted average of the consequent centroids: the limit of
the IT2 system as its footprints of uncertainty shrink to nothing) or by the centroid of the
aggregated output set on the discretised domain (the textbook Mamdani controller).

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
.. [2] J. M. Mendel, *Uncertain Rule-Based Fuzzy Logic Systems*, Prentice-Hall, 2001,
   Chapters 5 (type-1 Mamdani systems) and 10 (interval type-2 systems).
"""

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from formation import numerics
from formation._validation import choice, finite_float, first_bad
from formation.fuzzy.inference import T_NORMS
from formation.fuzzy.reduction import centroid, divide_where_positive, switch_point_matrix
from formation.fuzzy.sets import FuzzySet

__all__ = [
    "ANY",
    "DEFUZZIFIERS",
    "OUT_OF_DOMAIN",
    "IT2System",
    "InputVariable",
    "OutputVariable",
    "RuleTable",
    "T1System",
    "control_surface",
]

#: Antecedent entry of a rule that does not depend on that input ("don't care").
ANY = "-"
#: Defuzzifiers of :class:`T1System`.
DEFUZZIFIERS = ("cos", "centroid")
#: What ``infer`` does with inputs outside their domain.
OUT_OF_DOMAIN = ("raise", "clip")
#: Inputs per chunk of the type-1 centroid defuzzifier (bounds its memory to a few MB).
_CENTROID_CHUNK = 1024
# --- variables and rules ----------------------------------------------------------------------


def _checked_domain(name, domain):
    try:
        lo, hi = domain
    except (TypeError, ValueError):
        raise ValueError(
            f"`domain` of {name!r} must be a pair (low, high), got {domain!r}"
        ) from None
    lo, hi = finite_float("domain", lo), finite_float("domain", hi)
    if not lo < hi:
        raise ValueError(f"`domain` of {name!r} must have low < high, got {domain!r}")
    return (lo, hi)


def _checked_terms(name, terms):
    if not isinstance(terms, Mapping) or len(terms) == 0:
        raise ValueError(f"`terms` of {name!r} must be a non-empty mapping, got {terms!r}")
    for term, fuzzy_set in terms.items():
        if not isinstance(term, str) or not term or term == ANY:
            raise ValueError(f"term names of {name!r} must be non-empty strings, not {term!r}")
        if not isinstance(fuzzy_set, FuzzySet):
            raise TypeError(f"term {term!r} of {name!r} must be a FuzzySet, got {fuzzy_set!r}")
    return MappingProxyType(dict(terms))


@dataclass(frozen=True)
class InputVariable:
    """An input of a fuzzy system: a name, a domain and named fuzzy sets (terms).

    Parameters
    ----------
    name : str
        Name of the input, e.g. ``"front"``.
    domain : (float, float)
        Closed interval ``(low, high)`` of valid crisp inputs, in ``unit``.
    terms : mapping of str to FuzzySet
        The linguistic terms in order, e.g. ``{"N": ..., "F": ...}``.
    unit : str, default ""
        Unit of the input, for tables and plots.

    Raises
    ------
    ValueError
        If the domain is not finite with ``low < high`` or ``terms`` is empty or misnamed.
    TypeError
        If a term is not a :class:`~formation.fuzzy.sets.FuzzySet`.

    Examples
    --------
    >>> from formation.fuzzy.sets import GaussianSet
    >>> v = InputVariable("d", (0.0, 10.0), {"near": GaussianSet(0.0, 3.0)})
    >>> list(v.terms)
    ['near']
    """

    name: str
    domain: tuple
    terms: Mapping
    unit: str = ""

    def __post_init__(self):
        object.__setattr__(self, "domain", _checked_domain(self.name, self.domain))
        object.__setattr__(self, "terms", _checked_terms(self.name, self.terms))


@dataclass(frozen=True)
class OutputVariable:
    """An output of a fuzzy system: domain, terms, discretisation and "no rule fired" value.

    Parameters
    ----------
    name : str
        Name of the output, e.g. ``"velocity"``.
    domain : (float, float)
        Interval ``(low, high)`` of the output, in ``unit``.
    terms : mapping of str to FuzzySet
        The consequent sets in order.
    fallback : float
        The crisp output (and both interval ends) when no rule fires at all, in ``unit``;
        finite and inside ``domain``.
    unit : str, default ""
        Unit of the output.
    n_points : int, default 1001
        Number of points of the discretised domain, on which the consequents' centroids
        (and the type-1 centroid defuzzifier) are computed; at least 2.

    Raises
    ------
    ValueError
        If the domain, terms, fallback or ``n_points`` are invalid.

    Examples
    --------
    >>> from formation.fuzzy.sets import GaussianSet
    >>> v = OutputVariable("v", (0.0, 1.0), {"slow": GaussianSet(0.0, 0.3)}, fallback=0.0)
    >>> v.grid()[:3]
    array([0.   , 0.001, 0.002])
    """

    name: str
    domain: tuple
    terms: Mapping
    fallback: float
    unit: str = ""
    n_points: int = 1001

    def __post_init__(self):
        domain = _checked_domain(self.name, self.domain)
        object.__setattr__(self, "domain", domain)
        object.__setattr__(self, "terms", _checked_terms(self.name, self.terms))
        fallback = finite_float("fallback", self.fallback)
        if not domain[0] <= fallback <= domain[1]:
            raise ValueError(f"`fallback` of {self.name!r} must lie in {domain}, got {fallback}")
        object.__setattr__(self, "fallback", fallback)
        if isinstance(self.n_points, bool) or not isinstance(self.n_points, int | np.integer):
            raise ValueError(f"`n_points` must be an integer, got {self.n_points!r}")
        if self.n_points < 2:
            raise ValueError(f"`n_points` must be at least 2, got {self.n_points}")

    def grid(self):
        """Return the discretised domain: ``n_points`` evenly spaced points."""
        return np.linspace(*self.domain, self.n_points)


@dataclass(frozen=True)
class RuleTable:
    """A rule base as data: one row per rule, one column per input and per output.

    Parameters
    ----------
    inputs : tuple of str
        Input names, in the order of the system's inputs.
    outputs : tuple of str
        Output names, in the order of the system's outputs.
    rows : tuple of tuples of str
        Each row lists an antecedent term per input (or ``"-"``, see :data:`ANY`, when the
        rule does not test that input), then a consequent term per output. At least one row.

    Raises
    ------
    ValueError
        If a row has the wrong length, an entry is not a non-empty string, a consequent is
        ``"-"``, a rule tests no input at all, or two rules have the same antecedents (the
        same rule twice, which would double its weight, or a contradiction).

    Notes
    -----
    Rule ``i`` reads: IF input 1 is ``rows[i][0]`` AND ... THEN output 1 is
    ``rows[i][p]`` ... The table is checked against the variables' terms when a system is
    built.

    Examples
    --------
    >>> t = RuleTable(("a", "b"), ("y",), (("lo", "lo", "small"), ("hi", "-", "big")))
    >>> t.to_frame()
           a   b      y
    rule
    1     lo  lo  small
    2     hi   -    big
    """

    inputs: tuple
    outputs: tuple
    rows: tuple

    def __post_init__(self):
        inputs, outputs = tuple(self.inputs), tuple(self.outputs)
        rows = tuple(tuple(row) for row in self.rows)
        width = len(inputs) + len(outputs)
        if not inputs or not outputs:
            raise ValueError(f"`inputs` and `outputs` must be non-empty, got {inputs}, {outputs}")
        if not rows:
            raise ValueError("`rows` must hold at least one rule, got none")
        for i, row in enumerate(rows, start=1):
            if len(row) != width:
                raise ValueError(
                    f"`rows` entry {i} must name {len(inputs)} antecedents and {len(outputs)} "
                    f"consequents, got {row!r}"
                )
            if not all(isinstance(entry, str) and entry for entry in row):
                raise ValueError(f"`rows` entry {i} must hold non-empty strings, got {row!r}")
            if ANY in row[len(inputs) :]:
                raise ValueError(f"`rows` entry {i} has no consequent term: {row!r}")
            if all(entry == ANY for entry in row[: len(inputs)]):
                raise ValueError(f"`rows` entry {i} tests no input: {row!r}")
        seen = {}
        for i, row in enumerate(rows, start=1):
            j = seen.setdefault(row[: len(inputs)], i)
            if j != i:
                same = rows[j - 1] == row
                raise ValueError(
                    f"`rows` entries {j} and {i} "
                    + ("are the same rule (it would count twice)" if same else
                       "have the same antecedents but different consequents (contradictory)")
                    + f": {rows[j - 1]!r} and {row!r}"
                )  # fmt: skip
        object.__setattr__(self, "inputs", inputs)
        object.__setattr__(self, "outputs", outputs)
        object.__setattr__(self, "rows", rows)

    @property
    def antecedents(self):
        """The antecedent terms, a tuple of rows of input terms."""
        return tuple(row[: len(self.inputs)] for row in self.rows)

    @property
    def consequents(self):
        """The consequent terms, a tuple of rows of output terms."""
        return tuple(row[len(self.inputs) :] for row in self.rows)

    def to_frame(self):
        """Return the table as a pandas DataFrame, indexed by rule number from 1."""
        import pandas as pd

        frame = pd.DataFrame(list(self.rows), columns=[*self.inputs, *self.outputs])
        frame.index = pd.RangeIndex(1, len(self.rows) + 1, name="rule")
        return frame

    @classmethod
    def from_frame(cls, frame, *, inputs, outputs):
        """Build a table from a DataFrame with one column per input and output name.

        Parameters
        ----------
        frame : pandas.DataFrame
            One row per rule.
        inputs, outputs : sequence of str
            The columns to read, in order.

        Returns
        -------
        RuleTable
        """
        missing = [c for c in [*inputs, *outputs] if c not in frame.columns]
        if missing:
            raise ValueError(f"`frame` lacks the columns {missing}")
        rows = frame[[*inputs, *outputs]].astype(str).itertuples(index=False, name=None)
        return cls(tuple(inputs), tuple(outputs), tuple(rows))


# --- the antecedent stage: crisp inputs to firing strengths -----------------------------------


class _Antecedents:
    """Compiled antecedent stage of a system: crisp inputs to firing strengths.

    The firing strengths come out as ``(..., n_blocks * M)``: for a type-2 system the lower
    firing of the ``M`` rules, then the upper firing; for a type-1 system one block.
    """

    def __init__(self, inputs, rules, t_norm, type2):
        blocks = 2 if type2 else 1
        flat = [(k, fuzzy_set) for k, var in enumerate(inputs) for fuzzy_set in var.terms.values()]
        offsets = np.cumsum([0] + [len(var.terms) for var in inputs])
        n_sets = len(flat)  # column n_sets of each block is the constant-1 "don't care" grade
        width = n_sets + 1
        index = np.empty((len(rules.rows), len(inputs)), dtype=int)
        for r, antecedent in enumerate(rules.antecedents):
            for k, (var, term) in enumerate(zip(inputs, antecedent, strict=True)):
                index[r, k] = n_sets if term == ANY else offsets[k] + list(var.terms).index(term)
        m = len(rules.rows)
        # gather[b * M + r, k]: the grade column of rule r's antecedent on input k, block b.
        self.gather = np.concatenate([index + b * width for b in range(blocks)], axis=0)
        self.blocks, self.t_norm, self.flat, self.width, self.n_rules = (
            blocks,
            t_norm,
            flat,
            width,
            m,
        )
        gaussian = [s._gaussian_parameters() for _, s in flat]
        self.kernel = all(g is not None for g in gaussian)
        if self.kernel:
            # One formula for every Gaussian grade: with d the distance from x to [C1, C2],
            # grade = exp(-(d * scale)^2). The upper MF uses (c1, c2, sigma_upper); the lower
            # MF is the Gaussian about the farther mean, i.e. C1 = c2 and C2 = c1 with
            # sigma_lower. The "don't care" column has scale 0, hence grade 1.
            c1, c2, s_lo, s_up = (np.array([g[i] for g in gaussian] + [0.0]) for i in range(4))
            s_lo[-1] = s_up[-1] = np.inf
            lower = (c2, c1, 1.0 / (math.sqrt(2.0) * s_lo))
            upper = (c1, c2, 1.0 / (math.sqrt(2.0) * s_up))
            parts = [lower, upper] if type2 else [upper]
            self.c1 = np.concatenate([p[0] for p in parts])
            self.c2 = np.concatenate([p[1] for p in parts])
            self.scale = np.concatenate([p[2] for p in parts])
            self.column_input = np.tile(np.array([k for k, _ in flat] + [0]), blocks)
            # Product t-norm: the exponents add, so a 0/1 incidence matrix sums them per rule.
            incidence = np.zeros((blocks * width, blocks * m))
            for row, columns in enumerate(self.gather):
                for column in columns:
                    incidence[column, row] += 1.0
            self.incidence = incidence

    def firing(self, x, *, normalised=False):
        """Firing strengths ``(..., blocks * M)`` of validated inputs ``x`` ``(..., p)``.

        With ``normalised``, the strengths of each input are divided by the largest upper
        one, which centre-of-sets outputs do not see; for Gaussian sets this is done on the
        exponents, so that no strength underflows to 0 however far out an input lies.
        """
        if self.kernel:
            xs = np.take(x, self.column_input, axis=-1)
            d = self.c1 - xs
            xs -= self.c2
            np.maximum(d, xs, out=d)
            np.maximum(d, 0.0, out=d)  # distance from x to [C1, C2]
            d *= self.scale
            d *= d  # the exponents, -log of the grades
            if self.t_norm == "product":
                exponents = numerics.matmul(d, self.incidence)
            else:
                exponents = np.take(d, self.gather, axis=-1).max(axis=-1)
            if normalised:  # exp(min - e): the strongest rule fires with 1
                first = (self.blocks - 1) * self.n_rules
                # The smallest upper exponent, a column at a time (numpy's reduction over a
                # short last axis costs several times more on a batch; min is exact).
                smallest = exponents[..., first].copy()
                for column in range(first + 1, exponents.shape[-1]):
                    np.minimum(smallest, exponents[..., column], out=smallest)
                np.subtract(smallest[..., None], exponents, out=exponents)
            else:
                np.negative(exponents, out=exponents)
            return numerics.exp(exponents, out=exponents)
        grades = self.grades(x)
        gathered = np.take(grades, self.gather, axis=-1)
        f = gathered.prod(axis=-1) if self.t_norm == "product" else gathered.min(axis=-1)
        if normalised:
            largest = f[..., (self.blocks - 1) * self.n_rules :].max(axis=-1, keepdims=True)
            f = divide_where_positive(f, largest, 0.0)
        return f

    def grades(self, x):
        """Grades ``(..., blocks * (S + 1))`` of every set (and the "don't care" 1)."""
        one = np.ones((*x.shape[:-1], 1))
        columns = []
        for block in range(self.blocks):
            kind = "lower" if (self.blocks == 2 and block == 0) else "upper"
            columns += [getattr(s, kind)(x[..., k])[..., None] for k, s in self.flat] + [one]
        return np.concatenate(columns, axis=-1)


# --- systems ----------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _RuleSystem:
    """Shared part of the systems: variables, rules, validation, the antecedent stage."""

    inputs: tuple
    outputs: tuple
    rules: RuleTable
    t_norm: str = "product"
    _antecedents: _Antecedents = field(init=False, repr=False)
    _low: np.ndarray = field(init=False, repr=False)
    _high: np.ndarray = field(init=False, repr=False)
    _type2 = True

    def __post_init__(self):
        inputs, outputs = tuple(self.inputs), tuple(self.outputs)
        for name, variables, kind in (
            ("inputs", inputs, InputVariable),
            ("outputs", outputs, OutputVariable),
        ):
            if not variables or not all(isinstance(v, kind) for v in variables):
                raise ValueError(f"`{name}` must be a non-empty sequence of {kind.__name__}")
        if not isinstance(self.rules, RuleTable):
            raise TypeError(f"`rules` must be a RuleTable, got {type(self.rules).__name__}")
        choice("t_norm", self.t_norm, T_NORMS)
        names = (tuple(v.name for v in inputs), tuple(v.name for v in outputs))
        if (self.rules.inputs, self.rules.outputs) != names:
            raise ValueError(
                f"`rules` columns {self.rules.inputs} -> {self.rules.outputs} must match the "
                f"variables {names[0]} -> {names[1]}"
            )
        for r, row in enumerate(self.rules.rows, start=1):
            for var, term in zip((*inputs, *outputs), row, strict=True):
                if term != ANY and term not in var.terms:
                    raise ValueError(
                        f"`rules` entry {r} names term {term!r} of {var.name!r}, which has only "
                        f"{list(var.terms)}"
                    )
        object.__setattr__(self, "inputs", inputs)
        object.__setattr__(self, "outputs", outputs)
        antecedents = _Antecedents(inputs, self.rules, self.t_norm, self._type2)
        object.__setattr__(self, "_antecedents", antecedents)
        object.__setattr__(self, "_low", np.array([v.domain[0] for v in inputs]))
        object.__setattr__(self, "_high", np.array([v.domain[1] for v in inputs]))

    @property
    def n_inputs(self):
        """Number of inputs ``p``."""
        return len(self.inputs)

    @property
    def n_outputs(self):
        """Number of outputs ``q``."""
        return len(self.outputs)

    @property
    def n_rules(self):
        """Number of rules ``M``."""
        return len(self.rules.rows)

    def _checked_x(self, x, out_of_domain):
        choice("out_of_domain", out_of_domain, OUT_OF_DOMAIN)
        x = np.asarray(x, dtype=float)
        if x.ndim == 0 or x.shape[-1] != self.n_inputs:
            names = ", ".join(v.name for v in self.inputs)
            raise ValueError(
                f"`x` must have shape (..., {self.n_inputs}) = ({names}), got {x.shape}"
            )
        inside = (x >= self._low) & (x <= self._high)  # False for NaN too
        if inside.all():
            return x
        finite = np.isfinite(x)
        if not finite.all():
            where = first_bad(~finite)
            raise ValueError(
                f"`x` must be finite, got {x[where]} at index {where} "
                f"({self.inputs[where[-1]].name})"
            )
        if out_of_domain == "clip":
            return np.clip(x, self._low, self._high)
        where = first_bad(~inside)
        var = self.inputs[where[-1]]
        raise ValueError(
            f"`x` must lie in the input domains, got {var.name} = {x[where]} outside "
            f"{list(var.domain)} at index {where}; pass out_of_domain='clip' to clip"
        )

    def describe(self):
        """Describe the system as pandas tables.

        Returns
        -------
        dict of str to pandas.DataFrame
            ``"sets"``: one row per fuzzy set (variable, role, term, kind, parameters, and
            for outputs the centroid the system uses); ``"rules"``: the rule table.
        """
        import pandas as pd

        rows = []
        for role, variables in (("input", self.inputs), ("output", self.outputs)):
            for o, var in enumerate(variables):
                for t, (term, fuzzy_set) in enumerate(var.terms.items()):
                    params = ", ".join(f"{k}={v}" for k, v in fuzzy_set.parameters().items())
                    row = {
                        "variable": var.name,
                        "role": role,
                        "unit": var.unit,
                        "term": term,
                        "kind": fuzzy_set.kind,
                        "parameters": params,
                    }
                    if role == "output":
                        row.update(self._centroid_columns(o, t))
                    rows.append(row)
        return {"sets": pd.DataFrame(rows), "rules": self.rules.to_frame()}


def _consequent_index(outputs, rules):
    """``(q, M)`` index of each rule's consequent term in each output's terms."""
    return np.array(
        [
            [list(var.terms).index(row[o]) for row in rules.consequents]
            for o, var in enumerate(outputs)
        ]
    )


@dataclass(frozen=True, eq=False)
class IT2System(_RuleSystem):
    """Interval type-2 Mamdani system with centre-of-sets type reduction (Eqs 17-23).

    Parameters
    ----------
    inputs : sequence of InputVariable
        The inputs, in the order of the last axis of ``x``.
    outputs : sequence of OutputVariable
        The outputs, in the order of the last axis of the result.
    rules : RuleTable
        The rule base; its columns must match the variables' names.
    t_norm : {"product", "minimum"}, default "product"
        The t-norm combining a rule's antecedent grades (Eq. 19).

    Raises
    ------
    ValueError
        If the variables, the rules or ``t_norm`` are inconsistent or invalid.

    Notes
    -----
    Each consequent set's centroid ``[c_l, c_r]`` is computed once by Karnik-Mendel on the
    output's discretised domain (:func:`~formation.fuzzy.reduction.centroid`); type-1
    consequents have ``c_l = c_r``. Inference (Eqs 19-23 of [1]_): firing intervals by the
    t-norm, then for each output :math:`y_l = \\min_k` and :math:`y_r = \\max_k` of the
    weighted averages at the ``M + 1`` switch points of the consequents sorted once at build
    time, evaluated as one matrix product; the crisp output is ``(yl + yr) / 2``. Where no
    rule fires, every output takes its ``fallback``.

    The type-reduced interval does not change when every firing strength is scaled by one
    factor, so the strengths are divided by the largest upper one first; with Gaussian sets
    this is done on the exponents, so no strength underflows to 0 however far an input lies
    from a set. A system of Gaussian sets therefore always has a firing rule (as it has in
    exact arithmetic); sets with bounded support (triangles, trapezoids) can fire nothing.

    Examples
    --------
    >>> from formation.fuzzy.sets import IT2GaussianSet
    >>> near = {"N": IT2GaussianSet(-1.0, 1.0, 3.0), "F": IT2GaussianSet(9.0, 11.0, 3.0)}
    >>> speed = {"lo": IT2GaussianSet(-0.1, 0.1, 0.3), "hi": IT2GaussianSet(0.9, 1.1, 0.3)}
    >>> system = IT2System(
    ...     [InputVariable("d", (0.0, 10.0), near)],
    ...     [OutputVariable("v", (0.0, 1.0), speed, fallback=0.0)],
    ...     RuleTable(("d",), ("v",), (("N", "lo"), ("F", "hi"))),
    ... )
    >>> system.infer([[0.0], [5.0], [10.0]]).round(4)
    array([[0.2482],
           [0.5   ],
           [0.7518]])
    """

    _centroids: tuple = field(init=False, repr=False)
    _matrix: np.ndarray = field(init=False, repr=False)
    _n_candidates: int = field(init=False, repr=False)
    _fallback_sides: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        super().__post_init__()
        centroids = []  # per output: (T, 2) centroid intervals of its terms
        for var in self.outputs:
            grid = var.grid()
            ends = [centroid(grid, s.lower(grid), s.upper(grid)) for s in var.terms.values()]
            centroids.append(np.array([[float(cl), float(cr)] for cl, cr in ends]))
        object.__setattr__(self, "_centroids", tuple(centroids))
        index = _consequent_index(self.outputs, self.rules)
        y_left = np.array([c[index[o], 0] for o, c in enumerate(centroids)])  # (q, M)
        y_right = np.array([c[index[o], 1] for o, c in enumerate(centroids)])
        # Sides: the left end of each output (minimise y_left), then the right end of each
        # (minimise -y_right). One matrix maps the firing to every side's sums at every
        # candidate switch point, laid out candidate-major: column k * n_sides + side. Sides
        # with fewer candidates repeat their last one, which leaves the minimum unchanged.
        sides = [switch_point_matrix(z) for z in (*y_left, *(-y_right))]
        n_candidates = max(num.shape[1] for num, _ in sides)

        def layout(which):
            padded = [np.pad(m[which], ((0, 0), (0, n_candidates - m[which].shape[1])), "edge")
                      for m in sides]  # fmt: skip
            return np.stack(padded, axis=-1).reshape(2 * self.n_rules, -1)

        matrix = np.concatenate([layout(0), layout(1)], axis=1)
        object.__setattr__(self, "_matrix", matrix)
        object.__setattr__(self, "_n_candidates", n_candidates)
        fallback = np.array([v.fallback for v in self.outputs])
        object.__setattr__(self, "_fallback_sides", np.concatenate([fallback, -fallback]))

    def consequent_centroids(self):
        """Return each output's consequent centroids, a dict of name to ``(T, 2)`` arrays."""
        return {v.name: c.copy() for v, c in zip(self.outputs, self._centroids, strict=True)}

    def _centroid_columns(self, o, t):
        cl, cr = self._centroids[o][t]
        return {"centroid_left": cl, "centroid_right": cr}

    def firing(self, x, *, out_of_domain="raise"):
        """Return the firing intervals of the rules at ``x`` (Eq. 19).

        Parameters
        ----------
        x : (..., n_inputs) array_like
            Crisp inputs, in the inputs' units.
        out_of_domain : {"raise", "clip"}, default "raise"
            What to do with inputs outside their domain.

        Returns
        -------
        f_lower, f_upper : ndarray, shape (..., M)
        """
        f = self._antecedents.firing(self._checked_x(x, out_of_domain))
        m = self.n_rules
        return f[..., :m], f[..., m:]

    def _sides(self, x, out_of_domain):
        """``(..., 2q)``: the left ends, then minus the right ends, fallback where none fire."""
        f = self._antecedents.firing(self._checked_x(x, out_of_domain), normalised=True)
        sums = numerics.matmul(f, self._matrix)
        half = sums.shape[-1] // 2
        with np.errstate(divide="ignore", invalid="ignore"):
            ratios = sums[..., :half] / sums[..., half:]  # 0/0 = NaN where a pattern fires nothing
        n_sides = half // self._n_candidates
        # The smallest ratio per side; fmin skips the NaN of patterns that fire nothing. One
        # reduction is quickest for a single input, slices for a batch.
        if ratios.ndim == 1:
            best = np.fmin.reduce(ratios.reshape(self._n_candidates, n_sides), axis=0)
        else:
            best = ratios[..., :n_sides].copy()
            for k in range(1, self._n_candidates):
                np.fmin(best, ratios[..., k * n_sides : (k + 1) * n_sides], out=best)
        return np.where(np.isnan(best), self._fallback_sides, best)

    def intervals(self, x, *, out_of_domain="raise"):
        """Return the type-reduced intervals ``[yl, yr]`` of every output (Eqs 20-22).

        Parameters
        ----------
        x : (..., n_inputs) array_like
            Crisp inputs, in the inputs' units.
        out_of_domain : {"raise", "clip"}, default "raise"
            What to do with inputs outside their domain.

        Returns
        -------
        ndarray, shape (..., n_outputs, 2)
            ``[..., o, 0]`` is ``yl`` and ``[..., o, 1]`` is ``yr`` of output ``o``.

        Raises
        ------
        ValueError
            If ``x`` has the wrong shape, is not finite, or (by default) leaves the domain.
        """
        best = self._sides(x, out_of_domain)
        q = self.n_outputs
        return np.stack([best[..., :q], -best[..., q:]], axis=-1)

    def infer(self, x, *, out_of_domain="raise"):
        """Return the crisp outputs at ``x``: the midpoints of the intervals (Eq. 23).

        Parameters
        ----------
        x : (..., n_inputs) array_like
            Crisp inputs, in the inputs' units.
        out_of_domain : {"raise", "clip"}, default "raise"
            What to do with inputs outside their domain: raise ``ValueError`` or clip them
            to it.

        Returns
        -------
        ndarray, shape (..., n_outputs)
            Crisp outputs in the outputs' units; ``fallback`` where no rule fires.

        Raises
        ------
        ValueError
            If ``x`` has the wrong shape, is not finite, or (by default) leaves the domain.
        """
        best = self._sides(x, out_of_domain)
        q = self.n_outputs
        return 0.5 * (best[..., :q] - best[..., q:])


@dataclass(frozen=True, eq=False)
class T1System(_RuleSystem):
    """Type-1 Mamdani system, defuzzified by centre of sets or by the centroid.

    Parameters
    ----------
    inputs : sequence of InputVariable
        The inputs; every set must be type-1.
    outputs : sequence of OutputVariable
        The outputs; every set must be type-1.
    rules : RuleTable
        The rule base; its columns must match the variables' names.
    t_norm : {"product", "minimum"}, default "product"
        The t-norm combining antecedent grades, also used as the implication of the
        ``"centroid"`` defuzzifier (product scales a consequent, minimum clips it).
    defuzzifier : {"cos", "centroid"}, default "cos"
        ``"cos"``: centre of sets, :math:`y = \\sum_i f_i c_i / \\sum_i f_i` with ``c_i`` the
        centroid of rule ``i``'s consequent (computed once on the discretised domain).
        ``"centroid"``: the centroid of the max-aggregated implied consequents on the
        discretised domain, integrated exactly for the piecewise-linear interpolant of the
        samples (as scikit-fuzzy does).

    Raises
    ------
    ValueError
        If the variables, rules, ``t_norm`` or ``defuzzifier`` are invalid, or a set is
        interval type-2.

    Notes
    -----
    Centre of sets is the limit of the IT2 system's centre-of-sets type reduction when every
    footprint of uncertainty shrinks to nothing, so an IT2 system of zero-width sets and
    this system agree to rounding.

    Examples
    --------
    >>> from formation.fuzzy.sets import GaussianSet
    >>> near = {"N": GaussianSet(0.0, 3.0), "F": GaussianSet(10.0, 3.0)}
    >>> speed = {"lo": GaussianSet(0.0, 0.3), "hi": GaussianSet(1.0, 0.3)}
    >>> system = T1System(
    ...     [InputVariable("d", (0.0, 10.0), near)],
    ...     [OutputVariable("v", (0.0, 1.0), speed, fallback=0.0)],
    ...     RuleTable(("d",), ("v",), (("N", "lo"), ("F", "hi"))),
    ... )
    >>> system.infer([[0.0], [5.0]]).round(4)
    array([[0.2403],
           [0.5   ]])
    """

    defuzzifier: str = "cos"
    _type2 = False
    _cos: bool = field(init=False, repr=False)
    _centroids: tuple = field(init=False, repr=False)
    _matrix: np.ndarray = field(init=False, repr=False)
    _fallback: np.ndarray = field(init=False, repr=False)
    _aggregation: tuple = field(init=False, repr=False)

    def __post_init__(self):
        choice("defuzzifier", self.defuzzifier, DEFUZZIFIERS)
        object.__setattr__(self, "_cos", self.defuzzifier == "cos")
        for var in (*self.inputs, *self.outputs):
            for term, fuzzy_set in var.terms.items():
                if getattr(fuzzy_set, "is_type2", False):
                    raise ValueError(
                        f"a T1System takes type-1 sets only; term {term!r} of {var.name!r} is "
                        f"{type(fuzzy_set).__name__}"
                    )
        super().__post_init__()
        centroids = []
        for var in self.outputs:
            grid = var.grid()
            ends = [
                centroid(grid, s.membership(grid), s.membership(grid)) for s in var.terms.values()
            ]
            centroids.append(np.array([float(cl) for cl, _ in ends]))
        object.__setattr__(self, "_centroids", tuple(centroids))
        index = _consequent_index(self.outputs, self.rules)
        c = np.array([cents[index[o]] for o, cents in enumerate(centroids)])  # (q, M)
        object.__setattr__(self, "_matrix", np.concatenate([c.T, np.ones((self.n_rules, 1))], 1))
        object.__setattr__(self, "_fallback", np.array([v.fallback for v in self.outputs]))
        aggregation = []
        for o, var in enumerate(self.outputs):
            grid = var.grid()
            mf = np.array([s.membership(grid) for s in var.terms.values()])  # (T, N)
            uses = (index[o][None, :] == np.arange(len(var.terms))[:, None]).astype(float)
            aggregation.append((mf, uses, *_linear_centroid_weights(grid)))
        object.__setattr__(self, "_aggregation", tuple(aggregation))

    def _centroid_columns(self, o, t):
        c = self._centroids[o][t]
        return {"centroid_left": c, "centroid_right": c}

    def consequent_centroids(self):
        """Return each output's consequent centroids, a dict of name to ``(T,)`` arrays."""
        return {v.name: c.copy() for v, c in zip(self.outputs, self._centroids, strict=True)}

    def firing(self, x, *, out_of_domain="raise"):
        """Return the firing strengths ``(..., M)`` of the rules at ``x``.

        Parameters
        ----------
        x : (..., n_inputs) array_like
            Crisp inputs, in the inputs' units.
        out_of_domain : {"raise", "clip"}, default "raise"
            What to do with inputs outside their domain.

        Returns
        -------
        ndarray, shape (..., M)
        """
        return self._antecedents.firing(self._checked_x(x, out_of_domain))

    def infer(self, x, *, out_of_domain="raise"):
        """Return the crisp outputs at ``x``.

        Parameters
        ----------
        x : (..., n_inputs) array_like
            Crisp inputs, in the inputs' units.
        out_of_domain : {"raise", "clip"}, default "raise"
            What to do with inputs outside their domain: raise ``ValueError`` or clip them.

        Returns
        -------
        ndarray, shape (..., n_outputs)
            Crisp outputs in the outputs' units; ``fallback`` where no rule fires.

        Raises
        ------
        ValueError
            If ``x`` has the wrong shape, is not finite, or (by default) leaves the domain.
        """
        f = self._antecedents.firing(self._checked_x(x, out_of_domain), normalised=self._cos)
        if self._cos:
            sums = numerics.matmul(f, self._matrix)
            q = self.n_outputs
            return np.where(
                sums[..., q:] > 0,
                divide_where_positive(sums[..., :q], sums[..., q:], 0.0),
                self._fallback,
            )
        return self._centroid_defuzzify(f)

    def _centroid_defuzzify(self, f):
        """Centroid of the aggregated output on the grid, in chunks of inputs (memory)."""
        q = self.n_outputs
        flat = f.reshape(-1, f.shape[-1])
        out = np.empty((flat.shape[0], q))
        for start in range(0, flat.shape[0], _CENTROID_CHUNK):
            chunk = flat[start : start + _CENTROID_CHUNK]
            for o, (mf, uses, num_w, den_w) in enumerate(self._aggregation):
                # Activation of each term: the largest firing among the rules concluding it.
                activation = (chunk[:, None, :] * uses).max(axis=-1)  # (chunk, T)
                aggregate = np.zeros((chunk.shape[0], mf.shape[-1]))
                for t in range(mf.shape[0]):  # implication, then the max s-norm
                    if self.t_norm == "product":
                        implied = activation[:, t : t + 1] * mf[t]
                    else:
                        implied = np.minimum(activation[:, t : t + 1], mf[t])
                    np.maximum(aggregate, implied, out=aggregate)
                num, den = numerics.matmul(aggregate, np.stack([num_w, den_w], axis=-1)).T
                value = np.where(den > 0, divide_where_positive(num, den, 0.0), self._fallback[o])
                out[start : start + chunk.shape[0], o] = value
        return out.reshape(*f.shape[:-1], q)


def _linear_centroid_weights(x):
    """Weights ``(u, v)`` with ``mu @ u / mu @ v`` the exact centroid of the linear interpolant.

    On a segment ``[x0, x1]`` of length ``h`` where ``mu`` goes linearly from ``m0`` to
    ``m1``: area ``h (m0 + m1) / 2`` and moment ``h (x0 (2 m0 + m1) + x1 (m0 + 2 m1)) / 6``.
    """
    h = np.diff(x)
    u, v = np.zeros_like(x), np.zeros_like(x)
    u[:-1] += h * (2.0 * x[:-1] + x[1:]) / 6.0
    u[1:] += h * (x[:-1] + 2.0 * x[1:]) / 6.0
    v[:-1] += h / 2.0
    v[1:] += h / 2.0
    return u, v


def control_surface(system, *, vary, fixed, n=41):
    """Evaluate a system on a grid of two inputs, the others held fixed.

    Parameters
    ----------
    system : IT2System or T1System
        The system.
    vary : (str, str)
        Names of the two inputs to sweep over their whole domains.
    fixed : mapping of str to float
        Values of every other input.
    n : int, default 41
        Grid points per swept input, at least 2.

    Returns
    -------
    u, v : ndarray, shape (n,)
        The values of ``vary[0]`` and ``vary[1]``.
    y : ndarray, shape (n, n, n_outputs)
        ``y[i, j]`` is the output at ``vary[0] = u[j]``, ``vary[1] = v[i]`` (the layout of
        ``numpy.meshgrid`` and of matplotlib's ``contourf(u, v, y[..., o])``).

    Raises
    ------
    ValueError
        If the names do not match the system's inputs or ``n < 2``.

    Examples
    --------
    >>> from formation.fuzzy.paper import paper_flc
    >>> flc = paper_flc("it2")
    >>> u, v, y = control_surface(flc, vary=("left", "right"), fixed={"front": 300.0}, n=3)
    >>> y.shape
    (3, 3, 2)
    """
    names = [var.name for var in system.inputs]
    if len(vary) != 2 or any(name not in names for name in vary) or vary[0] == vary[1]:
        raise ValueError(f"`vary` must name two different inputs of {names}, got {vary!r}")
    rest = [name for name in names if name not in vary]
    if sorted(fixed) != sorted(rest):
        raise ValueError(f"`fixed` must give exactly the inputs {rest}, got {sorted(fixed)}")
    if isinstance(n, bool) or not isinstance(n, int) or n < 2:
        raise ValueError(f"`n` must be an integer of at least 2, got {n!r}")
    axes = [np.linspace(*system.inputs[names.index(name)].domain, n) for name in vary]
    x = np.empty((n, n, len(names)))
    for k, name in enumerate(names):
        x[..., k] = fixed[name] if name in fixed else 0.0
    uu, vv = np.meshgrid(*axes)
    x[..., names.index(vary[0])] = uu
    x[..., names.index(vary[1])] = vv
    return axes[0], axes[1], system.infer(x)
