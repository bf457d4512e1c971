"""Equations (4)-(13) of the seed paper, compiled with numba.

State vector (SI): ``[xc, vxc, yc, vyc, xj, yj]`` -- disc centre position and
velocity, journal centre position.  The journal is massless, so Eqs. (12)-(13)
are a force balance: the fluid-film force is affine in the journal velocity,
``F = f0(r_j, omega) + D(r_j) v_j``, and every evaluation solves the 2x2 system
``D v_j = -k (r_c - r_j) - f0`` for ``v_j`` (the paper's auxiliary variables,
Eqs. (14)-(22), do the same in Simulink).

Forces are written in Cartesian form.  With ``r = (xj, yj)``, ``e = |r|``,
``eps = e / c``, unit vectors ``r_hat = r / e`` (the paper's radial direction,
Eq. (9): x = e sin(psi), y = -e cos(psi)) and ``t_hat = (-yj, xj) / e`` (the
direction of increasing psi), Eq. (8) is ``F = Fr r_hat + Ft t_hat``;
``eps_dot = (r_hat . v) / c`` and ``psi_dot = (t_hat . v) / e``.  Every term
then carries ``e`` in its numerator except the projectors ``r_hat r_hat^T``
etc. and the constant supply-pressure term ``2 R L p0 t_hat`` of Eq. (7),
whose direction is undefined at e = 0.  At exactly e = 0 the projectors take
their average over all directions (``I / 2``) and ``t_hat`` is taken as 0; for
e > 0 nothing is regularised, the expressions are the paper's.

Rotation: the shaft turns counter-clockwise (from -y towards +x), shaft angle
``theta(t) = theta_ref + omega_ref tau + alpha tau^2 / 2`` with
``tau = t - t_ref``; with ``alpha = 0`` and ``theta_ref = t_ref = 0`` this is
the paper's ``omega t``.  The unbalance force follows from the mass centre at
``r_c + u (sin theta, -cos theta)``, so a speed ramp adds the ``alpha`` terms
and at constant speed it is exactly the right-hand side of Eqs. (10)-(11).

Parameters reach the compiled kernel as one float64 array made by
:func:`pack_params` and indexed by the ``P_*`` constants, so there is one
place where :class:`~rotor_sim.params.RotorParams` becomes kernel input.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .params import BearingModel, RotorParams

#: Model codes passed to the kernels.
UNCAVITATED = 0
CAVITATED = 1

_MODEL_CODE = {BearingModel.UNCAVITATED: UNCAVITATED, BearingModel.CAVITATED: CAVITATED}

#: Slots of the packed parameter array built by :func:`pack_params` (float64).
#: The kernels read these, never a list of positional numbers, so every caller
#: hands them exactly the same derived values.
P_MASS = 0  #: disc mass per bearing m, kg
P_STIFFNESS = 1  #: shaft stiffness k, N/m
P_MASS_UNBALANCE = 2  #: unbalance mass moment m u, kg m
P_BEARING_COEFFICIENT = 3  #: mu R L (L/c)^2, N s
P_CLEARANCE = 4  #: radial clearance c, m
P_SUPPLY_FORCE = 5  #: 2 R L p0 (cavitated model only), N
P_STATIC_LOAD = 6  #: static load per bearing W = m g, N
P_WALL_ECCENTRICITY = 7  #: eccentricity ratio treated as wall contact, dimensionless
P_MODEL = 8  #: :data:`UNCAVITATED` or :data:`CAVITATED`, stored as a float
# Fault terms (:mod:`rotor_sim.faults` documents their equations); 0 sizes switch them off.
P_UNBALANCE_COS = 9  #: cos of the unbalance phase beta (mass centre at theta + beta)
P_UNBALANCE_SIN = 10  #: sin of the unbalance phase
P_PRELOAD_ON = 11  #: 1.0 when any journal preload is set
P_PRELOAD_X = 12  #: static journal preload, x component, N
P_PRELOAD_Y = 13  #: static journal preload, y component, N
P_PRELOAD_2X = 14  #: amplitude of the 2X-rotating journal preload, N
P_PRELOAD_2X_COS = 15  #: cos of its phase
P_PRELOAD_2X_SIN = 16  #: sin of its phase
P_RUB_CLEARANCE = 17  #: disc-stator radial clearance, m (0: no stator)
P_RUB_STIFFNESS = 18  #: contact stiffness per bearing, N/m
P_RUB_FRICTION = 19  #: Coulomb friction coefficient
P_RUB_RADIUS = 20  #: disc radius at the contact, m
P_RUB_X = 21  #: stator centre x, m
P_RUB_Y = 22  #: stator centre y, m
P_CRACK_LOSS = 23  #: breathing-crack stiffness loss across the crack, fraction of k
P_CRACK_COS = 24  #: cos of the crack angle gamma from the keyphasor
P_CRACK_SIN = 25  #: sin of the crack angle
# Readings of the paper's equations (:mod:`rotor_sim.readings`): the coefficient of the
# tangential (omega - 2 psi_dot) term of Eq. (5) or (7), mu R L (L/c)^2 times the reading's
# tangential_factor -- equal to P_BEARING_COEFFICIENT, bit for bit, as printed (factor 1).
P_TANGENTIAL_COEFFICIENT = 26  #: N s
N_PARAMS = 27

#: Status codes returned by :func:`rk4_integrate`.
STATUS_OK = 0
STATUS_WALL = 1
STATUS_NONFINITE = 2

STATE_NAMES = ("xc", "vxc", "yc", "vyc", "xj", "yj")
STATE_SIZE = 6

_PI = math.pi


def model_code(bearing: BearingModel | str) -> int:
    """Kernel code (:data:`UNCAVITATED` or :data:`CAVITATED`) of a bearing model name."""
    return _MODEL_CODE[BearingModel.parse(bearing)]


def pack_params(params: RotorParams, bearing: BearingModel | str) -> np.ndarray:
    """The parameters the kernels need, as one float64 array.

    This is the only place that turns :class:`~rotor_sim.params.RotorParams`
    into kernel inputs, so derived values (``m u``, ``m g``, the bearing
    coefficient) are computed once and the same way for every caller.

    Parameters
    ----------
    params : RotorParams
        Physical parameters, SI (``speed`` is not packed: the shaft speed
        reaches the kernel through the speed law, see :func:`rk4_integrate`).
    bearing : BearingModel or str
        Fluid-film model.

    Returns
    -------
    ndarray, shape (N_PARAMS,), float64
        Indexed by the ``P_*`` constants of this module (units there).
    """
    p = np.empty(N_PARAMS, dtype=np.float64)
    p[P_MASS] = params.mass
    p[P_STIFFNESS] = params.stiffness
    p[P_MASS_UNBALANCE] = params.mass * params.unbalance
    p[P_BEARING_COEFFICIENT] = params.bearing_coefficient
    p[P_CLEARANCE] = params.clearance
    p[P_SUPPLY_FORCE] = params.supply_force
    p[P_STATIC_LOAD] = params.static_load
    p[P_WALL_ECCENTRICITY] = params.wall_eccentricity
    p[P_MODEL] = model_code(bearing)
    beta = math.radians(params.unbalance_phase)
    p[P_UNBALANCE_COS] = math.cos(beta) if beta else 1.0
    p[P_UNBALANCE_SIN] = math.sin(beta) if beta else 0.0
    a = math.radians(params.preload_angle)
    p[P_PRELOAD_ON] = 1.0 if (params.preload or params.preload_2x) else 0.0
    p[P_PRELOAD_X] = params.preload * math.sin(a)  # direction measured like theta: from -y
    p[P_PRELOAD_Y] = -params.preload * math.cos(a)
    p[P_PRELOAD_2X] = params.preload_2x
    p[P_PRELOAD_2X_COS] = math.cos(math.radians(params.preload_2x_phase))
    p[P_PRELOAD_2X_SIN] = math.sin(math.radians(params.preload_2x_phase))
    p[P_RUB_CLEARANCE] = params.rub_clearance
    p[P_RUB_STIFFNESS] = params.rub_stiffness
    p[P_RUB_FRICTION] = params.rub_friction
    p[P_RUB_RADIUS] = params.rub_radius
    p[P_RUB_X] = params.rub_offset_x
    p[P_RUB_Y] = params.rub_offset_y
    p[P_CRACK_LOSS] = params.crack_stiffness_loss
    p[P_CRACK_COS] = math.cos(math.radians(params.crack_angle))
    p[P_CRACK_SIN] = math.sin(math.radians(params.crack_angle))
    p[P_TANGENTIAL_COEFFICIENT] = params.bearing_coefficient * params.tangential_factor
    return p


@njit(cache=True, inline="always")
def film_coefficients(xj, yj, omega, model, coef, c, supply_force, tangential_factor=1.0):
    """Affine form of the fluid-film force on the journal.

    :func:`film_terms` with the tangential coefficient ``coef * tangential_factor`` (``coef``
    itself, bit for bit, at the default factor 1).

    Parameters
    ----------
    xj, yj : float
        Journal centre, m.
    omega : float
        Shaft speed, rad/s.
    model : int
        :data:`UNCAVITATED` (Eqs. 4-5) or :data:`CAVITATED` (Eqs. 6-7).
    coef : float
        mu R L (L/c)^2, N s.
    c : float
        Radial clearance, m.
    supply_force : float
        2 R L p0, N (used by the cavitated model only).
    tangential_factor : float, optional
        Multiplier of the tangential (omega - 2 psi_dot) term of Eq. (5) or (7),
        dimensionless; 1.0 (default) = as printed.  pi on Eq. (5) = the classical full-film
        short bearing (:mod:`rotor_sim.readings`).

    Returns
    -------
    tuple
        ``(f0x, f0y, dxx, dxy, dyx, dyy, eps2)``: the velocity-independent
        force (N), the damping matrix (N s/m) such that
        ``F = f0 + D v_j``, and eps^2.  ``eps2 >= 1`` means the journal is at
        or beyond the wall and the other values are meaningless.
    """
    return film_terms(xj, yj, omega, model, coef, coef * tangential_factor, c, supply_force)


@njit(cache=True, inline="always")
def _projectors(xj, yj, e2):
    """``r_hat r_hat^T`` and ``t_hat t_hat^T = I - r_hat r_hat^T`` of the journal at ``(xj, yj)``
    (m; ``e2 = xj^2 + yj^2``, m^2), and ``1 / e2`` (1/m^2).

    Computed from ``1 / e2``, without the square root of ``e2``.  At the centre the
    direction-average of the projectors, and ``1 / e2`` taken as 0 (t_hat undefined -> 0).
    """
    if e2 > 0.0:
        ie2 = 1.0 / e2
        rr_xx = xj * xj * ie2
        rr_xy = xj * yj * ie2
        rr_yy = yj * yj * ie2
    else:
        ie2 = 0.0
        rr_xx = 0.5
        rr_xy = 0.0
        rr_yy = 0.5
    return rr_xx, rr_xy, rr_yy, 1.0 - rr_xx, -rr_xy, 1.0 - rr_yy, ie2


@njit(cache=True, inline="always")
def film_terms(xj, yj, omega, model, coef, coef_t, c, supply_force):
    """:func:`film_coefficients` with the tangential term's own coefficient ``coef_t`` (N s).

    ``coef_t`` multiplies the (omega - 2 psi_dot) term of Eq. (5) or (7), ``coef`` every other
    term; the kernel passes its packed ``P_TANGENTIAL_COEFFICIENT``, so a reading costs no
    arithmetic and with ``coef_t == coef`` the result is the printed equations'.
    """
    # Written with few divisions: the values are the printed equations' to rounding (a few
    # ulps), not their operations in the printed order.
    ic = 1.0 / c
    e2 = xj * xj + yj * yj
    eps2 = e2 * ic * ic
    q = 1.0 - eps2
    if q <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, eps2
    sq = math.sqrt(q)
    iq = 1.0 / q
    r32 = iq / sq  # q^-1.5
    e = math.sqrt(e2)
    rr_xx, rr_xy, rr_yy, tt_xx, tt_xy, tt_yy, ie2 = _projectors(xj, yj, e2)
    ie = e * ie2  # 1 / e (0 at the centre)
    tx = -yj * ie  # t_hat, r_hat turned +90 deg
    ty = xj * ie
    if model == UNCAVITATED:
        # Eq. (5): Ft = K (omega - 2 psi_dot) eps / (2 q^1.5)
        a = 0.5 * coef_t * omega * ic * r32
        # Eq. (4): Fr = -K pi (1 + 2 eps^2) eps_dot / q^2.5
        d_rr = -coef * _PI * (1.0 + 2.0 * eps2) * ic * r32 * iq
        d_tt = -coef_t * ic * r32
        f0x = -a * yj
        f0y = a * xj
        d_x = 0.0
    else:
        iq2 = iq * iq
        # Eq. (6), omega part: -K omega eps^2 / q^2 r_hat = -K omega e r / (c^2 q^2)
        b = coef * omega * e * ic * ic * iq2
        # Eq. (7), omega part: K omega pi eps / (4 q^1.5) t_hat = K omega pi (-y, x) / (4 c q^1.5)
        a = 0.25 * coef_t * omega * _PI * ic * r32
        d_rr = -0.5 * coef * _PI * (1.0 + 2.0 * eps2) * ic * r32 * iq
        d_tt = -0.5 * coef_t * _PI * ic * r32
        f0x = -b * xj - a * yj + supply_force * tx
        f0y = -b * yj + a * xj + supply_force * ty
        # psi_dot term of (6) and eps_dot term of (7): both 2 K eps / (c q^2), eps = e / c
        d_x = 2.0 * coef * e * ic * ic * iq2
    # D = d_rr rr^T + d_tt tt^T + d_x (r t^T + t r^T); r t^T + t r^T is
    # [[-2xy, x^2 - y^2], [x^2 - y^2, 2xy]] / e^2 (zero on average at e = 0).
    sym_xx = -2.0 * rr_xy
    sym_xy = rr_xx - rr_yy
    dxx = d_rr * rr_xx + d_tt * tt_xx + d_x * sym_xx
    dxy = d_rr * rr_xy + d_tt * tt_xy + d_x * sym_xy
    dyy = d_rr * rr_yy + d_tt * tt_yy - d_x * sym_xx
    return f0x, f0y, dxx, dxy, dxy, dyy, eps2


@njit(cache=True, inline="always")
def _journal_velocity(xj, yj, gx, gy, omega, model, coef, coef_t, c, supply_force):
    """The journal velocity ``v`` (m/s) of Eqs. (12)-(13): ``f0 + D v = g``.

    ``g`` (N) is the force the shaft (and any preload) puts on the journal; the film's
    ``f0`` and ``D`` are :func:`film_terms`'.  Returns ``(vx, vy, eps2)``; ``eps2 >= 1``: at
    the wall, ``v`` meaningless.

    The integrator's form of the solve, written for a short dependency chain (four of these in
    a row are one RK4 step, and the chain, not the arithmetic, sets the step's time).  Every
    ``q^-1.5`` factor of the film (rho) is taken out: ``D = rho D'`` and ``f0 = f0n + rho f0a``
    with ``f0a = A (-y, x)``, so ``v = D'^-1 ((g - f0n) q^1.5 - f0a)`` needs one square root
    and no division after it, and the 2 x 2 solve's one division waits only for ``D'``.  The
    values are :func:`film_terms`' solve to rounding (tested to 1e-12), not its operations.
    """
    ic = 1.0 / c  # loop-invariant, like ic2: the compiler takes them out of the step loop
    ic2 = ic * ic
    e2 = xj * xj + yj * yj
    eps2 = e2 * ic2
    q = 1.0 - eps2
    if q <= 0.0:
        return 0.0, 0.0, eps2
    iq = 1.0 / q
    sq = math.sqrt(q)
    qs = q * sq  # 1 / rho
    rr_xx, rr_xy, rr_yy, tt_xx, tt_xy, tt_yy, ie2 = _projectors(xj, yj, e2)
    if model == UNCAVITATED:
        fa = 0.5 * coef_t * omega * ic  # Eq. (5) / rho
        d_rr = -coef * _PI * ic * (1.0 + 2.0 * eps2) * iq  # Eq. (4) / rho
        d_tt = -coef_t * ic
        hx = gx * qs + fa * yj
        hy = gy * qs - fa * xj
        dxx = d_rr * rr_xx + d_tt * tt_xx
        dxy = d_rr * rr_xy + d_tt * tt_xy
        dyy = d_rr * rr_yy + d_tt * tt_yy
    else:
        e = math.sqrt(e2)
        ie = e * ie2  # 1 / e (0 at the centre)
        tx = -yj * ie
        ty = xj * ie
        b = coef * omega * ic2 * e * (iq * iq)  # Eq. (6), omega part (no rho)
        fa = 0.25 * coef_t * omega * _PI * ic  # Eq. (7), omega part / rho
        d_rr = -0.5 * coef * _PI * ic * (1.0 + 2.0 * eps2) * iq
        d_tt = -0.5 * coef_t * _PI * ic
        d_x = 2.0 * coef * ic2 * e * (iq * sq)  # 2 K eps / (c q^2) / rho
        # f0n = -b r + supply_force t_hat
        hx = (gx + b * xj - supply_force * tx) * qs + fa * yj
        hy = (gy + b * yj - supply_force * ty) * qs - fa * xj
        sym_xx = -2.0 * rr_xy
        sym_xy = rr_xx - rr_yy
        dxx = d_rr * rr_xx + d_tt * tt_xx + d_x * sym_xx
        dxy = d_rr * rr_xy + d_tt * tt_xy + d_x * sym_xy
        dyy = d_rr * rr_yy + d_tt * tt_yy - d_x * sym_xx
    idet = 1.0 / (dxx * dyy - dxy * dxy)  # D' is symmetric
    return (hx * dyy - dxy * hy) * idet, (dxx * hy - dxy * hx) * idet, eps2


@njit(cache=True)
def fluid_force(xj, yj, vxj, vyj, omega, model, coef, c, supply_force, tangential_factor=1.0):
    """Fluid-film force on the journal, Eqs. (4)-(8), Cartesian.

    Parameters are those of :func:`film_coefficients` plus the journal
    velocity ``vxj, vyj`` (m/s).  Returns ``(Fx, Fy)`` in N, or NaNs when the
    journal is at the wall (callers in the core never pass such a state).
    """
    f0x, f0y, dxx, dxy, dyx, dyy, eps2 = film_coefficients(
        xj, yj, omega, model, coef, c, supply_force, tangential_factor
    )
    if eps2 >= 1.0:
        return math.nan, math.nan
    return f0x + dxx * vxj + dxy * vyj, f0y + dyx * vxj + dyy * vyj


@njit(cache=True, inline="always")
def rub_force(xc, yc, vxc, vyc, omega, rub_c, rub_k, rub_mu, rub_r, rub_x, rub_y):
    """Rotor-stator rub at the disc: penalty contact with Coulomb friction (Muszynska 1989).

    Parameters
    ----------
    xc, yc, vxc, vyc : float
        Disc centre position (m) and velocity (m/s).
    omega : float
        Shaft speed, rad/s.
    rub_c : float
        Radial clearance between disc and stator, m (0: no stator).
    rub_k : float
        Contact stiffness per bearing, N/m.
    rub_mu : float
        Coulomb friction coefficient, dimensionless.
    rub_r : float
        Disc radius at the contact (surface speed omega * rub_r), m.
    rub_x, rub_y : float
        Stator centre, m.

    Returns
    -------
    tuple
        ``(fx, fy, fn, slip)``: force on the disc (N), normal force (N, 0 out of contact) and
        the slip speed of the disc surface on the stator (m/s).
    """
    if rub_c <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    rx = xc - rub_x
    ry = yc - rub_y
    d2 = rx * rx + ry * ry
    if d2 <= rub_c * rub_c:
        return 0.0, 0.0, 0.0, 0.0
    d = math.sqrt(d2)
    fn = rub_k * (d - rub_c)
    nx = rx / d
    ny = ry / d
    # surface velocity of the disc at the contact point: v_c + omega rub_r t_hat (CCW tangent)
    slip = -ny * vxc + nx * vyc + omega * rub_r
    ft = 0.0
    if slip > 0.0:
        ft = -rub_mu * fn
    elif slip < 0.0:
        ft = rub_mu * fn
    return -fn * nx - ft * ny, -fn * ny + ft * nx, fn, slip


@njit(cache=True, inline="always")
def _rhs(xc, vxc, yc, vyc, xj, yj, theta, omega, alpha, q):
    """Right-hand side of Eqs. (10)-(13), plus the fault terms, at shaft angle ``theta`` (rad).

    ``q`` is the parameter tuple :func:`rk4_integrate` unpacks once outside its loop (the
    ``P_*`` slots, with ``wall2`` the squared wall eccentricity ratio appended).  Every fault
    term sits behind a test of its size, so with no fault the arithmetic is the paper's alone.
    Returns ``(vxc, axc, vyc, ayc, vxj, vyj, ok)`` in m/s and m/s^2; ``ok`` is False when the
    journal is at the wall.
    """
    m = q[P_MASS]
    k = q[P_STIFFNESS]
    mu_u = q[P_MASS_UNBALANCE]
    s = math.sin(theta)
    co = math.cos(theta)
    dx = xc - xj
    dy = yc - yj
    if q[P_CRACK_LOSS] != 0.0:
        # Mayes-Davies breathing crack: the stiffness across the crack (normal n, rotating with
        # the shaft at angle gamma from the keyphasor) drops by crack_loss * (1 + cos(theta +
        # gamma)) / 2, fully open when the crack faces down (weight-dominated breathing).
        sg = s * q[P_CRACK_COS] + co * q[P_CRACK_SIN]
        cg = co * q[P_CRACK_COS] - s * q[P_CRACK_SIN]
        g = q[P_CRACK_LOSS] * 0.5 * (1.0 + cg) * (sg * dx - cg * dy)
        sx = k * (dx - g * sg)
        sy = k * (dy + g * cg)
    else:
        sx = k * dx
        sy = k * dy
    if q[P_UNBALANCE_SIN] != 0.0:
        su = s * q[P_UNBALANCE_COS] + co * q[P_UNBALANCE_SIN]
        cu = co * q[P_UNBALANCE_COS] - s * q[P_UNBALANCE_SIN]
    else:
        su = s
        cu = co
    w2 = omega * omega
    im = 1.0 / m  # loop-invariant: the compiler takes it out of the step loop
    ax = (-sx + mu_u * (w2 * su - alpha * cu)) * im
    ay = (-sy - mu_u * (w2 * cu + alpha * su) - q[P_STATIC_LOAD]) * im
    if q[P_RUB_CLEARANCE] > 0.0:
        fx, fy, fn, slip = rub_force(
            xc,
            yc,
            vxc,
            vyc,
            omega,
            q[P_RUB_CLEARANCE],
            q[P_RUB_STIFFNESS],
            q[P_RUB_FRICTION],
            q[P_RUB_RADIUS],
            q[P_RUB_X],
            q[P_RUB_Y],
        )
        ax += fx * im
        ay += fy * im
    # Eqs. (12)-(13): f0 + D v = g, g = -k (r_c - r_j) - P, P the external preload on the journal
    gx = -sx
    gy = -sy
    if q[P_PRELOAD_ON] != 0.0:
        gx -= q[P_PRELOAD_X]
        gy -= q[P_PRELOAD_Y]
        if q[P_PRELOAD_2X] != 0.0:
            # a force turning at 2X: direction 2 theta + phase, measured like theta
            s2 = 2.0 * s * co
            c2 = co * co - s * s
            a2s = s2 * q[P_PRELOAD_2X_COS] + c2 * q[P_PRELOAD_2X_SIN]
            a2c = c2 * q[P_PRELOAD_2X_COS] - s2 * q[P_PRELOAD_2X_SIN]
            gx -= q[P_PRELOAD_2X] * a2s
            gy += q[P_PRELOAD_2X] * a2c
    vxj, vyj, eps2 = _journal_velocity(
        xj,
        yj,
        gx,
        gy,
        omega,
        q[P_MODEL],
        q[P_BEARING_COEFFICIENT],
        q[P_TANGENTIAL_COEFFICIENT],
        q[P_CLEARANCE],
        q[P_SUPPLY_FORCE],
    )
    if eps2 >= q[N_PARAMS]:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False
    return vxc, ax, vyc, ay, vxj, vyj, True


@njit(cache=True, inline="always")
def _stage(y0, y1, y2, y3, y4, y5, k0, k1, k2, k3, k4, k5, h, theta, omega, alpha, q):
    """An RK4 stage: the right-hand side at ``y + h k`` (the state advanced along slope k)."""
    return _rhs(
        y0 + h * k0,
        y1 + h * k1,
        y2 + h * k2,
        y3 + h * k3,
        y4 + h * k4,
        y5 + h * k5,
        theta,
        omega,
        alpha,
        q,
    )


@njit(cache=True, inline="always")
def _unpack(p):
    """The packed parameters as a tuple (hoisted out of the loop), with wall2 appended."""
    w = p[P_WALL_ECCENTRICITY]
    return (
        p[0],
        p[1],
        p[2],
        p[3],
        p[4],
        p[5],
        p[6],
        p[7],
        p[8],
        p[9],
        p[10],
        p[11],
        p[12],
        p[13],
        p[14],
        p[15],
        p[16],
        p[17],
        p[18],
        p[19],
        p[20],
        p[21],
        p[22],
        p[23],
        p[24],
        p[25],
        p[26],
        w * w,
    )


@njit(cache=True)
def rk4_integrate(
    y,
    p,
    t_origin,
    i0,
    n_steps,
    dt,
    t_ref,
    theta_ref,
    omega_ref,
    alpha,
    stride,
    out,
    out_t,
    out_theta,
    out_omega,
):
    """Advance ``y`` by up to ``n_steps`` classical RK4 steps (the paper's ode4).

    Parameters
    ----------
    y : ndarray, shape (6,)
        State at step ``i0``; overwritten with the last good state.
    p : ndarray, shape (N_PARAMS,)
        Physical parameters and bearing model from :func:`pack_params`.
    t_origin : float
        Time of step 0, s; step ``i`` is at ``t_origin + i * dt`` (times are
        computed from the step index, never accumulated).
    i0 : int
        Global index of the step ``y`` is at.
    n_steps : int
        Steps to take.
    dt : float
        Step, s.
    t_ref, theta_ref, omega_ref, alpha : float
        Speed law: ``omega(t) = omega_ref + alpha (t - t_ref)`` rad/s and the
        shaft angle ``theta`` of the module docstring (s, rad, rad/s,
        rad/s^2).  It is kept apart from ``p`` because the simulation
        re-references it at every ramp chunk while ``p`` only changes with
        the parameters.
    stride : int
        Write the state to ``out`` after every step whose global index is a
        multiple of ``stride``.
    out : ndarray, shape (n, 6)
        Sample buffer (large enough for ``n_steps // stride + 1`` rows).
    out_t : ndarray, shape (n,)
        Sample times, s.
    out_theta, out_omega : ndarray, shape (n,)
        Shaft angle (rad, unwrapped) and speed (rad/s) at the sample times, by the speed law
        (:meth:`rotor_sim.simulation.RotorSimulation.theta_at`'s arithmetic, so the same bits).

    Returns
    -------
    tuple of int
        ``(status, steps_done, samples_written)``; the step stops early with
        :data:`STATUS_WALL` when any RK4 stage has
        eps >= ``p[P_WALL_ECCENTRICITY]`` and with :data:`STATUS_NONFINITE`
        when the new state is not finite.
    """
    # Unpack once into a tuple of scalars: y and out are written inside the loop and may alias
    # p as far as the compiler knows, so reads of p[...] there could not be hoisted.
    q = _unpack(p)
    wall_r2 = q[N_PARAMS] * q[P_CLEARANCE] * q[P_CLEARANCE]
    h = dt
    h2 = 0.5 * dt
    h6 = dt / 6.0
    y0 = y[0]
    y1 = y[1]
    y2 = y[2]
    y3 = y[3]
    y4 = y[4]
    y5 = y[5]
    written = 0
    status = STATUS_OK
    steps = n_steps
    countdown = stride - (i0 % stride) if stride > 1 else 1  # steps to the next sample
    for n in range(n_steps):
        i = i0 + n
        t = t_origin + i * h
        tau = t - t_ref
        tau_m = tau + h2
        tau_e = tau + h
        th1 = theta_ref + tau * (omega_ref + 0.5 * alpha * tau)
        th2 = theta_ref + tau_m * (omega_ref + 0.5 * alpha * tau_m)
        th4 = theta_ref + tau_e * (omega_ref + 0.5 * alpha * tau_e)
        w1 = omega_ref + alpha * tau
        w2 = omega_ref + alpha * tau_m
        w4 = omega_ref + alpha * tau_e
        k10, k11, k12, k13, k14, k15, ok = _rhs(y0, y1, y2, y3, y4, y5, th1, w1, alpha, q)
        if not ok:
            status, steps = STATUS_WALL, n
            break
        k20, k21, k22, k23, k24, k25, ok = _stage(
            y0, y1, y2, y3, y4, y5, k10, k11, k12, k13, k14, k15, h2, th2, w2, alpha, q
        )
        if not ok:
            status, steps = STATUS_WALL, n
            break
        k30, k31, k32, k33, k34, k35, ok = _stage(
            y0, y1, y2, y3, y4, y5, k20, k21, k22, k23, k24, k25, h2, th2, w2, alpha, q
        )
        if not ok:
            status, steps = STATUS_WALL, n
            break
        k40, k41, k42, k43, k44, k45, ok = _stage(
            y0, y1, y2, y3, y4, y5, k30, k31, k32, k33, k34, k35, h, th4, w4, alpha, q
        )
        if not ok:
            status, steps = STATUS_WALL, n
            break
        n0 = y0 + h6 * (k10 + 2.0 * (k20 + k30) + k40)
        n1 = y1 + h6 * (k11 + 2.0 * (k21 + k31) + k41)
        n2 = y2 + h6 * (k12 + 2.0 * (k22 + k32) + k42)
        n3 = y3 + h6 * (k13 + 2.0 * (k23 + k33) + k43)
        n4 = y4 + h6 * (k14 + 2.0 * (k24 + k34) + k44)
        n5 = y5 + h6 * (k15 + 2.0 * (k25 + k35) + k45)
        if not (math.isfinite(n0 + n1 + n2 + n3) and math.isfinite(n4 + n5)):
            status, steps = STATUS_NONFINITE, n
            break
        if (n4 * n4 + n5 * n5) >= wall_r2:
            status, steps = STATUS_WALL, n
            break
        y0, y1, y2, y3, y4, y5 = n0, n1, n2, n3, n4, n5
        countdown -= 1
        if countdown == 0:
            countdown = stride
            out[written, 0] = y0
            out[written, 1] = y1
            out[written, 2] = y2
            out[written, 3] = y3
            out[written, 4] = y4
            out[written, 5] = y5
            ts = t_origin + (i + 1) * h
            out_t[written] = ts
            tau_s = ts - t_ref
            out_theta[written] = theta_ref + tau_s * (omega_ref + 0.5 * alpha * tau_s)
            out_omega[written] = omega_ref + alpha * tau_s
            written += 1
    y[0] = y0
    y[1] = y1
    y[2] = y2
    y[3] = y3
    y[4] = y4
    y[5] = y5
    return status, steps, written


@njit(cache=True)
def contact_forces(state, omega, p, out):
    """Rub normal force (N) and slip speed (m/s) at sampled states, into ``out`` (n x 2).

    The same :func:`rub_force` the integrator uses, evaluated after the fact for the truth
    stream.
    """
    for i in range(state.shape[0]):
        fx, fy, fn, slip = rub_force(
            state[i, 0],
            state[i, 2],
            state[i, 1],
            state[i, 3],
            omega[i],
            p[P_RUB_CLEARANCE],
            p[P_RUB_STIFFNESS],
            p[P_RUB_FRICTION],
            p[P_RUB_RADIUS],
            p[P_RUB_X],
            p[P_RUB_Y],
        )
        out[i, 0] = fn
        out[i, 1] = slip
