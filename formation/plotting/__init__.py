"""Plots of the package's objects; the only part of the package that imports matplotlib.

One module per concept (``kinematics``, ``fuzzy``, ``world``, ...), re-exported here. Every plot
function takes ``ax=None`` (a new figure when omitted) and returns what it drew.
"""

from formation.plotting.world import (
    draw_grid,
    draw_robots,
    draw_sensor_rays,
    draw_trajectories,
    draw_world,
)

__all__ = ["draw_grid", "draw_robots", "draw_sensor_rays", "draw_trajectories", "draw_world"]
