"""Tests of formation.faults and of the simulator under faults (issue 7).

What must hold under every fault: no NaN or infinity in any state, no robot inside the
world's geometry or through a wall, and a summary and an events table that say what happened.
Faults the simulator already had tests for elsewhere: random dropout (test_sensors, test_sim),
non-finite commands and actuator limits, robots spawned overlapping (rejected), a leader that
fails or crashes (test_sim).
"""

import math
from dataclasses import replace

import numpy as np
import pytest
from numpy.testing import assert_allclose

from formation import constants
from formation.faults import FAULT_KINDS, Fault
from formation.sensors import read_ranges
from formation.sim import ConstantController, GoToTarget, SimConfig, simulate
from formation.studies.scenario import run_scenario
from formation.world import disc_clearance, load_world, parse_world

R = constants.ROBOT_RADIUS_PX
MAX = constants.SENSOR_MAX_RANGE_PX


class Spy:
    """Drives at a constant command and keeps every observation it gets."""

    def __init__(self, v=0.0, omega=0.0):
        self.v, self.omega, self.seen = v, omega, []

    def init_state(self, n_runs, n_robots):
        return {}

    def __call__(self, obs, state):
        self.seen.append(obs)
        return np.full(obs.role.shape, self.v), np.full(obs.role.shape, self.omega), state


def _assert_sound(res, world):
    """No NaN or infinity in any state, and no robot disc inside geometry, ever."""
    for name in ("poses", "velocity", "commands", "ranges"):
        assert np.isfinite(getattr(res, name)).all(), name
    present = res.present
    gap = disc_clearance(world, res.poses[..., :2], radius=R)
    assert gap[present].min() >= -1e-6


def _faults(res, kind="fault"):
    return res.events[res.events.kind == kind]


# --- the Fault record ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"kind": "sensor-melted", "robot": 0}, "`kind`"),
        ({"kind": "sensor-nan", "robot": -1}, "`robot`"),
        ({"kind": "sensor-nan", "robot": 1.0}, "`robot`"),
        ({"kind": "sensor-nan", "robot": 0, "sensor": -2}, "`sensor`"),
        ({"kind": "sensor-nan", "robot": 0, "start_s": math.nan}, "`start_s`"),
        ({"kind": "sensor-nan", "robot": 0, "start_s": 3.0, "end_s": 3.0}, "`end_s`"),
        ({"kind": "robot-failure", "robot": 0, "end_s": 9.0}, "`end_s`"),
        ({"kind": "robot-failure", "robot": 0, "sensor": 1}, "`sensor`"),
        ({"kind": "actuator-saturation", "robot": 0, "level": -0.1}, "`level`"),
        ({"kind": "robot-failure", "robot": 0, "mode": "explode"}, "`mode`"),
    ],
    ids=["kind", "robot-negative", "robot-float", "sensor", "start-nan", "empty-window",
         "failure-ends", "failure-sensor", "level", "mode"],
)  # fmt: skip
def test_fault_rejects_bad_values(kwargs, name):
    with pytest.raises(ValueError, match=name):
        Fault(**kwargs)


def test_sim_config_and_simulate_reject_bad_faults():
    with pytest.raises(TypeError, match="`faults`"):
        SimConfig(faults=("sensor-nan",))
    cfg = SimConfig(t_max=1.0, faults=(Fault("sensor-nan", robot=2),))
    with pytest.raises(ValueError, match="`faults` entry 0 names robot 2"):
        simulate(load_world("open"), leader=GoToTarget(), follower=GoToTarget(), seeds=[0],
                 config=cfg)  # fmt: skip
    cfg = SimConfig(t_max=1.0, faults=(Fault("sensor-nan", robot=0, sensor=3),))
    with pytest.raises(ValueError, match="names sensor 3"):
        simulate(load_world("open"), leader=GoToTarget(), follower=GoToTarget(), seeds=[0],
                 config=cfg)  # fmt: skip


# --- sensor faults ---------------------------------------------------------------------------


def test_sensor_dropout_window_is_invalid_at_max_range():
    w = load_world("six-obstacles")
    spy = Spy(6.0, 0.0)
    fault = Fault("sensor-dropout", robot=0, start_s=1.0, end_s=2.0, sensor=1)
    res = simulate(w, leader=spy, follower=Spy(), seeds=[0],
                   config=SimConfig(t_max=3.0, faults=(fault,)))  # fmt: skip
    t = np.array([o.t[0] for o in spy.seen])
    valid = np.array([o.valid[0, 0] for o in spy.seen])
    ranges = np.array([o.ranges[0, 0] for o in spy.seen])
    inside = (t >= 1.0 - 1e-9) & (t < 2.0 - 1e-9)
    assert inside.sum() == 10 and not valid[inside, 1].any() and valid[~inside].all()
    assert np.all(ranges[inside, 1] == MAX) and ranges[~inside, 1].min() < MAX
    assert valid[:, [0, 2]].all()  # the other sensors are untouched
    s = res.summary().iloc[0]
    assert s.faults_injected == 1 and s.nonfinite_readings == 0
    ev = _faults(res)
    assert ev.t.tolist() == [pytest.approx(1.0)] and ev.detail.iloc[0] == "sensor-dropout front"


def test_nan_readings_never_reach_a_controller_or_a_state():
    w = load_world("six-obstacles")
    spy = Spy(9.0, 0.3)
    fault = Fault("sensor-nan", robot=0, start_s=0.5)
    res = simulate(w, leader=spy, follower=Spy(9.0, 0.0), seeds=[0, 1],
                   config=SimConfig(t_max=4.0, faults=(fault,)))  # fmt: skip
    for obs in spy.seen:
        assert np.isfinite(obs.ranges).all()
        late = obs.t >= 0.5 - 1e-9
        assert not obs.valid[late, 0].any() and np.all(obs.ranges[late, 0] == MAX)
    _assert_sound(res, w)
    s = res.summary()
    # Three NaN readings per step from t = 0.5 until each run ended.
    steps_after = res.steps - 5
    assert s.nonfinite_readings.tolist() == (3 * steps_after).tolist()
    assert s.faults_injected.tolist() == [1, 1]


def test_stuck_sensor_holds_its_onset_value_while_the_world_changes():
    # The leader drives at a wall 400 px away; its front sensor sticks at t = 2 s.
    w = load_world("open")
    spy = Spy(12.0, 0.0)
    fault = Fault("sensor-stuck", robot=0, start_s=2.0, sensor=1)
    res = simulate(w, leader=spy, follower=Spy(), seeds=[0],
                   config=SimConfig(t_max=12.0, faults=(fault,)))  # fmt: skip
    t = np.array([o.t[0] for o in spy.seen])
    front = np.array([o.ranges[0, 0, 1] for o in spy.seen])
    # Reference: the exact readings at the recorded poses (read_ranges, noise-free).
    k = np.arange(len(spy.seen))
    true = read_ranges(w, res.poses[k, 0])[:, 0, 1]
    stuck = t >= 2.0 - 1e-9
    assert_allclose(front[~stuck], true[~stuck], atol=1e-3)
    assert np.all(front[stuck] == front[stuck][0])
    assert_allclose(front[stuck][0], true[stuck][0], atol=1e-3)
    assert true[-1] < front[-1] - 50  # the wall came nearer; the sensor did not notice
    assert all(o.valid[0, 0, 1] for o in spy.seen)  # a stuck sensor does not know it
    assert res.summary().faults_injected.iloc[0] == 1


def test_stuck_front_sensor_leads_a_fuzzy_leader_into_a_wall_but_not_through_it():
    # With its front sensor stuck at "nothing ahead", the IT2 leader may hit what is in
    # front; the simulator stops it at the contact point and reports the crash.
    w = load_world("six-obstacles")
    cfg = SimConfig(t_max=45.0, faults=(Fault("sensor-stuck", robot=0, start_s=0.0),))
    sc = run_scenario(w, leader="it2", follower="it2", config=cfg, seeds=[0, 1])
    _assert_sound(sc.result, w)
    s = sc.result.summary()
    assert (s.faults_injected == 1).all()
    crashes = _faults(sc.result, "crash")
    assert (s.collisions == crashes.groupby("run").size().reindex(s.run, fill_value=0)).all()


# --- actuators, robots ------------------------------------------------------------------------


def test_actuator_saturation_caps_what_the_robot_applies():
    w = load_world("open")
    fault = Fault("actuator-saturation", robot=0, start_s=1.0, level=0.25)
    cfg = SimConfig(t_max=4.0, faults=(fault,))
    res = simulate(w, leader=ConstantController(1e6, 50.0), follower=ConstantController(0, 0),
                   seeds=[0], config=cfg)  # fmt: skip
    v, omega = res.velocity[:, 0, 0, 0], res.velocity[:, 0, 0, 1]
    t = np.arange(len(v)) * cfg.dt  # velocity[k] was applied over the step ending at t[k]
    late = t > 1.0 + 1e-9
    assert v[late].max() <= 0.25 * cfg.v_max + 1e-12
    assert np.abs(omega[late]).max() <= 0.25 * cfg.omega_max + 1e-12
    assert v[~late].max() > 0.25 * cfg.v_max  # before the fault the limits were higher
    _assert_sound(res, w)
    assert res.summary().faults_injected.iloc[0] == 1


@pytest.mark.parametrize("mode", ["stop", "disappear"])
def test_leader_failure_fault_stops_it_and_is_reported(mode):
    w = load_world("open")
    fault = Fault("robot-failure", robot=0, start_s=3.0, mode=mode)
    res = simulate(w, leader=GoToTarget(), follower=GoToTarget(), seeds=[0],
                   config=SimConfig(t_max=10.0, faults=(fault,)))  # fmt: skip
    k = round(3.0 / 0.1)
    assert np.all(res.poses[k:, 0, 0] == res.poses[k, 0, 0])  # it never moves again
    assert res.present[k:, 0, 0].all() == (mode == "stop")
    s = res.summary().iloc[0]
    assert s.leader_failed and s.faults_injected == 1
    assert _faults(res).detail.tolist() == [f"robot-failure ({mode})"]


def test_follower_failure_leaves_the_leader_to_finish():
    w = load_world("open")
    fault = Fault("robot-failure", robot=1, start_s=2.0, mode="disappear")
    res = simulate(w, leader=GoToTarget(), follower=GoToTarget(), seeds=[0],
                   config=SimConfig(t_max=120.0, faults=(fault,)))  # fmt: skip
    s = res.summary().iloc[0]
    assert s.outcome == "arrived" and not s.leader_failed and s.faults_injected == 1
    assert not res.present[-1, 0, 1] and res.present[-1, 0, 0]
    _assert_sound(res, w)


def test_follower_crash_into_a_wall_leaves_the_leader_to_finish():
    # The follower is started facing the south wall and drives into it at full speed.
    w = load_world("open")
    poses = [[w.start[0], w.start[1], 0.0], [200.0, 60.0, -np.pi / 2]]

    class Split:
        def init_state(self, n_runs, n_robots):
            return {}

        def __call__(self, obs, state):
            v = np.where(obs.role == 0, 0.0, 12.0)
            return v, np.zeros(v.shape), state

    res = simulate(w, leader=GoToTarget(), follower=Split(), seeds=[0], start_poses=poses,
                   config=SimConfig(t_max=120.0))  # fmt: skip
    s = res.summary().iloc[0]
    assert s.outcome == "arrived" and s.collisions == 1 and not s.leader_failed
    assert _faults(res, "crash").robot.tolist() == [1]
    _assert_sound(res, w)


# --- a control period much longer than usual --------------------------------------------------


@pytest.mark.parametrize("dt", [1.0, 2.5], ids=["10x", "25x"])
def test_long_control_period_never_passes_a_thin_wall(dt):
    # A robot at full speed moves v_max dt = 30 px per step at dt = 2.5 s, close to a robot's
    # diameter: a wall of zero thickness still stops it at the contact point.
    doc = {"name": "wall", "description": "", "size_px": [400, 200], "px_per_cm": 1.8,
           "start": {"x": 100, "y": 100, "heading_deg": 0},
           "target": {"x": 360, "y": 100, "radius": 10},
           "walls": [{"points": [[201.3, 0], [201.3, 200]]}]}  # fmt: skip
    w = parse_world(doc, require_reachable=False)
    cfg = SimConfig(dt=dt, t_max=60.0, accel_max=1e6)
    res = simulate(w, leader=ConstantController(12.0, 0.0), follower=ConstantController(0, 0),
                   seeds=[0], formation=0, config=cfg)  # fmt: skip
    x = res.poses[:, 0, 0, 0]
    assert x.max() <= 201.3 - R + 1e-9 and res.crashed[-1, 0, 0]
    assert_allclose(x[-1], 201.3 - R, atol=1e-5)
    _assert_sound(res, w)


def test_long_control_period_fuzzy_formation_stays_sound():
    # The paper's controllers at ten times the usual period in the six-obstacle world.
    w = load_world("six-obstacles")
    cfg = replace(SimConfig(), dt=1.0, t_max=120.0)
    sc = run_scenario(w, leader="it2", follower="it2", config=cfg, seeds=[0, 1])
    _assert_sound(sc.result, w)
    gap = np.hypot(*np.moveaxis(sc.result.poses[..., 0, :2] - sc.result.poses[..., 1, :2], -1, 0))
    both = sc.result.present.all(axis=-1)
    assert gap[both].min() >= 2 * R - 1e-6  # the two discs never overlap


# --- everything at once -----------------------------------------------------------------------


def test_every_fault_at_once_keeps_the_state_sound_and_is_counted():
    w = load_world("six-obstacles")
    faults = (
        Fault("sensor-dropout", robot=0, start_s=2.0, end_s=6.0, sensor=0),
        Fault("sensor-nan", robot=1, start_s=1.0, end_s=20.0),
        Fault("sensor-stuck", robot=0, start_s=8.0, end_s=15.0, sensor=2),
        Fault("actuator-saturation", robot=1, start_s=5.0, level=0.5),
        Fault("robot-failure", robot=0, start_s=30.0),
    )
    assert {f.kind for f in faults} == set(FAULT_KINDS)
    cfg = SimConfig(t_max=45.0, faults=faults)
    sc = run_scenario(w, leader="it2", follower="it2", config=cfg, seeds=[0, 1],
                      sensor_noise=2.0)  # fmt: skip
    _assert_sound(sc.result, w)
    s = sc.result.summary()
    started = _faults(sc.result).groupby("run").size()
    assert s.faults_injected.tolist() == started.reindex(s.run, fill_value=0).tolist()
    long_runs = s.t_end_s > 30.0
    assert (s.faults_injected[long_runs] == 5).all() and s.leader_failed[long_runs].all()


def test_a_fault_in_some_runs_leaves_the_others_bit_for_bit():
    # Run 1 of three has its leader's sensors stuck; runs 0 and 2 equal a fault-free batch.
    w = load_world("four-obstacles")
    fault = Fault("sensor-stuck", robot=0, start_s=1.0, runs=(1,))
    cfg = SimConfig(t_max=8.0, sensor=replace(SimConfig().sensor, noise_sigma=1.0))
    faulty = run_scenario(w, leader="it2", follower="it2", seeds=[0, 1, 2],
                          config=replace(cfg, faults=(fault,))).result  # fmt: skip
    clean = run_scenario(w, leader="it2", follower="it2", seeds=[0, 1, 2], config=cfg).result
    for r in (0, 2):
        assert np.array_equal(faulty.poses[:, r], clean.poses[:, r])
    assert not np.array_equal(faulty.ranges[:, 1], clean.ranges[:, 1])
    assert faulty.summary().faults_injected.tolist() == [0, 1, 0]
    with pytest.raises(ValueError, match="names runs"):
        simulate(w, leader=GoToTarget(), follower=GoToTarget(), seeds=[0],
                 config=SimConfig(t_max=1.0, faults=(replace(fault, runs=(4,)),)))  # fmt: skip
    with pytest.raises(ValueError, match="`runs`"):
        Fault("sensor-nan", robot=0, runs=[1])
