"""The independent MCAP byte reader (tests/mcap_bytes.py) against files of the official ``mcap`` writer.

(a) correct bags verify clean; (b) every kind of damage is caught with its own
problem; (c) a bag of rotor_sim's BagWriter verifies clean.
"""

from __future__ import annotations

import re
import shutil
import struct
import zlib
from pathlib import Path

import lz4.frame
import pytest
import yaml
import zstandard
from mcap.writer import CompressionType, IndexType, Writer

import mcap_bytes as mb

COMPRESSIONS = {
    "none": CompressionType.NONE,
    "lz4": CompressionType.LZ4,
    "zstd": CompressionType.ZSTD,
}
COMP_FIELD = {"none": "", "lz4": "lz4", "zstd": "zstd"}
T0 = 1_700_000_000_000_000_000
TOPICS = ("/rotor/probes/journal", "/diagnostics", "/clock")


def payload(i: int, topic: str) -> bytes:
    # CDR little-endian encapsulation header + something varied (compressible, not constant)
    return b"\x00\x01\x00\x00" + topic.encode() + struct.pack("<I", i) + bytes(i % 17) * 3


def write_mcap(
    path: Path, compression: str, messages: list[tuple[str, int]], chunk_size: int = 1024
) -> None:
    """One file of the official writer, laid out as rosbag2 does (profile ros2, cdr, ros2msg, qos metadata)."""
    with open(path, "wb") as fh:
        w = Writer(fh, chunk_size=chunk_size, compression=COMPRESSIONS[compression])
        w.start(profile="ros2", library="test_mcap_bytes")
        sid = w.register_schema("std_msgs/msg/String", "ros2msg", b"string data\n")
        ids = {
            t: w.register_channel(t, "cdr", sid, {"offered_qos_profiles": "- depth: 10\n"})
            for t in TOPICS
        }
        for seq, (topic, t) in enumerate(messages):
            w.add_message(
                ids[topic], log_time=t, data=payload(seq, topic), publish_time=t, sequence=seq
            )
        w.add_metadata("rosbag2", {"serialized_metadata": "", "ros_distro": "jazzy"})
        w.finish()


def plan(n: int, start: int = T0) -> list[tuple[str, int]]:
    """``n`` messages on the three topics, log times not strictly monotonic (as a recorder sees them)."""
    return [
        (TOPICS[i % 3 if i % 5 else 0], start + i * 1_000_000 + (i % 4) * 400_000)
        for i in range(n)
    ]


def write_bag(
    directory: Path,
    compression: str = "zstd",
    files: int = 1,
    n: int = 240,
    chunk_size: int = 1024,
) -> dict:
    """A rosbag2-style bag: ``<name>_<i>.mcap`` by the official writer, plus a metadata.yaml; returns the truth."""
    directory.mkdir(parents=True)
    name = directory.name
    truth = {"files": [], "messages": []}
    for k in range(files):
        msgs = plan(n, T0 + k * n * 1_000_000)
        fname = f"{name}_{k}.mcap"
        write_mcap(directory / fname, compression, msgs, chunk_size)
        truth["files"].append((fname, msgs))
        truth["messages"].extend(
            (topic, t, payload(seq, topic)) for seq, (topic, t) in enumerate(msgs)
        )
    allm = [m for _, msgs in truth["files"] for m in msgs]
    times = [t for _, t in allm]
    info = {
        "rosbag2_bagfile_information": {
            "version": 9,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": max(times) - min(times)},
            "starting_time": {"nanoseconds_since_epoch": min(times)},
            "message_count": len(allm),
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": t,
                        "type": "std_msgs/msg/String",
                        "serialization_format": "cdr",
                        "offered_qos_profiles": "- depth: 10\n",
                        "type_description_hash": "",
                    },
                    "message_count": sum(1 for topic, _ in allm if topic == t),
                }
                for t in TOPICS
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [f for f, _ in truth["files"]],
            "files": [
                {
                    "path": f,
                    "starting_time": {"nanoseconds_since_epoch": min(t for _, t in msgs)},
                    "duration": {"nanoseconds": max(t for _, t in msgs) - min(t for _, t in msgs)},
                    "message_count": len(msgs),
                }
                for f, msgs in truth["files"]
            ],
            "custom_data": None,
            "ros_distro": "jazzy",
        }
    }
    (directory / "metadata.yaml").write_text(yaml.safe_dump(info, sort_keys=False))
    return truth


# -- byte surgery -------------------------------------------------------------------------------------
def patch(path: Path, offset: int, fmt: str, value) -> None:
    buf = bytearray(path.read_bytes())
    struct.pack_into(fmt, buf, offset, value)
    path.write_bytes(bytes(buf))


def fix_summary_crc(path: Path) -> None:
    """Recompute the Footer's summary_crc (spec: Footer), so a summary edit is only caught by its meaning."""
    mf = mb.parse_file(path)
    f = mf.footer
    buf = bytearray(path.read_bytes())
    start = f.summary_start or f.offset
    struct.pack_into(
        "<I", buf, f.offset + 9 + 16, zlib.crc32(bytes(buf[start : f.offset + 9 + 16]))
    )
    path.write_bytes(bytes(buf))


def has(problems: list[str], pattern: str) -> bool:
    return any(re.search(pattern, p) for p in problems)


# == (a) files of the official writer verify clean ===============================================
@pytest.mark.parametrize("compression", sorted(COMPRESSIONS))
def test_official_writer_bag_verifies_clean(tmp_path, compression):
    truth = write_bag(tmp_path / "bag", compression, files=2)
    assert mb.verify_bag(tmp_path / "bag") == []
    for fname, msgs in truth["files"]:
        mf = mb.parse_file(tmp_path / "bag" / fname)
        assert mf.complete and mf.truncated_at is None and mf.errors == []
        assert len(mf.chunks) >= 4, "chunk_size is small: several chunks per file"
        assert {c.compression for c in mf.chunks} == {COMP_FIELD[compression]}
        assert all(
            c.uncompressed_crc != 0 and c.actual_crc == c.uncompressed_crc for c in mf.chunks
        )
        assert [(mf.topic_of(m.channel_id), m.log_time) for m in mf.all_messages()] == msgs
        assert [m.sequence for m in mf.all_messages()] == list(range(len(msgs)))
        assert all(m.publish_time == m.log_time for m in mf.all_messages())
        assert mf.messages == [], "the official writer puts every message in a chunk"
    assert list(mb.messages(tmp_path / "bag")) == truth["messages"]


def test_parsed_records_match_what_was_written(tmp_path):
    truth = write_bag(tmp_path / "b", "zstd")
    fname, msgs = truth["files"][0]
    mf = mb.parse_file(tmp_path / "b" / fname)
    assert mf.header.profile == "ros2" and mf.header.library == "test_mcap_bytes"
    assert [s.name for s in mf.schemas.values()] == ["std_msgs/msg/String"]
    assert [c.topic for c in mf.channels.values()] == list(TOPICS)
    assert [c.topic for c in mf.summary_channels] == list(TOPICS) and len(mf.summary_schemas) == 1
    assert mf.channels[1].metadata == {"offered_qos_profiles": "- depth: 10\n"}
    # message indexes: channel -> [(log_time, offset)], offsets point at the message records in the chunk
    for c in mf.chunks:
        assert {m.offset for m in c.messages} == {o for recs in c.index.values() for _, o in recs}
        assert (
            c.messages[0].offset > 0 or c is not mf.chunks[0]
        )  # first chunk starts with Schema/Channel records
    assert len(mf.chunk_indexes) == len(mf.chunks)
    st = mf.statistics[0]
    assert st.message_count == len(msgs) and st.chunk_count == len(mf.chunks)
    assert st.message_start_time == min(t for _, t in msgs) and st.message_end_time == max(
        t for _, t in msgs
    )
    assert st.channel_message_counts == {
        i + 1: sum(1 for t, _ in msgs if t == topic) for i, topic in enumerate(TOPICS)
    }
    assert [(m.name, m.metadata) for m in mf.metadata] == [
        ("rosbag2", {"serialized_metadata": "", "ros_distro": "jazzy"})
    ]
    assert [(i.name, i.metadata_offset) for i in mf.metadata_indexes] == [
        ("rosbag2", mf.metadata[0].offset)
    ]
    assert {mb.OPCODE_NAMES[s.group_opcode] for s in mf.summary_offsets} >= {
        "Schema",
        "Channel",
        "Statistics",
        "ChunkIndex",
        "MetadataIndex",
    }
    assert (
        mf.data_end is not None
        and mf.footer.summary_crc != 0
        and mf.footer.summary_start > mf.data_end.offset
    )
    assert mf.trailing_magic and mf.size == mf.footer.offset + 29 + 8


def test_unchunked_file_and_data_crc(tmp_path):
    """Messages outside chunks, and the optional data section CRC (spec: Data End)."""
    p = tmp_path / "u.mcap"
    with open(p, "wb") as fh:
        w = Writer(
            fh,
            use_chunking=False,
            enable_data_crcs=True,
            index_types=IndexType.ATTACHMENT | IndexType.METADATA,
        )
        w.start(profile="", library="x")
        sid = w.register_schema("s", "jsonschema", b"{}")
        cid = w.register_channel("/u", "json", sid)
        for i in range(10):
            w.add_message(cid, log_time=100 + i, data=b"{}", publish_time=100 + i, sequence=i)
        w.add_attachment(
            create_time=1, log_time=2, name="a.txt", media_type="text/plain", data=b"hello"
        )
        w.finish()
    mf = mb.parse_file(p)
    assert mf.chunks == [] and len(mf.messages) == 10 and mf.data_end.data_section_crc != 0
    assert len(mf.attachments) == 1 and mf.attachments[0].crc == mf.attachments[0].actual_crc != 0
    assert mb.verify_file(p) == []
    buf = bytearray(p.read_bytes())
    buf[mf.messages[3].offset + 9 + 2] ^= 0x01  # a message's sequence number
    p.write_bytes(bytes(buf))
    assert has(mb.verify_file(p), r"data section CRC mismatch")


# == (b) damaged copies are caught =====================================================================
def write_empty_last_chunk_bag(monkeypatch, directory: Path, compression: str) -> dict:
    """The defect seen: the last chunk is written empty (uncompressed_size 0, an empty frame) while its
    message index and the summary statistics still claim its messages -- every offset and CRC consistent."""
    try:
        from mcap import _chunk_builder
    except ImportError:  # pragma: no cover - mcap internals moved
        pytest.skip("mcap._chunk_builder not available to simulate the writer defect")
    orig_end, orig_finish = _chunk_builder.ChunkBuilder.end, Writer.finish
    state = {"finishing": False}

    def end(self):
        data = orig_end(self)
        return b"" if state["finishing"] else data

    def finish(self):
        state["finishing"] = True
        try:
            return orig_finish(self)
        finally:
            state["finishing"] = False

    monkeypatch.setattr(_chunk_builder.ChunkBuilder, "end", end)
    monkeypatch.setattr(Writer, "finish", finish)
    truth = write_bag(directory, compression)
    monkeypatch.undo()
    return truth


@pytest.mark.parametrize("compression", sorted(COMPRESSIONS))
def test_empty_last_chunk_from_writer_is_caught(tmp_path, monkeypatch, compression):
    truth = write_empty_last_chunk_bag(monkeypatch, tmp_path / "bag", compression)
    fname = truth["files"][0][0]
    mf = mb.parse_file(tmp_path / "bag" / fname)
    last = mf.chunks[-1]
    assert last.uncompressed_size == 0 and last.actual_size == 0 and last.messages == []
    assert (
        last.index_message_count > 0 and mf.errors == []
    )  # structurally sound: only the meaning is wrong
    if compression == "zstd":
        assert Path(tmp_path / "bag" / fname).read_bytes()[mb.chunk_fields(last)["records"] :][
            : last.compressed_size
        ] == zstandard.compress(b"")
    problems = mb.verify_bag(tmp_path / "bag")
    assert has(
        problems,
        rf"^{fname}: chunk {len(mf.chunks) - 1} at offset {last.offset} is empty "
        rf"\(uncompressed_size 0, 0 bytes of records, no messages\) but its message index claims "
        rf"{last.index_message_count} messages$",
    )
    assert has(
        problems,
        rf"{fname}: Statistics at offset \d+: message_count is {len(truth['messages'])} but the "
        rf"file holds {len(truth['messages']) - last.index_message_count}$",
    )
    assert has(problems, r"metadata.yaml: message_count is \d+ but the files hold \d+ messages")
    assert has(
        problems, r"message_start_time/end_time are [1-9]\d*/[1-9]\d* but its messages span 0/0"
    )


@pytest.mark.parametrize("compression", sorted(COMPRESSIONS))
def test_last_chunk_payload_replaced_by_empty_frame_is_caught(tmp_path, compression):
    """In place: the last chunk's records become an empty frame (the old bytes stay behind as unknown
    trailing fields, which the spec tells readers to ignore), index and statistics untouched."""
    truth = write_bag(tmp_path / "bag", compression)
    p = tmp_path / "bag" / truth["files"][0][0]
    last = mb.parse_file(p).chunks[-1]
    empty = {"zstd": zstandard.compress(b""), "lz4": lz4.frame.compress(b""), "none": b""}[
        compression
    ]
    f = mb.chunk_fields(last)
    buf = bytearray(p.read_bytes())
    struct.pack_into("<QI", buf, f["usize"], 0, 0)
    struct.pack_into("<Q", buf, f["records_len"], len(empty))
    buf[f["records"] : f["records"] + len(empty)] = empty
    p.write_bytes(bytes(buf))
    mf = mb.parse_file(p)
    assert mf.chunks[-1].messages == [] and mf.chunks[-1].actual_size == 0
    problems = mb.verify_bag(tmp_path / "bag")
    assert has(
        problems,
        rf"chunk {len(mf.chunks) - 1} at offset {last.offset} is empty .* but its message index "
        rf"claims {last.index_message_count} messages",
    )
    assert has(problems, r"Statistics at offset \d+: message_count is")
    assert has(
        problems,
        rf"ChunkIndex at offset \d+: compressed_size {last.compressed_size}, the Chunk's records "
        rf"are {len(empty)}",
    )


@pytest.mark.parametrize("compression", ["zstd", "none"])
def test_truncated_files_are_caught_at_any_offset(tmp_path, compression):
    truth = write_bag(tmp_path / "bag", compression, n=60, chunk_size=512)
    p = tmp_path / "bag" / truth["files"][0][0]
    good = p.read_bytes()
    mf = mb.parse_file(p)
    landmarks = {
        0,
        1,
        7,
        8,
        9,
        16,
        mf.chunks[0].offset + 20,
        mf.chunks[0].offset + mf.chunks[0].length,
        mf.chunks[1].message_indexes[0].offset + 3,
        mf.data_end.offset,
        mf.footer.summary_start + 5,
        mf.footer.offset,
        mf.footer.offset + 28,
        len(good) - 8,
        len(good) - 1,
    }
    # many prefixes (every byte near the ends, a stride between, the landmarks): must never crash, always
    # report the truncation
    cuts = (
        set(range(40))
        | set(range(len(good) - 40, len(good)))
        | set(range(0, len(good), 7))
        | landmarks
    )
    for cut in sorted(cuts):
        p.write_bytes(good[:cut])
        cut_mf = mb.parse_file(p)
        assert (
            not cut_mf.complete and cut_mf.truncated_at is not None and cut_mf.truncated_at <= cut
        ), cut
        if cut in landmarks:
            problems = mb.verify_bag(tmp_path / "bag")
            assert has(problems, rf"^{p.name}: truncated at offset \d+.*\(file incomplete\)"), (
                cut,
                problems,
            )
    p.write_bytes(good[: mf.chunks[2].offset + 30])
    problems = mb.verify_bag(tmp_path / "bag")
    assert problems[0] == (
        f"{p.name}: truncated at offset {mf.chunks[2].offset}: Chunk record needs "
        f"{mf.chunks[2].length} bytes, only 30 left; no Footer record (file incomplete)"
    )
    assert has(problems, r"metadata.yaml: message_count is 60 but the files hold \d+ messages")
    p.write_bytes(good[:-8])
    assert has(
        mb.verify_bag(tmp_path / "bag"),
        rf"truncated at offset {len(good) - 8}: trailing magic missing",
    )
    # what a crash leaves on some file systems: a zero-filled tail
    p.write_bytes(good[: mf.chunks[1].offset] + bytes(4096))
    assert has(
        mb.verify_bag(tmp_path / "bag"), rf"invalid opcode 0x00 at offset {mf.chunks[1].offset}"
    )
    # what is left is still readable, up to the cut
    assert [m[:2] for m in mb.messages(tmp_path / "bag")] == [
        (t, lt) for t, lt, _ in truth["messages"]
    ][: len(mf.chunks[0].messages)]


@pytest.mark.parametrize("compression", sorted(COMPRESSIONS))
def test_flipped_byte_inside_a_chunk_is_caught(tmp_path, compression):
    truth = write_bag(tmp_path / "bag", compression)
    p = tmp_path / "bag" / truth["files"][0][0]
    mf = mb.parse_file(p)
    c = mf.chunks[1]
    buf = bytearray(p.read_bytes())
    if compression == "none":
        m = c.messages[2]
        at = c.records_offset + m.offset + 9 + 2 + 4 + 8 + 8 + 2  # inside its data
    else:
        at = c.records_offset + c.compressed_size // 2
    buf[at] ^= 0x5A
    p.write_bytes(bytes(buf))
    problems = mb.verify_bag(tmp_path / "bag")
    pat = rf"^{p.name}: chunk 1 at offset {c.offset}: (CRC mismatch|cannot decompress|uncompressed_size field says)"
    assert has(problems, pat), problems
    if compression == "none":
        assert [x for x in problems if not x.startswith("metadata")] == [
            f"{p.name}: chunk 1 at offset {c.offset}: CRC mismatch: uncompressed_crc field 0x{c.uncompressed_crc:08x}, "
            f"records have CRC32 0x{zlib.crc32(bytes(buf[c.records_offset : c.records_offset + c.compressed_size])):08x}"
        ]


def test_statistics_message_count_off_by_one(tmp_path):
    truth = write_bag(tmp_path / "bag", "zstd")
    p = tmp_path / "bag" / truth["files"][0][0]
    st = mb.parse_file(p).statistics[0]
    n = len(truth["messages"])
    patch(p, st.offset + 9, "<Q", n + 1)
    assert has(
        mb.verify_bag(tmp_path / "bag"), rf"{p.name}: Footer at offset \d+: summary CRC mismatch"
    )
    fix_summary_crc(p)
    assert mb.verify_bag(tmp_path / "bag") == [
        f"{p.name}: Statistics at offset {st.offset}: message_count is {n + 1} but the file holds {n}"
    ]


def test_statistics_channel_counts_and_times(tmp_path):
    truth = write_bag(tmp_path / "bag", "lz4")
    p = tmp_path / "bag" / truth["files"][0][0]
    st = mb.parse_file(p).statistics[0]
    patch(p, st.offset + 9 + 8 + 2 + 4 * 4 + 8, "<Q", st.message_end_time + 1)
    fix_summary_crc(p)
    assert mb.verify_bag(tmp_path / "bag") == [
        f"{p.name}: Statistics at offset {st.offset}: message_end_time is {st.message_end_time + 1} but the file "
        f"holds {st.message_end_time}"
    ]
    patch(p, st.offset + 9 + 8 + 2 + 4 * 4 + 8, "<Q", st.message_end_time)
    # channel_message_counts: <uint32 map length> then (uint16 channel, uint64 count) pairs
    patch(p, st.offset + 9 + 8 + 2 + 4 * 4 + 16 + 4 + 2, "<Q", st.channel_message_counts[1] - 1)
    fix_summary_crc(p)
    assert has(
        mb.verify_bag(tmp_path / "bag"),
        r"channel_message_counts disagree with the file, channel: "
        r"\(claimed, actual\) \{1: \(\d+, \d+\)\}",
    )


def test_message_index_pointing_elsewhere(tmp_path):
    truth = write_bag(tmp_path / "bag", "zstd")
    p = tmp_path / "bag" / truth["files"][0][0]
    c = mb.parse_file(p).chunks[2]
    mi = c.message_indexes[0]
    # MessageIndex: channel_id u16, then Array<(log_time u64, offset u64)> with a u32 byte length
    patch(p, mi.offset + 9 + 2 + 4 + 8, "<Q", mi.records[0][1] + 1)
    problems = mb.verify_bag(tmp_path / "bag")
    assert has(
        problems,
        rf"chunk 2 at offset {c.offset}: message index does not match the chunk's messages: 1 "
        rf"messages in the chunk are not indexed .*; 1 index entries match no message",
    )
    patch(p, mi.offset + 9 + 2 + 4 + 8, "<Q", mi.records[0][1])
    patch(p, mi.offset + 9 + 2 + 4, "<Q", mi.records[0][0] + 5)
    assert has(mb.verify_bag(tmp_path / "bag"), r"message index does not match")


def test_chunk_times_and_chunk_index(tmp_path):
    truth = write_bag(tmp_path / "bag", "zstd")
    p = tmp_path / "bag" / truth["files"][0][0]
    mf = mb.parse_file(p)
    c, ci = mf.chunks[1], mf.chunk_indexes[1]
    patch(p, mb.chunk_fields(c)["end"], "<Q", c.message_end_time - 1)
    problems = mb.verify_bag(tmp_path / "bag")
    assert has(
        problems,
        rf"chunk 1 at offset {c.offset}: message_start_time/end_time are {c.message_start_time}/"
        rf"{c.message_end_time - 1} but its messages span {c.message_start_time}/{c.message_end_time}",
    )
    assert has(
        problems, rf"ChunkIndex at offset {ci.offset}: start/end time .* the Chunk record says"
    )
    patch(p, mb.chunk_fields(c)["end"], "<Q", c.message_end_time)
    assert mb.verify_bag(tmp_path / "bag") == []
    patch(p, ci.offset + 9 + 16, "<Q", ci.chunk_start_offset + 1)  # chunk_start_offset
    fix_summary_crc(p)
    problems = mb.verify_bag(tmp_path / "bag")
    assert has(
        problems,
        rf"ChunkIndex at offset {ci.offset}: chunk_start_offset {ci.chunk_start_offset + 1} is not "
        rf"the offset of a Chunk record",
    )
    assert has(problems, rf"chunk 1 at offset {c.offset} has 0 Chunk Index records")


def test_metadata_yaml_message_count_off_by_one(tmp_path):
    truth = write_bag(tmp_path / "bag", "zstd", files=2)
    meta = tmp_path / "bag" / "metadata.yaml"
    doc = yaml.safe_load(meta.read_text())
    n = len(truth["messages"])
    doc["rosbag2_bagfile_information"]["message_count"] = n - 1
    meta.write_text(yaml.safe_dump(doc))
    assert mb.verify_bag(tmp_path / "bag") == [
        f"metadata.yaml: message_count is {n - 1} but the files hold {n} messages"
    ]
    doc["rosbag2_bagfile_information"]["message_count"] = n
    doc["rosbag2_bagfile_information"]["topics_with_message_count"][1]["message_count"] += 1
    doc["rosbag2_bagfile_information"]["files"][1]["message_count"] += 1
    doc["rosbag2_bagfile_information"]["duration"]["nanoseconds"] += 1
    doc["rosbag2_bagfile_information"]["starting_time"]["nanoseconds_since_epoch"] -= 1
    meta.write_text(yaml.safe_dump(doc))
    problems = mb.verify_bag(tmp_path / "bag")
    assert has(
        problems,
        rf"^metadata.yaml: topic {TOPICS[1]} message_count is \d+ but the files hold \d+$",
    )
    assert has(
        problems,
        r"^metadata.yaml: files entry bag_1.mcap message_count is 241 but the file holds 240$",
    )
    assert has(
        problems, r"^metadata.yaml: duration.nanoseconds is \d+, max - min log_time is \d+$"
    )
    assert has(
        problems,
        r"^metadata.yaml: starting_time.nanoseconds_since_epoch is \d+, the minimum log_time is \d+$",
    )
    assert len(problems) == 4


def test_missing_and_unlisted_files(tmp_path):
    truth = write_bag(tmp_path / "bag", "zstd", files=2)
    (tmp_path / "bag" / "bag_1.mcap").unlink()
    problems = mb.verify_bag(tmp_path / "bag")
    assert (
        "metadata.yaml: relative_file_paths names bag_1.mcap, which is not in the bag directory"
        in problems
    )
    assert (
        f"metadata.yaml: message_count is {len(truth['messages'])} but the files hold 240 messages"
        in problems
    )
    shutil.copy(tmp_path / "bag" / "bag_0.mcap", tmp_path / "bag" / "bag_7.mcap")
    problems = mb.verify_bag(tmp_path / "bag")
    assert (
        "metadata.yaml: bag_7.mcap is in the bag directory but not in relative_file_paths"
        in problems
    )
    (tmp_path / "bag" / "metadata.yaml").unlink()
    assert mb.verify_bag(tmp_path / "bag") == ["metadata.yaml: missing"]


def test_not_an_mcap_file(tmp_path):
    (tmp_path / "bag").mkdir()
    (tmp_path / "bag" / "bag_0.mcap").write_bytes(b"PK\x03\x04 definitely not mcap")
    problems = mb.verify_bag(tmp_path / "bag")
    assert has(problems, r"^bag_0.mcap: leading magic missing")


# == (c) rotor_sim's own writer ===================================================================
@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_rotor_sim_bag_writer_verifies_clean(tmp_path, compression):
    bag = pytest.importorskip("rotor_sim.bag")
    out = tmp_path / "rs"
    written = []
    with bag.BagWriter(out, compression, chunk_size=4096, max_file_size=30_000) as w:
        w.add_topic(bag.TopicInfo("/x", "std_msgs/msg/String", ()))
        w.add_topic(bag.TopicInfo("/y", "std_msgs/msg/String", (bag.qos_dict(),)))
        for i in range(1500):
            topic = "/y" if i % 4 == 0 else "/x"
            data = b"\x00\x01\x00\x00" + struct.pack("<I", i) + b"payload" * (i % 9)
            t = T0 + i * 1_000_000 - (i % 3) * 200_000
            w.write(topic, data, t)
            written.append((topic, t, data))
    assert mb.verify_bag(out) == []
    files = mb.bag_files(out)
    assert len(files) > 1 and all(len(mb.parse_file(f).chunks) > 1 for f in files[:-1])
    assert list(mb.messages(out)) == written


def test_rotor_sim_bag_writer_small_and_empty(tmp_path):
    bag = pytest.importorskip("rotor_sim.bag")
    with bag.BagWriter(tmp_path / "one", "zstd", chunk_size=4096) as w:
        w.add_topic(bag.TopicInfo("/x", "std_msgs/msg/String", ()))
        w.add_topic(bag.TopicInfo("/never", "std_msgs/msg/String", ()))
        w.write("/x", b"\x00\x01\x00\x00abc", T0)
    assert mb.verify_bag(tmp_path / "one") == []
    with bag.BagWriter(tmp_path / "empty", "zstd", chunk_size=4096) as w:
        w.add_topic(bag.TopicInfo("/x", "std_msgs/msg/String", ()))
    assert mb.verify_bag(tmp_path / "empty") == []
    assert list(mb.messages(tmp_path / "empty")) == []
