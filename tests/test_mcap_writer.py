"""rotor_sim.mcap_writer against the reference: mcap's own Writer, byte for byte.

The reference is the library the project pins (mcap 1.6.0, ``mcap.writer.Writer`` with its
defaults).  The same calls go to both writers -- channels declared before and between messages,
messages of many sizes on several channels, log times out of order, chunks cut by size, a
metadata record -- and the two files must be identical: the fast writer is then as valid as the
library's for every reader (rosbag2, Foxglove, the TS and Python readers the other tests use).
"""

from __future__ import annotations

import io
import random

import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from rotor_sim.mcap_writer import McapWriter, McapWriterError

LIBRARY = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "": CompressionType.NONE}


def script(seed: int, n_messages: int):
    """A random but reproducible sequence of writer calls: (method, args)."""
    rng = random.Random(seed)
    calls = [("start", ("ros2", "test library"))]
    calls.append(("register_schema", ("pkg/msg/A", "ros2msg", b"float64 x\n")))
    calls.append(("register_channel", ("/a", "cdr", 1, {"k": "v", "offered_qos_profiles": "- x"})))
    t = 1_000_000_000
    channels = 1
    for i in range(n_messages):
        if i in (n_messages // 3, n_messages // 2):  # a topic appearing mid-recording
            calls.append(("register_schema", (f"pkg/msg/B{i}", "ros2msg", b"string s\n" * 3)))
            calls.append(("register_channel", (f"/b{i}", "cdr", 2 + channels - 1, {})))
            channels += 1
        t += rng.choice((0, 1, 50_000_000, 49_999_999))
        log_time = t - rng.choice((0, 0, 0, 7_000_000))  # now and then out of order
        size = rng.choice((0, 3, 8, 72, 1000, 16_156, rng.randrange(1, 40_000)))
        data = bytes(rng.getrandbits(8) for _ in range(min(size, 64))) * (size // 64 + 1)
        calls.append(
            ("add_message", (rng.randint(1, channels), log_time, data[:size], log_time + 5))
        )
    calls.append(("add_metadata", ("rosbag2", {"serialized_metadata": "a: 1\nb: [2, 3]\n"})))
    return calls


def run(writer, calls) -> None:
    for name, args in calls:
        if name == "start":
            writer.start(profile=args[0], library=args[1])
        elif name == "register_schema":
            writer.register_schema(name=args[0], encoding=args[1], data=args[2])
        elif name == "register_channel":
            writer.register_channel(
                topic=args[0], message_encoding=args[1], schema_id=args[2], metadata=args[3]
            )
        elif name == "add_message":
            writer.add_message(args[0], log_time=args[1], data=args[2], publish_time=args[3])
        else:
            writer.add_metadata(args[0], args[1])
    writer.finish()


def both(calls, chunk_size: int, compression: str) -> tuple[bytes, bytes]:
    ref, ours = io.BytesIO(), io.BytesIO()
    run(Writer(ref, chunk_size=chunk_size, compression=LIBRARY[compression]), calls)
    run(McapWriter(ours, chunk_size=chunk_size, compression=compression), calls)
    return ref.getvalue(), ours.getvalue()


@pytest.mark.parametrize("compression", ["", "lz4", "zstd"])
@pytest.mark.parametrize("chunk_size", [1, 4096, 100_000, 1 << 20])
def test_same_bytes_as_the_mcap_library(compression, chunk_size):
    calls = script(seed=chunk_size, n_messages=300)
    ref, ours = both(calls, chunk_size, compression)
    assert ours == ref
    # and the file reads back (the library's reader, the summary used)
    reader = make_reader(io.BytesIO(ours))
    stats = reader.get_summary().statistics
    assert stats.message_count == sum(1 for c in calls if c[0] == "add_message")
    assert sum(1 for _ in reader.iter_messages()) == stats.message_count


def test_no_messages_same_bytes():
    calls = script(seed=1, n_messages=0)
    ref, ours = both(calls, 1 << 20, "zstd")
    assert ours == ref


def test_refuses_unknown_compression_and_late_messages():
    with pytest.raises(McapWriterError, match="compression"):
        McapWriter(io.BytesIO(), compression="gzip")
    w = McapWriter(io.BytesIO())
    w.start("ros2", "x")
    w.finish()
    with pytest.raises(McapWriterError, match="after finish"):
        w.add_message(1, 0, b"", 0)


def started(stream, chunk_size: int, channels: int) -> McapWriter:
    """An uncompressed writer with one schema and ``channels`` channels (ids 1..channels)."""
    w = McapWriter(stream, chunk_size=chunk_size, compression="")
    w.start("ros2", "x")
    w.register_schema("s", "ros2msg", b"")
    for c in range(channels):
        w.register_channel(f"/c{c}", "cdr", 1, {})
    return w


@pytest.mark.parametrize("chunk_size", [1, 5000, 1 << 20])
def test_add_messages_is_add_message_for_each(chunk_size):
    """The per-block path (several messages at one time) writes what one-by-one writes."""
    rng = random.Random(chunk_size)
    blocks = [
        (
            1_000 + 50 * i,
            [(rng.randint(1, 3), rng.randbytes(rng.choice((8, 72, 4000)))) for _ in range(5)],
        )
        for i in range(200)
    ]
    one, many = io.BytesIO(), io.BytesIO()
    for stream, grouped in ((one, False), (many, True)):
        w = started(stream, chunk_size, 3)
        for t, msgs in blocks:
            if grouped:
                w.add_messages(msgs, t, t)
            else:
                for channel, data in msgs:
                    w.add_message(channel, t, data, t)
        w.finish()
    assert many.getvalue() == one.getvalue()


@pytest.mark.parametrize("chunk_size", [1, 5000, 37_000, 1 << 20])
def test_add_columns_is_add_messages_for_each_row(chunk_size):
    """The batch path (rows of messages from arrays, chunks ending inside rows and between
    them) writes what one call of add_messages per row writes, byte for byte."""
    import numpy as np

    rng = np.random.default_rng(chunk_size)
    widths = (16_160, 72, 12, 1_500)
    batches = []
    t = 5_000
    for b in (1, 7, 40, 3):
        times = t + 50 * np.arange(b) - rng.choice((0, 0, 7), b)  # now and then out of order
        t += 50 * b
        cols = [rng.integers(0, 256, (b, w), dtype=np.uint8) for w in widths]
        batches.append((times, cols))
    one, many = io.BytesIO(), io.BytesIO()
    for stream, columnar in ((one, False), (many, True)):
        w = started(stream, chunk_size, 5)
        w.add_messages([(5, b"first")], 4_000, 4_000)  # the chunk already holds a message
        for times, cols in batches:
            channels = [2, 1, 4, 3]
            if columnar:
                w.add_columns(channels, cols, times)
            else:
                for i, ti in enumerate(times):
                    w.add_messages(
                        [(c, col[i].tobytes()) for c, col in zip(channels, cols)], int(ti), int(ti)
                    )
        w.finish()
    assert many.getvalue() == one.getvalue()
