"""Ground truth from the model state: regimes against classical results, vectors against an
independent fit, and the truth messages against rclpy's own serializer."""

from __future__ import annotations

import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.serialization import deserialize_message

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
