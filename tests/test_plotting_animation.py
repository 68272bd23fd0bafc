"""Tests of formation.plotting.animation: frames, what each frame shows, the embedded HTML."""

import re

import matplotlib.pyplot as plt
import numpy as np
import pytest
from numpy.testing import assert_allclose

from formation.plotting import animate_run, animation_gif, animation_html, frame_samples
from formation.sim import SimConfig
from formation.studies.scenario import run_scenario
from formation.world import field_world


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def lost_middle():
    # A column of four whose robot 2 fails at 3 s; robot 3 takes its place after 2 s.
    cfg = SimConfig(t_max=8.0, leader_fails_at=3.0, failing_robots=(2,))
    return run_scenario(field_world("field-open"), leader="it2", follower="it2", n_followers=4,
                        config=cfg)  # fmt: skip


@pytest.mark.parametrize(
    ("n", "frames"), [(1, 5), (2, 1), (101, 7), (7, 60)], ids=["one", "single", "many", "few"]
)
def test_frame_samples_spread_over_the_run(n, frames):
    s = frame_samples(n, frames)
    assert s[0] == 0 and (s[-1] == n - 1 or frames == 1)
    assert len(s) == min(frames, n) and (np.diff(s) > 0).all()
    if len(s) > 2:  # evenly spread: gaps differ by at most one sample
        assert np.ptp(np.diff(s)) <= 1


def test_frame_samples_rejects_non_positive_counts():
    with pytest.raises(ValueError, match="`frames`"):
        frame_samples(10, 0)
    with pytest.raises(ValueError, match="`n_samples`"):
        frame_samples(0, 3)


def test_animate_run_frames_show_the_recorded_poses_and_links(lost_middle):
    res = lost_middle.result
    anim = animate_run(lost_middle, frames=9)
    ax = anim._fig.axes[0]
    discs = [p for p in ax.patches if type(p).__name__ == "Circle" and p.zorder == 5]
    assert len(discs) == 5
    links = [ln for ln in ax.lines if ln.get_linestyle() == "--"]
    for k in anim.samples:
        anim._func(k)
        assert_allclose([d.center for d in discs], res.poses[k, 0, :, :2])
        # A dashed link from each follower to the robot it follows at that sample.
        for i, ln in enumerate(links):
            m = res.leader_index[k, 0, i]
            if m < 0:
                assert len(ln.get_xdata()) == 0
            else:
                assert_allclose(ln.get_xdata(), [res.poses[k, 0, i, 0], res.poses[k, 0, m, 0]])
    anim.to_jshtml()  # rendered, as a page would (an unrendered animation warns)
    # After the take-over robot 3 is linked to robot 1 (robot 2's leader), not to robot 2.
    last = anim.samples[-1]
    assert res.leader_index[last, 0, 3] == 1
    assert discs[2].get_facecolor()[:3] == pytest.approx((0.6, 0.6, 0.6))


def test_animate_run_to_jshtml_is_self_contained(lost_middle):
    html = animation_html(animate_run(lost_middle, frames=4, dpi=30))
    assert html.count("data:image/png;base64") == 4  # the frames, inline
    assert re.findall(r"(?:src|href)=[\"']?(?:https?:)?//", html) == []  # nothing fetched
    assert "fa-" not in html and html.count("<button") == 9


def test_animate_run_rejects_bad_arguments(lost_middle):
    with pytest.raises(ValueError, match="`run`"):
        animate_run(lost_middle, run=3)
    with pytest.raises(ValueError, match="`dpi`"):
        animate_run(lost_middle, dpi=0)
    with pytest.raises(ValueError, match="`width` must be finite and positive, got 0"):
        animate_run(lost_middle, width=0)
    sc = run_scenario("open", leader="it2", follower="it2", config=SimConfig(t_max=1.0),
                      record=False)  # fmt: skip
    with pytest.raises(ValueError, match="record=False"):
        animate_run(sc)


def test_animate_run_beams_end_at_the_recorded_readings(lost_middle):
    # Each beam runs from the robot's rim along its sensor's direction out to the reading the
    # robot had at that sample: its length is the reading, red where it saw something.
    from formation.sensors import sensor_directions

    res = lost_middle.result
    anim = animate_run(lost_middle, frames=5, beams=True)
    k = anim.samples[2]
    anim._func(k)
    rays = [c for c in anim.figure.axes[0].collections if c.get_segments()]
    assert len(rays) == 1
    segments = np.array(rays[0].get_segments())
    present = res.present[k, 0]
    assert len(segments) == 3 * present.sum()
    d = sensor_directions(res.poses[k, 0][present], sensor=res.config.sensor).reshape(-1, 2)
    start = np.repeat(res.poses[k, 0][present, :2], 3, axis=0) + res.config.robot_radius * d
    assert_allclose(segments[:, 0], start)
    assert_allclose(np.hypot(*(segments[:, 1] - segments[:, 0]).T),
                    res.ranges[k, 0][present].reshape(-1))  # fmt: skip
    seen = res.ranges[k, 0][present].reshape(-1) < res.config.sensor.max_range
    red = np.isclose(rays[0].get_colors()[:, 0], 0.839, atol=0.01)  # tab:red
    assert seen.any() and (red == seen).all()
    anim.to_jshtml()


def test_animate_run_without_beams_draws_none(lost_middle):
    anim = animate_run(lost_middle, frames=3)
    anim._func(anim.samples[1])
    assert all(not c.get_segments() or not c.get_visible()
               for c in anim.figure.axes[0].collections)  # fmt: skip
    anim.to_jshtml()


def test_animation_gif_holds_every_frame_at_the_figures_size(lost_middle):
    import io

    from PIL import Image

    data = animation_gif(animate_run(lost_middle, frames=6, dpi=40), fps=4)
    with Image.open(io.BytesIO(data)) as im:
        assert (im.format, im.n_frames, im.size) == ("GIF", 6, (200, 156))
        assert im.info["duration"] == 250
    anim = animate_run(lost_middle, frames=2, dpi=20)
    with pytest.raises(ValueError, match="`fps` must be finite and positive, got 0"):
        animation_gif(anim, fps=0)
    anim.to_jshtml()  # rendered (an unrendered animation warns)


def test_animate_run_width_sets_the_frames_size_and_the_world_fills_it(lost_middle):
    anim = animate_run(lost_middle, frames=2, dpi=100, width=6.5)
    world = lost_middle.world
    expected = (6.5, 6.5 * world.height / world.width + 0.4)
    assert anim.figure.get_size_inches() == pytest.approx(expected)
    anim.to_jshtml()
    box = anim.figure.axes[0].get_position()  # figure fractions, after the equal aspect
    assert box.width > 0.9 or box.height > 0.85
