"""numtext: compiled fixed-width text equals Python's own ``"%+.9e" % x``, character for character.

The reference is CPython's formatting (correctly rounded, half to even on the exact binary
value, as C's printf).  Covered: random magnitudes over the whole fixed-width range (1e-99 to
1e99, both signs), every power of ten and its neighbouring doubles, values a hair either side of
a rounding boundary (9.9999999995e k), exact ties (which the compiled path must hand back to
Python), zero and negative zero.
"""

from __future__ import annotations

import numpy as np

from rotor_sim import numtext


def formatted(values: np.ndarray) -> bytes:
    buf = np.zeros(len(values) * numtext.WIDTH, np.uint8)
    offsets = np.arange(len(values), dtype=np.int64) * numtext.WIDTH
    numtext.format_into(buf, offsets, values)
    return buf.tobytes()


def reference(values: np.ndarray) -> bytes:
    return "".join("%+.9e" % x for x in values).encode()


def test_random_magnitudes_over_the_whole_range():
    rng = np.random.default_rng(20261215)
    n = 200_000
    v = rng.choice([-1.0, 1.0], n) * 10.0 ** rng.uniform(-99, 99, n)
    v = v[(np.abs(v) >= 1e-99) & (np.abs(v) < 1e99)]
    assert formatted(v) == reference(v)


def test_powers_of_ten_their_neighbours_and_rounding_boundaries():
    v = []
    for k in range(-98, 98):
        p = 10.0**k
        v += [p, np.nextafter(p, 0.0), np.nextafter(p, np.inf), -p]
        # just below and above 9.9999999995 10^k: rounds to 9.999999999 / up to 1.000000000 10^(k+1)
        edge = 9.9999999995 * p
        v += [edge, np.nextafter(edge, 0.0), np.nextafter(edge, np.inf)]
    v = np.array(v)
    v = v[(np.abs(v) >= 1e-99) & (np.abs(v) < 1e99)]
    assert formatted(v) == reference(v)


def test_exact_ties_round_half_to_even_and_zeros():
    # exactly representable values whose 11th significant digit is their last and a 5: true ties
    # (123456789.25 has its tie at the 12th digit, below the 10 printed: no tie)
    ties = [1234567890.5, 1234567891.5, 2.0**33 + 0.5, -9876543212.5, 123456789.25]
    v = np.array(ties + [0.0, -0.0, 1.0, -1.0, 0.1, 0.5, 2.5, 1e-99, 9.99e98, -9.99e98])
    assert formatted(v) == reference(v)
    # the ties are the doubtful ones: the compiled pass leaves them to Python's formatting
    buf = np.zeros(2 * numtext.WIDTH, np.uint8)
    left = numtext.fill(
        buf, np.array([0, 16]), np.array([1234567890.5, 1.25]), numtext._POW_HI, numtext._POW_LO
    )
    assert list(left) == [0]
    assert buf[16:].tobytes() == b"+1.250000000e+00"


def test_a_power_table_entry_is_ten_to_the_k_to_106_bits():
    from fractions import Fraction

    for k in (-90, -17, -1, 0, 1, 22, 23, 60, 109):
        i = k - numtext._K_MIN
        exact = Fraction(10) ** k
        err = abs(Fraction(numtext._POW_HI[i]) + Fraction(numtext._POW_LO[i]) - exact) / exact
        assert err < Fraction(1, 2**104)
