"""A chunked MCAP writer with a cheap message path (no rclpy).

:class:`McapWriter` writes the bytes ``mcap.writer.Writer`` (mcap 1.6.0, pinned) writes with
its defaults -- chunks with every message index, chunk CRCs, statistics, repeated schemas and
channels, chunk and metadata indexes, summary offsets, a summary CRC, no data-section CRC --
for the calls :class:`rotor_sim.bag_writer.BagWriter` makes (``tests/test_mcap_writer.py``
compares the two byte for byte).  The reason it exists: the library builds a ``Message``
object and a dozen small writes per message, about 25 us each on this machine, which was a
quarter of the time of an offline corpus bag; here a message is one ``struct.pack`` and two
appends.  Every record other than a message is encoded by the library's own record classes,
so the format knowledge stays there.
"""

from __future__ import annotations

import struct
import zlib
from typing import BinaryIO, Sequence

import lz4.frame
import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.writer import MCAP0_MAGIC

from .errors import RotorSimError

try:  # ISA-L's CRC-32: the same checksum as zlib's, about 25 times as fast (pinned, optional)
    from isal.isal_zlib import crc32
except ImportError:  # pragma: no cover - a user's environment without it
    crc32 = zlib.crc32

#: Chunk compressions by their MCAP name ("" = none).
COMPRESSORS = {"zstd": zstandard.compress, "lz4": lz4.frame.compress, "": None}
#: opcode, record length, channel id, sequence, log time, publish time (the Message record).
MESSAGE_HEAD = struct.Struct("<BQHIQQ")
_MESSAGE_FIXED = MESSAGE_HEAD.size - 9  # record length without the data
#: opcode, record length, start time, end time, uncompressed size, CRC, compression length.
CHUNK_HEAD = struct.Struct("<BQQQQII")
_CHUNK_FIXED = CHUNK_HEAD.size - 9 + 8  # record length without compression name and data
#: opcode, record length, channel id, records length (the MessageIndex record before its pairs).
INDEX_HEAD = struct.Struct("<BQHI")


class McapWriterError(RotorSimError):
    """The writer was used out of order (e.g. a message after :meth:`McapWriter.finish`)."""


class McapWriter:
    """Writes one MCAP file to ``stream`` (not closed by :meth:`finish`).

    Parameters
    ----------
    stream : binary file
        Open for writing, positioned at the start of the file.
    chunk_size : int
        A chunk is finished once its uncompressed records exceed this many bytes.
    compression : {"zstd", "lz4", ""}
        Chunk compression.
    """

    def __init__(self, stream: BinaryIO, chunk_size: int = 1 << 20, compression: str = "zstd"):
        if compression not in COMPRESSORS:
            raise McapWriterError(
                f"unknown chunk compression {compression!r}; allowed: zstd, lz4, ''"
            )
        self._stream = stream
        self._chunk_size = int(chunk_size)
        self._compression = compression
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        # The open chunk's records are buf[:pos]: one buffer, reused chunk after chunk, so that a
        # chunk's megabyte is neither reallocated as it grows nor faulted in afresh each time.
        self._buf = bytearray(min(self._chunk_size, 1 << 24) + (1 << 16))
        self._pos = 0
        # per channel, in order of first message in the chunk: [log_time, offset, ...]
        self._index: dict[int, list[int]] = {}
        self._chunk_messages = 0
        self._chunk_start = 0
        self._chunk_end = 0
        self._message_count = 0
        self._start_time = 0
        self._end_time = 0
        self._channel_counts: dict[int, int] = {}
        self._chunk_count = 0
        self._finished = False

    # -- records other than messages -------------------------------------------------------
    def _write(self, record) -> None:
        rb = RecordBuilder()
        record.write(rb)
        self._stream.write(rb.end())

    def _room(self, end: int) -> None:
        """Make the chunk buffer at least ``end`` bytes long (a record larger than the room)."""
        if end > len(self._buf):  # at least doubled: a growing chunk is not copied per record
            self._buf.extend(bytes(max(end - len(self._buf), len(self._buf))))

    def _into_chunk(self, record) -> None:
        rb = RecordBuilder()
        record.write(rb)
        raw = rb.end()
        end = self._pos + len(raw)
        self._room(end)
        self._buf[self._pos : end] = raw
        self._pos = end
        self._maybe_finish_chunk()

    def start(self, profile: str = "", library: str = "") -> None:
        """Write the magic and the header."""
        self._stream.write(MCAP0_MAGIC)
        self._write(Header(profile=profile, library=library))

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        """Add a schema (into the current chunk, and the summary); returns its id (1, 2, ...)."""
        schema = Schema(id=len(self._schemas) + 1, name=name, encoding=encoding, data=data)
        self._schemas.append(schema)
        self._into_chunk(schema)
        return schema.id

    def register_channel(
        self, topic: str, message_encoding: str, schema_id: int, metadata: dict[str, str]
    ) -> int:
        """Add a channel (into the current chunk, and the summary); returns its id (1, 2, ...)."""
        channel = Channel(
            id=len(self._channels) + 1,
            topic=topic,
            message_encoding=message_encoding,
            schema_id=schema_id,
            metadata=metadata,
        )
        self._channels.append(channel)
        self._into_chunk(channel)
        return channel.id

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """Write a Metadata record (outside chunks) and index it."""
        offset = self._stream.tell()
        rb = RecordBuilder()
        Metadata(name=name, metadata=data).write(rb)
        raw = rb.end()
        self._stream.write(raw)
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=len(raw), name=name))

    # -- the hot path ----------------------------------------------------------------------
    def add_message(
        self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int = 0
    ) -> None:
        """Append one message (times in ns) to the current chunk."""
        self.add_messages(((channel_id, data),), log_time, publish_time, sequence)

    def add_messages(self, messages, log_time: int, publish_time: int, sequence: int = 0) -> None:
        """:meth:`add_message` of each ``(channel_id, data)`` of ``messages``, all at the same
        times (ns): the same bytes, less work per message (one block of the rig at a time)."""
        if self._finished:
            raise McapWriterError("add_message after finish")
        if not messages:
            return
        if self._message_count:
            if log_time < self._start_time:
                self._start_time = log_time
        else:
            self._start_time = log_time
        if log_time > self._end_time:
            self._end_time = log_time
        self._message_count += len(messages)
        counts = self._channel_counts
        pack_into = MESSAGE_HEAD.pack_into
        head = MESSAGE_HEAD.size
        buf = self._buf
        pos = self._pos
        # every message of the call has the same log time: the chunk's time span once
        if self._chunk_messages:
            if log_time < self._chunk_start:
                self._chunk_start = log_time
            if log_time > self._chunk_end:
                self._chunk_end = log_time
        else:
            self._chunk_start = log_time
            self._chunk_end = max(0, log_time)
        for channel_id, data in messages:
            index = self._index.get(channel_id)
            if index is None:
                index = self._index[channel_id] = []
            index += (log_time, pos)
            end = pos + head + len(data)
            if end > len(buf):
                self._room(end)
            pack_into(
                buf,
                pos,
                Opcode.MESSAGE,
                _MESSAGE_FIXED + len(data),
                channel_id,
                sequence,
                log_time,
                publish_time,
            )
            buf[pos + head : end] = data
            pos = end
            self._chunk_messages += 1
            counts[channel_id] = counts.get(channel_id, 0) + 1
            if pos > self._chunk_size:
                self._pos = pos
                self._finish_chunk()
                pos = 0
                # the next message of the call, if any, opens the new chunk's span
                self._chunk_start = log_time
                self._chunk_end = max(0, log_time)
        self._pos = pos

    def add_columns(
        self, channel_ids: Sequence[int], columns: Sequence[np.ndarray], log_times: np.ndarray
    ) -> None:
        """:meth:`add_messages` of each row: row ``i`` is the messages ``columns[k][i]`` (uint8
        arrays of one length per column) on ``channel_ids[k]``, logged and published at
        ``log_times[i]`` (ns).  The same bytes, chunk boundaries included, with array copies
        for the rows that fit in the open chunk (a batch of the rig's blocks).
        """
        if self._finished:
            raise McapWriterError("add_message after finish")
        times = np.asarray(log_times, np.int64)
        b = times.size
        head = MESSAGE_HEAD.size
        starts = []  # each message's record offset in a row of records
        row = 0
        for col in columns:
            starts.append(row)
            row += head + col.shape[1]
        i = 0
        while i < b:
            # the rows in which no message ends past the chunk size: no chunk ends inside them
            k = min(b - i, (self._chunk_size - self._pos) // row) if row else b - i
            if k <= 0:  # the chunk ends inside this row: message by message, as ever
                t = int(times[i])
                self.add_messages([(c, col[i].data) for c, col in zip(channel_ids, columns)], t, t)
                i += 1
                continue
            self._put_rows(channel_ids, columns, times[i : i + k], i, starts, row)
            i += k

    def _put_rows(self, channel_ids, columns, times, first, starts, row) -> None:
        k = times.size
        pos = self._pos
        end = pos + k * row
        self._room(end)
        head = MESSAGE_HEAD.size
        stamp = times.astype("<u8").reshape(k, 1).view(np.uint8)
        dst = np.frombuffer(self._buf, np.uint8, count=k * row, offset=pos).reshape(k, row)
        try:
            for c, col, at in zip(channel_ids, columns, starts):
                size = col.shape[1]
                dst[:, at : at + head] = np.frombuffer(
                    MESSAGE_HEAD.pack(Opcode.MESSAGE, _MESSAGE_FIXED + size, c, 0, 0, 0),
                    np.uint8,
                )
                dst[:, at + head - 16 : at + head - 8] = stamp  # log time
                dst[:, at + head - 8 : at + head] = stamp  # publish time
                dst[:, at + head : at + head + size] = col[first : first + k]
        finally:
            del dst  # the buffer is exported while viewed: it could not grow again
        for c, at in zip(channel_ids, starts):
            pairs = np.empty((k, 2), np.int64)
            pairs[:, 0] = times
            pairs[:, 1] = pos + at + row * np.arange(k)
            index = self._index.get(c)
            if index is None:
                index = self._index[c] = []
            index += pairs.ravel().tolist()
            self._channel_counts[c] = self._channel_counts.get(c, 0) + k
        lo, hi = int(times.min()), int(times.max())
        if self._message_count:
            self._start_time = min(self._start_time, lo)
        else:
            self._start_time = lo
        self._end_time = max(self._end_time, hi)
        if self._chunk_messages:
            self._chunk_start = min(self._chunk_start, lo)
            self._chunk_end = max(self._chunk_end, hi)
        else:
            self._chunk_start = lo
            self._chunk_end = max(0, hi)
        n = k * len(starts)
        self._message_count += n
        self._chunk_messages += n
        self._pos = end

    # -- chunks and the summary ------------------------------------------------------------
    def _maybe_finish_chunk(self) -> None:
        if self._pos > self._chunk_size:
            self._finish_chunk()

    def _finish_chunk(self) -> None:
        if self._chunk_messages == 0:
            return  # schemas and channels stay for the next chunk, as the library does
        self._chunk_count += 1
        data = memoryview(self._buf)[: self._pos]  # the buffer is reused: released below
        try:
            compress = COMPRESSORS[self._compression]
            compressed = compress(data) if compress is not None else data
            # The Chunk record (as mcap.records.Chunk writes it), its header packed here so that
            # the chunk's megabyte goes to the file without the copies a RecordBuilder makes.
            name = self._compression.encode()
            head = (
                CHUNK_HEAD.pack(
                    Opcode.CHUNK,
                    _CHUNK_FIXED + len(name) + len(compressed),
                    self._chunk_start,
                    self._chunk_end,
                    len(data),
                    crc32(data),
                    len(name),
                )
                + name
                + struct.pack("<Q", len(compressed))
            )
            start = self._stream.tell()
            self._stream.write(head)
            self._stream.write(compressed)
            index_start = start + len(head) + len(compressed)
            offsets = {}
            parts = []
            at = index_start
            for channel_id, flat in self._index.items():
                offsets[channel_id] = at
                n = len(flat)
                parts.append(INDEX_HEAD.pack(Opcode.MESSAGE_INDEX, 6 + 8 * n, channel_id, 8 * n))
                parts.append(struct.pack(f"<{n}Q", *flat))
                at += INDEX_HEAD.size + 8 * n
            indexes = b"".join(parts)
            self._stream.write(indexes)
            self._chunk_indexes.append(
                ChunkIndex(
                    message_start_time=self._chunk_start,
                    message_end_time=self._chunk_end,
                    chunk_start_offset=start,
                    chunk_length=len(head) + len(compressed),
                    message_index_offsets=offsets,
                    message_index_length=len(indexes),
                    compression=self._compression,
                    compressed_size=len(compressed),
                    uncompressed_size=len(data),
                )
            )
        finally:
            data.release()  # else the buffer could not grow again
        self._pos = 0
        self._index = {}
        self._chunk_messages = 0
        self._chunk_start = self._chunk_end = 0

    def finish(self) -> None:
        """Finish the open chunk, then write the data end, the summary and the footer."""
        if self._finished:
            return
        self._finish_chunk()
        self._finished = True
        self._write(DataEnd(data_section_crc=0))
        summary_start = self._stream.tell()
        rb = RecordBuilder()
        offsets = []

        def group(opcode: Opcode, records) -> None:
            begin = rb.count
            for r in records:
                r.write(rb)
            offsets.append(
                SummaryOffset(
                    group_opcode=opcode,
                    group_start=summary_start + begin,
                    group_length=rb.count - begin,
                )
            )

        stats = Statistics(
            message_count=self._message_count,
            schema_count=len(self._schemas),
            channel_count=len(self._channels),
            attachment_count=0,
            metadata_count=len(self._metadata_indexes),
            chunk_count=self._chunk_count,
            message_start_time=self._start_time,
            message_end_time=self._end_time,
            channel_message_counts=dict(self._channel_counts),
        )
        group(Opcode.SCHEMA, self._schemas)
        group(Opcode.CHANNEL, self._channels)
        group(Opcode.STATISTICS, [stats])
        group(Opcode.CHUNK_INDEX, self._chunk_indexes)
        group(Opcode.ATTACHMENT_INDEX, [])
        group(Opcode.METADATA_INDEX, self._metadata_indexes)
        offset_start = summary_start + rb.count
        for o in offsets:
            o.write(rb)
        summary = rb.end()
        crc = zlib.crc32(
            struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, offset_start),
            zlib.crc32(summary),
        )
        self._stream.write(summary)
        self._write(
            Footer(summary_start=summary_start, summary_offset_start=offset_start, summary_crc=crc)
        )
        self._stream.write(MCAP0_MAGIC)
