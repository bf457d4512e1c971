"""Read MCAP bags record by record, and check what their indexes promise against what they hold.

Reading streams: memory is bounded by one chunk, whatever the size of the
bag.  Every chunk is decompressed here (not by the mcap library) so that its
size and CRC are checked and a damaged chunk is reported and skipped rather
than read back as garbage.  While reading, an :class:`Integrity` record is
filled in per file and for the bag:

* the file's magic, and whether it is complete (footer present) or cut short
  (the byte offset where the readable part ends);
* per chunk, the messages found against the chunk's message-index entries
  (an empty or truncated chunk whose index claims messages shows up as
  messages *indexed but missing*), and chunks that fail their CRC or size;
* the summary's statistics against the messages present;
* ``metadata.yaml`` (message counts per bag, per topic and per file, the
  file list) against the messages present.

Messages come in file order (the order they were written), which for
rotor_sim's recorder is the order of arrival.
"""

from __future__ import annotations

import logging
import os
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Sequence

import yaml
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    Footer,
    Message,
    MessageIndex,
    Schema,
    Statistics,
)
from mcap.stream_reader import StreamReader, breakup_chunk

from .errors import RotorSimError
from .mcap_writer import CHUNK_HEAD, INDEX_HEAD, MESSAGE_HEAD, crc32

log = logging.getLogger(__name__)

MAGIC = b"\x89MCAP0\r\n"
#: A record longer than this is damage, not data (our chunks are ~1 MB; rosbag2's default is
#: 768 KiB).
RECORD_LIMIT = 1 << 30


class BagError(RotorSimError):
    """A bag cannot be written or read."""


@dataclass(frozen=True)
class BagMessage:
    """One message as stored: topic, ROS type, times (ns), CDR bytes, publishers' QoS profiles."""

    topic: str
    type: str
    log_time: int
    publish_time: int
    data: bytes
    qos: tuple
    sequence: int = 0
    schema: str = ""


@dataclass(frozen=True)
class TopicInfo:
    """A topic of a bag: name, ROS type (``pkg/msg/Name``) and the publishers' QoS profiles."""

    name: str
    type: str
    qos: tuple[dict, ...] = ()
    schema: str = ""  # ros2msg text; '' = the installed definition of ``type``


#: libyaml's safe loader when PyYAML has it: the same values for these plain documents, several
#: times faster (reading a corpus item's labels back opens its bag's metadata and QoS texts).
_YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def parse_qos(text: str) -> list[dict]:
    """The ``offered_qos_profiles`` of a channel's metadata; [] if unreadable.

    ``text`` is the metadata value: a YAML sequence in a string.
    """
    try:
        data = yaml.load(text, Loader=_YAML_LOADER) if text else []
    except yaml.YAMLError:
        return []
    return [d for d in data if isinstance(d, dict)] if isinstance(data, list) else []


# -- integrity -------------------------------------------------------------------------------
@dataclass
class FileIntegrity:
    """What one ``.mcap`` file holds, against what its index and summary promise."""

    path: Path
    size: int = 0
    mcap: bool = True
    complete: bool = False
    readable_bytes: int = 0
    messages: int = 0
    indexed: int = 0
    missing: int = 0
    chunks: int = 0
    bad_chunks: list[str] = field(default_factory=list)
    statistics: int | None = None
    topics: dict[str, int] = field(default_factory=dict)
    start: int | None = None
    end: int | None = None
    problems: list[str] = field(default_factory=list)

    def note(self, text: str) -> None:
        """Record a problem of this file (logged at debug level only)."""
        # collected, not printed: the commands report the integrity record once, as a whole
        self.problems.append(text)
        log.debug("%s: %s", self.path, text)


@dataclass
class Integrity:
    """Per-file records and the bag-level comparison with ``metadata.yaml``."""

    files: list[FileIntegrity] = field(default_factory=list)
    metadata: dict | None = None
    problems: list[str] = field(default_factory=list)

    @property
    def messages(self) -> int:
        """Readable messages in all files of the bag."""
        return sum(f.messages for f in self.files)

    @property
    def ok(self) -> bool:
        """True when neither the bag nor any of its files has a problem."""
        return not self.problems and all(not f.problems for f in self.files)

    def all_problems(self) -> list[str]:
        """Every problem: each file's, prefixed with its name, then the bag-level ones."""
        return [f"{f.path.name}: {p}" for f in self.files for p in f.problems] + list(
            self.problems
        )

    def as_dict(self) -> dict[str, Any]:
        """The record in ``bag info`` form (JSON-ready): verdict, problems, per-file counts."""
        return {
            "ok": self.ok,
            "problems": self.all_problems(),
            "files": [
                {
                    "file": f.path.name,
                    "bytes": f.size,
                    "complete": f.complete,
                    "messages": f.messages,
                    "indexed_but_missing": f.missing,
                    "chunks": f.chunks,
                    "damaged_chunks": f.bad_chunks,
                    "readable_bytes": f.readable_bytes,
                }
                for f in self.files
            ],
        }

    def compare_metadata(self) -> None:
        """After reading every file: does ``metadata.yaml`` describe what the files hold?"""
        info = self.metadata
        if info is None:
            self.problems.append("no metadata.yaml (the recording did not finish)")
            return
        try:
            claimed = int(info["message_count"])
            if claimed != self.messages:
                self.problems.append(
                    f"metadata.yaml claims {claimed} messages; the files hold {self.messages}"
                )
            present: dict[str, int] = {}
            for f in self.files:
                for t, n in f.topics.items():
                    present[t] = present.get(t, 0) + n
            for entry in info.get("topics_with_message_count") or []:
                name = entry["topic_metadata"]["name"]
                n = int(entry["message_count"])
                if n != present.get(name, 0):
                    self.problems.append(
                        f"metadata.yaml claims {n} messages on {name}; the files hold "
                        f"{present.get(name, 0)}"
                    )
            listed = list(info.get("relative_file_paths") or [])
            names = [f.path.name for f in self.files]
            if sorted(listed) != sorted(names):
                self.problems.append(f"metadata.yaml lists files {listed}; the bag has {names}")
        except (KeyError, TypeError, ValueError) as exc:
            self.problems.append(f"metadata.yaml is malformed ({type(exc).__name__}: {exc})")


# -- files of a bag -----------------------------------------------------------------------------
def read_metadata_yaml(directory: Path) -> tuple[dict | None, str | None]:
    """``(rosbag2_bagfile_information, problem)`` of a bag directory."""
    meta = directory / "metadata.yaml"
    if not meta.is_file():
        return None, None
    try:
        info = yaml.load(meta.read_bytes().decode("utf-8"), Loader=_YAML_LOADER)[
            "rosbag2_bagfile_information"
        ]
        if not isinstance(info, dict):
            raise TypeError("not a mapping")
        return info, None
    except (yaml.YAMLError, UnicodeDecodeError, KeyError, TypeError) as exc:
        return (
            None,
            f"unreadable metadata.yaml ({type(exc).__name__}); using the .mcap files found",
        )


def bag_files(path: str | os.PathLike[str]) -> list[Path]:
    """The ``.mcap`` files of a bag directory (in order), or the file itself."""
    p = Path(path)
    if p.is_file():
        return [p]
    if not p.is_dir():
        raise BagError(f"{p}: no such bag (a directory with metadata.yaml or an .mcap file)")
    found = sorted(
        (f for f in p.glob("*.mcap") if f.is_file()), key=lambda f: (len(f.name), f.name)
    )
    info, _problem = read_metadata_yaml(p)
    listed = []
    if info is not None and isinstance(info.get("relative_file_paths"), list):
        listed = [p / str(name) for name in info["relative_file_paths"]]
    if listed and all(f.is_file() for f in listed):
        # the metadata's order, then any file it does not list (never hide data)
        return listed + [f for f in found if f not in listed]
    if not found:
        raise BagError(f"{p}: no .mcap files in the bag directory")
    return found


# -- one file ---------------------------------------------------------------------------------
def _decompress(chunk: Chunk) -> bytes:
    return _records_of(
        chunk.compression, chunk.data, chunk.uncompressed_size, chunk.uncompressed_crc
    )


def _records_of(compression: str, data, size: int, crc: int):
    """A chunk's records from its stored ``data``, checked against its ``size`` and ``crc``
    (0: none); uncompressed, ``data`` itself (no copy)."""
    if compression == "zstd":
        import zstandard

        data = zstandard.ZstdDecompressor().decompress(data, max_output_size=max(size, 1))
    elif compression == "lz4":
        import lz4.frame

        data = lz4.frame.decompress(data)
    elif compression != "":
        raise BagError(f"unknown chunk compression {compression!r}")
    if len(data) != size:
        raise BagError(f"chunk decompresses to {len(data)} bytes, its header says {size}")
    if crc and crc32(data) != crc:
        raise BagError("chunk CRC mismatch (damaged data)")
    return data


def _chunk_records(chunk: Chunk) -> list:
    """The records inside a chunk (decompressed and checked here, parsed by mcap)."""
    data = _decompress(chunk)
    plain = Chunk(
        compression="",
        data=data,
        message_start_time=chunk.message_start_time,
        message_end_time=chunk.message_end_time,
        uncompressed_crc=0,
        uncompressed_size=len(data),
    )
    return breakup_chunk(plain)


class _ChunkTally:
    """Messages found in a chunk against the message-index records that follow it."""

    def __init__(self, offset: int, ok: bool) -> None:
        self.offset = offset
        self.ok = ok
        self.found: dict[int, int] = {}
        self.indexed: dict[int, int] = {}

    def settle(self, rep: FileIntegrity) -> None:
        n_index = sum(self.indexed.values())
        rep.indexed += n_index
        if not self.ok:
            rep.missing += n_index
            return
        if self.indexed and self.indexed != self.found:
            lost = max(0, n_index - sum(self.found.values()))
            rep.missing += lost
            rep.note(
                f"chunk at byte {self.offset}: {sum(self.found.values())} messages, its index "
                f"lists {n_index}" + (f" ({lost} indexed but missing)" if lost else "")
            )


def read_file(
    path: Path, rep: FileIntegrity, topics: set[str] | None = None
) -> Iterator[BagMessage]:
    """Every readable message of one ``.mcap`` file; fills ``rep`` as it goes."""
    with open(path, "rb") as fh:
        rep.size = os.fstat(fh.fileno()).st_size
        head = fh.read(len(MAGIC))
        if head != MAGIC:
            rep.mcap = False
            rep.note(
                "empty file" if rep.size == 0 else "not an MCAP file (no MCAP magic at the start)"
            )
            return
        fh.seek(0)
        schemas: dict[int, tuple[str, str]] = {}  # id -> (type name, ros2msg text)
        channels: dict[int, Channel] = {}
        qos_of: dict[int, tuple] = {}
        tally: _ChunkTally | None = None
        reader = StreamReader(
            fh, skip_magic=False, emit_chunks=True, record_size_limit=RECORD_LIMIT
        )
        records = reader.records
        while True:
            pos = fh.tell()
            try:
                rec = next(records)
            except StopIteration:
                break
            except Exception as exc:  # noqa: BLE001 - truncation or garbage: the readable part ends here
                rep.note(
                    f"unfinished or damaged after byte {rep.readable_bytes} of {rep.size} "
                    f"({type(exc).__name__}); later data is lost"
                )
                break
            rep.readable_bytes = fh.tell() if not isinstance(rec, Footer) else rep.size
            inner: list = [rec]
            if isinstance(rec, Chunk):
                if tally is not None:
                    tally.settle(rep)
                rep.chunks += 1
                try:
                    inner = _chunk_records(rec)
                    tally = _ChunkTally(pos, True)
                except Exception as exc:  # noqa: BLE001 - any decoding failure is a damaged chunk
                    rep.bad_chunks.append(f"byte {pos}: {exc}")
                    rep.note(f"damaged chunk at byte {pos} skipped: {exc}")
                    tally = _ChunkTally(pos, False)
                    continue
            elif isinstance(rec, MessageIndex):
                if tally is not None:
                    tally.indexed[rec.channel_id] = tally.indexed.get(rec.channel_id, 0) + len(
                        rec.records
                    )
                continue
            elif tally is not None:
                tally.settle(rep)
                tally = None
            for r in inner:
                if isinstance(r, Message):
                    ch = channels.get(r.channel_id)
                    if isinstance(rec, Chunk):  # a chunk always has its tally
                        tally.found[r.channel_id] = tally.found.get(r.channel_id, 0) + 1
                    if ch is None:
                        rep.note(f"message on unknown channel {r.channel_id} skipped")
                        continue
                    rep.messages += 1
                    rep.topics[ch.topic] = rep.topics.get(ch.topic, 0) + 1
                    rep.start = r.log_time if rep.start is None else min(rep.start, r.log_time)
                    rep.end = r.log_time if rep.end is None else max(rep.end, r.log_time)
                    if topics is None or ch.topic in topics:
                        name, text = schemas.get(ch.schema_id, ("", ""))
                        yield BagMessage(
                            ch.topic,
                            name,
                            r.log_time,
                            r.publish_time,
                            r.data,
                            qos_of[ch.id],
                            r.sequence,
                            text,
                        )
                elif isinstance(r, Schema):
                    schemas[r.id] = (r.name, r.data.decode("utf-8", "replace"))
                elif isinstance(r, Channel):
                    channels[r.id] = r
                    qos_of[r.id] = tuple(parse_qos(r.metadata.get("offered_qos_profiles", "")))
                elif isinstance(r, Statistics):
                    rep.statistics = r.message_count
                elif isinstance(r, Footer):
                    rep.complete = True
        if tally is not None:
            tally.settle(rep)
        if rep.missing and not any("indexed but missing" in p for p in rep.problems):
            rep.note(f"{rep.missing} messages indexed but missing (damaged chunks)")
        if not rep.complete and not any(p.startswith("unfinished") for p in rep.problems):
            rep.note("unfinished file (no footer): the recording did not finish")
        if rep.statistics is not None and rep.statistics != rep.messages:
            rep.note(
                f"summary statistics claim {rep.statistics} messages; the file holds "
                f"{rep.messages}"
            )


# -- a bag ----------------------------------------------------------------------------------------
class BagReader:
    """Streams a bag's messages and fills :attr:`integrity` while doing so.

    Parameters
    ----------
    path : path
        A bag directory or a single ``.mcap`` file.

    Examples
    --------
    >>> reader = BagReader("my_bag")                         # doctest: +SKIP
    >>> for m in reader.messages(["/rig/probes/disc"]): ...  # doctest: +SKIP
    >>> reader.integrity.ok                                  # doctest: +SKIP
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self.files = bag_files(self.path)
        self.integrity = Integrity()
        if self.path.is_dir():
            info, problem = read_metadata_yaml(self.path)
            self.integrity.metadata = info
            if problem:
                self.integrity.problems.append(problem)

    def messages(self, topics: Sequence[str] | None = None) -> Iterator[BagMessage]:
        """Every readable message (optionally of some topics only), file by file as written."""
        wanted = set(topics) if topics else None
        self.integrity.files = []
        self.integrity.problems = [
            p for p in self.integrity.problems if "metadata.yaml" in p and "unreadable" in p
        ]
        for f in self.files:
            rep = FileIntegrity(f)
            self.integrity.files.append(rep)
            yield from read_file(f, rep, wanted)
        if self.path.is_dir():
            if self.integrity.metadata is not None or not any(
                "unreadable" in p for p in self.integrity.problems
            ):
                self.integrity.compare_metadata()
        if not any(f.mcap for f in self.integrity.files):
            raise BagError(f"{self.path}: not a bag: " + "; ".join(self.integrity.all_problems()))

    def indexed_messages(self, topics: Sequence[str]) -> Iterator[BagMessage]:
        """The messages of ``topics``, file by file as written, found through each file's
        summary and message indexes: the chunks without them are not read, and the other
        topics' records in a chunk are not parsed (a corpus item's truth among its probe
        blocks).  A file without a usable summary or index is streamed (:meth:`messages`).
        :attr:`integrity` is not filled: read a bag this way once it is known to be intact.
        """
        wanted = set(topics)
        for f in self.files:
            found = _indexed_file(f, wanted)
            if found is None:
                found = read_file(f, FileIntegrity(f), wanted)
            yield from found

    def check(self) -> Integrity:
        """Read everything once (discarding it) and return the integrity report."""
        for _ in self.messages():
            pass
        return self.integrity


def _indexed_file(path: Path, topics: set[str]) -> list[BagMessage] | None:
    """:meth:`BagReader.indexed_messages` of one file; None when its summary or an index it
    needs is missing or does not hold together (the caller then streams the file)."""
    from mcap.reader import make_reader

    out: list[BagMessage] = []
    try:
        with open(path, "rb") as fh:
            summary = make_reader(fh).get_summary()
            if summary is None or not summary.chunk_indexes:
                return None
            channels = {cid: ch for cid, ch in summary.channels.items() if ch.topic in topics}
            if not channels:
                return out
            # per channel what every message of it carries: type, QoS, schema text
            about = {}
            for cid, ch in channels.items():
                sc = summary.schemas.get(ch.schema_id)
                about[cid] = (
                    sc.name if sc else "",
                    tuple(parse_qos(ch.metadata.get("offered_qos_profiles", ""))),
                    sc.data.decode("utf-8", "replace") if sc else "",
                )
            for ci in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
                ids = [c for c in ci.message_index_offsets if c in channels]
                if not ids:
                    continue
                fh.seek(ci.chunk_start_offset)
                raw = memoryview(fh.read(ci.chunk_length))
                if len(raw) != ci.chunk_length or raw[0] != Opcode.CHUNK:
                    return None
                # the Chunk record read in place: times, sizes, CRC, compression, records
                *_, size, crc, n = CHUNK_HEAD.unpack_from(raw)
                at = CHUNK_HEAD.size
                compression = bytes(raw[at : at + n]).decode()
                (stored,) = struct.unpack_from("<Q", raw, at + n)
                at += n + 8
                data = _records_of(compression, raw[at : at + stored], size, crc)
                offsets = []
                for c in ids:
                    fh.seek(ci.message_index_offsets[c])
                    head = fh.read(INDEX_HEAD.size)
                    if len(head) != INDEX_HEAD.size or head[0] != Opcode.MESSAGE_INDEX:
                        return None
                    _, _, channel_id, pairs_len = INDEX_HEAD.unpack(head)
                    pairs = fh.read(pairs_len)
                    if channel_id != c or len(pairs) != pairs_len or pairs_len % 16:
                        return None
                    offsets += struct.unpack(f"<{pairs_len // 8}Q", pairs)[1::2]  # (time, offset)
                for off in sorted(offsets):
                    op, length, c, seq, log_time, publish_time = MESSAGE_HEAD.unpack_from(
                        data, off
                    )
                    end = off + 9 + length
                    if op != Opcode.MESSAGE or c not in channels or end > len(data):
                        return None
                    type_name, qos, text = about[c]
                    out.append(
                        BagMessage(
                            channels[c].topic,
                            type_name,
                            log_time,
                            publish_time,
                            bytes(data[off + MESSAGE_HEAD.size : end]),
                            qos,
                            seq,
                            text,
                        )
                    )
    except Exception:  # noqa: BLE001 - any inconsistency: stream the file instead
        return None
    return out


def iter_messages(
    path: str | os.PathLike[str], topics: Sequence[str] | None = None
) -> Iterator[BagMessage]:
    """Every readable message of a bag, file by file as written (damage logged and skipped)."""
    yield from BagReader(path).messages(topics)


def topics_of(path: str | os.PathLike[str]) -> dict[str, TopicInfo]:
    """``{topic: TopicInfo}`` of a bag, from the channel records (summary first, else a scan)."""
    out: dict[str, TopicInfo] = {}
    for f in bag_files(path):
        out.update({k: v for k, v in _file_topics(f).items() if k not in out})
    if not out:
        raise BagError(
            f"{path}: no readable topics (not an MCAP bag, or damaged before its first channel)"
        )
    return out


def _file_topics(path: Path) -> dict[str, TopicInfo]:
    from mcap.reader import make_reader

    out: dict[str, TopicInfo] = {}
    with open(path, "rb") as fh:
        if fh.read(len(MAGIC)) != MAGIC:
            return out
        fh.seek(0)
        summary = None
        try:
            summary = make_reader(fh).get_summary()
        except Exception:  # noqa: BLE001 - no or damaged summary: scan instead
            summary = None
        if summary is not None and summary.channels:
            for ch in summary.channels.values():
                sc = summary.schemas.get(ch.schema_id)
                out.setdefault(
                    ch.topic,
                    TopicInfo(
                        ch.topic,
                        sc.name if sc else "",
                        tuple(parse_qos(ch.metadata.get("offered_qos_profiles", ""))),
                    ),
                )
            return out
    for m in read_file(path, FileIntegrity(path)):
        out.setdefault(m.topic, TopicInfo(m.topic, m.type, m.qos))
    return out
