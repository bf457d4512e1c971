"""An independent, byte-level reader and verifier of rosbag2-style MCAP bags (a test helper).

Written from the MCAP specification (https://mcap.dev/spec; the text is
``website/docs/spec/index.md`` and ``registry.md`` in github.com/foxglove/mcap),
*not* from any MCAP library: it imports neither ``rotor_sim`` nor the ``mcap``
package, so a bug shared by a writer and the reader that ships with it cannot
hide here.  Section names in the comments ("spec: Chunk (op=0x06)") refer to
that document.

* :func:`parse_file` walks one ``.mcap`` file record by record (opcode + uint64
  length), decompresses every chunk and parses the records inside it, and
  notes every structural problem it meets in :attr:`McapFile.errors` (it never
  raises on damaged input; a file cut short gets :attr:`McapFile.truncated_at`).
* :func:`verify_file` adds the cross-checks between records (message indexes
  against chunk contents, chunk indexes, statistics ...).
* :func:`verify_bag` does that for every file of a bag directory and checks
  ``metadata.yaml`` against what the files really hold.
* :func:`messages` yields ``(topic, log_time, data)`` of a bag in file order.

Every problem is one human-readable line, prefixed with the file it concerns:
``"<file name>: <what is wrong>"``; an empty list means the bag is perfect.
"""

from __future__ import annotations

import re
import struct
import zlib
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

import lz4.frame
import yaml
import zstandard

# spec: File Structure / Magic -- 0x89, M, C, A, P, 0x30, \r, \n at both ends of the file.
MAGIC = b"\x89MCAP0\r\n"

# spec: Records -- one-byte opcodes (0x00 is invalid, 0x80-0xFF are application extensions).
OP_HEADER = 0x01
OP_FOOTER = 0x02
OP_SCHEMA = 0x03
OP_CHANNEL = 0x04
OP_MESSAGE = 0x05
OP_CHUNK = 0x06
OP_MESSAGE_INDEX = 0x07
OP_CHUNK_INDEX = 0x08
OP_ATTACHMENT = 0x09
OP_ATTACHMENT_INDEX = 0x0A
OP_STATISTICS = 0x0B
OP_METADATA = 0x0C
OP_METADATA_INDEX = 0x0D
OP_SUMMARY_OFFSET = 0x0E
OP_DATA_END = 0x0F

OPCODE_NAMES = {
    OP_HEADER: "Header",
    OP_FOOTER: "Footer",
    OP_SCHEMA: "Schema",
    OP_CHANNEL: "Channel",
    OP_MESSAGE: "Message",
    OP_CHUNK: "Chunk",
    OP_MESSAGE_INDEX: "MessageIndex",
    OP_CHUNK_INDEX: "ChunkIndex",
    OP_ATTACHMENT: "Attachment",
    OP_ATTACHMENT_INDEX: "AttachmentIndex",
    OP_STATISTICS: "Statistics",
    OP_METADATA: "Metadata",
    OP_METADATA_INDEX: "MetadataIndex",
    OP_SUMMARY_OFFSET: "SummaryOffset",
    OP_DATA_END: "DataEnd",
}

# spec: File Structure / Data Section -- records allowed there.
DATA_SECTION_OPS = {
    OP_SCHEMA,
    OP_CHANNEL,
    OP_MESSAGE,
    OP_ATTACHMENT,
    OP_CHUNK,
    OP_MESSAGE_INDEX,
    OP_METADATA,
    OP_DATA_END,
}
# spec: File Structure / Summary Section -- records allowed there.
SUMMARY_SECTION_OPS = {
    OP_SCHEMA,
    OP_CHANNEL,
    OP_CHUNK_INDEX,
    OP_ATTACHMENT_INDEX,
    OP_STATISTICS,
    OP_METADATA_INDEX,
}
# spec: Chunk (op=0x06) -- "A Chunk contains a batch of Schema, Channel, and Message records."
CHUNK_OPS = {OP_SCHEMA, OP_CHANNEL, OP_MESSAGE}

RECORD_PREFIX = 9  # spec: Records -- <uint8 opcode><uint64 content length>
FOOTER_CONTENT = 8 + 8 + 4  # spec: Footer (op=0x02) -- never extended


def _opname(op: int) -> str:
    return OPCODE_NAMES.get(op, f"opcode 0x{op:02x}")


# -- records -------------------------------------------------------------------------------------
@dataclass
class Header:  # spec: Header (op=0x01)
    profile: str
    library: str
    offset: int = 0


@dataclass
class Footer:  # spec: Footer (op=0x02)
    summary_start: int
    summary_offset_start: int
    summary_crc: int
    offset: int = 0


@dataclass
class Schema:  # spec: Schema (op=0x03)
    id: int
    name: str
    encoding: str
    data: bytes
    offset: int = 0

    def key(self):
        return (self.id, self.name, self.encoding, self.data)


@dataclass
class Channel:  # spec: Channel (op=0x04)
    id: int
    schema_id: int
    topic: str
    message_encoding: str
    metadata: dict
    offset: int = 0

    def key(self):
        return (
            self.id,
            self.schema_id,
            self.topic,
            self.message_encoding,
            tuple(sorted(self.metadata.items())),
        )


@dataclass
class Message:  # spec: Message (op=0x05)
    channel_id: int
    sequence: int
    log_time: int
    publish_time: int
    data: bytes | None
    offset: int = 0  # record offset: in the file, or in the chunk's uncompressed records
    chunk_offset: int | None = (
        None  # file offset of the enclosing Chunk record; None outside chunks
    )
    data_size: int = 0


@dataclass
class MessageIndex:  # spec: Message Index (op=0x07)
    channel_id: int
    records: list  # [(log_time, offset in the uncompressed chunk records)]
    offset: int = 0
    length: int = 0  # whole record, prefix included


@dataclass
class Chunk:  # spec: Chunk (op=0x06)
    message_start_time: int
    message_end_time: int
    uncompressed_size: int
    uncompressed_crc: int
    compression: str
    compressed_size: int
    offset: int = 0
    length: int = 0  # whole record, prefix included
    records_offset: int = 0  # file offset of the (compressed) records bytes
    actual_size: int | None = None  # size after decompression (None: did not decompress)
    actual_crc: int | None = None
    error: str | None = None  # decompression failure
    problems: list = field(default_factory=list)  # everything wrong found while opening it
    inner_truncated_at: int | None = None
    messages: list = field(default_factory=list)
    schemas: list = field(default_factory=list)
    channels: list = field(default_factory=list)
    message_indexes: list = field(
        default_factory=list
    )  # the MessageIndex records following the chunk

    @property
    def index(self) -> dict[int, list[tuple[int, int]]]:
        """channel_id -> [(log_time, offset)] from the Message Index records after this chunk."""
        out: dict[int, list] = defaultdict(list)
        for mi in self.message_indexes:
            out[mi.channel_id].extend(mi.records)
        return dict(out)

    @property
    def index_message_count(self) -> int:
        return sum(len(mi.records) for mi in self.message_indexes)


@dataclass
class ChunkIndex:  # spec: Chunk Index (op=0x08)
    message_start_time: int
    message_end_time: int
    chunk_start_offset: int
    chunk_length: int
    message_index_offsets: dict
    message_index_length: int
    compression: str
    compressed_size: int
    uncompressed_size: int
    offset: int = 0


@dataclass
class Attachment:  # spec: Attachment (op=0x09)
    log_time: int
    create_time: int
    name: str
    media_type: str
    data_size: int
    crc: int
    actual_crc: int
    offset: int = 0
    length: int = 0


@dataclass
class AttachmentIndex:  # spec: Attachment Index (op=0x0A)
    attachment_offset: int
    attachment_length: int
    log_time: int
    create_time: int
    data_size: int
    name: str
    media_type: str
    offset: int = 0


@dataclass
class Statistics:  # spec: Statistics (op=0x0B)
    message_count: int
    schema_count: int
    channel_count: int
    attachment_count: int
    metadata_count: int
    chunk_count: int
    message_start_time: int
    message_end_time: int
    channel_message_counts: dict
    offset: int = 0


@dataclass
class Metadata:  # spec: Metadata (op=0x0C)
    name: str
    metadata: dict
    offset: int = 0
    length: int = 0


@dataclass
class MetadataIndex:  # spec: Metadata Index (op=0x0D)
    metadata_offset: int
    metadata_length: int
    name: str
    offset: int = 0


@dataclass
class SummaryOffset:  # spec: Summary Offset (op=0x0E)
    group_opcode: int
    group_start: int
    group_length: int
    offset: int = 0


@dataclass
class DataEnd:  # spec: Data End (op=0x0F)
    data_section_crc: int
    offset: int = 0


@dataclass
class RecordRef:
    opcode: int
    offset: int
    length: int  # whole record, prefix included
    section: str = "data"  # "data", "summary" or "summary_offset"


@dataclass
class McapFile:
    path: Path
    size: int = 0
    leading_magic: bool = False
    trailing_magic: bool = False
    header: Header | None = None
    footer: Footer | None = None
    data_end: DataEnd | None = None
    records: list = field(
        default_factory=list
    )  # RecordRef of every top-level record, in file order
    schemas: dict = field(
        default_factory=dict
    )  # id -> Schema (first definition, data section and chunks)
    channels: dict = field(default_factory=dict)  # id -> Channel
    summary_schemas: list = field(default_factory=list)
    summary_channels: list = field(default_factory=list)
    chunks: list = field(default_factory=list)
    messages: list = field(default_factory=list)  # Message records outside chunks
    chunk_indexes: list = field(default_factory=list)
    attachments: list = field(default_factory=list)
    attachment_indexes: list = field(default_factory=list)
    statistics: list = field(default_factory=list)
    metadata: list = field(default_factory=list)
    metadata_indexes: list = field(default_factory=list)
    summary_offsets: list = field(default_factory=list)
    orphan_message_indexes: list = field(
        default_factory=list
    )  # MessageIndex not following a chunk
    truncated_at: int | None = None
    errors: list = field(default_factory=list)

    @property
    def complete(self) -> bool:
        return (
            self.leading_magic
            and self.footer is not None
            and self.trailing_magic
            and self.truncated_at is None
        )

    def all_messages(self) -> list[Message]:
        """Every message (in chunks and outside), in file order."""
        out = [((m.offset, -1), m) for m in self.messages]
        for c in self.chunks:
            out.extend(((c.offset, m.offset), m) for m in c.messages)
        out.sort(key=lambda p: p[0])
        return [m for _, m in out]

    def topic_of(self, channel_id: int) -> str | None:
        ch = self.channels.get(channel_id)
        if ch is None:
            ch = next((c for c in self.summary_channels if c.id == channel_id), None)
        return ch.topic if ch is not None else None


# -- serialization (spec: Serialization) ------------------------------------------------------------
class _Overrun(Exception):
    """A field runs past the end of its record."""


class _Cursor:
    """Little-endian reader over ``buf[pos:end]`` (spec: Serialization / Fixed-width types)."""

    def __init__(self, buf, pos: int, end: int) -> None:
        self.buf, self.pos, self.end = buf, pos, end

    def take(self, n: int) -> memoryview:
        if n < 0 or self.pos + n > self.end:
            raise _Overrun(
                f"field of {n} bytes at offset {self.pos} runs past the record end {self.end}"
            )
        v = self.buf[self.pos : self.pos + n]
        self.pos += n
        return v

    def u8(self) -> int:
        return self.take(1)[0]

    def u16(self) -> int:
        return struct.unpack("<H", self.take(2))[0]

    def u32(self) -> int:
        return struct.unpack("<I", self.take(4))[0]

    def u64(self) -> int:
        return struct.unpack("<Q", self.take(8))[0]

    def string(self) -> str:  # spec: Serialization / String -- uint32 byte length + UTF-8
        raw = bytes(self.take(self.u32()))
        try:
            return raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise _Overrun(
                f"string at offset {self.pos - len(raw)} is not UTF-8 ({exc.reason})"
            ) from None

    def bytes4(self) -> memoryview:  # uint32 length-prefixed Bytes
        return self.take(self.u32())

    def bytes8(self) -> memoryview:  # uint64 length-prefixed Bytes
        return self.take(self.u64())

    def rest(self) -> memoryview:
        return self.take(self.end - self.pos)

    def _sized(
        self,
    ) -> "_Cursor":  # spec: Serialization / Array, Map -- uint32 byte length of the entries
        n = self.u32()
        sub = _Cursor(self.buf, self.pos, self.pos + n)
        self.take(n)
        return sub

    def map_str_str(self) -> dict:  # spec: Map<string, string>
        sub, out = self._sized(), {}
        while sub.pos < sub.end:
            k = sub.string()
            out[k] = sub.string()
        return out

    def map_u16_u64(self) -> dict:  # spec: Map<uint16, uint64>
        sub, out = self._sized(), {}
        while sub.pos < sub.end:
            k = sub.u16()
            out[k] = sub.u64()
        return out

    def array_time_offset(self) -> list:  # spec: Array<Tuple<Timestamp, uint64>>
        sub, out = self._sized(), []
        while sub.pos < sub.end:
            t = sub.u64()
            out.append((t, sub.u64()))
        return out


def _parse_record(op: int, buf, start: int, end: int, offset: int, keep_data: bool):
    """The content ``buf[start:end]`` of one record (opcode ``op``, prefix at ``offset``) as a dataclass.

    Unknown trailing bytes are ignored (spec: Records -- "Records may be extended by
    adding new fields at the end of existing fields. Readers should ignore any unknown fields.").
    Returns None for unknown opcodes.  Raises _Overrun on a malformed record.
    """
    c = _Cursor(buf, start, end)
    length = RECORD_PREFIX + end - start
    if op == OP_HEADER:
        return Header(c.string(), c.string(), offset)
    if op == OP_FOOTER:
        return Footer(c.u64(), c.u64(), c.u32(), offset)
    if op == OP_SCHEMA:
        return Schema(c.u16(), c.string(), c.string(), bytes(c.bytes4()), offset)
    if op == OP_CHANNEL:
        return Channel(c.u16(), c.u16(), c.string(), c.string(), c.map_str_str(), offset)
    if op == OP_MESSAGE:
        ch, seq, lt, pt = c.u16(), c.u32(), c.u64(), c.u64()
        data = c.rest()  # spec: Message -- data is the rest of the record (never extended)
        return Message(
            ch, seq, lt, pt, bytes(data) if keep_data else None, offset, None, len(data)
        )
    if op == OP_CHUNK:
        st, et, usize, ucrc, comp = c.u64(), c.u64(), c.u64(), c.u32(), c.string()
        n = c.u64()
        rec_off = c.pos
        c.take(n)
        ch = Chunk(st, et, usize, ucrc, comp, n, offset, length, rec_off)
        return ch
    if op == OP_MESSAGE_INDEX:
        return MessageIndex(c.u16(), c.array_time_offset(), offset, length)
    if op == OP_CHUNK_INDEX:
        return ChunkIndex(
            c.u64(),
            c.u64(),
            c.u64(),
            c.u64(),
            c.map_u16_u64(),
            c.u64(),
            c.string(),
            c.u64(),
            c.u64(),
            offset,
        )
    if op == OP_ATTACHMENT:
        lt, ct, name, media = c.u64(), c.u64(), c.string(), c.string()
        data = c.bytes8()
        crc_end = c.pos
        crc = c.u32()
        # spec: Attachment -- "CRC32 checksum of preceding fields in the record"
        actual = zlib.crc32(buf[start:crc_end])
        return Attachment(lt, ct, name, media, len(data), crc, actual, offset, length)
    if op == OP_ATTACHMENT_INDEX:
        return AttachmentIndex(
            c.u64(), c.u64(), c.u64(), c.u64(), c.u64(), c.string(), c.string(), offset
        )
    if op == OP_STATISTICS:
        return Statistics(
            c.u64(),
            c.u16(),
            c.u32(),
            c.u32(),
            c.u32(),
            c.u32(),
            c.u64(),
            c.u64(),
            c.map_u16_u64(),
            offset,
        )
    if op == OP_METADATA:
        return Metadata(c.string(), c.map_str_str(), offset, length)
    if op == OP_METADATA_INDEX:
        return MetadataIndex(c.u64(), c.u64(), c.string(), offset)
    if op == OP_SUMMARY_OFFSET:
        return SummaryOffset(c.u8(), c.u64(), c.u64(), offset)
    if op == OP_DATA_END:
        return DataEnd(c.u32(), offset)
    return None


# -- compression (spec: Chunk; registry.md "Compression formats": lz4, zstd, "" = none) --------------
def _zstd_decompress(data) -> bytes:
    """All Zstandard frames of ``data``; an incomplete frame is an error (zstd alone would return b"")."""
    out, rest = [], bytes(data)
    dctx = zstandard.ZstdDecompressor()
    while True:
        obj = dctx.decompressobj()
        out.append(obj.decompress(rest))
        if not obj.eof:
            raise ValueError("incomplete zstd frame (payload cut short or not zstd)")
        rest = obj.unused_data
        if not rest:
            return b"".join(out)


def decompress(compression: str, data) -> bytes:
    if compression == "":
        return bytes(data)
    if compression == "zstd":
        return _zstd_decompress(data)
    if compression == "lz4":
        return lz4.frame.decompress(bytes(data))
    raise ValueError(f"unsupported compression {compression!r} (known: '', 'zstd', 'lz4')")


def _open_chunk(
    mf: McapFile, chunk: Chunk, buf, known_schemas: set, known_channels: set, keep_data: bool
) -> None:
    """Decompress a chunk and parse its records (spec: Chunk (op=0x06))."""
    where = f"chunk {len(mf.chunks) - 1} at offset {chunk.offset}"
    payload = buf[chunk.records_offset : chunk.records_offset + chunk.compressed_size]
    try:
        raw = decompress(chunk.compression, payload)
    except Exception as exc:  # noqa: BLE001 - zstd/lz4 raise their own error types
        chunk.error = (
            f"{where}: cannot decompress {chunk.compression or 'uncompressed'} records: {exc}"
        )
        chunk.problems.append(chunk.error)
        return
    chunk.actual_size = len(raw)
    chunk.actual_crc = zlib.crc32(raw)
    # spec: Chunk -- uncompressed_size: "Uncompressed size of the records field"
    if chunk.uncompressed_size != len(raw):
        chunk.problems.append(
            f"{where}: uncompressed_size field says {chunk.uncompressed_size} bytes but the "
            f"{chunk.compression or 'uncompressed'} records hold {len(raw)} bytes"
        )
    # spec: Chunk -- uncompressed_crc: "A value of zero indicates that CRC validation should not be performed."
    if chunk.uncompressed_crc != 0 and chunk.uncompressed_crc != chunk.actual_crc:
        chunk.problems.append(
            f"{where}: CRC mismatch: uncompressed_crc field 0x{chunk.uncompressed_crc:08x}, "
            f"records have CRC32 0x{chunk.actual_crc:08x}"
        )
    mv = memoryview(raw)
    pos, end = 0, len(raw)
    while pos < end:
        if pos + RECORD_PREFIX > end:
            chunk.inner_truncated_at = pos
            chunk.problems.append(
                f"{where}: record prefix truncated at uncompressed offset {pos} "
                f"({end - pos} bytes left, 9 needed)"
            )
            break
        op = mv[pos]
        n = struct.unpack_from("<Q", mv, pos + 1)[0]
        if pos + RECORD_PREFIX + n > end:
            chunk.inner_truncated_at = pos
            chunk.problems.append(
                f"{where}: {_opname(op)} record at uncompressed offset {pos} needs "
                f"{RECORD_PREFIX + n} bytes, only {end - pos} left (records truncated)"
            )
            break
        if op == 0:
            chunk.problems.append(
                f"{where}: invalid opcode 0x00 at uncompressed offset {pos}; rest of chunk skipped"
            )
            break
        if op not in CHUNK_OPS and op < 0x80:
            chunk.problems.append(
                f"{where}: {_opname(op)} record at uncompressed offset {pos} is not allowed in a "
                f"chunk (only Schema, Channel, Message)"
            )
        try:
            rec = _parse_record(
                op, mv, pos + RECORD_PREFIX, pos + RECORD_PREFIX + n, pos, keep_data
            )
        except _Overrun as exc:
            chunk.problems.append(
                f"{where}: malformed {_opname(op)} record at uncompressed offset {pos}: {exc}"
            )
            rec = None
        if isinstance(rec, Message):
            rec.chunk_offset = chunk.offset
            chunk.messages.append(rec)
            # spec: Chunk -- "All messages in the chunk must reference channels recorded earlier in the file"
            if rec.channel_id not in known_channels:
                chunk.problems.append(
                    f"{where}: message at uncompressed offset {pos} is on channel "
                    f"{rec.channel_id}, which no earlier Channel record defines"
                )
        elif isinstance(rec, Schema):
            chunk.schemas.append(rec)
            _define(mf, mf.schemas, rec, f"{where}, uncompressed offset {pos}")
            known_schemas.add(rec.id)
        elif isinstance(rec, Channel):
            chunk.channels.append(rec)
            _check_channel_schema(mf, rec, known_schemas, f"{where}, uncompressed offset {pos}")
            _define(mf, mf.channels, rec, f"{where}, uncompressed offset {pos}")
            known_channels.add(rec.id)
        pos += RECORD_PREFIX + n


def _define(mf: McapFile, table: dict, rec, where: str) -> None:
    """spec: Schema / Channel -- "Any two ... records sharing a common ID must be identical"."""
    kind = type(rec).__name__
    if kind == "Schema" and rec.id == 0:
        mf.errors.append(f"{where}: Schema record with id 0 (invalid, spec: Schema)")
        return
    old = table.get(rec.id)
    if old is None:
        table[rec.id] = rec
    elif old.key() != rec.key():
        mf.errors.append(
            f"{where}: {kind} id {rec.id} redefined differently (first at offset {old.offset})"
        )


def _check_channel_schema(mf: McapFile, ch: Channel, known_schemas: set, where: str) -> None:
    # spec: Schema -- "A Schema record must occur at least once in the file prior to any Channel referring to its ID."
    if ch.schema_id != 0 and ch.schema_id not in known_schemas:
        mf.errors.append(
            f"{where}: Channel {ch.id} ({ch.topic}) refers to schema {ch.schema_id}, "
            f"which no earlier Schema record defines"
        )


# -- the file -----------------------------------------------------------------------------------------
def parse_file(path, keep_data: bool = True) -> McapFile:
    """Parse one MCAP file from its bytes; never raises on damaged content (see :attr:`McapFile.errors`).

    ``keep_data=False`` drops message payloads (``Message.data`` is None) to save memory.
    """
    path = Path(path)
    buf = path.read_bytes()
    mf = McapFile(path, len(buf))
    mv = memoryview(buf)
    size = len(buf)

    # spec: File Structure / Magic
    if buf[:8] == MAGIC:
        mf.leading_magic = True
    elif size < 8 and MAGIC.startswith(buf):
        mf.truncated_at = 0
        mf.errors.append(
            f"truncated at offset 0: {size} bytes, shorter than the 8-byte leading magic; "
            f"no Footer (file incomplete)"
        )
        return mf
    else:
        mf.errors.append(
            f"leading magic missing: file starts with {buf[:8].hex()} instead of {MAGIC.hex()} "
            f"(not an MCAP file)"
        )
        return mf

    known_schemas: set = set()
    known_channels: set = set()
    section = "data"
    last_chunk: Chunk | None = None  # the chunk the current run of Message Index records follows
    pos = 8
    first = True
    while True:
        if pos + RECORD_PREFIX > size:
            mf.truncated_at = pos
            what = (
                "at a record boundary"
                if pos == size
                else f"inside a record prefix ({size - pos} of 9 bytes)"
            )
            mf.errors.append(
                f"truncated at offset {pos} ({what}); no Footer record (file incomplete)"
            )
            break
        op = mv[pos]
        n = struct.unpack_from("<Q", mv, pos + 1)[0]
        if pos + RECORD_PREFIX + n > size:
            mf.truncated_at = pos
            mf.errors.append(
                f"truncated at offset {pos}: {_opname(op)} record needs {RECORD_PREFIX + n} bytes, "
                f"only {size - pos} left; no Footer record (file incomplete)"
            )
            break
        if op == 0:
            # spec: Records -- "0x00 is not a valid opcode." (e.g. a zero-filled tail after a crash)
            mf.errors.append(
                f"invalid opcode 0x00 at offset {pos} (zero-filled or corrupt data); stopped parsing, "
                f"no Footer read (file incomplete)"
            )
            mf.truncated_at = pos
            break
        ref = RecordRef(op, pos, RECORD_PREFIX + n)
        mf.records.append(ref)
        where = f"{_opname(op)} record at offset {pos}"
        if first and op != OP_HEADER:
            # spec: File Structure / Header -- "The first record after the leading magic bytes is the Header record."
            mf.errors.append(f"first record at offset {pos} is {_opname(op)}, not Header")
        first = False
        try:
            rec = _parse_record(
                op, mv, pos + RECORD_PREFIX, pos + RECORD_PREFIX + n, pos, keep_data
            )
        except _Overrun as exc:
            mf.errors.append(f"malformed {where}: {exc}")
            rec = None

        # which section are we in (spec: File Structure; Data End; Footer)
        if op == OP_DATA_END:
            section = "data"
        elif mf.data_end is not None and section == "data":
            section = "summary"
        if op == OP_SUMMARY_OFFSET:
            section = "summary_offset"
        ref.section = section if op != OP_FOOTER else "footer"
        if op < 0x80 and op != OP_FOOTER and op != OP_HEADER:
            allowed = {
                "data": DATA_SECTION_OPS,
                "summary": SUMMARY_SECTION_OPS,
                "summary_offset": {OP_SUMMARY_OFFSET},
            }[section]
            if op not in allowed:
                mf.errors.append(
                    f"{where} is not allowed in the {section.replace('_', ' ')} section"
                )
        if op == OP_HEADER and pos != 8:
            mf.errors.append(f"{where}: a second Header record")

        if op != OP_MESSAGE_INDEX:
            if op != OP_CHUNK:
                last_chunk = None
        if rec is None:
            pass
        elif op == OP_HEADER:
            if mf.header is None:
                mf.header = rec
        elif op == OP_SCHEMA:
            if section == "data":
                _define(mf, mf.schemas, rec, where)
                known_schemas.add(rec.id)
            else:
                mf.summary_schemas.append(rec)
        elif op == OP_CHANNEL:
            if section == "data":
                _check_channel_schema(mf, rec, known_schemas, where)
                _define(mf, mf.channels, rec, where)
                known_channels.add(rec.id)
            else:
                mf.summary_channels.append(rec)
        elif op == OP_MESSAGE:
            mf.messages.append(rec)
            if rec.channel_id not in known_channels:
                mf.errors.append(
                    f"{where}: message on channel {rec.channel_id}, which no earlier Channel record "
                    f"defines"
                )
        elif op == OP_CHUNK:
            mf.chunks.append(rec)
            _open_chunk(mf, rec, mv, known_schemas, known_channels, keep_data)
            mf.errors.extend(rec.problems)
            last_chunk = rec
        elif op == OP_MESSAGE_INDEX:
            # spec: Message Index -- "A sequence of Message Index records occurs immediately after each chunk."
            if last_chunk is None:
                mf.orphan_message_indexes.append(rec)
                mf.errors.append(
                    f"{where} (channel {rec.channel_id}) does not follow a Chunk or its Message Index "
                    f"records"
                )
            else:
                last_chunk.message_indexes.append(rec)
        elif op == OP_CHUNK_INDEX:
            mf.chunk_indexes.append(rec)
        elif op == OP_ATTACHMENT:
            mf.attachments.append(rec)
            if rec.crc != 0 and rec.crc != rec.actual_crc:
                mf.errors.append(
                    f"{where}: attachment {rec.name!r} CRC mismatch (field 0x{rec.crc:08x}, "
                    f"content 0x{rec.actual_crc:08x})"
                )
        elif op == OP_ATTACHMENT_INDEX:
            mf.attachment_indexes.append(rec)
        elif op == OP_STATISTICS:
            mf.statistics.append(rec)
        elif op == OP_METADATA:
            mf.metadata.append(rec)
        elif op == OP_METADATA_INDEX:
            mf.metadata_indexes.append(rec)
        elif op == OP_SUMMARY_OFFSET:
            mf.summary_offsets.append(rec)
        elif op == OP_DATA_END:
            if mf.data_end is not None:
                mf.errors.append(f"{where}: a second DataEnd record")
            mf.data_end = rec
            # spec: Data End -- data_section_crc: "CRC32 of all bytes from the beginning of the file up to the
            # DataEnd record. A value of 0 indicates the CRC32 is not available."
            if rec.data_section_crc != 0:
                actual = zlib.crc32(mv[:pos])
                if actual != rec.data_section_crc:
                    mf.errors.append(
                        f"{where}: data section CRC mismatch (field 0x{rec.data_section_crc:08x}, "
                        f"bytes 0..{pos} have 0x{actual:08x})"
                    )
        elif op == OP_FOOTER:
            mf.footer = rec
            if n != FOOTER_CONTENT:
                mf.errors.append(
                    f"{where}: content is {n} bytes, a Footer has exactly {FOOTER_CONTENT}"
                )
        pos += RECORD_PREFIX + n
        if op == OP_FOOTER:
            break

    if mf.footer is not None:
        # spec: Footer -- "The last record before the trailing magic bytes is the Footer record."
        tail = buf[pos:]
        if tail[:8] == MAGIC:
            mf.trailing_magic = True
            if len(tail) > 8:
                mf.errors.append(
                    f"{len(tail) - 8} unexpected bytes after the trailing magic at offset {pos + 8}"
                )
        elif MAGIC.startswith(tail):
            mf.truncated_at = pos
            mf.errors.append(
                f"truncated at offset {pos}: trailing magic missing after the Footer "
                f"({len(tail)} of 8 bytes) (file incomplete)"
            )
        else:
            mf.errors.append(
                f"trailing magic missing after the Footer at offset {pos}: found {tail[:8].hex()}"
            )
        _check_footer_and_summary(mf, mv)
    return mf


def _check_footer_and_summary(mf: McapFile, mv) -> None:
    f = mf.footer
    where = f"Footer at offset {f.offset}"
    # spec: File Structure / Data Section -- "The last record in the data section MUST be the Data End record."
    if mf.data_end is None:
        mf.errors.append(f"no DataEnd record before the {where}")
    summary_refs = [r for r in mf.records if r.section == "summary"]
    offset_refs = [r for r in mf.records if r.section == "summary_offset"]
    # spec: Footer -- summary_start: "Byte offset of the start of file to the first record in the summary
    # section. If there are no records in the summary section this should be 0."
    want = summary_refs[0].offset if summary_refs else 0
    if f.summary_start != want:
        mf.errors.append(
            f"{where}: summary_start is {f.summary_start}, the summary section starts at {want}"
        )
    want = offset_refs[0].offset if offset_refs else 0
    if f.summary_offset_start != want:
        mf.errors.append(
            f"{where}: summary_offset_start is {f.summary_offset_start}, the summary offset section "
            f"starts at {want}"
        )
    # spec: Footer -- summary_crc: "A CRC32 of all bytes from the start of the Summary section up through and
    # including the end of the previous field (summary_offset_start) in the footer record. A value of 0
    # indicates the CRC32 is not available."
    if f.summary_crc != 0:
        start = (
            f.summary_start
            if f.summary_start
            else (offset_refs[0].offset if offset_refs else f.offset)
        )
        stop = f.offset + RECORD_PREFIX + 8 + 8
        if not 0 < start <= f.offset:
            mf.errors.append(
                f"{where}: summary_start {f.summary_start} is outside the file's records; "
                f"summary CRC not checked"
            )
        else:
            actual = zlib.crc32(mv[start:stop])
            if actual != f.summary_crc:
                mf.errors.append(
                    f"{where}: summary CRC mismatch (field 0x{f.summary_crc:08x}, bytes {start}..{stop} "
                    f"have 0x{actual:08x})"
                )
    # spec: Summary Section -- "All records in the summary section MUST be grouped by opcode."
    seen, prev = set(), None
    for r in summary_refs:
        if r.opcode != prev and r.opcode in seen:
            mf.errors.append(
                f"summary section: {_opname(r.opcode)} records at offset {r.offset} are not grouped "
                f"with the earlier ones"
            )
        seen.add(r.opcode)
        prev = r.opcode
    # spec: Summary Offset (op=0x0E) -- group_start/group_length locate the group of records with group_opcode.
    by_start = {r.offset: r for r in mf.records}
    for so in mf.summary_offsets:
        w = f"SummaryOffset at offset {so.offset} ({_opname(so.group_opcode)})"
        group = [r for r in summary_refs if r.opcode == so.group_opcode]
        if so.group_length == 0:
            if group:
                mf.errors.append(
                    f"{w}: group_length 0, but the summary holds {len(group)} such records"
                )
            continue
        got, p, stop = [], so.group_start, so.group_start + so.group_length
        while p < stop and p in by_start:
            got.append(by_start[p])
            p += by_start[p].length
        if p != stop:
            mf.errors.append(
                f"{w}: group {so.group_start}..{stop} does not line up with record boundaries"
            )
        elif any(r.opcode != so.group_opcode for r in got):
            mf.errors.append(f"{w}: group {so.group_start}..{stop} holds records of other opcodes")
        elif [r.offset for r in got] != [r.offset for r in group]:
            mf.errors.append(
                f"{w}: group covers {len(got)} records, the summary holds {len(group)}"
            )


# -- cross-checks -----------------------------------------------------------------------------------
def chunk_fields(c: "Chunk") -> dict:
    """File offsets of a Chunk record's fields (spec: Chunk (op=0x06)), for tests that edit them."""
    base = c.offset + 9  # opcode (1) and record length (8)
    return {
        "start": base,
        "end": base + 8,
        "usize": base + 16,
        "crc": base + 24,
        "records_len": base + 32 + len(c.compression),
        "records": base + 40 + len(c.compression),
    }


def verify_file(path_or_file) -> list[str]:
    """Every problem of one MCAP file, each as ``"<file name>: <problem>"``."""
    mf = (
        path_or_file
        if isinstance(path_or_file, McapFile)
        else parse_file(path_or_file, keep_data=False)
    )
    return [f"{mf.path.name}: {p}" for p in _file_problems(mf)]


def _file_problems(mf: McapFile) -> list[str]:
    out = list(mf.errors)
    if not mf.leading_magic:
        return out
    msgs = mf.all_messages()

    # -- chunks against their message indexes (spec: Chunk; Message Index) ---------------------------
    for i, c in enumerate(mf.chunks):
        where = f"chunk {i} at offset {c.offset}"
        claimed = c.index_message_count
        # a chunk that decompresses to nothing while its index (or its time range) says it holds messages:
        # the "empty zstd frame" defect.
        if c.error is None and not c.messages and claimed:
            out.append(
                f"{where} is empty (uncompressed_size {c.uncompressed_size}, {c.actual_size} bytes of records, "
                f"no messages) but its message index claims {claimed} messages"
            )
        if c.error is None and c.actual_size == 0 and not claimed:
            out.append(f"{where} is empty (no records at all)")
        # spec: Message Index -- "Exactly one Message Index record must exist in the sequence for every channel on
        # which a message occurs inside the chunk."
        per_channel = Counter(mi.channel_id for mi in c.message_indexes)
        for ch, k in sorted(per_channel.items()):
            if k > 1:
                out.append(
                    f"{where}: {k} Message Index records for channel {ch} (exactly one allowed)"
                )
        for mi in c.message_indexes:
            bad = sorted(
                {o for _, o in mi.records}
                - {m.offset for m in c.messages if m.channel_id == mi.channel_id}
            )
            if bad and c.error is None:
                out.append(
                    f"{where}: Message Index at offset {mi.offset} (channel {mi.channel_id}) points at "
                    f"{len(bad)} offsets with no message of that channel there, first {bad[0]}"
                )
        if c.error is None:
            indexed = {(ch, t, o) for ch, recs in c.index.items() for t, o in recs}
            found = {(m.channel_id, m.log_time, m.offset) for m in c.messages}
            if c.message_indexes and indexed != found:
                missing, extra = sorted(found - indexed), sorted(indexed - found)
                detail = []
                if missing:
                    detail.append(
                        f"{len(missing)} messages in the chunk are not indexed (first: channel "
                        f"{missing[0][0]}, log_time {missing[0][1]}, offset {missing[0][2]})"
                    )
                if extra:
                    detail.append(
                        f"{len(extra)} index entries match no message (first: channel {extra[0][0]}, "
                        f"log_time {extra[0][1]}, offset {extra[0][2]})"
                    )
                out.append(
                    f"{where}: message index does not match the chunk's messages: "
                    + "; ".join(detail)
                )
            if mf.chunk_indexes and not c.message_indexes and c.messages:
                out.append(
                    f"{where}: holds {len(c.messages)} messages but no Message Index records follow it"
                )
            counts_found = Counter(m.channel_id for m in c.messages)
            counts_index = Counter({ch: len(r) for ch, r in c.index.items() if r})
            if c.message_indexes and counts_found != counts_index:
                out.append(
                    f"{where}: messages per channel {dict(sorted(counts_found.items()))} but the message "
                    f"index counts {dict(sorted(counts_index.items()))}"
                )
            # spec: Chunk -- message_start_time / message_end_time: "Earliest/Latest message log_time in the
            # chunk. Zero if the chunk has no messages."
            lo = min((m.log_time for m in c.messages), default=0)
            hi = max((m.log_time for m in c.messages), default=0)
            if (c.message_start_time, c.message_end_time) != (lo, hi):
                out.append(
                    f"{where}: message_start_time/end_time are {c.message_start_time}/{c.message_end_time} "
                    f"but its messages span {lo}/{hi}"
                )

    # -- chunk indexes (spec: Chunk Index (op=0x08)) -----------------------------------------------
    chunks_at = {c.offset: c for c in mf.chunks}
    indexed_chunks = Counter()
    for ci in mf.chunk_indexes:
        where = f"ChunkIndex at offset {ci.offset}"
        c = chunks_at.get(ci.chunk_start_offset)
        if c is None:
            out.append(
                f"{where}: chunk_start_offset {ci.chunk_start_offset} is not the offset of a Chunk record"
            )
            continue
        indexed_chunks[c.offset] += 1
        if ci.chunk_length != c.length:
            out.append(
                f"{where}: chunk_length {ci.chunk_length}, the Chunk record at {c.offset} is {c.length} bytes"
            )
        if (ci.message_start_time, ci.message_end_time) != (
            c.message_start_time,
            c.message_end_time,
        ):
            out.append(
                f"{where}: start/end time {ci.message_start_time}/{ci.message_end_time}, the Chunk record "
                f"says {c.message_start_time}/{c.message_end_time}"
            )
        if c.error is None and c.messages:
            lo, hi = min(m.log_time for m in c.messages), max(m.log_time for m in c.messages)
            if (ci.message_start_time, ci.message_end_time) != (lo, hi):
                out.append(
                    f"{where}: start/end time {ci.message_start_time}/{ci.message_end_time}, the chunk's "
                    f"messages span {lo}/{hi}"
                )
        if ci.compression != c.compression:
            out.append(
                f"{where}: compression {ci.compression!r}, the Chunk record says {c.compression!r}"
            )
        if ci.compressed_size != c.compressed_size:
            out.append(
                f"{where}: compressed_size {ci.compressed_size}, the Chunk's records are {c.compressed_size}"
            )
        if ci.uncompressed_size != c.uncompressed_size:
            out.append(
                f"{where}: uncompressed_size {ci.uncompressed_size}, the Chunk record says "
                f"{c.uncompressed_size}"
            )
        mi_at = {mi.offset: mi for mi in c.message_indexes}
        for ch, off in sorted(ci.message_index_offsets.items()):
            mi = mi_at.get(off)
            if mi is None:
                out.append(
                    f"{where}: message_index_offsets[{ch}] = {off} is not a Message Index record after the "
                    f"chunk"
                )
            elif mi.channel_id != ch:
                out.append(
                    f"{where}: message_index_offsets[{ch}] = {off} is the index of channel {mi.channel_id}"
                )
        if ci.message_index_offsets:
            missing = sorted(
                {mi.channel_id for mi in c.message_indexes} - set(ci.message_index_offsets)
            )
            if missing:
                out.append(f"{where}: message_index_offsets lacks channels {missing}")
        total = sum(mi.length for mi in c.message_indexes)
        if ci.message_index_length != total:
            out.append(
                f"{where}: message_index_length {ci.message_index_length}, the Message Index records after "
                f"the chunk are {total} bytes"
            )
    if mf.chunk_indexes:
        # spec: Chunk Index -- "A Chunk Index record exists for every Chunk in the file."
        for i, c in enumerate(mf.chunks):
            if indexed_chunks[c.offset] != 1:
                out.append(
                    f"chunk {i} at offset {c.offset} has {indexed_chunks[c.offset]} Chunk Index records "
                    f"(expected 1)"
                )
    elif mf.footer is not None and mf.chunks:
        out.append(f"no Chunk Index records in the summary for {len(mf.chunks)} chunks")

    # -- summary channels / schemas (spec: Summary Section; Chunk Index; Statistics) -------------------
    # spec: Summary Section -- "Channel/Schema records in the summary are duplicates of Channel/Schema records
    # throughout the Data section."  A summary-only channel that carries no message (and a summary-only schema
    # that only such channels use) is tolerated: the mcap Python writer drops the open chunk at finish() when it
    # holds no message, so a channel registered after the last message reaches only the summary; no message
    # needs it, so no reader is hurt.
    used = {m.channel_id for m in msgs}
    summary_ch = {c.id: c for c in mf.summary_channels}
    needed_schemas = {mf.channels[c].schema_id for c in mf.channels} | {
        summary_ch[c].schema_id for c in used if c in summary_ch
    }
    for s in mf.summary_schemas:
        old = mf.schemas.get(s.id)
        if old is not None and old.key() != s.key():
            out.append(
                f"summary Schema {s.id} ({s.name}) at offset {s.offset} differs from the data section's"
            )
        elif old is None and s.id in needed_schemas:
            out.append(
                f"summary Schema {s.id} ({s.name}) at offset {s.offset} does not appear in the data section"
            )
    for s in mf.summary_channels:
        old = mf.channels.get(s.id)
        if old is not None and old.key() != s.key():
            out.append(
                f"summary Channel {s.id} ({s.topic}) at offset {s.offset} differs from the data section's"
            )
        elif old is None and s.id in used:
            out.append(
                f"summary Channel {s.id} ({s.topic}) at offset {s.offset} does not appear in the data section"
            )
    all_schemas = {**{s.id: s for s in mf.summary_schemas if s.id}, **mf.schemas}
    all_channels = {**summary_ch, **mf.channels}
    if mf.chunk_indexes:
        # spec: Chunk Index -- "A Schema and Channel record MUST exist in the summary section for all channels
        # referenced by chunk index records."
        for ci in mf.chunk_indexes:
            for ch in ci.message_index_offsets:
                if ch not in summary_ch:
                    out.append(
                        f"ChunkIndex at offset {ci.offset} references channel {ch}, absent from the summary"
                    )
                elif summary_ch[ch].schema_id and summary_ch[ch].schema_id not in {
                    s.id for s in mf.summary_schemas
                }:
                    out.append(f"summary lacks Schema {summary_ch[ch].schema_id} of channel {ch}")

    # -- statistics (spec: Statistics (op=0x0B)) --------------------------------------------------
    if len(mf.statistics) > 1:
        out.append(f"{len(mf.statistics)} Statistics records (at most one allowed)")
    if not mf.statistics:
        if mf.footer is not None:
            out.append("no Statistics record in the summary")
    else:
        st = mf.statistics[0]
        where = f"Statistics at offset {st.offset}"
        real = Counter(m.channel_id for m in msgs)
        lo = min((m.log_time for m in msgs), default=0)
        hi = max((m.log_time for m in msgs), default=0)
        checks = [
            ("message_count", st.message_count, len(msgs)),
            ("schema_count", st.schema_count, len(all_schemas)),
            ("channel_count", st.channel_count, len(all_channels)),
            ("attachment_count", st.attachment_count, len(mf.attachments)),
            ("metadata_count", st.metadata_count, len(mf.metadata)),
            ("chunk_count", st.chunk_count, len(mf.chunks)),
            ("message_start_time", st.message_start_time, lo),
            ("message_end_time", st.message_end_time, hi),
        ]
        for name, claimed, actual in checks:
            if claimed != actual:
                out.append(f"{where}: {name} is {claimed} but the file holds {actual}")
        # spec: Statistics -- "An empty map indicates this statistic is not available."
        if st.channel_message_counts:
            claimed = {k: v for k, v in st.channel_message_counts.items()}
            actual = {ch: real.get(ch, 0) for ch in set(real) | set(claimed)}
            if {k: v for k, v in claimed.items() if v} != {k: v for k, v in actual.items() if v}:
                diff = {
                    ch: (claimed.get(ch, 0), actual.get(ch, 0))
                    for ch in sorted(actual)
                    if claimed.get(ch, 0) != actual.get(ch, 0)
                }
                out.append(
                    f"{where}: channel_message_counts disagree with the file, channel: (claimed, actual) "
                    f"{diff}"
                )
            # spec: Statistics -- "the Summary Data section MUST contain a copy of all Channel records."
            for ch in claimed:
                if ch not in summary_ch:
                    out.append(
                        f"{where}: channel {ch} has a count but no Channel record in the summary"
                    )

    # -- metadata indexes (spec: Metadata Index (op=0x0D)) ----------------------------------------
    meta_at = {m.offset: m for m in mf.metadata}
    for mi in mf.metadata_indexes:
        m = meta_at.get(mi.metadata_offset)
        if m is None:
            out.append(
                f"MetadataIndex at offset {mi.offset} ({mi.name!r}): offset {mi.metadata_offset} is not a "
                f"Metadata record"
            )
        elif m.length != mi.metadata_length or m.name != mi.name:
            out.append(
                f"MetadataIndex at offset {mi.offset}: says {mi.name!r}, {mi.metadata_length} bytes; the "
                f"record is {m.name!r}, {m.length} bytes"
            )
    if mf.metadata_indexes and len(mf.metadata_indexes) != len(mf.metadata):
        out.append(
            f"{len(mf.metadata_indexes)} Metadata Index records for {len(mf.metadata)} Metadata records"
        )
    att_at = {a.offset: a for a in mf.attachments}
    for ai in mf.attachment_indexes:
        a = att_at.get(ai.attachment_offset)
        if a is None or a.length != ai.attachment_length or a.name != ai.name:
            out.append(
                f"AttachmentIndex at offset {ai.offset} ({ai.name!r}) does not match an Attachment record"
            )

    # -- the ros2 profile (registry.md: Profiles / ROS2) -------------------------------------------
    if mf.header is not None and mf.header.profile == "ros2":
        for ch in all_channels.values():
            if ch.message_encoding != "cdr":
                out.append(
                    f"channel {ch.id} ({ch.topic}): message_encoding {ch.message_encoding!r}, profile ros2 "
                    f"requires 'cdr'"
                )
            if "offered_qos_profiles" not in ch.metadata:
                out.append(
                    f"channel {ch.id} ({ch.topic}): no offered_qos_profiles metadata (required by profile ros2)"
                )
        for s in all_schemas.values():
            if s.encoding not in ("ros2msg", "ros2idl"):
                out.append(
                    f"schema {s.id} ({s.name}): encoding {s.encoding!r}, profile ros2 requires ros2msg or "
                    f"ros2idl"
                )
    return out


# -- bags -------------------------------------------------------------------------------------------
def _natural(name: str):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", name)]


def _yaml_info(directory: Path):
    """(info dict or None, problem or None) from ``metadata.yaml``."""
    meta = directory / "metadata.yaml"
    if not meta.is_file():
        return None, "metadata.yaml: missing"
    try:
        doc = yaml.safe_load(meta.read_text())
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        return None, f"metadata.yaml: not valid YAML ({exc})"
    if not isinstance(doc, dict) or not isinstance(doc.get("rosbag2_bagfile_information"), dict):
        return None, "metadata.yaml: no rosbag2_bagfile_information mapping"
    return doc["rosbag2_bagfile_information"], None


def bag_files(directory) -> list[Path]:
    """The ``.mcap`` files of a bag: in metadata.yaml's order when it names them all, else in natural order."""
    d = Path(directory)
    if d.is_file():
        return [d]
    present = sorted(d.glob("*.mcap"), key=lambda p: _natural(p.name))
    info, _ = _yaml_info(d)
    if info is not None:
        names = info.get("relative_file_paths")
        if (
            isinstance(names, list)
            and names
            and all(isinstance(n, str) and (d / n).is_file() for n in names)
        ):
            listed = [d / n for n in names]
            return listed + [p for p in present if p.name not in {q.name for q in listed}]
    return present


def messages(directory) -> Iterator[tuple[str | None, int, bytes]]:
    """``(topic, log_time, data)`` of every message of a bag, file by file, in file order."""
    for f in bag_files(directory):
        mf = parse_file(f)
        for m in mf.all_messages():
            yield mf.topic_of(m.channel_id), m.log_time, m.data


def verify_bag(directory) -> list[str]:
    """Every problem of a bag directory (or a bare ``.mcap`` file); an empty list means a perfect bag.

    Problems are ``"<file name>: <what>"`` for the ``.mcap`` files and ``"metadata.yaml: <what>"`` for
    the bag's metadata.
    """
    d = Path(directory)
    if d.is_file():
        return verify_file(d)
    if not d.is_dir():
        return [f"{d}: no such bag directory"]
    problems: list[str] = []
    files = bag_files(d)
    if not files:
        problems.append(f"{d.name}: no .mcap files in the bag directory")
    parsed: dict[str, McapFile] = {}
    for f in files:
        mf = parse_file(f, keep_data=False)
        parsed[f.name] = mf
        problems.extend(verify_file(mf))

    # -- metadata.yaml (rosbag2_bagfile_information) ---------------------------------------------------
    info, err = _yaml_info(d)
    if err:
        return problems + [err]
    Y = "metadata.yaml"
    per_file = {}
    for name, mf in parsed.items():
        ms = mf.all_messages()
        per_file[name] = {
            "count": len(ms),
            "start": min((m.log_time for m in ms), default=None),
            "end": max((m.log_time for m in ms), default=None),
            "topics": Counter(mf.topic_of(m.channel_id) for m in ms),
        }
    total = sum(v["count"] for v in per_file.values())
    topics = sum((v["topics"] for v in per_file.values()), Counter())
    starts = [v["start"] for v in per_file.values() if v["start"] is not None]
    ends = [v["end"] for v in per_file.values() if v["end"] is not None]

    def num(node, *keys):
        for k in keys:
            if not isinstance(node, dict) or k not in node:
                return None
            node = node[k]
        return node

    if info.get("message_count") != total:
        problems.append(
            f"{Y}: message_count is {info.get('message_count')} but the files hold {total} messages"
        )
    listed_topics = set()
    for i, t in enumerate(info.get("topics_with_message_count") or []):
        name = num(t, "topic_metadata", "name")
        if name is None:
            problems.append(f"{Y}: topics_with_message_count[{i}] has no topic_metadata.name")
            continue
        listed_topics.add(name)
        if t.get("message_count") != topics.get(name, 0):
            problems.append(
                f"{Y}: topic {name} message_count is {t.get('message_count')} but the files hold "
                f"{topics.get(name, 0)}"
            )
    for name, k in sorted(topics.items(), key=lambda p: str(p[0])):
        if name not in listed_topics and k:
            problems.append(
                f"{Y}: topic {name} has {k} messages in the files but is not in topics_with_message_count"
            )
    present = {p.name for p in d.glob("*.mcap")}
    rel = info.get("relative_file_paths")
    if not isinstance(rel, list):
        problems.append(f"{Y}: no relative_file_paths list")
        rel = []
    for n in rel:
        if n not in present:
            problems.append(
                f"{Y}: relative_file_paths names {n}, which is not in the bag directory"
            )
    for n in sorted(present - set(rel), key=_natural):
        problems.append(f"{Y}: {n} is in the bag directory but not in relative_file_paths")
    if len(set(rel)) != len(rel):
        problems.append(f"{Y}: relative_file_paths repeats a file")
    entries = info.get("files")
    if not isinstance(entries, list):
        problems.append(f"{Y}: no files list")
        entries = []
    named = [e.get("path") if isinstance(e, dict) else None for e in entries]
    if named != list(rel):
        problems.append(f"{Y}: files[*].path {named} differ from relative_file_paths {list(rel)}")
    for n in sorted(present - set(p for p in named if p), key=_natural):
        problems.append(f"{Y}: {n} is in the bag directory but not in files")
    for e in entries:
        if not isinstance(e, dict):
            continue
        n = e.get("path")
        if n not in per_file:
            if n in rel:
                continue  # already reported as missing
            problems.append(f"{Y}: files entry {n} is not in the bag directory")
            continue
        v = per_file[n]
        if e.get("message_count") != v["count"]:
            problems.append(
                f"{Y}: files entry {n} message_count is {e.get('message_count')} but the file holds "
                f"{v['count']}"
            )
        if v["start"] is not None:
            s = num(e, "starting_time", "nanoseconds_since_epoch")
            du = num(e, "duration", "nanoseconds")
            if s != v["start"]:
                problems.append(
                    f"{Y}: files entry {n} starting_time is {s}, its first log_time is {v['start']}"
                )
            if du != v["end"] - v["start"]:
                problems.append(
                    f"{Y}: files entry {n} duration is {du}, its log_times span {v['end'] - v['start']}"
                )
    if starts:
        s = num(info, "starting_time", "nanoseconds_since_epoch")
        du = num(info, "duration", "nanoseconds")
        if s != min(starts):
            problems.append(
                f"{Y}: starting_time.nanoseconds_since_epoch is {s}, the minimum log_time is {min(starts)}"
            )
        if du != max(ends) - min(starts):
            problems.append(
                f"{Y}: duration.nanoseconds is {du}, max - min log_time is {max(ends) - min(starts)}"
            )
    return problems


__all__ = [
    "McapFile",
    "parse_file",
    "verify_file",
    "verify_bag",
    "messages",
    "bag_files",
    "decompress",
    "MAGIC",
]
