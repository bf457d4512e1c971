"""Bags: round trips checked by readers nobody here wrote (rosbags, mcap), truncation, repair, bad output."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from mcap.reader import make_reader
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import PointCloud2
from rosbags.highlevel import AnyReader

from rotor_sim import bag
from rotor_sim.nodes import ros_common as rc
from rotor_sim.blocks import ProbeBlock

PERIOD = 1e-4
N = 500


def probe_msg(k, skip=0):
    t = np.arange(N) * PERIOD
    b = ProbeBlock(
        (k + skip) * N * 100_000,
        t,
        np.sin(2 * np.pi * 50 * t) * 1e-5 * (k + 1),
        np.cos(t) * 1e-6,
        np.mod(2 * np.pi * 100 * t, 2 * np.pi),
    )
    return serialize_message(rc.block_msg(b, "rotor_sim/disc_probes"))


def write_bag(path, n=40, compression="zstd", chunk_size=1 << 20, max_file_size=0, drop=()):
    with bag.BagWriter(
        path, compression=compression, chunk_size=chunk_size, max_file_size=max_file_size
    ) as w:
        w.add_topic(
            bag.TopicInfo(
                "/rig/probes/disc", "sensor_msgs/msg/PointCloud2", (bag.qos_dict(depth=1000),)
            )
        )
        w.add_topic(
            bag.TopicInfo("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", (bag.qos_dict(),))
        )
        for k in range(n):
            if k in drop:
                continue
            w.write("/rig/probes/disc", probe_msg(k), 1_000_000_000 + k * 50_000_000)
            if k % 10 == 0:
                arr = DiagnosticArray(
                    status=[
                        rc.diagnostic(
                            "simulator: rotor model",
                            "/rig/simulator",
                            0,
                            "running",
                            {"case": 2, "bearing": "uncavitated"},
                        )
                    ]
                )
                w.write("/diagnostics", serialize_message(arr), 1_000_000_000 + k * 50_000_000)
    return path


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_rosbags_reads_every_message(tmp_path, compression):
    d = write_bag(tmp_path / "b", compression=compression)
    n = {"sensor_msgs/msg/PointCloud2": 0, "diagnostic_msgs/msg/DiagnosticArray": 0}
    with AnyReader([d]) as r:
        for con, _ts, raw in r.messages():
            m = r.deserialize(raw, con.msgtype)
            n[con.msgtype] += 1
            if con.msgtype == "sensor_msgs/msg/PointCloud2":
                assert m.width == N and [f.name for f in m.fields] == ["t", "x", "y", "phase"]
        assert r.duration > 0
    assert n == {"sensor_msgs/msg/PointCloud2": 40, "diagnostic_msgs/msg/DiagnosticArray": 4}
    meta = (d / "metadata.yaml").read_text()
    assert "version: 9" in meta and "storage_identifier: mcap" in meta and "RIHS01_" in meta


def test_mcap_reader_checks_summary_indexes_and_metadata(tmp_path):
    d = write_bag(tmp_path / "b", chunk_size=64 * 1024)
    f = bag.bag_files(d)[0]
    with open(f, "rb") as fh:
        r = make_reader(fh)
        header = r.get_header()
        s = r.get_summary()
        assert header.profile == "ros2"
        assert s.statistics.message_count == 44
        assert (
            s.statistics.channel_message_counts
            and sum(s.statistics.channel_message_counts.values()) == 44
        )
        assert len(s.chunk_indexes) > 1 and all(ci.message_index_offsets for ci in s.chunk_indexes)
        assert {sc.encoding for sc in s.schemas.values()} == {"ros2msg"}
        pc2 = next(sc for sc in s.schemas.values() if sc.name == "sensor_msgs/msg/PointCloud2")
        text = pc2.data.decode()
        assert (
            "MSG: std_msgs/Header" in text
            and "MSG: sensor_msgs/PointField" in text
            and "MSG: builtin_interfaces/Time" in text
        )
        assert all(
            ch.message_encoding == "cdr"
            and "offered_qos_profiles" in ch.metadata
            and ch.metadata["topic_type_hash"].startswith("RIHS01_")
            for ch in s.channels.values()
        )
        # by index, in log-time order, only one topic
        msgs = list(r.iter_messages(topics=["/rig/probes/disc"], log_time_order=True))
        assert len(msgs) == 40 and all(
            a[2].log_time <= b[2].log_time for a, b in zip(msgs, msgs[1:])
        )
        meta = list(r.iter_metadata())
        assert any(m.name == "rosbag2" and "serialized_metadata" in m.metadata for m in meta)


def test_probe_arrays_with_gaps_and_info(tmp_path):
    d = write_bag(tmp_path / "b", drop=(7, 8))
    tracks = bag.read_probe_planes(d)
    tr = tracks["/rig/probes/disc"]
    assert tr.t.size == 38 * N
    assert tr.sample_rate == pytest.approx(1 / PERIOD)
    assert len(tr.gaps) == 1
    a, b = tr.gaps[0]
    assert b - a == pytest.approx(2 * N * PERIOD + PERIOD)  # two blocks missing
    info = bag.info(d)
    assert info["topics"]["/rig/probes/disc"]["count"] == 38
    assert len(info["probe_streams"]["/rig/probes/disc"]["gaps"]) == 1


def test_truncated_file_is_read_up_to_the_last_chunk_and_repaired(tmp_path, cli):
    d = write_bag(tmp_path / "b", n=80, chunk_size=32 * 1024)
    f = bag.bag_files(d)[0]
    data = f.read_bytes()
    cut = tmp_path / "cut"
    cut.mkdir()
    (cut / "cut_0.mcap").write_bytes(
        data[: int(len(data) * 0.6)]
    )  # power cut mid-write: no summary, no footer
    msgs = list(bag.iter_messages(cut))
    probes = [m for m in msgs if m.topic == "/rig/probes/disc"]
    assert 30 < len(probes) < 80
    stamps = [rc.block_from_msg(deserialize_message(m.data, PointCloud2)).stamp_ns for m in probes]
    assert stamps == [
        k * N * 100_000 for k in range(len(probes))
    ]  # a clean prefix, nothing garbled
    r = cli("bag", "repair", str(cut), "--out", str(tmp_path / "fixed"))
    assert r.returncode == 0, r.stderr
    with AnyReader([tmp_path / "fixed"]) as rd:
        assert sum(1 for _ in rd.messages()) == len(msgs)
    r = cli("bag", "info", str(tmp_path / "fixed"))
    assert json.loads(r.stdout)["topics"]["/rig/probes/disc"]["count"] == len(probes)


def test_split_by_size(tmp_path):
    d = write_bag(
        tmp_path / "b", n=60, chunk_size=16 * 1024, max_file_size=100 * 1024, compression="none"
    )
    files = bag.bag_files(d)
    assert len(files) > 2
    assert sum(1 for m in bag.iter_messages(d) if m.topic == "/rig/probes/disc") == 60
    with AnyReader([d]) as r:
        assert sum(1 for _ in r.messages()) == 66


def test_output_directory_that_is_not_empty_is_refused(tmp_path):
    d = tmp_path / "b"
    d.mkdir()
    (d / "keep.txt").write_text("mine")
    with pytest.raises(bag.BagError, match="not empty"):
        bag.BagWriter(d)
    assert (d / "keep.txt").read_text() == "mine" and sorted(p.name for p in d.iterdir()) == [
        "keep.txt"
    ]
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(bag.BagError, match="cannot create output directory"):
        bag.BagWriter(f / "sub")


def test_disk_full_gives_a_clear_error_and_keeps_completed_chunks(tmp_path):
    # RLIMIT_FSIZE makes writes beyond 200 kB fail as a full disk would (EFBIG; Python ignores SIGXFSZ).
    code = f"""
import resource, sys
sys.path.insert(0, {str(Path(__file__).parent)!r})
resource.setrlimit(resource.RLIMIT_FSIZE, (200_000, 200_000))
from test_bag import write_bag
from rotor_sim.bag import BagError
try:
    write_bag(__import__('pathlib').Path({str(tmp_path / 'full')!r}), n=400, chunk_size=16 * 1024, compression='none')
except BagError as e:
    print('ERR', e)
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert "ERR" in r.stdout and "disk full" in r.stdout and "repair" in r.stdout, (
        r.stdout + r.stderr
    )
    msgs = list(bag.iter_messages(tmp_path / "full"))
    assert len(msgs) > 5
    stamps = [
        rc.block_from_msg(deserialize_message(m.data, PointCloud2)).stamp_ns
        for m in msgs
        if m.topic.endswith("disc")
    ]
    assert stamps == sorted(stamps)


def test_metadata_yaml_text_is_pyyamls_safe_dump(tmp_path):
    """bag_writer emits YAML with libyaml when it can: the text must be the pure-Python
    ``yaml.safe_dump`` text (the form rosbag2 and every earlier bag of ours has)."""
    import yaml

    from rotor_sim.bag_reader import TopicInfo
    from rotor_sim.bag_writer import BagWriter, dump_qos
    from rotor_sim.rig_topics import TOPICS

    with BagWriter(tmp_path / "b", "none") as w:
        for t in TOPICS.values():
            w.add_topic(TopicInfo("/" + t.name, t.type, (t.qos,)))
        w.write("/probes/disc", b"\0\1\0\0abcd", 5, 5)
    info = yaml.safe_load((tmp_path / "b" / "metadata.yaml").read_text())
    assert (tmp_path / "b" / "metadata.yaml").read_text() == yaml.safe_dump(info, sort_keys=False)
    for t in TOPICS.values():
        want = yaml.safe_dump([dict(t.qos)], default_flow_style=False, sort_keys=False).strip()
        assert dump_qos((t.qos,)) == want


@pytest.mark.parametrize("max_file_size", [0, 3000])
def test_write_block_is_write_for_each(tmp_path, max_file_size):
    """BagWriter.write_block (a block at a time) and write_blocks (a batch of blocks, the offline
    writer's call) make the bag write() makes, with and without file splits (a split may fall
    between two messages of a block) and with chunks that end inside a block and a batch."""
    from rotor_sim.bag_reader import TopicInfo
    from rotor_sim.bag_writer import BagWriter

    topics = [TopicInfo(f"/t{i}", "std_msgs/msg/String", ()) for i in range(3)]
    blocks = [
        (1000 * k, [(f"/t{k % 3}", bytes([k % 256]) * 300), ("/t1", b"\0\1\0\0x")])
        for k in range(40)
    ]
    out = {}
    for mode in ("each", "block", "batch"):
        d = tmp_path / mode / "bag"  # the same name: it is written into the files
        with BagWriter(d, "none", max_file_size=max_file_size, chunk_size=1000) as w:
            for t in topics:
                w.add_topic(t)
            if mode == "batch":  # batches of 7 blocks, the last one short
                for i in range(0, len(blocks), 7):
                    w.write_blocks([(msgs, t) for t, msgs in blocks[i : i + 7]])
            for t, msgs in blocks if mode != "batch" else ():
                if mode == "block":
                    w.write_block(msgs, t)
                else:
                    for topic, data in msgs:
                        w.write(topic, data, t, t)
        out[mode] = sorted((p.name, p.read_bytes()) for p in d.glob("*.mcap"))
        meta = (d / "metadata.yaml").read_text()
        out[mode + "_meta"] = meta[: meta.index("custom_data")]
    assert out["block"] == out["each"]
    assert out["batch"] == out["each"]
    assert out["block_meta"] == out["each_meta"]
    assert out["batch_meta"] == out["each_meta"]
    if max_file_size:
        assert len(out["each"]) > 1


@pytest.mark.parametrize("max_file_size", [0, 3000])
def test_write_columns_is_write_for_each(tmp_path, max_file_size):
    """BagWriter.write_columns (rows of like blocks as arrays, the offline writer's batches)
    makes the bag write() makes, with and without file splits, chunks ending inside rows."""
    import numpy as np

    from rotor_sim.bag_reader import TopicInfo
    from rotor_sim.bag_writer import BagWriter

    names = ["/t0", "/t1", "/t2"]
    rng = np.random.default_rng(3)
    cols = [rng.integers(0, 256, (40, w), dtype=np.uint8) for w in (300, 5, 64)]
    times = 1000 * np.arange(40)
    out = {}
    for mode in ("each", "columns"):
        d = tmp_path / mode / "bag"
        with BagWriter(d, "none", max_file_size=max_file_size, chunk_size=1000) as w:
            for n in names:
                w.add_topic(TopicInfo(n, "std_msgs/msg/String", ()))
            if mode == "columns":
                for i in range(0, 40, 7):  # batches of 7 rows, the last one short
                    w.write_columns(names, [c[i : i + 7] for c in cols], times[i : i + 7])
            else:
                for i, t in enumerate(times):
                    for n, c in zip(names, cols):
                        w.write(n, c[i].tobytes(), int(t), int(t))
            counts = dict(w.counts)
        out[mode] = sorted((p.name, p.read_bytes()) for p in d.glob("*.mcap"))
        meta = (d / "metadata.yaml").read_text()
        out[mode + "_meta"] = (meta[: meta.index("custom_data")], counts)
    assert out["columns"] == out["each"]
    assert out["columns_meta"] == out["each_meta"]
    if max_file_size:
        assert len(out["each"]) > 1


@pytest.mark.parametrize(
    "compression,chunk_size,max_file_size",
    [("none", 1 << 20, 0), ("zstd", 30_000, 0), ("lz4", 20_000, 150_000)],
)
def test_indexed_messages_are_the_streamed_ones(tmp_path, compression, chunk_size, max_file_size):
    """BagReader.indexed_messages (through summaries and message indexes) yields what streaming
    every record yields for those topics, in the same order; an unfinished file (no summary)
    is streamed."""
    path = tmp_path / "b"
    write_bag(
        path, n=120, compression=compression, chunk_size=chunk_size, max_file_size=max_file_size
    )
    if max_file_size:
        assert len(list(path.glob("*.mcap"))) > 1
    from rotor_sim.bag_reader import _indexed_file

    for topics in (["/diagnostics"], ["/rig/probes/disc"], ["/diagnostics", "/rig/probes/disc"]):
        want = list(bag.BagReader(path).messages(topics))
        got = list(bag.BagReader(path).indexed_messages(topics))
        assert got == want and len(want) > 0
        # intact files are read through their indexes, not streamed
        assert all(_indexed_file(f, set(topics)) is not None for f in path.glob("*.mcap"))
    # cut the last file short: no footer, no summary -- streamed, the readable part
    last = sorted(path.glob("*.mcap"))[-1]
    last.write_bytes(last.read_bytes()[: last.stat().st_size * 2 // 3])
    want = list(bag.BagReader(path).messages(["/diagnostics", "/rig/probes/disc"]))
    got = list(bag.BagReader(path).indexed_messages(["/diagnostics", "/rig/probes/disc"]))
    assert got == want and len(want) > 0
