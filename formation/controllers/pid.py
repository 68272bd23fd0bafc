"""PID control tuned by Ziegler-Nichols on a linear loop model (Eqs 24-26 of [1]_).

The paper tunes its PID controllers with Ziegler-Nichols but gives neither the model nor the
gains. This module makes the tuning reproducible: a documented linear model of one control
loop (an integrating plant, a first-order actuator lag and one control period of delay,
approximated by a Pade rational function), its ultimate gain and period from
``control.margin``, and the Ziegler-Nichols table. A batched discrete PID step implements the
control law itself.

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
.. [2] J. G. Ziegler, N. B. Nichols, "Optimum settings for automatic controllers",
   Trans. ASME 64, 759-768, 1942.
.. [3] K. J. Astrom, T. Hagglund, *Advanced PID Control*, ISA, 2006, Sections 3.2 and 6.2
   (the Ziegler-Nichols frequency-response rules; derivative filtering; anti-windup).
"""

from dataclasses import dataclass

import numpy as np

__all__ = [
    "DESIGN_DIGITS",
    "LoopModel",
    "PIDGains",
    "closed_loop",
    "design_round",
    "pid_init",
    "pid_step",
    "ultimate_gain",
    "ziegler_nichols",
]

#: Ziegler-Nichols frequency-response table [2]_: (Kp/Ku, Ti/Tu, Td/Tu), None for no term.
_ZN_RULES = {
    "p": (0.5, None, None),
    "pi": (0.45, 1 / 1.2, None),
    "pid": (0.6, 0.5, 0.125),
}


def _positive(name, value, *, allow_zero=False):
    value = float(value)
    if not np.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        rule = "non-negative" if allow_zero else "positive"
        raise ValueError(f"`{name}` must be finite and {rule}, got {value!r}")
    return value


@dataclass(frozen=True)
class LoopModel:
    """Linear model of one control loop: integrator, actuator lag and delay.

    The plant from a command ``u`` to the controlled error channel is

    .. math:: P(s) = \\frac{K}{s\\,(\\tau s + 1)}\\, e^{-s T_d},

    with the delay replaced by its Pade approximation of order ``pade_order``.

    Parameters
    ----------
    gain : float
        Plant gain K (units of the error per unit of command per second), positive.
    lag_s : float
        Actuator time constant tau in s, non-negative (0 for an ideal actuator).
    delay_s : float
        Loop delay T_d in s, positive (one control period, in this package's use).
    pade_order : int
        Order of the Pade approximation of the delay, 1 to 10.

    Examples
    --------
    >>> model = LoopModel(gain=1.0, lag_s=0.2, delay_s=0.1)
    >>> model.plant().ninputs
    1
    """

    gain: float
    lag_s: float
    delay_s: float
    pade_order: int = 5

    def __post_init__(self):
        _positive("gain", self.gain)
        _positive("lag_s", self.lag_s, allow_zero=True)
        _positive("delay_s", self.delay_s)
        if not isinstance(self.pade_order, int) or not 1 <= self.pade_order <= 10:
            raise ValueError(f"`pade_order` must be an integer in 1..10, got {self.pade_order!r}")

    def plant(self):
        """Return the plant transfer function, delay as a Pade approximation."""
        import control  # python-control takes seconds to import: only when a model is used

        num, den = control.pade(self.delay_s, self.pade_order)
        integrator_lag = control.tf([self.gain], [self.lag_s, 1.0, 0.0])
        return integrator_lag * control.tf(num, den)


@dataclass(frozen=True)
class PIDGains:
    """Parallel-form PID gains, ``u = kp e + ki integral(e) + kd de/dt``.

    Parameters
    ----------
    kp, ki, kd : float
        Proportional, integral (per s) and derivative (s) gains, non-negative.
    derivative_filter : float
        N of the derivative's first-order filter ``kd s / (1 + s kd / (kp N))``; the textbook
        range is 5 to 20 [3]_. ``inf`` means an unfiltered derivative.

    Examples
    --------
    >>> PIDGains(kp=1.0, ki=0.5, kd=0.1).kp
    1.0
    """

    kp: float
    ki: float = 0.0
    kd: float = 0.0
    derivative_filter: float = 10.0

    def __post_init__(self):
        for name in ("kp", "ki", "kd"):
            _positive(name, getattr(self, name), allow_zero=True)
        if not float(self.derivative_filter) > 0:
            raise ValueError(
                f"`derivative_filter` must be positive, got {self.derivative_filter!r}"
            )

    @property
    def derivative_time_constant(self) -> float:
        """Time constant of the derivative filter, ``kd / (kp N)`` in s (0 if unfiltered)."""
        if self.kd == 0 or self.kp == 0 or np.isinf(self.derivative_filter):
            return 0.0
        return self.kd / (self.kp * self.derivative_filter)

    def transfer_function(self):
        """Return the controller ``C(s) = kp + ki/s + kd s / (1 + Tf s)``."""
        import control

        tf_ = self.derivative_time_constant
        s = control.tf("s")
        c = control.tf([self.kp], [1.0]) + self.ki / s
        if self.kd:
            c = c + self.kd * s / (tf_ * s + 1.0)
        return control.minreal(c, verbose=False)


def ultimate_gain(model: LoopModel) -> tuple[float, float]:
    """Return the ultimate gain and period ``(Ku, Tu)`` of a loop model.

    Parameters
    ----------
    model : LoopModel
        The loop.

    Returns
    -------
    ku : float
        The proportional gain at which the closed loop oscillates: the gain margin of the plant.
    tu : float
        The period of that oscillation, ``2 pi / w_pc`` in s, with ``w_pc`` the phase-crossover
        frequency.

    Raises
    ------
    ValueError
        If the plant's phase never crosses -180 degrees (no finite ultimate gain).

    Notes
    -----
    Computed with ``control.margin``. For :math:`K e^{-sT}/(s(\\tau s+1))` the phase crossover
    solves :math:`\\arctan(\\tau\\omega) + \\omega T = \\pi/2`, and
    :math:`K_u = \\omega\\sqrt{1+\\tau^2\\omega^2}/K`.

    Both values are rounded to :data:`DESIGN_DIGITS` significant digits. ``control.margin``
    finds the crossover from polynomial roots (LAPACK), whose last bits depend on the CPU's
    BLAS kernels; the rounding makes the gains, and every simulation that uses them, the same
    on every machine (the reproducibility contract: :mod:`formation.numerics`). The rounded
    value is 1e-10 relative from the exact one at most, far below any effect on a run.

    Examples
    --------
    >>> ku, tu = ultimate_gain(LoopModel(gain=1.0, lag_s=0.0, delay_s=0.1, pade_order=8))
    >>> round(ku, 3), round(tu, 3)  # analytic: pi / (2 T) = 15.708, 4 T = 0.4
    (15.708, 0.4)
    """
    import control

    gm, _pm, wcg, _wcp = control.margin(model.plant())
    if not (np.isfinite(gm) and np.isfinite(wcg) and wcg > 0):
        raise ValueError(f"`model` has no finite ultimate gain (gain margin {gm!r})")
    return design_round(float(gm)), design_round(float(2.0 * np.pi / wcg))


#: Significant digits kept of a design value computed through LAPACK (see :func:`design_round`).
DESIGN_DIGITS = 10


def design_round(value: float) -> float:
    """Round a design value to :data:`DESIGN_DIGITS` significant digits.

    Parameters
    ----------
    value : float
        A finite value, e.g. an ultimate gain from ``control.margin``.

    Returns
    -------
    float
        The nearest float to ``value`` written with ``DESIGN_DIGITS`` significant digits.

    Notes
    -----
    Values that come out of LAPACK or BLAS may differ in their last bits from one CPU to
    another; rounded to 10 digits they agree unless the exact value lies within about 1e-16
    relative of a rounding midpoint (``tests/test_pid.py`` checks that the package's own
    designs are far from one).

    Examples
    --------
    >>> design_round(10.74812390128377)
    10.7481239
    """
    return float(f"{value:.{DESIGN_DIGITS}g}")


def ziegler_nichols(ku: float, tu: float, *, rule: str = "pid") -> PIDGains:
    """Return Ziegler-Nichols gains from the ultimate gain and period.

    Parameters
    ----------
    ku : float
        Ultimate gain, positive.
    tu : float
        Ultimate period in s, positive.
    rule : {"p", "pi", "pid"}
        Which row of the frequency-response table [2]_ to use.

    Returns
    -------
    PIDGains
        For "pid": ``kp = 0.6 Ku``, ``ki = kp / (Tu/2) = 1.2 Ku/Tu``,
        ``kd = kp Tu/8 = 0.075 Ku Tu``.

    Examples
    --------
    >>> g = ziegler_nichols(10.0, 2.0)
    >>> round(g.kp, 6), round(g.ki, 6), round(g.kd, 6)
    (6.0, 6.0, 1.5)
    """
    ku = _positive("ku", ku)
    tu = _positive("tu", tu)
    if rule not in _ZN_RULES:
        raise ValueError(f"`rule` must be one of {sorted(_ZN_RULES)}, got {rule!r}")
    kp_ratio, ti_ratio, td_ratio = _ZN_RULES[rule]
    kp = kp_ratio * ku
    ki = kp / (ti_ratio * tu) if ti_ratio else 0.0
    kd = kp * td_ratio * tu if td_ratio else 0.0
    return PIDGains(kp=kp, ki=ki, kd=kd)


def closed_loop(model: LoopModel, gains: PIDGains):
    """Return the unity-feedback closed loop ``C P / (1 + C P)`` of a model and PID gains.

    Examples
    --------
    >>> model = LoopModel(gain=1.0, lag_s=0.2, delay_s=0.1)
    >>> cl = closed_loop(model, ziegler_nichols(*ultimate_gain(model)))
    >>> bool(np.all(np.real(cl.poles()) < 0))
    True
    """
    import control

    return control.feedback(gains.transfer_function() * model.plant(), 1)


def pid_init(shape) -> dict[str, np.ndarray]:
    """Return a zero PID state for errors of the given shape.

    The state holds the integral of the error, the previous error and the filtered
    derivative, each an array of ``shape``; ``primed`` is False until the first step, so
    the first derivative is zero rather than a kick from an unknown previous error.

    Examples
    --------
    >>> sorted(pid_init((2,)))
    ['derivative', 'integral', 'previous', 'primed']
    """
    zeros = np.zeros(shape)
    return {
        "integral": zeros.copy(),
        "previous": zeros.copy(),
        "derivative": zeros.copy(),
        "primed": np.zeros(shape, dtype=bool),
    }


def pid_step(error, state, *, gains: PIDGains, dt: float, limit: float = np.inf):
    """Advance a batched discrete PID by one control period.

    Parameters
    ----------
    error : array_like
        The error ``e = reference - measurement``, any shape matching ``state``.
    state : dict
        From :func:`pid_init` or a previous call; not modified.
    gains : PIDGains
        The gains.
    dt : float
        Control period in s, positive.
    limit : float
        Symmetric output limit ``|u| <= limit``; the integrator does not integrate while the
        output is saturated in the direction of the error (conditional integration [3]_).

    Returns
    -------
    u : ndarray
        The command, clipped to ``[-limit, limit]`` (saturation is the actuator's, explicit).
    state : dict
        The new state.

    Notes
    -----
    Backward-Euler discretisation of ``kp e + ki int e + kd s/(1 + Tf s) e`` (Eqs 24-26 of
    [1]_ with the derivative filtered as in [3]_):
    ``D_k = (Tf D_{k-1} + kd (e_k - e_{k-1})) / (Tf + dt)``.

    Examples
    --------
    >>> g = PIDGains(kp=2.0, ki=1.0, kd=0.0)
    >>> u, s = pid_step([1.0], pid_init(1), gains=g, dt=0.1)
    >>> u.round(6), s["integral"].round(6)
    (array([2.1]), array([0.1]))
    """
    dt = _positive("dt", dt)
    error = np.asarray(error, dtype=float)
    if not np.all(np.isfinite(error)):
        raise ValueError(f"`error` must be finite, got {error[~np.isfinite(error)][:3]}")
    tf_ = gains.derivative_time_constant
    previous = np.where(state["primed"], state["previous"], error)
    derivative = (tf_ * state["derivative"] + gains.kd * (error - previous)) / (tf_ + dt)
    integral = state["integral"] + error * dt
    u_raw = gains.kp * error + gains.ki * integral + derivative
    u = np.clip(u_raw, -limit, limit)
    # Conditional integration: freeze the integral while saturated and pushing further.
    winding = (u_raw != u) & (np.sign(error) == np.sign(u_raw))
    integral = np.where(winding, state["integral"], integral)
    new_state = {
        "integral": integral,
        "previous": error,
        "derivative": derivative,
        "primed": np.ones_like(state["primed"], dtype=bool),
    }
    return u, new_state
