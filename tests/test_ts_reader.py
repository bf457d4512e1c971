"""Bags read back by the TypeScript stack of Foxglove Studio and Lichtblick.

``tests/ts_reader/read_bag.mjs`` reads an ``.mcap`` file twice -- indexed
(``McapIndexedReader`` over a file handle, through the summary and message
indexes) and streamed (``McapStreamReader``) -- and decodes every message with
its channel's ``ros2msg`` schema (``@foxglove/rosmsg`` + ``rosmsg2-serialization``).
The messages here are real ROS messages serialized by rclpy, so the expected
values do not come from our code.  The node project is installed by
scripts/setup.sh (``npm ci`` in tests/ts_reader); without it these tests fail.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from mcap.reader import make_reader
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, PointCloud2, PointField
from std_msgs.msg import Float64, Header, String

from rotor_sim.bag import BagWriter, TopicInfo, qos_dict

TS_DIR = Path(__file__).resolve().parent / "ts_reader"
SCRIPT = TS_DIR / "read_bag.mjs"
PACKAGES = (
    "@mcap/core",
    "@mcap/nodejs",
    "@mcap/support",
    "@foxglove/rosmsg",
    "@foxglove/rosmsg2-serialization",
)

T0 = 1_700_000_000_000_000_000  # log time of the first message, ns
DT = 10_000_000  # 10 ms between steps
STEPS = 40
CLOUD_TOPICS = {
    "/rig/probes/disc": "rotor_sim/disc_probes",
    "/rig/probes/journal": "rotor_sim/journal_probes",
}
TOPICS = {
    **{t: "sensor_msgs/msg/PointCloud2" for t in CLOUD_TOPICS},
    "/joint_states": "sensor_msgs/msg/JointState",
    "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
    "/clock": "rosgraph_msgs/msg/Clock",
    "/rig/speed": "std_msgs/msg/Float64",
    "/rig/status": "std_msgs/msg/String",
}


# -- the node reader ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def node():
    """Path of ``node``; FAILS (never skips) when the TypeScript reader is not installed."""
    exe = shutil.which("node")
    if exe is None:
        pytest.fail(
            "node is not on PATH: install Node.js >= 20 and run scripts/setup.sh "
            "(it runs 'npm ci' in tests/ts_reader)",
            pytrace=False,
        )
    missing = [p for p in PACKAGES if not (TS_DIR / "node_modules" / p / "package.json").is_file()]
    if missing:
        pytest.fail(
            f"{TS_DIR}/node_modules lacks {', '.join(missing)}: run scripts/setup.sh "
            f"(or 'npm ci' in {TS_DIR})",
            pytrace=False,
        )
    return exe


def read_ts(node: str, mcap: Path, samples: int = 10_000) -> tuple[int, dict, str]:
    """Run read_bag.mjs on one file: (exit code, its JSON report, stderr)."""
    p = subprocess.run(
        [node, str(SCRIPT), str(mcap), "--samples", str(samples)],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=TS_DIR,
    )
    try:
        report = json.loads(p.stdout.strip().splitlines()[-1]) if p.stdout.strip() else {}
    except json.JSONDecodeError:
        pytest.fail(
            f"read_bag.mjs printed no JSON (exit {p.returncode}):\n{p.stdout[-2000:]}\n{p.stderr[-4000:]}"
        )
    return p.returncode, report, p.stderr


def read_ok(node: str, mcap: Path) -> dict:
    rc, report, err = read_ts(node, mcap)
    assert rc == 0 and report, f"TypeScript readers failed on {mcap.name} (exit {rc}):\n{err}"
    for mode in ("indexed", "streamed"):
        assert report[mode]["errors"] == [], report[mode]["errors"]
    return report


# -- messages, serialized by rclpy --------------------------------------------------------------------
def stamp(ns: int) -> Time:
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def cloud(k: int, frame: str, stamp_ns: int) -> PointCloud2:
    """A probe-like cloud of float64 t, x, y, phase; the width changes from message to message."""
    n = 100 + 7 * k
    t = np.arange(n) * 1e-4
    pts = np.empty(n, dtype=[("t", "<f8"), ("x", "<f8"), ("y", "<f8"), ("phase", "<f8")])
    pts["t"], pts["x"], pts["y"] = t, np.sin(2 * np.pi * 50 * t) * 1e-5 * (k + 1), np.cos(t) * 1e-6
    pts["phase"] = np.mod(2 * np.pi * 100 * t, 2 * np.pi)
    fields = [
        PointField(name=name, offset=8 * i, datatype=PointField.FLOAT64, count=1)
        for i, name in enumerate(("t", "x", "y", "phase"))
    ]
    return PointCloud2(
        header=Header(stamp=stamp(stamp_ns), frame_id=frame),
        height=1,
        width=n,
        fields=fields,
        is_bigendian=False,
        point_step=32,
        row_step=32 * n,
        data=pts.tobytes(),
        is_dense=True,
    )


def step_messages(k: int, ns: int) -> list[tuple[str, object]]:
    """(topic, message) of step k, every topic; not every topic publishes every step."""
    out: list[tuple[str, object]] = [
        (topic, cloud(k, frame, ns)) for topic, frame in CLOUD_TOPICS.items()
    ]
    out.append(("/clock", Clock(clock=stamp(ns))))
    out.append(("/rig/speed", Float64(data=100.0 + 0.25 * k if k != 7 else -0.0)))
    out.append(
        (
            "/joint_states",
            JointState(
                header=Header(stamp=stamp(ns), frame_id=""),
                name=["shaft", "disc"],
                position=[0.1 * k, math.pi - k],
                velocity=[628.3, 1.5 * k],
                effort=[],
            ),
        )
    )
    if k % 5 == 0:
        out.append(
            ("/rig/status", String(data=f"step {k}: état ✓ spin-up" if k % 10 == 0 else ""))
        )
    if k % 10 == 0:
        out.append(
            (
                "/diagnostics",
                DiagnosticArray(
                    header=Header(stamp=stamp(ns)),
                    status=[
                        DiagnosticStatus(
                            level=bytes([k // 10 % 3]),
                            name="simulator: rotor model",
                            message="running",
                            hardware_id="/rig/simulator",
                            values=[
                                KeyValue(key="case", value="2"),
                                KeyValue(key="k", value=str(k)),
                            ],
                        ),
                        DiagnosticStatus(
                            level=b"\x00", name="recorder", message="", hardware_id="", values=[]
                        ),
                    ],
                ),
            )
        )
    return out


def write_bag(
    directory: Path,
    compression: str,
    chunk_size: int = 1 << 20,
    max_file_size: int = 0,
    log_times=None,
) -> list[dict]:
    """Write STEPS steps; returns what was written, in write order: topic, log_time, msg, data."""
    written = []
    with BagWriter(
        directory, compression, chunk_size=chunk_size, max_file_size=max_file_size
    ) as w:
        for topic, typ in TOPICS.items():
            w.add_topic(
                TopicInfo(topic, typ, (qos_dict(depth=1000 if "probes" in topic else 10),))
            )
        for k in range(STEPS):
            ns = log_times(k) if log_times else T0 + k * DT
            for j, (topic, msg) in enumerate(step_messages(k, ns)):
                data = serialize_message(msg)
                w.write(topic, data, ns + j)  # distinct log times within a step
                written.append({"topic": topic, "log_time": ns + j, "msg": msg, "data": data})
    return written


def mcap_files(directory: Path) -> list[Path]:
    return sorted(directory.glob("*.mcap"), key=lambda f: (len(f.name), f.name))


# -- expectations, from the rclpy messages ------------------------------------------------------------
def expected_values(topic: str, msg) -> dict:
    """What MessageReader should decode, in read_bag.mjs's JSON form (the fields checked)."""
    typ = TOPICS[topic]
    if typ == "std_msgs/msg/Float64":
        return {"data": msg.data}
    if typ == "std_msgs/msg/String":
        return {"data": msg.data}
    if typ == "rosgraph_msgs/msg/Clock":
        return {"clock": {"sec": msg.clock.sec, "nanosec": msg.clock.nanosec}}
    if typ == "sensor_msgs/msg/JointState":
        return {
            "name": list(msg.name),
            "position": list(msg.position),
            "velocity": list(msg.velocity),
            "effort": list(msg.effort),
            "header": {
                "stamp": {"sec": msg.header.stamp.sec, "nanosec": msg.header.stamp.nanosec},
                "frame_id": msg.header.frame_id,
            },
        }
    if typ == "diagnostic_msgs/msg/DiagnosticArray":
        return {
            "status": [
                {
                    "level": s.level[0],
                    "name": s.name,
                    "message": s.message,
                    "hardware_id": s.hardware_id,
                    "values": [{"key": kv.key, "value": kv.value} for kv in s.values],
                }
                for s in msg.status
            ]
        }
    if typ == "sensor_msgs/msg/PointCloud2":
        data = bytes(msg.data)
        return {
            "header": {
                "stamp": {"sec": msg.header.stamp.sec, "nanosec": msg.header.stamp.nanosec},
                "frame_id": msg.header.frame_id,
            },
            "height": msg.height,
            "width": msg.width,
            "point_step": msg.point_step,
            "row_step": msg.row_step,
            "is_bigendian": msg.is_bigendian,
            "is_dense": msg.is_dense,
            "fields": [
                {"name": f.name, "offset": f.offset, "datatype": f.datatype, "count": f.count}
                for f in msg.fields
            ],
            "data": {
                "typed": "Uint8Array",
                "length": len(data),
                "sha256": hashlib.sha256(data).hexdigest(),
            },
        }
    raise AssertionError(typ)


def subset(actual: dict, expected: dict) -> dict:
    """The keys of ``expected`` taken from ``actual`` (recursively), for a readable assertion diff."""
    if isinstance(expected, dict) and isinstance(actual, dict):
        return {k: subset(actual.get(k), v) for k, v in expected.items()}
    if isinstance(expected, list) and isinstance(actual, list) and len(expected) == len(actual):
        return [subset(a, e) for a, e in zip(actual, expected)]
    return actual


def check_report(report: dict, written: list[dict], *, log_time_order: bool = True) -> None:
    """Both modes saw exactly ``written``: counts, PointCloud2 totals, every decoded value."""
    counts: dict[str, int] = {}
    for w in written:
        counts[w["topic"]] = counts.get(w["topic"], 0) + 1
    by_log_time = sorted(written, key=lambda w: w["log_time"])
    for mode, order in (
        ("indexed", by_log_time if log_time_order else written),
        ("streamed", written),
    ):
        r = report[mode]
        assert r["messages"] == len(written), (mode, r["messages"], len(written))
        assert {t: v["count"] for t, v in r["per_topic"].items()} == counts, mode
        for topic, v in r["per_topic"].items():
            assert v["decoded"] == v["count"], (mode, topic)
            assert v["schema"] == TOPICS[topic] and v["schema_encoding"] == "ros2msg", (
                mode,
                topic,
                v,
            )
            assert v["message_encoding"] == "cdr", (mode, topic)
            # CDR ignores trailing bytes; more than alignment padding would mean a schema mismatch
            # (Fast-CDR pads an empty float64[] at the end, e.g. JointState.effort, to 8 bytes)
            assert v["max_trailing_bytes"] < 8, (mode, topic, v["max_trailing_bytes"])
            assert v["data_bytes"] == sum(
                len(w["data"]) for w in written if w["topic"] == topic
            ), (mode, topic)
        # PointCloud2 totals against the messages written
        for topic in CLOUD_TOPICS:
            msgs = [w["msg"] for w in order if w["topic"] == topic]
            pc = r["pointcloud"][topic]
            assert pc["messages"] == len(msgs)
            assert pc["width_sum"] == sum(m.width for m in msgs), (mode, topic)
            assert pc["data_bytes"] == sum(len(m.data) for m in msgs), (mode, topic)
            assert (
                pc["data_sha256"]
                == hashlib.sha256(b"".join(bytes(m.data) for m in msgs)).hexdigest()
            ), mode
            assert (
                pc["fields"] == ["t:0:8:1", "x:8:8:1", "y:16:8:1", "phase:24:8:1"]
                and pc["layout_errors"] == 0
            )
        # every decoded message, in the mode's order
        for topic in TOPICS:
            exp = [
                (str(w["log_time"]), expected_values(topic, w["msg"]))
                for w in order
                if w["topic"] == topic
            ]
            got = [
                (s["log_time"], subset(s["value"], e))
                for s, (_, e) in zip(r["samples"][topic], exp)
            ]
            assert len(r["samples"][topic]) == len(exp), (mode, topic)
            assert got == exp, (mode, topic)
    assert report["probe_check"]["agree"], report["probe_check"]["problems"]


# -- tests ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("chunk_size", [1 << 20, 16 << 10], ids=["one-chunk", "many-chunks"])
@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_foxglove_readers_decode_every_message(tmp_path, node, compression, chunk_size):
    written = write_bag(tmp_path / "bag", compression, chunk_size=chunk_size)
    [f] = mcap_files(tmp_path / "bag")
    report = read_ok(node, f)
    idx = report["indexed"]
    assert idx["profile"] == "ros2" and report["streamed"]["profile"] == "ros2"
    assert idx["compression"] == ["" if compression == "none" else compression]
    assert (idx["chunks"] > 1) == (chunk_size < 1 << 20), idx["chunks"]
    assert idx["statistics"]["message_count"] == len(written)
    assert idx["statistics"]["per_topic"] == {
        t: sum(w["topic"] == t for w in written) for t in TOPICS
    }
    assert idx["statistics"]["chunk_count"] == idx["chunks"]
    assert "rosbag2" in idx["metadata"]
    assert report["streamed"]["complete"]
    check_report(report, written)


def test_split_bag_every_file_reads_on_its_own(tmp_path, node):
    """A bag cut into files by max_file_size: each file is a complete MCAP with its own schemas and channels."""
    written = write_bag(tmp_path / "bag", "zstd", chunk_size=16 << 10, max_file_size=100 << 10)
    files = mcap_files(tmp_path / "bag")
    assert len(files) > 1
    total: dict[str, int] = {}
    widths: dict[str, int] = {}
    for f in files:
        r = read_ok(node, f)
        assert r["indexed"]["per_topic"].keys() <= TOPICS.keys()
        for mode in ("indexed", "streamed"):
            assert {t: v["count"] for t, v in r[mode]["per_topic"].items()} == {
                t: v["count"] for t, v in r["indexed"]["per_topic"].items()
            }
        for t, v in r["indexed"]["per_topic"].items():
            total[t] = total.get(t, 0) + v["count"]
        for t, pc in r["indexed"]["pointcloud"].items():
            widths[t] = widths.get(t, 0) + pc["width_sum"]
    assert total == {t: sum(w["topic"] == t for w in written) for t in TOPICS}
    assert widths == {
        t: sum(w["msg"].width for w in written if w["topic"] == t) for t in CLOUD_TOPICS
    }


@pytest.mark.parametrize("compression", ["zstd", "none"])
def test_log_times_out_of_order(tmp_path, node, compression):
    """A recorder that stamps with wall time until /clock arrives, then sim time: overlapping chunks."""

    def times(k):
        return T0 + k * DT if k < 5 else (k - 5) * DT + 1_000_000

    written = write_bag(tmp_path / "bag", compression, chunk_size=16 << 10, log_times=times)
    [f] = mcap_files(tmp_path / "bag")
    report = read_ok(node, f)
    check_report(report, written, log_time_order=True)


# -- the harness can fail -----------------------------------------------------------------------------------
def chunk_records(path: Path) -> list:
    """Chunk indexes of a file, from the Python mcap reader (not our code)."""
    with open(path, "rb") as fh:
        return make_reader(fh).get_summary().chunk_indexes


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_damaged_chunk_is_reported(tmp_path, node, compression):
    """Zero the payload of one chunk, file length unchanged: the indexed reader must fail."""
    write_bag(tmp_path / "bag", compression, chunk_size=16 << 10)
    [f] = mcap_files(tmp_path / "bag")
    chunks = chunk_records(f)
    assert len(chunks) > 2
    c = chunks[len(chunks) // 2]
    raw = bytearray(f.read_bytes())
    size = len(raw)
    # Chunk record: opcode(1) length(8) start(8) end(8) uncompressed_size(8) crc(4) compression(4+n) records(8+m)
    pos = c.chunk_start_offset + 1 + 8 + 8 + 8 + 8 + 4
    pos += 4 + int.from_bytes(raw[pos : pos + 4], "little")
    n = int.from_bytes(raw[pos : pos + 8], "little")
    assert 0 < n < c.chunk_length
    raw[pos + 8 : pos + 8 + n] = bytes(n)
    f.write_bytes(bytes(raw))
    assert f.stat().st_size == size
    rc, report, err = read_ts(node, f)
    assert rc != 0, "the readers accepted a zeroed chunk"
    assert report["indexed"]["errors"], report["indexed"]
    assert "indexed:" in err, err
    assert report["streamed"]["errors"], report["streamed"]


def test_bad_message_index_is_reported(tmp_path, node):
    """A message index pointing past its chunk: only the indexed reader uses it, and it must fail."""
    write_bag(tmp_path / "bag", "zstd", chunk_size=16 << 10)
    [f] = mcap_files(tmp_path / "bag")
    c = chunk_records(f)[1]
    pos = min(c.message_index_offsets.values())
    raw = bytearray(f.read_bytes())
    # MessageIndex record: opcode(1) length(8) channel_id(2) records length(4), then (log_time, offset) u64 pairs
    assert raw[pos] == 0x07
    raw[pos + 1 + 8 + 2 + 4 + 8 : pos + 1 + 8 + 2 + 4 + 16] = (1 << 40).to_bytes(8, "little")
    f.write_bytes(bytes(raw))
    rc, report, err = read_ts(node, f)
    assert rc != 0
    assert any("Message offset beyond chunk bounds" in e for e in report["indexed"]["errors"]), err
    assert report["streamed"]["errors"] == []  # the stream reader never looks at message indexes


def test_truncated_file_is_reported(tmp_path, node):
    """A file cut mid-write (no summary, no footer) fails both modes."""
    write_bag(tmp_path / "bag", "zstd", chunk_size=16 << 10)
    [f] = mcap_files(tmp_path / "bag")
    with open(f, "r+b") as fh:
        fh.truncate(os.path.getsize(f) * 2 // 3)
    rc, report, err = read_ts(node, f)
    assert rc != 0
    assert report["indexed"]["errors"] and report["streamed"]["errors"], err
    assert any("truncated" in e for e in report["streamed"]["errors"]), report["streamed"][
        "errors"
    ]
