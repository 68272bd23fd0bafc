"""Fingerprints of what a figure draws: text that nbval can compare, on any CPU.

nbval compares the text a checked cell prints, never its images. :func:`fingerprint` turns a
figure into a few lines of text that name what it draws (per axes: title, axis labels, limits,
legend entries, and per kind of artist a count, a short hash of the data and their bounds), so
that a figure printed beside its checked numbers is checked too. The data are rounded to
significant digits before hashing, and pixels, fonts and layout are left out: the package
promises the same data on every CPU, not the same rendering (notebooks/11_limits.ipynb).
:func:`fingerprinted_figures` lists the fingerprints a book's notebooks print in checked cells.
"""

import hashlib
import json
import re
from collections import Counter
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.animation import Animation
from matplotlib.axes import Axes
from matplotlib.collections import PathCollection, QuadMesh
from matplotlib.figure import Figure
from matplotlib.patches import FancyArrowPatch
from matplotlib.text import Annotation
from matplotlib.ticker import FixedLocator

__all__ = ["DIGITS", "fingerprint", "fingerprinted_figures", "round_significant"]

#: Significant digits kept of every drawn number before hashing, by default.
DIGITS = 6

#: Hex digits of the SHA-256 printed per kind of artist.
_HASH_HEX = 12

#: First line of every fingerprint: "NAME | figure, 3 axes", "NAME | animation, 40 frames,
#: 1 axes" or "NAME | 2 axes of a figure with 4".
_HEADER = re.compile(r"^(?P<name>.+?) \| (?:figure, |animation, \d+ frames, )?(?P<n>\d+) axes")

_CHECKED = "# NBVAL_CHECK_OUTPUT"


def round_significant(values, *, digits=DIGITS):
    """Return numbers as text rounded to significant digits, the same on every machine.

    Parameters
    ----------
    values : array_like of float
        Any shape; masked entries count as NaN.
    digits : int
        Significant digits kept, 1 to 17.

    Returns
    -------
    list of str
        One string per value, in C order, in scientific notation (``"4.80123e+02"``); NaN and
        infinities as ``"nan"``, ``"inf"``, ``"-inf"``, and -0.0 as 0.

    Raises
    ------
    ValueError
        If `digits` is not an integer from 1 to 17.

    Notes
    -----
    Python's float formatting rounds the exact binary value correctly (round half to even), on
    every platform; no ``log10`` or ``pow``, which depend on the CPU, is involved. Two numbers
    that differ in the last bits give the same text unless they straddle a rounding midpoint of
    the last kept digit (for random data, about once in ``10**(17 - digits)`` values). The
    digits are relative to each value, so a zero that one computation gives as ``1e-17`` and
    another as ``-3e-17`` is not absorbed.

    Examples
    --------
    >>> round_significant([480.123456789, 480.1234567891, -0.0, np.nan], digits=6)
    ['4.80123e+02', '4.80123e+02', '0.00000e+00', 'nan']
    """
    _check_digits(digits)
    array = np.ma.filled(np.ma.asarray(values, dtype=float), np.nan)
    fmt = f"{{:.{int(digits) - 1}e}}".format
    return [fmt(v) for v in (array.ravel() + 0.0).tolist()]


def _check_digits(digits):
    if not (isinstance(digits, int | np.integer) and 1 <= digits <= 17):
        raise ValueError(f"`digits` must be an integer from 1 to 17, got {digits!r}")


def _items_digest(items, digits):
    """SHA-256 prefix of a sequence of strings and arrays (arrays rounded, with their shapes)."""
    h = hashlib.sha256()
    for item in items:
        if isinstance(item, str):
            h.update(b"s" + item.encode() + b"\0")
        else:
            array = np.ma.asarray(item, dtype=float)
            h.update(f"a{array.shape}:".encode())
            h.update(",".join(round_significant(array, digits=digits)).encode() + b"\0")
    return h.hexdigest()[:_HASH_HEX]


def _number(value, digits):
    """One number as short text, rounded like the hashes."""
    return f"{float(round_significant([value], digits=digits)[0]):.{digits}g}"


def _bounds(points, digits):
    """``x lo..hi | y lo..hi`` of an (n, 2) array, NaNs ignored; "" without finite points."""
    points = np.ma.filled(np.ma.asarray(points, dtype=float), np.nan).reshape(-1, 2)
    points = points[np.isfinite(points).all(axis=1)]
    if len(points) == 0:
        return ""
    lo, hi = points.min(axis=0), points.max(axis=0)
    return " | " + " | ".join(
        f"{axis} {_number(a, digits)}..{_number(b, digits)}"
        for axis, a, b in zip("xy", lo, hi, strict=True)
    )


def _quote(text):
    """A string in double quotes on one line (newlines shown as \\n)."""
    return '"' + str(text).replace("\n", "\\n") + '"'


def _label(artist):
    """The artist's own label, or "" for matplotlib's automatic ``_child`` names."""
    label = str(artist.get_label())
    return "" if label.startswith("_") else label


def _line_data(line):
    """What a Line2D draws: its label and its (x, y) points."""
    xy = line.get_xydata()
    return [_label(line), xy], xy


def _patch_data(patch):
    """What a patch draws: its label and its outline's vertices in its own coordinates."""
    if isinstance(patch, FancyArrowPatch):
        # Its get_path() goes through display coordinates (layout, dpi): use its two ends,
        # or the path it was given, which matplotlib keeps under these (private) names.
        ends = getattr(patch, "_posA_posB", None)
        points = np.asarray(ends if ends is not None else patch._path_original.vertices)
    else:
        points = patch.get_patch_transform().transform(patch.get_path().vertices)
    return [_label(patch), points], points


def _collection_data(collection):
    """What a collection draws: paths or mesh, offsets, sizes, mapped values, contour levels."""
    items = [_label(collection)]
    if isinstance(collection, QuadMesh):
        points = collection.get_coordinates()
        items.append(points)
    else:
        paths = [p.vertices for p in collection.get_paths()]
        items += paths
        points = np.concatenate(paths) if paths else np.empty((0, 2))
    offsets = np.asarray(collection.get_offsets())
    items.append(offsets)
    if isinstance(collection, PathCollection):  # a scatter: the markers sit at the offsets
        items.append(collection.get_sizes())
        points = offsets
    for extra in (collection.get_array(), getattr(collection, "levels", None)):
        if extra is not None:
            items.append(extra)
    return items, points


def _text_data(text):
    """What a text draws: its string and where (an annotation: also the point it marks)."""
    items = [text.get_text(), np.asarray(text.get_position(), dtype=float)]
    if isinstance(text, Annotation):
        items.append(np.asarray(text.xy, dtype=float))
    return items, None


def _image_data(image):
    """What an image draws: its values and its extent."""
    values = image.get_array()
    return [values, np.asarray(image.get_extent(), dtype=float)], None


#: Kinds of artist, each an attribute of an Axes holding them in drawing order, and what each
#: artist of the kind draws: (items to hash, points drawn or None).
_KINDS = {
    "lines": _line_data,
    "patches": _patch_data,
    "collections": _collection_data,
    "images": _image_data,
    "texts": _text_data,
}


def _kind_line(kind, artists, digits):
    """``lines 7 #hash | x lo..hi | y lo..hi`` for the visible artists of one kind."""
    items, points = [], []
    for artist in artists:
        data, drawn = _KINDS[kind](artist)
        items += [type(artist).__name__, *data]
        if drawn is not None:
            points.append(np.ma.filled(np.ma.asarray(drawn, dtype=float), np.nan).reshape(-1, 2))
    classes = Counter(type(a).__name__ for a in artists)
    names = "" if len(classes) == 1 and kind == "lines" else (
        " (" + ", ".join(f"{c} {k}" for c, k in classes.items()) + ")"
    )  # fmt: skip
    text = f"{kind} {len(artists)}{names} #{_items_digest(items, digits)}"
    if kind == "images":
        values = np.concatenate(
            [np.ma.filled(np.ma.asarray(a.get_array(), dtype=float), np.nan).ravel()
             for a in artists]
        )  # fmt: skip
        finite = values[np.isfinite(values)]
        if finite.size:
            text += f" | values {_number(finite.min(), digits)}..{_number(finite.max(), digits)}"
    elif points:
        text += _bounds(np.concatenate(points), digits)
    return text


def _axis_text(ax, which, digits):
    """``x "label" lo..hi`` (and the scale when not linear) of one axis."""
    label = ax.get_xlabel() if which == "x" else ax.get_ylabel()
    lo, hi = ax.get_xlim() if which == "x" else ax.get_ylim()
    scale = ax.get_xscale() if which == "x" else ax.get_yscale()
    text = f"{which} {_quote(label)} {_number(lo, digits)}..{_number(hi, digits)}"
    return text if scale == "linear" else f"{text} {scale}"


def _tick_line(ax, which, digits):
    """Ticks placed explicitly (a FixedLocator: ``set_xticks``), which are data; else None."""
    axis = ax.xaxis if which == "x" else ax.yaxis
    if not isinstance(axis.get_major_locator(), FixedLocator):
        return None  # ticks a locator chose for the axes' size: rendering
    locs = np.asarray(axis.get_majorticklocs(), dtype=float)
    if locs.size == 0:
        return None
    labels = [str(s) for s in axis.get_major_formatter().format_ticks(locs)]
    digest = _items_digest([*labels, locs], digits)
    ends = f" {_quote(labels[0])} .. {_quote(labels[-1])}"
    return f"{which} ticks {len(labels)} #{digest}{ends}"


def _axes_lines(ax, digits):
    """The lines of one axes, without the prefix: header, legend, explicit ticks, artists."""
    titles = [ax.get_title(loc) for loc in ("left", "center", "right")]
    title = " / ".join(_quote(t) for t in titles if t) or "(no title)"
    tag = f" [{ax.get_label()}]" if ax.get_label() else ""
    lines = [f"{title}{tag} | {_axis_text(ax, 'x', digits)} | {_axis_text(ax, 'y', digits)}"]
    legend = ax.get_legend()
    if legend is not None and legend.get_visible():
        lines.append("legend: " + ", ".join(_quote(t.get_text()) for t in legend.get_texts()))
    lines += [t for t in (_tick_line(ax, w, digits) for w in "xy") if t is not None]
    for kind in _KINDS:
        artists = [a for a in getattr(ax, kind) if a.get_visible()]
        if artists:
            lines.append(_kind_line(kind, artists, digits))
    return lines


def _figure_lines(fig, axes, name, digits, whole):
    """Header and per-axes lines of a figure (whole) or of some of its axes, each after name."""
    head = f"{name} | figure, {len(axes)} axes"
    if not whole:
        head = f"{name} | {len(axes)} axes of a figure with {len(fig.get_axes())}"
    else:
        suptitle = fig.get_suptitle()
        head += f", suptitle {_quote(suptitle)}" if suptitle else ""
        legends = [", ".join(_quote(t.get_text()) for t in leg.get_texts()) for leg in fig.legends]
        head += "".join(f" | legend: {entries}" for entries in legends)
        others = [t for t in fig.texts if t.get_visible() and t.get_text() != suptitle]
        if others:
            digest = _items_digest([item for t in others for item in _text_data(t)[0]], digits)
            head += f" | texts {len(others)} #{digest}"
    lines = [head]
    for i, ax in enumerate(axes, start=1):
        lines += [f"{name} | [{i}/{len(axes)}] {line}" for line in _axes_lines(ax, digits)]
    return lines


def _check_name(name):
    if not isinstance(name, str):
        raise TypeError(f"`name` must be a str, got {type(name).__name__}")
    if not name.strip() or "\n" in name or " | " in name:
        raise ValueError(f"`name` must be one non-empty line without ' | ', got {name!r}")


def fingerprint(drawn, *, name, digits=DIGITS):
    """Return a few lines of text that say what a figure draws, for nbval to compare.

    Parameters
    ----------
    drawn : matplotlib.figure.Figure, matplotlib.axes.Axes, sequence of Axes, or Animation
        A figure (all its visible axes: twins and colour bars included), some axes (e.g. the
        array that ``plt.subplots`` returns), or an animation (its first and last frames,
        drawn for the purpose; the animation is then reset to its first draw).
    name : str
        The figure's name, e.g. ``"Fig 6"``; it starts every line. One line, not empty,
        without ``" | "``.
    digits : int
        Significant digits kept of every drawn number (data, limits, positions), 1 to 17.

    Returns
    -------
    str
        A header line (``NAME | figure, N axes``, the suptitle, figure legends; for some axes
        ``NAME | N axes of a figure with M``; for an animation its frames), then per axes
        ``NAME | [i/N] ...`` lines: its titles, axis labels and limits (and scale when not
        linear); its legend's entries in order; ticks placed explicitly (count, a hash of places
        and labels, the first and last label); and per kind of visible artist (lines, patches,
        collections, images, texts) the count, the classes, a SHA-256 prefix of their data in
        drawing order and the bounds of the points drawn (the values' range for images).

    Raises
    ------
    TypeError
        If `drawn` is none of the kinds above or `name` is not a str.
    ValueError
        If `name` is empty or spans lines, or `digits` is out of range.

    Notes
    -----
    Hashed per artist: its class, its label (when not matplotlib's automatic one) and its data,
    rounded by :func:`round_significant`: a line's points; a patch's outline vertices in its own
    coordinates (a circle's Bezier control points, a bar's corners); a collection's paths (a
    mesh's coordinates), offsets, mapped values, a scatter's sizes and a contour set's levels; a
    text's string, position and, for an annotation, the point it marks; an image's values and
    extent. Left out, because they are rendering and not data: colours, line widths and styles,
    markers, fonts, tick positions chosen by a locator, axes positions, figure size and dpi.
    The result is the same before and after drawing, at any size, and, where the data are the
    same bits, on every CPU (the package's contract for simulated results); rounding keeps a
    last-bit change in a computed statistic from flipping a hash.

    Examples
    --------
    >>> fig = Figure()
    >>> ax = fig.add_subplot(title="demo", xlabel="t (s)")
    >>> drawn = ax.plot([0, 1, 2], [0.0, 1.0, 4.0], label="x squared")
    >>> print(fingerprint(fig, name="Fig 0"))
    Fig 0 | figure, 1 axes
    Fig 0 | [1/1] "demo" | x "t (s)" -0.1..2.1 | y "" -0.2..4.2
    Fig 0 | [1/1] lines 1 #7207a052e5a9 | x 0..2 | y 0..4
    """
    _check_name(name)
    _check_digits(digits)
    if isinstance(drawn, Animation):
        return _animation_fingerprint(drawn, name, int(digits))
    if isinstance(drawn, Figure):
        axes = [ax for ax in drawn.get_axes() if ax.get_visible()]
        return "\n".join(_figure_lines(drawn, axes, name, int(digits), whole=True))
    if isinstance(drawn, Axes):
        drawn = [drawn]
    axes = list(np.ravel(np.asarray(drawn, dtype=object))) if _is_sequence(drawn) else None
    if not axes or not all(isinstance(ax, Axes) for ax in axes):
        raise TypeError(
            "`drawn` must be a matplotlib Figure, Axes, a sequence of Axes or an Animation, "
            f"got {type(drawn).__name__}"
        )
    return "\n".join(_figure_lines(axes[0].figure, axes, name, int(digits), whole=False))


def _is_sequence(obj):
    return isinstance(obj, list | tuple | np.ndarray)


def _animation_fingerprint(animation, name, digits):
    """Header, then the figure's lines at the first and at the last frame."""
    frames = list(animation.new_frame_seq())
    if not frames:
        raise ValueError("`drawn` is an animation without frames")
    fig = animation._fig  # matplotlib keeps the figure of an animation under this name only
    axes = [ax for ax in fig.get_axes() if ax.get_visible()]
    picks = [0] if len(frames) == 1 else [0, len(frames) - 1]
    lines = [f"{name} | animation, {len(frames)} frames, {len(axes)} axes; "
             f"drawn: frame {' and '.join(str(i + 1) for i in picks)}"]  # fmt: skip
    # matplotlib's own steps when it plays or saves (private names, stable since 3.0): the
    # first draw, then a frame; the first draw again at the end clears the frames it cached.
    animation._init_draw()
    for i in picks:
        animation._draw_frame(frames[i])
        lines += _figure_lines(fig, axes, f"{name} @{i + 1}", digits, whole=True)[1:]
    animation._init_draw()
    return "\n".join(lines)


def _notebooks_folder():
    folder = Path(__file__).resolve().parents[2] / "notebooks"
    if not folder.is_dir():
        raise FileNotFoundError(f"no notebooks folder at {folder}: the book lives in a checkout")
    return folder


def fingerprinted_figures(notebooks=None):
    """List the figure fingerprints that notebooks print in cells nbval checks.

    Parameters
    ----------
    notebooks : sequence of str or os.PathLike, optional
        Notebook files; by default every ``notebooks/*.ipynb`` of the repository.

    Returns
    -------
    pandas.DataFrame
        One row per fingerprint found in the committed outputs of a ``# NBVAL_CHECK_OUTPUT``
        cell, in order: ``notebook`` (file name), ``figure`` (its name), ``axes`` (count).

    Raises
    ------
    FileNotFoundError
        If a notebook (or, by default, the notebooks folder) does not exist.
    """
    paths = sorted(_notebooks_folder().glob("*.ipynb")) if notebooks is None else notebooks
    rows = []
    for path in map(Path, paths):
        if not path.is_file():
            raise FileNotFoundError(f"`notebooks`: no notebook at {path}")
        for cell in json.loads(path.read_text())["cells"]:
            if cell["cell_type"] != "code" or _CHECKED not in "".join(cell["source"]):
                continue
            for out in cell.get("outputs", []):
                for line in "".join(out.get("text", "")).splitlines():
                    match = _HEADER.match(line)
                    if match:
                        rows.append({"notebook": path.name, "figure": match["name"],
                                     "axes": int(match["n"])})  # fmt: skip
    return pd.DataFrame(rows, columns=["notebook", "figure", "axes"])
