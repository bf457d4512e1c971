"""Condition-monitoring analysis of a proximity-probe pair (no ROS).

Per probe plane, on a rolling window: the full spectrum, 1X and 2X vectors
referenced to the keyphasor, peak-to-peak, mean position (shaft centreline,
eccentricity ratio when the clearance is known), the largest sub-synchronous
component, and a whirl state with hysteresis.  :class:`PlaneAnalyzer` takes
blocks as they come (live, from a bag, from arrays), checks them (sample
rate, gaps, duplicates, NaN, empty blocks), restarts its window when the
stream breaks, and yields a :class:`WindowReport` every hop.
"""

from __future__ import annotations

import enum
import logging
import math
from dataclasses import dataclass, field, fields
from typing import Iterator

import numpy as np
from numba import njit

from .blocks import ProbeBlock
from .continuity import StreamContinuity, Verdict, digest_step, sample_digest
from .detectors import Detection, DetectorBank, DetectorConfig
from .errors import ParameterError
from .moments import Moments, WindowSums, window_moments
from .probe import axis, probes_to_xy
from .spectrum import FullSpectrum, full_spectrum, interpolate_peak

log = logging.getLogger(__name__)


class WhirlState(str, enum.Enum):
    """Vibration state of a plane as :func:`classify` names it (the value is what is published)."""

    NONE = "none"
    OIL_WHIRL = "oil_whirl"
    OIL_WHIP = "oil_whip"
    RESONANCE = "resonance"
    SUBSYNCHRONOUS = "subsynchronous"


@dataclass(frozen=True)
class AnalysisConfig:
    """Analysis settings; defaults documented in the README.

    Parameters
    ----------
    window : float
        Window length, s.
    update_rate : float
        Reports per second of signal, Hz.
    whirl_band : tuple of float
        Sub-synchronous frequency / running speed counted as oil whirl.
    dominance : float
        A sub-synchronous component "dominates" when its amplitude is at least
        this times the forward 1X amplitude.
    subsync_ratio : float
        Any other sub-synchronous component at least this times 1X is reported
        as ``subsynchronous``.
    min_amplitude : float
        Components below this amplitude (m) are ignored (noise floor).
    natural_tolerance : float
        Relative distance to the natural frequency that counts as "at" it.
    hysteresis : int
        Consecutive reports a new state must persist before it is adopted.
    natural_frequency : float or None
        Rotor natural frequency, Hz (needed for ``oil_whip`` and ``resonance``).
    clearance : float or None
        Radial clearance, m (for the eccentricity ratio).
    speed : float or None
        Running speed, Hz; None = from the keyphasor phase.
    x_angle, y_angle : float
        Probe mounting angles (deg from vertical towards +x) used to turn the
        readings back into horizontal/vertical positions.
    warn_pk_pk, error_pk_pk : float
        Overall peak-to-peak limits, m (0 = off).
    detectors : DetectorConfig
        Settings of the machinery-protection detectors (:mod:`rotor_sim.detectors`).
    """

    window: float = 1.0
    update_rate: float = 10.0
    whirl_band: tuple[float, float] = (0.35, 0.52)
    dominance: float = 1.0
    subsync_ratio: float = 0.5
    min_amplitude: float = 1e-7
    natural_tolerance: float = 0.1
    hysteresis: int = 3
    natural_frequency: float | None = None
    clearance: float | None = None
    speed: float | None = None
    x_angle: float = 45.0
    y_angle: float = -45.0
    warn_pk_pk: float = 0.0
    error_pk_pk: float = 0.0
    detectors: DetectorConfig = field(default_factory=DetectorConfig)

    def validate(self) -> None:
        """Check every setting's range; :class:`ParameterError` names the first one out of it."""
        if not (self.window > 0 and math.isfinite(self.window)):
            raise ParameterError("window", f"{self.window:g} s is out of range: must be > 0")
        if not (self.update_rate > 0 and math.isfinite(self.update_rate)):
            raise ParameterError(
                "update_rate", f"{self.update_rate:g} Hz is out of range: must be > 0"
            )
        lo, hi = self.whirl_band
        if not (0 < lo < hi < 1):
            raise ParameterError("whirl_band", f"({lo:g}, {hi:g}) must satisfy 0 < low < high < 1")
        for name in (
            "dominance",
            "subsync_ratio",
            "min_amplitude",
            "natural_tolerance",
            "warn_pk_pk",
            "error_pk_pk",
        ):
            v = getattr(self, name)
            if not (v >= 0 and math.isfinite(v)):
                raise ParameterError(name, f"{v:g} is out of range: must be >= 0")
        if self.hysteresis < 1:
            raise ParameterError("hysteresis", f"{self.hysteresis} is out of range: must be >= 1")
        for name in ("natural_frequency", "clearance", "speed"):
            v = getattr(self, name)
            if v is not None and not (v > 0 and math.isfinite(v)):
                raise ParameterError(name, f"{v:g} is out of range: must be > 0 (or unset)")
        self.detectors.validate()


@dataclass(frozen=True)
class Features:
    """Scalar features of one window (SI; phases in degrees, as people read them).

    Phases are phase lags: the shaft angle after the keyphasor mark at which
    the component peaks, in [0, 360) deg.  ``*_x``/``*_y`` are the X and Y
    probes; ``mean_x``/``mean_y`` are the horizontal and vertical centreline
    position (m); ``eccentricity`` is the centreline's distance from the
    bearing centre over the clearance, ``eccentricity_max`` the largest
    instantaneous one in the window (NaN without a clearance).
    """

    t_end: float
    speed: float
    amp_1x_x: float
    phase_1x_x: float
    amp_1x_y: float
    phase_1x_y: float
    amp_2x_x: float
    phase_2x_x: float
    amp_2x_y: float
    phase_2x_y: float
    forward_1x: float
    backward_1x: float
    pk_pk_x: float
    pk_pk_y: float
    mean_x: float
    mean_y: float
    eccentricity: float
    eccentricity_max: float
    sub_frequency: float
    sub_amplitude: float
    sub_ratio: float
    sub_forward: bool

    def as_dict(self) -> dict:
        """The features as a plain ``{name: value}`` dict (SI units, phases in deg)."""
        # every field is a number: dataclasses.asdict's recursive copy would only cost time
        return {name: getattr(self, name) for name in _FEATURE_NAMES}


_FEATURE_NAMES = tuple(f.name for f in fields(Features))


class Level(enum.IntEnum):
    """Severity, with the values of ``diagnostic_msgs/DiagnosticStatus`` (OK 0 ... STALE 3)."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


@dataclass
class WindowReport:
    """Features, spectrum, (hysteresis-filtered) state and detector statuses of one window."""

    features: Features
    spectrum: FullSpectrum
    candidate: WhirlState
    state: WhirlState
    level: Level
    message: str
    detection: Detection | None = None


@dataclass
class StreamEvent:
    """Something wrong with the input stream (WARN or ERROR)."""

    level: Level
    reason: str
    time: float


#: ``np.degrees``' factor: it computes ``x * (180 / pi)``.
_DEG = 180.0 / math.pi


def _lags_deg(*vs: complex) -> list[float]:
    """The phase lag of each vector, deg in [0, 360): ``-angle(v)``.

    ``np.degrees(-np.angle(vs)) % 360`` on floats, without arrays (a tenth of the time for four
    vectors): ``math.atan2`` is the C library's, within rounding of numpy's (SIMD) arctan2 and
    equal to it on the axes and signed zeros; ``%`` is numpy's floor remainder on floats.
    """
    return [((-math.atan2(v.imag, v.real)) * _DEG) % 360.0 for v in vs]


def running_speed(t: np.ndarray, phase: np.ndarray) -> float:
    """Running speed (Hz) from the keyphasor phase: slope of the unwrapped angle."""
    if len(t) < 2:
        return float("nan")
    # total unwrapped angle over the window: the mean speed (exact at constant speed)
    turned = np.sum(np.mod(np.diff(phase) + math.pi, 2 * math.pi) - math.pi) if len(t) > 1 else 0.0
    return float(turned / (t[-1] - t[0]) / (2 * math.pi))


def window_features(
    t: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    phase: np.ndarray,
    sample_rate: float,
    cfg: AnalysisConfig,
    carrier: np.ndarray | None = None,
    unwrapped: np.ndarray | None = None,
) -> tuple[Features, FullSpectrum]:
    """All features of one window of probe readings ``x, y`` (m) with keyphasor ``phase`` (rad).

    ``carrier`` may pass ``exp(-i phase)`` and ``unwrapped`` the unwrapped shaft angle (rad),
    if the caller has them.
    """
    hx, hy = probes_to_xy(x, y, cfg.x_angle, cfg.y_angle)
    if cfg.speed is not None:
        speed = cfg.speed
    elif unwrapped is not None and len(t) > 1:
        speed = _unwrapped_speed(t, unwrapped)
    else:
        speed = running_speed(t, phase)
    carrier = np.exp(-1j * phase) if carrier is None else carrier
    mom = window_moments(x, y, hx + 1j * hy, carrier, hx * hx + hy * hy if cfg.clearance else None)
    spec = full_spectrum(hx, hy, sample_rate, mean=(mom.mean_h, mom.mean_v))
    return _features(float(t[-1]), speed, mom, spec, cfg), spec


def _unwrapped_speed(t: np.ndarray, unwrapped: np.ndarray) -> float:
    """Mean running speed (Hz) over a window from its unwrapped shaft angle (rad)."""
    return float((unwrapped[-1] - unwrapped[0]) / (t[-1] - t[0]) / (2 * math.pi))


def _features(
    t_end: float, speed: float, mom: Moments, spec: FullSpectrum, cfg: AnalysisConfig
) -> Features:
    """The :class:`Features` of a window ending at ``t_end`` (s) at ``speed`` (Hz)."""
    mx, my = mom.mean_h, mom.mean_v
    if cfg.clearance:
        ecc = math.hypot(mx, my) / cfg.clearance
        ecc_max = math.sqrt(mom.r2_max) / cfg.clearance
    else:
        ecc = ecc_max = float("nan")
    # Largest sub-synchronous component, forward or backward, from 0.05 X (and
    # 3 bins) up to 0.95 X, staying 3 bins clear of 1X: the Hann main lobe is
    # +-2 bins wide, so closer bins hold 1X leakage, not another component.
    df = spec.df
    sub = (float("nan"), 0.0, float("nan"), True)
    if math.isfinite(speed) and speed > 0:
        lo = max(3, int(math.ceil(0.05 * speed / df)))
        hi = int(math.floor(min(0.95 * speed, speed - 3 * df) / df))
        if hi > lo:
            fseg, bseg = spec.forward[lo : hi + 1], spec.backward[lo : hi + 1]
            kf, kb = int(np.argmax(fseg)), int(np.argmax(bseg))
            forward = fseg[kf] >= bseg[kb]
            mag = spec.forward if forward else spec.backward
            pk = interpolate_peak(mag, lo + (kf if forward else kb), df)
            sub = (pk.frequency, pk.amplitude, pk.frequency / speed, bool(forward))
    lag_1x, lag_1y, lag_2x, lag_2y = _lags_deg(mom.v1x, mom.v1y, mom.v2x, mom.v2y)
    return Features(
        t_end=t_end,
        speed=float(speed),
        amp_1x_x=abs(mom.v1x),
        phase_1x_x=lag_1x,
        amp_1x_y=abs(mom.v1y),
        phase_1x_y=lag_1y,
        amp_2x_x=abs(mom.v2x),
        phase_2x_x=lag_2x,
        amp_2x_y=abs(mom.v2y),
        phase_2x_y=lag_2y,
        forward_1x=mom.forward_1x,
        backward_1x=mom.backward_1x,
        pk_pk_x=mom.pk_pk_x,
        pk_pk_y=mom.pk_pk_y,
        mean_x=mx,
        mean_y=my,
        eccentricity=ecc,
        eccentricity_max=ecc_max,
        sub_frequency=sub[0],
        sub_amplitude=sub[1],
        sub_ratio=sub[2],
        sub_forward=sub[3],
    )


def classify(f: Features, cfg: AnalysisConfig) -> WhirlState:
    """The whirl state one window suggests (before hysteresis).

    * ``oil_whip``: a forward sub-synchronous component within
      ``natural_tolerance`` of the natural frequency, dominating 1X, while the
      running speed is above twice the natural frequency (by the tolerance).
    * ``oil_whirl``: a forward sub-synchronous component in ``whirl_band`` x
      running speed, dominating 1X.
    * ``resonance``: running speed within the tolerance of the natural
      frequency and 1X above the noise floor.
    * ``subsynchronous``: any other sub-synchronous component of at least
      ``subsync_ratio`` x 1X.
    * ``none`` otherwise.
    """
    one_x = max(f.forward_1x, 1e-300)
    fn = cfg.natural_frequency
    tol = cfg.natural_tolerance
    strong = f.sub_amplitude >= cfg.min_amplitude and math.isfinite(f.sub_ratio)
    dominant = strong and f.sub_amplitude >= cfg.dominance * one_x
    if dominant and f.sub_forward and fn:
        if abs(f.sub_frequency - fn) <= tol * fn and f.speed > 2 * fn * (1 + tol):
            return WhirlState.OIL_WHIP
    if dominant and f.sub_forward and cfg.whirl_band[0] <= f.sub_ratio <= cfg.whirl_band[1]:
        return WhirlState.OIL_WHIRL
    if fn and abs(f.speed - fn) <= tol * fn and f.forward_1x >= cfg.min_amplitude:
        return WhirlState.RESONANCE
    if strong and f.sub_amplitude >= cfg.subsync_ratio * one_x:
        return WhirlState.SUBSYNCHRONOUS
    return WhirlState.NONE


STATE_LEVEL = {
    WhirlState.NONE: Level.OK,
    WhirlState.OIL_WHIRL: Level.WARN,
    WhirlState.RESONANCE: Level.WARN,
    WhirlState.SUBSYNCHRONOUS: Level.WARN,
    WhirlState.OIL_WHIP: Level.ERROR,
}


class StateTracker:
    """Hysteresis: a new state is adopted after ``n`` consecutive windows agree."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.state = WhirlState.NONE
        self._candidate = WhirlState.NONE
        self._count = 0

    def update(self, candidate: WhirlState) -> WhirlState:
        """Count this window's ``candidate`` state towards a change; return the adopted state."""
        if candidate == self.state:
            self._count = 0
        elif candidate == self._candidate:
            self._count += 1
        else:
            self._candidate, self._count = candidate, 1
        if self._count >= self.n:
            self.state, self._count = candidate, 0
        return self.state

    def reset(self) -> None:
        """Forget the adopted state and any pending change: back to ``NONE``."""
        self.__init__(self.n)


class RollingWindow:
    """The last ``cap`` samples of named columns, always contiguous, without re-copying on append.

    Every sample is stored twice, at ``i`` and ``i + cap`` of a ``2 cap`` buffer, so the newest
    ``cap`` samples are one slice whatever the write position (the mirrored ring buffer).  The
    columns of one dtype share a 2-D buffer (:attr:`groups`), so :meth:`append_rows` copies each
    dtype's new samples at once.
    """

    def __init__(self, cap: int, dtypes: dict[str, type]) -> None:
        self.cap = cap
        self.size = 0
        self._w = 0
        #: (dtype, column names) of each buffer, in the order of ``dtypes``.
        self.groups: list[tuple[np.dtype, list[str]]] = []
        for name, dt in dtypes.items():
            dt = np.dtype(dt)
            for g in self.groups:
                if g[0] == dt:
                    g[1].append(name)
                    break
            else:
                self.groups.append((dt, [name]))
        self._bufs = [np.empty((len(names), 2 * cap), dtype=dt) for dt, names in self.groups]
        self._row = {
            name: (buf, i)
            for buf, (_, names) in zip(self._bufs, self.groups)
            for i, name in enumerate(names)
        }
        self._read_only = {}
        for name, (buf, i) in self._row.items():
            row = buf[i].view()
            row.flags.writeable = False
            self._read_only[name] = row

    def append(self, **columns: np.ndarray) -> None:
        """Add samples (every column the same length)."""
        self.append_rows(
            [np.array([columns[n] for n in names], dtype=dt) for dt, names in self.groups]
        )

    def append_rows(self, rows: list[np.ndarray]) -> None:
        """Add samples given as one ``(columns, m)`` array per group (:attr:`groups` order)."""
        m = rows[0].shape[1]
        cap, w = self.cap, self._w
        for b, v in zip(self._bufs, rows):
            if m >= cap:
                b[:, :cap] = v[:, -cap:]
                b[:, cap:] = v[:, -cap:]
                continue
            first = min(m, cap - w)
            b[:, w : w + first] = v[:, :first]
            b[:, w + cap : w + cap + first] = v[:, :first]
            if first < m:
                b[:, : m - first] = v[:, first:]
                b[:, cap : cap + m - first] = v[:, first:]
        self._w = 0 if m >= cap else (w + m) % cap
        self.size = min(cap, self.size + m)

    @property
    def buffers(self) -> list[np.ndarray]:
        """The ``(columns, 2 cap)`` buffer of each group, for writing samples in place: sample
        ``k`` of those :meth:`advance` counts next goes to ``(write_at + k) % cap`` and ``+ cap``.
        """
        return self._bufs

    @property
    def write_at(self) -> int:
        """Where the next sample goes (:attr:`buffers`)."""
        return self._w

    def advance(self, m: int) -> None:
        """Count ``m`` samples written in place into every buffer (:attr:`buffers`)."""
        self._w = (self._w + m) % self.cap
        self.size = min(self.cap, self.size + m)

    def view(self, name: str) -> np.ndarray:
        """The newest ``size`` samples of a column, oldest first (a read-only view)."""
        return self.views((name,))[0]

    def views(self, names) -> list[np.ndarray]:
        """:meth:`view` of each of ``names``."""
        start = (self._w - self.size) % self.cap
        stop = start + self.size
        # slices of read-only rows are read-only (setting the flag on each view costs more)
        return [self._read_only[name][start:stop] for name in names]


@njit(cache=True)
def _check_rows(points):
    """``(all finite, largest step, smallest step, digest)`` of a block's C-ordered ``(n, 4)``
    rows (t, x, y, p).

    The steps are those between consecutive sample times (``np.diff(t)``'s max and min; NaN for
    fewer than two samples), the finiteness ``np.isfinite(points).all()``, the digest
    :func:`~rotor_sim.continuity.sample_digest` of the x column.
    """
    n = points.shape[0]
    finite = True
    bits = points.view(np.uint64)
    h = np.uint64(n)
    for i in range(n):
        for k in range(4):
            if not np.isfinite(points[i, k]):
                finite = False
        h = digest_step(h, bits[i, 1])
    dmax = dmin = np.nan
    if n >= 2:
        dmax = dmin = points[1, 0] - points[0, 0]
        for i in range(2, n):
            d = points[i, 0] - points[i - 1, 0]
            if d > dmax:
                dmax = d
            elif d < dmin:
                dmin = d
    return finite, dmax, dmin, h


@njit(cache=True)
def _carrier(p):
    """``np.exp(-1j * p)`` of one phase ``p`` (rad), bit for bit.

    numpy computes ``(p + 0j) * -1j`` (``-1j`` is ``-0 - 1j``) as ``(+0, -p)``, then ``cexp``:
    ``exp(+0) = 1`` times ``(cos, sin)`` of the imaginary part, the C library's ``cos`` and
    ``sin``, which this calls too (a test compares the two on 600 000 phases).  About half the
    time of numpy's complex exp, and no separate pass.
    """
    q = -p
    return complex(math.cos(q), math.sin(q))


@njit(cache=True)
def _block_columns(t, t_abs, x, y, p, first, phase, angle, axes, real, cplx, at, cap):
    """One block's per-sample columns, written into a :class:`RollingWindow`'s buffers.

    Sample ``i`` goes to ``j = (at + i) % cap`` and ``j + cap`` of ``real`` (t, u, r2, x, y) and
    of ``cplx`` (c, z).  Bit for bit what the numpy expressions in the comments compute: the
    absolute time ``t + t_abs``; the carrier ``np.exp(-1j * p)`` (see :func:`_carrier`); the
    shaft angle ``u``: the phase steps (from
    ``phase``, the previous sample's, unless ``first``) wrapped to [-pi, pi) as
    ``np.mod(step + pi, 2 pi) - pi``, summed over the block (``np.cumsum``) and added to
    ``angle``; the position ``h, v`` (``probes_to_xy``, ``axes = (ax, ay, -bx, by, det)``),
    ``r2 = h h + v v``, ``z = h + i v``; and the readings ``x``, ``y``.  Returns the block's last
    ``u``.
    """
    ax, ay, nbx, by, det = axes
    two_pi = 2.0 * math.pi
    run = 0.0
    u = angle
    for i in range(t.size):
        j = (at + i) % cap
        k = j + cap
        ti = t[i] + t_abs
        real[0, j] = ti
        real[0, k] = ti
        q = p[i]
        if i > 0:
            prev = p[i - 1]
        elif first:
            prev = q
        else:
            prev = phase
        w = (q - prev) + math.pi
        # numpy's floating remainder (npy_divmod): fmod, which is exact, so where it is plain
        # (|w| < 2 pi: w itself; 2 pi <= w < 4 pi: w - 2 pi, exact by Sterbenz's lemma) the
        # same bits without the library call (a third of this loop's time)
        if -two_pi < w < two_pi:
            r = w
        elif two_pi <= w < 2.0 * two_pi:
            r = w - two_pi
        else:
            r = np.fmod(w, two_pi)
        if r != 0.0:
            if r < 0.0:
                r += two_pi
        else:
            r = 0.0
        step = r - math.pi
        run = step if i == 0 else run + step
        u = run + angle
        real[1, j] = u
        real[1, k] = u
        xi, yi = x[i], y[i]
        h = (by * xi - ay * yi) / det
        v = (nbx * xi + ax * yi) / det
        r2 = h * h + v * v
        real[2, j] = r2
        real[2, k] = r2
        ci = _carrier(q)
        cplx[0, j] = ci
        cplx[0, k] = ci
        zi = complex(h, v)
        cplx[1, j] = zi
        cplx[1, k] = zi
        real[3, j] = xi
        real[3, k] = xi
        real[4, j] = yi
        real[4, k] = yi
    return u


#: Per-sample columns of :class:`PlaneAnalyzer`'s window: sample time (s), unwrapped shaft angle
#: (rad), ``r2 = h^2 + v^2`` (m^2) of the horizontal/vertical position ``h, v``, the probe
#: readings (m), carrier ``exp(-i phase)`` and ``z = h + i v`` (m).
_RING_COLUMNS = {
    "t": float,
    "u": float,
    "r2": float,
    "x": float,
    "y": float,
    "c": complex,
    "z": complex,
}

#: The columns :class:`~rotor_sim.moments.WindowSums` sums, in its order.
_SUMMED = ("x", "y", "z", "c", "r2")

#: Highest sample rate a stream may claim, Hz (10 MHz: beyond any proximity-probe DAQ).
MAX_SAMPLE_RATE = 1e7
#: Most samples one window may hold (memory is bounded by this, not by the rate a stream claims).
MAX_WINDOW_SAMPLES = 2_000_000


class PlaneAnalyzer:
    """Rolling analysis of one probe plane.

    Feed it :class:`~rotor_sim.blocks.ProbeBlock` objects with :meth:`push`;
    it yields :class:`WindowReport` and :class:`StreamEvent` objects.
    """

    def __init__(self, name: str, cfg: AnalysisConfig) -> None:
        cfg.validate()
        self.name = name
        self.cfg = cfg
        self.tracker = StateTracker(cfg.hysteresis)
        # the baseline belongs to the machine, so it survives a restart of the window
        self.detectors = DetectorBank(
            cfg.detectors, cfg.hysteresis, cfg.min_amplitude, cfg.x_angle, cfg.y_angle
        )
        self._gap = False
        self.sample_rate: float | None = None
        self._continuity = StreamContinuity()
        # probes_to_xy's coefficients: (ax, ay, -bx, by, det)
        (ax, ay), (bx, by) = axis(cfg.x_angle), axis(cfg.y_angle)
        self._axes = (ax, ay, -bx, by, ax * by - ay * bx)
        self._clear()
        self.reports = 0

    def _clear(self) -> None:
        self._ring: RollingWindow | None = None
        self._sums: WindowSums | None = None  # made with the ring
        # accepted blocks (t, x, y, phase) not yet in the window: a block's per-sample columns are
        # computed when a report needs them, for all pending blocks at once
        self._pending: list[tuple] = []
        self._pending_n = 0
        self._last_phase: float | None = None
        self._last_angle = 0.0
        self._since = 0

    @property
    def sample_rate(self) -> float | None:
        """The stream's sample rate, Hz (None until a block tells it)."""
        return self._rate

    @sample_rate.setter
    def sample_rate(self, rate: float | None) -> None:
        self._rate = rate
        # the sizes that follow from it, worked out once per rate
        self.window_samples = max(8, int(round(self.cfg.window * (rate or 0))))
        self.hop_samples = max(1, int(round((rate or 0) / self.cfg.update_rate)))

    #: Samples in one analysis window at the stream's sample rate (at least 8).
    window_samples: int
    #: Samples between two reports: sample rate over update rate (at least 1).
    hop_samples: int

    def samples_to_report(self) -> int:
        """New samples the next report needs (0 when unknown: before the sample rate is known).

        A caller that queues blocks may push them once they hold that many samples: blocks that
        hold fewer complete no report (duplicates, overlaps and gaps only add to what is needed).
        """
        if self.sample_rate is None:
            return 0
        held = self._pending_n + (self._ring.size if self._ring is not None else 0)
        return max(self.window_samples - held, self.hop_samples - self._since, 0)

    def restart(self) -> None:
        """Drop the window and forget the stream's timing (after a break); keep the whirl state."""
        self._clear()
        self._continuity.reset()

    def push(self, block: ProbeBlock) -> Iterator[WindowReport | StreamEvent]:
        """Add a block; yield events about it and any reports it completes."""
        n = len(block)
        t_abs = block.stamp_ns * 1e-9
        if n == 0:
            yield StreamEvent(
                Level.WARN, f"{self.name}: empty block at t = {t_abs:.6g} s ignored", t_abs
            )
            return
        steps = None  # (largest, smallest) step between sample times
        digest = None  # of the x samples, for the continuity check
        if block.points is not None and block.points.flags.c_contiguous:
            # one pass over the (n, 4) rows: finite, the extreme time steps, the digest
            finite, dmax, dmin, digest = _check_rows(block.points)
            steps = (dmax, dmin)
        elif block.points is not None:
            finite = bool(np.isfinite(block.points).all())
        else:
            finite = all(np.isfinite(a).all() for a in (block.t, block.x, block.y, block.phase))
        if not finite:
            self._clear()
            yield StreamEvent(
                Level.ERROR,
                f"{self.name}: non-finite samples in the block at t = {t_abs:.6g} s; "
                "block dropped, window restarted",
                t_abs,
            )
            return
        if n >= 2:
            if steps is None:
                dts = block.t[1:] - block.t[:-1]  # np.diff
                steps = (float(dts.max()), float(dts.min()))
            dt = float(block.t[-1] - block.t[0]) / (
                n - 1
            )  # regular sampling: the mean step is the step
            # any |dts - dt| > tol, from the extremes: rounding keeps the order, so
            # max(dts - dt) = max(dts) - dt exactly
            tol = 1e-6 * dt + 1e-12
            if dt <= 0 or steps[0] - dt > tol or dt - steps[1] > tol:
                self._clear()
                yield StreamEvent(
                    Level.ERROR,
                    f"{self.name}: irregular sample times in the block at t = {t_abs:.6g} s; "
                    "block dropped, window restarted",
                    t_abs,
                )
                return
            rate = 1.0 / dt
            if self.sample_rate is None:
                self.sample_rate = rate
            elif abs(rate - self.sample_rate) > 1e-6 * self.sample_rate:
                yield StreamEvent(
                    Level.WARN,
                    f"{self.name}: sample rate changed from {self.sample_rate:.6g} to "
                    f"{rate:.6g} Hz at t = {t_abs:.6g} s; window restarted",
                    t_abs,
                )
                self.sample_rate = rate
                self._clear()
        if self.sample_rate is None:
            yield StreamEvent(
                Level.WARN,
                f"{self.name}: single-sample block before the sample rate is known; ignored",
                t_abs,
            )
            return
        if (
            self.sample_rate > MAX_SAMPLE_RATE
            or self.cfg.window * self.sample_rate > MAX_WINDOW_SAMPLES
        ):
            rate = self.sample_rate
            self.sample_rate = None
            self._clear()
            yield StreamEvent(
                Level.ERROR,
                f"{self.name}: block at t = {t_abs:.6g} s claims {rate:.6g} Hz; a "
                f"{self.cfg.window:g} s window would hold {self.cfg.window * rate:.3g} samples "
                f"(limits: {MAX_SAMPLE_RATE:g} Hz, {MAX_WINDOW_SAMPLES} samples); block dropped",
                t_abs,
            )
            return
        period_ns = 1e9 / self.sample_rate
        # the absolute sample times (ns) are stamp + np.round(t * 1e9); those of the first and
        # the last sample, by the same operations on floats (the same values)
        stamp, bt = block.stamp_ns, block.t
        c = self._continuity.check_span(
            float(stamp) + float(round(float(bt[0]) * 1e9)),
            float(stamp) + float(round(float(bt[-1]) * 1e9)),
            n,
            period_ns,
            sample_digest(block.x) if digest is None else digest,
            lambda: stamp + np.round(bt * 1e9),
        )
        keep = c.keep
        if c.verdict is Verdict.DUPLICATE:
            yield StreamEvent(
                Level.WARN, f"{self.name}: duplicate block at t = {t_abs:.6g} s dropped", t_abs
            )
            return
        if c.verdict is Verdict.GAP:
            yield StreamEvent(
                Level.WARN,
                f"{self.name}: gap of {c.missing:.6g} s ({c.missing * self.sample_rate:.0f} "
                f"samples) before t = {t_abs:.6g} s (dropped messages?); window restarted",
                t_abs,
            )
            self._clear()
            self._gap = True
        elif c.verdict is Verdict.RESTART:
            yield StreamEvent(
                Level.WARN,
                f"{self.name}: the source restarted (time went back to t = {t_abs:.6g} s); "
                "window restarted",
                t_abs,
            )
            self._clear()
        elif c.verdict is Verdict.OVERLAP:
            yield StreamEvent(
                Level.WARN,
                f"{self.name}: block at t = {t_abs:.6g} s overlaps the previous one; "
                "repeated samples dropped",
                t_abs,
            )
        if c.verdict is Verdict.OVERLAP:
            t, x, y, p = block.t[keep], block.x[keep], block.y[keep], block.phase[keep]
        else:  # every sample is new: no copies
            t, x, y, p = block.t, block.x, block.y, block.phase
        self._append(t, t_abs, x, y, p)
        yield from self._maybe_report()

    def _append(self, t, t_abs, x, y, p) -> None:
        self._pending.append((t, t_abs, x, y, p))
        self._pending_n += len(t)
        self._since += len(t)
        if self._pending_n >= self.window_samples:  # bounded by one window
            self._flush()

    def _flush(self) -> None:
        """Add the pending blocks to the window with their per-sample columns.

        Everything computed per sample is computed here, once, not again for each of the
        window / hop windows the sample falls in: the shaft angle unwrapped sample by sample
        (the window's speed is one difference), the carrier exp(-i phase), and the orbit.
        """
        pending, m = self._pending, self._pending_n
        if not pending:
            return
        self._pending, self._pending_n = [], 0
        cap = self.window_samples
        if self._ring is None or self._ring.cap != cap:
            self._ring = RollingWindow(cap, _RING_COLUMNS)
            self._sums = WindowSums(cap, self.hop_samples)
        ring = self._ring
        real, cplx = ring.buffers  # the groups: t, u, r2, x, y and c, z
        at = ring.write_at
        a = 0
        first = self._last_phase is None
        phase = 0.0 if first else self._last_phase
        angle = self._last_angle
        for t, t_abs, x, y, p in pending:  # block by block, as the blocks came (the same sums)
            angle = _block_columns(
                t, t_abs, x, y, p, first, phase, angle, self._axes, real, cplx, at + a, cap
            )
            a += len(t)
            first, phase = False, float(p[-1])
        self._last_angle, self._last_phase = float(angle), phase
        ring.advance(m)
        # each sample summed once, as it enters the window (rotor_sim.moments)
        self._sums.add(ring.views(_SUMMED), m)

    def _maybe_report(self) -> Iterator[WindowReport]:
        n, hop = self.window_samples, self.hop_samples
        held = min(n, self._pending_n + (self._ring.size if self._ring is not None else 0))
        if held < n or self._since < hop:
            return
        self._flush()
        new_samples, self._since = self._since, 0
        t, u, r2, x, y, c, z = self._ring.views(_RING_COLUMNS)
        speed = self.cfg.speed if self.cfg.speed is not None else _unwrapped_speed(t, u)
        mom = self._sums.moments((x, y, z, c, r2))
        spec = full_spectrum(z.real, z.imag, self.sample_rate, mean=(mom.mean_h, mom.mean_v), z=z)
        feats = _features(float(t[-1]), speed, mom, spec, self.cfg)
        gaps = (mom.mean_x, mom.mean_y)
        cand = classify(feats, self.cfg)
        state = self.tracker.update(cand)
        level = STATE_LEVEL[state]
        msg = state.value
        pk = max(feats.pk_pk_x, feats.pk_pk_y)
        if self.cfg.error_pk_pk and pk >= self.cfg.error_pk_pk:
            level, msg = (
                Level.ERROR,
                f"{msg}; peak-to-peak {pk * 1e6:.3g} um >= error limit "
                f"{self.cfg.error_pk_pk * 1e6:.3g} um",
            )
        elif self.cfg.warn_pk_pk and pk >= self.cfg.warn_pk_pk:
            level, msg = (
                max(level, Level.WARN),
                f"{msg}; peak-to-peak {pk * 1e6:.3g} um >= warning limit "
                f"{self.cfg.warn_pk_pk * 1e6:.3g} um",
            )
        det = self.detectors.update(
            feats, spec, x, y, state.value, new_samples, self._gap, self.cfg.window, gaps
        )
        self._gap = False
        self.reports += 1
        yield WindowReport(feats, spec, cand, state, level, msg, det)


def blocks_from_arrays(
    t: np.ndarray, x: np.ndarray, y: np.ndarray, phase: np.ndarray, block_samples: int = 1000
) -> Iterator[ProbeBlock]:
    """Cut continuous arrays (s, m, m, rad) into blocks, for offline analysis."""
    for i in range(0, len(t), block_samples):
        s = slice(i, i + block_samples)
        t0 = t[i]
        ns = int(round(t0 * 1e9))
        yield ProbeBlock(ns, t[s] - ns * 1e-9, x[s], y[s], phase[s])
