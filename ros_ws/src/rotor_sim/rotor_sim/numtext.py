"""Numbers as fixed-width text, ``"%+.9e" % x`` character for character, compiled (no ROS).

The ground-truth message carries its 32 numbers per block as text (a DiagnosticArray's values
are strings).  Python's ``%`` formatting costs about 0.2 us a number, a tenth of the cost of
a whole offline block; :func:`fill` writes the same characters from compiled code.

How a number is written: ``x = d.ddddddddd e E`` with the ten digits ``N = round(|x| 10^(9-E))``
rounded half to even, as C's printf does on the exact binary value.  The product is taken in
double-double arithmetic (Dekker's exact product of ``|x|`` with the high part of ``10^(9-E)``,
plus ``|x|`` times its low part; the table holds ``10^k`` to 106 bits), so ``|x| 10^(9-E)`` is
known to about 1e-15 absolute, against the 0.5 the rounding compares with.  A number whose
product lies within :data:`_TIE_MARGIN` of a rounding boundary (an exact tie among them) is
left to Python's own formatting: :func:`fill` returns their indices and the caller prints them
with ``%`` (tested on a million numbers, ties and powers of ten included).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
from numba import njit

#: The format this module writes (and hands to Python for the doubtful numbers).
FORMAT = "%+.9e"
#: Characters of one ``%+.9e`` number with a two-digit exponent: sign, d, '.', 9 digits, 'e',
#: exponent sign, 2 digits.
WIDTH = 16
#: Decimal exponents the table covers: every number the fixed width prints (1e-99 <= |x| < 1e99)
#: needs 10^k for k = 9 - E, E in [-99, 98].
_K_MIN, _K_MAX = 9 - 98 - 1, 9 + 99 + 1
#: Distance from a rounding boundary (in units of the last digit) below which the compiled
#: product is not trusted and Python formats the number (the product's error is ~1e-15).
_TIE_MARGIN = 1e-9


def _power_table() -> tuple[np.ndarray, np.ndarray]:
    """``10^k = hi + lo`` (double-double, exact to ~2^-106 relative) for k in [_K_MIN, _K_MAX]."""
    hi, lo = [], []
    for k in range(_K_MIN, _K_MAX + 1):
        exact = Fraction(10) ** k
        h = float(exact)
        hi.append(h)
        lo.append(float(exact - Fraction(h)))
    return np.array(hi), np.array(lo)


_POW_HI, _POW_LO = _power_table()
_SPLIT = 134217729.0  # 2^27 + 1: Dekker's splitter for float64


@njit(cache=True, inline="always")
def _scaled(a, k, hi, lo):
    """``(integer part, fraction)`` of ``a 10^k`` in double-double arithmetic (a > 0)."""
    b = hi[k - _K_MIN]
    p = a * b
    # Dekker's TwoProduct: p + e == a * b exactly
    c = _SPLIT * a
    ah = c - (c - a)
    al = a - ah
    c = _SPLIT * b
    bh = c - (c - b)
    bl = b - bh
    e = ((ah * bh - p) + ah * bl + al * bh) + al * bl
    whole = math.floor(p)
    return whole, (p - whole) + (e + a * lo[k - _K_MIN])


@njit(cache=True)
def fill(out, offsets, values, hi, lo):
    """Write ``"%+.9e" % values[i]`` into ``out[offsets[i]:offsets[i] + WIDTH]`` (uint8).

    ``values`` must print in the fixed width: 1e-99 <= |x| < 1e99, or 0.  Returns the indices
    of the values left unwritten because they lie too close to a rounding boundary.
    """
    doubtful = []
    for i in range(values.shape[0]):
        x = values[i]
        o = offsets[i]
        out[o] = 45 if math.copysign(1.0, x) < 0.0 else 43  # '-' / '+' (-0.0 is '-', as in C)
        a = abs(x)
        if a == 0.0:
            n = 0
            ex = 0
        else:
            ex = int(math.floor(math.log10(a)))
            ok = True
            for _ in range(3):  # log10 may miss the exponent by one near a power of ten
                whole, frac = _scaled(a, 9 - ex, hi, lo)
                # frac is within a few ulps of [0, 1): the nearest integer is whole or whole + 1
                if abs(frac - 0.5) < _TIE_MARGIN:
                    ok = False
                    break
                n = int(whole) + (1 if frac > 0.5 else 0)
                if n >= 10_000_000_000:
                    ex += 1
                elif n < 1_000_000_000:
                    ex -= 1
                else:
                    break
            if not ok or not 1_000_000_000 <= n < 10_000_000_000:
                doubtful.append(i)
                continue
        for j in range(11, 2, -1):  # the nine decimals, right to left
            out[o + j] = 48 + n % 10
            n //= 10
        out[o + 1] = 48 + n
        out[o + 2] = 46  # '.'
        out[o + 12] = 101  # 'e'
        out[o + 13] = 45 if ex < 0 else 43
        ae = abs(ex)
        out[o + 14] = 48 + ae // 10
        out[o + 15] = 48 + ae % 10
    return doubtful


def format_into(buffer: np.ndarray, offsets: np.ndarray, values: np.ndarray) -> None:
    """Write each of ``values`` as ``"%+.9e"`` (16 characters) at its offset of ``buffer``.

    Parameters
    ----------
    buffer : ndarray of uint8
        Written in place.
    offsets : ndarray of int64
        Where each number's 16 characters start.
    values : ndarray of float64
        Each 0 or of magnitude in [1e-99, 1e99) (the fixed width's range).
    """
    for i in fill(buffer, offsets, values, _POW_HI, _POW_LO):
        o = offsets[i]
        buffer[o : o + WIDTH] = np.frombuffer((FORMAT % values[i]).encode(), np.uint8)
