"""What the plot modules share: a new axes when none is given, the robots' colours, and the
size of a figure's text as the book shows it."""

import matplotlib.pyplot as plt
from matplotlib.text import Text

__all__ = [
    "BOOK_COLUMN_PX",
    "MIN_TEXT_PT",
    "ROBOT_COLOURS",
    "axes_or_new",
    "legend_below",
    "rendered_text_pt",
]

#: Colour of robot ``i`` in every drawing of a run (the leader first); cycles after nine.
ROBOT_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
                 "tab:pink", "tab:olive", "tab:cyan")  # fmt: skip

#: Width of a cell's output in the book's HTML pages, CSS px (measured in Chromium at a window
#: 1280 px wide: sphinx-book-theme's article column, less the output area's padding). A wider
#: image is scaled down to it; a narrower one is shown at its own width.
BOOK_COLUMN_PX = 676.0

#: The smallest text a figure of the book may show, in pt as rendered in the page.
MIN_TEXT_PT = 9.0

#: CSS pt per CSS px (96 px and 72 pt to the inch).
_PT_PER_CSS_PX = 72.0 / 96.0


def axes_or_new(ax, figsize=(5, 4.5)):
    """Return ``ax``, or the axes of a new figure of ``figsize`` inches when ``ax`` is None.

    Parameters
    ----------
    ax : matplotlib.axes.Axes or None
        Axes to draw on.
    figsize : tuple of float or None, optional
        Size of the new figure; None takes matplotlib's default.

    Returns
    -------
    matplotlib.axes.Axes
    """
    if ax is None:
        _, ax = plt.subplots(figsize=figsize)
    return ax


def rendered_text_pt(fig, *, column_px=BOOK_COLUMN_PX, dpi=None, pad_inches=None):
    """Return the size of every visible text of a figure as a page shows it, in pt.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure, as a notebook would display it (saved with ``bbox_inches="tight"``, as
        Jupyter's inline backend does).
    column_px : float, optional
        Width the page gives the image, CSS px (> 0); :data:`BOOK_COLUMN_PX` by default.
    dpi : float or None, optional
        Resolution the image is saved at, dots per inch; None takes the figure's.
    pad_inches : float or None, optional
        Padding around the tight bounding box, inches; None takes ``savefig.pad_inches``.

    Returns
    -------
    list of tuple of (float, str)
        ``(size_pt, text)`` per visible, non-empty text (titles, labels, tick labels, legend
        entries, annotations), smallest first.

    Raises
    ------
    ValueError
        If `column_px` or `dpi` is not positive.

    Notes
    -----
    A text of ``s`` pt covers ``s * dpi / 72`` pixels of the saved PNG. The image is
    ``W = (w_tight + 2 * pad) * dpi`` pixels wide and the page shows it at
    ``min(W, column_px)`` CSS px, so one of its pixels is ``min(1, column_px / W)`` CSS px
    and the text is rendered at ``s * dpi / 72 * min(1, column_px / W) * 0.75`` pt (a CSS px
    is 0.75 pt). When the image is scaled down, the dpi cancels:
    ``s * column_px * 0.75 / (72 * (w_tight + 2 * pad))``; at 676 px a 10 pt label stays at
    10 pt in a figure 7.04 inches wide, and at 4.7 pt in one 15 inches wide.

    Examples
    --------
    >>> fig, ax = plt.subplots(figsize=(6.0, 3.0))
    >>> _ = ax.set_xlabel("x (px)", fontsize=10)
    >>> round(max(s for s, t in rendered_text_pt(fig) if t == "x (px)"), 1) > 9.0
    True
    >>> plt.close(fig)
    """
    if not column_px > 0:
        raise ValueError(f"`column_px` must be positive, got {column_px!r}")
    dpi = fig.dpi if dpi is None else dpi
    if not dpi > 0:
        raise ValueError(f"`dpi` must be positive, got {dpi!r}")
    pad = plt.rcParams["savefig.pad_inches"] if pad_inches is None else pad_inches
    fig.canvas.draw()  # lays out (constrained or tight) and places every text
    bbox = fig.get_tightbbox(fig.canvas.get_renderer())
    saved_px = (bbox.width + 2 * pad) * dpi
    scale = min(1.0, column_px / saved_px)
    px_per_pt = dpi / 72.0 * scale  # CSS px of the page per pt of the figure
    return sorted(
        (round(text.get_fontsize() * px_per_pt * _PT_PER_CSS_PX, 3), text.get_text())
        for text in fig.findobj(Text)
        if _shown(text)
    )


def _shown(text):
    """Whether a text artist is drawn: visible, non-empty, and every parent visible."""
    if not text.get_visible() or not text.get_text().strip():
        return False
    axes = text.axes
    return axes is None or axes.get_visible()


def legend_below(fig, axes, *, ncol=4, fontsize=10):
    """Replace the legends of some axes by one legend under the figure, each entry once.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure; with ``layout="constrained"`` the legend gets its own room below the axes.
    axes : sequence of matplotlib.axes.Axes
        Axes whose legend entries are gathered, in order; their own legends are removed.
    ncol : int, optional
        Columns of the legend (>= 1).
    fontsize : float, optional
        Size of the entries, pt.

    Returns
    -------
    matplotlib.legend.Legend or None
        The figure's legend; None when no axes has a labelled artist.

    Examples
    --------
    >>> fig, axes = plt.subplots(1, 2, layout="constrained")
    >>> _ = axes[0].plot([0, 1], label="leader"), axes[1].plot([1, 0], label="leader")
    >>> _ = axes[1].plot([0, 0], label="crash")
    >>> [t.get_text() for t in legend_below(fig, axes).get_texts()]
    ['leader', 'crash']
    >>> plt.close(fig)
    """
    entries = {}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            entries.setdefault(label, handle)
        if ax.get_legend() is not None:
            ax.get_legend().remove()
    if not entries:
        return None
    loc = "outside lower center" if fig.get_layout_engine() is not None else "lower center"
    return fig.legend(list(entries.values()), list(entries), loc=loc, ncol=ncol,
                      fontsize=fontsize, frameon=False)  # fmt: skip
