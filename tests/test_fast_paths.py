"""The engine's fast paths against the reference numpy paths: equal arrays, not close ones.

The simulator calls the controllers through ``masked`` (only the robots whose command is
used), the follower models its leader's echo with a compiled kernel, the fuzzy systems stack
matrix products and the take-over checks a still leader's window lazily. Each must give the
reference path's bits exactly (the sensing kernel's own tests are in test_sensors.py).
"""

import numpy as np
import pytest

from formation import numerics
from formation.controllers import TakeOver, leader_ranges, make_controllers
from formation.controllers.common import leader_ranges_compiled
from formation.kinematics import wrap_angle
from formation.sensors import SensorModel
from formation.sim import SimConfig, simulate
from formation.world import load_world

SENSORS = {
    "beams": SensorModel(),
    "rays": SensorModel(beam_width=0.0, rays_per_beam=1),
    "four-wide-beams": SensorModel(beam_width=0.8, rays_per_beam=5, angles=(0.9, 0.2, -0.5, -1.4)),
}


@pytest.mark.parametrize("sensor", SENSORS.values(), ids=SENSORS.keys())
@pytest.mark.parametrize("shape", [(1,), (700,), (40, 3)], ids=["one", "rows", "batch"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_leader_ranges_kernel_equals_numpy_bit_for_bit(sensor, shape, seed):
    rng = np.random.default_rng(seed)
    xy, turn = rng.uniform(0, 100, (*shape, 2)), rng.uniform(-4, 4, (*shape, 1))
    pose = np.concatenate([xy, turn], axis=-1)
    # Leaders near (some inside the disc), far and behind; a few exactly on a ray's axis.
    shift, turn = rng.normal(0, 30, (*shape, 2)), rng.uniform(-4, 4, (*shape, 1))
    leader = pose + np.concatenate([shift, turn], axis=-1)
    leader.reshape(-1, 3)[::7, :2] = pose.reshape(-1, 3)[::7, :2] + [40.0, 0.0]
    pose.reshape(-1, 3)[::7, 2] = 0.0
    visible = rng.random(shape) < 0.8
    fast = leader_ranges_compiled(pose, leader, visible, sensor=sensor)
    slow = leader_ranges(pose, leader, visible, sensor=sensor)
    assert fast.shape == slow.shape == (*shape, len(sensor.angles))
    if slow.size > 9:  # both cases exercised
        assert np.isfinite(slow).any() and np.isinf(slow).any()
    np.testing.assert_array_equal(fast, slow)


def _lost_reference(sup, obs, leader_index, state):
    # TakeOver.lost as first written: every robot's full window checked against its leader's
    # current pose.
    has = leader_index >= 0
    visible = obs.leader_visible & has
    history, pose = state["history"].copy(), obs.leader_pose
    runs, robots = np.nonzero(visible)
    history[runs, robots, (state["count"] % sup.window)[runs, robots]] = pose[runs, robots]
    count = np.where(visible, state["count"] + 1, state["count"])
    rel = history - pose[..., None, :]
    moved = np.max(numerics.hypot(rel[..., 0], rel[..., 1]), axis=-1)
    turned = np.max(np.abs(wrap_angle(rel[..., 2])), axis=-1)
    still = (count >= sup.window) & (moved <= sup.still_px) & (turned <= sup.still_rad)
    return has & obs.alive & (~visible | still), history, count


class _Obs:
    def __init__(self, leader_pose, leader_visible, alive):
        self.leader_pose, self.leader_visible, self.alive = leader_pose, leader_visible, alive


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_takeover_lost_equals_the_full_window_check(seed):
    # Leaders that move, stop, turn on the spot and vanish, over more steps than the window.
    rng = np.random.default_rng(seed)
    sup = TakeOver(dt=0.5, detect_after_s=2.0)
    n_runs, n_robots = 60, 3
    state = sup.init_state(n_runs, n_robots)
    leader_index = np.where(rng.random((n_runs, n_robots)) < 0.8, 0, -1)
    pose = rng.uniform(0, 100, (n_runs, n_robots, 3))
    mode = rng.integers(0, 4, (n_runs, n_robots))  # moving, still, tiny drift, turning
    for _ in range(3 * sup.window):
        step = np.select([mode == 0, mode == 2], [2.0, 0.04], 0.0)[..., None] * [1.0, 0.5, 0.0]
        turn = np.where(mode == 3, 0.3, 0.0)
        pose = pose + step + np.stack([0 * turn, 0 * turn, turn], axis=-1)
        seen, alive = rng.random((2, n_runs, n_robots)) < [[[0.95]], [[0.97]]]
        obs = _Obs(pose, seen, alive)
        lost, new = sup.lost(obs, leader_index, state)
        ref_lost, ref_history, ref_count = _lost_reference(sup, obs, leader_index, state)
        np.testing.assert_array_equal(lost, ref_lost)
        np.testing.assert_array_equal(new["history"], ref_history)
        np.testing.assert_array_equal(new["count"], ref_count)
        state = new
    assert lost.any() and not lost.all()


class _Unmasked:
    """A controller seen without its ``masked`` method: the simulator's reference path."""

    def __init__(self, ctrl):
        self.ctrl = ctrl

    def init_state(self, n_runs, n_robots):
        return self.ctrl.init_state(n_runs, n_robots)

    def __call__(self, obs, state):
        return self.ctrl(obs, state)


_RECORDED = ("poses", "velocity", "commands", "ranges", "valid", "roles", "leader_index",
             "crashed", "present", "steps")  # fmt: skip


@pytest.mark.parametrize(
    ("env", "leader", "follower", "n_followers", "config"),
    [
        ("six-obstacles", "it2", "it2", 1, SimConfig(t_max=20.0)),
        ("complex", "it2", "it2", 1, SimConfig(
            t_max=20.0, actuator_noise=0.05,
            sensor=SensorModel(noise_sigma=2.0, bias=0.5, dropout_prob=0.05))),
        ("six-obstacles", "t1-8", "t1-27", 2, SimConfig(
            t_max=20.0, leader_fails_at=6.0, sensor=SensorModel(noise_sigma=1.0))),
        ("four-obstacles", "it2", "it2", 0, SimConfig(
            t_max=10.0, sensor=SensorModel(noise_sigma=2.0, dropout_prob=0.1))),
        ("circle", "it2", "pid", 1, SimConfig(
            t_max=10.0, leader_fails_at=4.0, leader_failure="disappear",
            sensor=SensorModel(noise_sigma=2.0))),
    ],
    ids=["it2-six", "it2-complex-noisy", "t1-three-robots-failure", "leader-alone", "it2-pid"],
)  # fmt: skip
def test_simulate_masked_controllers_equal_the_full_calls(env, leader, follower, n_followers,
                                                          config):  # fmt: skip
    world = load_world(env)
    cs = make_controllers(leader, follower, config=config, b=world.formation.b)
    seeds = [3, 17, 40, 41, 99]
    start = None
    if n_followers == 2:  # a column of three does not fit behind the start: a triangle
        x, y = world.start[0], world.start[1]
        start = [[x, y, 0.0], [x - 40.0, y - 30.0, 0.0], [x - 40.0, y + 30.0, 0.0]]
    common = {"supervisor": cs.supervisor, "seeds": seeds, "config": config,
              "formation": n_followers, "start_poses": start}  # fmt: skip
    fast = simulate(world, leader=cs.leader, follower=cs.follower, **common)
    slow = simulate(world, leader=_Unmasked(cs.leader), follower=_Unmasked(cs.follower), **common)
    for name in _RECORDED:
        np.testing.assert_array_equal(getattr(fast, name), getattr(slow, name), err_msg=name)
    assert fast.events.equals(slow.events)
    assert fast.summary().equals(slow.summary())
    assert fast.steps.min() > 10  # the runs did something


@pytest.mark.parametrize("name", ["oval", "six-obstacles", "complex", "open", "square"])
@pytest.mark.parametrize("inflate", [0.0, 10.0])
def test_distance_kernel_equals_numpy_bit_for_bit(name, inflate):
    # the exact clearance and the per-world distance table go through a compiled kernel: it
    # must give the numpy expression's bits, for one shared world and for one world per point
    from formation.world import compile_geometry, jitter_world
    from formation.world.geometry import distance_to_geometry, distance_to_geometry_reference

    rng = np.random.default_rng(len(name))
    base = load_world(name)
    w, h = base.size
    px = rng.uniform(0.0, w, size=(1, 500))
    py = rng.uniform(0.0, h, size=(1, 500))
    vertices = base.all_segments.reshape(-1, 2)  # points on vertices and edges, too
    px[0, :50], py[0, :50] = vertices[rng.integers(0, len(vertices), 50)].T
    shared = compile_geometry([base], inflate=inflate)
    fast = distance_to_geometry(shared, px, py)
    assert fast.shape == (1, 500)
    np.testing.assert_array_equal(fast, distance_to_geometry_reference(shared, px, py))
    worlds = [jitter_world(base, rng) for _ in range(5)] + [load_world("complex")]  # padding
    per_point = compile_geometry(
        [worlds[i] for i in rng.integers(0, len(worlds), 500)], inflate=inflate
    )
    np.testing.assert_array_equal(distance_to_geometry(per_point, px, py),
                                  distance_to_geometry_reference(per_point, px, py))  # fmt: skip
    # Points measured in chosen worlds of a batch's geometry (the simulator's exact pass).
    batch = compile_geometry([worlds[i % len(worlds)] for i in range(40)], inflate=inflate)
    cols = np.sort(rng.integers(0, 40, 500))
    np.testing.assert_array_equal(
        distance_to_geometry(batch, px, py, cols=cols),
        distance_to_geometry_reference(batch.take(cols), px, py),
    )
    assert np.all(np.isfinite(fast))
