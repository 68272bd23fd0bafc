"""Tests of formation.controllers: scaling, arbitration, leaders, followers, take-over."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from formation import constants
from formation.controllers import (
    FOLLOWER_KINDS,
    LEADER_KINDS,
    Arbitration,
    FuzzyLeader,
    OutputScaling,
    TakeOver,
    avoidance_error,
    formation_flc,
    goal_heading_error,
    hold_dropped,
    leader_ranges,
    make_controllers,
    paper_scaling,
    turn_side,
    ziegler_nichols_design,
)
from formation.fuzzy import paper_flc
from formation.kinematics import follower_error, separation_bearing
from formation.sensors import SensorModel, read_ranges
from formation.sim import ConstantController, Formation, Role, SimConfig, simulate
from formation.world import load_world, parse_world


def _empty_world(size=2000.0):
    # A world so large that walls are out of sensor range: only robots are ever seen.
    return parse_world({
        "name": "empty", "description": "walls out of sensor range", "size_px": [size, size],
        "px_per_cm": 1.8, "formation": {"a_d": 60.0, "phi_d_deg": 180.0, "b": 10.0},
        "start": {"x": size / 2, "y": size / 2, "heading_deg": 0.0},
        "target": {"x": size - 100.0, "y": size / 2, "radius": 20.0},
    })  # fmt: skip


# --- scaling and arbitration -------------------------------------------------------------


def test_paper_scaling_makes_the_it2_controller_cruise_at_9_16_px_s():
    # Section 3: the IT2 controller's reference velocity, 9.16 px/s, in open space.
    scaling = paper_scaling()
    rpm = paper_flc("it2").infer([300.0, 300.0, 300.0])[0]
    assert_allclose(scaling.velocity(rpm), constants.REFERENCE_VELOCITY_IT2_PX_S, rtol=1e-12)


def test_output_scaling_left_steering_turns_counter_clockwise():
    # LF is negative steering (errata F6); in the y-up frame a left turn is a positive omega.
    s = OutputScaling(px_s_per_rpm=0.03, steering_gain=1.0)
    assert s.omega(-90.0) == pytest.approx(math.pi / 2)
    assert s.omega(90.0) == pytest.approx(-math.pi / 2)
    assert_allclose(s.rpm(s.velocity([0.0, 200.0])), [0.0, 200.0])
    assert s.omega_rpm(2 * math.pi) == pytest.approx(60.0)


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf], ids=str)
def test_output_scaling_rejects_bad_gains(bad):
    with pytest.raises(ValueError, match="`px_s_per_rpm`"):
        OutputScaling(px_s_per_rpm=bad)
    with pytest.raises(ValueError, match="`steering_gain`"):
        OutputScaling(px_s_per_rpm=1.0, steering_gain=bad)


def test_arbitration_weight_is_a_clipped_ramp_of_the_nearest_reading(rng):
    arb = Arbitration(near_px=35.0, clear_px=105.0)
    r = rng.uniform(0, 300, size=(1000, 3))
    w = arb.goal_weight(r)
    nearest = r.min(axis=1)
    assert np.all((w >= 0) & (w <= 1))
    assert np.all(w[nearest <= 35.0] == 0) and np.all(w[nearest >= 105.0] == 1)
    mid = (nearest > 35.0) & (nearest < 105.0)
    assert_allclose(w[mid], (nearest[mid] - 35.0) / 70.0)
    with pytest.raises(ValueError, match="`clear_px`"):
        Arbitration(near_px=50.0, clear_px=40.0)


def test_goal_heading_error_against_atan2(rng):
    pose = rng.uniform([0, 0, -np.pi], [500, 450, np.pi], size=(200, 3))
    target = rng.uniform(0, 500, size=(200, 2))
    got = goal_heading_error(pose, target)
    bearing = np.arctan2(target[:, 1] - pose[:, 1], target[:, 0] - pose[:, 0])
    diff = np.angle(np.exp(1j * (bearing - pose[:, 2])))
    assert_allclose(np.exp(1j * got), np.exp(1j * diff), atol=1e-12)
    assert np.all((got > -np.pi) & (got <= np.pi))


def test_hold_dropped_keeps_the_last_valid_reading():
    used, last = hold_dropped([[10.0, 300.0, 50.0]], [[True, False, True]], [[1.0, 42.0, 3.0]])
    assert used.tolist() == [[10.0, 42.0, 50.0]] and last.tolist() == used.tolist()


@pytest.mark.parametrize(
    "sensor",
    [SensorModel(), SensorModel(beam_width=0.0, rays_per_beam=1)],
    ids=["beams", "rays"],
)
def test_leader_ranges_equal_what_the_sensors_read_of_the_leader(rng, sensor):
    # Reference: the simulator's own sensing, in a world whose walls are out of range, with
    # the leader the only thing to see.
    w = _empty_world()
    for _ in range(30):
        follower = np.array([1000.0, 1000.0, rng.uniform(-np.pi, np.pi)])
        ahead = rng.uniform(-0.9, 0.9) + follower[2]
        dist = rng.uniform(40.0, 250.0)
        leader = np.array([1000 + dist * np.cos(ahead), 1000 + dist * np.sin(ahead), 0.0])
        seen = read_ranges(w, np.stack([follower, leader]), sensor=sensor)[0]
        expected = leader_ranges(follower, leader, True, sensor=sensor)
        got = np.where(np.isfinite(expected), expected, sensor.max_range)
        assert_allclose(np.minimum(got, sensor.max_range), seen, atol=1e-3)


# --- avoidance helpers ----------------------------------------------------------------------


def test_turn_side_keeps_its_choice_inside_the_band_and_follows_clear_differences():
    r = np.array([[100.0, 50.0, 90.0], [100.0, 50.0, 50.0], [40.0, 50.0, 100.0]])
    assert turn_side(r, [-1.0, -1.0, 1.0], hysteresis_px=20.0).tolist() == [-1.0, 1.0, -1.0]
    assert turn_side(r[:1], hysteresis_px=20.0).tolist() == [1.0]


def test_avoidance_error_signs_follow_table_1():
    e = avoidance_error([[300.0, 0.0, 300.0], [0.0, 300.0, 300.0], [300.0, 300.0, 0.0],
                         [300.0, 300.0, 300.0]])  # fmt: skip
    assert e[0] > 0  # front blocked, tie: left (rule 6)
    assert e[1] < 0  # near left: turn right (rule 4)
    assert e[2] > 0  # near right: turn left (rule 7 read as LF)
    assert e[3] == 0.0


# --- leaders -------------------------------------------------------------------------------


def _leader_run(kind, world, *, t_max=60.0, **kwargs):
    cs = make_controllers(kind, "it2", b=world.formation.b, **kwargs)
    return simulate(world, leader=cs.leader, follower=cs.follower, seeds=[0], formation=0,
                    config=SimConfig(t_max=t_max))  # fmt: skip


@pytest.mark.parametrize("kind", LEADER_KINDS)
def test_every_leader_reaches_the_target_in_open_space(kind):
    res = _leader_run(kind, load_world("open"), t_max=120.0)
    s = res.summary().iloc[0]
    assert s.arrived and s.collisions == 0, f"{kind}: {s.outcome}"


@pytest.mark.parametrize("kind", ["it2", "t1-8", "t1-27"])
def test_fuzzy_leader_cruises_at_its_controllers_open_space_velocity(kind):
    # Far from everything the leader drives at the scaled fuzzy output (9.16 px/s for IT2).
    w = _empty_world()
    res = _leader_run(kind, w, t_max=5.0)
    flc_rpm = paper_flc(kind).infer([300.0, 300.0, 300.0])[0]
    assert_allclose(res.velocity[-1, 0, 0, 0], paper_scaling().velocity(flc_rpm), rtol=1e-9)


def test_fuzzy_leader_turns_away_from_a_wall_on_its_left():
    # A wall 50 px to the robot's upper left; the target straight ahead, so only avoidance
    # can turn it: it must turn right (omega < 0).
    leader = FuzzyLeader(paper_flc("it2"), scaling=paper_scaling())
    from formation.sim import Observation

    n = 1
    obs = Observation(
        t=np.zeros(n), dt=0.1, pose=np.array([[[100.0, 100.0, 0.0]]]),
        velocity=np.zeros((n, 1, 2)), ranges=np.array([[[40.0, 300.0, 300.0]]]),
        valid=np.ones((n, 1, 3), bool), target=np.array([[400.0, 100.0]]),
        target_radius=np.full(n, 20.0), role=np.zeros((n, 1), int),
        leader_index=np.full((n, 1), -1), leader_pose=np.zeros((n, 1, 3)),
        leader_velocity=np.zeros((n, 1, 2)), leader_visible=np.zeros((n, 1), bool),
        a_d=np.zeros((n, 1)), phi_d=np.zeros((n, 1)), b=np.zeros((n, 1)),
        alive=np.ones((n, 1), bool), crashed=np.zeros((n, 1), bool),
        present=np.ones((n, 1), bool),
    )  # fmt: skip
    v, omega, _ = leader(obs, leader.init_state(1, 1))
    assert omega[0, 0] < -0.5 and v[0, 0] > 0


def test_ziegler_nichols_design_uses_the_documented_models():
    cfg = SimConfig()
    d = ziegler_nichols_design(cfg, b=10.0)
    assert d.models["heading"].lag_s == cfg.omega_max / cfg.alpha_max
    assert d.models["x"].lag_s == cfg.v_max / cfg.accel_max
    assert d.models["y"].gain == 10.0 and d.models["heading"].delay_s == cfg.dt
    # Ku of a loop scales as 1 / K: the e_y loop (K = b) has a tenth of the heading loop's.
    assert_allclose(d.ultimate["y"][0] * 10.0, d.ultimate["heading"][0], rtol=1e-9)
    assert_allclose(d.gains["heading"].kp, 0.6 * d.ultimate["heading"][0])


# --- followers -----------------------------------------------------------------------------


@pytest.mark.parametrize("kind", FOLLOWER_KINDS)
def test_follower_on_its_spot_behind_a_straight_leader_keeps_the_leaders_speed(kind):
    # At zero Eq. 16 error, behind a leader driving straight at 8 px/s, every follower
    # drives at the leader's velocity, straight on (the feed-forward of errata C3). Averaged
    # over the last 3 s: the Ziegler-Nichols PID settles into a small limit cycle against the
    # rate-limited actuator (about +-1.5 px/s here), which its linear model does not capture.
    w = _empty_world()
    cs = make_controllers("it2", kind, b=w.formation.b)
    f = Formation.from_world(w, 1)
    lead = ConstantController(8.0, 0.0)
    start = f.start_poses(w.start)
    res = simulate(w, leader=lead, follower=cs.follower, seeds=[0], formation=f,
                   start_poses=start, config=SimConfig(t_max=12.0))  # fmt: skip
    late = res.velocity[-30:, 0, 1]
    assert_allclose(late[:, 0].mean(), 8.0, atol=0.2)
    assert np.abs(late[:, 1]).max() < 0.02
    # The leader starts from rest; the follower's feed-forward lags by one period (0.8 px).
    assert res.summary().formation_rmse_px.iloc[0] < 1.5


@pytest.mark.parametrize("kind", FOLLOWER_KINDS)
def test_follower_closes_a_formation_error(kind):
    # The follower starts 40 px to the side of its spot behind a straight-driving leader;
    # the offset point's error must shrink.
    w = _empty_world()
    cs = make_controllers("it2", kind, b=w.formation.b)
    f = Formation.from_world(w, 1)
    start = f.start_poses(w.start)
    start[1, 1] += 40.0
    res = simulate(w, leader=ConstantController(6.0, 0.0), follower=cs.follower, seeds=[0],
                   formation=f, start_poses=start, config=SimConfig(t_max=40.0))  # fmt: skip

    def error(k):
        p = res.poses[k, 0]
        a, phi = separation_bearing(p[0], p[1], b=f.b[1])
        e = follower_error(a=a, phi=phi, a_d=f.a_d[1], phi_d=f.phi_d[1], theta_m=p[0, 2],
                           theta_n=p[1, 2])  # fmt: skip
        return float(np.hypot(e[0], e[1]))

    assert error(0) == pytest.approx(40.0, abs=1e-6)
    assert error(res.steps[0]) < 10.0, f"{kind}: error {error(res.steps[0]):.1f} px"
    assert res.summary().collisions.iloc[0] == 0


def test_formation_flc_reads_velocity_relative_to_md_and_steers_toward_the_spot():
    for kind in ("it2", "t1"):
        flc = formation_flc(kind)
        y = flc.infer([[0.0, 0.0], [100.0, 0.0], [-100.0, 0.0], [0.0, 60.0], [0.0, -60.0]])
        assert y[0, 0] == pytest.approx(200.0) and abs(y[0, 1]) < 1e-9
        assert y[1, 0] > 250 and y[2, 0] < 150  # spot ahead: faster; behind: slower
        assert y[3, 1] < -30 and y[4, 1] > 30  # spot to the left: LF (negative); right: RG


def test_make_controllers_rejects_unknown_kinds():
    with pytest.raises(ValueError, match="`leader`"):
        make_controllers("desai", "it2")
    with pytest.raises(ValueError, match="`follower`"):
        make_controllers("it2", "fuzzy")


# --- take-over -----------------------------------------------------------------------------


@pytest.mark.parametrize("mode", ["stop", "disappear"])
def test_follower_takes_over_when_its_leader_fails(mode):
    w = load_world("open")
    cs = make_controllers("it2", "it2", b=w.formation.b)
    cfg = SimConfig(t_max=150.0, leader_fails_at=10.0, leader_failure=mode)
    res = simulate(w, leader=cs.leader, follower=cs.follower, supervisor=cs.supervisor,
                   seeds=[0], config=cfg)  # fmt: skip
    s = res.summary().iloc[0]
    detect = cs.supervisor.detect_after_s
    # "stop": the leader must stay still for detect_after_s (the window's first sample may
    # be the last moving step, under 1 px away: up to two periods early); "disappear": seen
    # at once.
    expected = 10.0 + (detect if mode == "stop" else 0.0)
    assert s.leader_failed and s.arrived and s.collisions == 0
    assert expected - 0.25 <= s.takeover_time_s <= expected + 0.25
    assert res.roles[-1, 0, 1] == Role.LEADER


def test_no_takeover_without_a_failure():
    w = load_world("open")
    cs = make_controllers("it2", "it2", b=w.formation.b)
    res = simulate(w, leader=cs.leader, follower=cs.follower, supervisor=cs.supervisor,
                   seeds=[0], config=SimConfig(t_max=150.0))  # fmt: skip
    assert np.isnan(res.summary().takeover_time_s.iloc[0])


def test_takeover_in_a_tree_nearest_follower_leads_and_the_other_reattaches():
    # Two followers of robot 0 (a V): when 0 stops, the one nearer to it takes over and the
    # other follows the new leader.
    w = _empty_world()
    f = Formation(
        leader_index=(-1, 0, 0),
        a_d=(0.0, 60.0, 90.0),
        phi_d=(0.0, math.radians(150), math.radians(-150)),
        b=(10.0, 10.0, 10.0),
    )
    start = f.start_poses(w.start)
    sup = TakeOver(dt=0.1, detect_after_s=1.0)
    res = simulate(w, leader=ConstantController(5.0, 0.0), follower=ConstantController(0, 0),
                   supervisor=sup, seeds=[0], formation=f, start_poses=start,
                   config=SimConfig(t_max=4.0, leader_fails_at=0.5))  # fmt: skip
    roles, lidx = res.roles[-1, 0], res.leader_index[-1, 0]
    assert roles.tolist() == [Role.FOLLOWER, Role.LEADER, Role.FOLLOWER]
    assert lidx.tolist() == [1, -1, 1]


def test_takeover_rejects_bad_parameters():
    with pytest.raises(ValueError, match="`detect_after_s`"):
        TakeOver(dt=0.1, detect_after_s=0.0)


@pytest.mark.parametrize(
    "ranges",
    [[np.nan, 100.0, 100.0], [100.0, -1.0, 100.0], [100.0, 100.0, np.inf]],
    ids=["nan", "negative", "inf"],
)
def test_avoidance_helpers_refuse_bad_ranges(ranges):
    for call in (avoidance_error, turn_side):
        with pytest.raises(ValueError, match="`ranges` must be finite and non-negative"):
            call(np.array(ranges))
    with pytest.raises(ValueError, match=r"`ranges` must have shape \(\.\.\., 3\)"):
        avoidance_error([1.0, 2.0])
