"""Tests of formation.studies.formations: line, column, V and wedge geometry, and leader loss in "
"them."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from formation import constants
from formation.controllers import TakeOver, make_controllers
from formation.sim import (
    SHAPES,
    ConstantController,
    Role,
    SimConfig,
    formation_shape,
    shape_layout,
    simulate,
)
from formation.studies.formations import link_changes
from formation.world import field_world

S = 70.0  # spacing, px
LEADER = np.array([400.0, 250.0, 0.7])  # any pose: the shape must not depend on it
CASES = [(shape, n) for shape in SHAPES for n in (1, 2, 4, 5, 8)]
IDS = [f"{shape}-{n}" for shape, n in CASES]


def _spots(shape, n, b=10.0):
    """Desired centres in the leader's frame, through Formation.start_poses (world frame)."""
    f = formation_shape(shape, n, spacing=S, b=b)
    poses = f.start_poses(LEADER)
    c, s = math.cos(LEADER[2]), math.sin(LEADER[2])
    d = poses[:, :2] - LEADER[:2]
    local = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=-1)
    return f, poses, local


@pytest.mark.parametrize(("shape", "n"), CASES, ids=IDS)
def test_formation_shape_spots_are_apart_and_share_the_heading(shape, n):
    f, poses, local = _spots(shape, n)
    assert f.n_robots == n + 1
    assert_allclose(poses[:, 2], LEADER[2])
    d = np.hypot(*(local[:, None] - local[None]).transpose(2, 0, 1))
    d[np.diag_indices(n + 1)] = np.inf
    # No two spots closer than the spacing: a robot diameter plus a 35 px margin.
    assert d.min() >= S - 1e-9 >= constants.ROBOT_DIAMETER_PX + 35.0 - 1e-9


@pytest.mark.parametrize(("shape", "n"), CASES, ids=IDS)
def test_formation_shape_followers_keep_their_spot_from_their_own_leader(shape, n):
    # Each follower follows a robot of lower index; its offset point (b ahead) lies at
    # distance a_d and bearing phi_d from that leader's centre (Eqs 5-6).
    b = 10.0
    f, poses, _ = _spots(shape, n, b=b)
    for k in range(1, n + 1):
        m = f.leader_index[k]
        assert 0 <= m < k
        point = poses[k, :2] + b * np.array([np.cos(poses[k, 2]), np.sin(poses[k, 2])])
        rel = point - poses[m, :2]
        assert_allclose(np.hypot(*rel), f.a_d[k], atol=1e-9)
        bearing = math.atan2(rel[1], rel[0]) - poses[m, 2]
        assert_allclose(math.remainder(bearing - f.phi_d[k], 2 * math.pi), 0.0, atol=1e-9)


@pytest.mark.parametrize("n", [1, 4, 8], ids=["n1", "n4", "n8"])
def test_formation_shape_column_is_a_chain_straight_behind(n):
    f, _, local = _spots("column", n)
    assert f.leader_index == tuple(range(-1, n))
    assert_allclose(local[:, 1], 0.0, atol=1e-9)
    assert_allclose(np.sort(-local[:, 0]), S * np.arange(n + 1), atol=1e-9)


@pytest.mark.parametrize("n", [1, 4, 7, 8], ids=["n1", "n4", "n7", "n8"])
def test_formation_shape_line_is_abreast_and_balanced(n):
    f, _, local = _spots("line", n)
    assert_allclose(local[:, 0], 0.0, atol=1e-9)  # all beside the leader
    y = np.sort(local[:, 1])
    assert_allclose(np.diff(y), S, atol=1e-9)  # evenly spaced
    left, right = (local[:, 1] > 1e-9).sum(), (local[:, 1] < -1e-9).sum()
    assert left - right in (0, 1)
    # Two chains: each follower's leader is its neighbour towards the formation leader.
    for k in range(1, n + 1):
        m = f.leader_index[k]
        assert_allclose(abs(local[k, 1]) - abs(local[m, 1]), S, atol=1e-9)
        assert local[k, 1] * local[m, 1] >= 0


@pytest.mark.parametrize("n", [2, 4, 8], ids=["n2", "n4", "n8"])
def test_formation_shape_v_is_two_arms_at_45_degrees(n):
    f, _, local = _spots("v", n)
    for k in range(1, n + 1):
        # Behind the leader, on one of the two rays at +-45 degrees from straight behind.
        angle = math.degrees(math.atan2(abs(local[k, 1]), -local[k, 0]))
        assert_allclose(angle, 45.0, atol=1e-9)
        m = f.leader_index[k]
        assert_allclose(np.hypot(*(local[k] - local[m])), S, atol=1e-9)
        assert local[k, 1] * local[m, 1] >= 0  # the same arm
    assert sorted(np.sign(local[1:, 1]).tolist()).count(1.0) == (n + 1) // 2


@pytest.mark.parametrize("n", [2, 5, 8, 9], ids=["n2", "n5", "n8", "n9"])
def test_formation_shape_wedge_is_a_filled_triangle_and_a_tree(n):
    f, _, local = _spots("wedge", n)
    # Rows on a triangular lattice of side S: row r at x = -r S sqrt(3)/2, at most r + 1 robots
    # S apart, only the last row partly filled and the rows inside the 30-degree edges.
    rows = np.rint(-local[:, 0] / (S * math.sqrt(3) / 2)).astype(int)
    assert_allclose(-local[:, 0], rows * S * math.sqrt(3) / 2, atol=1e-9)
    counts = np.bincount(rows)
    assert (counts[:-1] == np.arange(1, len(counts))).all() and counts[-1] <= len(counts)
    assert (np.abs(local[:, 1]) <= rows * S / 2 + 1e-9).all()
    for r in range(1, len(counts)):
        slots = local[rows == r, 1] / S + r / 2  # lattice slots of the row: 0, 1, ..., r
        assert_allclose(slots, np.rint(slots), atol=1e-9)
    # Every follower follows a lattice neighbour in the row ahead; some robot leads two.
    for k in range(1, n + 1):
        m = f.leader_index[k]
        assert rows[m] == rows[k] - 1
        assert_allclose(np.hypot(*(local[k] - local[m])), S, atol=1e-9)
    if n >= 4:
        assert max(np.bincount(f.leader_index[1:])) >= 2


def test_formation_shape_column_matches_the_world_defaults():
    # At spacing a_d + b the column is the world files' 60 px, 180 degrees (errata S5).
    w = field_world("field-open")
    from formation.sim import Formation

    d = w.formation
    assert formation_shape("column", 3, spacing=d.a_d + d.b, b=d.b) == Formation.from_world(w, 3)


def test_shape_layout_without_followers_is_the_leader_alone():
    for shape in SHAPES:
        xy, parents = shape_layout(shape, 0, spacing=S)
        assert xy.tolist() == [[0.0, 0.0]] and parents == (-1,)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"shape": "diamond"}, "`shape`"),
        ({"n_followers": -1}, "`n_followers`"),
        ({"n_followers": 2.0}, "`n_followers`"),
        ({"spacing": 35.0}, "`spacing`"),
        ({"spacing": math.nan}, "`spacing`"),
        ({"b": -1.0}, "`b`"),
    ],
    ids=["shape", "negative-n", "float-n", "touching", "nan-spacing", "negative-b"],
)
def test_formation_shape_rejects_bad_values(kwargs, match):
    args = {"shape": "v", "n_followers": 3, "spacing": S, "b": 10.0, **kwargs}
    shape, n = args.pop("shape"), args.pop("n_followers")
    with pytest.raises(ValueError, match=match):
        formation_shape(shape, n, **args)


def test_field_world_rejects_unknown_names():
    with pytest.raises(ValueError, match="`name`"):
        field_world("open")


@pytest.mark.parametrize("shape", SHAPES)
def test_formation_shape_fits_the_field_with_eight_followers(shape):
    # The field worlds hold every shape of nine robots at the default spacing (errata M3).
    w = field_world("field-obstacles")
    f = formation_shape(shape, 8, spacing=S, b=10.0)
    res = simulate(w, leader=ConstantController(), follower=ConstantController(), seeds=[0],
                   formation=f, config=SimConfig(t_max=0.1))  # fmt: skip
    assert res.summary().collisions.iloc[0] == 0


# --- leader loss at any level --------------------------------------------------------------


def _open_field():
    return field_world("field-open")


@pytest.mark.parametrize(
    ("shape", "n", "failed"),
    [("column", 4, 2), ("v", 6, 3), ("wedge", 5, 1), ("line", 4, 0)],
    ids=["column-middle", "v-arm", "wedge-tree", "line-top"],
)
def test_takeover_replaces_a_failed_robot_at_any_level(shape, n, failed):
    # The failed robot stops; after detect_after_s its followers give it up, the nearest to
    # where it stands takes its place (its leader and role), its siblings re-attach to that
    # robot and everyone else keeps their leader.
    w = _open_field()
    f = formation_shape(shape, n, spacing=S, b=10.0)
    start = f.start_poses(w.start)
    sup = TakeOver(dt=0.1, detect_after_s=1.0)
    res = simulate(w, leader=ConstantController(5.0, 0.0), follower=ConstantController(5.0, 0.0),
                   supervisor=sup, seeds=[0], formation=f, start_poses=start,
                   config=SimConfig(t_max=3.0, leader_fails_at=0.5,
                                    failing_robots=(failed,)))  # fmt: skip
    parent = np.array(f.leader_index)
    children = np.nonzero(parent == failed)[0]
    # Oracle: the child nearest to the failed robot's (still) centre.
    xy = res.poses[-1, 0, :, :2]
    heir = children[np.argmin(np.hypot(*(xy[children] - xy[failed]).T))]
    expected = parent.copy()
    expected[children] = heir
    expected[heir] = parent[failed]
    expected[failed] = heir
    roles = np.full(n + 1, Role.FOLLOWER)
    roles[heir if failed == 0 else 0] = Role.LEADER
    assert res.leader_index[-1, 0].tolist() == expected.tolist()
    assert res.roles[-1, 0].tolist() == roles.tolist()
    ev = res.events
    assert ev[ev.kind == "leader-failure"].robot.tolist() == [failed]
    # The links changed once, together, after the failure and no later than detect_after_s
    # (plus a period) after it; earlier when the slow leader's last moves were within still_px.
    changes = link_changes(res)
    moved = {(int(c), int(heir)) for c in children if c != heir}
    moved |= {(int(heir), int(parent[failed])), (failed, int(heir))}
    assert set(zip(changes.robot, changes.new_leader, strict=True)) == moved
    assert changes.t.nunique() == 1 and 0.5 < changes.t.iloc[0] <= 1.6 + 1e-9


@pytest.mark.parametrize(
    ("shape", "failed"), [("column", 2), ("wedge", 1)], ids=["column-middle", "wedge-tree"]
)
def test_takeover_in_a_fuzzy_formation_finishes_and_counts_collisions(shape, failed):
    # IT2 leader and followers: a middle robot fails at 10 s; the formation re-forms round
    # the new link and the leader still reaches the target. Robot-robot collisions are the
    # robot-collision events.
    w = _open_field()
    f = formation_shape(shape, 4, spacing=S, b=10.0)
    cs = make_controllers("it2", "it2", b=10.0)
    res = simulate(w, leader=cs.leader, follower=cs.follower, supervisor=cs.supervisor,
                   seeds=[0], formation=f,
                   config=SimConfig(t_max=90.0, leader_fails_at=10.0,
                                    failing_robots=(failed,)))  # fmt: skip
    s = res.summary().iloc[0]
    assert s.arrived and s.leader_failed
    ev = res.events
    changes = ev[ev.kind == "role-change"]
    assert changes.empty  # a middle robot's heir stays a follower: no role changes
    children = [k for k in range(f.n_robots) if f.leader_index[k] == failed]
    final = res.leader_index[int(res.steps[0]), 0]
    assert final[failed] in children  # the failed robot is recorded as following its heir
    heir = final[failed]
    assert final[heir] == f.leader_index[failed]
    assert all(final[c] == heir for c in children if c != heir)
    assert s.robot_collisions == (ev.kind == "robot-collision").sum()


def test_run_shapes_runs_are_the_same_as_run_scenario():
    # Batching shapes' runs across worlds and seeds changes nothing: each run draws from its
    # own seed (compare with the one-world, one-seed scenario).
    from formation.studies.formations import run_shapes
    from formation.studies.scenario import run_scenario

    worlds = [field_world("field-open"), field_world("field-obstacles")]
    cfg = SimConfig(t_max=6.0)
    noise = {"sensor_noise": 2.0, "actuator_noise": 0.05}
    table = run_shapes(worlds, leader="it2", follower="it2", shapes=["wedge", "column"],
                       n_followers=[2], seeds=[1, 2], config=cfg, **noise)  # fmt: skip
    assert len(table) == 8
    for row in table.itertuples():
        w = worlds[0] if row.world == "field-open" else worlds[1]
        sc = run_scenario(w, leader="it2", follower="it2", shape=row.shape, n_followers=2,
                          seeds=[row.seed], config=cfg, record=False, **noise)  # fmt: skip
        alone = sc.result.summary().iloc[0]
        for col in ("steps", "collisions", "min_clearance_px", "formation_rmse_px",
                    "omega_rate_rms_rad_s2"):  # fmt: skip
            assert getattr(row, col) == alone[col], (row.shape, row.world, row.seed, col)


def test_run_shapes_rejects_mixed_formations():
    from dataclasses import replace

    from formation.studies.formations import run_shapes

    w = field_world("field-open")
    wider = replace(w, formation=replace(w.formation, a_d=80.0))
    with pytest.raises(ValueError, match="`worlds`"):
        run_shapes([w, wider], leader="it2", follower="it2")
    with pytest.raises(ValueError, match="`seeds`"):
        run_shapes([w], leader="it2", follower="it2", seeds=[])


@pytest.mark.parametrize(
    ("bearing_deg", "seen"),
    [(0, True), (40, True), (-40, True), (90, False), (-90, False)],
    ids=["ahead", "left-front", "right-front", "left-beside", "right-beside"],
)
def test_robots_see_each_other_only_inside_the_beams(bearing_deg, seen):
    # Errata M5: another robot is an obstacle in the range readings, but the three 30-degree
    # beams at -30, 0, 30 degrees cover only 45 degrees either side: a neighbour abreast
    # (as in a line, at the formation's 70 px spacing) is in no beam.
    from formation.sensors import read_ranges

    w = field_world("field-open")
    me = np.array([500.0, 350.0, 0.3])
    a = me[2] + math.radians(bearing_deg)
    other = [me[0] + S * math.cos(a), me[1] + S * math.sin(a), me[2]]
    alone = read_ranges(w, [me])[0]
    both = read_ranges(w, [me, other])[0]
    assert (both.min() < alone.min() - 100) == seen
    if seen:  # the nearest reading is the rim-to-rim gap along some ray, at least 35 px
        assert S - 2 * constants.ROBOT_RADIUS_PX - 1e-6 <= both.min() < S
