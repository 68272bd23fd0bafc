"""What the plot modules share: a new axes when none is given, and the robots' colours."""

import matplotlib.pyplot as plt

__all__ = ["ROBOT_COLOURS", "axes_or_new"]

#: Colour of robot ``i`` in every drawing of a run (the leader first); cycles after nine.
ROBOT_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
                 "tab:pink", "tab:olive", "tab:cyan")  # fmt: skip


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
