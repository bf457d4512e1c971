"""The keyphasor phase rule: rotor_sim.probe.wrap_phase equals Python's float remainder.

``theta % (2 pi)`` (fmod: an exact operation, IEEE 754 section 5.3.1) is the reference; the
compiled rule computes it another way (a two-part 2 pi), so it is checked on the cases where
such tricks fail: exact multiples of 2 pi and their neighbours one ulp either side, large
angles, zero, negative zero and tiny negative angles (which wrap to 0, not to 2 pi).
"""

import math

import numpy as np

from rotor_sim.probe import wrap_phase

TWO_PI = 2.0 * math.pi


def reference(theta: float) -> float:
    ph = theta % TWO_PI
    return 0.0 if ph >= TWO_PI else ph


def test_wrap_phase_is_the_float_remainder_bit_for_bit():
    rng = np.random.default_rng(7)
    multiples = [k * TWO_PI for k in range(0, 200_000, 7)]
    values = (
        list(rng.uniform(0.0, 50.0, 20_000))
        + list(rng.uniform(0.0, 1e7, 20_000))  # about 1.6 million turns: a day at 20 Hz
        + multiples
        + [math.nextafter(v, 0.0) for v in multiples]
        + [math.nextafter(v, math.inf) for v in multiples]
        + [0.0, -0.0, -1e-300, -1e-20, -1e-12, 5e-324, 4.2e8 * TWO_PI, 1e12]
    )
    got = np.array([wrap_phase(v) for v in values])
    want = np.array([reference(v) for v in values])
    assert np.array_equal(got, want)
    assert ((got >= 0.0) & (got < TWO_PI)).all()
