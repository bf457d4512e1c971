"""Spectra of probe signals: Hann-windowed FFTs with interpolated peaks.

Amplitudes are in the unit of the signal (m) and corrected for the window:
a pure tone ``A cos(2 pi f t)`` reads ``A`` whatever its position between
bins.  The full spectrum of ``z = x + i y`` separates forward whirl (positive
frequencies, the direction of rotation, counter-clockwise) from backward
whirl: a circular forward orbit of radius ``r`` reads ``r`` at ``+f``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property, lru_cache

import numpy as np
import scipy.fft
from numba import njit

# scipy.fft and numpy.fft are the same pocketfft (identical results); scipy's call costs less.
_fft = scipy.fft.fft


def _direct_fft():
    """In-place forward FFT of a complex vector: scipy's pocketfft without the dispatch layers.

    ``scipy.fft.fft(a, overwrite_x=True)`` ends in ``pypocketfft.c2c(a, (-1,), True, 0, a, 1)``;
    calling that directly skips a dozen Python calls per transform.  It is used only when it gives
    ``scipy.fft.fft``'s bits on a test vector (else scipy.fft.fft is).
    """
    try:
        from scipy.fft._pocketfft import pypocketfft

        def fft_inplace(a: np.ndarray) -> np.ndarray:
            return pypocketfft.c2c(a, (-1,), True, 0, a, 1)

        rng = np.random.default_rng(0)
        for n in (10000, 2048, 7):
            a = rng.standard_normal(n) + 1j * rng.standard_normal(n)
            if not np.array_equal(fft_inplace(a.copy()), scipy.fft.fft(a)):
                raise ValueError("differs")
        return fft_inplace
    except Exception:  # noqa: BLE001 - another scipy: its public call
        return lambda a: _fft(a, overwrite_x=True)


_fft_inplace = _direct_fft()


@lru_cache(maxsize=16)
def _hann(n: int) -> tuple[np.ndarray, float, np.ndarray]:
    w = 0.5 - 0.5 * np.cos(2.0 * math.pi * np.arange(n) / n)
    w.setflags(write=False)
    # as complex too: a complex array times w + 0j is a complex product, the one numpy computes
    # for complex times real anyway (the same values), but without converting w on every call
    wz = w.astype(complex)
    wz.setflags(write=False)
    return w, float(w.sum()), wz


def hann(n: int) -> np.ndarray:
    """Periodic Hann window (exact bin-centred tones, coherent gain 0.5); cached, read-only."""
    return _hann(int(n))[0]


@lru_cache(maxsize=16)
def _bin_frequencies(n: int, sample_rate: float) -> np.ndarray:
    f = np.arange(n // 2 + 1) * (sample_rate / n)
    f.setflags(write=False)  # shared by every spectrum of this length and rate
    return f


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
    return Peak(f0 + (k + delta) * df, float(peak / _hann_response(float(delta))))


def _hann_response(d: float) -> float:
    """:func:`hann_response` of one offset, by the same operations on a float (the same value)."""
    if abs(d) <= 1e-12:
        return 1.0
    return abs(math.sin(math.pi * d) / (math.pi * d) / (1.0 - d * d))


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
        One-sided amplitude spectra of ``x`` and ``y``, m (computed when first asked for: a
        rolling analyzer reads them only for the spectra it publishes).
    halves : (ndarray, ndarray) of complex
        ``Z[k]`` and ``conj(Z[-k])``, ``k = 0 ... n / 2``, of the window-corrected transform
        ``Z`` of ``x + i y``, m: ``X[k] = (Z[k] + conj(Z[-k])) / 2``, ``Y[k] = (Z[k] -
        conj(Z[-k])) / 2i``.
    """

    frequency: np.ndarray
    forward: np.ndarray
    backward: np.ndarray
    halves: tuple[np.ndarray, np.ndarray] = field(repr=False)

    @property
    def df(self) -> float:
        """Frequency resolution (bin spacing), Hz."""
        return float(self.frequency[1] - self.frequency[0])

    @cached_property
    def x(self) -> np.ndarray:
        """One-sided amplitude spectrum of ``x``, m."""
        zp, zm = self.halves
        xs = np.abs(zp + zm)  # 2 |X[k]| / gain: one-sided amplitude
        xs[0] *= 0.5
        return xs

    @cached_property
    def y(self) -> np.ndarray:
        """One-sided amplitude spectrum of ``y``, m."""
        zp, zm = self.halves
        ys = np.abs(zp - zm)
        ys[0] *= 0.5
        return ys

    def normalized_power(self, which: str) -> np.ndarray:
        """The paper's normalised power spectrum (power / its maximum) of ``x`` or ``y``."""
        a = getattr(self, which)
        p = a * a
        m = p.max() if p.size else 0.0
        return p / m if m > 0 else p


@njit(cache=True)
def _windowed(z, mean, wz, out):
    """``out = (z - mean) * wz`` (``wz`` a real window as complex): numpy's values, one pass.

    The complex product by ``w + 0j`` is ``(re w, im w)`` rounded once, however it is evaluated.
    """
    for i in range(z.size):
        out[i] = (z[i] - mean) * wz[i]


@njit(cache=True)
def _halves(z, scale, zm, forward, backward):
    """The two halves of a transform ``z`` scaled by ``scale``, and their magnitudes, in one pass.

    ``z[k] *= scale`` for ``k < zm.size`` (re and im, as numpy multiplies a complex by a real),
    ``zm[k] = conj(scale z[-k])`` (``z[0], z[-1], z[-2], ...``), ``forward = |z[:zm.size]|`` and
    ``backward = |zm|``.  The magnitudes are ``sqrt(re^2 + im^2)``, within two ulps of numpy's
    (SIMD) ``abs`` and five times faster than the C library's ``hypot``; they cannot overflow
    or lose precision to underflow at any displacement (m) a probe reads.  The rest of ``z`` is
    left unscaled: nothing reads it.
    """
    n, nh = z.size, zm.size
    for k in range(nh):
        a = z[k]
        b = z[n - k] if k else a
        pr, pi = a.real * scale, a.imag * scale
        mr, mi = b.real * scale, -(b.imag * scale)
        z[k] = complex(pr, pi)
        zm[k] = complex(mr, mi)
        forward[k] = math.sqrt(pr * pr + pi * pi)
        backward[k] = math.sqrt(mr * mr + mi * mi)


def full_spectrum(
    x: np.ndarray,
    y: np.ndarray,
    sample_rate: float,
    mean: tuple[float, float] | None = None,
    z: np.ndarray | None = None,
) -> FullSpectrum:
    """Window-corrected amplitude spectra of ``x``, ``y`` and ``x + i y`` (means removed).

    One complex FFT gives all three: with ``Z`` the transform of ``x + i y``,
    ``X[k] = (Z[k] + conj(Z[-k])) / 2`` and ``Y[k] = (Z[k] - conj(Z[-k])) / 2i``.
    ``x, y`` should be the horizontal and vertical positions, so that
    positive frequencies are forward whirl.

    Parameters
    ----------
    x, y : ndarray
        Horizontal and vertical positions, m (equal lengths).
    sample_rate : float
        Hz.
    mean : (float, float), optional
        ``(x.mean(), y.mean())`` if the caller has them already, m.
    z : ndarray of complex, optional
        ``x + 1j * y`` if the caller has it.
    """
    n = len(x)
    _, gain, wz = _hann(n)
    mx, my = (x.mean(), y.mean()) if mean is None else mean
    # ((x - mx) + i (y - my)) w, then its transform in place
    buf = np.empty(n, dtype=complex)
    _windowed(x + 1j * y if z is None else z, complex(mx, my), wz, buf)
    z = _fft_inplace(buf)
    # z / gain: numpy divides a complex by a real as (re, im) times 1 / gain; so does this,
    # without the general complex division
    nh = n // 2 + 1
    zm = np.empty(nh, dtype=complex)  # conj(Z[-k]): Z[0], Z[n-1], Z[n-2], ...
    forward, backward = np.empty(nh), np.empty(nh)
    _halves(z, 1.0 / gain, zm, forward, backward)
    freq = _bin_frequencies(n, float(sample_rate))
    return FullSpectrum(freq, forward, backward, (z[:nh], zm))
