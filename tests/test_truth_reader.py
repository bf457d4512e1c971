"""msgdecode.read_diagnostic_array (the direct DiagnosticArray reader) against the generic decoder.

The reference is mcap-ros2-support's decoder driven by the message definition the bag
carries (rotor_sim.msgdecode).  Every truth and truth/events message of a scenario bag with
events starting and ending must read the same; damaged bytes must be declined (None), so the
caller falls back to the generic decoder and its error.
"""

from __future__ import annotations

import dataclasses

from rotor_sim.bag_reader import BagReader
from rotor_sim.msgdecode import MessageDecoder, read_diagnostic_array, read_status_message
from rotor_sim.msgencode import diagnostic_array
from rotor_sim.rig_bag import write_bag
from rotor_sim.scenario import load
from rotor_sim.simulator_config import SimulatorConfig, scenario_values


def test_reads_what_the_generic_decoder_reads(tmp_path):
    sc = dataclasses.replace(load("probe_faults"), duration=25.0)
    cfg = SimulatorConfig.from_flat(sc.case, sc.bearing, scenario_values(sc), None, sc)
    path, counts = write_bag(cfg, tmp_path / "bag", compression="none")
    assert counts["/truth/events"] >= 2  # edges in the bag: starts and ends
    dec = MessageDecoder()
    seen = 0
    for m in BagReader(path).messages(["/truth", "/truth/events"]):
        assert read_diagnostic_array(m.data) == dec.decode_diagnostic_array(m.data, m.schema)
        seen += 1
    assert seen == counts["/truth"] + counts["/truth/events"]


def test_non_ascii_text_and_empty_arrays():
    statuses = [
        (2, "naïve ∅", "", "hw", [("kéy", "välue"), ("", "")]),
        (0, "b", "m", "", []),
    ]
    data = diagnostic_array(123_456_789_012, statuses, frame_id="f")
    stamp, got = read_diagnostic_array(data)
    assert stamp == 123_456_789_012
    assert [(s["level"], s["name"], s["message"], s["hardware_id"]) for s in got] == [
        (2, "naïve ∅", "", "hw"),
        (0, "b", "m", ""),
    ]
    assert got[0]["values"] == {"kéy": "välue", "": ""}
    assert read_diagnostic_array(diagnostic_array(0, [])) == (0, [])


def test_declines_damaged_bytes():
    data = diagnostic_array(5, [(1, "name", "msg", "hw", [("k", "v")])])
    for cut in range(len(data) - 1):
        got = read_diagnostic_array(data[:cut])
        assert got is None or got[1] != read_diagnostic_array(data)[1]
    assert read_diagnostic_array(b"\x01\x00\x00\x00" + data[4:]) is None  # big-endian CDR
    bad = bytearray(data)
    bad[16] = 0xFF  # the frame id loses its terminating NUL
    assert read_diagnostic_array(bytes(bad)) is None


def test_status_message_reads_one_status_of_the_generic_decode(tmp_path):
    # labels read only each truth message's regime status (msgdecode.read_status_message):
    # it must be the message of the first status of that name in the generic decode
    sc = dataclasses.replace(load("blade_loss"), duration=12.0)
    cfg = SimulatorConfig.from_flat(sc.case, sc.bearing, scenario_values(sc), None, sc)
    path, _ = write_bag(cfg, tmp_path / "bag", compression="none")
    dec = MessageDecoder()
    for m in BagReader(path).messages(["/truth", "/truth/events"]):
        stamp, statuses = dec.decode_diagnostic_array(m.data, m.schema)
        for name in {s["name"] for s in statuses} | {"truth: regime", "absent"}:
            want = next((s["message"] for s in statuses if s["name"] == name), None)
            assert read_status_message(m.data, name) == (stamp, want)
    # a named status after others (their values stepped over), twice: the first one
    data = diagnostic_array(
        7,
        [
            (0, "a", "x", "h", [("k", "v"), ("k2", "v2")]),
            (1, "b", "one", "", []),
            (2, "b", "two", "", []),
        ],
    )
    assert read_status_message(data, "b") == (7, "one")
    assert read_status_message(data, "c") == (7, None)
    for cut in range(len(data) - 1):  # damaged: declined, or not the intact answer
        got = read_status_message(data[:cut], "b")
        assert got is None or got != (7, "one") or cut > data.rindex(b"one")
