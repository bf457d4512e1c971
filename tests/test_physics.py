"""The model against theory: Ocvirk equilibrium, free vibration, RK4 order."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from rotor_sim.cases import resolve_run
from rotor_sim.params import BearingModel
from rotor_sim.simulation import RotorSimulation, run


def ocvirk_pi_film(load, K, omega):
    """Static equilibrium of the short pi-film bearing (Ocvirk), closed form.

    From Eqs. (6)-(7) with eps_dot = psi_dot = 0 and p0 = 0:
    W = K omega eps / (1-eps^2)^2 * sqrt(eps^2 + (pi/4)^2 (1 - eps^2)),
    tan(psi) = pi sqrt(1 - eps^2) / (4 eps)  (attitude from the load line).
    """

    def f(e):
        return (
            K * omega * e / (1 - e * e) ** 2 * math.sqrt(e * e + (math.pi / 4) ** 2 * (1 - e * e))
            - load
        )

    eps = brentq(f, 1e-12, 1 - 1e-12, xtol=1e-15, rtol=1e-15)
    psi = math.atan(math.pi * math.sqrt(1 - eps * eps) / (4 * eps))
    return eps, psi


def test_cavitated_journal_settles_at_ocvirk_equilibrium():
    # Case 1 geometry, no unbalance, no supply pressure; speed chosen so that the
    # equilibrium eccentricity is high (~0.8) where the pi-film equilibrium is stable.
    base = resolve_run(
        1, "cavitated", {"unbalance": 0.0, "supply_pressure": 0.0, "speed": 0.5}
    ).params
    K, W = base.bearing_coefficient, base.static_load
    eps, psi = ocvirk_pi_film(W, K, base.omega)
    assert 0.6 < eps < 0.95
    c = base.clearance
    xj, yj = eps * c * math.sin(psi), -eps * c * math.cos(psi)
    # start 5 % off the equilibrium, disc at its static deflection W/k below the journal
    p = base.with_overrides(
        {
            "initial.xj": 0.95 * xj,
            "initial.yj": 0.95 * yj,
            "initial.xc": 0.95 * xj,
            "initial.yc": 0.95 * yj - W / base.stiffness,
        }
    )
    s = run(p, BearingModel.CAVITATED, dt=1e-4, duration=20.0, stride=100)
    assert s.error is None
    xe, ye = s.column("xj")[-1], s.column("yj")[-1]
    eps_sim = math.hypot(xe, ye) / c
    psi_sim = math.atan2(xe, -ye)  # Eq. (9)
    assert eps_sim == pytest.approx(eps, abs=1e-6)
    assert psi_sim == pytest.approx(psi, abs=1e-6)
    # and the disc hangs W/k below the journal (Eq. 11 at rest).  The disc mode
    # is only lightly damped through the stiff film (residual ~1e-10 m after 20 s),
    # hence the looser bound.
    assert s.column("yc")[-1] - ye == pytest.approx(-W / p.stiffness, rel=1e-4)


def zero_crossing_frequency(t, x):
    """Mean frequency from linearly interpolated upward zero crossings, Hz."""
    idx = np.nonzero((x[:-1] < 0) & (x[1:] >= 0))[0]
    tc = t[idx] - x[idx] * (t[idx + 1] - t[idx]) / (x[idx + 1] - x[idx])
    return (len(tc) - 1) / (tc[-1] - tc[0])


def test_disc_on_nearly_rigid_bearings_vibrates_at_sqrt_k_over_m():
    # Simulation 2's disc: sqrt(k/m)/(2 pi) = sqrt(4e6/1.5)/(2 pi) = 259.9 Hz (paper Sec. 3.2).
    # A very viscous film at standstill pins the journal, so the disc is a free
    # undamped oscillator; the film compliance shifts f by ~1e-6 relative.
    p = resolve_run(
        2,
        "uncavitated",
        {
            "viscosity": 1e3,
            "speed": 0.0,
            "unbalance": 0.0,
            "gravity": 0.0,
            "initial.xc": 1e-5,
            "initial.yc": 0.0,
            "initial.xj": 1e-9,
            "initial.yj": 0.0,
        },
    ).params
    s = run(p, BearingModel.UNCAVITATED, dt=1e-5, duration=0.5, stride=1)
    assert s.error is None
    f = zero_crossing_frequency(s.t, s.column("xc"))
    assert f == pytest.approx(math.sqrt(4e6 / 1.5) / (2 * math.pi), rel=1e-4)
    assert f == pytest.approx(259.9, abs=0.05)


def test_rk4_is_fourth_order():
    # Smooth transient of Simulation 1 (uncavitated) over 0.05 s, compared at
    # common sample times with a dt/16 reference.  The global error of a
    # 4th-order method scales as dt^4: halving dt divides it by 2^4 = 16.
    # Single components can cross zero, so the measure is the RMS over time of
    # all four positions, each scaled by its own range.
    cfg = resolve_run(1, "uncavitated", {})
    T, dt = 0.05, 2e-4

    def traj(h, stride):
        return run(cfg.params, cfg.bearing, h, T, stride=stride).state[:, [0, 2, 4, 5]]

    ref = traj(dt / 16, 16)
    scale = np.ptp(ref, axis=0)

    def err(a):
        return np.sqrt(np.mean(((a - ref) / scale) ** 2))

    ratio = err(traj(dt, 1)) / err(traj(dt / 2, 2))
    assert 14.0 < ratio < 18.0, ratio


def test_case_table_matches_the_papers_own_statements():
    # Sec. 3.2: "the natural frequency of the system is 259.9 Hz" (Simulation 2).
    assert resolve_run(2, "uncavitated").params.natural_frequency == pytest.approx(259.9, abs=0.05)
    # Sec. 3.1: in Simulation 1 "the angular speed of the rotor coincides with the natural frequency".
    p1 = resolve_run(1, "uncavitated").params
    assert p1.natural_frequency == pytest.approx(p1.speed, rel=0.01)
    # Table 1: Simulations 3-5 run at 100 and 200 rad/s.
    assert resolve_run(3, "uncavitated").params.omega == pytest.approx(100.0, rel=1e-3)
    assert resolve_run(4, "uncavitated").params.omega == pytest.approx(200.0, rel=1e-3)


def test_speed_ramp_keeps_the_shaft_angle_continuous_and_lands_on_target():
    cfg = resolve_run(2, "uncavitated", {})
    sim = RotorSimulation(cfg.params, cfg.bearing, 1e-4)
    sim.advance(1000)
    sim.set_speed(110.0, ramp_rate=100.0)  # 10 Hz up at 100 Hz/s: 0.1 s
    s = sim.advance(2000)
    assert s.error is None
    w = s.omega / (2 * math.pi)
    assert w[0] == pytest.approx(100.0 + 100.0 * 1e-4, rel=1e-9)
    t_end = 0.1 + 0.1  # ramp starts at 0.1 s and lasts 0.1 s
    assert np.all(np.diff(w) >= -1e-9)
    assert w[s.t >= t_end + 1e-9] == pytest.approx(110.0, rel=1e-12)
    # angle = integral of speed: 100 Hz for 0.1 s, ramp 100->110 over 0.1 s (mean 105), 110 after
    t_last = s.t[-1]
    expect = 2 * math.pi * (100 * 0.1 + 105 * 0.1 + 110 * (t_last - 0.2))
    assert s.theta[-1] == pytest.approx(expect, rel=1e-12)
