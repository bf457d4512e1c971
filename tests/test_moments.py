"""Window moments from run sums (rotor_sim.moments): the plain formulas, theory, and a rolling
window's reports summed run by run equal to the whole window summed at once."""

import numpy as np
import pytest

from rotor_sim.moments import MAX_RUNS, WindowSums, window_moments


def _projection(s: np.ndarray, order: int, phase: np.ndarray) -> complex:
    """The Hann-weighted keyphasor projection, written out: sum w (s - mean s) e^(-i order phase)
    over sum w, with the periodic Hann window w."""
    k = np.arange(len(s))
    w = 0.5 - 0.5 * np.cos(2 * np.pi * k / len(s))
    return complex(np.sum(w * (s - s.mean()) * np.exp(-1j * order * phase)) / np.sum(w))


def test_moments_are_the_hann_weighted_keyphasor_projections():
    """The one-pass sums of window_moments, in no fixed order and with the Hann weight split into
    three phasors, are the projections' plain formula to 1e-12 (rounding); the means are numpy's
    to rounding (1e-14 of the mean magnitude: tens of ulps, both sums round), the extremes
    exactly."""
    rng = np.random.default_rng(6)
    for n in (8, 999, 3000, 10000):
        # a drifting speed (a fractional number of turns) and a 1X, a 2X, an offset and noise
        # in every signal: each vector is well above its rounding
        phase = np.cumsum(rng.uniform(0.05, 0.15, n))

        def signal():
            (a1, a2), (b1, b2) = rng.uniform(0.5, 2.0, 2) * 1e-5, rng.uniform(0, 2 * np.pi, 2)
            return (
                a1 * np.cos(phase - b1)
                + a2 * np.cos(2 * phase - b2)
                + rng.uniform(-3e-5, 3e-5)
                + 1e-7 * rng.standard_normal(n)
            )

        x, y, h, v = signal(), signal(), signal(), signal()
        z, r2 = h + 1j * v, h * h + v * v
        mom = window_moments(x, y, z, np.exp(-1j * phase), r2)
        want = {
            "v1x": 2 * _projection(x, 1, phase),
            "v1y": 2 * _projection(y, 1, phase),
            "v2x": 2 * _projection(x, 2, phase),
            "v2y": 2 * _projection(y, 2, phase),
            "forward_1x": abs(_projection(z, 1, phase)),
            "backward_1x": abs(_projection(z, -1, phase)),
        }
        for name, value in want.items():
            assert abs(getattr(mom, name) - value) <= 1e-12 * abs(value), (n, name)
        for got, s in zip((mom.mean_x, mom.mean_y, mom.mean_h, mom.mean_v), (x, y, h, v)):
            assert abs(got - s.mean()) <= 1e-14 * np.abs(s).mean(), n
        assert (mom.pk_pk_x, mom.pk_pk_y, mom.r2_max) == (np.ptp(x), np.ptp(y), r2.max())
        assert np.isnan(window_moments(x, y, z, np.exp(-1j * phase), None).r2_max)


def test_moments_of_whole_turns_are_the_components():
    """At constant speed over whole turns the Hann-weighted projections have no leakage: a real
    A cos(m phase - b) gives A e^(-i b), an orbit r e^(i phase) + q e^(-i phase) gives forward r
    and backward q (theory, to rounding)."""
    n = 10000
    phase = 2 * np.pi * 37 * np.arange(n) / n  # 37 turns
    x = 3e-5 * np.cos(phase - 0.4) + 1e-6 * np.cos(2 * phase - 2.5) + 5e-5
    y = 2e-5 * np.cos(phase + 1.1) + 4e-6 * np.cos(2 * phase + 0.3) - 1e-5
    z = 2e-5 * np.exp(1j * phase) + 7e-6 * np.exp(-1j * (phase - 0.9)) + (1e-5 - 2e-5j)
    mom = window_moments(x, y, z, np.exp(-1j * phase), None)
    for got, want in (
        (mom.v1x, 3e-5 * np.exp(-0.4j)),
        (mom.v2x, 1e-6 * np.exp(-2.5j)),
        (mom.v1y, 2e-5 * np.exp(1.1j)),
        (mom.v2y, 4e-6 * np.exp(0.3j)),
        (mom.forward_1x, 2e-5),
        (mom.backward_1x, 7e-6),
    ):
        assert abs(got - want) <= 1e-12 * abs(want)


def _columns(rng, n, turns=None):
    """x, y, z, c, r2 of ``n`` samples: a drifting speed, 1X, 2X, offsets and noise."""
    phase = np.cumsum(rng.uniform(0.05, 0.15, n))
    x = (
        2e-5 * np.cos(phase - 0.3)
        + 3e-6 * np.cos(2 * phase)
        + 4e-5
        + 1e-7 * rng.standard_normal(n)
    )
    y = 1e-5 * np.cos(phase + 1.2) + 1e-6 * np.cos(2 * phase + 2) - 2e-5
    z = (x - y) / np.sqrt(2) + 1j * (x + y) / np.sqrt(2)
    return x, y, z, np.exp(-1j * phase), (z * z.conjugate()).real


FIELDS = ("v1x", "v1y", "v2x", "v2y", "forward_1x", "backward_1x")


@pytest.mark.parametrize(
    "n, hop, sizes",
    [
        (1000, 100, [50]),  # the default shape: reports every two blocks, windows on run edges
        (1000, 100, [30]),  # reports every 120 samples: windows start inside a run
        (1000, 100, [7, 130, 1, 64, 250, 3]),  # irregular blocks
        (997, 1, [13]),  # a hop of one sample (a report per block): runs of n / MAX_RUNS samples
        (64, 500, [40, 700, 5]),  # hops longer than the window, a run longer than the window
    ],
)
def test_rolling_sums_are_the_whole_window_summed_at_once(n, hop, sizes):
    """Runs recorded as they enter a ring of n slots, windows at each report: the moments of the
    newest n samples as window_moments gives them (the same formula, other summation order: to
    1e-12 of each vector; means to 1e-14; extremes exactly); at most MAX_RUNS runs + 1 kept."""
    rng = np.random.default_rng(n + hop)
    total = 40 * n + 12 * hop
    cols = _columns(rng, total)
    sums, ring = WindowSums(n, hop), [np.empty(2 * n, dtype=c.dtype) for c in cols]
    g, since, k, checked = 0, 0, 0, 0
    while g < total:
        m = min(sizes[k % len(sizes)], total - g)
        k += 1
        for buf, col in zip(ring, cols):  # the mirrored ring, as RollingWindow keeps it
            for i in range(g, g + m):
                buf[i % n] = buf[i % n + n] = col[i]
        g, since = g + m, since + m
        size = min(g, n)
        start = (g - size) % n
        views = [buf[start : start + size] for buf in ring]
        sums.add(views, m)
        if g < n or since < hop:
            continue
        since = 0
        got = sums.moments(views)
        want = window_moments(*(c[g - n : g] for c in cols[:4]), cols[4][g - n : g])
        # the whole window's sums start at slot 0, the ring's where the window starts
        for name in FIELDS:
            a, b = getattr(got, name), getattr(want, name)
            assert abs(a - b) <= 1e-12 * abs(b), (g, name)
        x, y, z = (c[g - n : g] for c in cols[:3])
        for name, s in zip(("mean_x", "mean_y", "mean_h", "mean_v"), (x, y, z.real, z.imag)):
            assert abs(getattr(got, name) - s.mean()) <= 1e-14 * np.abs(s).mean(), (g, name)
        assert (got.pk_pk_x, got.pk_pk_y, got.r2_max) == (want.pk_pk_x, want.pk_pk_y, want.r2_max)
        assert len(sums._starts) <= MAX_RUNS + 1
        checked += 1
    assert checked >= 10
