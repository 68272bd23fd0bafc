"""Tests of formation.kinematics against independent references.

References used: scipy's ``solve_ivp`` for the unicycle flow, central finite differences of the
two-robot geometry for every rate (Eqs 4, 9, 11-14), complex-number geometry for the tracking
error (Eq 16), closed-form exponentials for the DOK law, and invariances under rigid motions.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from formation.kinematics import (
    desired_follower_pose,
    dok_control,
    dok_rollout,
    follower_error,
    follower_error_unchecked,
    follower_pose_from_separation_bearing,
    formation_rates,
    offset_point,
    offset_point_velocity,
    relative_offset,
    relative_offset_rate,
    separation_bearing,
    separation_bearing_unchecked,
    unicycle_step,
    unicycle_step_unchecked,
    unicycle_velocity,
    wrap_angle,
)

WORLD_LOW, WORLD_HIGH = [0.0, 0.0, -np.pi], [500.0, 450.0, np.pi]
DERANDOMIZED = settings(derandomize=True, max_examples=200, deadline=None)


def _random_poses(rng, n):
    return rng.uniform(WORLD_LOW, WORLD_HIGH, size=(n, 3))


def _flow(pose, *, v, omega, h):
    """Poses at t + h and t - h under constant inputs (time reversal = negated inputs)."""
    return unicycle_step(pose, v=v, omega=omega, dt=h), unicycle_step(
        pose, v=-v, omega=-omega, dt=h
    )


def _two_robot_states(rng, n, *, min_separation=20.0):
    """Independent random leader and follower states, kept where a >= min_separation."""
    leader, follower = _random_poses(rng, n), _random_poses(rng, n)
    b = rng.uniform(0.0, 30.0, n)
    v_m, v_n = rng.uniform(-20.0, 20.0, (2, n))
    w_m, w_n = rng.uniform(-3.0, 3.0, (2, n))
    a, _ = separation_bearing(leader, follower, b=b)
    keep = a >= min_separation
    return {
        "leader": leader[keep], "follower": follower[keep], "b": b[keep],
        "v_m": v_m[keep], "w_m": w_m[keep], "v_n": v_n[keep], "w_n": w_n[keep],
    }  # fmt: skip


# --- wrap_angle and the unicycle (Eqs 2-3) ----------------------------------------------------


def test_wrap_angle_range_and_equivalence(rng):
    angles = rng.uniform(-50.0, 50.0, size=10_000)
    wrapped = wrap_angle(angles)
    assert np.all(wrapped > -np.pi) and np.all(wrapped <= np.pi)
    # Same direction: the difference is a whole number of turns.
    turns = (angles - wrapped) / (2 * np.pi)
    assert_allclose(turns, np.round(turns), atol=1e-9)


@pytest.mark.parametrize("omega", [0.5, -1.0, 3.0])
def test_unicycle_step_closes_a_circle(omega):
    # Constant (v, omega) traces a circle of radius v/omega (Eq. 2): one period returns home.
    start = np.array([100.0, 300.0, 0.3])
    pose, n = start, 50
    for _ in range(n):
        pose = unicycle_step(pose, v=9.0, omega=omega, dt=2 * np.pi / abs(omega) / n)
    assert_allclose(pose, start, atol=1e-9)


def test_unicycle_step_matches_solve_ivp(rng):
    # Reference: scipy's adaptive integrator on Eq. 2 with tight tolerances.
    for case in range(20):
        pose = rng.uniform(WORLD_LOW, WORLD_HIGH)
        v, omega, dt = rng.uniform(0, 20), rng.choice([0.0, 1e-9, *rng.normal(0, 2, 3)]), 0.7

        def rhs(_t, q, v=v, omega=omega):
            return [v * np.cos(q[2]), v * np.sin(q[2]), omega]

        ref = solve_ivp(rhs, (0, dt), pose, rtol=1e-12, atol=1e-12).y[:, -1]
        got = unicycle_step(pose, v=v, omega=omega, dt=dt)
        assert_allclose(got[:2], ref[:2], atol=1e-8, err_msg=f"case {case}")
        assert_allclose(wrap_angle(got[2] - ref[2]), 0.0, atol=1e-9, err_msg=f"case {case}")


def test_unicycle_step_batched_equals_loop(rng):
    poses = rng.uniform(WORLD_LOW, WORLD_HIGH, size=(4, 5, 3))
    v = rng.uniform(0, 10, size=(4, 5))
    omega = rng.normal(0, 1, size=(4, 5))
    batched = unicycle_step(poses, v=v, omega=omega, dt=0.1)
    for i in np.ndindex(4, 5):
        assert_allclose(batched[i], unicycle_step(poses[i], v=v[i], omega=omega[i], dt=0.1))


def test_unicycle_step_straight_line_limit_is_continuous():
    pose = np.array([0.0, 0.0, 0.2])
    straight = unicycle_step(pose, v=5.0, omega=0.0, dt=1.0)
    assert_allclose(straight[:2], 5.0 * np.array([np.cos(0.2), np.sin(0.2)]), atol=1e-12)
    nearly = unicycle_step(pose, v=5.0, omega=1e-10, dt=1.0)
    assert_allclose(nearly, straight, atol=1e-9)


def test_unicycle_velocity_matches_finite_difference_of_the_step(rng):
    # Central differences of the exact flow (itself checked against solve_ivp above).
    pose = _random_poses(rng, 2000)
    v, omega, h = rng.uniform(-20, 20, 2000), rng.uniform(-3, 3, 2000), 1e-4
    ahead, behind = _flow(pose, v=v, omega=omega, h=h)
    fd = np.concatenate(
        [
            (ahead[:, :2] - behind[:, :2]) / (2 * h),
            wrap_angle(ahead[:, 2:] - behind[:, 2:]) / (2 * h),
        ],
        axis=1,
    )
    # Truncation (h^2/6) |q'''| <= 1e-8/6 * 20 * 3^2 ~ 3e-7 px/s.
    assert_allclose(unicycle_velocity(pose, v=v, omega=omega), fd, atol=1e-6)


def _simulated_paths(rng, *, n_runs, n_segments, substeps, h):
    """Unicycle paths under random piecewise-constant inputs, sampled every h seconds.

    Returns the poses (n_samples, n_runs, 3) and, per sample, the inputs of its segment,
    with a mask of the samples strictly inside a segment (where a central difference sees
    one constant input).
    """
    pose = _random_poses(rng, n_runs)
    path, inputs = [pose], []
    for _ in range(n_segments):
        v, omega = rng.uniform(-20, 20, n_runs), rng.uniform(-3, 3, n_runs)
        for _ in range(substeps):
            inputs.append((v, omega))
            pose = unicycle_step(pose, v=v, omega=omega, dt=h)
            path.append(pose)
    path = np.stack(path)
    v = np.stack([vo[0] for vo in inputs])
    omega = np.stack([vo[1] for vo in inputs])
    interior = (np.arange(1, len(path) - 1) % substeps) != 0  # sample k is interior if not a joint
    # Inputs in force around interior sample k (k = 1 .. n-2): those of step k.
    return path, v[1:], omega[1:], interior


def test_unicycle_path_has_no_sideways_velocity(rng):
    # Eq. 3 for the centre: y_dot cos(theta) - x_dot sin(theta) = 0 along simulated paths.
    h = 0.01
    path, v, _, interior = _simulated_paths(rng, n_runs=200, n_segments=10, substeps=20, h=h)
    velocity = (path[2:, :, :2] - path[:-2, :, :2]) / (2 * h)
    theta = path[1:-1, :, 2]
    sideways = velocity[..., 1] * np.cos(theta) - velocity[..., 0] * np.sin(theta)
    forward = velocity[..., 0] * np.cos(theta) + velocity[..., 1] * np.sin(theta)
    # A chord of a circular arc is parallel to the tangent at its midpoint, so the sideways
    # residual is rounding only: eps * 500 px / h ~ 1e-11 px/s.
    assert np.max(np.abs(sideways[interior])) < 1e-9
    # The chord is shorter than the arc by sinc(omega h) ~ 1 - (3 * 0.01)^2 / 6 = 1 - 1.5e-4.
    assert_allclose(forward[interior], v[interior], rtol=2e-4, atol=1e-9)
    # Across a joint the inputs jump, the difference quotient mixes two arcs, and its sideways
    # part is h (v2 w2 - v1 w1) / 4 to first order: an artefact of differencing, O(h).
    assert np.max(np.abs(sideways[~interior])) < h * 2 * (20 * 3) / 4


def test_offset_point_sideways_velocity_is_b_omega(rng):
    # The paper's Eq. 3 right-hand side b*theta_dot: true of the offset point, not the centre.
    h, b = 0.01, 12.0
    path, _, omega, interior = _simulated_paths(rng, n_runs=200, n_segments=10, substeps=20, h=h)
    points = offset_point(path, b=b)
    velocity = (points[2:] - points[:-2]) / (2 * h)
    theta = path[1:-1, :, 2]
    sideways = velocity[..., 1] * np.cos(theta) - velocity[..., 0] * np.sin(theta)
    assert_allclose(sideways[interior], b * omega[interior], rtol=2e-4, atol=1e-9)


def test_offset_point_velocity_matches_finite_difference(rng):
    # Eq. 4 against central differences of offset_point along the exact flow.
    n, h = 2000, 1e-4
    pose, b = _random_poses(rng, n), rng.uniform(0, 30, n)
    v, omega = rng.uniform(-20, 20, n), rng.uniform(-3, 3, n)
    ahead, behind = _flow(pose, v=v, omega=omega, h=h)
    fd = (offset_point(ahead, b=b) - offset_point(behind, b=b)) / (2 * h)
    # Truncation (h^2/6) * |P'''| <= 1e-8/6 * (20 + 30 * 3) * 3^2 ~ 2e-6 px/s.
    assert_allclose(offset_point_velocity(pose, v=v, omega=omega, b=b), fd, atol=1e-5)


def test_offset_point_is_b_ahead_along_the_heading(rng):
    pose, b = _random_poses(rng, 500), rng.uniform(0, 30, 500)
    point = offset_point(pose, b=b)
    step = point - pose[:, :2]
    assert_allclose(np.hypot(step[:, 0], step[:, 1]), b, atol=1e-12)
    ahead = b > 0
    assert_allclose(
        wrap_angle(np.arctan2(step[ahead, 1], step[ahead, 0]) - pose[ahead, 2]), 0.0, atol=1e-9
    )


# --- separation and bearing (Eqs 5-11) --------------------------------------------------------


@pytest.mark.parametrize(
    ("follower", "expected"),
    [
        ([-50.0, 0.0, 0.0], (40.0, np.pi)),  # straight behind, heading the same way
        ([0.0, -30.0, np.pi / 2], (20.0, -np.pi / 2)),  # to the right, facing the leader
        ([30.0, 40.0, np.pi], (np.hypot(20.0, 40.0), np.arctan2(40.0, 20.0))),
    ],
    ids=["behind", "right-facing-leader", "ahead-left-reversed"],
)
def test_separation_bearing_worked_cases(follower, expected):
    # Hand-worked: leader at the origin heading +x, b = 10 px, P_n = C_n + 10 e(theta_n).
    a, phi = separation_bearing([0.0, 0.0, 0.0], follower, b=10.0)
    assert_allclose([a, wrap_angle(phi - expected[1])], [expected[0], 0.0], atol=1e-12)


def test_separation_bearing_round_trip(rng):
    leader, n = _random_poses(rng, 5000), 5000
    a, phi = rng.uniform(0.0, 300.0, n), rng.uniform(-np.pi, np.pi, n)
    theta_n, b = rng.uniform(-np.pi, np.pi, n), rng.uniform(0.0, 30.0, n)
    follower = follower_pose_from_separation_bearing(leader, a=a, phi=phi, theta_n=theta_n, b=b)
    a_back, phi_back = separation_bearing(leader, follower, b=b)
    assert_allclose(a_back, a, atol=1e-9)
    assert_allclose(wrap_angle(phi_back - phi)[a > 1e-3], 0.0, atol=1e-9)
    assert_allclose(wrap_angle(follower[:, 2] - theta_n), 0.0, atol=1e-12)
    # And the other way round, from arbitrary follower poses.
    follower = _random_poses(rng, n)
    a, phi = separation_bearing(leader, follower, b=b)
    rebuilt = follower_pose_from_separation_bearing(
        leader, a=a, phi=phi, theta_n=follower[:, 2], b=b
    )
    assert_allclose(rebuilt[:, :2], follower[:, :2], atol=1e-9)


def test_desired_follower_pose_has_the_leaders_heading_and_the_desired_point(rng):
    leader, n = _random_poses(rng, 1000), 1000
    a_d, phi_d, b = rng.uniform(20, 200, n), rng.uniform(-np.pi, np.pi, n), rng.uniform(0, 30, n)
    desired = desired_follower_pose(leader, a_d=a_d, phi_d=phi_d, b=b)
    assert_allclose(wrap_angle(desired[:, 2] - leader[:, 2]), 0.0, atol=1e-12)
    # Independent geometry in complex numbers: the desired offset point is C_m + a_d e^{i(.)}.
    point = desired[:, 0] + 1j * desired[:, 1] + b * np.exp(1j * desired[:, 2])
    target = leader[:, 0] + 1j * leader[:, 1] + a_d * np.exp(1j * (leader[:, 2] + phi_d))
    assert_allclose(point, target, atol=1e-9)


def test_desired_follower_pose_slips_sideways_when_the_leader_turns(rng):
    # The desired posture (Eq. 5) moves with the leader; its centre's velocity has a sideways
    # part (across its heading theta_m) of w_m (a_d cos(phi_d) - b). A unicycle can hold it
    # only where that vanishes: a straight leader, or a follower abreast (a_d cos(phi_d) = b).
    n, h = 2000, 1e-4
    leader = _random_poses(rng, n)
    v_m, w_m = rng.uniform(-20, 20, n), rng.uniform(-3, 3, n)
    a_d, phi_d, b = rng.uniform(20, 200, n), rng.uniform(-np.pi, np.pi, n), rng.uniform(0, 30, n)
    ahead, behind = _flow(leader, v=v_m, omega=w_m, h=h)
    desired = [desired_follower_pose(pose, a_d=a_d, phi_d=phi_d, b=b) for pose in (ahead, behind)]
    velocity = (desired[0][:, :2] - desired[1][:, :2]) / (2 * h)
    theta = leader[:, 2]
    sideways = velocity[:, 1] * np.cos(theta) - velocity[:, 0] * np.sin(theta)
    # Truncation (h^2/6) * 3^3 * (200 + 30) ~ 1e-5 px/s.
    assert_allclose(sideways, w_m * (a_d * np.cos(phi_d) - b), atol=1e-4)


def test_paper_eq6_with_theta_m_misplaces_a_turned_follower():
    # Eq. 6 as printed (b cos(theta_m), b sin(theta_m)) and our reading agree only when
    # theta_n = theta_m; for a turned follower the printed form misses by |b e(m) - b e(n)|.
    leader, a, phi, b = np.array([100.0, 300.0, 0.0]), 60.0, np.pi, 10.0
    for theta_n, miss in [(0.0, 0.0), (np.pi / 2, 10.0 * np.sqrt(2.0))]:
        printed = leader[:2] - b * np.array([1.0, 0.0]) + a * np.array([np.cos(phi), np.sin(phi)])
        ours = follower_pose_from_separation_bearing(leader, a=a, phi=phi, theta_n=theta_n, b=b)
        assert_allclose(np.hypot(*(ours[:2] - printed)), miss, atol=1e-9)
        a_back, _ = separation_bearing(leader, ours, b=b)
        assert_allclose(a_back, a, atol=1e-9)


def test_relative_offset_is_minus_a_along_the_bearing(rng):
    # Eqs 8 and 10: (a_mnx, a_mny) = -a e(phi + theta_m).
    leader, follower, b = _random_poses(rng, 1000), _random_poses(rng, 1000), 15.0
    a, phi = separation_bearing(leader, follower, b=b)
    expected = -a[:, None] * np.stack([np.cos(phi + leader[:, 2]), np.sin(phi + leader[:, 2])], -1)
    assert_allclose(relative_offset(leader, follower, b=b), expected, atol=1e-9)


def test_relative_offset_rate_matches_finite_difference(rng):
    # Eqs 9 and 11 against central differences of Eqs 8 and 10 along two moving unicycles.
    s, h = _two_robot_states(rng, 5000, min_separation=0.0), 1e-4
    leader_ahead, leader_behind = _flow(s["leader"], v=s["v_m"], omega=s["w_m"], h=h)
    follower_ahead, follower_behind = _flow(s["follower"], v=s["v_n"], omega=s["w_n"], h=h)
    fd = (
        relative_offset(leader_ahead, follower_ahead, b=s["b"])
        - relative_offset(leader_behind, follower_behind, b=s["b"])
    ) / (2 * h)
    got = relative_offset_rate(
        theta_m=s["leader"][:, 2], theta_n=s["follower"][:, 2],
        v_m=s["v_m"], v_n=s["v_n"], w_n=s["w_n"], b=s["b"],
    )  # fmt: skip
    assert_allclose(got, fd, atol=1e-5)  # truncation as for the offset point, ~2e-6 px/s


# --- separation-bearing rates (Eqs 12-14) -----------------------------------------------------


def _finite_difference_rates(s, h):
    leader_ahead, leader_behind = _flow(s["leader"], v=s["v_m"], omega=s["w_m"], h=h)
    follower_ahead, follower_behind = _flow(s["follower"], v=s["v_n"], omega=s["w_n"], h=h)
    a_ahead, phi_ahead = separation_bearing(leader_ahead, follower_ahead, b=s["b"])
    a_behind, phi_behind = separation_bearing(leader_behind, follower_behind, b=s["b"])
    theta_turn = wrap_angle(follower_ahead[:, 2] - follower_behind[:, 2])
    return np.stack(
        [
            (a_ahead - a_behind) / (2 * h),
            wrap_angle(phi_ahead - phi_behind) / (2 * h),
            theta_turn / (2 * h),
        ]
    )


def _formation_rates_of(s):
    a, phi = separation_bearing(s["leader"], s["follower"], b=s["b"])
    return np.stack(
        formation_rates(
            a=a, phi=phi, theta_m=s["leader"][:, 2], theta_n=s["follower"][:, 2],
            v_m=s["v_m"], w_m=s["w_m"], v_n=s["v_n"], w_n=s["w_n"], b=s["b"],
        )
    )  # fmt: skip


def test_formation_rates_match_finite_differences(rng):
    # Two independently moving unicycles (forward and reverse, turning either way), a >= 20 px.
    s = _two_robot_states(rng, 20_000)
    assert len(s["b"]) > 15_000
    got = _formation_rates_of(s)
    fd = _finite_difference_rates(s, h=1e-4)
    # Central differences err by (h^2/6) |f'''|. Here the follower's offset point moves at up
    # to 20 + 30 * 3 = 110 px/s, so relative speeds reach 130 px/s and, at a >= 20 px,
    # |a'''| <~ 130^3 / 20^2 ~ 5e3 px/s^3 and |phi'''| <~ (130 / 20 + 3)^3 ~ 9e2 rad/s^3:
    # bounds of 1e-5 px/s and 2e-6 rad/s. Rounding is eps * 500 / h ~ 1e-9.
    assert_allclose(got[0], fd[0], atol=1e-5, err_msg="a_dot (Eq. 12)")
    assert_allclose(got[1], fd[1], atol=2e-6, err_msg="phi_dot (Eq. 13)")
    assert_allclose(got[2], fd[2], atol=1e-9, err_msg="theta_n_dot (Eq. 14)")


def test_formation_rates_finite_difference_residual_is_second_order(rng):
    # The residual falls 100-fold when h falls 10-fold: it is truncation, not a wrong formula.
    s = _two_robot_states(rng, 5000)
    got = _formation_rates_of(s)
    coarse = np.max(np.abs(_finite_difference_rates(s, h=1e-2) - got)[:2], axis=1)
    fine = np.max(np.abs(_finite_difference_rates(s, h=1e-3) - got)[:2], axis=1)
    assert_allclose(coarse / fine, 100.0, rtol=0.2)


def test_formation_rates_broadcast():
    a = np.linspace(20.0, 80.0, 5)[:, None]
    phi = np.linspace(-3.0, 3.0, 4)
    rates = formation_rates(
        a=a, phi=phi, theta_m=0.1, theta_n=-0.2, v_m=5.0, w_m=0.3, v_n=4.0, w_n=-0.1, b=10.0
    )
    for rate in rates:
        assert rate.shape == (5, 4)
    for i, j in np.ndindex(5, 4):
        one = formation_rates(
            a=a[i, 0], phi=phi[j], theta_m=0.1, theta_n=-0.2, v_m=5.0, w_m=0.3, v_n=4.0,
            w_n=-0.1, b=10.0,
        )  # fmt: skip
        assert_allclose([r[i, j] for r in rates], one)


# --- tracking error (Eqs 15-16) ---------------------------------------------------------------


def test_follower_error_is_zero_at_the_desired_pose(rng):
    leader, n = _random_poses(rng, 2000), 2000
    a_d, phi_d, b = rng.uniform(20, 200, n), rng.uniform(-np.pi, np.pi, n), rng.uniform(0, 30, n)
    follower = desired_follower_pose(leader, a_d=a_d, phi_d=phi_d, b=b)
    a, phi = separation_bearing(leader, follower, b=b)
    for turns in (0, 1, -2):  # phi_d given in any turn
        error = follower_error(
            a=a, phi=phi, a_d=a_d, phi_d=phi_d + 2 * np.pi * turns,
            theta_m=leader[:, 2], theta_n=follower[:, 2],
        )  # fmt: skip
        assert error.shape == (n, 3)
        assert_allclose(error, 0.0, atol=1e-9)


def test_follower_error_is_the_world_error_in_the_followers_frame(rng):
    # Independent geometry: complex numbers. Desired minus actual offset point, rotated by
    # e^{-i theta_n} into the follower's frame; heading error theta_m - theta_n.
    n = 5000
    leader, follower = _random_poses(rng, n), _random_poses(rng, n)
    a_d, phi_d, b = rng.uniform(20, 200, n), rng.uniform(-np.pi, np.pi, n), rng.uniform(0, 30, n)
    centre_m = leader[:, 0] + 1j * leader[:, 1]
    point_n = follower[:, 0] + 1j * follower[:, 1] + b * np.exp(1j * follower[:, 2])
    point_d = centre_m + a_d * np.exp(1j * (leader[:, 2] + phi_d))
    in_frame = (point_d - point_n) * np.exp(-1j * follower[:, 2])
    a, phi = separation_bearing(leader, follower, b=b)
    error = follower_error(
        a=a, phi=phi, a_d=a_d, phi_d=phi_d, theta_m=leader[:, 2], theta_n=follower[:, 2]
    )
    assert_allclose(error[:, 0] + 1j * error[:, 1], in_frame, atol=1e-9)
    assert_allclose(wrap_angle(error[:, 2] - (leader[:, 2] - follower[:, 2])), 0.0, atol=1e-12)
    assert np.all(error[:, 2] > -np.pi) and np.all(error[:, 2] <= np.pi)


def test_follower_error_equals_eq16_first_form(rng):
    # Eq. 16's first printed form, the rotation matrix times the world-frame difference.
    n = 2000
    a, a_d = rng.uniform(0, 300, (2, n))
    phi, phi_d, theta_m, theta_n = rng.uniform(-np.pi, np.pi, (4, n))
    c, s = np.cos(theta_n), np.sin(theta_n)
    rotation = np.array([[c, s], [-s, c]]).transpose(2, 0, 1)
    world = np.stack(
        [
            a_d * np.cos(phi_d + theta_m) - a * np.cos(phi + theta_m),
            a_d * np.sin(phi_d + theta_m) - a * np.sin(phi + theta_m),
        ],
        axis=-1,
    )
    first_form = np.einsum("nij,nj->ni", rotation, world)
    error = follower_error(a=a, phi=phi, a_d=a_d, phi_d=phi_d, theta_m=theta_m, theta_n=theta_n)
    assert_allclose(error[:, :2], first_form, atol=1e-9)


@pytest.mark.parametrize(
    ("desired_in_follower_frame", "sign"),
    [
        ((30.0, 0.0), (1, 0)),
        ((-30.0, 0.0), (-1, 0)),
        ((0.0, 30.0), (0, 1)),
        ((0.0, -30.0), (0, -1)),
    ],
    ids=["ahead", "behind", "left", "right"],
)
def test_follower_error_sign_is_desired_minus_actual(desired_in_follower_frame, sign):
    # Follower at the origin heading +y (so its frame is rotated); the desired offset point is
    # placed ahead / behind / left / right of its actual offset point.
    follower, b = np.array([0.0, 0.0, np.pi / 2]), 10.0
    leader = np.array([-80.0, -20.0, np.pi / 2])  # heading like the follower: e_theta = 0
    forward, left = np.array([0.0, 1.0]), np.array([-1.0, 0.0])
    point = offset_point(follower, b=b)
    target = point + desired_in_follower_frame[0] * forward + desired_in_follower_frame[1] * left
    d = target - leader[:2]
    a_d, phi_d = np.hypot(*d), np.arctan2(d[1], d[0]) - leader[2]
    a, phi = separation_bearing(leader, follower, b=b)
    error = follower_error(
        a=a, phi=phi, a_d=a_d, phi_d=phi_d, theta_m=leader[2], theta_n=follower[2]
    )
    assert_allclose(error, [30.0 * sign[0], 30.0 * sign[1], 0.0], atol=1e-9)


def test_follower_error_shrinks_when_the_follower_moves_toward_the_desired_point(rng):
    n, b, step = 2000, 10.0, 0.5
    leader, follower = _random_poses(rng, n), _random_poses(rng, n)
    a_d, phi_d = rng.uniform(20, 200, n), rng.uniform(-np.pi, np.pi, n)

    def error_of(pose):
        a, phi = separation_bearing(leader, pose, b=b)
        return follower_error(
            a=a, phi=phi, a_d=a_d, phi_d=phi_d, theta_m=leader[:, 2], theta_n=pose[:, 2]
        )

    error = error_of(follower)
    size = np.hypot(error[:, 0], error[:, 1])
    keep = size > 2 * step
    # Translate the follower (heading fixed) along its error, mapped back to the world frame.
    c, s = np.cos(follower[:, 2]), np.sin(follower[:, 2])
    world = np.stack([c * error[:, 0] - s * error[:, 1], s * error[:, 0] + c * error[:, 1]], -1)
    moved = follower.copy()
    moved[:, :2] += step * world / size[:, None]
    moved_error = error_of(moved)
    assert_allclose(
        np.hypot(moved_error[keep, 0], moved_error[keep, 1]), size[keep] - step, atol=1e-9
    )
    # Turning toward the leader's heading shrinks e_theta.
    turned = follower.copy()
    turned[:, 2] += 0.01 * np.sign(error[:, 2])
    turned_error = error_of(turned)
    big = np.abs(error[:, 2]) > 0.02
    assert np.all(np.abs(turned_error[big, 2]) < np.abs(error[big, 2]))


# --- invariants (hypothesis) ------------------------------------------------------------------

coordinate = st.floats(-1000.0, 1000.0)
angle = st.floats(-10.0, 10.0)
offset = st.floats(0.0, 50.0)


@DERANDOMIZED
@given(
    leader=st.tuples(coordinate, coordinate, angle),
    follower=st.tuples(coordinate, coordinate, angle),
    b=offset,
    turn=angle,
    shift=st.tuples(coordinate, coordinate),
)
def test_separation_bearing_is_invariant_under_rigid_motions(leader, follower, b, turn, shift):
    leader, follower = np.array(leader), np.array(follower)
    a, phi = separation_bearing(leader, follower, b=b)

    def move(pose):
        c, s = np.cos(turn), np.sin(turn)
        x, y = c * pose[0] - s * pose[1] + shift[0], s * pose[0] + c * pose[1] + shift[1]
        return np.array([x, y, pose[2] + turn])

    a_moved, phi_moved = separation_bearing(move(leader), move(follower), b=b)
    assert_allclose(a_moved, a, atol=1e-8)
    if a > 1e-3:
        assert abs(wrap_angle(phi_moved - phi)) < 1e-8


@DERANDOMIZED
@given(
    a=st.floats(0.0, 500.0),
    a_d=st.floats(0.0, 500.0),
    phi=angle,
    phi_d=angle,
    theta_m=angle,
    theta_n=angle,
    turn=angle,
)
def test_follower_error_depends_only_on_relative_headings(
    a, a_d, phi, phi_d, theta_m, theta_n, turn
):
    # Rotating the whole scene turns both headings by the same angle: the error is unchanged.
    kwargs = {"a": a, "a_d": a_d, "phi": phi, "phi_d": phi_d}
    error = follower_error(**kwargs, theta_m=theta_m, theta_n=theta_n)
    turned = follower_error(**kwargs, theta_m=theta_m + turn, theta_n=theta_n + turn)
    assert_allclose(turned[:2], error[:2], atol=1e-9)
    assert abs(wrap_angle(turned[2] - error[2])) < 1e-9
    # The error's size is the distance between the desired and the actual offset points.
    distance = np.hypot(
        a_d * np.cos(phi_d) - a * np.cos(phi), a_d * np.sin(phi_d) - a * np.sin(phi)
    )
    assert_allclose(np.hypot(error[0], error[1]), distance, atol=1e-9)


@DERANDOMIZED
@given(
    leader=st.tuples(coordinate, coordinate, angle),
    a=st.floats(1.0, 500.0),
    phi=angle,
    theta_n=angle,
    b=offset,
)
def test_follower_pose_round_trip_property(leader, a, phi, theta_n, b):
    follower = follower_pose_from_separation_bearing(leader, a=a, phi=phi, theta_n=theta_n, b=b)
    a_back, phi_back = separation_bearing(leader, follower, b=b)
    assert_allclose(a_back, a, rtol=1e-9, atol=1e-9)
    assert abs(wrap_angle(phi_back - phi)) < 1e-8


# --- the DOK law ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("v_m", "w_m", "k_a", "k_phi"),
    [(10.0, 0.0, 1.0, 2.0), (9.16, 0.2, 0.5, 0.8), (-5.0, -0.4, 2.0, 1.0)],
    ids=["straight", "circle", "reversing-turn"],
)
def test_dok_control_gives_exponential_convergence(rng, v_m, w_m, k_a, k_phi):
    # Closed loop of Eqs 12-14 integrated by solve_ivp; reference: the design's exponentials.
    b, a_d, phi_d = 10.0, 60.0, 2.5
    for case in range(5):
        a0, phi0 = rng.uniform(40.0, 120.0), phi_d + rng.uniform(-2.0, 2.0)
        theta_m0, theta_n0 = rng.uniform(-np.pi, np.pi, 2)

        def rhs(_t, state):
            a, phi, theta_m, theta_n = state
            v_n, w_n = dok_control(
                a=a, phi=phi, theta_m=theta_m, theta_n=theta_n, v_m=v_m, w_m=w_m,
                a_d=a_d, phi_d=phi_d, b=b, k_a=k_a, k_phi=k_phi,
            )  # fmt: skip
            a_dot, phi_dot, theta_n_dot = formation_rates(
                a=a, phi=phi, theta_m=theta_m, theta_n=theta_n, v_m=v_m, w_m=w_m,
                v_n=v_n, w_n=w_n, b=b,
            )  # fmt: skip
            return [a_dot, phi_dot, w_m, theta_n_dot]

        t = np.linspace(0.0, 5.0, 11)
        sol = solve_ivp(
            rhs, (0, 5), [a0, phi0, theta_m0, theta_n0], t_eval=t, rtol=1e-10, atol=1e-10
        )
        assert sol.success, sol.message
        assert_allclose(
            sol.y[0], a_d + (a0 - a_d) * np.exp(-k_a * t), atol=1e-6, err_msg=f"{case}"
        )
        assert_allclose(sol.y[1], phi_d + (phi0 - phi_d) * np.exp(-k_phi * t), atol=1e-7)


def test_dok_rollout_converges_behind_a_leader_on_a_circle():
    # Two real unicycles (exact steps, command held over dt): (a, phi) follow the
    # exponentials to O(k dt) (the deviation halves when dt does), and the formation settles
    # at (a_d, phi_d).
    b, a_d, phi_d, k_a, k_phi, dt = 10.0, 60.0, np.pi, 1.0, 1.5, 0.01
    leader0, follower0 = np.array([250.0, 150.0, 0.0]), np.array([150.0, 120.0, 0.5])
    leader, follower = dok_rollout(
        leader0, follower0, v_m=9.16, w_m=0.1, a_d=a_d, phi_d=phi_d, b=b, k_a=k_a,
        k_phi=k_phi, dt=dt, n_steps=1500,
    )  # fmt: skip
    assert leader.shape == follower.shape == (1501, 3)
    a, phi = separation_bearing(leader, follower, b=b)
    a0, phi0 = a[0], phi[0]
    t = dt * np.arange(1501)
    phi_gap = wrap_angle(phi0 - phi_d)
    assert_allclose(
        a, a_d + (a0 - a_d) * np.exp(-k_a * t), atol=0.01 * abs(a0 - a_d)
    )  # measured 0.17 %, O(dt)
    assert_allclose(
        wrap_angle(phi - phi_d), phi_gap * np.exp(-k_phi * t), atol=0.01 * abs(phi_gap)
    )
    assert abs(a[-1] - a_d) < 1e-3 and abs(wrap_angle(phi[-1] - phi_d)) < 1e-3
    # The leader's own path is the circle of radius v/w through its start.
    centre = leader0[:2] + (9.16 / 0.1) * np.array([0.0, 1.0])
    assert_allclose(np.hypot(*(leader[:, :2] - centre).T), 91.6, atol=1e-9)


def test_dok_rollout_is_batched():
    leader = np.array([[0.0, 0.0, 0.0], [100.0, 50.0, 1.0]])
    follower = np.array([[-80.0, 10.0, 0.0], [40.0, 20.0, 0.5]])
    kwargs = {"a_d": 60.0, "phi_d": np.pi, "b": 10.0, "k_a": 1.0, "k_phi": 1.0, "dt": 0.05}
    paths = dok_rollout(leader, follower, v_m=10.0, w_m=[0.0, 0.2], n_steps=30, **kwargs)
    for i, w_m in enumerate([0.0, 0.2]):
        one = dok_rollout(leader[i], follower[i], v_m=10.0, w_m=w_m, n_steps=30, **kwargs)
        assert_allclose(paths[0][:, i], one[0])
        assert_allclose(paths[1][:, i], one[1])


# --- bad input --------------------------------------------------------------------------------

RATES = {"a": 50.0, "phi": 3.0, "theta_m": 0.0, "theta_n": 0.1, "v_m": 5.0, "w_m": 0.1}
RATES |= {"v_n": 4.0, "w_n": 0.0, "b": 10.0}
ERROR = {"a": 50.0, "phi": 3.0, "a_d": 60.0, "phi_d": 3.1, "theta_m": 0.0, "theta_n": 0.1}
DOK = {k: v for k, v in RATES.items() if k not in ("v_n", "w_n")}
DOK |= {"a_d": 60.0, "phi_d": 3.1, "k_a": 1.0, "k_phi": 1.0}
ROLLOUT = {k: DOK[k] for k in ("v_m", "w_m", "a_d", "phi_d", "b", "k_a", "k_phi")}
POSE = [0.0, 0.0, 0.0]


def _call_rates(**changes):
    return formation_rates(**(RATES | changes))


def _call_error(**changes):
    return follower_error(**(ERROR | changes))


def _call_dok(**changes):
    return dok_control(**(DOK | changes))


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: _call_rates(a=0.0), "`a` must be positive"),
        (lambda: _call_rates(a=[10.0, -1.0]), "`a` must be positive"),
        (lambda: _call_rates(b=-1.0), "`b` must be >= 0"),
        (lambda: _call_rates(v_n=np.nan), "`v_n` must be finite"),
        (lambda: _call_rates(w_m=np.inf), "`w_m` must be finite"),
        (lambda: _call_rates(a=np.ones(3), phi=np.ones(4)), r"`phi` has batch shape \(4,\)"),
        (lambda: _call_error(a_d=-5.0), "`a_d` must be >= 0"),
        (lambda: _call_error(theta_n=np.nan), "`theta_n` must be finite"),
        (lambda: _call_error(a=np.ones(2), phi_d=np.ones(3)), "`phi_d` has batch shape"),
        (lambda: _call_dok(b=0.0), "`b` must be positive"),
        (lambda: _call_dok(k_phi=0.0), "`k_phi` must be positive"),
        (lambda: _call_dok(a=0.0), "`a` must be positive"),
        (lambda: separation_bearing(POSE, [0.0, 0.0], b=1.0), "`follower_pose` must have shape"),
        (lambda: separation_bearing([np.nan, 0.0, 0.0], POSE, b=1.0), "`leader_pose` must be"),
        (lambda: separation_bearing(POSE, POSE, b=-1.0), "`b` must be >= 0"),
        (
            lambda: separation_bearing(np.zeros((2, 3)), np.zeros((3, 3)), b=1.0),
            "`follower_pose` has batch shape",
        ),
        (
            lambda: follower_pose_from_separation_bearing(
                POSE, a=-1.0, phi=0.0, theta_n=0.0, b=1.0
            ),
            "`a` must be >= 0",
        ),
        (lambda: desired_follower_pose(POSE, a_d=10.0, phi_d=np.nan, b=1.0), "`phi_d` must be"),
        (lambda: offset_point(POSE, b=-2.0), "`b` must be >= 0"),
        (lambda: offset_point_velocity(POSE, v=1.0, omega=np.nan, b=1.0), "`omega` must be"),
        (lambda: unicycle_velocity(np.zeros((2, 3)), v=np.ones(3), omega=0.0), "`v` has batch"),
        (
            lambda: unicycle_step(np.zeros((2, 3)), v=1.0, omega=np.ones(4), dt=0.1),
            "`omega` has batch shape",
        ),
        (
            lambda: dok_rollout(POSE, POSE, **ROLLOUT, dt=0.0, n_steps=3),
            "`dt` must be a positive",
        ),
        (
            lambda: dok_rollout(POSE, POSE, **ROLLOUT, dt=0.1, n_steps=2.5),
            "`n_steps` must be a non-negative integer",
        ),
    ],
    ids=[
        "rates-a-zero", "rates-a-negative", "rates-b-negative", "rates-nan", "rates-inf",
        "rates-shapes", "error-a_d-negative", "error-nan", "error-shapes", "dok-b-zero",
        "dok-gain-zero", "dok-a-zero", "sb-short-pose", "sb-nan-pose", "sb-b-negative",
        "sb-shapes", "inverse-a-negative", "desired-nan", "offset-b-negative",
        "offset-velocity-nan", "velocity-shapes", "step-shapes", "rollout-dt", "rollout-n_steps",
    ],
)  # fmt: skip
def test_kinematics_rejects_bad_input(call, message):
    with pytest.raises(ValueError, match=message):
        call()


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"pose": [np.nan, 0.0, 0.0], "v": 1.0, "omega": 0.0, "dt": 0.1}, "`pose`"),
        ({"pose": [0.0, 0.0, 0.0], "v": np.nan, "omega": 0.0, "dt": 0.1}, "`v`"),
        ({"pose": [0.0, 0.0, 0.0], "v": 1.0, "omega": -np.inf, "dt": 0.1}, "`omega`"),
    ],
    ids=["pose", "v", "omega"],
)
def test_unicycle_step_refuses_non_finite_input(kwargs, name):
    pose = kwargs.pop("pose")
    with pytest.raises(ValueError, match=f"{name} must be finite"):
        unicycle_step(pose, **kwargs)


def test_unchecked_twins_give_the_checked_functions_bits(rng):
    # The simulator calls the unchecked twins on arrays it has checked: same bits, no checks.
    leader = rng.uniform(-200.0, 200.0, (7, 3))
    follower = rng.uniform(-200.0, 200.0, (7, 3))
    b = rng.uniform(0.0, 20.0, 7)
    a, phi = separation_bearing(leader, follower, b=b)
    a_u, phi_u = separation_bearing_unchecked(leader, follower, b)
    assert np.array_equal(a, a_u) and np.array_equal(phi, phi_u)
    a_d, phi_d = rng.uniform(10.0, 90.0, 7), rng.uniform(-np.pi, np.pi, 7)
    checked = follower_error(a=a, phi=phi, a_d=a_d, phi_d=phi_d, theta_m=leader[:, 2],
                             theta_n=follower[:, 2])  # fmt: skip
    unchecked = follower_error_unchecked(a, phi, a_d, phi_d, leader[:, 2], follower[:, 2])
    assert np.array_equal(checked, unchecked)
    v, omega = rng.uniform(0.0, 10.0, 7), rng.uniform(-1.0, 1.0, 7)
    assert np.array_equal(unicycle_step(leader, v=v, omega=omega, dt=0.1),
                          unicycle_step_unchecked(leader, v, omega, 0.1))  # fmt: skip
