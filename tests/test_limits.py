"""Tests of formation.studies.limits: the refusal catalogue and the fault survival table."""

import numpy as np

from formation.faults import FAULT_KINDS
from formation.studies.limits import refused_inputs, survived_faults


def test_every_catalogued_input_is_refused_naming_its_culprit():
    t = refused_inputs()
    assert len(t) >= 25 and not (t.error == "accepted").any()
    bad = t[~t.named]
    assert bad.empty, bad[["input", "culprit", "message"]].to_string()
    # Command-line refusals are one line; file refusals start with the file's name.
    assert t[t.error == "exit 2"].message.map(lambda m: len(m.splitlines()) == 1).all()
    files = t[t.area == "environment files"].message
    assert files.str.contains(r"\.toml: ", regex=True).all()
    assert set(t.error) <= {"ValueError", "TypeError", "exit 2"}


def test_survived_faults_table_is_sound_and_counts_each_fault():
    # A short horizon (the robot failures at 20 s still happen); the book runs the full one.
    t = survived_faults(t_max=25.0)
    assert t.sound.all()
    expected = [0, 1, 1, 1, 1, 1, 1, 5, 0]
    assert t.faults_injected.tolist() == expected
    nan_row = t[t.scenario.str.contains("NaN")].iloc[0]
    # NaN from 10 s to 25 s on 3 sensors: 150 steps of 3 readings, each cleaned and counted.
    assert nan_row.nonfinite_readings == 3 * 150
    assert t.leader_failed[t.scenario.str.startswith("leader fails")].all()
    assert np.isnan(t.takeover_time_s[0])
    assert len(FAULT_KINDS) == 5


def test_every_bound_names_a_constant_that_exists_and_states_its_value():
    import importlib

    from formation.studies.limits import bounds

    table = bounds()
    assert len(table) >= 7 and table.constant.is_unique
    for constant, limit in zip(table.constant, table.limit, strict=True):
        module, name = constant.rsplit(".", 1)
        value = getattr(importlib.import_module(module), name)
        if isinstance(value, int | float) and not isinstance(value, bool):
            shown = {2**63: "2**63", 64 * 2**20: "64 MiB"}.get(value, f"{value:,.0f}")
            assert shown in limit, (constant, limit)
