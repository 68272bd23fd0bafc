"""Plots of fuzzy sets, rule firing and control surfaces (Figs 3-4 of [1]_).

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
"""

import textwrap

import numpy as np
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch, Rectangle

from formation.fuzzy.systems import IT2System, T1System
from formation.plotting.style import axes_or_new

__all__ = [
    "block_diagram_stages",
    "plot_block_diagram",
    "plot_control_surface",
    "plot_firing_boxes",
    "plot_fuzzy_variable",
]

#: Line colours of the paper's Fig. 3(b): upper MFs red, lower MFs blue.
UPPER_COLOUR, LOWER_COLOUR = "tab:red", "tab:blue"


def plot_fuzzy_variable(variable, *, ax=None, n=601):
    """Draw the terms of a variable: type-1 MFs as lines, IT2 sets with their FOU shaded.

    Parameters
    ----------
    variable : InputVariable or OutputVariable
        The variable; its domain is the x-axis.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure when omitted.
    n : int, default 601
        Points on the domain.

    Returns
    -------
    list of matplotlib artists
        The lines, shaded areas and labels drawn.

    Notes
    -----
    Interval type-2 sets are drawn as in Fig. 3(b) of [1]_: the footprint of uncertainty
    shaded, the upper MF in red and the lower MF in blue.

    Examples
    --------
    >>> from formation.fuzzy import paper_flc
    >>> artists = plot_fuzzy_variable(paper_flc("it2").inputs[0])
    >>> len(artists)
    8
    """
    ax = axes_or_new(ax, None)
    x = np.linspace(*variable.domain, n)
    drawn = []
    for term, fuzzy_set in variable.terms.items():
        lower, upper = fuzzy_set.lower(x), fuzzy_set.upper(x)
        if fuzzy_set.is_type2:
            drawn.append(ax.fill_between(x, lower, upper, color="0.7", alpha=0.5, lw=0))
            drawn += ax.plot(x, upper, color=UPPER_COLOUR, lw=1.5)
            drawn += ax.plot(x, lower, color=LOWER_COLOUR, lw=1.5)
        else:
            drawn += ax.plot(x, upper, color="k", lw=1.5)
        peak = x[np.argmax(upper)]
        drawn.append(ax.annotate(term, (peak, 1.02), ha="center", va="bottom"))
    ax.set_xlim(*variable.domain)
    ax.set_ylim(0.0, 1.12)
    unit = f" ({variable.unit})" if variable.unit else ""
    ax.set_xlabel(f"{variable.name}{unit}")
    ax.set_ylabel("membership grade")
    return drawn


def plot_firing_boxes(y_left, y_right, f_lower, f_upper, *, interval=None, labels=None, ax=None):
    """Draw each rule as the box ``[y_left, y_right] x [f_lower, f_upper]`` it contributes.

    Parameters
    ----------
    y_left, y_right : (M,) array_like
        Each rule's consequent centroid interval.
    f_lower, f_upper : (M,) array_like
        Each rule's firing interval.
    interval : (float, float), optional
        A type-reduced interval ``[yl, yr]`` to mark with vertical lines.
    labels : sequence of str, optional
        A label per rule, written beside its box.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure when omitted.

    Returns
    -------
    list of matplotlib artists

    Examples
    --------
    >>> artists = plot_firing_boxes([0.0, 1.0], [0.2, 1.3], [0.1, 0.3], [0.4, 0.6])
    >>> len(artists)
    2
    """
    ax = axes_or_new(ax, None)
    drawn = []
    y_left, y_right = np.asarray(y_left, float), np.asarray(y_right, float)
    f_lower, f_upper = np.asarray(f_lower, float), np.asarray(f_upper, float)
    width = max(float(np.ptp(np.concatenate([y_left, y_right]))), 1e-9)
    for i in range(len(y_left)):
        w = max(y_right[i] - y_left[i], 0.004 * width)  # keep zero-width intervals visible
        box = Rectangle((y_left[i], f_lower[i]), w, f_upper[i] - f_lower[i], alpha=0.35)
        drawn.append(ax.add_patch(box))
        if labels is not None:
            drawn.append(ax.annotate(labels[i], (y_left[i] + w, f_upper[i]), fontsize=10))
    if interval is not None:
        for end, name in zip(interval, ("$y_l$", "$y_r$"), strict=True):
            drawn.append(ax.axvline(end, color="k", ls="--", lw=1))
            drawn.append(ax.annotate(name, (end, 1.0), xycoords=("data", "axes fraction")))
    low = min([float(y_left.min()), *(interval or ())])
    high = max([float(y_right.max()), *(interval or ())])
    ax.set_xlim(low - 0.05 * width, high + 0.05 * width)
    ax.set_ylim(0.0, 1.1 * max(float(f_upper.max()), 1e-12))
    ax.set_xlabel("consequent centroid")
    ax.set_ylabel("firing strength")
    return drawn


def plot_control_surface(u, v, z, *, ax=None, levels=21, cmap="viridis", vmin=None, vmax=None):
    """Draw a control surface ``z(u, v)`` as filled contours.

    Parameters
    ----------
    u, v : (n,) array_like
        The two swept inputs (see :func:`formation.fuzzy.control_surface`).
    z : (n, n) array_like
        The output, ``z[i, j]`` at ``(u[j], v[i])``.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure when omitted.
    levels : int or array_like, default 21
        Contour levels.
    cmap : str, default "viridis"
        Colour map.
    vmin, vmax : float, optional
        Colour limits, to share a scale between panels.

    Returns
    -------
    matplotlib.contour.QuadContourSet
        The contours, for a colour bar.

    Examples
    --------
    >>> u = v = np.linspace(0.0, 1.0, 5)
    >>> cs = plot_control_surface(u, v, np.add.outer(v, u))
    >>> type(cs).__name__
    'QuadContourSet'
    """
    ax = axes_or_new(ax, None)
    return ax.contourf(u, v, z, levels=levels, cmap=cmap, vmin=vmin, vmax=vmax)


def block_diagram_stages(system):
    """Return the processing stages of a fuzzy controller in the robot's loop (Fig. 2 of [1]_).

    Parameters
    ----------
    system : IT2System or T1System
        The controller; the stages' texts are read from it (inputs, sets, rules, t-norm,
        type reducer).

    Returns
    -------
    list of (str, str)
        ``(title, detail)`` per stage, in signal order, from the range sensors to the robot.
        An interval type-2 system has a type reducer between inference and defuzzifier; a
        type-1 system has none (Section 3 of [1]_: "the major difference within the blocks is
        that IT2FLC has a type reducer").

    Examples
    --------
    >>> from formation.fuzzy import paper_flc
    >>> [title for title, _ in block_diagram_stages(paper_flc("it2"))]
    ['Range sensors', 'Fuzzifier', 'Inference', 'Type reducer', 'Defuzzifier', 'Robot']
    >>> len(block_diagram_stages(paper_flc("t1-8")))
    5
    """
    if not isinstance(system, IT2System | T1System):
        raise ValueError(
            f"`system` must be an IT2System or a T1System, got {type(system).__name__}"
        )
    type2 = isinstance(system, IT2System)
    names = ", ".join(v.name for v in system.inputs)
    kinds = sorted({s.kind.replace("-uncertain-", " uncertain ") for v in system.inputs
                    for s in v.terms.values()})  # fmt: skip
    terms = "/".join(str(len(v.terms)) for v in system.inputs)
    outputs = ", ".join(f"{v.name} ({v.unit})" if v.unit else v.name for v in system.outputs)
    stages = [
        ("Range sensors", f"crisp {names}"),
        ("Fuzzifier", f"singleton, {terms} sets\n{', '.join(kinds)}"),
        ("Inference", f"{system.n_rules} rules, {system.t_norm} t-norm\n"
         + ("firing intervals (Eq 19)" if type2 else "firing strengths")),
    ]  # fmt: skip
    if type2:
        stages.append(("Type reducer", "centre of sets, KM\n$[y_l, y_r]$ (Eqs 20-22)"))
        stages.append(("Defuzzifier", f"$(y_l + y_r)/2$ (Eq 23)\n{outputs}"))
    else:
        how = {"cos": "centre of sets", "centroid": "centroid"}[system.defuzzifier]
        stages.append(("Defuzzifier", f"{how}\n{outputs}"))
    stages.append(("Robot", "output scaling,\nunicycle (Eq 1)"))
    return stages


def plot_block_diagram(system, *, ax=None, per_row=3):
    """Draw a fuzzy controller's blocks in the robot's loop, like Fig. 2 of [1]_.

    Parameters
    ----------
    system : IT2System or T1System
        The controller whose stages (:func:`block_diagram_stages`) are drawn.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure (6.5 inches wide) when omitted.
    per_row : int, optional
        Boxes per row (>= 1); the stages read like text, left to right and then down a row,
        so that the diagram fits a page's width with its labels at 9-10 pt.

    Returns
    -------
    dict of str to matplotlib.patches.FancyBboxPatch
        The box drawn for each stage, by title, in signal order.

    Examples
    --------
    >>> from formation.fuzzy import paper_flc
    >>> sorted(plot_block_diagram(paper_flc("t1-27")))[:2]
    ['Defuzzifier', 'Fuzzifier']
    """
    per_row = int(per_row)
    if per_row < 1:
        raise ValueError(f"`per_row` must be at least 1, got {per_row!r}")
    stages = block_diagram_stages(system)
    n_rows = -(-len(stages) // per_row)
    ax = axes_or_new(ax, (6.5, 1.45 * n_rows + 0.5))
    width, height, gap, row_gap = 2.0, 1.0, 0.45, 0.6
    arrow = {"arrowstyle": "-|>", "mutation_scale": 12}
    boxes = {}
    for k, (title, detail) in enumerate(stages):
        row, col = divmod(k, per_row)
        x0, y0 = col * (width + gap), -row * (height + row_gap)
        box = FancyBboxPatch((x0, y0), width, height, boxstyle="round,pad=0.02",
                             facecolor="0.93" if title != "Type reducer" else "#fde0c5",
                             edgecolor="k", lw=1.2)  # fmt: skip
        boxes[title] = ax.add_patch(box)
        ax.text(x0 + width / 2, y0 + height * 0.78, title, ha="center", va="center",
                fontsize=10, weight="bold")  # fmt: skip
        ax.text(x0 + width / 2, y0 + height * 0.36, _wrapped(detail), ha="center",
                va="center", fontsize=9, linespacing=1.15)  # fmt: skip
        if k and col:  # along a row
            ax.add_patch(FancyArrowPatch((x0 - gap, y0 + height / 2), (x0, y0 + height / 2),
                                         **arrow))  # fmt: skip
        elif k:  # from the end of the row above to the start of this one
            above = y0 + height + row_gap / 2
            end = (per_row - 1) * (width + gap) + width / 2
            ax.plot([end, end, x0 + width / 2], [above + row_gap / 2, above, above], color="k",
                    lw=1.0)  # fmt: skip
            ax.add_patch(FancyArrowPatch((x0 + width / 2, above), (x0 + width / 2, y0 + height),
                                         **arrow))  # fmt: skip
    right = min(len(stages), per_row) * (width + gap) - gap
    # The loop closes through the world: the robot's motion changes what the sensors read.
    last = boxes[stages[-1][0]]
    low = -(n_rows - 1) * (height + row_gap) - 0.35
    left = -0.25
    xs = [last.get_x() + width / 2, last.get_x() + width / 2, left, left, 0.0]
    ys = [last.get_y(), low, low, height / 2, height / 2]
    ax.plot(xs[:-1], ys[:-1], color="0.4", lw=1.2)
    ax.add_patch(FancyArrowPatch((left, height / 2), (0.0, height / 2), color="0.4", **arrow))
    ax.text(right / 2, low - 0.2, "world: obstacles, target and the other robots", ha="center",
            va="center", fontsize=9, color="0.3")  # fmt: skip
    ax.set_xlim(left - 0.1, right + 0.1)
    ax.set_ylim(low - 0.4, height + 0.1)
    ax.set_aspect("equal")
    ax.set_axis_off()
    return boxes


def _wrapped(detail, width=24):
    """A stage's detail with each plain-text line longer than ``width`` characters broken:
    after its commas when it has some, else between words."""
    lines = []
    for line in detail.split("\n"):
        if "$" in line or len(line) <= width:
            lines.append(line)
        elif ", " in line:
            lines += line.replace(", ", ",\n").split("\n")
        else:
            lines += textwrap.wrap(line, width - 4)
    return "\n".join(lines)
