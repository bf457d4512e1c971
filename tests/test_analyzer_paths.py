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
