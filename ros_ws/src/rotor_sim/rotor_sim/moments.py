"""Window moments of a probe plane from sums over runs of samples (no ROS).

The features of a window besides its spectrum -- mean readings and centreline, peak-to-peak,
the 1X and 2X vectors and the forward/backward 1X of the orbit -- are sums over the window's
samples, most of them weighted by its Hann window.  A rolling window moves by one hop per report
(a tenth of it by default), so summing the whole window again at every report sums each sample
ten times.  Instead, each run of samples is summed once, when it enters the window, and a report
adds the sums of the runs it holds (:class:`WindowSums`).

That needs the Hann weight of a sample to be known before the window it falls in is: with ``N``
the window length and ``n = j - s (mod N)`` a sample's place in a window starting at ring slot
``s``, the periodic Hann weight is

    w_n = 1/2 - 1/2 cos(2 pi n / N) = 1/2 - 1/4 e_j conj(e_s) - 1/4 conj(e_j) e_s,

with ``e_j = exp(2 pi i j / N)`` of the sample's ring slot ``j``.  So a run keeps, for each
quantity ``q`` summed, ``sum q``, ``sum q e_j`` and ``sum q conj(e_j)``, and a window combines
them with its own ``e_s``.  Nothing is subtracted as the window moves:
a window is a whole number of runs plus, where its start falls inside a run, that run's part
summed again from the samples, so no rounding accumulates over hours of streaming.

Quantities summed (``c = exp(-i phase)`` the keyphasor carrier, ``z = h + i v`` the orbit):
``c``, ``c^2``, ``x c``, ``x c^2``, ``y c``, ``y c^2``, ``z c`` and ``z conj(c)``; besides them,
``sum x``, ``sum y``, ``sum h``, ``sum v`` and the extremes of ``x``, ``y`` and ``h^2 + v^2``.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
from numba import njit

from .spectrum import _hann

#: Rows of a run's complex sums: the quantities, in this order.
PROJECTED = ("c", "c2", "xc", "xc2", "yc", "yc2", "zc", "zcc")
#: Entries of a run's real sums: sums, then extremes.
REAL = ("sum_x", "sum_y", "sum_h", "sum_v", "max_x", "min_x", "max_y", "min_y", "max_r2")
#: Most runs a window is made of (:class:`WindowSums`), besides the part of one summed again.
MAX_RUNS = 16


@dataclass(frozen=True)
class Moments:
    """What the features of a window take from its samples besides the spectrum (SI).

    Attributes
    ----------
    mean_x, mean_y : float
        Mean probe readings, m.
    mean_h, mean_v : float
        Mean horizontal and vertical position (the centreline), m.
    v1x, v1y, v2x, v2y : complex
        1X and 2X vectors of the probes: for a reading ``A cos(k phase - b)``, ``A e^(-i b)``
        (the Hann-weighted keyphasor projection of order ``k``), m.
    forward_1x, backward_1x : float
        Forward and backward 1X amplitude of the orbit ``h + i v``, m.
    pk_pk_x, pk_pk_y : float
        Peak-to-peak probe readings, m.
    r2_max : float
        Largest ``h^2 + v^2``, m^2.
    """

    mean_x: float
    mean_y: float
    mean_h: float
    mean_v: float
    v1x: complex
    v1y: complex
    v2x: complex
    v2y: complex
    forward_1x: float
    backward_1x: float
    pk_pk_x: float
    pk_pk_y: float
    r2_max: float


@lru_cache(maxsize=16)
def slot_phasors(n: int) -> np.ndarray:
    """``exp(2 pi i j / n)`` for the ring slots ``j = 0 ... n-1`` (cached, read-only)."""
    e = np.exp(2j * math.pi * np.arange(n) / n)
    e.setflags(write=False)
    return e


@njit(cache=True, inline="always")
def _accumulate(acc, qr, qi, er, ei):
    """``acc`` (``sum q``, ``sum q re(e)``, ``sum q im(e)``, re and im parts) plus one term."""
    a0, a1, b0, b1, c0, c1 = acc
    return (a0 + qr, a1 + qi, b0 + qr * er, b1 + qi * er, c0 + qr * ei, c1 + qi * ei)


@njit(cache=True, inline="always")
def _store(cs, k, acc):
    """Row ``k`` of a run's complex sums from ``acc``: ``sum q``, ``sum q e = B + iC`` and
    ``sum q conj(e) = B - iC``, with ``B = sum q re(e)`` and ``C = sum q im(e)``."""
    a0, a1, b0, b1, c0, c1 = acc
    cs[k, 0] = complex(a0, a1)
    cs[k, 1] = complex(b0 - c1, b1 + c0)
    cs[k, 2] = complex(b0 + c1, b1 - c0)


# reassoc lets LLVM reorder each sum and contract fuses multiply-adds: both change rounding only
# (each sum is good to ~1e-16 of the sum of its terms' magnitudes either way).  Accumulators are
# tuples, so they stay in registers, and the quantities go in four passes of two: 48 accumulators
# at once spill out of the registers (three times slower).
@njit(cache=True, fastmath={"reassoc", "contract"})
def _run_sums(x, y, z, c, r2, lo, hi, e, j0, cs, rs):
    """Fill ``cs`` (8, 3) complex and ``rs`` (9,) float with the sums of samples ``lo:hi``.

    ``cs[k]`` holds ``sum q``, ``sum q e_j`` and ``sum q conj(e_j)`` of quantity ``k`` of
    :data:`PROJECTED`, ``rs`` the entries of :data:`REAL`; ``e`` is :func:`slot_phasors` of the
    window length and ``j0`` the ring slot of sample ``lo`` (the next ones take the next slots).
    """
    n_slots = e.size
    zero = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for part in range(4):
        p = q = zero
        j = j0
        for i in range(lo, hi):
            er, ei = e[j].real, e[j].imag
            j = j + 1 if j + 1 < n_slots else 0
            cr, ci = c[i].real, c[i].imag
            c2r, c2i = cr * cr - ci * ci, 2.0 * cr * ci
            if part == 0:  # c, c^2
                p = _accumulate(p, cr, ci, er, ei)
                q = _accumulate(q, c2r, c2i, er, ei)
            elif part < 3:  # x c, x c^2 (part 1); y c, y c^2 (part 2)
                s = x[i] if part == 1 else y[i]
                p = _accumulate(p, s * cr, s * ci, er, ei)
                q = _accumulate(q, s * c2r, s * c2i, er, ei)
            else:  # z c, z conj(c)
                h, v = z[i].real, z[i].imag
                p = _accumulate(p, h * cr - v * ci, h * ci + v * cr, er, ei)
                q = _accumulate(q, h * cr + v * ci, v * cr - h * ci, er, ei)
        _store(cs, 2 * part, p)
        _store(cs, 2 * part + 1, q)
    sx = sy = sh = sv = 0.0
    hx, lx, hy, ly, hr = x[lo], x[lo], y[lo], y[lo], r2[lo]
    for i in range(lo, hi):
        sx += x[i]
        sy += y[i]
        sh += z[i].real
        sv += z[i].imag
        hx = max(hx, x[i])
        lx = min(lx, x[i])
        hy = max(hy, y[i])
        ly = min(ly, y[i])
        hr = max(hr, r2[i])
    rs[0], rs[1], rs[2], rs[3] = sx, sy, sh, sv
    rs[4], rs[5], rs[6], rs[7], rs[8] = hx, lx, hy, ly, hr


@njit(cache=True)
def _moments(cs, rs, first, count, head_cs, head_rs, head, n, es, sw):
    """The :class:`Moments` fields (a tuple) of a window of ``n`` samples starting at the slot
    of phasor ``es``: the sums of runs ``first, first + 1, ...`` (``count`` of them, modulo
    ``len(cs)``) of a run store, after the window's head sums when ``head``; ``sw`` is the
    window's sum of Hann weights.  Order vectors are ``sum w (s - mean s) c^k / sum w`` (twice
    that for real signals).
    """
    size = cs.shape[0]
    if head:
        tc, tr, k0 = head_cs.copy(), head_rs.copy(), 0
    else:  # the window starts with a run
        tc, tr, k0 = cs[first % size].copy(), rs[first % size].copy(), 1
    for k in range(k0, count):
        r = (first + k) % size
        tc += cs[r]
        for m in range(4):
            tr[m] += rs[r, m]
        tr[4] = max(tr[4], rs[r, 4])
        tr[5] = min(tr[5], rs[r, 5])
        tr[6] = max(tr[6], rs[r, 6])
        tr[7] = min(tr[7], rs[r, 7])
        tr[8] = max(tr[8], rs[r, 8])
    # the Hann-weighted sums (module notes)
    w = 0.5 * tc[:, 0] - 0.25 * es.conjugate() * tc[:, 1] - 0.25 * es * tc[:, 2]
    s1, s2, x1, x2, y1, y2, zf, zb = w[0], w[1], w[2], w[3], w[4], w[5], w[6], w[7]
    mx, my, mh, mv = tr[0] / n, tr[1] / n, tr[2] / n, tr[3] / n
    zm = complex(mh, mv)
    # sum w (s - mean s) c^k = sum(s w c^k) - mean(s) sum(w c^k); the orbit against the backward
    # carrier conj(c), whose weighted sum is conj(s1)
    return (
        mx,
        my,
        mh,
        mv,
        2.0 * (x1 - mx * s1) / sw,
        2.0 * (y1 - my * s1) / sw,
        2.0 * (x2 - mx * s2) / sw,
        2.0 * (y2 - my * s2) / sw,
        abs(zf - zm * s1) / sw,
        abs(zb - zm * s1.conjugate()) / sw,
        tr[4] - tr[5],
        tr[6] - tr[7],
        tr[8],
    )


def window_moments(
    x: np.ndarray, y: np.ndarray, z: np.ndarray, carrier: np.ndarray, r2: np.ndarray | None
) -> Moments:
    """The :class:`Moments` of one whole window (one run from slot 0).

    Parameters
    ----------
    x, y : ndarray of float
        Probe readings, m.
    z : ndarray of complex
        The orbit ``h + i v`` (horizontal + i vertical position), m.
    carrier : ndarray of complex
        ``exp(-i phase)`` of the keyphasor phase.
    r2 : ndarray or None
        ``h^2 + v^2``, m^2; None when not needed (no clearance: ``r2_max`` is NaN).
    """
    n = len(carrier)
    columns = (x, y, z, carrier, x if r2 is None else r2)  # x: a stand-in, its r2_max dropped
    sums = WindowSums(n, n)
    sums.add(columns, n)
    m = sums.moments(columns)
    return m if r2 is not None else replace(m, r2_max=float("nan"))


class WindowSums:
    """Run sums of a rolling window's samples, for the :class:`Moments` of each report.

    Samples are counted from the window's creation (``0, 1, ...``); sample ``g`` sits in ring
    slot ``g % n``.  :meth:`add` records the sums of samples just written; :meth:`moments` adds
    those of the runs inside the newest ``n`` samples and sums again the part of a run the
    window's start cuts.

    Parameters
    ----------
    n : int
        Window length, samples (the ring's capacity).
    hop : int
        Samples between reports: a long run is recorded in pieces of this many (at least
        :data:`MAX_RUNS`-th of the window), ending at its end, so that the windows of the
        following reports start on a piece's boundary.
    """

    def __init__(self, n: int, hop: int) -> None:
        # with tiny hops, pieces of a hop would make a report add thousands of runs: a window
        # then starts inside a piece and that piece's part is summed again (a few per cent of it)
        self.n, self.piece = n, max(1, hop, -(-n // MAX_RUNS))
        self.slots = slot_phasors(n)
        self.sw = float(_hann(n)[1])
        self.written = 0
        # the store of run sums, a ring of MAX_RUNS + 2 (a window's runs, and one more while a
        # report's samples are added); _starts holds each stored run's first sample, oldest
        # first, and _oldest where the oldest one is stored
        size = MAX_RUNS + 2
        self._cs = np.empty((size, len(PROJECTED), 3), dtype=complex)
        self._rs = np.empty((size, len(REAL)))
        self._head = (np.empty((len(PROJECTED), 3), dtype=complex), np.empty(len(REAL)))
        self._starts: deque[int] = deque()
        self._oldest = 0

    def add(self, columns, m: int) -> None:
        """Record the ``m`` samples just written; ``columns`` are the ring's views
        ``(x, y, z, c, r2)``, oldest first, ending with them."""
        end = self.written + m
        first = max(self.written, end - self.n)  # older ones are already overwritten
        starts, piece = self._starts, self.piece
        if starts and starts[-1] >= end - self.n and self.written - starts[-1] < piece:
            # the newest run is short: summed again with these samples, so that every run but
            # the newest holds at least a piece (a window, at most MAX_RUNS + 1 runs)
            first = starts.pop()
        self._drop_before(end - self.n)
        size = len(columns[0])
        # pieces ending at end, end - piece, ...; the first one takes the remainder
        k = max(1, (end - first) // piece)
        bounds = [first] + [end - i * piece for i in range(k - 1, 0, -1)] + [end]
        for a, b in zip(bounds[:-1], bounds[1:]):
            at = (self._oldest + len(starts)) % len(self._cs)
            _run_sums(
                *columns, size - (end - a), size - (end - b), self.slots, a % self.n,
                self._cs[at], self._rs[at],
            )  # fmt: skip
            starts.append(a)
        self.written = end

    def _drop_before(self, start: int) -> None:
        starts = self._starts
        while starts and starts[0] < start:
            starts.popleft()
            self._oldest = (self._oldest + 1) % len(self._cs)

    def moments(self, columns) -> Moments:
        """The :class:`Moments` of the newest ``n`` samples (the ring must be full); ``columns``
        as for :meth:`add`."""
        start = self.written - self.n
        self._drop_before(start)
        starts = self._starts
        head = starts[0] - start if starts else self.n
        hc, hr = self._head
        if head > 0:  # the samples before the first whole run: summed again
            _run_sums(*columns, 0, head, self.slots, start % self.n, hc, hr)
        return Moments(
            *_moments(
                self._cs, self._rs, self._oldest, len(starts), hc, hr, head > 0, self.n,
                self.slots[start % self.n], self.sw,
            )
        )  # fmt: skip
