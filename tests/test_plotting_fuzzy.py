"""Tests of formation.plotting.fuzzy's block diagram (Fig. 2): stages follow the system."""

import matplotlib.pyplot as plt
import pytest

from formation.fuzzy import paper_flc
from formation.plotting import block_diagram_stages, plot_block_diagram


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.mark.parametrize(
    ("kind", "reducer", "rules"),
    [("it2", True, "8 rules"), ("t1-8", False, "8 rules"), ("t1-27", False, "27 rules")],
    ids=["it2", "t1-8", "t1-27"],
)
def test_block_diagram_stages_has_a_type_reducer_only_for_type2(kind, reducer, rules):
    titles = [title for title, _ in block_diagram_stages(paper_flc(kind))]
    assert ("Type reducer" in titles) is reducer
    assert titles[0] == "Range sensors" and titles[-1] == "Robot"
    (inference,) = [d for t, d in block_diagram_stages(paper_flc(kind)) if t == "Inference"]
    assert inference.startswith(rules)


def test_block_diagram_stages_reads_the_t_norm_and_inputs_from_the_system():
    system = paper_flc("it2", t_norm="minimum")
    stages = dict(block_diagram_stages(system))
    assert "minimum t-norm" in stages["Inference"]
    for variable in system.inputs:
        assert variable.name in stages["Range sensors"]


@pytest.mark.parametrize("per_row", [1, 3, 6])
def test_plot_block_diagram_draws_one_box_per_stage_in_reading_order(per_row):
    _, ax = plt.subplots()
    boxes = plot_block_diagram(paper_flc("it2"), ax=ax, per_row=per_row)
    stages = [title for title, _ in block_diagram_stages(paper_flc("it2"))]
    assert list(boxes) == stages
    # Rows top to bottom, left to right within a row, like text; no two boxes in one place.
    places = [(-boxes[t].get_y(), boxes[t].get_x()) for t in stages]
    assert places == sorted(places) and len(set(places)) == len(places)
    rows = {y for y, _ in places}
    assert len(rows) == -(-len(stages) // per_row)


def test_plot_block_diagram_labels_are_legible_in_the_book():
    from formation.plotting import MIN_TEXT_PT, rendered_text_pt

    fig, axes = plt.subplots(2, 1, figsize=(6.5, 6.4))
    plot_block_diagram(paper_flc("it2"), ax=axes[0])
    plot_block_diagram(paper_flc("t1-8"), ax=axes[1])
    assert rendered_text_pt(fig)[0][0] >= MIN_TEXT_PT


def test_plot_block_diagram_rejects_an_empty_row():
    with pytest.raises(ValueError, match="`per_row`"):
        plot_block_diagram(paper_flc("it2"), per_row=0)


def test_block_diagram_stages_rejects_a_non_system():
    with pytest.raises(ValueError, match="`system`"):
        block_diagram_stages("it2")
