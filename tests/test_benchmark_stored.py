"""The world benchmark stored and re-checked (formation.studies.stored on benchmark grids), the
world census, the claims' verdicts (formation.studies.claims) and the benchmark's figures."""

import gzip
import hashlib
import json
import warnings

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from formation._data import data_path
from formation.plotting import plot_level_success, plot_noise_success
from formation.stats import cluster_bootstrap, holm, paired_world_test
from formation.studies.benchmark import (
    CENSUS_RESOLUTION_PX,
    benchmark_table,
    run_benchmark,
    world_census,
)
from formation.studies.claims import CLAIM_TEXTS, VERDICT_COLUMNS, benchmark_verdicts, noise_change
from formation.studies.scenario import Scenario
from formation.studies.stored import (
    BENCHMARK_FIELDS,
    StaleGridWarning,
    compute_grids,
    load_grids,
    stored_grids,
)
from formation.studies.sweep import Cell, simulate_cells
from formation.world import LEVELS, disc_path_exists, world_to_toml
from formation.world.procedural import procedural

BENCH = """
[defaults]
levels = ["easy", "arena-oval"]
runs = 3
split = "design"

[grids.worlds]

[grids.noise]
pairs = [["it2", "it2"]]
sensor_noise = [0.0, 5.0]
t_max = 4.0

[grids.more]
pairs = [["it2", "it2"]]
sensor_noise = [10.0]
t_max = 4.0
"""


@pytest.fixture()
def bench_file(tmp_path):
    path = tmp_path / "bench.toml"
    path.write_text(BENCH)
    compute_grids(path, progress=False)
    return path


def test_benchmark_grids_round_trip_and_are_rechecked_bit_for_bit(bench_file):
    got = stored_grids(path=bench_file, check_runs=2)
    assert all(g.stored and g.identical for g in got.values())
    assert (
        str(got["worlds"])
        == "worlds: 2 levels x 3 worlds, stored; 4 of them re-run here: identical"
    )
    assert str(got["noise"]).startswith("noise: 4 cells x 3 runs, stored; 8 of them")
    direct = run_benchmark(["easy", "arena-oval"], [("it2", "it2")], split="design",
                           n_worlds=3, sensor_noise=[0.0, 5.0], t_max=4.0)  # fmt: skip
    pd.testing.assert_frame_equal(got["noise"].table, direct, check_exact=True)


def test_a_changed_benchmark_row_is_caught_and_recomputed(bench_file):
    data = bench_file.parent / "noise.csv.gz"
    table = pd.read_csv(data, keep_default_na=False, na_values=[""])
    table.loc[0, "path_length_px"] += 1.0  # the first world of the first cell: re-run
    text = table.to_csv(index=False, lineterminator="\n")
    data.write_bytes(gzip.compress(text.encode(), mtime=0))
    meta = bench_file.parent / "noise.json"
    about = json.loads(meta.read_text())
    about["sha256"], about["engine"] = hashlib.sha256(text.encode()).hexdigest(), "other"
    meta.write_text(json.dumps(about))
    with pytest.warns(StaleGridWarning, match=r"stale: 'path_length_px' of the run "
                                               r"level=easy, leader=it2"):  # fmt: skip
        got = stored_grids(["noise"], path=bench_file, check_runs=1)["noise"]
    assert not got.stored
    assert got.table.loc[0, "path_length_px"] == table.loc[0, "path_length_px"] - 1.0


def test_a_census_whose_worlds_differ_is_never_used(bench_file):
    # Same code, other worlds: a census has no statistical fallback, the worlds must match.
    data, meta = bench_file.parent / "worlds.csv.gz", bench_file.parent / "worlds.json"
    table = pd.read_csv(data, keep_default_na=False, na_values=[""])
    table.loc[0, "digest"] = "0" * 64
    text = table.to_csv(index=False, lineterminator="\n")
    data.write_bytes(gzip.compress(text.encode(), mtime=0))
    about = json.loads(meta.read_text())
    about["sha256"] = hashlib.sha256(text.encode()).hexdigest()
    meta.write_text(json.dumps(about))
    with pytest.warns(StaleGridWarning, match="must be identical on every machine"):
        got = stored_grids(["worlds"], path=bench_file, check_runs=1)["worlds"]
    assert not got.stored and got.table.loc[0, "digest"] != "0" * 64


def test_benchmark_grids_that_differ_in_noise_are_rechecked_together(bench_file, monkeypatch):
    from formation.studies import stored as module

    calls = []
    real = module._run
    monkeypatch.setattr(module, "_run", lambda spec, **kw: calls.append(spec) or real(spec, **kw))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        stored_grids(["noise", "more"], path=bench_file, check_runs=1)
    assert [c["sensor_noise"] for c in calls] == [[0.0, 5.0, 10.0]]


def test_the_benchmark_fields_are_run_benchmarks_arguments():
    import inspect

    names = set(inspect.signature(run_benchmark).parameters)
    assert set(BENCHMARK_FIELDS) - {"runs", "leader_fails_at"} <= names


def test_census_lists_each_world_with_its_digest_and_the_grid_check():
    t = world_census(["hard", "arena-circle"], split="design", n_worlds=2)
    assert t["env"].tolist() == [f"procedural:{level}:{seed}" for level in ("hard", "arena-circle")
                                 for seed in (0, 1)]  # fmt: skip
    for row in t.itertuples():
        world = procedural(row.world_seed, row.level)
        assert row.digest == hashlib.sha256(world_to_toml(world).encode()).hexdigest()
        assert row.n_circles == len(world.circles) and row.n_polygons == len(world.polygons)
        assert row.solvable_grid == disc_path_exists(world, margin=LEVELS[row.level]["margin"],
                                                     resolution=CENSUS_RESOLUTION_PX)  # fmt: skip
        assert row.n_wall_segments == sum(len(w) - 1 for w in world.walls)
    assert (t.loc[t["level"] == "arena-circle", "n_wall_segments"] >= 64).all()  # the ring
    assert t["digest"].nunique() == 4


def test_run_benchmark_rows_equal_one_cell_per_condition():
    # The tasks group a level's conditions on the same generated worlds; each row must still
    # be the run of its own cell.
    got = run_benchmark(["medium"], [("it2", "it2"), ("pid", "pid")], split="design", n_worlds=3,
                        sensor_noise=[0.0, 3.0], t_max=3.0, batch_runs=2)  # fmt: skip
    worlds = tuple(procedural(s, "medium") for s in (0, 1, 2))
    for (leader, follower, sigma), rows in got.groupby(["leader", "follower", "sensor_noise"],
                                                       sort=False):  # fmt: skip
        sc = Scenario.from_config("procedural:medium:0", leader=leader, follower=follower,
                                  sensor_noise=sigma, t_max=3.0)  # fmt: skip
        (alone,) = simulate_cells([Cell(sc, (0, 1, 2), worlds=worlds)])
        for column in ("path_length_px", "formation_rmse_px", "outcome", "collisions"):
            assert rows[column].tolist() == alone[column].tolist(), (leader, sigma, column)


# --- the claims -------------------------------------------------------------------------------

N_WORLDS = 40


def _runs(level, pair, sigma, clean, rms=None, *, failed=None):
    n = len(clean)
    out = pd.DataFrame({"level": level, "split": "test", "leader": pair[0], "follower": pair[1],
                        "sensor_noise": sigma, "world_seed": np.arange(n),
                        "arrived_clean": np.asarray(clean, dtype=bool),
                        "arrived": np.asarray(clean, dtype=bool),
                        "omega_rate_rms_rad_s2": np.ones(n) if rms is None else rms,
                        "time_to_target_s": 50.0, "collisions": 0, "max_abs_omega_rpm": 10.0,
                        "omega_total_variation_rpm": 100.0})  # fmt: skip
    if failed is not None:
        out["leader_failed"] = failed
    return out


def _synthetic():
    """Two levels: at "good" IT2 loses nothing with noise, type-1 loses 30 worlds; IT2 equals
    T1-27, is smoother than PID everywhere and completes after failures. At "flat" nothing
    differs."""
    rng = np.random.default_rng(3)
    n, tables, fails = N_WORLDS, [], []
    it2, t1, t27, pid = ("it2", "it2"), ("t1-8", "t1-8"), ("t1-27", "t1-27"), ("pid", "pid")
    base = np.ones(n, dtype=bool)
    for level in ("good", "flat"):
        lost = np.zeros(n, dtype=bool)
        if level == "good":
            lost[:30] = True
        tables += [_runs(level, it2, 0.0, base), _runs(level, it2, 5.0, base),
                   _runs(level, t1, 0.0, base), _runs(level, t1, 5.0, ~lost),
                   _runs(level, t27, 0.0, base)]  # fmt: skip
        smooth = rng.uniform(1, 2, n)
        tables[-5]["omega_rate_rms_rad_s2"] = smooth  # it2/it2 at 0 px
        tables.append(_runs(level, pid, 0.0, base,
                            rms=smooth + (1.0 if level == "good" else 0.0)))  # fmt: skip
        ok = np.ones(n, dtype=bool) if level == "good" else np.arange(n) % 2 == 0
        fails += [_runs(level, it2, 0.0, ok, failed=True),
                  _runs(level, t1, 0.0, np.zeros(n, dtype=bool) if level == "good" else ok,
                        failed=True)]  # fmt: skip
    return pd.concat(tables, ignore_index=True), pd.concat(fails, ignore_index=True)


def test_verdicts_follow_the_stated_tests():
    runs, fail = _synthetic()
    v = benchmark_verdicts(runs, fail, n_resamples=2000)
    assert list(v.columns) == list(VERDICT_COLUMNS) and set(v["claim"]) <= set(CLAIM_TEXTS)
    assert (v["unit"] == "world").all() and (v["n_worlds"] == N_WORLDS).all()
    got = {(r.claim, r.level, r.condition): r for r in v.itertuples()}
    # (a): only the worlds type-1 lost are untied; the p-value is the sign test's
    a = got[("a", "good", "5 px")]
    change = [noise_change(runs, p, "good", 5.0) for p in (("it2", "it2"), ("t1-8", "t1-8"))]
    expect = paired_world_test(change[0].to_numpy(), change[1].to_numpy()).p_value
    assert a.p == expect and a.statistic == pytest.approx(30 / N_WORLDS)
    assert a.verdict == "supported" and got[("a", "flat", "5 px")].verdict == "not supported"
    # Holm over every test of the call, in order
    tests = v[v["p"].notna()]
    assert np.array_equal(tests["p_holm"].to_numpy(), holm(tests["p"].to_numpy()))
    # (b): the same success: difference 0, interval [0, 0] above -0.05 at the Bonferroni level
    b = got[("b", "good", "0 px")]
    k = int(v["confidence"].notna().sum())
    assert b.confidence == pytest.approx(1 - 0.05 / k) and (b.ci_low, b.ci_high) == (0.0, 0.0)
    assert b.verdict == "supported"
    # (c): IT2 is smoother in every "good" world, never in "flat" (ties everywhere)
    assert got[("c", "good", "0 px")].verdict == "supported"
    assert got[("c", "good", "0 px")].statistic == pytest.approx(-1.0)
    assert got[("c", "flat", "0 px")].verdict == "not supported"
    # (d): all arrive at "good"; half at "flat" (interval straddles 0.5); type-1 none at "good"
    assert got[("d", "good", "it2/it2")].verdict == "supported"
    assert got[("d", "flat", "it2/it2")].verdict == "not supported"
    assert got[("d", "good", "t1-8/t1-8")].verdict == "contradicted"
    flat = cluster_bootstrap(np.arange(N_WORLDS) % 2 == 0, np.arange(N_WORLDS),
                             n_resamples=2000, confidence=1 - 0.05 / k, seed=0)  # fmt: skip
    d = got[("d", "flat", "it2/it2")]
    assert (d.ci_low, d.ci_high) == (flat.lower, flat.upper)
    # (d'): IT2 completes in 40 worlds where type-1 completes in none
    assert got[("d'", "good", "it2/it2 vs t1-8/t1-8")].verdict == "supported"


def test_a_verdict_can_be_contradicted():
    runs, fail = _synthetic()
    swap = runs["leader"].map({"it2": "t1-8", "t1-8": "it2"}).fillna(runs["leader"])
    follower = runs["follower"].map({"it2": "t1-8", "t1-8": "it2"}).fillna(runs["follower"])
    pid_rms = runs["leader"] == "pid"
    runs = runs.assign(leader=swap, follower=follower)
    # the PID is now the smoother one where it was rougher
    runs.loc[pid_rms, "omega_rate_rms_rad_s2"] -= 2.0
    v = benchmark_verdicts(runs, fail, n_resamples=500)
    got = {(r.claim, r.level): r.verdict for r in v.itertuples()
           if r.condition in ("5 px", "0 px")}  # fmt: skip
    assert got[("a", "good")] == "contradicted"
    assert got[("c", "good")] == "contradicted"


def test_verdicts_refuse_pseudo_replication_and_missing_pairs():
    runs, fail = _synthetic()
    with pytest.raises(ValueError, match="more than one run per world"):
        benchmark_verdicts(pd.concat([runs, runs]), fail)
    with pytest.raises(ValueError, match="no run of pid/pid"):
        benchmark_verdicts(runs[runs["leader"] != "pid"], fail)
    with pytest.raises(ValueError, match=r"`fail` must have the columns \['leader_failed'\]"):
        benchmark_verdicts(runs, fail.drop(columns="leader_failed"))
    with pytest.raises(ValueError, match="`alpha` must be in"):
        benchmark_verdicts(runs, fail, alpha=1.5)


def test_plots_draw_the_table_rates_and_intervals():
    runs, _ = _synthetic()
    table = benchmark_table(runs, n_resamples=200)
    ax = plot_level_success(table, pairs=[("it2", "it2"), ("t1-8", "t1-8")])
    assert ax.lines[0].get_ydata().tolist() == [100.0, 100.0]
    plt.close(ax.figure)
    fig = plot_noise_success(table)
    lines = [ln for ax in fig.axes if ax.get_visible() for ln in ax.lines]
    assert len(lines) == 4  # two levels x the two pairs with several noise levels
    t1_good = fig.axes[0].lines[1].get_ydata().tolist()
    assert t1_good == [100.0, 100 * (1 - 30 / N_WORLDS)]
    plt.close(fig)
    with pytest.raises(ValueError, match="`rate` must be one of"):
        plot_level_success(table, rate="speed")
    with pytest.raises(ValueError, match="`pairs`: x/y has no row"):
        plot_level_success(table, pairs=[("x", "y")])


def test_the_repository_benchmark_matches_its_file():
    """Editing data/benchmark/benchmark.toml without `make benchmark-data` fails here, fast."""
    path = data_path("benchmark", "benchmark.toml")
    grids = load_grids(path)
    for name, fields in grids.items():
        about = json.loads((path.parent / f"{name}.json").read_text())
        text = gzip.decompress((path.parent / f"{name}.csv.gz").read_bytes())
        assert about["fields"] == fields, name
        assert hashlib.sha256(text).hexdigest() == about["sha256"], name
        cells = len(fields.get("pairs", [None])) * len(fields.get("sensor_noise", [0.0]))
        assert about["rows"] == cells * len(fields["levels"]) * fields["runs"], name
    assert grids["worlds"]["runs"] >= 500 and len(grids["worlds"]["levels"]) >= 4


def test_every_stored_test_world_passed_the_independent_check():
    path = data_path("benchmark", "worlds.csv.gz")
    census = pd.read_csv(path)
    assert len(census) >= 4 * 500 and census["solvable_grid"].all()
    assert census["digest"].nunique() == len(census)  # no world twice


def test_noise_panels_show_their_x_axis_where_the_panel_below_is_empty():
    # Five levels on a 2 x 3 grid: the third column's only panel is in the first row.
    runs, _ = _synthetic()
    levels = ["easy", "medium", "hard", "arena-circle", "arena-oval"]
    table = benchmark_table(runs[runs["level"] == "good"], n_resamples=100)
    table = pd.concat([table.assign(level=level) for level in levels], ignore_index=True)
    fig = plot_noise_success(table)
    shown = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in shown] == levels
    labelled = [ax.get_title() for ax in shown if ax.get_xlabel()]
    assert labelled == ["hard", "arena-circle", "arena-oval"]
    assert all(t.get_visible() for t in shown[2].get_xticklabels() if t.get_text())
    plt.close(fig)
