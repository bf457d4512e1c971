"""Analysis core against signals with known answers, and against the model."""

import dataclasses
import math

import numpy as np
import pytest

from rotor_sim.analysis import (
    AnalysisConfig,
    PlaneAnalyzer,
    StreamEvent,
    WhirlState,
    WindowReport,
    blocks_from_arrays,
    window_features,
)
from rotor_sim.blocks import ProbeBlock
from rotor_sim.cases import resolve_run
from rotor_sim.probe import ProbeConfig, ProbePair
from rotor_sim.simulation import run
from rotor_sim.spectrum import full_spectrum, interpolate_peak

FS = 2000.0


def tvec(seconds=1.0, fs=FS):
    return np.arange(int(round(seconds * fs))) / fs


@pytest.mark.parametrize("f,amp", [(37.3, 2e-5), (100.0, 1e-6), (51.77, 3.3e-4)])
def test_pure_tone_frequency_and_amplitude(f, amp):
    t = tvec()
    x = amp * np.cos(2 * math.pi * f * t + 0.7)
    spec = full_spectrum(x, np.zeros_like(x), FS)
    k = int(np.argmax(spec.x))
    pk = interpolate_peak(spec.x, k, spec.df)
    assert abs(pk.frequency - f) < 0.05 * spec.df  # far better than one 1 Hz bin
    assert pk.amplitude == pytest.approx(amp, rel=0.01)  # window-corrected, within 1 %


def test_forward_and_backward_circular_whirl():
    t = tvec()
    r, f = 5e-6, 23.4
    fwd = full_spectrum(r * np.cos(2 * math.pi * f * t), r * np.sin(2 * math.pi * f * t), FS)
    bwd = full_spectrum(r * np.cos(2 * math.pi * f * t), -r * np.sin(2 * math.pi * f * t), FS)
    kf = int(np.argmax(fwd.forward))
    assert interpolate_peak(fwd.forward, kf, fwd.df).amplitude == pytest.approx(r, rel=0.01)
    away = fwd.frequency > 3.0  # the first bins hold the Hann-weighted mean, not whirl
    assert fwd.backward[away].max() < 1e-3 * r
    kb = int(np.argmax(bwd.backward))
    assert interpolate_peak(bwd.backward, kb, bwd.df).frequency == pytest.approx(f, abs=0.05)
    assert bwd.forward[away].max() < 1e-3 * r


def probe_signals(hx, hy, theta, cfg=ProbeConfig()):
    return ProbePair(cfg).read(hx, hy, theta)


def analyze(t, hx, hy, theta, cfg, probe=ProbeConfig()):
    px, py = probe_signals(hx, hy, theta, probe)
    an = PlaneAnalyzer("p", cfg)
    out = [
        r
        for b in blocks_from_arrays(t, px, py, np.mod(theta, 2 * math.pi), 200)
        for r in an.push(b)
    ]
    return [r for r in out if isinstance(r, WindowReport)], [
        e for e in out if isinstance(e, StreamEvent)
    ]


def test_1x_vector_amplitude_and_phase_against_the_keyphasor():
    # Unbalance response: a forward circle of 8 um whose horizontal component
    # peaks 60 deg of shaft rotation after the keyphasor mark.
    t = tvec(3.0)
    f = 50.0
    theta = 2 * math.pi * f * t
    r, lag = 8e-6, math.radians(60.0)
    hx, hy = r * np.cos(theta - lag), r * np.sin(theta - lag)
    reps, events = analyze(t, hx, hy, theta, AnalysisConfig(update_rate=1.0))
    assert not events
    f1 = reps[-1].features
    assert f1.speed == pytest.approx(50.0, rel=1e-9)
    assert f1.forward_1x == pytest.approx(r, rel=1e-3) and f1.backward_1x < 1e-3 * r
    # X probe axis (sin45, cos45): reading r cos(theta - lag - 45 deg): amplitude r, lag 105 deg
    assert f1.amp_1x_x == pytest.approx(r, rel=1e-3)
    assert f1.phase_1x_x == pytest.approx(105.0, abs=0.1)
    # Y probe axis (-sin45, cos45) = 135 deg from +x: lag 60 + 135 = 195 deg
    assert f1.phase_1x_y == pytest.approx(195.0, abs=0.1)
    assert f1.amp_2x_x < 1e-3 * r
    # sampled peaks fall up to half a sample off the true peak: 1 - cos(pi 50/2000) = 3e-3
    assert f1.pk_pk_x == pytest.approx(2 * r, rel=4e-3)
    assert reps[-1].state == WhirlState.NONE


def test_1x_plus_forward_045x_is_oil_whirl_and_sub_component_is_measured():
    t = tvec(6.0)
    f = 60.0
    theta = 2 * math.pi * f * t
    a1, aw, fw = 2e-6, 6e-6, 0.45 * f
    hx = a1 * np.cos(theta) + aw * np.cos(2 * math.pi * fw * t)
    hy = a1 * np.sin(theta) + aw * np.sin(2 * math.pi * fw * t)
    reps, _ = analyze(t, hx, hy, theta, AnalysisConfig())
    last = reps[-1]
    assert last.features.sub_frequency == pytest.approx(fw, abs=0.05)
    assert last.features.sub_ratio == pytest.approx(0.45, abs=1e-3)
    assert last.features.sub_amplitude == pytest.approx(aw, rel=0.01)
    assert last.features.sub_forward
    assert last.state == WhirlState.OIL_WHIRL
    # hysteresis: the first windows report the candidate before the state follows
    assert reps[0].candidate == WhirlState.OIL_WHIRL and reps[0].state == WhirlState.NONE
    states = [r.state for r in reps]
    assert (
        states.count(WhirlState.OIL_WHIRL) == len(states) - 2
    )  # adopted at the 3rd agreeing window


def test_backward_subsynchronous_is_not_whirl():
    t = tvec(4.0)
    theta = 2 * math.pi * 60.0 * t
    hx = 1e-6 * np.cos(theta) + 6e-6 * np.cos(2 * math.pi * 27.0 * t)
    hy = 1e-6 * np.sin(theta) - 6e-6 * np.sin(2 * math.pi * 27.0 * t)
    reps, _ = analyze(t, hx, hy, theta, AnalysisConfig())
    assert not reps[-1].features.sub_forward
    assert reps[-1].state == WhirlState.SUBSYNCHRONOUS


def test_noise_only_is_none():
    rng = np.random.default_rng(3)
    t = tvec(4.0)
    theta = 2 * math.pi * 40.0 * t
    hx, hy = rng.normal(0, 2e-8, t.size), rng.normal(0, 2e-8, t.size)
    reps, _ = analyze(t, hx, hy, theta, AnalysisConfig())
    assert all(r.state == WhirlState.NONE for r in reps)


def test_whip_locked_at_natural_frequency_above_twice_it():
    t = tvec(4.0)
    fn, frun = 40.0, 100.0
    theta = 2 * math.pi * frun * t
    hx = 1e-6 * np.cos(theta) + 2e-5 * np.cos(2 * math.pi * fn * t)
    hy = 1e-6 * np.sin(theta) + 2e-5 * np.sin(2 * math.pi * fn * t)
    reps, _ = analyze(t, hx, hy, theta, AnalysisConfig(natural_frequency=fn))
    assert reps[-1].state == WhirlState.OIL_WHIP and reps[-1].level == 2


def test_stream_faults_are_reported_and_the_window_restarts():
    an = PlaneAnalyzer("journal", AnalysisConfig(window=0.1, update_rate=10.0))
    n = 100

    def blk(k, rate=1000.0, size=n):
        t = np.arange(size) / rate
        return ProbeBlock(
            int(round(k * n / 1000.0 * 1e9)), t, np.sin(t), np.cos(t), np.zeros(size)
        )

    def ev(b):
        return [e for e in an.push(b) if isinstance(e, StreamEvent)]

    assert ev(blk(0)) == [] and ev(blk(1)) == []
    gap = ev(blk(3))  # block 2 dropped
    assert len(gap) == 1 and "gap" in gap[0].reason and gap[0].level == 1
    dup = ev(blk(3))
    assert "duplicate" in dup[0].reason
    bad = blk(4)
    bad.x[5] = np.nan
    nan = ev(bad)
    assert nan[0].level == 2 and "non-finite" in nan[0].reason
    rate = ev(blk(5, rate=2000.0))
    assert "sample rate changed" in rate[0].reason
    empty = ev(ProbeBlock(0, np.empty(0), np.empty(0), np.empty(0), np.empty(0)))
    assert "empty" in empty[0].reason


def simulate_plane(case, bearing, seconds, plane):
    cfg = resolve_run(case, bearing, {})
    stride = max(1, round(1 / (cfg.dt * 2000)))
    s = run(cfg.params, cfg.bearing, cfg.dt, seconds, stride=stride)
    assert s.error is None
    i, j = (4, 5) if plane == "journal" else (0, 2)
    acfg = AnalysisConfig(
        natural_frequency=cfg.params.natural_frequency, clearance=cfg.params.clearance
    )
    return analyze(s.t, s.state[:, i], s.state[:, j], s.theta, acfg)


def test_simulation_2_uncavitated_journal_is_oil_whirl_at_half_speed():
    # Sec. 3.2 / issue: the short-bearing journal whirls at 0.5 X (100 Hz shaft).
    reps, events = simulate_plane(2, "uncavitated", 15.0, "journal")
    assert not events
    last = reps[-1]
    assert last.state == WhirlState.OIL_WHIRL
    assert last.features.sub_ratio == pytest.approx(0.5, abs=0.02)
    assert last.features.speed == pytest.approx(100.0, rel=1e-9)


def test_unbalance_only_steady_state_reports_none():
    # Simulation 4, cavitated bearing: after the start-up transient the orbit is 1X only.
    reps, _ = simulate_plane(4, "cavitated", 30.0, "disc")
    assert reps[-1].state == WhirlState.NONE
    assert reps[-1].features.sub_amplitude < 0.1 * reps[-1].features.forward_1x


def test_rolling_window_holds_the_newest_samples_in_order():
    """Against the obvious reference (concatenate, keep the tail), for random append sizes."""
    from rotor_sim.analysis import RollingWindow

    rng = np.random.default_rng(3)
    cap = 37
    ring = RollingWindow(cap, {"a": float, "c": complex})
    ref = np.empty(0)
    k = 0
    for m in rng.integers(1, 60, 200):
        v = np.arange(k, k + m, dtype=float)
        k += m
        ring.append(a=v, c=v * 1j)
        ref = np.concatenate((ref, v))[-cap:]
        assert ring.size == len(ref)
        assert np.array_equal(ring.view("a"), ref) and np.array_equal(ring.view("c"), ref * 1j)


# -- the rolling analyzer's shortcuts are exact --------------------------------------------------
def _whirl_signal(seconds, fs, seed=7):
    """Probe readings of a forward 1X orbit plus a sub-synchronous whirl, noise and a gap (m)."""
    t = np.arange(int(round(seconds * fs))) / fs
    rng = np.random.default_rng(seed)
    th = 2 * math.pi * 50.0 * t
    h = 5e-6 * np.cos(th) + 2e-6 * np.cos(0.47 * th + 0.3) + 1e-7 * rng.standard_normal(len(t))
    v = 5e-6 * np.sin(th) + 2e-6 * np.sin(0.47 * th + 0.3) + 1e-7 * rng.standard_normal(len(t))
    a = math.radians(45.0)  # the default probes, 45 deg either side of vertical
    x = 2e-4 + h * math.sin(a) + v * math.cos(a)
    y = 2e-4 + h * math.sin(-a) + v * math.cos(-a)
    return t, x, y, np.mod(th, 2 * math.pi)


@pytest.mark.parametrize("block_samples", [250, 333, 1000, 2600])
def test_rolling_analyzer_equals_window_features(block_samples):
    """Each report equals window_features of its window, to rounding.

    The analyzer computes the per-sample columns once per block (and only when a report needs
    them), sums each sample once as it enters the window (rotor_sim.moments), keeps the probe
    readings as complex, and builds the spectrum in place: the same formulas as the plain
    function, summed in another order.  Rounding is ~1e-16 of the sums' terms; 1e-10 relative
    (1e-18 m absolute: a zero 2X) leaves room for the cancellations in the order vectors.
    Blocks that do not divide the hop test the deferred batches and windows that start inside a
    run.
    """
    cfg = AnalysisConfig(window=0.5, update_rate=8.0, clearance=1e-4, speed=50.0)
    t, x, y, p = _whirl_signal(4.0, FS)
    an = PlaneAnalyzer("p", cfg)
    times, seen, checked = [], 0, 0
    for block in blocks_from_arrays(t, x, y, p, block_samples):
        times.append(block.t + block.stamp_ns * 1e-9)  # the sample times the analyzer keeps
        seen += len(block)
        for item in an.push(block):
            assert isinstance(item, WindowReport), item
            n = an.window_samples
            s = slice(seen - n, seen)
            ref, ref_spec = window_features(
                np.concatenate(times)[s], x[s], y[s], p[s], an.sample_rate, cfg
            )
            for name, want in dataclasses.asdict(ref).items():
                got = getattr(item.features, name)
                assert got == pytest.approx(want, rel=1e-10, abs=1e-18), name
            for name in ("frequency", "forward", "backward", "x", "y"):
                want = getattr(ref_spec, name)
                got = getattr(item.spectrum, name)
                assert np.allclose(got, want, rtol=1e-10, atol=1e-10 * np.abs(want).max())
            checked += 1
    assert checked >= 3


def test_full_spectrum_equals_its_textbook_form():
    """The in-place transform, the lazy x/y spectra and the shared bin frequencies; the
    magnitudes are sqrt(re^2 + im^2): each rounding (squares, sum, root) within half an ulp, so
    within two ulps of numpy's SIMD abs."""
    rng = np.random.default_rng(11)
    for n in (8, 777, 2000):
        x, y = rng.standard_normal(n), rng.standard_normal(n)
        w = 0.5 - 0.5 * np.cos(2.0 * math.pi * np.arange(n) / n)
        z = np.fft.fft(((x - x.mean()) + 1j * (y - y.mean())) * w) / w.sum()
        nh = n // 2 + 1
        zm = np.conj(np.concatenate((z[:1], z[:0:-1]))[:nh])
        spec = full_spectrum(x, y, FS)
        assert np.array_equal(spec.frequency, np.arange(nh) * (FS / n))
        np.testing.assert_array_max_ulp(spec.forward, np.abs(z[:nh]), maxulp=2)
        np.testing.assert_array_max_ulp(spec.backward, np.abs(zm), maxulp=2)
        xs, ys = np.abs(z[:nh] + zm), np.abs(z[:nh] - zm)
        xs[0] *= 0.5
        ys[0] *= 0.5
        assert np.array_equal(spec.x, xs) and np.array_equal(spec.y, ys)


# -- probe blocks: the direct parser reads what the generic decoder reads --------------------------
def test_probe_block_parser_equals_the_generic_decoder():
    """Valid, truncated and corrupted messages: the same block, or the same error."""
    from rotor_sim.blocks import BlockFormatError, serialize
    from rotor_sim.msgdecode import MessageDecoder

    dec = MessageDecoder()

    def outcome(decode):
        def read(data):
            try:
                b = decode(data)
            except BlockFormatError as exc:
                return ("error", str(exc))
            return ("ok", b.stamp_ns, b.frame_id, b.t.tobytes(), b.x.tobytes(), b.phase.tobytes())

        return read

    generic, direct = outcome(dec.decode_probe_block), outcome(dec.probe_block)

    t, x, y, p = _whirl_signal(0.05, FS)
    good = serialize(ProbeBlock(1_234_567_890, t, x, y, p), "rotor_sim/journal_probes")
    rng = np.random.default_rng(5)
    outcomes = set()
    for i in range(400):
        d = bytearray(good)
        if i % 4 == 0:
            d = d[: rng.integers(len(d))]  # truncated
        elif i % 4 == 1:
            d[rng.integers(150)] = rng.integers(256)  # a length, a name, an offset ...
        elif i % 4 == 2:
            d[rng.integers(150)] ^= 1 << int(rng.integers(8))
        else:
            d[rng.integers(len(d))] = 0xFF  # anywhere: NaN samples among others
        a, b = generic(bytes(d)), direct(bytes(d))
        if a[0] == "error":  # the generic decoder's own exceptions carry its message
            assert b[0] == "error" and a[1] in b[1], (i, a, b)
        else:
            assert a == b, i
        outcomes.add(a[0])
    assert outcomes == {"ok", "error"}
    assert direct(good)[0] == "ok" and dec.probe_block(good).points is not None


def test_repeated_block_headers_are_read_as_when_new():
    """The decoder's header cache: blocks of other frames, sizes and stamps, in any order."""
    from rotor_sim.blocks import serialize
    from rotor_sim.msgdecode import MessageDecoder, block_samples

    def fields(b):
        return (
            b.stamp_ns,
            b.frame_id,
            b.t.tobytes(),
            b.x.tobytes(),
            b.y.tobytes(),
            b.phase.tobytes(),
        )

    t, x, y, p = _whirl_signal(0.05, FS)
    msgs = []
    for i, (frame, n) in enumerate(
        [("rotor_sim/disc_probes", 80)] * 2 + [("j", 80), ("j", 3)] * 3
    ):
        block = ProbeBlock(1_000_000 * i + 7, t[:n], x[:n], y[:n], p[:n])
        msgs.append((serialize(block, frame), n))
    msgs.append((msgs[0][0][:-1], 80))  # one byte short: is_dense missing
    cached = MessageDecoder()
    for data, n in msgs:
        try:
            got = fields(cached.probe_block(data))
        except Exception as exc:  # noqa: BLE001 - the same error either way
            got = str(exc)
        try:
            want = fields(MessageDecoder().probe_block(data))
        except Exception as exc:  # noqa: BLE001
            want = str(exc)
        assert got == want
        assert block_samples(data) == n
    assert block_samples(b"") == block_samples(b"\x00\x01\x00\x00" + b"\xff" * 9) == 0


def test_blocks_pushed_in_bursts_give_the_reports_of_blocks_pushed_one_by_one():
    """samples_to_report: a caller that holds blocks until then gets every report, unchanged."""
    t, x, y, p = _whirl_signal(3.0, FS)
    cfg = AnalysisConfig(window=0.5, update_rate=10.0)
    one, burst = PlaneAnalyzer("j", cfg), PlaneAnalyzer("j", cfg)
    a, b, queue, queued = [], [], [], 0
    for blk in blocks_from_arrays(t, x, y, p, block_samples=300):
        a += [i.features for i in one.push(blk) if isinstance(i, WindowReport)]
        queue.append(blk)
        queued += len(blk)
        if queued >= burst.samples_to_report():
            for q in queue:
                b += [i.features for i in burst.push(q) if isinstance(i, WindowReport)]
            queue, queued = [], 0
        assert len(b) == len(a)  # no report waits in the queue
    assert repr(a) == repr(b) and len(a) > 10  # (repr: NaN eccentricity without a clearance)


# -- serialized outputs decode to what was meant ------------------------------------------------
def test_msgencode_messages_decode_with_the_generic_decoder():
    from rotor_sim import msgencode
    from rotor_sim.msgdecode import MessageDecoder

    dec = MessageDecoder()
    assert dec.decode("std_msgs/msg/Float64", msgencode.float64(-2.5e-7)).data == -2.5e-7
    for text in ("", "a", "oil_whirl", "ünï"):
        assert dec.decode("std_msgs/msg/String", msgencode.string(text)).data == text
    statuses = [
        (1, "analyzer: journal", "oil_whirl", "/ns/analyzer", [("speed", "100"), ("k", "")]),
        (0, "x", "", "", []),
        (3, "analyzer: journal claims", "none", "/ns/analyzer", [("detail", "ü")]),
    ]
    data = msgencode.diagnostic_array(12 * 10**9 + 345, statuses)
    stamp, got = dec.decode_diagnostic_array(data)
    assert stamp == 12 * 10**9 + 345
    assert [
        (s["level"], s["name"], s["message"], s["hardware_id"], list(s["values"].items()))
        for s in got
    ] == statuses
    assert msgencode.diagnostic_values({"a": 1.0 / 3.0, "b": float("nan"), "c": True}) == [
        ("a", "0.333333"),
        ("c", "True"),
    ]
