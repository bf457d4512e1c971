"""Recorder and player end to end: bag contents, rosbags compatibility, replay into the analyzer, SIGKILL."""

import json
import signal
import time

import pytest
from rclpy.serialization import deserialize_message
from rosbags.highlevel import AnyReader
from std_msgs.msg import String

from mcap_bytes import verify_bag
from rosgraph import NodeProcess, spin_until, unique_ns
from rotor_sim import bag


def test_record_then_replay_into_the_analyzer(ros_node, tmp_path, cli):
    ns = unique_ns("rectest")
    out = tmp_path / "bag"
    rec = NodeProcess("recorder", "-p", f"output:={out}", "-r", f"__ns:={ns}")
    an = NodeProcess("analyzer", "-p", "case:=2", "-r", f"__ns:={ns}")
    sim = NodeProcess(
        "simulator",
        "-p",
        "case:=2",
        "-p",
        "time_scale:=4.0",
        "-p",
        "duration:=6.0",
        "-p",
        "wait_for_subscribers:=2",
        "-r",
        f"__ns:={ns}",
    )
    live_states = []
    live_sub = ros_node.create_subscription(
        String, f"{ns}/analysis/journal/state", live_states.append, 1000
    )
    try:
        assert sim.wait(90) == 0, sim.stderr
        # on a loaded machine the analyzer may still be working through its queue: let it finish
        spin_until(ros_node, lambda: live_states and live_states[-1].data == "oil_whirl", 60)
        spin_until(ros_node, lambda: False, 1.0)
        ros_node.destroy_subscription(live_sub)
        assert an.stop(signal.SIGINT) == 0
        assert rec.stop(signal.SIGTERM) == 0, rec.stderr
    finally:
        for p in (sim, an, rec):
            p.stop()
    assert "Traceback" not in rec.stderr
    info = bag.info(out)
    blocks = {p: info["topics"][f"{ns}/probes/{p}"]["count"] for p in ("disc", "journal")}
    assert blocks == {
        "disc": 120,
        "journal": 120,
    }  # 6 s x 20 blocks/s: every block the simulator sent
    for p in ("disc", "journal"):
        s = info["probe_streams"][f"{ns}/probes/{p}"]
        assert (
            s["from_s"] == 0.0
            and s["gaps"] == []
            and s["duplicates"] == 0
            and s["samples"] == 60000
        )
    # /clock is not part of the wait_for_subscribers handshake: its first ticks may precede the match
    assert (
        info["topics"]["/diagnostics"]["count"] > 0
        and 100 < info["topics"]["/clock"]["count"] <= 120
    )
    # an independent reader agrees, message by message
    n = {}
    with AnyReader([out]) as r:
        for con, _ts, raw in r.messages():
            r.deserialize(raw, con.msgtype)
            n[con.topic] = n.get(con.topic, 0) + 1
    assert n == {k: v["count"] for k, v in info["topics"].items()}
    live = [
        deserialize_message(m.data, String).data
        for m in bag.iter_messages(out, [f"{ns}/analysis/journal/state"])
    ]
    assert live[-1] == "oil_whirl"
    # offline analysis of the bag (natural frequency from the recorded simulator diagnostics)
    r = cli("analyze", str(out), "--summary", "--update-rate", "10")
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["planes"]["journal"]["final_state"] == "oil_whirl"
    assert rep["config"]["natural_frequency"] == pytest.approx(259.9, abs=0.05)

    # replay the probe topics into a fresh analyzer: it reports what the live one did
    states = []
    sub = ros_node.create_subscription(String, f"{ns}/analysis/journal/state", states.append, 1000)
    an2 = NodeProcess("analyzer", "-p", "case:=2", "-r", f"__ns:={ns}")
    play = NodeProcess(
        "player",
        "-p",
        f"bag:={out}",
        "-p",
        "rate:=2.0",
        "-p",
        "delay:=3.0",
        "-p",
        f"topics:=[{ns}/probes/disc,{ns}/probes/journal]",
    )
    try:
        assert spin_until(ros_node, lambda: play.proc.poll() is not None, 60)
        assert play.wait(10) == 0, play.stderr
        spin_until(ros_node, lambda: False, 1.0)
    finally:
        play.stop()
        an2.stop()
        ros_node.destroy_subscription(sub)
    replayed = [m.data for m in states]
    # the same final state, through the same states (the first reports may precede the test's match)
    assert replayed and replayed[-1] == live[-1]
    assert set(replayed) <= set(live)
    assert len(replayed) >= 0.6 * len(live)


def test_sigkill_leaves_a_readable_bag_and_repair_completes_it(ros_node, tmp_path, cli):
    ns = unique_ns("killtest")
    out = tmp_path / "bag"
    rec = NodeProcess(
        "recorder",
        "-p",
        f"output:={out}",
        "-p",
        "chunk_size:=65536",
        "-p",
        "topics:=[probes/*]",
        "-r",
        f"__ns:={ns}",
    )
    sim = NodeProcess(
        "simulator",
        "-p",
        "case:=2",
        "-p",
        "time_scale:=2.0",
        "-p",
        "wait_for_subscribers:=1",
        "-r",
        f"__ns:={ns}",
    )
    try:
        time.sleep(6.0)
        rec.stop(signal.SIGKILL)
    finally:
        sim.stop()
        rec.stop()
    assert not (out / "metadata.yaml").exists()  # it never finished
    r = cli("bag", "info", str(out))
    assert r.returncode == 1, r.stderr  # a damaged bag: reported, and the readable part summarised
    assert "unfinished" in r.stderr and "Traceback" not in r.stderr
    info = json.loads(r.stdout)
    assert not info["integrity"]["ok"] and not info["integrity"]["files"][0]["complete"]
    n = info["topics"][f"{ns}/probes/disc"]["count"]
    assert n > 10
    assert info["probe_streams"][f"{ns}/probes/disc"]["gaps"] == []
    r = cli("bag", "repair", str(out), "--out", str(tmp_path / "fixed"))
    assert r.returncode == 0, r.stderr
    with AnyReader([tmp_path / "fixed"]) as rd:
        assert sum(1 for c, _, _ in rd.messages() if c.topic == f"{ns}/probes/disc") == n
    assert (
        verify_bag(tmp_path / "fixed") == []
    )  # index, statistics and metadata.yaml match the bytes


def test_recorder_refuses_a_non_empty_output(tmp_path):
    out = tmp_path / "full"
    out.mkdir()
    (out / "x").write_text("keep")
    p = NodeProcess("recorder", "-p", f"output:={out}")
    assert p.wait(60) == 2
    assert "not empty" in p.stderr and "Traceback" not in p.stderr
    assert (out / "x").read_text() == "keep"
