"""Fluid-film forces against the paper's polar Eqs. (4)-(8), transcribed here independently."""

import math

import numpy as np
import pytest

from rotor_sim import model


def polar_forces(eps, eps_dot, psi_dot, omega, K, R, L, p0, cavitated):
    """Eqs. (4)-(7) exactly as printed (K = mu R L (L/C)^2)."""
    q = 1.0 - eps**2
    if not cavitated:
        fr = -K * math.pi * (1 + 2 * eps**2) * eps_dot / q**2.5  # (4)
        ft = K * (omega - 2 * psi_dot) * eps / (2 * q**1.5)  # (5)
    else:
        fr = -K * (
            (omega - 2 * psi_dot) * eps**2 / q**2
            + math.pi * (1 + 2 * eps**2) * eps_dot / (2 * q**2.5)
        )  # (6)
        ft = (
            K * ((omega - 2 * psi_dot) * math.pi * eps / (4 * q**1.5) + 2 * eps * eps_dot / q**2)
            + 2 * R * L * p0
        )  # (7)
    return fr, ft


C, R, L, MU, P0 = 3.16e-5, 0.016, 0.016, 0.034, 2e5
K = MU * R * L * (L / C) ** 2


def random_state(rng, eps_range, omega_range, cavitated):
    """A random journal state and the printed polar force there, Cartesian (Eqs. 8-9).

    Returns ``(eps, omega, (x, y), (vx, vy), (fx, fy))``.
    """
    eps = rng.uniform(*eps_range)
    psi = rng.uniform(-math.pi, math.pi)
    eps_dot = rng.normal(0, 50.0)
    psi_dot = rng.normal(0, 300.0)
    omega = rng.uniform(*omega_range)
    e = eps * C
    x, y = e * math.sin(psi), -e * math.cos(psi)  # Eq. (9)
    # velocity from eps_dot, psi_dot: d/dt (e sin psi, -e cos psi)
    vx = C * eps_dot * math.sin(psi) + e * psi_dot * math.cos(psi)
    vy = -C * eps_dot * math.cos(psi) + e * psi_dot * math.sin(psi)
    fr, ft = polar_forces(eps, eps_dot, psi_dot, omega, K, R, L, P0, cavitated)
    f = (math.sin(psi) * fr + math.cos(psi) * ft, -math.cos(psi) * fr + math.sin(psi) * ft)  # (8)
    return eps, omega, (x, y), (vx, vy), f


@pytest.mark.parametrize("cavitated", [False, True])
def test_cartesian_force_equals_polar_equations(cavitated):
    rng = np.random.default_rng(1)
    c, p0 = C, P0
    for _ in range(200):
        _, omega, (x, y), (vx, vy), (fx_ref, fy_ref) = random_state(
            rng, (0.01, 0.97), (0, 700.0), cavitated
        )
        fx, fy = model.fluid_force(
            x,
            y,
            vx,
            vy,
            omega,
            model.CAVITATED if cavitated else model.UNCAVITATED,
            K,
            c,
            2 * R * L * p0,
        )
        scale = math.hypot(fx_ref, fy_ref)
        assert math.hypot(fx - fx_ref, fy - fy_ref) <= 1e-12 * scale


def test_uncavitated_has_no_radial_force_without_squeeze():
    """Eq. (4): Fr is proportional to eps_dot, so without squeeze the force is purely
    tangential (attitude angle 90 deg between load line and line of centres)."""
    c, K, omega = 1e-4, 12.5, 314.0
    for eps in (0.05, 0.3, 0.6, 0.9):
        for psi in (0.0, 0.7, 2.0, -1.2):
            e = eps * c
            x, y = e * math.sin(psi), -e * math.cos(psi)
            for psi_dot in (0.0, 40.0, -90.0):
                vx, vy = (
                    e * psi_dot * math.cos(psi),
                    e * psi_dot * math.sin(psi),
                )  # pure whirl, eps_dot = 0
                fx, fy = model.fluid_force(x, y, vx, vy, omega, model.UNCAVITATED, K, c, 0.0)
                radial = (fx * x + fy * y) / e
                tangential = (-fx * y + fy * x) / e
                assert abs(radial) <= 1e-12 * abs(tangential) + 1e-300
                assert tangential == pytest.approx(
                    K * (omega - 2 * psi_dot) * eps / (2 * (1 - eps**2) ** 1.5), rel=1e-12
                )


def test_force_is_finite_at_the_bearing_centre():
    """Cartesian form: nothing divides by zero at eps = 0."""
    for m in (model.UNCAVITATED, model.CAVITATED):
        fx, fy = model.fluid_force(0.0, 0.0, 1e-4, -2e-4, 300.0, m, 10.0, 1e-4, 100.0)
        assert math.isfinite(fx) and math.isfinite(fy)


@pytest.mark.parametrize("cavitated", [False, True])
def test_integrator_journal_velocity_balances_the_polar_film_force(cavitated):
    # The integrator solves f0 + D v = g for the massless journal's velocity in its own
    # algebra (model._journal_velocity); here g is the film force of the printed polar
    # equations at a chosen velocity, so the solve must give that velocity back.  Tolerance:
    # the 2 x 2 solve loses cond(D) ulps (cond(D) up to ~1e3 here, D from the model's affine
    # form); 1e-12 * cond(D) of the velocity's size.
    rng = np.random.default_rng(7)
    c, p0 = C, P0
    code = model.CAVITATED if cavitated else model.UNCAVITATED
    for _ in range(300):
        eps, omega, (x, y), (vx, vy), (gx, gy) = random_state(
            rng, (0.0, 0.95), (10.0, 700.0), cavitated
        )
        got_x, got_y, eps2 = model._journal_velocity(
            x, y, gx, gy, omega, code, K, K, c, 2 * R * L * p0
        )
        assert eps2 == pytest.approx(eps**2, rel=1e-12)
        *_, dxx, dxy, dyx, dyy, _ = model.film_coefficients(
            x, y, omega, code, K, c, 2 * R * L * p0
        )
        cond = np.linalg.cond(np.array([[dxx, dxy], [dyx, dyy]]))
        err = math.hypot(got_x - vx, got_y - vy)
        assert err <= 1e-12 * cond * math.hypot(vx, vy) + 1e-18, (eps, err, cond)
