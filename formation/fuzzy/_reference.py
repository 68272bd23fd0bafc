"""The paper's controllers built in other libraries, for cross-checks and benchmarks only.

pyit2fls and scikit-fuzzy are imported inside the functions, so the package never needs
them. Both builders read the same parameters as :func:`formation.fuzzy.paper_flc`.
"""

import warnings

import numpy as np

from formation.fuzzy.paper import paper_parameters, paper_rules


def pyit2fls_controller(*, algorithm="KM"):
    """The IT2 8-rule controller in pyit2fls: ``IT2Mamdani`` with CoSet type reduction.

    Returns ``evaluate(x)``, mapping one reading ``(left, front, right)`` to the
    ``(2, 2)`` array of ``[yl, yr]`` per output. Output domains are sampled with each output's
    ``n_points`` (1001), as pyit2fls needs a discretised domain for every consequent centroid.
    Only the pure-Python algorithms are trusted (``"KM"``, ``"EIASC"``): its EKM and its
    optional C backend ``typereduction`` give wrong answers.
    """
    from pyit2fls import IT2FS_Gaussian_UncertMean, IT2Mamdani, max_s_norm, product_t_norm

    params = paper_parameters()
    spec_in = params["inputs"]
    input_domain = np.linspace(*spec_in["domain"], 301)
    sets = {}
    for name in spec_in["names"]:
        for term, s in spec_in["two_terms"].items():
            # pyit2fls's uncertain-mean Gaussian takes [centre, spread, sigma, height] and lets
            # the mean range over centre +- spread / 2.
            sets[name, term] = IT2FS_Gaussian_UncertMean(
                input_domain, [s["mean"], 2.0 * s["delta"], s["sigma"], 1.0]
            )
    for name, spec in params["outputs"].items():
        domain = np.linspace(*spec["domain"], spec["n_points"])
        for term, s in spec.items():
            if isinstance(s, dict):
                sets[name, term] = IT2FS_Gaussian_UncertMean(
                    domain, [s["mean"], 2.0 * s["delta"], s["sigma"], 1.0]
                )
    system = IT2Mamdani(product_t_norm, max_s_norm, method="CoSet", algorithm=algorithm)
    rules = paper_rules("it2")
    for name in rules.inputs:
        system.add_input_variable(name)
    for name in rules.outputs:
        system.add_output_variable(name)
    for antecedent, consequent in zip(rules.antecedents, rules.consequents, strict=True):
        system.add_rule(
            [(n, sets[n, t]) for n, t in zip(rules.inputs, antecedent, strict=True)],
            [(n, sets[n, t]) for n, t in zip(rules.outputs, consequent, strict=True)],
        )

    def evaluate(x):
        result = system.evaluate(dict(zip(rules.inputs, map(float, x), strict=True)))
        return np.array([result[name] for name in rules.outputs], dtype=float)

    return evaluate


def skfuzzy_controller(*, cache=False):
    """The type-1 8-rule controller in scikit-fuzzy's ``control`` API.

    min AND, min implication, max aggregation, centroid defuzzification (scikit-fuzzy's
    defaults); input universes on a 1 px grid, outputs on ``n_points`` samples. Returns
    ``evaluate(x)``, mapping ``(..., 3)`` readings to ``(..., 2)`` outputs (array inputs go
    through scikit-fuzzy's own array mode).
    """
    import skfuzzy as fuzz
    from skfuzzy import control as ctrl

    params = paper_parameters()
    spec_in = params["inputs"]
    universe = np.arange(spec_in["domain"][0], spec_in["domain"][1] + 1.0, 1.0)
    variables = {}
    for name in spec_in["names"]:
        var = ctrl.Antecedent(universe, name)
        for term, s in spec_in["two_terms"].items():
            var[term] = fuzz.gaussmf(universe, s["mean"], s["sigma"])
        variables[name] = var
    for name, spec in params["outputs"].items():
        grid = np.linspace(*spec["domain"], spec["n_points"])
        var = ctrl.Consequent(grid, name, defuzzify_method="centroid")
        for term, s in spec.items():
            if isinstance(s, dict):
                var[term] = fuzz.gaussmf(grid, s["mean"], s["sigma"])
        variables[name] = var
    rules = paper_rules("t1-8")
    sk_rules = []
    for antecedent, consequent in zip(rules.antecedents, rules.consequents, strict=True):
        condition = None
        for n, t in zip(rules.inputs, antecedent, strict=True):
            term = variables[n][t]
            condition = term if condition is None else condition & term
        sk_rules.append(
            ctrl.Rule(
                condition,
                [variables[n][t] for n, t in zip(rules.outputs, consequent, strict=True)],
            )
        )
    simulation = ctrl.ControlSystemSimulation(ctrl.ControlSystem(sk_rules), cache=cache)

    def evaluate(x):
        x = np.asarray(x, dtype=float)
        with warnings.catch_warnings():  # scikit-fuzzy 0.5 calls numpy in deprecated ways
            warnings.simplefilter("ignore", DeprecationWarning)
            warnings.filterwarnings("ignore", message="Input array is shape")
            for k, name in enumerate(rules.inputs):
                simulation.input[name] = x[..., k]
            simulation.compute()
        return np.stack([np.asarray(simulation.output[n]) for n in rules.outputs], axis=-1)

    return evaluate
