"""Tests of formation.plotting.tables: result tables with units in the headers."""

import pandas as pd
import pytest

from formation.plotting import header_with_unit, results_table


@pytest.mark.parametrize(
    ("name", "header"),
    [
        ("min_clearance_px", "min clearance (px)"),
        ("time_to_target_s", "time to target (s)"),
        ("omega_rate_rms_rad_s2", "omega rate rms (rad/s²)"),
        ("leader_max_abs_omega_rpm", "leader max abs omega (rpm)"),
        ("data_total", "data total"),
    ],
    ids=["px", "s", "rad_s2", "rpm", "no-unit"],
)
def test_header_with_unit_puts_the_suffix_in_parentheses(name, header):
    assert header_with_unit(name) == (header if name != "_s" else " s")


def test_results_table_renames_every_level_and_keeps_the_numbers():
    frame = pd.DataFrame(
        {("time_s", "t1-8"): [209.3, None], ("time_s", "it2"): [198.3, 50.4]},
        index=pd.Index(["circle", "open"], name="env_name"),
    )
    table = results_table(frame)
    assert list(table.frame.columns) == [("time (s)", "t1-8"), ("time (s)", "it2")]
    assert table.frame.index.name == "env name"
    text, page = repr(table), table._repr_html_()
    for number in ("209.3", "198.3", "50.4", "NaN"):
        assert number in text and number in page


def test_results_table_html_is_the_same_on_every_call():
    # nbval compares text/html too: no random ids.
    frame = pd.DataFrame({"a_px": [1.0, 2.0]})
    assert results_table(frame)._repr_html_() == results_table(frame)._repr_html_()


def test_results_table_caption_and_transpose():
    table = results_table(pd.DataFrame({"x_px": [1.0]}), caption="one <row>", transpose=True)
    assert repr(table).splitlines()[0] == "one <row>"
    assert "<caption>one &lt;row&gt;</caption>" in table._repr_html_()
    assert list(table.frame.index) == ["x (px)"]


def test_results_table_rejects_what_is_not_a_frame():
    with pytest.raises(TypeError, match="`frame` must be a pandas DataFrame"):
        results_table([[1, 2]])
