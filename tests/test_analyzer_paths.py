"""The analyzer's shortcuts give what the plain operations give (decoder, continuity, encoder)."""

import numpy as np
import pytest

from rotor_sim.blocks import ProbeBlock, serialize
from rotor_sim.continuity import StreamContinuity, Verdict, sample_digest
from rotor_sim.msgdecode import MessageDecoder, _all_finite

FS = 10_000.0


def _block(k: int, n: int = 50, frame: str = "rotor_sim/disc_probes", seed: int = 0) -> bytes:
    rng = np.random.default_rng(seed + k)
    t = np.arange(n) / FS
    return serialize(
        ProbeBlock(1_000_000_000 + k * 5_000_000, t, *rng.standard_normal((3, n))), frame
    )


def _fields(b):
    return (b.stamp_ns, b.frame_id, *(a.tobytes() for a in (b.t, b.x, b.y, b.phase)))


def test_blocks_decoded_without_a_copy_are_the_copied_blocks_read_only():
    dec = MessageDecoder()
    for k in range(6):  # two streams, interleaved: each header read once, then cached
        data = _block(k // 2, frame=("rotor_sim/disc_probes", "j")[k % 2])
        view, copied = dec.probe_block(data, copy=False), MessageDecoder().probe_block(data)
        assert _fields(view) == _fields(copied)
        assert not view.points.flags.writeable and copied.points.flags.writeable
    assert len(dec._headers) == 2


def test_all_finite_is_numpys():
    rng = np.random.default_rng(1)
    for bad in (None, np.nan, np.inf, -np.inf):
        rows = rng.standard_normal((7, 4))
        if bad is not None:
            rows[rng.integers(7), rng.integers(4)] = bad
        assert _all_finite(rows) == bool(np.isfinite(rows).all())
    assert _all_finite(np.empty((0, 4)))


def test_sample_digest_follows_the_bits_of_the_samples():
    rng = np.random.default_rng(2)
    x = rng.standard_normal(500)
    rows = np.ascontiguousarray(np.column_stack([x, x, x, x]))
    d = sample_digest(x)
    assert sample_digest(rows[:, 1]) == sample_digest(x.copy()) == d  # any strides
    y = x.copy()
    y[123] = np.nextafter(y[123], 1.0)
    assert sample_digest(y) != d and sample_digest(x[:-1]) != d
    z = np.zeros(3)
    assert sample_digest(z) != sample_digest(-z)  # tobytes() tells them apart too


def _stream():
    """Sample times (ns) of blocks: contiguous, gaps, overlaps, duplicates, restarts."""
    period, n = 1e5, 20
    starts = [0, 20, 40, 40, 70, 85, 85, 100, 10, 30, 30, 50, 50, 20, 120, 121]
    for i, s in enumerate(starts):
        t = 7e9 + (s + np.arange(n if i != 5 else 1)) * period
        yield t, period, b"%d" % (s + (1000 if i == 13 else 0))


def test_check_span_judges_blocks_as_check_does():
    a, b = StreamContinuity(), StreamContinuity()
    verdicts = set()
    for t_ns, period, data in _stream():
        want = a.check(t_ns, period, data)
        got = b.check_span(
            float(t_ns[0]), float(t_ns[-1]), t_ns.size, period, hash(data), lambda: t_ns
        )
        keep = np.ones(t_ns.shape, bool) if got.keep is None else got.keep
        assert (got.verdict, got.missing) == (want.verdict, want.missing)
        assert np.array_equal(keep, want.keep)
        assert a.last_ns == b.last_ns
        verdicts.add(want.verdict)
    assert verdicts == set(Verdict)


@pytest.mark.parametrize("frame_id", ["", "a", "ab", "abc"])
def test_cached_statuses_decode_at_every_alignment(frame_id):
    from rotor_sim import msgencode

    dec = MessageDecoder()
    statuses = [
        (1, "analyzer: journal", "oil_whirl", "/ns/analyzer", (("speed", "100"), ("k", ""))),
        (0, "x", "", "", ()),
        (2, "analyzer: journal rub", "rub", "/ns/analyzer", [("detail", "ü")]),
    ]
    for rotate in range(3):  # the same statuses at other offsets
        sts = statuses[rotate:] + statuses[:rotate]
        data = msgencode.diagnostic_array(5 * 10**9 + rotate, sts, frame_id=frame_id)
        stamp, got = dec.decode_diagnostic_array(data)
        assert stamp == 5 * 10**9 + rotate
        assert [
            (s["level"], s["name"], s["message"], s["hardware_id"], tuple(s["values"].items()))
            for s in got
        ] == [(lv, n, m, h, tuple(v)) for lv, n, m, h, v in sts]


def test_order_vectors_are_numpys_complex_arithmetic():
    """(dot - m swc) / sw and 2 v as numpy computes them, signed zeros and tiny values too."""
    from rotor_sim.analysis import _order_vector, _twice

    rng = np.random.default_rng(3)
    special = [0.0, -0.0, 5e-324, -1e-300, 1.5, -2.25]
    for i in range(20000):
        if i < 3000:
            parts = [special[k] for k in rng.integers(len(special), size=4)]
        else:
            parts = list(rng.standard_normal(4) * 10.0 ** rng.integers(-12, 3, 4))
        dot, m_swc = np.complex128(complex(*parts[:2])), complex(*parts[2:])
        sw = 5000.0 if i % 3 == 0 else float(rng.uniform(1.0, 1e4))
        v = (dot - m_swc) / sw
        for want, got in ((v, _order_vector(dot, m_swc, sw)), (2.0 * v, _twice(complex(v)))):
            assert (
                np.array([want]).view(np.uint64).tolist()
                == np.array([got]).view(np.uint64).tolist()
            )


def test_lags_are_numpys_degrees_and_remainder():
    from rotor_sim.analysis import _lags_deg

    rng = np.random.default_rng(4)
    vs = [complex(a, b) for a, b in rng.standard_normal((500, 2)) * 1e-5]
    vs += [0j, complex(-0.0, 0.0), complex(-1.0, -0.0), complex(-1.0, 0.0), 1j, -1j]
    want = (np.degrees(-np.angle(np.array(vs))) % 360.0).tolist()
    assert (
        np.array(_lags_deg(*vs)).view(np.uint64).tolist()
        == np.array(want).view(np.uint64).tolist()
    )


def test_harmonic_lines_are_those_of_the_spectrum_arrays():
    """The compiled lines equal the plain reading of the spectrum (slices, Python's max)."""
    import math

    from rotor_sim.detectors import _HARMONICS, harmonic_lines
    from rotor_sim.spectrum import full_spectrum

    def plain(spec, speed):
        df, n = spec.df, len(spec.frequency)
        lo = max(1, int(math.ceil(0.05 * speed / df)))
        hi = min(n - 1, int(math.floor(5 * speed / df)))
        reverse = float(spec.backward[lo : hi + 1].max()) if hi >= lo else 0.0
        total = 0.0
        f, b = spec.forward, spec.backward
        for k in (int(round(o * speed / df)) for o in _HARMONICS):
            if 1 <= k < n - 1:
                total += float(max(f[k - 1], f[k], f[k + 1], b[k - 1], b[k], b[k + 1]))
        return reverse, total

    rng = np.random.default_rng(5)
    for n in (16, 1000, 10000):
        spec = full_spectrum(*rng.standard_normal((2, n)), FS)
        for speed in [1e-3, 10.0, 4999.0, 1e5, *rng.uniform(0.1, 6000.0, 100)]:
            assert harmonic_lines(spec, speed) == plain(spec, speed)


def _projection(s: np.ndarray, order: int, phase: np.ndarray) -> complex:
    """The Hann-weighted keyphasor projection, written out: sum w (s - mean s) e^(-i order phase)
    over sum w, with the periodic Hann window w."""
    k = np.arange(len(s))
    w = 0.5 - 0.5 * np.cos(2 * np.pi * k / len(s))
    return complex(np.sum(w * (s - s.mean()) * np.exp(-1j * order * phase)) / np.sum(w))


def test_moments_are_the_hann_weighted_keyphasor_projections():
    """The one-pass sums of _moments, in no fixed order, are the projections' plain formula to
    1e-12 (rounding); the means and extremes are numpy's exactly."""
    from rotor_sim.analysis import _moments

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
        mom = _moments(x, y, z, np.exp(-1j * phase), r2)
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
        assert (mom.mean_x, mom.mean_y, mom.mean_h, mom.mean_v) == (
            x.mean(),
            y.mean(),
            h.mean(),
            v.mean(),
        )
        assert (mom.pk_pk_x, mom.pk_pk_y, mom.r2_max) == (np.ptp(x), np.ptp(y), r2.max())
        assert np.isnan(_moments(x, y, z, np.exp(-1j * phase), None).r2_max)


def test_moments_of_whole_turns_are_the_components():
    """At constant speed over whole turns the Hann-weighted projections have no leakage: a real
    A cos(m phase - b) gives A e^(-i b), an orbit r e^(i phase) + q e^(-i phase) gives forward r
    and backward q (theory, to rounding)."""
    from rotor_sim.analysis import _moments

    n = 10000
    phase = 2 * np.pi * 37 * np.arange(n) / n  # 37 turns
    x = 3e-5 * np.cos(phase - 0.4) + 1e-6 * np.cos(2 * phase - 2.5) + 5e-5
    y = 2e-5 * np.cos(phase + 1.1) + 4e-6 * np.cos(2 * phase + 0.3) - 1e-5
    z = 2e-5 * np.exp(1j * phase) + 7e-6 * np.exp(-1j * (phase - 0.9)) + (1e-5 - 2e-5j)
    mom = _moments(x, y, z, np.exp(-1j * phase), None)
    for got, want in (
        (mom.v1x, 3e-5 * np.exp(-0.4j)),
        (mom.v2x, 1e-6 * np.exp(-2.5j)),
        (mom.v1y, 2e-5 * np.exp(1.1j)),
        (mom.v2y, 4e-6 * np.exp(0.3j)),
        (mom.forward_1x, 2e-5),
        (mom.backward_1x, 7e-6),
    ):
        assert abs(got - want) <= 1e-12 * abs(want)


def test_carrier_is_numpys_complex_exp():
    """_carrier(p) is np.exp(-1j * p) to the bit: phases in [-pi, pi), large ones, zeros, tiny."""
    from numba import njit

    from rotor_sim.analysis import _carrier

    @njit
    def carriers(p):
        out = np.empty(p.size, dtype=np.complex128)
        for i in range(p.size):
            out[i] = _carrier(p[i])
        return out

    rng = np.random.default_rng(9)
    p = np.concatenate(
        [
            rng.uniform(-np.pi, np.pi, 500_000),
            rng.uniform(-1e6, 1e6, 100_000),
            [0.0, -0.0, np.pi, -np.pi, 5e-324, -5e-324, 1e-300, 2 * np.pi, 1e300],
        ]
    )
    got, want = carriers(p), np.exp(-1j * p)
    assert got.view(np.uint64).tolist() == want.view(np.uint64).tolist()


@pytest.mark.parametrize("sizes", [[3, 4, 5, 2, 7], [9], [12, 1, 10, 11]])
def test_samples_written_in_place_read_as_appended(sizes):
    """RollingWindow.advance after writes at write_at + k (mod cap, and + cap): append_rows' views."""
    from rotor_sim.analysis import RollingWindow

    def put_mirrored(row, values, at, cap):
        for i, value in enumerate(values):
            row[(at + i) % cap] = row[(at + i) % cap + cap] = value

    cap, k = 8, 0
    a, b = (
        RollingWindow(cap, {"t": float, "z": complex}),
        RollingWindow(cap, {"t": float, "z": complex}),
    )
    for m in sizes:
        t = np.arange(k, k + m, dtype=float)
        a.append_rows([t[None, :], (t + 1j * t)[None, :]])
        (bt,), (bz,) = b.buffers
        put_mirrored(bt, t, b.write_at, cap)
        put_mirrored(bz, t + 1j * t, b.write_at, cap)
        b.advance(m)
        k += m
        assert a.size == b.size
        for name in ("t", "z"):
            assert np.array_equal(a.view(name), b.view(name))
