"""Tests of formation.sensors: layout, noise-free readings and the error models."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import stats

from formation import constants
from formation.sensors import (
    SENSOR_NAMES,
    SensorModel,
    corrupt_ranges,
    draw_sensor_noise,
    read_ranges,
    sensor_directions,
)
from formation.world import load_world, parse_world

R = constants.ROBOT_RADIUS_PX
#: The ideal single-ray sensor, for readings computable by hand along one direction.
RAY = SensorModel(beam_width=0.0, rays_per_beam=1)


def _open():
    return load_world("open")


def test_sensor_layout_is_left_front_right_30_degrees_apart():
    # Section 4: front, left and right, "separated by 30 degrees"; our order (left, front, right).
    s = SensorModel()
    assert SENSOR_NAMES == ("left", "front", "right")
    assert_allclose(np.degrees(s.angles), [30.0, 0.0, -30.0])
    assert s.max_range == 300.0
    d = sensor_directions([0.0, 0.0, np.pi / 2])  # heading north: left points north-west
    assert d[0, 0] < 0 < d[2, 0]
    assert_allclose(d[1], [0.0, 1.0], atol=1e-12)


def test_read_ranges_from_the_rim_hand_computed():
    # Robot at (100, 300) heading east in the empty 500 x 450 area.
    got = read_ranges(_open(), [[100.0, 300.0, 0.0]], sensor=RAY)[0]
    left = 150.0 / math.sin(math.radians(30)) - R  # the top wall, 300 px along the ray
    assert_allclose(got, [left, 300.0, 300.0])  # front: 400 - R > 300, right: far


def test_read_ranges_beam_reads_its_nearest_ray_hand_computed():
    # The default 30 degree beams: the left beam's outer ray (45 degrees) meets the top wall
    # first, 150 / sin 45 from the centre; the right beam's outer ray (-45 degrees) meets the
    # bottom wall at 300 / sin 45 - R > 300; the front beam's edge rays at +-15 degrees reach
    # the east wall at 400 / cos 15 - R > 300.
    got = read_ranges(_open(), [[100.0, 300.0, 0.0]])[0]
    assert_allclose(got, [150.0 / math.sin(math.radians(45)) - R, 300.0, 300.0])


def test_read_ranges_beam_is_the_minimum_over_ray_sensors(rng):
    # Reference: ideal ray sensors pointed along every ray of the beams, reduced by hand.
    beam = SensorModel(beam_width=math.radians(40.0), rays_per_beam=5)
    rays = SensorModel(angles=beam.ray_angles, beam_width=0.0, rays_per_beam=1)
    w = load_world("six-obstacles")
    poses = rng.uniform([60, 60, -np.pi], [440, 400, np.pi], size=(50, 2, 3))
    got = read_ranges(w, poses, sensor=beam)
    ref = read_ranges(w, poses, sensor=rays).reshape(50, 2, 3, 5).min(axis=-1)
    assert_allclose(got, ref, atol=0)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [({"beam_width": -0.1}, "beam_width"), ({"beam_width": 4.0}, "beam_width"),
     ({"beam_width": 0.5, "rays_per_beam": 1}, "rays_per_beam"),
     ({"beam_width": 0.0, "rays_per_beam": 3}, "rays_per_beam"),
     ({"rays_per_beam": 2.5}, "rays_per_beam")],
    ids=["negative", "too-wide", "beam-one-ray", "ray-many", "non-integer"],
)  # fmt: skip
def test_sensor_model_rejects_bad_beams(kwargs, field):
    with pytest.raises(ValueError, match=f"`{field}`"):
        SensorModel(**kwargs)


def test_read_ranges_reads_zero_at_contact_and_caps_at_max():
    w = _open()
    touching = [[500.0 - R, 300.0, 0.0]]
    assert_allclose(read_ranges(w, touching)[0, 1], 0.0, atol=1e-9)
    far = [[10.0 + R, 225.0, np.pi]]  # facing the west wall 10 px away, side rays long
    assert_allclose(read_ranges(w, far)[0, 1], 10.0)


def test_read_ranges_robots_see_each_other():
    # Two robots face each other 100 px apart: each front sensor reads 100 - 2 r.
    poses = [[200.0, 225.0, 0.0], [300.0, 225.0, np.pi]]
    got = read_ranges(_open(), poses)
    assert_allclose(got[:, 1], 100.0 - 2 * R)
    hidden = read_ranges(_open(), poses, present=[True, False])
    assert_allclose(hidden[0, 1], 500.0 - 200.0 - R)  # not seen: the east wall is


def test_read_ranges_batches_scenes_independently():
    w = load_world("six-obstacles")
    rng = np.random.default_rng(1)
    poses = rng.uniform([60, 60, -np.pi], [440, 400, np.pi], size=(5, 2, 3))
    batched = read_ranges(w, poses)
    for i in range(5):
        assert_allclose(batched[i], read_ranges(w, poses[i]), atol=0)


def test_read_ranges_matches_exact_caster_in_a_cluttered_world():
    from formation.world import ray_cast

    w = load_world("complex")
    pose = np.array([[150.0, 300.0, -0.4]])
    got = read_ranges(w, pose, sensor=RAY)[0]
    ang = pose[0, 2] + np.asarray(RAY.angles)
    ref = np.minimum(ray_cast(w, np.broadcast_to(pose[0, :2], (3, 2)), ang) - R, 300.0)
    assert_allclose(got, ref, atol=1e-3)


def test_corrupt_ranges_noise_statistics():
    # 20,000 seeded draws at a true reading of 150 px, far from the clip bounds (0 and 300):
    # the mean is 150 + bias within 4 standard errors, the variance inside the chi-square
    # 99.9 % interval for sigma^2.
    s = SensorModel(noise_sigma=4.0, bias=1.5)
    n = 20_000
    true = np.full(n, 150.0)
    gauss, _ = draw_sensor_noise(np.random.default_rng(42), true.shape, sensor=s)
    got, valid = corrupt_ranges(true, gauss, sensor=s)
    assert valid.all()
    assert abs(got.mean() - 151.5) < 4 * 4.0 / math.sqrt(n)
    lo, hi = stats.chi2.ppf([0.0005, 0.9995], n - 1) * 16.0 / (n - 1)
    assert lo < got.var(ddof=1) < hi


def test_corrupt_ranges_dropout_is_marked_and_never_nan():
    s = SensorModel(dropout_prob=0.2)
    n = 20_000
    true = np.full(n, 120.0)
    _, uniform = draw_sensor_noise(np.random.default_rng(3), true.shape, sensor=s)
    got, valid = corrupt_ranges(true, uniform=uniform, sensor=s)
    assert np.isfinite(got).all()
    assert np.all(got[~valid] == 300.0) and np.all(got[valid] == 120.0)
    lo, hi = stats.binom.ppf([0.0005, 0.9995], n, 0.2)
    assert lo <= (~valid).sum() <= hi


def test_corrupt_ranges_no_echo_stays_at_max_and_clips():
    s = SensorModel(noise_sigma=50.0, bias=-20.0)
    got, _ = corrupt_ranges([300.0, 5.0, 299.0], gauss=[3.0, -3.0, 3.0], sensor=s)
    assert got.tolist() == [300.0, 0.0, 300.0]


def test_corrupt_ranges_off_by_default():
    got, valid = corrupt_ranges([12.0, 300.0], sensor=SensorModel())
    assert got.tolist() == [12.0, 300.0] and valid.all()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"noise_sigma": -1.0}, "`noise_sigma`"), ({"dropout_prob": 1.5}, "`dropout_prob`"),
     ({"max_range": 0.0}, "`max_range`"), ({"bias": math.inf}, "`bias`"),
     ({"angles": ()}, "`angles`")],
    ids=["negative-sigma", "probability", "range", "bias", "no-sensor"],
)  # fmt: skip
def test_sensor_model_rejects_bad_values(kwargs, message):
    with pytest.raises(ValueError, match=message):
        SensorModel(**kwargs)


def test_corrupt_ranges_requires_the_draws_it_needs():
    with pytest.raises(ValueError, match="`gauss`"):
        corrupt_ranges([1.0, 2.0], sensor=SensorModel(noise_sigma=1.0))
    with pytest.raises(ValueError, match="`uniform`"):
        corrupt_ranges([1.0, 2.0], uniform=[0.1], sensor=SensorModel(dropout_prob=0.1))


def test_read_ranges_front_sensor_sees_a_circle():
    doc = {
        "name": "t", "description": "", "size_px": [300, 200], "px_per_cm": 1.8,
        "start": {"x": 60, "y": 100, "heading_deg": 0},
        "target": {"x": 250, "y": 100, "radius": 10},
        "formation": {"a_d": 30, "phi_d_deg": 180, "b": 5},
        "circles": [{"center": [200, 100], "radius": 20}],
        "walls": [{"points": [[100, 150], [100, 190]]}],
    }  # fmt: skip
    w = parse_world(doc)
    got = read_ranges(w, [[60.0, 100.0, 0.0]])[0]
    assert_allclose(got[1], 200 - 20 - 60 - R)


# --- the compiled sensing kernel against its numpy reference ------------------------------


def _scenes(world, rng, n_runs, n_robots):
    # Robots anywhere in the area (overlaps included: the kernel does not care), some absent,
    # plus rays started exactly at segment vertices and pointing along axes (grazing cases).
    xy = rng.uniform([0.0, 0.0], world.size, size=(n_runs, n_robots, 2))
    vertices = world.interior_segments.reshape(-1, 2)
    if len(vertices):
        pick = rng.integers(0, len(vertices), size=n_runs)
        xy[:, 0] = vertices[pick]
    theta = rng.uniform(-np.pi, np.pi, size=(n_runs, n_robots))
    theta[: n_runs // 4, 0] = rng.choice([0.0, np.pi / 2, -np.pi / 2, np.pi], n_runs // 4)
    present = rng.random((n_runs, n_robots)) < 0.8
    return xy, theta, present


@pytest.mark.parametrize("sensor", [SensorModel(), RAY, SensorModel(beam_width=0.8,
                         rays_per_beam=5, angles=(0.9, 0.2, -0.5, -1.4))],
                         ids=["beams", "rays", "four-wide-beams"])  # fmt: skip
@pytest.mark.parametrize("name", ["six-obstacles", "complex", "oval", "open", "circle"])
@pytest.mark.parametrize("n_robots", [1, 2, 3])
def test_ranges_kernel_equals_numpy_bit_for_bit(name, n_robots, sensor, rng):
    # The compiled kernel repeats the numpy path's every operation in the same order and
    # precision: the readings must be equal, not close.
    from formation.sensors import cast_ranges, cast_ranges_reference
    from formation.world import compile_geometry

    w = load_world(name)
    xy, theta, present = _scenes(w, rng, 300, n_robots)
    g = compile_geometry([w])
    fast = cast_ranges(g, xy, theta, present, sensor=sensor, radius=R)
    slow = cast_ranges_reference(g, xy, theta, present, sensor=sensor, radius=R)
    assert fast.shape == slow.shape == (300, n_robots, len(sensor.angles))
    np.testing.assert_array_equal(fast, slow)


def test_ranges_kernel_equals_numpy_with_one_world_per_run(rng):
    from formation.sensors import cast_ranges, cast_ranges_reference
    from formation.world import compile_geometry, jitter_world

    base = load_world("six-obstacles")
    worlds = [jitter_world(base, np.random.default_rng(s), obstacle_px=15.0) for s in range(40)]
    worlds[3] = load_world("complex")  # more primitives than the others: padding is used
    xy, theta, present = _scenes(base, rng, 40, 2)
    g = compile_geometry(worlds)
    for sel in (slice(None), np.array([0, 3, 7])):  # the simulator also senses subsets
        gs = g.take(sel)
        fast = cast_ranges(gs, xy[sel], theta[sel], present[sel], sensor=SensorModel(), radius=R)
        slow = cast_ranges_reference(gs, xy[sel], theta[sel], present[sel], sensor=SensorModel(),
                             radius=R)  # fmt: skip
        np.testing.assert_array_equal(fast, slow)


def test_kernel_geometry_take_equals_geometry_take_then_kernel():
    # The simulator takes the sensing kernel's arrays of the live runs from the whole batch's
    # (formation.sim): they must be the arrays built from the taken geometry, bit for bit.
    from formation.world import compile_geometry, jitter_world

    base = load_world("oval")
    worlds = [jitter_world(base, np.random.default_rng(s), obstacle_px=10.0) for s in range(30)]
    g = compile_geometry(worlds)
    for sel in (np.arange(30) % 3 != 1, np.array([29, 0, 4]), np.array([7])):
        a, b = g.take(sel).kernel, g.kernel.take(sel)
        for name in ("ox", "oy", "box", "seg", "circ"):
            np.testing.assert_array_equal(getattr(b, name), getattr(a, name), err_msg=name)
            assert getattr(b, name).dtype == getattr(a, name).dtype
            assert getattr(b, name).flags.c_contiguous
    shared = compile_geometry([base])
    assert shared.kernel.take(np.array([0, 0])) is shared.kernel  # one world: nothing to take


def test_read_ranges_refuses_non_finite_poses():
    with pytest.raises(ValueError, match="`poses` must be finite"):
        read_ranges(load_world("open"), [[100.0, np.nan, 0.0]])
