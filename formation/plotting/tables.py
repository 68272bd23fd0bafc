"""Result tables for the book: a DataFrame as an HTML table that fits the page, units in the
headers, with the same table as text for nbval to compare."""

import html
import re

import pandas as pd

__all__ = ["UNIT_SUFFIXES", "ResultTable", "header_with_unit", "results_table"]

#: Column-name suffixes the package uses for units, longest first, and how a header shows them.
UNIT_SUFFIXES = (
    ("_rad_s2", "rad/s²"),
    ("_rad_s", "rad/s"),
    ("_px_s", "px/s"),
    ("_rpm", "rpm"),
    ("_deg", "deg"),
    ("_rad", "rad"),
    ("_px", "px"),
    ("_us", "µs"),
    ("_s", "s"),
)

_STYLE = (
    "<style>"
    ".formation-table-wrap{overflow-x:auto;max-width:100%;margin:0.4em 0 1em 0}"
    "table.formation-table{font-size:0.8em;border-collapse:collapse;width:auto;margin:0}"
    "table.formation-table caption{caption-side:top;text-align:left;font-weight:600;"
    "padding:0 0 0.3em 0}"
    "table.formation-table th,table.formation-table td{padding:0.2em 0.45em;"
    "vertical-align:top;white-space:normal}"
    "table.formation-table thead th{text-align:center;border-bottom:1px solid #888;"
    "min-width:3em;max-width:9em}"
    "table.formation-table tbody th{text-align:left;white-space:nowrap}"
    "table.formation-table td{text-align:right;font-variant-numeric:tabular-nums}"
    "</style>"
)


def header_with_unit(name):
    """Return a column name as a header: words spaced, the unit suffix in parentheses.

    Parameters
    ----------
    name : object
        A column or index name; anything but a string is returned as text unchanged.

    Returns
    -------
    str
        ``"min_clearance_px"`` -> ``"min clearance (px)"``; a name without a unit suffix only
        has its underscores replaced by spaces.

    Examples
    --------
    >>> header_with_unit("min_clearance_px"), header_with_unit("omega_rate_rms_rad_s2")
    ('min clearance (px)', 'omega rate rms (rad/s²)')
    >>> header_with_unit("arrived"), header_with_unit(0.5)
    ('arrived', '0.5')
    """
    if not isinstance(name, str):
        return str(name)
    for suffix, unit in UNIT_SUFFIXES:
        if name.endswith(suffix) and len(name) > len(suffix):
            return f"{name[: -len(suffix)].replace('_', ' ')} ({unit})"
    return name.replace("_", " ")


class ResultTable:
    """A table as the book shows it: HTML in the page, text where nbval compares.

    Made by :func:`results_table`; a notebook displays it as the last value of a cell or with
    ``IPython.display.display``.

    Attributes
    ----------
    frame : pandas.DataFrame
        The table, headers already renamed.
    caption : str or None
        Line shown above the table (and printed above its text).
    index : bool
        Whether the row labels are shown.
    """

    def __init__(self, frame, *, caption=None, index=True):
        self.frame, self.caption, self.index = frame, caption, index

    def __repr__(self):
        text = self.frame.to_string(index=self.index)
        return text if self.caption is None else f"{self.caption}\n{text}"

    def _repr_html_(self):
        table = self.frame.to_html(
            index=self.index, border=0, classes="formation-table", na_rep="NaN", escape=True
        )
        if self.caption is not None:
            caption = f"<caption>{html.escape(self.caption)}</caption>"
            table = re.sub(r"(<table[^>]*>)", lambda m: m.group(1) + caption, table, count=1)
        return f'{_STYLE}<div class="formation-table-wrap">{table}</div>'


def results_table(frame, *, caption=None, index=True, transpose=False):
    """Return a DataFrame as a result table that fits the book's column, units in the headers.

    Parameters
    ----------
    frame : pandas.DataFrame or pandas.Series
        The results, already rounded as they are to be read. Column and index names with a unit
        suffix (``_px``, ``_s``, ``_rpm``, ``_rad_s2``, ...: :data:`UNIT_SUFFIXES`) are shown
        with the unit in parentheses; every level of a MultiIndex is renamed.
    caption : str, optional
        Line shown above the table.
    index : bool, optional
        Show the row labels (False for a default range index).
    transpose : bool, optional
        Show the columns as rows: for a few rows of many columns.

    Returns
    -------
    ResultTable
        Shown as an HTML table (headers that wrap, a horizontal scroll bar only if a table is
        still wider than the page) and as ``DataFrame.to_string`` text.

    Raises
    ------
    TypeError
        If `frame` is not a DataFrame or a Series.

    Examples
    --------
    >>> t = results_table(pd.DataFrame({"time_to_target_s": [102.5], "arrived": [True]}))
    >>> print(repr(t))
       time to target (s)  arrived
    0               102.5     True
    >>> "<th>time to target (s)</th>" in t._repr_html_()
    True
    """
    if isinstance(frame, pd.Series):
        frame = frame.to_frame()
    if not isinstance(frame, pd.DataFrame):
        kind = type(frame).__name__
        raise TypeError(f"`frame` must be a pandas DataFrame or Series, got {kind}")
    frame = frame.T if transpose else frame.copy()
    frame.columns = _renamed(frame.columns)
    frame.index = _renamed(frame.index)
    return ResultTable(frame, caption=caption, index=index)


def _renamed(labels):
    """An Index or MultiIndex with every label and level name passed through header_with_unit."""
    if isinstance(labels, pd.MultiIndex):
        renamed = labels.set_levels(
            [level.map(_maybe_header) for level in labels.levels], verify_integrity=False
        )
    else:
        renamed = labels.map(_maybe_header)
    return renamed.set_names([_maybe_header(n) if n is not None else None for n in labels.names])


def _maybe_header(label):
    """Rename string labels only: numbers and booleans stay as they are."""
    return header_with_unit(label) if isinstance(label, str) else label
