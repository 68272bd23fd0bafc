"""Plots of the PID design: a loop model's Bode diagram and the closed-loop step responses.

Every function takes ``ax=None`` (or ``axes=None``) and returns what it drew.
"""

import math

import matplotlib.pyplot as plt
import numpy as np

from formation.controllers.pid import closed_loop, ultimate_gain

__all__ = ["plot_loop_bode", "plot_step_responses"]


def plot_loop_bode(model, axes=None, *, omega=None, label=None):
    """Draw the Bode diagram of a loop model's plant, with its ultimate gain marked.

    Parameters
    ----------
    model : formation.controllers.LoopModel
        The loop (integrator, actuator lag, Pade delay).
    axes : pair of matplotlib.axes.Axes, optional
        Magnitude and phase axes; new stacked axes when omitted.
    omega : (M,) array_like, optional
        Frequencies, rad/s; 200 points from 0.1 to 100 rad/s by default.
    label : str, optional
        Legend label of the curves.

    Returns
    -------
    list of matplotlib.lines.Line2D
        The magnitude and phase curves.

    Notes
    -----
    The phase crossover :math:`\\omega_{pc}` (phase -180 degrees) is marked on both axes:
    there :math:`|P(j\\omega_{pc})| = 1 / K_u`, the gain margin is :math:`K_u` and the
    ultimate period is :math:`T_u = 2\\pi / \\omega_{pc}` (:func:`ultimate_gain`).

    Examples
    --------
    >>> from formation.controllers import LoopModel
    >>> lines = plot_loop_bode(LoopModel(gain=1.0, lag_s=0.2, delay_s=0.1))
    >>> [line.get_ydata().shape for line in lines]
    [(200,), (200,)]
    """
    import control

    omega = np.logspace(-1, 2, 200) if omega is None else np.asarray(omega, dtype=float)
    if omega.ndim != 1 or omega.size < 2 or not np.all(omega > 0):
        raise ValueError(f"`omega` must be a 1-D array of positive frequencies, got {omega!r}")
    if axes is None:
        _, axes = plt.subplots(2, 1, figsize=(6, 4.5), sharex=True)
    ax_mag, ax_phase = axes
    response = control.frequency_response(model.plant(), np.sort(omega))
    w = np.asarray(response.omega)
    mag = np.squeeze(response.magnitude)
    phase = np.degrees(np.unwrap(np.squeeze(response.phase)))
    (mag_line,) = ax_mag.loglog(w, mag, label=label)
    (phase_line,) = ax_phase.semilogx(w, phase, label=label, color=mag_line.get_color())
    ku, tu = ultimate_gain(model)
    w_pc = 2.0 * math.pi / tu
    colour = mag_line.get_color()
    ax_mag.plot([w_pc], [1.0 / ku], "o", color=colour, mec="k")
    ax_mag.axhline(1.0, color="0.6", lw=0.8, ls=":")
    ax_phase.plot([w_pc], [-180.0], "o", color=colour, mec="k")
    ax_phase.axhline(-180.0, color="0.6", lw=0.8, ls=":")
    ax_mag.set_ylabel("|P(jw)|")
    ax_phase.set_ylabel("phase (deg)")
    ax_phase.set_xlabel("w (rad/s)")
    return [mag_line, phase_line]


def plot_step_responses(design, ax=None, *, t_final=6.0, n_points=601):
    """Draw the closed-loop unit step response of every loop of a PID design.

    Parameters
    ----------
    design : formation.controllers.PIDDesign
        Loop models and their Ziegler-Nichols gains.
    ax : matplotlib.axes.Axes, optional
        Where to draw.
    t_final : float
        Length of the responses, s, positive.
    n_points : int
        Number of time points, at least 2.

    Returns
    -------
    list of matplotlib.lines.Line2D
        One line per loop, labelled by the loop's name.

    Notes
    -----
    Each loop is closed with unity feedback around its own model, :math:`CP/(1 + CP)`
    (:func:`formation.controllers.closed_loop`), and driven by a unit step of its reference
    with python-control's ``step_response``. Loops with the same model and gains draw the
    same curve.

    Examples
    --------
    >>> from formation.controllers import ziegler_nichols_design
    >>> from formation.sim import SimConfig
    >>> lines = plot_step_responses(ziegler_nichols_design(SimConfig(), b=10.0))
    >>> [line.get_label() for line in lines]
    ['heading', 'x', 'y', 'theta']
    """
    import control

    t_final = float(t_final)
    if not (math.isfinite(t_final) and t_final > 0):
        raise ValueError(f"`t_final` must be finite and positive, got {t_final!r}")
    if int(n_points) < 2:
        raise ValueError(f"`n_points` must be at least 2, got {n_points!r}")
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3.2))
    t = np.linspace(0.0, t_final, int(n_points))
    styles = ("-", "--", "-.", ":")
    lines = []
    for i, (name, model) in enumerate(design.models.items()):
        response = control.step_response(closed_loop(model, design.gains[name]), T=t)
        (line,) = ax.plot(response.time, np.squeeze(response.outputs), ls=styles[i % 4],
                          label=name)  # fmt: skip
        lines.append(line)
    ax.axhline(1.0, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("output / reference")
    return lines
