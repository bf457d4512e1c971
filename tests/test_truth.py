"""Ground truth from the model state: regimes against classical results, vectors against an
independent fit, and the truth messages against rclpy's own serializer."""

from __future__ import annotations

import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.serialization import deserialize_message

from rotor_sim import model
from rotor_sim import truth as truth_mod
from rotor_sim.cases import resolve_run
from rotor_sim.simulation import RotorSimulation
from rotor_sim.stream import RigStream
from rotor_sim.truth_cdr import diagnostic_array


def _stream(case, bearing, overrides=None):
    cfg = resolve_run(case, bearing, overrides or {})
    sim = RotorSimulation(cfg.params, cfg.bearing, cfg.dt)
    return RigStream(sim, 1, int(round(0.05 / cfg.dt))), cfg.params


def _run(stream, seconds):
    blocks = []
    while stream.time < seconds - 1e-9:
        b = stream.next_block()
        assert b is not None, stream.error
        blocks.append(b)
    return blocks


def test_full_film_bearing_whirls_at_half_speed():
    # The full-film (uncavitated) short bearing has no stability threshold and its whirl
    # frequency ratio is 1/2 (Newkirk & Taylor 1925; Childs 1993, Sec. 3.6): case 2 at its
    # Table speed (100 Hz) settles into a half-frequency whirl.  Tolerance: 0.03 X, the
    # spread of the limit cycle's instantaneous rate over one block.
    s, p = _stream(2, "uncavitated")
    blocks = _run(s, 8.0)
    late = [b.truth for b in blocks[-20:]]
    assert {t.regime for t in late} == {"oil_whirl"}
    ratios = [t.plane("journal")["whirl_frequency"] / t.speed for t in late]
    assert np.median(ratios) == pytest.approx(0.5, abs=0.03)
    assert all(t.plane("journal")["sub_rms"] > truth_mod.SUB_THRESHOLD * p.clearance for t in late)


def test_pi_film_bearing_is_normal_below_and_whips_above_twice_the_critical():
    # Case 4 (pi-film): stable at the Table's 31.8 Hz (Sim 4 of the paper); far above twice
    # the natural frequency sqrt(k/m)/2pi = 61.6 Hz the whirl locks onto it (oil whip,
    # Muszynska 1986).  Tolerance: NATURAL_TOLERANCE, the label's own definition.
    s, p = _stream(4, "cavitated")
    assert {b.truth.regime for b in _run(s, 6.0)[-40:]} == {"normal"}
    s, p = _stream(4, "cavitated", {"speed": 200.0})
    late = [b.truth for b in _run(s, 6.0)[-20:]]
    fn = math.sqrt(p.stiffness / p.mass) / (2 * math.pi)
    assert {t.regime for t in late} == {"oil_whip"}
    assert np.median([t.plane("journal")["whirl_frequency"] for t in late]) == pytest.approx(
        fn, rel=0.05
    )


def test_truth_vectors_equal_an_independent_least_squares_fit():
    # numpy's lstsq on the same window of noise-free states (every sample, not the
    # evaluator's decimated ones): mean, 1X, 2X and 3X both ways.  The probe's 1X phasor is
    # conj(n) A1 + n conj(B1) for a probe along unit vector n; amplitude 0-pk, lag -arg.
    cfg = resolve_run(4, "cavitated", {"unbalance": 3e-5})
    sim = RotorSimulation(cfg.params, cfg.bearing, cfg.dt)
    stream = RigStream(sim, 1, 500)
    t_all, z_all, th_all = [], [], []
    for _ in range(60):  # 3 s
        b = stream.next_block()
        # the disc plane's ideal probe readings give back the model's x, y
        pb = b.planes["disc"]
        x, y = stream.probes["disc"].to_model_axes(pb.x, pb.y)
        t_all.append(pb.times)
        z_all.append(x + 1j * y)
        th_all.append(pb.phase)
    t = np.concatenate(t_all)
    z = np.concatenate(z_all)
    th = np.unwrap(np.concatenate(th_all))
    keep = t > t[-1] - truth_mod.WINDOW
    m = np.stack([np.exp(1j * k * th[keep]) for k in truth_mod.ORDERS], axis=1)
    coef = np.linalg.lstsq(m, z[keep], rcond=None)[0]
    a1, b1 = coef[1], coef[2]
    got = b.truth.plane("disc")
    assert got["forward_1x"] == pytest.approx(abs(a1), rel=2e-3)
    assert got["backward_1x"] == pytest.approx(abs(b1), rel=2e-2, abs=1e-9)
    assert got["mean_y"] == pytest.approx(coef[0].imag, rel=1e-4)
    n = complex(math.sin(math.radians(45.0)), math.cos(math.radians(45.0)))  # the X probe
    ph = n.conjugate() * a1 + n * b1.conjugate()
    assert got["amp_1x_x"] == pytest.approx(abs(ph), rel=2e-3)
    lag = math.degrees(-math.atan2(ph.imag, ph.real)) % 360.0
    assert abs((got["phase_1x_x"] - lag + 180) % 360 - 180) < 0.2


def test_truth_message_is_what_rclpy_serializes():
    values = [("regime", "oil_whirl"), ("speed_hz", repr(100.0)), ("x", "é-unicode")]
    statuses = [
        (1, "truth: regime", "oil_whirl", "rotor_sim/model", values),
        (0, "truth: event a", "rub", "hw", []),
    ]
    ours = diagnostic_array(1_234_567_890_123, statuses)
    msg = deserialize_message(ours, DiagnosticArray)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (1234, 567_890_123)
    assert [s.name for s in msg.status] == ["truth: regime", "truth: event a"]
    assert msg.status[0].level == DiagnosticStatus.WARN
    assert [(kv.key, kv.value) for kv in msg.status[0].values] == values
    # byte-level equality with rclpy's serialize_message, for random statuses: the analyzer
    # node's test of the same writer (rotor_sim.msgencode.diagnostic_array)


def _block_truths_written_out(ev, t, state, theta, omega, block, params, packed):
    """The truths of consecutive blocks as evaluate_blocks made them block by block before
    (numpy scalars for the regime's inputs, keyword Truth), from the same fit values."""
    values = np.empty((len(t) // block, 2, truth_mod._NF))
    truth_mod._truth_blocks(
        ev._ring_t,
        ev._ring_g,
        ev._ring_b,
        ev._ring_zz,
        ev._pos,
        theta,
        t,
        state,
        omega,
        ev._axes,
        block,
        values,
    )
    c, u = params.clearance, params.unbalance
    out = []
    for i, s in enumerate(range(0, len(t), block)):
        e, v = s + block, values[i]
        speed = float(omega[e - 1]) / (2 * math.pi)
        contact = 0.0
        if params.rub_clearance > 0.0:
            forces = np.empty((block, 2))
            model.contact_forces(state[s:e], omega[s:e], packed, forces)
            contact = float(forces[:, 0].max())
        xj, yj = float(state[e - 1, 4]), float(state[e - 1, 5])
        regime = truth_mod.classify(
            contact,
            v[1, 12] / c,
            v[1, 13],
            speed,
            params.natural_frequency,
            v[0, 10] / u if u > 0 else 0.0,
            float(t[e - 1]) >= truth_mod.SETTLE_TIME,
        )
        out.append(
            truth_mod.Truth(
                regime=regime,
                speed=speed,
                eccentricity=math.hypot(xj, yj) / c,
                attitude=math.degrees(math.atan2(xj, -yj)),
                contact_force=contact,
                values=v,
            )
        )
    return out


RUB = {
    "rub_clearance": 3.0e-6,
    "rub_stiffness": 1.0e6,
    "rub_friction": 0.05,
    "rub_radius": 0.02,
    "rub_offset_y": -6.55e-5,
}


@pytest.mark.parametrize(
    "case,bearing,overrides",
    [(2, "uncavitated", {}), (4, "cavitated", RUB), (4, "cavitated", {"speed": 45.0})],
)
def test_block_truths_are_the_per_block_formulas(case, bearing, overrides):
    # evaluate_blocks takes each block's last sample and the regime's inputs out of the arrays
    # once per call: every field of every truth must be what the per-block formulas give
    s, params = _stream(case, bearing, overrides)
    sim, ev, n = s.sim, s.truth, s.samples_per_block
    regimes = set()
    for _ in range(6):  # 3 s in batches of 10 blocks
        p = sim.advance(10 * n, 1)
        assert p.error is None
        ring = (ev._ring_t.copy(), ev._ring_g.copy(), ev._ring_b.copy(), ev._ring_zz.copy())
        mirror = truth_mod.TruthEvaluator(ev.probes, n * sim.dt)
        mirror._ring_t, mirror._ring_g, mirror._ring_b, mirror._ring_zz = ring
        mirror._pos = ev._pos
        got = ev.evaluate_blocks(p.t, p.state, p.theta, p.omega, n, params, sim.packed)
        want = _block_truths_written_out(
            mirror, p.t, p.state, p.theta, p.omega, n, params, sim.packed
        )
        for g, w in zip(got, want, strict=True):
            assert (g.regime, g.speed, g.eccentricity, g.attitude, g.contact_force) == (
                w.regime,
                w.speed,
                w.eccentricity,
                w.attitude,
                w.contact_force,
            )
            assert g.values.tobytes() == w.values.tobytes()
            regimes.add(g.regime)
    # the rub from the first block on; otherwise startup, then the settled regime
    assert regimes == {"rub"} if overrides is RUB else len(regimes) >= 2, regimes
