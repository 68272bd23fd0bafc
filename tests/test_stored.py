"""Stored robustness grids (formation.studies.stored): exact round trip, and every way a stored
table
can be stale is caught and recomputed rather than used."""

import gzip
import hashlib
import json
import math
import warnings
from pathlib import Path

import pandas as pd
import pytest

from formation._data import data_path
from formation.cli import run_in_process
from formation.studies import stored as stored_module
from formation.studies.stored import (
    ENGINE_ROOMS,
    ContractWarning,
    StaleGridWarning,
    compute_grids,
    load_grids,
    stored_grid,
    stored_grids,
)

GRID = """
[defaults]
envs = ["open"]
pairs = [["it2", "it2"]]
n_worlds = 2
t_max = 3.0

[grids.small]
runs = 3
sensor_noise = [0.0, 5.0]
"""


@pytest.fixture()
def grid_file(tmp_path):
    path = tmp_path / "grids.toml"
    path.write_text(GRID)
    return path


@pytest.fixture()
def stored(grid_file):
    compute_grids(grid_file, progress=False)
    return grid_file


def _fresh(path, runs=None):
    """The grid computed in full here, as stored_grid would recompute it."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StaleGridWarning)
        (path.parent / "small.json").unlink(missing_ok=True)
        return stored_grid("small", path=path, check_runs=1).table


def _rewrite(path, change, *, digest=True, name="small", engine=None):
    """Apply ``change`` to a stored table; update its digest if ``digest``, and its engine
    digest to ``engine`` if given (a table made by other code)."""
    data, meta = path.parent / f"{name}.csv.gz", path.parent / f"{name}.json"
    table = pd.read_csv(data, keep_default_na=False,
                        na_values=[""])  # fmt: skip
    change(table)
    text = table.to_csv(index=False, lineterminator="\n")
    data.write_bytes(gzip.compress(text.encode(), mtime=0))
    if digest:
        about = json.loads(meta.read_text())
        about["sha256"] = hashlib.sha256(text.encode()).hexdigest()
        if engine is not None:
            about["engine"] = engine
        meta.write_text(json.dumps(about))


def test_stored_table_is_used_after_an_exact_check(stored):
    with warnings.catch_warnings():
        warnings.simplefilter("error", StaleGridWarning)
        got = stored_grid("small", path=stored, check_runs=2)
    assert got.stored and got.checked == 4 and got.reason == ""
    assert "2 cells x 3 runs, stored; 4 of them re-run here: identical" in str(got)
    before = (stored.parent / "small.csv.gz").read_bytes()
    fresh = _fresh(stored)
    pd.testing.assert_frame_equal(got.table, fresh, check_exact=True)
    compute_grids(stored, progress=False)  # the same table gives the same bytes
    assert (stored.parent / "small.csv.gz").read_bytes() == before


def test_a_value_the_code_no_longer_gives_is_caught(stored):
    fresh = _fresh(stored)
    compute_grids(stored, progress=False)

    def nudge(table):  # what a table from older code looks like: right digest, other value
        table.loc[1, "formation_rmse_px"] += 1e-9

    _rewrite(stored, nudge, engine="older code")
    with pytest.warns(StaleGridWarning, match=r"stale: 'formation_rmse_px' of the run .*run=1"):
        got = stored_grid("small", path=stored, check_runs=2)
    assert not got.stored and "computed here" in str(got)
    pd.testing.assert_frame_equal(got.table, fresh, check_exact=True)


def test_same_code_other_bits_is_checked_statistically(stored):
    # The code that made the table (same engine digest) gives other bits here: a machine that
    # breaks the contract. Runs that agree statistically keep the table, with a warning.
    _rewrite(stored, lambda t: t.loc.__setitem__((1, "formation_rmse_px"),
                                                t.loc[1, "formation_rmse_px"] + 1e-9))  # fmt: skip
    with pytest.warns(ContractWarning, match=r"other bits on this machine .*arrived: 0 runs"):
        got = stored_grid("small", path=stored, check_runs=2)
    assert got.stored and not got.identical and got.checked == 4
    assert "statistically equal, not identical" in str(got)


def test_same_code_other_outcomes_mean_recompute(tmp_path):
    # Same engine, but the stored arrivals disagree with this machine's in every run (exact
    # McNemar p = 2 / 2**12 < 0.001): the table is not used.
    path = tmp_path / "grids.toml"
    path.write_text(GRID.replace("runs = 3", "runs = 6"))
    compute_grids(path, progress=False)
    fresh = _fresh(path)
    compute_grids(path, progress=False)
    assert not fresh["arrived"].any()  # 3 s in the open world: nobody arrives
    _rewrite(path, lambda t: t.__setitem__("arrived", True))
    with pytest.warns(StaleGridWarning, match=r"disagree with the stored ones \(arrived: 12"):
        got = stored_grid("small", path=path, check_runs=6)
    assert not got.stored
    pd.testing.assert_frame_equal(got.table, fresh, check_exact=True)


def test_an_altered_file_is_caught_by_its_digest(stored):
    _rewrite(stored, lambda t: t.__setitem__("path_length_px", t["path_length_px"] + 1),
             digest=False)  # fmt: skip
    with pytest.warns(StaleGridWarning, match="SHA-256"):
        got = stored_grid("small", path=stored, check_runs=1)
    assert not got.stored


def test_a_description_that_does_not_fit_its_table_means_recompute(stored):
    meta = stored.parent / "small.json"
    about = json.loads(meta.read_text())
    meta.write_text(json.dumps({**about, "columns": {**about["columns"], "outcome": "int64"}}))
    with pytest.warns(StaleGridWarning, match="do not fit the dtypes"):
        got = stored_grid("small", path=stored, check_runs=1)
    assert not got.stored and got.table["outcome"].dtype != "int64"


def test_other_fields_or_no_table_mean_recompute(stored):
    stored.write_text(GRID.replace("runs = 3", "runs = 4"))
    with pytest.warns(StaleGridWarning, match=r"other fields of the grid \(runs\)"):
        got = stored_grid("small", path=stored, check_runs=1)
    assert got.table.groupby("sensor_noise").size().tolist() == [4, 4]
    with pytest.warns(StaleGridWarning, match="no stored table"):
        stored_grid("small", path=stored, check_runs=1, directory=stored.parent / "elsewhere")


def test_grids_that_share_worlds_and_pairs_are_checked_together(grid_file):
    grid_file.write_text(GRID + "\n[grids.faults]\nruns = 2\nconditions = [[0.0, 0.2, 0.0], "
                                "[5.0, 0.0, 0.0]]\n")  # fmt: skip
    compute_grids(grid_file, progress=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error", StaleGridWarning)
        got = stored_grids(path=grid_file, check_runs=2)
    assert [g.checked for g in got.values()] == [4, 4]  # (0, 5 px) and (dropout, 5 px) by 2

    def nudge(table):  # the cell (dropout 0.2) that only the second grid has
        table.loc[table["sensor_dropout"] > 0, "path_length_px"] += 1e-9

    _rewrite(grid_file, nudge, name="faults", engine="older code")
    with pytest.warns(StaleGridWarning, match=r"'faults'.*'path_length_px' of the run .*"
                                              r"sensor_dropout=0\.2"):  # fmt: skip
        got = stored_grids(path=grid_file, check_runs=2)
    assert got["small"].stored and not got["faults"].stored


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("[grids.a]\nenvs = ['moon']\npairs = [['it2', 'it2']]\nruns = 1\nn_worlds = 1",
         r"\[grids.a\] `envs`"),
        ("[grids.a]\nenvs = ['open']\npairs = [['it2']]\nruns = 1\nn_worlds = 1",
         r"\[grids.a\] `pairs`"),
        ("[grids.a]\nenvs = ['open']\npairs = [['it2', 'it2']]\nn_worlds = 1", r"`runs`: missing"),
        ("[defaults]\nspeed = 1\n[grids.a]\nruns = 1", r"\[defaults\] `speed`"),
        ("[grids.a]\nenvs = ['open']\npairs = [['it2', 'it2']]\nruns = 1\nn_worlds = 1\n"
         "sensor_noise = [-1.0]", r"`sensor_noise`"),
        ("[grids.a]\nenvs = ['open']\npairs = [['it2', 'it2']]\nruns = 1\nn_worlds = 1\n"
         "sensor_noise = [1.0]\nconditions = [[0.0, 0.0, 0.0]]", r"`conditions`: replaces"),
        ("[grids.a]\nenvs = ['open']\npairs = [['it2', 'it2']]\nruns = 1.5\nn_worlds = 1",
         r"`runs`: must be an integer"),
        ("[other]\n", r"`other`: unknown table"),
        ("[grids]\n", r"`grids`: must hold"),
        ("runs = [", "not valid TOML"),
        # benchmark grids (with `levels`) and censuses (without `pairs`)
        ('[grids.a]\nlevels = ["easy"]\nruns = 2\nsensor_noise = [1.0]', r"`sensor_noise`: is not "
         r"a field of a world census"),
        ('[grids.a]\nlevels = ["easy"]\nruns = 2\nenvs = ["open"]', r"`envs`: is not a field of a "
         r"benchmark grid"),
        ('[grids.a]\nlevels = ["easy"]\npairs = [["it2", "it2"]]\nruns = 2\nn_worlds = 2',
         r"`n_worlds`: is not a field of a benchmark grid"),
        ('[grids.a]\nlevels = ["nowhere"]\nruns = 2', r"`levels`: must be a non-empty list of "
         r"levels"),
        ('[grids.a]\nlevels = ["easy", "easy"]\nruns = 2', r"`levels`: must all differ"),
        ('[grids.a]\nlevels = ["easy"]\nruns = 0', r"`runs`: must be an integer from 1"),
        ('[grids.a]\nlevels = ["easy"]\nruns = 2\nsplit = "train"', r"`split`: must be one of"),
        ('[grids.a]\nlevels = ["easy"]', r"`runs`: missing"),
        ('[grids.a]\nlevels = ["easy"]\nruns = 2\npairs = [["it2", "it2"]]\nsensor_noise = [-1]',
         r"`sensor_noise`"),
        ('[grids.a]\nenvs = ["open"]\npairs = [["it2", "it2"]]\nruns = 1\nn_worlds = 1\n'
         'split = "test"', r"`split`: unknown field"),
    ],
)  # fmt: skip
def test_a_malformed_grid_file_names_the_file_and_field(tmp_path, text, field):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match=rf"bad\.toml: .*{field}"):
        load_grids(path)


def test_bad_arguments_are_named(stored):
    with pytest.raises(ValueError, match=r"`check_runs` must be an integer in 1\.\.3"):
        stored_grid("small", path=stored, check_runs=4)
    with pytest.raises(ValueError, match="`names`: 'big' is not a grid"):
        stored_grid("big", path=stored)
    with pytest.raises(ValueError, match="`names`: 'big' is not a grid"):
        compute_grids(stored, names=["big"])


def test_command_line_writes_the_tables(grid_file):
    code, err = run_in_process(["grids", str(grid_file), "--workers", "1", "--no-progress"])
    assert (code, err) == (0, "")
    assert (grid_file.parent / "small.csv.gz").is_file()
    assert json.loads((grid_file.parent / "small.json").read_text())["rows"] == 6
    code, err = run_in_process(["grids", str(grid_file), "--only", "big"])
    assert code == 2 and "argument --only: 'big' is not a grid" in err
    grid_file.write_text("[grids]\n")
    code, err = run_in_process(["grids", str(grid_file)])
    assert code == 2 and "argument GRIDS.toml:" in err


def test_the_repository_tables_match_their_grid_file():
    """Editing data/robustness/grids.toml without `make robustness-data` fails here, fast
    (the chapter would recompute the grid, slowly, and say so)."""
    path = data_path("robustness", "grids.toml")
    for name, fields in load_grids(path).items():
        about = json.loads((path.parent / f"{name}.json").read_text())
        text = gzip.decompress((path.parent / f"{name}.csv.gz").read_bytes())
        assert about["fields"] == fields, name
        assert hashlib.sha256(text).hexdigest() == about["sha256"], name
        axes = [len(fields.get(k, [0])) for k in ("sensor_noise", "sensor_dropout",
                                                    "actuator_noise")]  # fmt: skip
        conditions = len(fields["conditions"]) if "conditions" in fields else math.prod(axes)
        cells = len(fields["envs"]) * len(fields["pairs"]) * len(fields.get("fou_scale", [1]))
        cells *= conditions
        assert about["rows"] == cells * fields["runs"], name


def test_engine_rooms_exist_and_the_digest_ignores_docstrings_and_comments(tmp_path):
    package = Path(stored_module.__file__).resolve().parent.parent
    assert all((package / room).exists() for room in ENGINE_ROOMS), ENGINE_ROOMS
    code = "def f(x):\n    return x + 1\n"
    documented = (
        '"""A module."""\n\n\ndef f(x):  # adds one\n    """One more."""\n\n'
        "    return (x\n            + 1)\n"
    )
    changed = "def f(x):\n    return x + 2\n"
    texts = {}
    for name, text in (("code", code), ("documented", documented), ("changed", changed)):
        (tmp_path / f"{name}.py").write_text(text)
        texts[name] = stored_module._code(tmp_path / f"{name}.py")
    assert texts["code"] == texts["documented"]
    assert texts["code"] != texts["changed"]


def test_a_grid_file_with_a_huge_or_overflowing_field_is_refused_before_any_run(tmp_path):
    from formation.studies.stored import load_grids

    base = "[defaults]\nenvs = ['open']\npairs = [['it2', 'it2']]\nn_worlds = 1\n[grids.g]\n"
    cases = {
        "runs = 1000000000000000000000000000000\n":
            "[grids.g] `runs`: a batch of 1,000,000,000,000,000,000,000,000,000,000 runs of 2 "
            "robots needs about",
        "runs = 2\nsensor_noise = [" + "1" * 400 + "]\n":
            "[grids.g] `sensor_noise`: `sensor_noise` must be finite and non-negative, got an "
            "integer of 400 digits",
        "runs = 2\nobstacle_px = " + "1" * 400 + "\n":
            "[grids.g] `obstacle_px`: must be a number >= 0, got an integer of 400 digits",
        "runs = " + "1" * 400 + "\n": "[grids.g] `runs`: a batch of",
    }  # fmt: skip
    for body, message in cases.items():
        path = tmp_path / "grids.toml"
        path.write_text(base + body)
        with pytest.raises(ValueError) as info:
            load_grids(path)
        assert message in str(info.value) and "\n" not in str(info.value), str(info.value)


def _pair_states(stored):
    """The stored pair, and a refresh of it (another table, its description) not yet written."""
    d = stored.parent
    spec = load_grids(stored)["small"]
    old = stored_module._read(d, "small", spec)[0]
    new = old.copy()
    new.loc[0, "steps"] += 1  # a table the refresh would write
    text = new.to_csv(index=False, lineterminator="\n")
    about = json.loads((d / "small.json").read_text())
    about["sha256"] = hashlib.sha256(text.encode()).hexdigest()
    return d, spec, old, new, text, about


def test_a_refresh_stopped_between_its_renames_reads_the_old_pair_or_the_new(stored):
    d, spec, old, new, text, about = _pair_states(stored)
    staged = stored_module._staged(d / "small.csv.gz", about["sha256"])
    staged.write_bytes(gzip.compress(text.encode(), mtime=0))
    # stopped after the new table went aside: the old description, the old table
    assert stored_module._read(d, "small", spec)[0].equals(old)
    # stopped after the new description went in: its table is read from aside
    (d / "small.json").write_text(json.dumps(about, indent=1) + "\n")
    assert stored_module._read(d, "small", spec)[0].equals(new)
    # a first store stopped there (no table in place yet) is read the same way
    (d / "small.csv.gz").unlink()
    assert stored_module._read(d, "small", spec)[0].equals(new)


@pytest.mark.parametrize("failing", [1, 2])
def test_a_refresh_failing_at_either_write_leaves_the_old_pair_whole(stored, monkeypatch,
                                                                    failing):  # fmt: skip
    d, spec, old, new, _, _ = _pair_states(stored)
    real, calls = stored_module.write_atomically, []

    def write(path, data, **kwargs):
        calls.append(Path(path).name)
        if len(calls) == failing:
            raise OSError(28, "No space left on device")
        return real(path, data, **kwargs)

    monkeypatch.setattr(stored_module, "write_atomically", write)
    with pytest.raises(OSError, match="No space"):
        stored_module._store(d, "small", spec, new, seconds=1.0, made_by="test")
    assert stored_module._read(d, "small", spec)[0].equals(old)
    assert not list(d.glob(".*staged")) and calls[0].endswith(".staged")


def test_a_refresh_puts_the_new_pair_in_place_and_leaves_nothing_aside(stored):
    d, spec, _, new, _, _ = _pair_states(stored)
    (d / ".small.csv.gz.0123456789abcdef.staged").write_bytes(b"an earlier refresh's")
    stored_module._store(d, "small", spec, new, seconds=1.0, made_by="test")
    assert stored_module._read(d, "small", spec)[0].equals(new)
    assert not list(d.glob(".*staged"))
