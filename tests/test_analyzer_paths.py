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


def test_lags_are_numpys_degrees_and_remainder():
    """_lags_deg is np.degrees(-np.angle(v)) % 360 to rounding (the C library's atan2 and
    numpy's SIMD arctan2 may differ in the last bit), in [0, 360), and exact on the axes and
    signed zeros, where both are exact."""
    from rotor_sim.analysis import _lags_deg

    rng = np.random.default_rng(4)
    vs = [complex(a, b) for a, b in rng.standard_normal((500, 2)) * 1e-5]
    got, want = np.array(_lags_deg(*vs)), np.degrees(-np.angle(np.array(vs))) % 360.0
    assert np.all((got >= 0) & (got < 360))
    assert np.all(np.abs((got - want + 180.0) % 360.0 - 180.0) <= 1e-12)
    special = [0j, complex(-0.0, 0.0), complex(-1.0, -0.0), complex(-1.0, 0.0), 1j, -1j, 1 + 0j]
    want = (np.degrees(-np.angle(np.array(special))) % 360.0).tolist()
    assert _lags_deg(*special) == want == [0.0, 180.0, 180.0, 180.0, 270.0, 90.0, 0.0]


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


@pytest.mark.parametrize("first", [True, False])
def test_block_columns_are_the_numpy_expressions_bit_for_bit(first):
    """_block_columns writes what its docstring's numpy expressions give, to the bit: the shaft
    angle from phase steps wrapped by np.mod (steps of every size: within one turn, up to two,
    far beyond), the orbit, r2 and the carrier, at slots i and i + cap of a ring."""
    from rotor_sim.analysis import _block_columns

    rng = np.random.default_rng(11)
    n, cap, at, angle, phase = 600, 1000, 700, 12.5, 0.3
    t = np.arange(n) / FS
    x, y = rng.standard_normal((2, n)) * 1e-5
    steps = np.concatenate(
        [
            rng.uniform(-np.pi, np.pi, 200),
            rng.uniform(-4 * np.pi, 4 * np.pi, 200),
            rng.uniform(-1e3, 1e3, 190),
            [np.pi, -np.pi, 3 * np.pi, -3 * np.pi, 0.0, 2 * np.pi, -2 * np.pi, 1e-300, 5.0, 7.0],
        ]
    )
    p = np.cumsum(steps)
    ax, ay, bx, by = 0.70710678, 0.70710678, -0.70710678, 0.70710678
    axes = (ax, ay, -bx, by, ax * by - ay * bx)
    real, cplx = np.zeros((5, 2 * cap)), np.zeros((2, 2 * cap), dtype=complex)
    last = _block_columns(t, 3.25, x, y, p, first, phase, angle, axes, real, cplx, at, cap)
    prev = np.concatenate([[p[0] if first else phase], p[:-1]])
    u = np.cumsum(np.mod((p - prev) + np.pi, 2 * np.pi) - np.pi) + angle
    h = (by * x - ay * y) / axes[4]
    v = (-bx * x + ax * y) / axes[4]
    want_real = [t + 3.25, u, h * h + v * v, x, y]
    want_cplx = [np.exp(-1j * p), h + 1j * v]
    j = (at + np.arange(n)) % cap
    for got, want in ((real, want_real), (cplx, want_cplx)):
        for row, w in zip(got, want):
            for slots in (j, j + cap):
                assert row[slots].tobytes() == np.asarray(w).tobytes()
    assert last == u[-1]
