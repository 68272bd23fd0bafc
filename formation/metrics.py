"""Metrics on finished runs that the simulator's summary does not give.

The summary of every run (:meth:`formation.sim.SimResult.summary`) already measures success,
time, collisions, clearance, formation error, path length and turn-rate smoothness. This module
adds comparisons *between* runs.

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
"""

import numpy as np
from scipy.spatial.distance import directed_hausdorff

__all__ = ["path_gap"]


def _path(name, value):
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] < 2:
        raise ValueError(f"`{name}` must have shape (n, 2) or (n, 3) with n >= 1, got {arr.shape}")
    if not np.all(np.isfinite(arr[:, :2])):
        raise ValueError(f"`{name}` must hold finite positions")
    return arr[:, :2]


def path_gap(a, b):
    """Return the Hausdorff distance between two sampled paths, px.

    Parameters
    ----------
    a, b : (n, 2) or (n, 3) array_like
        Positions (or poses, whose heading is ignored) along each path, px; the two may have
        different numbers of samples.

    Returns
    -------
    float
        The largest distance from a sample of either path to the nearest sample of the other.

    Raises
    ------
    ValueError
        If a path is not a non-empty (n, 2) or (n, 3) array of finite numbers.

    Notes
    -----
    :math:`H(A, B) = \\max\\{\\max_{a \\in A} \\min_{b \\in B} \\lVert a - b \\rVert,\\;
    \\max_{b \\in B} \\min_{a \\in A} \\lVert a - b \\rVert\\}`, over the samples
    (:func:`scipy.spatial.distance.directed_hausdorff`). It compares the *shapes* of two paths
    whatever their speeds: two robots on the same route at different speeds have a small gap,
    two routes around different sides of an obstacle a large one. Between samples of a robot
    moving at most 12 px/s every 0.1 s (at most 1.2 px apart), the sampled value is within
    1.2 px of the value for the continuous paths (0.6 px for each path's sampling).

    Examples
    --------
    >>> path_gap([[0, 0], [10, 0]], [[0, 3], [10, 4]])
    4.0
    """
    a, b = _path("a", a), _path("b", b)
    return float(max(directed_hausdorff(a, b)[0], directed_hausdorff(b, a)[0]))
