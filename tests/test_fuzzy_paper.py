"""Tests of formation.fuzzy.paper: the paper's rule tables, parameters and controllers."""

import itertools
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from formation.fuzzy.paper import paper_flc, paper_parameters, paper_rules

# Table 1 of the paper as printed (Sensor 1, 2, 3, Velocity, Steering); rule 8's steering is
# printed "FS", which is not a steering term. We read it as ST (errata F5).
TABLE_1_PRINTED = [
    ("N", "N", "N", "SL", "ST"),
    ("N", "N", "F", "SL", "RG"),
    ("N", "F", "N", "SL", "ST"),
    ("N", "F", "F", "MD", "RG"),
    ("F", "N", "N", "SL", "LF"),
    ("F", "N", "F", "MD", "LF"),
    ("F", "F", "N", "MD", "ST"),
    ("F", "F", "F", "FS", "FS"),
]


def test_table1_as_printed_is_the_paper_table_with_rule_8_read_as_straight():
    expected = [row if i < 7 else (*row[:4], "ST") for i, row in enumerate(TABLE_1_PRINTED)]
    assert list(paper_rules("it2", rules="printed").rows) == expected
    assert paper_rules("t1-8", rules="printed") == paper_rules("it2", rules="printed")


def test_table1_corrected_differs_from_print_in_rules_7_and_8_only():
    # Rule 7 read as the mirror of rule 4 (errata F12), rule 8's "FS" as ST (errata F5).
    expected = list(TABLE_1_PRINTED)
    expected[6] = ("F", "F", "N", "MD", "LF")
    expected[7] = ("F", "F", "F", "FS", "ST")
    assert list(paper_rules("it2").rows) == expected
    assert paper_rules("t1-8") == paper_rules("it2")


def test_table1_corrected_is_mirror_symmetric():
    # Swapping left and right sensors swaps LF and RG in every rule (rule 6, F N F, must
    # pick a side, so it is the one exception).
    mirror = {"LF": "RG", "RG": "LF", "ST": "ST"}
    rows = {row[:3]: row[3:] for row in paper_rules("it2").rows}
    for (left, front, right), (velocity, steering) in rows.items():
        if left == right:
            continue
        assert rows[(right, front, left)] == (velocity, mirror[steering]), (left, front, right)


@pytest.mark.parametrize("reading", ["corrected", "printed"])
def test_27_rule_base_covers_every_combination_once(reading):
    rows = paper_rules("t1-27", rules=reading).rows
    antecedents = [row[:3] for row in rows]
    assert sorted(antecedents) == sorted(itertools.product("NMF", repeat=3))


@pytest.mark.parametrize("reading", ["corrected", "printed"])
def test_27_rule_base_reproduces_table1_at_the_near_far_corners(reading):
    corners = [row for row in paper_rules("t1-27", rules=reading).rows if "M" not in row[:3]]
    assert sorted(corners) == sorted(paper_rules("it2", rules=reading).rows)


def test_paper_rules_rejects_an_unknown_reading():
    with pytest.raises(ValueError, match="`rules`"):
        paper_rules("it2", rules="mirrored")


def _principle(left, front, right, *, printed):
    """The design principle of the 27-rule base, as written in the errata (F10, F12)."""
    level = {"N": 0, "M": 1, "F": 2}
    lv, fv, rv = level[left], level[front], level[right]
    s = lv + fv + rv
    velocity = "SL" if s <= 3 else ("MD" if s <= 5 else "FS")
    if lv < rv:
        steering = "RG"
    elif lv > rv:
        steering = "ST" if (printed and fv == 2) else "LF"
    else:
        steering = "LF" if (fv == 0 and lv > 0) else "ST"
    return velocity, steering


@pytest.mark.parametrize("reading", ["corrected", "printed"])
def test_27_rule_base_follows_its_stated_principle(reading):
    for row in paper_rules("t1-27", rules=reading).rows:
        assert row[3:] == _principle(*row[:3], printed=reading == "printed"), f"rule {row}"


def test_27_rule_velocity_never_drops_when_a_sensor_opens_up():
    speed = {"SL": 0, "MD": 1, "FS": 2}
    table = {row[:3]: speed[row[3]] for row in paper_rules("t1-27").rows}
    for key, value in table.items():
        for k in range(3):
            for wider in "NMF"["NMF".index(key[k]) + 1 :]:
                opened = (*key[:k], wider, *key[k + 1 :])
                assert table[opened] >= value, f"{key} -> {opened}"


def _crossing(sigma1, mean1, sigma2, mean2):
    """Where two Gaussians of Eq. 17 have equal grade, between their means (closed form)."""
    a = 1 / sigma1**2 - 1 / sigma2**2
    b = -2 * (mean1 / sigma1**2 - mean2 / sigma2**2)
    c = mean1**2 / sigma1**2 - mean2**2 / sigma2**2
    if abs(a) < 1e-15:
        return -c / b
    roots = np.roots([a, b, c])
    return float(roots[(roots > min(mean1, mean2)) & (roots < max(mean1, mean2))][0])


def test_parameters_follow_the_stated_geometry():
    # The TOML's comments derive each number from the robot (35 px) and sensor (300 px)
    # geometry; check the stated consequences, computed independently of the package.
    p = paper_parameters()
    two, three = p["inputs"]["two_terms"], p["inputs"]["three_terms"]
    cross = _crossing(two["N"]["sigma"], two["N"]["mean"], two["F"]["sigma"], two["F"]["mean"])
    assert cross == pytest.approx(3 * 35.0, abs=0.1)  # Near/Far cross at 3 diameters
    grade = math.exp(-0.5 * (cross / two["N"]["sigma"]) ** 2)
    assert grade == pytest.approx(0.5, abs=1e-3)
    assert two["N"]["delta"] == two["F"]["delta"] == 35.0 / 2  # FOU: one robot radius
    nm = _crossing(
        three["N"]["sigma"], three["N"]["mean"], three["M"]["sigma"], three["M"]["mean"]
    )
    mf = _crossing(
        three["M"]["sigma"], three["M"]["mean"], three["F"]["sigma"], three["F"]["mean"]
    )
    assert nm == pytest.approx(105.0, abs=0.2) and mf == pytest.approx(195.0, abs=0.2)
    for name, half_way in (("velocity", 100.0), ("steering", 90.0)):
        for term in p["outputs"][name].values():
            if isinstance(term, dict):
                assert math.exp(-0.5 * (half_way / term["sigma"]) ** 2) == pytest.approx(
                    0.5, abs=1e-3
                )


@pytest.mark.parametrize("kind", ["it2", "t1-8", "t1-27"])
def test_paper_flc_maps_readings_to_velocity_and_steering(kind, rng):
    system = paper_flc(kind)
    assert [v.name for v in system.inputs] == ["left", "front", "right"]
    assert [v.name for v in system.outputs] == ["velocity", "steering"]
    x = rng.uniform(0, 300, size=(6, 7, 3))
    y = system.infer(x)
    assert y.shape == (6, 7, 2)
    assert np.all((y[..., 0] >= 0) & (y[..., 0] <= 400))
    assert np.all((y[..., 1] >= -180) & (y[..., 1] <= 180))


@pytest.mark.parametrize("reading", ["corrected", "printed"])
@pytest.mark.parametrize("kind", ["it2", "t1-8", "t1-27"])
def test_paper_flc_behaves_as_its_rules_read(kind, reading):
    y = paper_flc(kind, rules=reading).infer(
        [
            [300.0, 300.0, 300.0],  # open space: fast and straight (rule 8)
            [0.0, 0.0, 0.0],  # boxed in: slow and straight (rule 1)
            [0.0, 300.0, 300.0],  # wall on the left: turn right (rule 4)
            [300.0, 0.0, 0.0],  # front and right blocked: turn left (rule 5)
            [300.0, 300.0, 0.0],  # wall on the right, front open (rule 7)
        ]
    )
    velocity, steering = y[:, 0], y[:, 1]
    # Nearly straight: the rules that pick a side (rule 6, and rule 7 read as LF) fire a
    # little even in open space (under a degree) and when boxed in (under 5 degrees).
    assert velocity[0] > 250 and abs(steering[0]) < 1.0
    assert velocity[1] < 120 and abs(steering[1]) < 5.0
    assert steering[2] > 60 and steering[3] < -60
    if reading == "printed":
        assert abs(steering[4]) < 30  # straight on, as printed
    else:
        assert steering[4] < -60  # turn left, away from the right wall (errata F12)
    assert velocity[4] > velocity[1]
    assert velocity[0] > velocity[2] > velocity[1]


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        (("it3",), {}, "`kind` must be one of"),
        (("it2",), {"fou_scale": -0.5}, "`fou_scale` must be non-negative"),
        (("it2",), {"fou_scale": np.nan}, "`fou_scale` must be a finite number"),
        (("t1-8",), {"fou_scale": 2.0}, "applies to kind 'it2' only"),
        (("it2",), {"defuzzifier": "centroid"}, "type-1 kinds only"),
        (("t1-8",), {"defuzzifier": "mom"}, "`defuzzifier` must be one of"),
    ],
    ids=["kind", "negative-fou", "nan-fou", "fou-on-t1", "defuzzifier-on-it2", "defuzzifier"],
)
def test_paper_flc_rejects_bad_options(args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        paper_flc(*args, **kwargs)


def _grid_readings(rng, n):
    """Integer readings (scikit-fuzzy interpolates its sampled MFs; on the samples it is exact)."""
    x = rng.integers(0, 301, size=(n, 3)).astype(float)
    return np.concatenate([x, [[0, 0, 0], [300, 300, 300], [0, 300, 300], [300, 0, 0]]])


@pytest.mark.parametrize("algorithm", ["KM", "EIASC"])
def test_paper_it2_matches_pyit2fls(algorithm, rng):
    pyit2fls = pytest.importorskip("pyit2fls")
    # Only the pure-Python type reducers are trusted; the C backend gives wrong answers.
    assert not pyit2fls.pyit2fls.isThereTypereduction, "pyit2fls's C backend is installed"
    from formation.fuzzy._reference import pyit2fls_controller

    theirs = pyit2fls_controller(algorithm=algorithm)
    x = _grid_readings(rng, 12)
    ours = paper_flc("it2").intervals(x)
    for i in range(len(x)):
        # Same sets, same 1001-point output grids, same KM centroids: agreement to rounding.
        assert_allclose(ours[i], theirs(x[i]), rtol=0, atol=1e-9, err_msg=f"x = {x[i]}")


def test_paper_t1_centroid_matches_scikit_fuzzy(rng):
    pytest.importorskip("skfuzzy")
    pytest.importorskip("networkx")
    from formation.fuzzy._reference import skfuzzy_controller

    theirs = skfuzzy_controller()
    ours = paper_flc("t1-8", t_norm="minimum", defuzzifier="centroid")
    x = _grid_readings(rng, 12)
    y = ours.infer(x)
    for i in range(len(x)):
        # scikit-fuzzy adds the points where each clipped consequent meets its cut to the
        # output grid; we integrate the grid samples' linear interpolant. The two differ by
        # O(h^2) at the kinks, h = 0.4 rpm or 0.36 deg; measured below 2e-4.
        assert_allclose(y[i], theirs(x[i]), rtol=0, atol=1e-3, err_msg=f"x = {x[i]}")
