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


def _written_out(config, stream, x, y, theta, t, block):
    """The probe model of ProbePair.read_blocks written out term by term in numpy and Python
    floats, in the same order: projection, gap, runout, noise (the pair's draws), then the
    time since each block's start and the phase by the float remainder."""
    from rotor_sim.probe import axis

    ax, ay = axis(config.x_angle)
    bx, by = axis(config.y_angle)
    rp = math.radians(config.runout_phase)
    want = np.empty((len(t), 4))
    want[:, 0] = t - np.repeat(t[::block], block)
    want[:, 1] = x * ax + y * ay
    want[:, 2] = x * bx + y * by
    if config.gap_offset:
        want[:, 1:3] += config.gap_offset
    if config.runout:
        for col, (nx, ny) in ((1, (ax, ay)), (2, (bx, by))):
            at = math.atan2(nx, -ny)
            want[:, col] += [config.runout * math.cos(th - rp - at) for th in theta]
    if config.noise_rms:
        seeds = np.random.SeedSequence(config.seed, spawn_key=(stream,))
        shape = (len(t) // block, 2, block)
        noise = np.random.default_rng(seeds).normal(0.0, config.noise_rms, shape)
        want[:, 1] += noise[:, 0].ravel()
        want[:, 2] += noise[:, 1].ravel()
    want[:, 3] = [reference(th) for th in theta]
    return want


def test_probe_pass_of_planes_together_is_the_probe_model_of_each():
    """read_planes (both planes in one compiled pass, the time and phase columns once) and
    ProbePair.read_blocks (one plane) against the probe model written out, bit for bit: two
    planes of different settings (noise of each pair's own stream, gap, runout), angles
    outside the fast remainder's range, and a non-finite sample flagging only its plane."""
    from rotor_sim.probe import ProbeConfig, ProbePair, read_planes

    rng = np.random.default_rng(3)
    block, blocks = 50, 4
    n = block * blocks
    t = 10.0 + np.arange(n) * 1e-4
    state = rng.normal(0.0, 1e-5, (n, 6))
    theta = rng.uniform(0.0, 3e3, n)
    theta[[3, 70, 150]] = (-1e-13, 2.5e8, 1e9)  # below 0 and beyond the fast range
    configs = (
        ProbeConfig(noise_rms=1e-7, seed=4),
        ProbeConfig(
            x_angle=30.0,
            y_angle=-60.0,
            noise_rms=2e-7,
            gap_offset=1e-3,
            runout=1e-6,
            runout_phase=40.0,
            seed=9,
        ),
    )
    cols = ((0, 2), (4, 5))
    want = [
        _written_out(c, i, state[:, cx], state[:, cy], theta, t, block)
        for i, (c, (cx, cy)) in enumerate(zip(configs, cols))
    ]
    pairs = [ProbePair(c, i) for i, c in enumerate(configs)]
    outs = [np.empty((n, 4)), np.empty((n, 4))]
    xs, ys = [state[:, cx] for cx, _ in cols], [state[:, cy] for _, cy in cols]
    assert read_planes(pairs, xs, ys, theta, t, block, outs) == [True, True]
    assert [o.tobytes() for o in outs] == [w.tobytes() for w in want]
    for i, (c, (cx, cy)) in enumerate(zip(configs, cols)):  # one plane at a time
        out = np.empty((n, 4))
        assert ProbePair(c, i).read_blocks(state[:, cx], state[:, cy], theta, t, block, out)
        assert out.tobytes() == want[i].tobytes()
    bad = state.copy()
    bad[120, 4] = np.nan  # the journal plane's x
    xs = [bad[:, cx] for cx, _ in cols]
    assert read_planes(pairs, xs, ys, theta, t, block, outs) == [True, False]
