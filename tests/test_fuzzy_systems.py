"""Tests of formation.fuzzy.systems: batched inference against rule-by-rule references."""

import math
from dataclasses import dataclass

import numpy as np
import pytest
from numpy.testing import assert_allclose

from formation.fuzzy.paper import paper_flc
from formation.fuzzy.reduction import type_reduce
from formation.fuzzy.sets import (
    FuzzySet,
    GaussianSet,
    IT2GaussianSet,
    IT2TriangularSet,
    TriangularSet,
)
from formation.fuzzy.systems import (
    InputVariable,
    IT2System,
    OutputVariable,
    RuleTable,
    T1System,
    control_surface,
)

KINDS = ["it2", "t1-8", "t1-27"]


def _readings(rng, shape):
    return rng.uniform(0.0, 300.0, size=(*shape, 3))


@pytest.mark.parametrize("t_norm", ["product", "minimum"])
@pytest.mark.parametrize("kind", KINDS)
def test_infer_batched_equals_row_by_row(kind, t_norm, rng):
    system = paper_flc(kind, t_norm=t_norm)
    x = _readings(rng, (4, 5))
    batched = system.infer(x)
    assert batched.shape == (4, 5, 2)
    for i in np.ndindex(4, 5):
        assert_allclose(batched[i], system.infer(x[i]), rtol=1e-14, atol=1e-12)


def test_t1_centroid_defuzzifier_batched_equals_row_by_row(rng):
    system = paper_flc("t1-8", defuzzifier="centroid")
    x = _readings(rng, (1500,))  # more than one chunk of the centroid defuzzifier
    batched = system.infer(x)
    for i in range(0, 1500, 149):
        assert_allclose(batched[i], system.infer(x[i]), rtol=1e-13, atol=1e-12)


def _rule_by_rule_firing(system, x):
    """Firing intervals computed from the sets' own methods, one rule at a time."""
    combine = math.prod if system.t_norm == "product" else min
    lower, upper = [], []
    for antecedent in system.rules.antecedents:
        sets = [var.terms[t] for var, t in zip(system.inputs, antecedent, strict=True)]
        lower.append(combine(float(s.lower(v)) for s, v in zip(sets, x, strict=True)))
        upper.append(combine(float(s.upper(v)) for s, v in zip(sets, x, strict=True)))
    return np.array(lower), np.array(upper)


@pytest.mark.parametrize("t_norm", ["product", "minimum"])
def test_it2_firing_matches_rule_by_rule(t_norm, rng):
    system = paper_flc("it2", t_norm=t_norm)
    x = _readings(rng, (50,))
    f_lower, f_upper = system.firing(x)
    for i in range(50):
        ref_lower, ref_upper = _rule_by_rule_firing(system, x[i])
        assert_allclose(f_lower[i], ref_lower, rtol=1e-12)
        assert_allclose(f_upper[i], ref_upper, rtol=1e-12)


def _consequents(system, o):
    terms = list(system.outputs[o].terms)
    index = [terms.index(row[o]) for row in system.rules.consequents]
    return system.consequent_centroids()[system.outputs[o].name][index]


@pytest.mark.parametrize("t_norm", ["product", "minimum"])
def test_it2_intervals_match_exhaustive_type_reduction(t_norm, rng):
    system = paper_flc("it2", t_norm=t_norm)
    x = np.concatenate([_readings(rng, (500,)), [[0, 0, 0], [300, 300, 300], [0, 300, 0]]])
    f_lower, f_upper = system.firing(x)
    intervals = system.intervals(x)
    for o in range(2):
        c = _consequents(system, o)
        yl, yr = type_reduce(c[:, 0], c[:, 1], f_lower, f_upper, method="exhaustive")
        assert_allclose(intervals[:, o, 0], yl, rtol=0, atol=1e-10)
        assert_allclose(intervals[:, o, 1], yr, rtol=0, atol=1e-10)
    assert_allclose(system.infer(x), intervals.mean(axis=-1), atol=1e-12)  # Eq. 23


def test_t1_cos_is_the_weighted_average_of_discrete_centroids(rng):
    system = paper_flc("t1-27")
    x = _readings(rng, (40,))
    y = system.infer(x)
    for o, var in enumerate(system.outputs):
        grid = var.grid()
        # Reference centroids: numpy's weighted average of the grid, set by set.
        c = {t: np.average(grid, weights=s.membership(grid)) for t, s in var.terms.items()}
        for i in range(40):
            f = []
            for antecedent in system.rules.antecedents:
                grades = [v.terms[t].membership(x[i, k]) for k, (v, t) in
                          enumerate(zip(system.inputs, antecedent, strict=True))]  # fmt: skip
                f.append(math.prod(float(g) for g in grades))
            cons = [c[row[o]] for row in system.rules.consequents]
            assert y[i, o] == pytest.approx(np.average(cons, weights=f), rel=1e-12, abs=1e-10)


def test_it2_with_zero_fou_equals_type1_8_rules(rng):
    # Decision: the T1 8-rule controller is the IT2 one with its FOU collapsed (Eq. 17 sets).
    it2 = paper_flc("it2", fou_scale=0.0)
    t1 = paper_flc("t1-8")
    x = np.concatenate(
        [_readings(rng, (2000,)), np.array(np.meshgrid(*[[0, 150, 300]] * 3)).reshape(3, -1).T]
    )
    assert_allclose(it2.infer(x), t1.infer(x), rtol=0, atol=1e-12)
    intervals = it2.intervals(x)
    assert_allclose(intervals[..., 0], intervals[..., 1], atol=1e-12)


def test_it2_intervals_widen_with_the_fou(rng):
    x = _readings(rng, (300,))
    previous = None
    for scale in (0.0, 0.5, 1.0, 2.0, 4.0):
        intervals = paper_flc("it2", fou_scale=scale).intervals(x)
        if previous is not None:
            assert np.all(intervals[..., 0] <= previous[..., 0] + 1e-9)
            assert np.all(intervals[..., 1] >= previous[..., 1] - 1e-9)
        previous = intervals


@dataclass(frozen=True)
class _Opaque(FuzzySet):
    """Wraps a set but hides its Gaussian parameters, forcing the generic grade path."""

    inner: FuzzySet
    is_type2 = True

    def lower(self, x):
        return self.inner.lower(x)

    def upper(self, x):
        return self.inner.upper(x)


@pytest.mark.parametrize("t_norm", ["product", "minimum"])
def test_gaussian_kernel_equals_generic_path(t_norm, rng):
    fast = paper_flc("it2", t_norm=t_norm)
    inputs = [
        InputVariable(v.name, v.domain, {t: _Opaque(s) for t, s in v.terms.items()})
        for v in fast.inputs
    ]
    slow = IT2System(inputs, fast.outputs, fast.rules, t_norm=t_norm)
    x = _readings(rng, (200,))
    assert_allclose(slow.infer(x), fast.infer(x), rtol=1e-12, atol=1e-10)
    assert_allclose(slow.firing(x), fast.firing(x), rtol=1e-12)


def _narrow_paper_variant(type2):
    """The paper's outputs and rules with input sets that leave a gap around 150 px."""
    if type2:
        near = IT2TriangularSet((0.0, 0.0, 100.0), (0.0, 0.0, 80.0), 0.8)
        far = IT2TriangularSet((200.0, 300.0, 300.0), (220.0, 300.0, 300.0), 0.8)
    else:
        near, far = TriangularSet(0.0, 0.0, 100.0), TriangularSet(200.0, 300.0, 300.0)
    template = paper_flc("it2" if type2 else "t1-8")
    inputs = [
        InputVariable(v.name, v.domain, {"N": near, "F": far}, v.unit) for v in template.inputs
    ]
    return inputs, template.outputs, template.rules


@pytest.mark.parametrize(
    "build",
    [
        lambda: IT2System(*_narrow_paper_variant(True)),
        lambda: T1System(*_narrow_paper_variant(False)),
        lambda: T1System(*_narrow_paper_variant(False), defuzzifier="centroid"),
    ],
    ids=["it2", "t1-cos", "t1-centroid"],
)
def test_no_rule_fires_returns_the_fallback(build):
    system = build()
    x = np.array([[150.0, 150.0, 150.0], [150.0, 0.0, 0.0], [0.0, 0.0, 300.0]])
    y = system.infer(x)
    # Stop, straight: the documented fallback of the paper's outputs, wherever a reading
    # lies in the gap; elsewhere a normal answer.
    assert_allclose(y[:2], [[0.0, 0.0], [0.0, 0.0]])
    assert np.all(np.isfinite(y)) and y[2, 0] > 0 and y[2, 1] > 0
    if isinstance(system, IT2System):
        assert_allclose(system.intervals(x)[:2], 0.0)


def test_gaussian_systems_never_underflow_to_the_fallback():
    # Far from every set, Gaussian grades underflow in floating point, but their ratios do
    # not: the log-space firing keeps the nearest rule in charge.
    narrow = {"N": IT2GaussianSet(-1.0, 1.0, 0.5), "F": IT2GaussianSet(299.0, 301.0, 0.5)}
    template = paper_flc("it2")
    inputs = [InputVariable(v.name, v.domain, narrow) for v in template.inputs]
    system = IT2System(inputs, template.outputs, template.rules)
    assert np.all(system.firing([[150.0, 150.0, 150.0]])[1] == 0.0)  # every grade underflows
    y = system.infer([[140.0, 0.0, 0.0], [160.0, 0.0, 0.0]])
    centroids = system.consequent_centroids()
    assert y[0, 1] == pytest.approx(centroids["steering"][1].mean())  # N N N: straight
    assert y[1, 1] == pytest.approx(centroids["steering"][0].mean())  # F N N: left


@pytest.mark.parametrize(
    ("x", "kwargs", "match"),
    [
        ([10.0, np.nan, 20.0], {}, "`x` must be finite, got nan"),
        ([10.0, np.inf, 20.0], {}, "`x` must be finite, got inf"),
        ([10.0, 350.0, 20.0], {}, "front = 350.0 outside"),
        ([-1.0, 0.0, 20.0], {}, "left = -1.0 outside"),
        ([10.0, 20.0], {}, r"shape \(\.\.\., 3\)"),
        ([10.0, 20.0, 30.0], {"out_of_domain": "wrap"}, "`out_of_domain` must be one of"),
        ([10.0, np.nan, 20.0], {"out_of_domain": "clip"}, "`x` must be finite"),
    ],
    ids=["nan", "inf", "above", "below", "shape", "option", "clip-nan"],
)
@pytest.mark.parametrize("kind", KINDS)
def test_infer_rejects_bad_x(kind, x, kwargs, match):
    with pytest.raises(ValueError, match=match):
        paper_flc(kind).infer(x, **kwargs)


@pytest.mark.parametrize("kind", KINDS)
def test_infer_clips_on_request(kind):
    system = paper_flc(kind)
    x = np.array([[-20.0, 150.0, 420.0]])
    assert_allclose(system.infer(x, out_of_domain="clip"), system.infer([[0.0, 150.0, 300.0]]))


def test_describe_lists_every_set_and_rule():
    system = paper_flc("it2")
    tables = system.describe()
    sets, rules = tables["sets"], tables["rules"]
    assert len(sets) == 3 * 2 + 2 * 3
    assert set(sets.role) == {"input", "output"}
    outputs = sets[sets.role == "output"]
    assert np.all(outputs.centroid_left < outputs.centroid_right)
    assert rules.equals(system.rules.to_frame())
    assert list(rules.columns) == ["left", "front", "right", "velocity", "steering"]


def test_rule_table_round_trips_through_a_frame():
    table = paper_flc("t1-27").rules
    frame = table.to_frame()
    assert RuleTable.from_frame(frame, inputs=table.inputs, outputs=table.outputs) == table


@pytest.mark.parametrize(
    ("rows", "match"),
    [
        ((("N", "F", "SL", "extra"),), "must name 2 antecedents and 1 consequents"),
        ((("N", "F", "-"),), "no consequent"),
        ((("-", "-", "SL"),), "tests no input"),
        ((("N", "", "SL"),), "non-empty strings"),
        ((), "at least one rule"),
        ((("N", "F", "SL"), ("N", "F", "SR")), "entries 1 and 2 have the same antecedents"),
        ((("N", "-", "SL"), ("F", "N", "SR"), ("N", "-", "SL")), "entries 1 and 3 are the same"),
    ],
    ids=[
        "length",
        "consequent-any",
        "no-input",
        "empty-name",
        "no-rows",
        "contradictory",
        "repeated",
    ],
)
def test_rule_table_rejects_bad_rows(rows, match):
    with pytest.raises(ValueError, match=match):
        RuleTable(("a", "b"), ("v",), rows)


def _tiny(**overrides):
    sets = {"lo": GaussianSet(0.0, 1.0), "hi": GaussianSet(10.0, 1.0)}
    parts = {
        "inputs": [InputVariable("a", (0.0, 10.0), sets)],
        "outputs": [OutputVariable("v", (0.0, 10.0), sets, fallback=0.0)],
        "rules": RuleTable(("a",), ("v",), (("lo", "lo"), ("hi", "hi"))),
    }
    parts.update(overrides)
    return parts


@pytest.mark.parametrize(
    ("overrides", "error", "match"),
    [
        ({"rules": RuleTable(("a",), ("v",), (("mid", "lo"),))}, ValueError, "term 'mid'"),
        ({"rules": RuleTable(("b",), ("v",), (("lo", "lo"),))}, ValueError, "must match"),
        ({"t_norm": "drastic"}, ValueError, "`t_norm`"),
        ({"rules": "lo -> lo"}, TypeError, "RuleTable"),
    ],
    ids=["unknown-term", "unknown-input", "t-norm", "not-a-table"],
)
def test_systems_reject_inconsistent_parts(overrides, error, match):
    for system in (IT2System, T1System):
        with pytest.raises(error, match=match):
            system(**_tiny(**overrides))


def test_t1_system_rejects_type2_sets():
    it2 = paper_flc("it2")
    with pytest.raises(ValueError, match="type-1 sets only"):
        T1System(it2.inputs, it2.outputs, it2.rules)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"domain": (5.0, 5.0)}, "low < high"),
        ({"domain": (0.0, np.nan)}, "`domain`"),
        ({"fallback": 20.0}, "`fallback`"),
        ({"n_points": 1}, "`n_points`"),
        ({"terms": {}}, "`terms`"),
    ],
    ids=["empty-domain", "nan-domain", "fallback-outside", "n-points", "no-terms"],
)
def test_output_variable_rejects_bad_parameters(kwargs, match):
    parts = {
        "name": "v",
        "domain": (0.0, 10.0),
        "terms": {"lo": GaussianSet(0.0, 1.0)},
        "fallback": 0.0,
    }
    parts.update(kwargs)
    with pytest.raises(ValueError, match=match):
        OutputVariable(**parts)


def test_control_surface_matches_infer():
    system = paper_flc("it2")
    u, v, y = control_surface(system, vary=("left", "right"), fixed={"front": 120.0}, n=7)
    assert y.shape == (7, 7, 2)
    assert_allclose(y[2, 5], system.infer([u[5], 120.0, v[2]]))
    with pytest.raises(ValueError, match="`fixed`"):
        control_surface(system, vary=("left", "right"), fixed={}, n=7)
