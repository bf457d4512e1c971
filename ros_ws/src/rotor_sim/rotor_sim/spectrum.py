"""Spectra of probe signals: Hann-windowed FFTs with interpolated peaks.

Amplitudes are in the unit of the signal (m) and corrected for the window:
a pure tone ``A cos(2 pi f t)`` reads ``A`` whatever its position between
bins.  The full spectrum of ``z = x + i y`` separates forward whirl (positive
frequencies, the direction of rotation, counter-clockwise) from backward
whirl: a circular forward orbit of radius ``r`` reads ``r`` at ``+f``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np


@lru_cache(maxsize=16)
def _hann(n: int) -> np.ndarray:
    w = 0.5 - 0.5 * np.cos(2.0 * math.pi * np.arange(n) / n)
    w.setflags(write=False)
    return w


def hann(n: int) -> np.ndarray:
    """Periodic Hann window (exact bin-centred tones, coherent gain 0.5); cached, read-only."""
    return _hann(int(n))


def fft_friendly(x: np.ndarray) -> np.ndarray:
    """The newest samples of ``x`` whose count is a multiple of 2048 (a fast FFT length).

    Records up to 8192 samples are kept whole; longer ones lose at most 2047 of their oldest
    samples, so the transform's length has only small prime factors.
    """
    return x[len(x) % 2048 :] if len(x) > 8192 else x


def hann_response(delta: np.ndarray | float) -> np.ndarray | float:
    """Magnitude of the Hann window's spectrum ``delta`` bins off a tone, normalised to 1 at 0."""
    d = np.asarray(delta, dtype=np.float64)
    out = np.ones_like(d)
    nz = np.abs(d) > 1e-12
    dn = d[nz]
    out[nz] = np.abs(np.sin(math.pi * dn) / (math.pi * dn) / (1.0 - dn * dn))
    return out if out.ndim else float(out)


@dataclass(frozen=True)
class Peak:
    """An interpolated spectral peak: frequency (Hz) and amplitude (signal unit)."""

    frequency: float
    amplitude: float


def interpolate_peak(mag: np.ndarray, k: int, df: float, f0: float = 0.0) -> Peak:
    """Refine the peak at bin ``k`` of a Hann-windowed, gain-corrected magnitude spectrum.

    Uses the exact two-bin ratio of the Hann kernel (Grandke 1983):
    ``alpha = |X[k+-1]| / |X[k]|``, ``delta = +-(2 alpha - 1) / (alpha + 1)``;
    the amplitude is ``|X[k]| / W(delta)``.  Exact for a single tone.
    """
    n = len(mag)
    left = mag[k - 1] if k > 0 else 0.0
    right = mag[k + 1] if k + 1 < n else 0.0
    peak = mag[k]
    if peak <= 0.0:
        return Peak(f0 + k * df, 0.0)
    if right >= left:
        a = right / peak
        delta = (2.0 * a - 1.0) / (a + 1.0)
    else:
        a = left / peak
        delta = -(2.0 * a - 1.0) / (a + 1.0)
    delta = max(-0.5, min(0.5, delta))
    return Peak(f0 + (k + delta) * df, float(peak / hann_response(delta)))


@dataclass(frozen=True)
class FullSpectrum:
    """Amplitude spectra of one window.

    Attributes
    ----------
    frequency : ndarray
        0 ... Nyquist, Hz.
    forward, backward : ndarray
        Full-spectrum amplitude of ``x + i y`` at ``+f`` and ``-f``, m.
    x, y : ndarray
        One-sided amplitude spectra of ``x`` and ``y``, m.
    """

    frequency: np.ndarray
    forward: np.ndarray
    backward: np.ndarray
    x: np.ndarray
    y: np.ndarray

    @property
    def df(self) -> float:
        """Frequency resolution (bin spacing), Hz."""
        return float(self.frequency[1] - self.frequency[0])

    def normalized_power(self, which: str) -> np.ndarray:
        """The paper's normalised power spectrum (power / its maximum) of ``x`` or ``y``."""
        a = getattr(self, which)
        p = a * a
        m = p.max() if p.size else 0.0
        return p / m if m > 0 else p


def full_spectrum(x: np.ndarray, y: np.ndarray, sample_rate: float) -> FullSpectrum:
    """Window-corrected amplitude spectra of ``x``, ``y`` and ``x + i y`` (means removed).

    One complex FFT gives all three: with ``Z`` the transform of ``x + i y``,
    ``X[k] = (Z[k] + conj(Z[-k])) / 2`` and ``Y[k] = (Z[k] - conj(Z[-k])) / 2i``.
    ``x, y`` should be the horizontal and vertical positions, so that
    positive frequencies are forward whirl.
    """
    n = len(x)
    w = hann(n)
    gain = w.sum()
    z = np.fft.fft(((x - x.mean()) + 1j * (y - y.mean())) * w) / gain
    nh = n // 2 + 1
    freq = np.arange(nh) * (sample_rate / n)
    zp = z[:nh]
    zm = np.conj(np.concatenate((z[:1], z[:0:-1]))[:nh])  # conj(Z[-k]): Z[0], Z[n-1], Z[n-2], ...
    fwd = np.abs(zp)
    bwd = np.abs(zm)
    xs = np.abs(zp + zm)  # 2 |X[k]| / gain: one-sided amplitude
    ys = np.abs(zp - zm)
    xs[0] *= 0.5
    ys[0] *= 0.5
    return FullSpectrum(freq, fwd, bwd, xs, ys)


class KeyphasorProjection:
    """Order vectors of signals referenced to the keyphasor: Hann-weighted projections.

    For a real ``A cos(order * phase - beta)`` :meth:`vector` returns ``A exp(-i beta)``; for a
    complex ``r exp(i order phase)`` (``real=False``) it returns ``r``; a negative order projects
    on the backward direction.  Hann-weighted, so it tracks the shaft when the speed varies.
    Several signals of one window share the weighted carriers ``w exp(-i order phase)``, using
    ``sum(w (s - mean s) c) = dot(s, w c) - mean(s) sum(w c)``.

    Parameters
    ----------
    carrier : ndarray of complex
        ``exp(-i phase)`` of the window's keyphasor phase (rad).
    """

    def __init__(self, carrier: np.ndarray) -> None:
        w = hann(len(carrier))
        self._carrier = carrier
        self._sw = float(w.sum())
        self._wc = {1: w * carrier}
        self._swc: dict[int, complex] = {}

    def _weighted(self, order: int) -> tuple[np.ndarray, complex]:
        if order < 0:
            wc, swc = self._weighted(-order)
            return np.conj(wc), swc.conjugate()
        while order not in self._wc:
            top = max(self._wc)
            self._wc[top + 1] = self._wc[top] * self._carrier
        if order not in self._swc:
            self._swc[order] = complex(self._wc[order].sum())
        return self._wc[order], self._swc[order]

    def vector(
        self, signal: np.ndarray, order: int = 1, real: bool = True, mean: complex | None = None
    ) -> complex:
        """The order-``order`` vector of ``signal`` (in its unit); ``mean`` may pass its mean."""
        wc, swc = self._weighted(order)
        m = signal.mean() if mean is None else mean
        v = (np.dot(signal, wc) - m * swc) / self._sw
        return complex(2.0 * v if real else v)
