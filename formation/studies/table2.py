"""Table 2 of [1]_ (Section 4.1): the paper's table, our runs reduced to it, the two side by side.

:func:`load_paper_table2` reads the paper's table, :func:`data_rates` shows what its "Data
(total)" per second would be, :func:`table2_runs` reduces our runs to the table's two
quantities, :func:`table2_ours` averages them, :func:`table2_comparison` puts ours beside the
paper's, cell by cell, and :func:`table2_ratios` gives IT2 over type-1 for both (errata R7-1
to R7-3).

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
"""

import numpy as np
import pandas as pd

from formation._data import data_path
from formation._validation import require_columns
from formation.metrics import first_collision_time
from formation.sim.result import RUN_END_KINDS

__all__ = [
    "data_rates",
    "load_paper_table2",
    "table2_comparison",
    "table2_ours",
    "table2_ratios",
    "table2_runs",
]


def load_paper_table2():
    """Return the paper's Table 2 as printed (``data/paper/table2.csv``).

    Returns
    -------
    pandas.DataFrame
        Columns ``environment`` (our world's name), ``paper_label``, ``controller``
        (``"t1"`` or ``"it2"``), ``data_total`` (the paper's undefined "Data (total)"),
        ``time_s`` ("Time (sec)") and ``failed`` (True where the paper prints "Fail in").

    Examples
    --------
    >>> t = load_paper_table2()
    >>> t.loc[t["environment"] == "circle", ["controller", "data_total", "failed"]].values.tolist()
    [['t1', 1169, True], ['it2', 486, False]]
    """
    return pd.read_csv(data_path("paper", "table2.csv"), comment="#")


def data_rates(table):
    """Return each row's "data" per second, the check that rules out a fixed logging period.

    Parameters
    ----------
    table : pandas.DataFrame
        Rows with ``data_total`` and ``time_s`` (s, > 0), such as :func:`load_paper_table2`.

    Returns
    -------
    pandas.DataFrame
        The table with ``data_per_s = data_total / time_s``.

    Raises
    ------
    ValueError
        If a column is missing or a time is not positive.

    Notes
    -----
    Data logged at a fixed period :math:`T` number :math:`t / T` after :math:`t` seconds,
    so every row of such a table has the same rate :math:`1 / T`. The paper's rows range from
    2.6 to 18.3 per second (errata R7-1).

    Examples
    --------
    >>> r = data_rates(load_paper_table2())
    >>> r["data_per_s"].round(2).tolist()[:2]
    [18.29, 4.35]
    """
    require_columns(table, "table", ("data_total", "time_s"))
    time = table["time_s"].to_numpy(dtype=float)
    if not np.all(time > 0):
        raise ValueError(f"`table` times must be positive, got {time.tolist()}")
    return table.assign(data_per_s=table["data_total"].to_numpy(dtype=float) / time)


def table2_runs(summary, events):
    """Reduce each run to Table 2's quantities: "data (total)", time, and whether it failed.

    Parameters
    ----------
    summary : pandas.DataFrame
        One row per run, in run order: ``run``, ``env``, ``leader``, ``seed``, ``arrived``,
        ``collisions``, ``data_total``, ``time_to_target_s``, ``takeover_time_s``
        (:meth:`formation.studies.scenario.ScenarioResult.summary`).
    events : pandas.DataFrame
        The same runs' events (columns ``run``, ``t``, ``kind``).

    Returns
    -------
    pandas.DataFrame
        One row per run: ``environment``, ``controller`` (the leader's kind; in Table 2 both
        robots run the same controller), ``seed``, ``data_total`` (control cycles until the
        run ended, errata R7-1), ``failed``, ``time_s`` and ``fail_time_s``,
        ``follower_finished``.

    Notes
    -----
    A run *fails* unless its leader reached the target without any robot crashing (the
    paper's "Fail in 63.9" rows are the controllers that "crash the wall", Section 4.1). For
    a run that did not fail, ``time_s`` is its time to the target; for one that did,
    ``fail_time_s`` and ``time_s`` are the time of its first collision, or of its end when it
    timed out without one. ``follower_finished`` marks failed runs that a follower still
    completed after taking over (errata R7-3).

    Raises
    ------
    ValueError
        If a column is missing.

    Examples
    --------
    >>> s = pd.DataFrame({"run": [0, 1], "env": ["open"] * 2, "leader": ["it2"] * 2,
    ...                   "seed": [0, 1], "arrived": [True, True], "collisions": [0, 1],
    ...                   "data_total": [504, 700], "time_to_target_s": [50.4, 70.0],
    ...                   "takeover_time_s": [float("nan"), 40.0]})
    >>> ev = pd.DataFrame({"run": [1], "t": [38.1], "kind": ["crash"]})
    >>> table2_runs(s, ev)[["failed", "time_s", "follower_finished"]].values.tolist()
    [[False, 50.4, False], [True, 38.1, True]]
    """
    require_columns(summary, "summary", ("run", "env", "leader", "seed", "arrived", "collisions",
                                  "data_total", "time_to_target_s",
                                  "takeover_time_s"))  # fmt: skip
    require_columns(events, "events", ("run", "t", "kind"))
    runs = summary["run"].to_numpy(dtype=int)
    n = int(runs.max()) + 1 if len(runs) else 1
    hit = first_collision_time(events, n)[runs]
    ends = events[events["kind"].isin(RUN_END_KINDS)].groupby("run")["t"].max()
    end = ends.reindex(runs).to_numpy(dtype=float)
    success = summary["arrived"].to_numpy(dtype=bool)
    failed = ~(success & (summary["collisions"].to_numpy() == 0))
    fail_time = np.where(failed, np.where(np.isnan(hit), end, hit), np.nan)
    time = np.where(failed, fail_time, summary["time_to_target_s"].to_numpy(dtype=float))
    return pd.DataFrame({
        "environment": summary["env"].to_numpy(), "controller": summary["leader"].to_numpy(),
        "seed": summary["seed"].to_numpy(), "data_total": summary["data_total"].to_numpy(),
        "failed": failed, "time_s": time, "fail_time_s": fail_time,
        "follower_finished": failed & success & summary["takeover_time_s"].notna().to_numpy(),
    })  # fmt: skip


def table2_ours(runs):
    """Average :func:`table2_runs` per environment and controller.

    Parameters
    ----------
    runs : pandas.DataFrame
        Rows of :func:`table2_runs`.

    Returns
    -------
    pandas.DataFrame
        One row per (environment, controller), in order of first appearance: ``n`` runs,
        ``data_total`` (mean), ``fail_share``, ``time_s`` (mean time to the target of the
        runs that did not fail, NaN if all failed), ``fail_time_s`` (mean failure time of
        those that failed, NaN if none did) and ``follower_finished`` (runs).

    Raises
    ------
    ValueError
        If a column is missing.

    Examples
    --------
    >>> runs = pd.DataFrame({"environment": ["open"] * 2, "controller": ["it2"] * 2,
    ...                      "data_total": [500, 700], "failed": [False, True],
    ...                      "time_s": [50.0, 38.0], "fail_time_s": [np.nan, 38.0],
    ...                      "follower_finished": [False, True]})
    >>> row = table2_ours(runs).iloc[0]
    >>> int(row["n"]), float(row["fail_share"]), float(row["time_s"]), float(row["fail_time_s"])
    (2, 0.5, 50.0, 38.0)
    """
    require_columns(runs, "runs", ("environment", "controller", "data_total", "failed", "time_s",
                            "fail_time_s", "follower_finished"))  # fmt: skip
    failed = runs["failed"].astype(bool)
    table = runs.assign(
        n=1,
        ok_time=runs["time_s"].where(~failed),
        fail_share=failed.astype(float),
        follower_finished=runs["follower_finished"].astype(int),
    )
    out = table.groupby(["environment", "controller"], sort=False).agg(
        n=("n", "sum"), data_total=("data_total", "mean"), fail_share=("fail_share", "mean"),
        time_s=("ok_time", "mean"), fail_time_s=("fail_time_s", "mean"),
        follower_finished=("follower_finished", "sum"),
    )  # fmt: skip
    return out.reset_index()


def _who_fails(t1_failed, it2_failed):
    return {(True, True): "both", (True, False): "T1", (False, True): "IT2"}.get(
        (bool(t1_failed), bool(it2_failed)), "none"
    )


def _lower(t1, it2, *, neither="neither"):
    """Which of two values is lower ("T1", "IT2", "equal"); NaN counts as infinite."""
    t1 = np.inf if np.isnan(t1) else t1
    it2 = np.inf if np.isnan(it2) else it2
    if np.isinf(t1) and np.isinf(it2):
        return neither
    return "equal" if t1 == it2 else ("T1" if t1 < it2 else "IT2")


def _time_cell(failed, time_s, fail_time_s):
    return f"fail in {fail_time_s:.1f}" if failed else f"{time_s:.1f}"


def _table2_pairs(paper, ours, *, t1, majority):
    """Yield, per environment of ``paper`` in its order, its T1 and IT2 rows and ours."""
    require_columns(
        paper, "paper", ("environment", "controller", "data_total", "time_s", "failed")
    )
    require_columns(ours, "ours", ("environment", "controller", "data_total", "fail_share",
                                   "time_s", "fail_time_s"))  # fmt: skip
    if not (0.0 <= majority < 1.0):
        raise ValueError(f"`majority` must be in [0, 1), got {majority!r}")
    mine = ours.set_index(["environment", "controller"])
    theirs = paper.set_index(["environment", "controller"])
    for env in dict.fromkeys(paper["environment"]):
        missing = [c for c in (t1, "it2") if (env, c) not in mine.index]
        if missing:
            raise ValueError(f"`ours` must have rows for {env!r} and {missing}, got none")
        yield (
            env,
            (theirs.loc[(env, "t1")], theirs.loc[(env, "it2")]),
            (mine.loc[(env, t1)], mine.loc[(env, "it2")]),
        )


def table2_comparison(paper, ours, *, t1="t1-8", majority=0.5):
    """Put our Table 2 beside the paper's, with agree/differs per comparable cell.

    Parameters
    ----------
    paper : pandas.DataFrame
        The paper's table (:func:`load_paper_table2`).
    ours : pandas.DataFrame
        Our table (:func:`table2_ours`), with a row per environment for ``t1`` and ``"it2"``.
    t1 : str
        Which of our type-1 controllers stands for the paper's "T1FLC" (errata R7-2).
    majority : float
        A controller *fails* in our table when more than this share of its runs failed
        (with one run: when it failed), in [0, 1).

    Returns
    -------
    pandas.DataFrame
        One row per environment of ``paper``, in its order, indexed by environment:

        - ``data T1``, ``data IT2``: paper's, ours (mean), side by side;
        - ``time T1``, ``time IT2``: "111.7" or "fail in 63.9", paper's and ours (ours: the
          mean time to the target, or the mean failure time when the controller fails);
        - ``fail share T1 ours``, ``fail share IT2 ours``;
        - ``who fails`` ("T1", "IT2", "both", "none"), ``fewer data`` and ``faster``
          ("T1", "IT2", "equal"; a failing controller never arrives, so "neither" when
          both fail), each as ``<name> paper``, ``<name> ours`` and ``<name>`` = "agree" or
          "differs".

    Raises
    ------
    ValueError
        If a column is missing, ``majority`` is out of range, or ``ours`` lacks a row the
        paper has.

    Examples
    --------
    >>> paper = load_paper_table2()
    >>> paper = paper[paper["environment"] == "circle"]
    >>> ours = pd.DataFrame({"environment": ["circle"] * 2, "controller": ["t1-8", "it2"],
    ...                      "n": [1, 1], "data_total": [2093.0, 1983.0],
    ...                      "fail_share": [0.0, 0.0], "time_s": [209.3, 198.3],
    ...                      "fail_time_s": [np.nan, np.nan], "follower_finished": [0, 0]})
    >>> row = table2_comparison(paper, ours).loc["circle"]
    >>> row[["who fails paper", "who fails ours", "who fails", "faster"]].tolist()
    ['T1', 'none', 'differs', 'agree']
    """
    rows = {}
    for env, (p1, p2), (o1, o2) in _table2_pairs(paper, ours, t1=t1, majority=majority):
        f1, f2 = o1["fail_share"] > majority, o2["fail_share"] > majority
        cells = {
            "data T1 paper": int(p1["data_total"]), "data T1 ours": round(o1["data_total"]),
            "data IT2 paper": int(p2["data_total"]), "data IT2 ours": round(o2["data_total"]),
            "time T1 paper": _time_cell(p1["failed"], p1["time_s"], p1["time_s"]),
            "time T1 ours": _time_cell(f1, o1["time_s"], o1["fail_time_s"]),
            "time IT2 paper": _time_cell(p2["failed"], p2["time_s"], p2["time_s"]),
            "time IT2 ours": _time_cell(f2, o2["time_s"], o2["fail_time_s"]),
            "fail share T1 ours": float(o1["fail_share"]),
            "fail share IT2 ours": float(o2["fail_share"]),
            "who fails paper": _who_fails(p1["failed"], p2["failed"]),
            "who fails ours": _who_fails(f1, f2),
            "fewer data paper": _lower(float(p1["data_total"]), float(p2["data_total"])),
            "fewer data ours": _lower(float(o1["data_total"]), float(o2["data_total"])),
            "faster paper": _lower(np.nan if p1["failed"] else float(p1["time_s"]),
                                   np.nan if p2["failed"] else float(p2["time_s"])),
            "faster ours": _lower(np.nan if f1 else float(o1["time_s"]),
                                  np.nan if f2 else float(o2["time_s"])),
        }  # fmt: skip
        for name in ("who fails", "fewer data", "faster"):
            same = cells[f"{name} paper"] == cells[f"{name} ours"]
            cells[name] = "agree" if same else "differs"
        rows[env] = cells
    return pd.DataFrame.from_dict(rows, orient="index").rename_axis("environment")


def table2_ratios(paper, ours, *, t1="t1-8", majority=0.5):
    """Return Table 2's IT2 / type-1 ratios, the paper's beside ours, per environment.

    Parameters
    ----------
    paper, ours, t1, majority
        As in :func:`table2_comparison`.

    Returns
    -------
    pandas.DataFrame
        Indexed by environment in the paper's order: ``data paper``, ``data ours`` (IT2's
        "data (total)" over type-1's) and ``time paper``, ``time ours`` (IT2's time to the
        target over type-1's; NaN where either controller fails, since a failure time is no
        time to the target).

    Raises
    ------
    ValueError
        If a column is missing, ``majority`` is out of range, or ``ours`` lacks a row the
        paper has.

    Notes
    -----
    A ratio below 1 means IT2 needs less: :math:`r = q_{IT2} / q_{T1}` for ``q`` the data
    or the time. The paper's own data ratios run from 0.38 (six obstacles) to 0.85 (oval).

    Examples
    --------
    >>> paper = load_paper_table2()
    >>> paper = paper[paper["environment"] == "six-obstacles"]
    >>> ours = pd.DataFrame({"environment": ["six-obstacles"] * 2, "controller": ["t1-8", "it2"],
    ...                      "data_total": [1000.0, 500.0], "fail_share": [0.0, 0.0],
    ...                      "time_s": [100.0, 50.0], "fail_time_s": [np.nan, np.nan]})
    >>> table2_ratios(paper, ours).round(2).values.tolist()
    [[0.38, 0.5, 2.5, 0.5]]
    """
    rows = {}
    for env, (p1, p2), (o1, o2) in _table2_pairs(paper, ours, t1=t1, majority=majority):
        ours_failed = o1["fail_share"] > majority or o2["fail_share"] > majority
        rows[env] = {
            "data paper": float(p2["data_total"]) / float(p1["data_total"]),
            "data ours": float(o2["data_total"]) / float(o1["data_total"]),
            "time paper": np.nan if p1["failed"] or p2["failed"]
            else float(p2["time_s"]) / float(p1["time_s"]),
            "time ours": np.nan if ours_failed else float(o2["time_s"]) / float(o1["time_s"]),
        }  # fmt: skip
    return pd.DataFrame.from_dict(rows, orient="index").rename_axis("environment")
