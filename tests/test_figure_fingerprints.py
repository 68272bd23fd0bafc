"""Tests of formation.plotting.fingerprint: what a figure draws, as text nbval compares.

The unit tests change one thing a figure draws at a time (a value, a label, a title, a legend's
order) and require the fingerprint to change on the line of that axes and that kind of artist;
they change only what is rendering (size, dpi, layout, colour) and require it not to. The nbval
tests show that the check can fail: a notebook whose figure was changed on purpose turns the
suite red, and the report names the figure.
"""

import decimal
import json
import os
import shutil
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
from pathlib import Path

import nbformat
import numpy as np
import pytest
from matplotlib.animation import FuncAnimation
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon, Rectangle

from formation.plotting import animate_run, draw_world, fingerprint, fingerprinted_figures
from formation.plotting.fingerprint import round_significant
from formation.sim import SimConfig
from formation.studies.scenario import run_scenario
from formation.world import load_world

ROOT = Path(__file__).resolve().parents[1]


def _changed_lines(a, b):
    """Lines of fingerprint b that are not in fingerprint a (order kept)."""
    before = set(a.splitlines())
    return [line for line in b.splitlines() if line not in before]


def _figure(draw, changed):
    fig = Figure()
    ax = fig.add_subplot()
    draw(fig, ax, changed)
    return fig


def _legend(fig, ax, changed):
    ax.plot([0, 1], label="a")
    ax.plot([1, 0], label="b")
    ax.legend(handles=ax.lines[::-1] if changed else ax.lines)


def _twin(fig, ax, changed):
    ax.plot([0, 1], [0, 1])
    ax.twinx().plot([0, 1], [5, 6 if changed else 7])


def _colorbar(fig, ax, changed):
    fig.colorbar(ax.contourf(np.eye(3), levels=[0, 0.5, 1]), label="deg" if changed else "rad")


def _polygon(fig, ax, changed):
    ax.add_patch(Polygon([[0, 0], [1, 0], [1, 1.2 if changed else 1.0]]))


def _band(fig, ax, changed):
    ax.fill_between([0, 1, 2], [0, 0, 0], [1, 2 if changed else 1.5, 1])


def _walls(fig, ax, changed):
    ax.add_collection(LineCollection([[(0, 0), (1, 1.5 if changed else 1.0)]]))


def _contourf(fig, ax, changed):
    ax.contourf(np.add.outer(np.arange(5.0), np.arange(4.0)) * (1.1 if changed else 1.0),
                levels=[0, 2, 4, 6])  # fmt: skip


# One case per thing a figure draws: id -> (draw(fig, ax, changed), text on the changed line).
# fmt: off
CASES = {
    "line-value": (lambda f, ax, c: ax.plot([0, 1, 2], [0, 1, 4.1 if c else 4]), "lines 1"),
    "line-label": (lambda f, ax, c: ax.plot([0, 1], label="PID" if c else "IT2"), "lines 1"),
    "scatter-offset": (lambda f, ax, c: ax.scatter([0, 1], [2, 3.5 if c else 3]), "PathColl"),
    "scatter-size": (lambda f, ax, c: ax.scatter([0, 1], [2, 3], s=[5, 9 if c else 8]), "Path"),
    "circle-radius": (lambda f, ax, c: ax.add_patch(Circle((1, 1), 0.6 if c else 0.5)), "Circle"),
    "polygon-vertex": (_polygon, "Polygon 1"),
    "rectangle-width": (lambda f, ax, c: ax.add_patch(Rectangle((0, 0), 2.5 if c else 2, 1)),
                        "Rectangle 1"),
    "bar-height": (lambda f, ax, c: ax.barh([0, 1], [0.3, 0.6 if c else 0.5]), "patches 2"),
    "fill-between": (_band, "FillBetweenPolyCollection 1"),
    "line-collection": (_walls, "LineCollection 1"),
    "contourf": (_contourf, "QuadContourSet 1"),
    "imshow": (lambda f, ax, c: ax.imshow(np.eye(3) * (2 if c else 1)), "images 1"),
    "text-string": (lambda f, ax, c: ax.text(0.5, 0.5, "crash" if c else "arrived"), "texts 1"),
    "annotation-point": (lambda f, ax, c: ax.annotate("N", xy=(1, 1.1 if c else 1), xytext=(0, 0)),
                         "Annotation 1"),
    "title": (lambda f, ax, c: ax.set_title("Fig 7" if c else "Fig 8"), '"Fig 7"'),
    "xlabel-unit": (lambda f, ax, c: ax.set_xlabel("t (ms)" if c else "t (s)"), 'x "t (ms)"'),
    "ylabel-unit": (lambda f, ax, c: ax.set_ylabel("w (rpm)" if c else "w (rad/s)"), '"w (rpm)"'),
    "ylim": (lambda f, ax, c: ax.set_ylim(0, 105 if c else 100), "0..105"),
    "log-scale": (lambda f, ax, c: ax.set_xscale("log" if c else "linear"), " log"),
    "legend-order": (_legend, 'legend: "b", "a"'),
    "tick-labels": (lambda f, ax, c: ax.set_yticks([0, 1], ["circle", "oval" if c else "open"]),
                    "y ticks 2"),
    "suptitle": (lambda f, ax, c: f.suptitle("Fig 14 (b)" if c else "Fig 14 (a)"), "Fig 14 (b)"),
    "colorbar-label": (_colorbar, '"deg"'),
    "twin-axes": (_twin, "[2/2] lines 1"),
}
# fmt: on


@pytest.mark.parametrize(("draw", "where"), CASES.values(), ids=CASES.keys())
def test_fingerprint_changes_on_the_line_of_what_changed(draw, where):
    before = fingerprint(_figure(draw, False), name="Fig 99")
    after = fingerprint(_figure(draw, True), name="Fig 99")
    assert before != after
    changed = _changed_lines(before, after)
    assert any(where in line for line in changed), f"{where!r} not in changed lines {changed}"
    assert all(line.startswith("Fig 99 | ") for line in changed)


def _world_figure(size=(6.0, 5.0)):
    fig = Figure(figsize=size)
    axes = fig.subplots(1, 2)
    draw_world(load_world("six-obstacles"), ax=axes[0])
    axes[0].plot([30.0, 200.0, 470.0], [225.0, 300.0, 225.0], label="leader")
    axes[0].legend()
    axes[1].fill_between([0.0, 10.0, 20.0], [0.2, 0.4, 0.5], [0.6, 0.7, 0.9], label="CI")
    axes[1].set(xlabel="sensor noise (px)", ylabel="success rate (%)", title="circle")
    fig.suptitle("Fig 6 regenerated")
    return fig


def test_fingerprint_ignores_rendering_size_dpi_layout_and_colour():
    fig = _world_figure()
    first = fingerprint(fig, name="Fig 6")
    assert fingerprint(fig, name="Fig 6") == first  # stable across calls
    fig.tight_layout()
    fig.savefig(os.devnull, format="png", dpi=40)
    fig.set_size_inches(11.0, 3.0)
    fig.axes[0].lines[-1].set_color("tab:red")
    fig.axes[0].lines[-1].set_linewidth(4.0)
    assert fingerprint(fig, name="Fig 6") == first
    assert fingerprint(_world_figure(size=(12.0, 4.0)), name="Fig 6") == first


def test_fingerprint_names_the_figure_on_every_line_and_is_short():
    text = fingerprint(_world_figure(), name="Fig 6: six obstacles")
    lines = text.splitlines()
    assert lines[0] == 'Fig 6: six obstacles | figure, 2 axes, suptitle "Fig 6 regenerated"'
    assert all(line.startswith("Fig 6: six obstacles | ") for line in lines)
    assert len(lines) <= 1 + 2 * 6, text  # a header, then a few lines per axes
    assert 'Fig 6: six obstacles | [2/2] "circle" | x "sensor noise (px)" ' in text


@pytest.mark.parametrize(
    ("factor", "seen"), [(1 + 1e-12, False), (1 - 1e-12, False), (1 + 1e-4, True)],
    ids=["1e-12-up", "1e-12-down", "1e-4"],
)  # fmt: skip
def test_rounding_hides_a_last_bits_change_and_shows_a_real_one(factor, seen):
    # A statistic drawn (a p-value, a Wilson bound) may move in its last bits with the CPU;
    # 6 significant digits absorb that, not a change in the 4th digit. Values seeded.
    y = np.random.default_rng(3).uniform(0.01, 100.0, 200)

    def drawn(values):
        fig = Figure()
        fig.add_subplot().plot(np.arange(200.0), values)
        return fingerprint(fig, name="p")

    assert (drawn(y) != drawn(y * factor)) == seen


def test_round_significant_agrees_with_exact_decimal_rounding():
    # Oracle: the exact binary value as a Decimal, rounded half to even at 6 digits.
    rng = np.random.default_rng(4)
    values = np.concatenate([rng.normal(size=500) * 10.0 ** rng.integers(-30, 30, 500),
                             [0.5, 2.5e-7, 1.0, -123456.5, 999999.5, 1e-310]])  # fmt: skip
    six = decimal.Context(prec=6, rounding=decimal.ROUND_HALF_EVEN)
    got = round_significant(values, digits=6)
    for v, text in zip(values, got, strict=True):
        want = six.plus(decimal.Decimal(float(v)))
        assert decimal.Decimal(text) == want, (v, text, want)
        assert len(text.split("e")[0].lstrip("-").replace(".", "")) == 6, text


def test_fingerprint_of_some_axes_names_only_those():
    fig = _world_figure()
    text = fingerprint(fig.axes[1:], name="panel")
    assert text.splitlines()[0] == "panel | 1 axes of a figure with 2"
    assert '"circle"' in text and "six-obstacles" not in text
    assert fingerprint(fig.axes[1], name="panel") == text


def test_invisible_artists_are_not_fingerprinted():
    fig = _world_figure()
    fig.axes[1].set(xlim=(0.0, 20.0), ylim=(0.0, 1.0))  # matplotlib's autoscale counts hidden
    before = fingerprint(fig, name="f")
    hidden = fig.axes[1].plot([0.0, 5.0], [1.0, 2.0])[0]
    hidden.set_visible(False)
    assert fingerprint(fig, name="f") == before


def test_animation_fingerprint_shows_first_and_last_frames_and_keeps_the_animation():
    sc = run_scenario("open", leader="it2", follower="it2", config=SimConfig(t_max=2.0))
    anim = animate_run(sc, frames=5, dpi=20)
    text = fingerprint(anim, name="run")
    assert text.splitlines()[0] == "run | animation, 5 frames, 1 axes; drawn: frame 1 and 5"
    assert '"it2 / it2, t = 0.0 s"' in text and '"it2 / it2, t = 2.0 s"' in text
    assert fingerprint(anim, name="run") == text
    assert anim.to_jshtml().count("data:image/png") == 5  # every frame still saved


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"name": 6}, TypeError, "`name` must be a str, got int"),
        ({"name": ""}, ValueError, "`name` must be one non-empty line"),
        ({"name": "a\nb"}, ValueError, "`name` must be one non-empty line"),
        ({"name": "a | b"}, ValueError, "without ' | '"),
        ({"name": "f", "digits": 0}, ValueError, "`digits` must be an integer from 1 to 17"),
        ({"name": "f", "digits": 6.0}, ValueError, "`digits` must be an integer"),
    ],
    ids=["name-type", "name-empty", "name-lines", "name-separator", "digits-0", "digits-float"],
)
def test_fingerprint_rejects_bad_arguments(kwargs, error, message):
    with pytest.raises(error, match=message):
        fingerprint(_world_figure(), **kwargs)


@pytest.mark.parametrize("drawn", [None, "fig", [], [1, 2]], ids=["none", "str", "empty", "ints"])
def test_fingerprint_rejects_what_is_not_a_figure(drawn):
    with pytest.raises(TypeError, match="`drawn` must be a matplotlib Figure, Axes"):
        fingerprint(drawn, name="f")


def test_fingerprint_rejects_an_animation_without_frames():
    fig = Figure()
    anim = FuncAnimation(fig, lambda k: [], frames=[])
    with pytest.raises(ValueError, match="`drawn` is an animation without frames"):
        fingerprint(anim, name="f")
    anim._draw_was_started = True  # nothing to render; keeps matplotlib's deletion warning quiet


def _write(path, cells):
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3"}
    nb.cells = cells
    nbformat.write(nb, path)


def test_fingerprinted_figures_lists_the_checked_cells_only(tmp_path):
    fig = _world_figure()
    printed = fingerprint(fig, name="Fig 6: six obstacles") + "\n"
    printed += fingerprint(fig.axes[1], name="Fig 6, right") + "\n"
    checked = nbformat.v4.new_code_cell("# NBVAL_CHECK_OUTPUT\nprint(fingerprint(fig, name='A'))")
    checked.outputs = [nbformat.v4.new_output("stream", name="stdout", text=printed)]
    unchecked = nbformat.v4.new_code_cell("print(fingerprint(fig, name='B'))")
    unchecked.outputs = [nbformat.v4.new_output("stream", name="stdout", text="B | 1 axes")]
    _write(tmp_path / "ch.ipynb", [checked, unchecked])
    table = fingerprinted_figures([tmp_path / "ch.ipynb"])
    assert table.to_dict("records") == [
        {"notebook": "ch.ipynb", "figure": "Fig 6: six obstacles", "axes": 2},
        {"notebook": "ch.ipynb", "figure": "Fig 6, right", "axes": 1},
    ]
    with pytest.raises(FileNotFoundError, match="`notebooks`: no notebook at"):
        fingerprinted_figures([tmp_path / "missing.ipynb"])


# --- the check can fail: nbval on notebooks whose figure was changed on purpose -------------

SYNTHETIC = textwrap.dedent("""\
    from matplotlib.figure import Figure
    from formation.plotting import draw_world, fingerprint
    from formation.world import load_world

    fig = Figure()
    ax = fig.add_subplot()
    draw_world(load_world("circle"), ax=ax)
    ax.plot([30.0, 250.0, 470.0], [225.0, 310.0, 225.0], label="leader")
    ax.legend()""")
PRINT = '# NBVAL_CHECK_OUTPUT\nprint(fingerprint(fig, name="Fig 99: synthetic"))'


def _nbval(notebooks, cwd):
    """Run nbval on notebooks in a fresh process (the package from this checkout); per
    notebook, the failure messages of its cells (an empty list: it passed)."""
    (cwd / "pytest.ini").write_text("[pytest]\n")
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-c", str(cwd / "pytest.ini"), "-p", "no:cacheprovider",
         "--nbval-lax", "--nbval-current-env", "--junitxml", str(cwd / "report.xml"),
         *map(str, notebooks)],
        capture_output=True, text=True, timeout=900, cwd=cwd, env=env,
    )  # fmt: skip
    failures = {Path(nb).name: [] for nb in notebooks}
    for case in ET.parse(cwd / "report.xml").iter("testcase"):  # classname: the notebook
        failures[case.get("classname")] += [e.text or "" for e in case if e.tag != "properties"]
    return proc, failures


def test_nbval_fails_and_names_the_figure_when_a_value_or_a_label_changes(tmp_path):
    # The reference output is computed here, in this process; the kernel must print the same
    # text for the unchanged notebook, and other text when one plotted value or one label moved.
    namespace = {}
    exec(SYNTHETIC, namespace)
    reference = fingerprint(namespace["fig"], name="Fig 99: synthetic") + "\n"
    variants = {
        "same.ipynb": SYNTHETIC,
        "value.ipynb": SYNTHETIC.replace("310.0", "310.5"),
        "label.ipynb": SYNTHETIC.replace('label="leader"', 'label="follower"'),
    }
    for file, source in variants.items():
        drawn = nbformat.v4.new_code_cell(source, execution_count=1)
        shown = nbformat.v4.new_code_cell(PRINT, execution_count=2)
        shown.outputs = [nbformat.v4.new_output("stream", name="stdout", text=reference)]
        _write(tmp_path / file, [drawn, shown])
    proc, failures = _nbval([tmp_path / f for f in variants], tmp_path)
    log = proc.stdout[-4000:] + proc.stderr[-2000:]
    assert proc.returncode == 1, log
    assert failures["same.ipynb"] == [], log
    for file, changed in (("value.ipynb", "lines 2 #"), ("label.ipynb", 'legend: "follower"')):
        assert len(failures[file]) == 1, (file, log)
        # nbval shows the cell's input (the name= line) and pytest's diff of the outputs
        assert 'name="Fig 99: synthetic"' in failures[file][0], failures[file][0]
        assert changed in failures[file][0], failures[file][0]


@pytest.mark.slow
def test_nbval_fails_on_chapter_1_when_fig_1_draws_another_posture(tmp_path):
    # The real chapter, copied: its Fig 1 drawn with another desired bearing (nothing else
    # printed moves) fails its fingerprint cell only, and the report names Fig 1.
    chapter = ROOT / "notebooks" / "01_kinematics.ipynb"
    same, moved = tmp_path / "same_01.ipynb", tmp_path / "moved_01.ipynb"
    shutil.copy(chapter, same)
    nb = json.loads(chapter.read_text())
    cells = [c for c in nb["cells"] if "plot_formation_geometry(" in "".join(c["source"])]
    assert len(cells) == 1, "chapter 1 should draw Fig 1 in one cell"
    source = "".join(cells[0]["source"])
    assert "phi_d=-2.5" in source
    cells[0]["source"] = source.replace("phi_d=-2.5", "phi_d=-2.4")
    moved.write_text(json.dumps(nb))
    proc, failures = _nbval([same, moved], tmp_path)
    log = proc.stdout[-4000:] + proc.stderr[-2000:]
    assert failures["same_01.ipynb"] == [], log
    assert len(failures["moved_01.ipynb"]) == 1, log
    assert 'name="Fig 1' in failures["moved_01.ipynb"][0], failures["moved_01.ipynb"][0]


# --- the same fingerprints on an emulated CPU ------------------------------------------------

EMULATED = textwrap.dedent("""\
    import json
    from matplotlib.figure import Figure
    from formation import fuzzy
    from formation.studies.scenario import run_scenario
    from formation.plotting import fingerprint, plot_fuzzy_variable, plot_run
    from formation.sim import SimConfig

    fig = Figure()
    axes = fig.subplots(1, 2)
    plot_fuzzy_variable(fuzzy.paper_flc("it2").inputs[0], ax=axes[0])  # numpy's exp
    run = run_scenario("six-obstacles", leader="it2", follower="it2", config=SimConfig(t_max=20.0))
    plot_run(run, ax=axes[1])
    print(json.dumps(fingerprint(fig, name="emulated")))""")


@pytest.mark.slow
@pytest.mark.parametrize(
    "setting",
    [
        {"NPY_DISABLE_CPU_FEATURES": "X86_V3"},
        {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX"},
    ],
    ids=["numpy-baseline", "glibc-no-fma"],
)
def test_fingerprint_is_the_same_on_an_emulated_cpu(setting):
    clean = {k: v for k, v in os.environ.items() if not k.startswith(("NPY_", "GLIBC_"))}
    out = {}
    for name, extra in (("here", {}), ("emulated", setting)):
        proc = subprocess.run([sys.executable, "-c", EMULATED], capture_output=True, text=True,
                              env={**clean, **extra, "PYTHONPATH": str(ROOT)}, cwd=ROOT,
                              timeout=900)  # fmt: skip
        assert proc.returncode == 0, proc.stderr[-3000:]
        out[name] = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["emulated"] == out["here"], _changed_lines(out["here"], out["emulated"])
