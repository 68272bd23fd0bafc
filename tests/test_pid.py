"""Tests of the Ziegler-Nichols tuning and the discrete PID (formation.controllers.pid)."""

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import optimize, signal

from formation.controllers.pid import (
    LoopModel,
    PIDGains,
    closed_loop,
    pid_init,
    pid_step,
    ultimate_gain,
    ziegler_nichols,
)


def _analytic_ultimate(gain, lag, delay):
    # Independent reference: solve the phase condition atan(lag w) + w delay = pi/2 by brentq,
    # then Ku = 1 / |P(j w)| = w sqrt(1 + lag^2 w^2) / gain and Tu = 2 pi / w.
    def phase_gap(w):
        return np.arctan(lag * w) + w * delay - np.pi / 2

    w = optimize.brentq(phase_gap, 1e-9, np.pi / (2 * delay) + 1e-9)
    return w * np.sqrt(1 + (lag * w) ** 2) / gain, 2 * np.pi / w


@pytest.mark.parametrize(
    ("gain", "lag", "delay"),
    [(1.0, 0.0, 0.1), (1.0, 0.2, 0.1), (9.16, 0.5, 0.1), (0.3, 1.0, 0.05)],
    ids=["integrator-delay", "lag-0.2", "follower-like", "slow-lag"],
)
def test_ultimate_gain_matches_phase_condition(gain, lag, delay):
    ku, tu = ultimate_gain(LoopModel(gain=gain, lag_s=lag, delay_s=delay, pade_order=8))
    ku_ref, tu_ref = _analytic_ultimate(gain, lag, delay)
    # An order-8 Pade matches the delay's phase to well below 1e-6 rad at these frequencies.
    assert_allclose([ku, tu], [ku_ref, tu_ref], rtol=1e-6)


def test_ultimate_gain_is_the_stability_boundary():
    # Independent of control.margin: the closed-loop poles of a P controller cross into the
    # right half-plane exactly at Ku.
    model = LoopModel(gain=2.0, lag_s=0.3, delay_s=0.1)
    ku, _ = ultimate_gain(model)
    for factor, stable in [(0.99, True), (1.01, False)]:
        poles = control.feedback(factor * ku * model.plant(), 1).poles()
        assert np.all(poles.real < 0) == stable, f"P gain {factor} Ku"


def test_ziegler_nichols_table():
    # Ziegler and Nichols (1942): P 0.5 Ku; PI 0.45 Ku, Ti = Tu/1.2; PID 0.6 Ku, Tu/2, Tu/8.
    ku, tu = 8.0, 1.6
    p, pi, pid = (ziegler_nichols(ku, tu, rule=r) for r in ("p", "pi", "pid"))
    assert (p.kp, p.ki, p.kd) == (4.0, 0.0, 0.0)
    assert_allclose([pi.kp, pi.ki, pi.kd], [3.6, 3.6 / (1.6 / 1.2), 0.0])
    assert_allclose([pid.kp, pid.ki, pid.kd], [4.8, 4.8 / 0.8, 4.8 * 0.2])


def test_ziegler_nichols_closed_loop_is_stable_with_overshoot():
    # The classic ZN PID gives a stable loop with the well-known large overshoot (~20-60%).
    model = LoopModel(gain=1.0, lag_s=0.2, delay_s=0.1)
    cl = closed_loop(model, ziegler_nichols(*ultimate_gain(model)))
    assert np.all(cl.poles().real < 0)
    response = control.step_response(cl, T=np.linspace(0, 10, 2001))
    y = np.squeeze(response.outputs)
    assert_allclose(y[-1], 1.0, atol=1e-3)
    assert 0.1 < y.max() - 1.0 < 0.8


def test_pid_step_equals_backward_euler_discretisation(rng):
    # Reference: scipy's backward-difference discretisation of C(s) = kp + ki/s + kd s/(Tf s+1).
    gains = PIDGains(kp=1.5, ki=0.7, kd=0.3, derivative_filter=8.0)
    dt, tf_ = 0.1, gains.derivative_time_constant
    num = np.polyadd(np.polymul([gains.kp, gains.ki], [tf_, 1.0]), [gains.kd, 0.0, 0.0])
    den = np.polymul([1.0, 0.0], [tf_, 1.0])
    numd, dend, _ = signal.cont2discrete((num, den), dt, method="backward_diff")
    error = np.concatenate([[0.0], rng.normal(size=200)])
    _, ref = signal.dlsim((np.squeeze(numd), dend, dt), error)
    state, out = pid_init(()), []
    for e in error:
        u, state = pid_step(e, state, gains=gains, dt=dt)
        out.append(float(u))
    assert_allclose(out, np.squeeze(ref), atol=1e-9)


def test_pid_step_batched_equals_loop(rng):
    gains = PIDGains(kp=1.0, ki=0.5, kd=0.2)
    errors = rng.normal(size=(30, 4, 3))
    state = pid_init((4, 3))
    singles = [pid_init(()) for _ in range(12)]
    for e in errors:
        u, state = pid_step(e, state, gains=gains, dt=0.1, limit=1.0)
        for k, idx in enumerate(np.ndindex(4, 3)):
            u1, singles[k] = pid_step(e[idx], singles[k], gains=gains, dt=0.1, limit=1.0)
            assert u1 == u[idx]


def test_pid_step_saturates_and_stops_winding_up():
    gains = PIDGains(kp=1.0, ki=1.0)
    state = pid_init(())
    for _ in range(100):
        u, state = pid_step(5.0, state, gains=gains, dt=0.1, limit=2.0)
    assert u == 2.0
    # Without the freeze the integral would be 50; it stops once the output saturates.
    assert state["integral"] < 0.1 + 1e-12
    # Recovery is immediate when the error reverses.
    u, state = pid_step(-1.0, state, gains=gains, dt=0.1, limit=2.0)
    assert u < 0


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: LoopModel(gain=-1.0, lag_s=0.1, delay_s=0.1), "`gain`"),
        (lambda: LoopModel(gain=1.0, lag_s=np.nan, delay_s=0.1), "`lag_s`"),
        (lambda: LoopModel(gain=1.0, lag_s=0.1, delay_s=0.0), "`delay_s`"),
        (lambda: LoopModel(gain=1.0, lag_s=0.1, delay_s=0.1, pade_order=0), "`pade_order`"),
        (lambda: PIDGains(kp=-1.0), "`kp`"),
        (lambda: ziegler_nichols(1.0, 1.0, rule="pd"), "`rule`"),
        (lambda: ziegler_nichols(0.0, 1.0), "`ku`"),
        (lambda: pid_step(np.nan, pid_init(()), gains=PIDGains(kp=1.0), dt=0.1), "`error`"),
        (lambda: pid_step(1.0, pid_init(()), gains=PIDGains(kp=1.0), dt=0.0), "`dt`"),
    ],
    ids=["gain", "lag", "delay", "pade", "kp", "rule", "ku", "error", "dt"],
)
def test_pid_rejects_bad_input(call, message):
    with pytest.raises(ValueError, match=message):
        call()


@pytest.mark.parametrize("loop", ["heading", "x", "y", "theta"])
def test_design_rounding_is_far_from_a_midpoint(loop):
    # The gains feed every PID run, so they must be the same on every CPU: ultimate_gain
    # rounds control.margin's LAPACK result to DESIGN_DIGITS digits. That is only safe if the
    # exact value is far from a rounding midpoint: 1e-12 relative is ~4,500 ulps, far beyond
    # the last-bit differences between BLAS kernels.
    from formation.controllers.design import ziegler_nichols_design
    from formation.controllers.pid import DESIGN_DIGITS, design_round
    from formation.sim import SimConfig

    model = ziegler_nichols_design(SimConfig(), b=10.0).models[loop]
    gm, _, wcg, _ = control.margin(model.plant())
    for name, exact in (("Ku", float(gm)), ("Tu", float(2 * np.pi / wcg))):
        step = 10.0 ** (np.floor(np.log10(abs(exact))) - DESIGN_DIGITS + 1)
        frac = (exact / step) % 1.0
        assert abs(frac - 0.5) > 1e-12 * abs(exact) / step, f"{loop} {name} {exact!r}"
        for nudge in (1 - 1e-13, 1 + 1e-13):
            assert design_round(exact * nudge) == design_round(exact), f"{loop} {name}"


def test_design_round_keeps_ten_digits():
    from formation.controllers.pid import design_round

    assert design_round(10.74812390128377) == 10.7481239
    assert design_round(-0.000123456789012) == -0.0001234567890
    assert design_round(6.449011205766532) == 6.449011206
