"""Machinery-protection detectors on the analyzer's windows (no ROS).

Each detector is one documented rule evaluated once per analysis window of a probe plane, on
the window's features (:class:`~rotor_sim.analysis.Features`), its full spectrum and the
newest raw probe readings.  The machine-fault detectors compare against a *baseline* learned
over the stream's first seconds: the windows whose end lies ``baseline_start`` to
``baseline_start + baseline_duration`` s after the stream's first sample (windows with a probe
fault are left out; if none is left, learning starts again at the next window).  Until then
they report ``learning``; while the running speed is more than ``baseline_speed_tolerance``
away from the baseline's speed they report ``off_baseline`` (a baseline belongs to one
speed).  Machine detectors use the analyzer's ``hysteresis``.

==============  ========================================================================
detector        rule (fires when ...)
==============  ========================================================================
``vector_1x``   the 1X vector (amplitude, phase lag) of either probe leaves the circle of
                radius ``max(vector_radius, vector_ratio |V0|)`` around its baseline V0
``growth_2x``   the 2X amplitude of either probe reaches ``growth_2x`` x its baseline and
                exceeds it by at least ``growth_2x_min``
``rub``         full-spectrum reverse whirl or harmonics grow: the largest backward line
                (0.05 X ... 5 X) over forward 1X rises by ``reverse_delta`` above its
                baseline ratio, or the super-/sub-harmonic lines (4X, 5X, X/2, X/3,
                forward and backward) over forward 1X rise by ``harmonic_delta``; never
                while the whirl state is oil whirl or whip (their X/2 is not a rub)
``centreline``  the mean position moves ``shift_limit`` or more from its baseline and both
                probes' gaps moved (the smaller probe change at least ``gap_drift_ratio`` x
                the larger); one probe moving alone is a gap drift (a probe fault)
``probe_health`` per probe, on the samples new since the last window: ``spike`` (a second
                difference above ``spike_factor`` x its robust sigma and above
                ``spike_min``), ``clip`` (at least ``clip_fraction`` of the samples equal to
                the extreme value), ``dropout`` (a gap in the stream), ``gap_drift`` (see
                centreline); each held for ``health_hold`` s
``whirl``       the analyzer's existing whirl / whip / resonance state
==============  ========================================================================

What each detector claims (:data:`CLAIM_RULES`, first matching rule wins per plane and
window): a probe fault claims ``probe_<kind>`` and inhibits every machine claim of that plane
(as a "transducer not OK" does in protection systems: a sensor fault is never reported as a
machine fault); otherwise ``rub``; ``growth_2x`` with ``centreline`` claims ``misalignment``;
``vector_1x`` ``unbalance``; ``growth_2x`` (without a 1X change) ``crack``; ``centreline``
alone ``bearing_wear``; and the whirl states ``oil_whirl`` / ``oil_whip`` claim themselves.
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from .errors import ParameterError
from .probe import axis

#: Detector names, in the order their statuses are published.
DETECTORS = ("vector_1x", "growth_2x", "rub", "centreline", "probe_health", "whirl")
#: Machine-fault claims, first matching rule wins: (detectors that must all be active, label).
CLAIM_RULES: tuple[tuple[tuple[str, ...], str], ...] = (
    (("rub",), "rub"),
    (("growth_2x", "centreline"), "misalignment"),
    (("vector_1x",), "unbalance"),
    (("growth_2x",), "crack"),
    (("centreline",), "bearing_wear"),
)
#: Whirl states that are claims (the regime labels of the same names).
WHIRL_CLAIMS = ("oil_whirl", "oil_whip")
#: Probe faults the health detector names (claimed as ``probe_<kind>``), most severe first.
PROBE_FAULTS = ("dropout", "clip", "spike", "gap_drift")
#: Every label a detector can claim.
CLAIMABLE = tuple(sorted({label for _, label in CLAIM_RULES} | set(WHIRL_CLAIMS))) + tuple(
    f"probe_{k}" for k in PROBE_FAULTS
)

_MAD_SIGMA = 1.4826  # sigma / median absolute deviation of a Gaussian
#: Orders of the harmonic lines of the rub rule (:func:`harmonic_lines`).
_HARMONICS = (4.0, 5.0, 0.5, 1.0 / 3.0)
#: The state a machine detector publishes while active.
_ACTIVE_STATE = {
    "vector_1x": "changed",
    "growth_2x": "grown",
    "rub": "rub",
    "centreline": "shifted",
}


@dataclass(frozen=True)
class DetectorConfig:
    """Detector settings (defaults documented in the README's detector table).

    Parameters
    ----------
    baseline_start : float
        Start of baseline learning after the stream's first sample, s.
    baseline_duration : float
        Length of baseline learning, s.
    baseline_speed_tolerance : float
        Relative speed change beyond which the baseline does not apply, 1.
    vector_radius : float
        Smallest acceptance radius around the baseline 1X vector, m.
    vector_ratio : float
        Acceptance radius relative to the baseline 1X amplitude, 1.
    growth_2x : float
        2X amplitude / baseline 2X amplitude that counts as growth, 1.
    growth_2x_min : float
        Smallest 2X increase that counts, m.
    reverse_delta : float
        Rise of (largest backward line / forward 1X) above its baseline that counts as reverse
        whirl, 1.
    harmonic_delta : float
        Rise of (harmonic lines / forward 1X) above its baseline that counts, 1.
    shift_limit : float
        Centreline movement from its baseline that counts as a shift, m.
    gap_drift_ratio : float
        Smaller / larger probe gap change below which a movement is one probe's gap drift, 1.
    spike_factor : float
        Second difference / its robust sigma that counts as a spike, 1.
    spike_min : float
        Smallest second difference that counts as a spike, m.
    clip_fraction : float
        Fraction of samples at the extreme value that counts as clipping, 1.
    health_hold : float
        Time a probe fault stays reported after its last evidence, s.
    """

    baseline_start: float = 1.5
    baseline_duration: float = 1.0
    baseline_speed_tolerance: float = 0.05
    vector_radius: float = 5e-7
    vector_ratio: float = 0.25
    growth_2x: float = 2.0
    growth_2x_min: float = 2e-7
    reverse_delta: float = 0.3
    harmonic_delta: float = 0.1
    shift_limit: float = 5e-7
    gap_drift_ratio: float = 0.25
    spike_factor: float = 10.0
    spike_min: float = 1e-6
    clip_fraction: float = 0.01
    health_hold: float = 1.0

    def validate(self) -> None:
        """Check every setting: finite and >= 0 (ratios and factors as documented)."""
        for name, v in self.__dict__.items():
            if not (math.isfinite(v) and v >= 0):
                raise ParameterError(name, f"{v:g} is out of range: must be >= 0")
        if self.growth_2x <= 1:
            raise ParameterError("growth_2x", f"{self.growth_2x:g} must be > 1")
        if self.clip_fraction <= 0 or self.clip_fraction > 1:
            raise ParameterError("clip_fraction", f"{self.clip_fraction:g} must be in (0, 1]")


@dataclass(frozen=True)
class DetectorStatus:
    """One detector's state in one window: ``state`` is what is published, ``level`` 0-2."""

    name: str
    state: str
    level: int
    message: str


@dataclass(frozen=True)
class Detection:
    """Every detector's status of one window and the labels the window claims."""

    t_end: float
    statuses: tuple[DetectorStatus, ...]
    claims: tuple[str, ...]


def harmonic_lines(spec, speed: float) -> tuple[float, float]:
    """``(largest backward line 0.05 X ... 5 X, sum of harmonic lines)`` of a full spectrum, m.

    Harmonic lines: 4X, 5X, X/2 and X/3 (not 3X, a breathing crack's own line), each the
    larger of forward and backward within one bin of the line (the Hann main lobe).  ``spec`` is
    a :class:`~rotor_sim.spectrum.FullSpectrum` and ``speed`` the running speed, Hz.
    """
    df = spec.df
    n = len(spec.frequency)
    lo = max(1, int(math.ceil(0.05 * speed / df)))
    hi = min(n - 1, int(math.floor(5 * speed / df)))
    # the lines' bins (-1: none), in the order of _HARMONICS
    k0, k1, k2, k3 = (
        k if 1 <= k < n - 1 else -1 for k in (int(round(o * speed / df)) for o in _HARMONICS)
    )
    return _lines(spec.forward, spec.backward, lo, hi, k0, k1, k2, k3)


@njit(cache=True)
def _lines(fwd, bwd, lo, hi, k0, k1, k2, k3):
    """:func:`harmonic_lines` from its bins: ``max(bwd[lo : hi + 1])`` (0 if empty), and the sum
    over the lines ``k >= 0``, in order, of ``max(fwd[k-1], fwd[k], fwd[k+1], bwd[k-1], bwd[k],
    bwd[k+1])`` (the first largest, as Python's ``max`` takes it; exact either way).
    """
    reverse = 0.0
    if hi >= lo:
        reverse = bwd[lo]
        for i in range(lo + 1, hi + 1):
            if bwd[i] > reverse:
                reverse = bwd[i]
    total = 0.0
    for k in (k0, k1, k2, k3):
        if k >= 0:  # the larger of forward and backward in the three bins around the line
            m = fwd[k - 1]
            for v in (fwd[k], fwd[k + 1], bwd[k - 1], bwd[k], bwd[k + 1]):
                if v > m:
                    m = v
            total += m
    return reverse, total


def spike_found(v: np.ndarray, factor: float, floor: float) -> bool:
    """True when a second difference of ``v`` exceeds ``factor`` robust sigmas and ``floor``, m."""
    if len(v) < 5:
        return False
    d2 = np.abs(v[2:] - 2.0 * v[1:-1] + v[:-2])
    top = float(d2.max())
    if not top > floor:  # the usual case, decided without the median (a sort)
        return False
    return top > factor * _MAD_SIGMA * float(np.median(d2))


def clipped(v: np.ndarray, fraction: float, min_span: float) -> bool:
    """True when at least ``fraction`` of ``v`` equals its maximum or its minimum (m span)."""
    if len(v) < 2:
        return False
    hi, lo = v.max(), v.min()
    if float(hi - lo) <= min_span:  # np.ptp(v)
        return False
    n = len(v)
    top = np.count_nonzero(v == hi) / n
    bottom = np.count_nonzero(v == lo) / n
    return max(top, bottom) >= fraction


def _xy(px: float, py: float, axes: tuple) -> tuple[float, float]:
    """:func:`rotor_sim.probe.probes_to_xy` of two readings, by its operations on floats."""
    ax, ay, bx, by, det = axes
    return (by * px - ay * py) / det, (-bx * px + ax * py) / det


@njit(cache=True)
def _health_measures(v):
    """``(largest second difference, max, min, count at max, count at min)`` of ``v``.

    What :func:`spike_found` and :func:`clipped` look at, in one pass: ``|v[i+2] - 2 v[i+1] +
    v[i]|`` as numpy evaluates it, the extremes (exact) and how many samples equal each.
    """
    n = v.size
    top = 0.0
    for i in range(n - 2):
        d = abs(v[i + 2] - 2.0 * v[i + 1] + v[i])
        if d > top:
            top = d
    hi = lo = v[0]
    for i in range(1, n):
        if v[i] > hi:
            hi = v[i]
        elif v[i] < lo:
            lo = v[i]
    nhi = nlo = 0
    for i in range(n):
        if v[i] == hi:
            nhi += 1
        if v[i] == lo:
            nlo += 1
    return top, hi, lo, nhi, nlo


def _probe_faults(v: np.ndarray, c: "DetectorConfig", min_span: float) -> tuple[bool, bool]:
    """``(spike_found(v, ...), clipped(v, ...))`` with one pass over ``v`` (the same verdicts)."""
    n = len(v)
    if n < 2:
        return False, False
    top, hi, lo, nhi, nlo = _health_measures(v)
    spike = False
    # spike_found: nothing above the floor is the usual case, decided without the median
    if n >= 5 and top > c.spike_min:
        d2 = np.abs(v[2:] - 2.0 * v[1:-1] + v[:-2])
        spike = top > c.spike_factor * _MAD_SIGMA * float(np.median(d2))
    clip = float(hi - lo) > min_span and max(nhi / n, nlo / n) >= c.clip_fraction
    return spike, clip


@dataclass
class _Baseline:
    """Sums over the learning windows, then the learned means."""

    n: int = 0
    sums: dict = field(default_factory=dict)
    done: bool = False

    def add(self, values: dict) -> None:
        self.n += 1
        for k, v in values.items():
            self.sums[k] = self.sums.get(k, 0.0) + v

    def mean(self, key: str):
        return self.sums[key] / self.n


class _Latch:
    """Hysteresis on a boolean: a change is adopted after ``n`` consecutive windows agree."""

    def __init__(self, n: int) -> None:
        self.n, self.on, self._count = n, False, 0

    def update(self, candidate: bool) -> bool:
        self._count = 0 if candidate == self.on else self._count + 1
        if self._count >= self.n:
            self.on, self._count = candidate, 0
        return self.on


class DetectorBank:
    """The detectors of one probe plane.

    Parameters
    ----------
    cfg : DetectorConfig
        Detector settings.
    hysteresis : int
        Consecutive windows a machine detector's change must persist.
    min_amplitude : float
        Noise floor, m (harmonic and reverse lines below it are ignored).
    x_angle, y_angle : float
        Probe angles, deg from vertical towards +x.
    """

    MACHINE = ("vector_1x", "growth_2x", "rub", "centreline")

    def __init__(
        self,
        cfg: DetectorConfig,
        hysteresis: int,
        min_amplitude: float,
        x_angle: float = 45.0,
        y_angle: float = -45.0,
    ) -> None:
        cfg.validate()
        self.cfg = cfg
        self.min_amplitude = min_amplitude
        self.angles = (x_angle, y_angle)
        (ax, ay), (bx, by) = axis(x_angle), axis(y_angle)
        self._axes = (ax, ay, bx, by, ax * by - ay * bx)
        self.base = _Baseline()
        self.latches = {name: _Latch(hysteresis) for name in self.MACHINE}
        self.t0: float | None = None
        self._last_t = -math.inf
        self._health: dict[str, tuple[float, str]] = {}  # kind -> (until, which probe)

    def _measures(self, feats, spec, x: np.ndarray, y: np.ndarray, gaps) -> dict:
        one_x = max(feats.forward_1x, 1e-300)
        gap_x, gap_y = (float(np.mean(x)), float(np.mean(y))) if gaps is None else gaps
        reverse, harm = harmonic_lines(spec, feats.speed) if feats.speed > 0 else (0.0, 0.0)
        return {
            # the 1X vectors from the amplitude and the phase lag (cmath: no numpy scalars)
            "v1x": cmath.rect(feats.amp_1x_x, -math.radians(feats.phase_1x_x)),
            "v1y": cmath.rect(feats.amp_1x_y, -math.radians(feats.phase_1x_y)),
            "a2x": feats.amp_2x_x,
            "a2y": feats.amp_2x_y,
            "reverse": reverse,
            "reverse_ratio": reverse / one_x,
            "harmonic": harm,
            "harmonic_ratio": harm / one_x,
            "gap_x": gap_x,
            "gap_y": gap_y,
            "speed": feats.speed,
        }

    def _note(self, kind: str, probe: str, t: float) -> None:
        self._health[kind] = (t + self.cfg.health_hold, probe)

    def update(
        self,
        feats,
        spec,
        x: np.ndarray,
        y: np.ndarray,
        whirl: str,
        new_samples: int,
        gap: bool,
        window: float,
        gaps: tuple[float, float] | None = None,
    ) -> Detection:
        """Evaluate every detector on one window and return its statuses and claims.

        Parameters
        ----------
        feats : Features
            The window's features (SI).
        spec : FullSpectrum
            The window's full spectrum (m).
        x, y : ndarray
            The window's X and Y probe readings, oldest first, m.
        whirl : str
            The analyzer's (hysteresis-filtered) whirl state.
        new_samples : int
            Samples new since the previous window (probe health looks at these).
        gap : bool
            A gap in the stream (dropped blocks) since the previous window.
        window : float
            Window length, s (the stream's first sample is ``t_end - window`` at the first call).
        gaps : (float, float), optional
            ``(mean(x), mean(y))``, m, if the caller has them already.
        """
        c = self.cfg
        t = feats.t_end
        if self.t0 is None:
            self.t0 = t - window
        if t < self._last_t:  # the source restarted (time went back): forget held probe faults
            self._health.clear()
        self._last_t = t
        rel = t - self.t0
        end = c.baseline_start + c.baseline_duration
        if not self.base.done and rel > end and not self.base.n:
            # no usable window in the learning time (a gap, a probe fault): learn from now on
            self.t0 = t - c.baseline_start
            rel = c.baseline_start
        m = self._measures(feats, spec, x, y, gaps)
        # -- probe health on the new samples
        k = min(len(x), max(new_samples + 2, 5))
        for probe, v in (("x", x[-k:]), ("y", y[-k:])):
            spike, clip = _probe_faults(v, c, self.min_amplitude)
            if spike:
                self._note("spike", probe, t)
            if clip:
                self._note("clip", probe, t)
        if gap:
            self._note("dropout", "both", t)
        # -- baseline
        b = self.base
        learning_window = c.baseline_start <= rel <= end
        if not b.done and rel > end and b.n:
            b.done = True
        statuses: dict[str, DetectorStatus] = {}
        active: set[str] = set()
        if not b.done:
            if learning_window and not self._health_active(t):
                b.add(m)
            for name in self.MACHINE:
                statuses[name] = DetectorStatus(name, "learning", 0, "learning the baseline")
        elif abs(m["speed"] - b.mean("speed")) > c.baseline_speed_tolerance * b.mean("speed"):
            for name in self.MACHINE:
                statuses[name] = DetectorStatus(
                    name,
                    "off_baseline",
                    0,
                    f"running speed {m['speed']:.4g} Hz, baseline at {b.mean('speed'):.4g} Hz",
                )
        else:
            cand, msgs = self._candidates(m, whirl, t)
            inhibited = self._health_active(t) is not None
            for name in self.MACHINE:
                # frozen while a probe is faulty: its readings say nothing about the machine
                latch = self.latches[name]
                on = latch.on if inhibited else latch.update(cand[name])
                if on:
                    active.add(name)
                statuses[name] = DetectorStatus(
                    name, _ACTIVE_STATE[name] if on else "normal", 1 if on else 0, msgs[name]
                )
        health = self._health_active(t)
        if health:
            kind, probe = health
            hmsg = f"{kind} on probe {probe}; machine claims of this plane inhibited"
            statuses["probe_health"] = DetectorStatus("probe_health", kind, 1, hmsg)
        else:
            statuses["probe_health"] = DetectorStatus("probe_health", "ok", 0, "ok")
        wlevel = {"oil_whip": 2, "none": 0}.get(whirl, 1)
        statuses["whirl"] = DetectorStatus("whirl", whirl, wlevel, whirl)
        claims: list[str] = []
        if health:
            claims.append(f"probe_{health[0]}")
        else:
            for needs, label in CLAIM_RULES:
                if all(n in active for n in needs):
                    claims.append(label)
                    break
            if whirl in WHIRL_CLAIMS:
                claims.append(whirl)
        return Detection(t, tuple(statuses[n] for n in DETECTORS), tuple(claims))

    def _health_active(self, t: float) -> tuple[str, str] | None:
        for kind in PROBE_FAULTS:
            until, probe = self._health.get(kind, (-math.inf, ""))
            if t <= until:
                return kind, probe
        return None

    def _candidates(self, m: dict, whirl: str, t: float) -> tuple[dict, dict]:
        c, b = self.cfg, self.base
        cand, msgs = {}, {}
        # 1X vector: distance from the baseline vector against the acceptance radius
        worst = 0.0
        for key in ("v1x", "v1y"):
            v0 = b.mean(key)
            radius = max(c.vector_radius, c.vector_ratio * abs(v0))
            worst = max(worst, abs(m[key] - v0) / radius)
        cand["vector_1x"] = worst > 1.0
        msgs["vector_1x"] = f"1X vector change {worst:.3g} x the acceptance radius"
        # 2X growth
        grown = False
        ratio = 0.0
        for key in ("a2x", "a2y"):
            a0 = b.mean(key)
            ratio = max(ratio, m[key] / a0 if a0 > 0 else math.inf)
            grown |= m[key] >= c.growth_2x * a0 and m[key] - a0 >= c.growth_2x_min
        cand["growth_2x"] = grown
        msgs["growth_2x"] = f"2X at {ratio:.3g} x baseline"
        # rub: reverse whirl or harmonics in the full spectrum
        d_rev = m["reverse_ratio"] - b.mean("reverse_ratio")
        d_harm = m["harmonic_ratio"] - b.mean("harmonic_ratio")
        rev = d_rev >= c.reverse_delta and m["reverse"] - b.mean("reverse") >= self.min_amplitude
        harm = (
            d_harm >= c.harmonic_delta and m["harmonic"] - b.mean("harmonic") >= self.min_amplitude
        )
        cand["rub"] = (rev or harm) and whirl not in WHIRL_CLAIMS
        msgs["rub"] = f"reverse ratio +{d_rev:.3g}, harmonic ratio +{d_harm:.3g} over baseline"
        # centreline: both probe gaps moved (one alone is that probe's gap drift)
        dx, dy = m["gap_x"] - b.mean("gap_x"), m["gap_y"] - b.mean("gap_y")
        hx, hy = _xy(dx, dy, self._axes)
        shift = math.hypot(hx, hy)
        big, small = max(abs(dx), abs(dy)), min(abs(dx), abs(dy))
        moved = shift >= c.shift_limit
        one_probe = moved and small < c.gap_drift_ratio * big
        if one_probe:
            self._note("gap_drift", "x" if abs(dx) > abs(dy) else "y", t)
        cand["centreline"] = moved and not one_probe
        msgs["centreline"] = f"centreline moved {shift * 1e6:.3g} um"
        return cand, msgs
