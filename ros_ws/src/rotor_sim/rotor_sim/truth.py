"""Ground truth from the noise-free model state, block by block (no ROS, no analyzer).

What an algorithm would estimate, computed from the model itself: the journal and disc
orbits before any probe model, noise or sensor fault.  Over a rolling window of
:data:`WINDOW` s each plane's orbit ``z = x + i y`` is fitted by least squares with

    z(t) ~ z0 + sum_{k=1..3} (A_k e^{i k theta} + B_k e^{-i k theta})

(mean position, forward/backward 1X, 2X and 3X; theta the shaft angle).  The fit's sums are
additive, so each block adds its own and drops the oldest one's.  A probe at unit vector ``n``
(complex ``nx + i ny``) then reads the 1X phasor ``P1 = conj(n) A1 + n conj(B1)``: amplitude
``|P1|`` (m, 0-pk) and phase lag ``-arg P1`` (deg, the analyzer's convention); likewise 2X.
What the fit leaves, the residual, is the non-synchronous motion; its RMS over the window
is ``sub_rms`` and its mean angular rate over the block is the whirl frequency (forward > 0).

The regime, with its thresholds (the first that holds wins):

``rub``
    the disc touches the stator somewhere in the block (rub normal force > 0).
``oil_whip``
    journal ``sub_rms >= SUB_THRESHOLD * c`` (c the bearing clearance), forward whirl within
    ``NATURAL_TOLERANCE`` of the rotor's natural frequency sqrt(k/m)/2 pi, and the speed above
    ``2 (1 - NATURAL_TOLERANCE)`` times it.
``oil_whirl``
    journal ``sub_rms >= SUB_THRESHOLD * c``, forward, whirl frequency ratio in
    :data:`WHIRL_BAND` of the running speed.
``subsynchronous``
    journal ``sub_rms >= SUB_THRESHOLD * c`` with a whirl frequency below the running speed
    otherwise (backward, or outside the band).
``transient``
    journal ``sub_rms >= SUB_THRESHOLD * c`` at or above the running speed: free vibration
    ringing down after a change (a step of unbalance, the end of a rub).
``resonance``
    the disc's forward 1X amplitude is at least :data:`RESONANCE_GAIN` times the unbalance
    eccentricity u (the dynamic amplification of a Jeffcott rotor near its critical speed:
    ``r^2 / |1 - r^2| >= 2`` for ``0.82 <= r <= 1.41`` undamped).
``normal``
    none of these.

The fit takes every k-th sample, with k as large as keeps :data:`SAMPLES_PER_REV` samples
per revolution (sub-synchronous motion is well inside that bandwidth).  Before the window
holds :data:`MIN_REVOLUTIONS` revolutions the regime is ``normal`` and the
vectors are those of the samples so far.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from . import model
from .params import RotorParams
from .probe import ProbeConfig, axis

#: Rolling window of the fit, s.
WINDOW = 0.5
#: Non-synchronous journal motion (RMS) that counts, fraction of the bearing clearance.
SUB_THRESHOLD = 0.02
#: Whirl frequency ratio band of oil whirl.
WHIRL_BAND = (0.3, 0.6)
#: Non-synchronous motion at or above this fraction of the running speed is a transient.
SYNCHRONOUS_FRACTION = 0.95
#: Relative distance to the natural frequency that counts as "at" it (oil whip).
NATURAL_TOLERANCE = 0.15
#: Disc 1X amplitude over the unbalance eccentricity that counts as resonance.
RESONANCE_GAIN = 2.0
#: The fit uses every k-th sample, k as large as keeps this many samples per revolution.
SAMPLES_PER_REV = 32
#: Model time before a regime is named, s.
SETTLE_TIME = 1.0
REGIMES = (
    "startup",
    "normal",
    "oil_whirl",
    "oil_whip",
    "subsynchronous",
    "transient",
    "resonance",
    "rub",
)
PLANES = ("disc", "journal")


#: Values per plane in :attr:`Truth.values` (units: m, deg, Hz), in this order.
PLANE_FIELDS = (
    "mean_x",
    "mean_y",
    "amp_1x_x",
    "amp_1x_y",
    "phase_1x_x",
    "phase_1x_y",
    "amp_2x_x",
    "amp_2x_y",
    "phase_2x_x",
    "phase_2x_y",
    "forward_1x",
    "backward_1x",
    "sub_rms",
    "whirl_frequency",
)
_NF = len(PLANE_FIELDS)


@dataclass(frozen=True)
class Truth:
    """The ground truth of one block.

    Attributes
    ----------
    regime : str
        One of :data:`REGIMES`.
    speed : float
        Hz, at the last sample.
    eccentricity, attitude : float
        Journal eccentricity ratio and attitude angle (deg) at the last sample.
    contact_force : float
        Largest rub normal force in the block, N (0 out of contact).
    values : ndarray, shape (2, len(PLANE_FIELDS))
        Per plane (disc, journal) the :data:`PLANE_FIELDS`.
    """

    regime: str
    speed: float
    eccentricity: float
    attitude: float
    contact_force: float
    values: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((2, _NF)))

    def plane(self, name: str) -> dict[str, float]:
        """The :data:`PLANE_FIELDS` of one plane (``disc`` or ``journal``) by name."""
        row = self.values[PLANES.index(name)]
        return dict(zip(PLANE_FIELDS, row.tolist()))


#: Orders of the fit: mean, forward/backward 1X, 2X and 3X.
ORDERS = (0, 1, -1, 2, -2, 3, -3)
_NO = len(ORDERS)
_MAXD = 2 * max(ORDERS)  # largest order difference in the normal equations
_ORDERS_ARR = np.array(ORDERS, dtype=np.int64)


@njit(cache=True)
def _solve(g, b, coef):
    """Solve the fit's normal equations (Gaussian elimination, partial pivoting).

    ``g[m + _MAXD] = sum e^{i m theta}``; rows and columns are :data:`ORDERS`.  A
    (near-)singular system (a shaft at rest) keeps the mean and no harmonics.
    """
    n = g[_MAXD].real
    m = np.empty((_NO, _NO + 1), np.complex128)
    for r in range(_NO):
        for c in range(_NO):
            m[r, c] = g[_ORDERS_ARR[c] - _ORDERS_ARR[r] + _MAXD]
        m[r, _NO] = b[r]
    for col in range(_NO):
        piv = col
        for r in range(col + 1, _NO):
            if abs(m[r, col]) > abs(m[piv, col]):
                piv = r
        if abs(m[piv, col]) <= 1e-9 * n:
            coef[:] = 0.0
            coef[0] = b[0] / max(n, 1.0)
            return
        if piv != col:
            for c in range(_NO + 1):
                tmp = m[col, c]
                m[col, c] = m[piv, c]
                m[piv, c] = tmp
        for r in range(col + 1, _NO):
            f = m[r, col] / m[col, col]
            for c in range(col, _NO + 1):
                m[r, c] -= f * m[col, c]
    for r in range(_NO - 1, -1, -1):
        acc = m[r, _NO]
        for c in range(r + 1, _NO):
            acc -= m[r, c] * coef[c]
        coef[r] = acc / m[r, r]


@njit(cache=True)
def _truth_update(ring_t, ring_g, ring_b, ring_zz, pos, theta, t, state, axes, every, out):
    """Add a block to the window ring, drop blocks older than WINDOW, fit both planes.

    The ring holds per-block sums (``ring_g``: sum e^{i m theta}, m = -_MAXD.._MAXD;
    ``ring_b``: per plane sum z e^{-i k theta}, k in ORDERS; ``ring_zz``: sum |z|^2) of the
    last blocks, ``ring_t`` their end times (NaN: empty slot); ``pos`` is the slot to write.
    ``axes`` (2 x 2 complex) are the probes' unit vectors per plane; ``every``-th samples are
    used.  Writes the :data:`PLANE_FIELDS` of both planes into ``out`` (2 x len(PLANE_FIELDS)).
    """
    theta = theta[::every]
    state = state[::every]
    t = t[::every]
    n = theta.shape[0]
    cap = ring_t.shape[0]
    # e^{i k theta}, k = 1..3, per sample: the fit's sums need them, and the residual again
    powers = np.empty((n, 3), np.complex128)
    g = np.zeros(2 * _MAXD + 1, np.complex128)
    b = np.zeros((2, _NO), np.complex128)
    zz = np.zeros(2)
    pw = np.empty(_MAXD + 1, np.complex128)
    for i in range(n):
        c1 = complex(math.cos(theta[i]), math.sin(theta[i]))
        pw[0] = 1.0
        for k in range(1, _MAXD + 1):
            pw[k] = pw[k - 1] * c1
        powers[i, 0] = pw[1]
        powers[i, 1] = pw[2]
        powers[i, 2] = pw[3]
        g[_MAXD] += 1.0
        for k in range(1, _MAXD + 1):
            g[_MAXD + k] += pw[k]
            g[_MAXD - k] += pw[k].conjugate()
        for p in range(2):
            z = complex(state[i, 4 * p], state[i, 2 + 3 * p])
            for j in range(_NO):
                k = _ORDERS_ARR[j]  # z e^{-i k theta}
                if k >= 0:
                    b[p, j] += z * pw[k].conjugate()
                else:
                    b[p, j] += z * pw[-k]
            zz[p] += z.real * z.real + z.imag * z.imag
    ring_t[pos] = t[n - 1]
    ring_g[pos, :] = g
    ring_b[pos, :, :] = b
    ring_zz[pos, :] = zz
    # window totals, summed afresh (no drift from adding and subtracting)
    tg = np.zeros(2 * _MAXD + 1, np.complex128)
    tb = np.zeros((2, _NO), np.complex128)
    tzz = np.zeros(2)
    for k in range(cap):
        if ring_t[k] != ring_t[k]:  # NaN: empty
            continue
        if k != pos and ring_t[k] <= t[n - 1] - WINDOW:
            ring_t[k] = np.nan
            continue
        tg += ring_g[k]
        tb += ring_b[k]
        tzz += ring_zz[k]
    coef = np.empty((2, _NO), np.complex128)
    span = t[n - 1] - t[0] if n > 1 else 0.0
    rms = np.empty(2)
    for p in range(2):
        _solve(tg, tb[p], coef[p])
        explained = 0.0
        for k in range(_NO):
            explained += (coef[p, k].conjugate() * tb[p, k]).real
        rms[p] = math.sqrt(max(0.0, tzz[p] - explained) / max(tg[_MAXD].real, 1.0))
    # the residual's mean angular rate, both planes in one pass over the samples
    turn = np.zeros(2)
    prev = np.zeros(2, np.complex128)
    for i in range(n):
        for p in range(2):
            fit = coef[p, 0]
            for order in range(1, 4):
                ck = powers[i, order - 1]
                fit += coef[p, 2 * order - 1] * ck + coef[p, 2 * order] * ck.conjugate()
            r = complex(state[i, 4 * p], state[i, 2 + 3 * p]) - fit
            if i > 0:
                w = r * prev[p].conjugate()
                turn[p] += math.atan2(w.imag, w.real)
            prev[p] = r
    for p in range(2):
        o = out[p]
        o[0] = coef[p, 0].real
        o[1] = coef[p, 0].imag
        for j in range(2):
            nv = axes[p, j]
            for order in range(2):
                a = coef[p, 1 + 2 * order]
                bb = coef[p, 2 + 2 * order]
                ph = nv.conjugate() * a + nv * bb.conjugate()
                o[2 + 4 * order + j] = abs(ph)
                o[4 + 4 * order + j] = (-math.degrees(math.atan2(ph.imag, ph.real))) % 360.0
        o[10] = abs(coef[p, 1])
        o[11] = abs(coef[p, 2])
        o[12] = rms[p]
        o[13] = turn[p] / (2.0 * math.pi * span) if span > 0.0 else 0.0


class TruthEvaluator:
    """Ground truth block by block.

    Parameters
    ----------
    probes : dict
        ``{plane: ProbeConfig}``: the mounting angles the true vectors are read at.
    block_duration : float
        Simulated s per block (sizes the window's ring).
    """

    def __init__(self, probes: dict[str, ProbeConfig], block_duration: float = 0.05) -> None:
        self._cap = int(math.ceil(WINDOW / max(block_duration, 1e-6))) + 3
        self.set_probes(probes)
        self.reset()

    def set_probes(self, probes: dict[str, ProbeConfig]) -> None:
        """Read the true vectors at these probes' mounting angles from now on."""
        self.probes = probes
        # each probe's unit vector as a complex number nx + i ny
        self._axes = np.array(
            [[complex(*axis(a)) for a in (probes[p].x_angle, probes[p].y_angle)] for p in PLANES]
        )

    def reset(self) -> None:
        """Forget the window (the model restarted)."""
        cap = self._cap
        self._ring_t = np.full(cap, np.nan)
        self._ring_g = np.zeros((cap, 2 * _MAXD + 1), complex)
        self._ring_b = np.zeros((cap, 2, _NO), complex)
        self._ring_zz = np.zeros((cap, 2))
        self._pos = 0

    def evaluate(
        self,
        t: np.ndarray,
        state: np.ndarray,
        theta: np.ndarray,
        omega: np.ndarray,
        params: RotorParams,
        packed: np.ndarray,
    ) -> Truth:
        """The truth of a block of noise-free samples (model time s, state SI, theta rad)."""
        return self.evaluate_blocks(t, state, theta, omega, len(t), params, packed)[0]

    def evaluate_blocks(
        self,
        t: np.ndarray,
        state: np.ndarray,
        theta: np.ndarray,
        omega: np.ndarray,
        block: int,
        params: RotorParams,
        packed: np.ndarray,
    ) -> list[Truth]:
        """:meth:`evaluate` of consecutive blocks of ``block`` samples, in one compiled call.

        ``len(t)`` must be a multiple of ``block``.  The truths are those of one
        :meth:`evaluate` per block, bit for bit (the same kernel, block after block).
        """
        starts = range(0, len(t), block)
        values = np.empty((len(starts), 2, _NF))
        _truth_blocks(
            self._ring_t,
            self._ring_g,
            self._ring_b,
            self._ring_zz,
            self._pos,
            theta,
            t,
            state,
            omega,
            self._axes,
            block,
            values,
        )
        self._pos = (self._pos + len(starts)) % self._cap
        # asked of the parameters once per call, not per block
        rub = params.rub_clearance > 0.0
        c, fn, u = params.clearance, params.natural_frequency, params.unbalance
        # each block's last sample and the fit's numbers the regime needs, taken out of the
        # arrays once per call as Python floats (the same values; the same divisions, by
        # numpy's array operation instead of one numpy scalar each)
        last = slice(block - 1, None, block)
        w_last, t_last = omega[last].tolist(), t[last].tolist()
        xj_last, yj_last = state[last, 4].tolist(), state[last, 5].tolist()
        sub = (values[:, 1, 12] / c).tolist()
        whirl = values[:, 1, 13].tolist()
        gain = (values[:, 0, 10] / u).tolist() if u > 0 else [0.0] * len(starts)
        truths = []
        for i, s in enumerate(starts):
            speed = w_last[i] / (2 * math.pi)
            contact = 0.0
            if rub:
                e = s + block
                forces = np.empty((block, 2))
                model.contact_forces(state[s:e], omega[s:e], packed, forces)
                contact = float(forces[:, 0].max())
            xj, yj = xj_last[i], yj_last[i]
            regime = classify(
                contact, sub[i], whirl[i], speed, fn, gain[i], t_last[i] >= SETTLE_TIME
            )
            # positional: the frozen dataclass's keyword form costs a third more, per block
            truths.append(
                Truth(
                    regime,
                    speed,
                    math.hypot(xj, yj) / c,  # eccentricity
                    math.degrees(math.atan2(xj, -yj)),  # attitude
                    contact,
                    values[i],
                )
            )
        return truths


@njit(cache=True)
def _every(t, omega):
    """The fit's sample step for a block at times ``t`` (s) ending at speed ``omega`` (rad/s).

    At least SAMPLES_PER_REV samples per revolution (all of them at low speed).
    """
    n = t.shape[0]
    period = (t[n - 1] - t[0]) / (n - 1) if n > 1 else 1.0
    return max(1, int(2 * math.pi / (max(abs(omega), 1e-9) * period) // SAMPLES_PER_REV))


@njit(cache=True)
def _truth_blocks(ring_t, ring_g, ring_b, ring_zz, pos, theta, t, state, omega, axes, block, out):
    """:func:`_truth_update` of consecutive blocks of ``block`` samples, each with its own
    :func:`_every`, ring slot after ring slot from ``pos``; ``out`` is
    ``(blocks, 2, len(PLANE_FIELDS))``."""
    cap = ring_t.shape[0]
    for i in range(out.shape[0]):
        s = i * block
        e = s + block
        _truth_update(
            ring_t,
            ring_g,
            ring_b,
            ring_zz,
            pos,
            theta[s:e],
            t[s:e],
            state[s:e],
            axes,
            _every(t[s:e], omega[e - 1]),
            out[i],
        )
        pos = (pos + 1) % cap


def classify(
    contact_force: float,
    sub_ratio: float,
    whirl_frequency: float,
    speed: float,
    natural_frequency: float,
    gain_1x: float,
    settled: bool,
) -> str:
    """The regime label from the truth quantities (thresholds in the module docstring)."""
    if contact_force > 0.0:
        return "rub"
    if not settled:
        return "startup"
    if sub_ratio >= SUB_THRESHOLD:
        fn = natural_frequency
        if whirl_frequency > 0:
            if abs(whirl_frequency - fn) <= NATURAL_TOLERANCE * fn and speed >= 2 * fn * (
                1 - NATURAL_TOLERANCE
            ):
                return "oil_whip"
            if speed > 0 and WHIRL_BAND[0] <= whirl_frequency / speed <= WHIRL_BAND[1]:
                return "oil_whirl"
        if abs(whirl_frequency) >= SYNCHRONOUS_FRACTION * speed:
            return "transient"
        return "subsynchronous"
    if gain_1x >= RESONANCE_GAIN:
        return "resonance"
    return "normal"
