"""rosbag2-compatible MCAP bags: write, read, inspect and repair (no rclpy).

A bag is a directory holding ``<name>_<i>.mcap`` files and ``metadata.yaml``,
as ``ros2 bag record -s mcap`` makes on ROS 2 Jazzy: profile ``ros2``,
message encoding ``cdr``, schema encoding ``ros2msg`` with the full
dependency text, channel metadata ``offered_qos_profiles``, chunk message
indexes, a summary with statistics and the ``rosbag2`` metadata record.  A
bare ``.mcap`` file is accepted wherever a bag is.

:func:`read_probe_planes` turns the probe topics of a bag into continuous
numpy arrays per plane, with the gaps listed, for algorithm tests without a
ROS graph.
"""

from __future__ import annotations

import errno
import io
import logging
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Sequence

import numpy as np
import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap.records import Channel, Message, Schema
from mcap.writer import CompressionType, Writer

from . import __version__, msgdefs
from .blocks import FIELD_NAMES, ProbeBlock, unpack
from .errors import RotorSimError

log = logging.getLogger(__name__)

COMPRESSION = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
ROS_DISTRO = "jazzy"
METADATA_VERSION = 9
_FOREVER = {"sec": 2147483647, "nsec": 4294967295}


class BagError(RotorSimError):
    """A bag cannot be written or read."""


# -- QoS as rosbag2 (metadata version 9) writes it ---------------------------------------
def qos_dict(reliability: str = "reliable", durability: str = "volatile", history: str = "keep_last",
             depth: int = 10) -> dict[str, Any]:
    """One offered QoS profile in rosbag2's v9 YAML form."""
    return {
        "history": history, "depth": int(depth), "reliability": reliability, "durability": durability,
        "deadline": dict(_FOREVER), "lifespan": dict(_FOREVER), "liveliness": "automatic",
        "liveliness_lease_duration": dict(_FOREVER), "avoid_ros_namespace_conventions": False,
    }


def dump_qos(profiles: Sequence[dict]) -> str:
    return yaml.safe_dump(list(profiles), default_flow_style=False, sort_keys=False).strip()


def parse_qos(text: str) -> list[dict]:
    try:
        data = yaml.safe_load(text) if text else []
    except yaml.YAMLError:
        return []
    return data if isinstance(data, list) else []


@dataclass(frozen=True)
class TopicInfo:
    """A topic to record: name, ROS type (``pkg/msg/Name``) and the publishers' QoS profiles."""

    name: str
    type: str
    qos: tuple[dict, ...] = ()


@dataclass
class _FileStats:
    path: Path
    start: int | None = None
    end: int | None = None
    count: int = 0
    topic_counts: dict = field(default_factory=dict)


class BagWriter:
    """Writes a rosbag2 MCAP bag directory; a context manager that always finishes its files.

    Parameters
    ----------
    directory : path
        Bag directory; must not exist, or be empty.
    compression : {"zstd", "lz4", "none"}
        Chunk compression.
    max_file_size : int
        Start a new file when the current one reaches this many bytes (0 = never).
    max_file_duration : float
        Start a new file after this many seconds of log time (0 = never).
    chunk_size : int
        Uncompressed bytes per chunk; a file cut short keeps every completed chunk.
    """

    def __init__(self, directory: str | os.PathLike[str], compression: str = "zstd", max_file_size: int = 0,
                 max_file_duration: float = 0.0, chunk_size: int = 1 << 20) -> None:
        if compression not in COMPRESSION:
            raise BagError(f"compression: unknown {compression!r}; allowed: {', '.join(COMPRESSION)}")
        if max_file_size < 0 or max_file_duration < 0:
            raise BagError("max_file_size and max_file_duration must be >= 0")
        self.directory = Path(directory)
        self._prepare_directory()
        self.compression = compression
        self.max_file_size = int(max_file_size)
        self.max_file_duration_ns = int(max_file_duration * 1e9)
        self.chunk_size = int(chunk_size)
        self.topics: dict[str, TopicInfo] = {}
        self.counts: dict[str, int] = {}
        self.files: list[_FileStats] = []
        self._writer: Writer | None = None
        self._fh: io.BufferedWriter | None = None
        self._channels: dict[str, int] = {}
        self._seq = 0
        self.failed: BagError | None = None
        self.closed = False
        self._open_file()

    # -- files -------------------------------------------------------------------------------
    def _prepare_directory(self) -> None:
        d = self.directory
        if d.exists():
            if not d.is_dir():
                raise BagError(f"output {d} exists and is not a directory; nothing written")
            if any(d.iterdir()):
                raise BagError(f"output directory {d} exists and is not empty; choose another (nothing overwritten)")
        try:
            d.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise BagError(f"cannot create output directory {d}: {exc.strerror}") from None
        if not os.access(d, os.W_OK | os.X_OK):
            raise BagError(f"no write permission in {d}")

    def _open_file(self) -> None:
        path = self.directory / f"{self.directory.name}_{len(self.files)}.mcap"
        try:
            self._fh = open(path, "xb")
        except OSError as exc:
            raise BagError(f"cannot create {path}: {exc.strerror}") from None
        self._writer = Writer(self._fh, chunk_size=self.chunk_size, compression=COMPRESSION[self.compression])
        self._writer.start(profile="ros2", library=f"rotor_sim {__version__} (mcap python)")
        self._channels = {}
        self._schemas: dict[str, int] = {}
        self.files.append(_FileStats(path))
        for t in self.topics.values():
            self._register(t)

    def _register(self, topic: TopicInfo) -> None:
        assert self._writer is not None
        if topic.type not in self._schemas:
            self._schemas[topic.type] = self._writer.register_schema(
                name=topic.type, encoding="ros2msg", data=msgdefs.definition(topic.type).encode())
        self._channels[topic.name] = self._writer.register_channel(
            topic=topic.name, message_encoding="cdr", schema_id=self._schemas[topic.type],
            # as rosbag2 (Jazzy) writes: QoS profiles and the RIHS01 type hash
            metadata={"offered_qos_profiles": dump_qos(topic.qos), "topic_type_hash": msgdefs.type_hash(topic.type)})

    def _finish_file(self) -> None:
        if self._writer is None:
            return
        f = self.files[-1]
        self._writer.add_metadata("rosbag2", {
            "serialized_metadata": yaml.safe_dump(self._bag_info([f])["rosbag2_bagfile_information"], sort_keys=False),
            "ros_distro": ROS_DISTRO,
        })
        self._writer.finish()
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self._fh.close()
        self._writer = None
        self._fh = None

    # -- writing --------------------------------------------------------------------------------
    def add_topic(self, topic: TopicInfo) -> None:
        """Declare a topic (once) before writing its messages."""
        if topic.name in self.topics:
            return
        self.topics[topic.name] = topic
        self.counts[topic.name] = 0
        self._guard(lambda: self._register(topic))

    def write(self, topic: str, data: bytes, log_time: int, publish_time: int | None = None) -> None:
        """Append one serialized (CDR) message; times in ns.

        Raises
        ------
        BagError
            When the disk is full or the file cannot be written; the bag then
            holds everything up to the last completed chunk.
        """
        if self.failed is not None:
            raise self.failed
        f = self.files[-1]
        if f.count and (
            (self.max_file_size and self._fh.tell() >= self.max_file_size)
            or (self.max_file_duration_ns and log_time - f.start >= self.max_file_duration_ns)
        ):
            self._guard(self._finish_file)
            self._guard(self._open_file)
            f = self.files[-1]
        ch = self._channels[topic]
        self._seq += 1
        self._guard(lambda: self._writer.add_message(ch, log_time=log_time, data=data,
                                                    publish_time=publish_time if publish_time is not None else log_time,
                                                    sequence=self._seq))
        f.count += 1
        f.topic_counts[topic] = f.topic_counts.get(topic, 0) + 1
        f.start = log_time if f.start is None else min(f.start, log_time)
        f.end = log_time if f.end is None else max(f.end, log_time)
        self.counts[topic] += 1

    def flush(self) -> None:
        """Push completed chunks to the disk (a crash after this loses only the open chunk)."""
        if self._fh is not None and self.failed is None:
            self._guard(lambda: (self._fh.flush(), os.fsync(self._fh.fileno())))

    def _guard(self, action) -> None:
        try:
            action()
        except OSError as exc:
            what = "disk full" if exc.errno in (errno.ENOSPC, errno.EFBIG, errno.EDQUOT) else exc.strerror
            self.failed = BagError(
                f"cannot write {self.files[-1].path}: {what}; recording stopped. The bag keeps every message up to "
                f"the last completed chunk: run 'python -m rotor_sim bag repair {self.directory}'")
            raise self.failed from None

    def close(self) -> Path:
        """Finish the files and write ``metadata.yaml``; idempotent."""
        if self.closed:
            return self.directory
        self.closed = True
        if self.failed is None:
            try:
                self._finish_file()
            except OSError as exc:
                self.failed = BagError(f"cannot finish {self.files[-1].path}: {exc.strerror}")
        self._write_metadata_yaml()
        if self.failed is not None:
            raise self.failed
        return self.directory

    def _bag_info(self, files: list[_FileStats]) -> dict:
        starts = [f.start for f in files if f.start is not None]
        ends = [f.end for f in files if f.end is not None]
        start = min(starts) if starts else 0
        end = max(ends) if ends else 0
        return {"rosbag2_bagfile_information": {
            "version": METADATA_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": end - start},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": sum(f.count for f in files),
            "topics_with_message_count": [
                {"topic_metadata": {"name": t.name, "type": t.type, "serialization_format": "cdr",
                                    "offered_qos_profiles": dump_qos(t.qos),
                                    "type_description_hash": msgdefs.type_hash(t.type)},
                 "message_count": sum(f.topic_counts.get(t.name, 0) for f in files)}
                for t in self.topics.values()
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [f.path.name for f in files],
            "files": [{"path": f.path.name, "starting_time": {"nanoseconds_since_epoch": f.start or 0},
                       "duration": {"nanoseconds": (f.end or 0) - (f.start or 0)}, "message_count": f.count}
                      for f in files],
            "custom_data": {"writer": f"rotor_sim {__version__}"},
            "ros_distro": ROS_DISTRO,
        }}

    def _write_metadata_yaml(self) -> None:
        tmp = self.directory / ".metadata.yaml.part"
        try:
            tmp.write_text(yaml.safe_dump(self._bag_info(self.files), sort_keys=False))
            os.replace(tmp, self.directory / "metadata.yaml")
        except OSError as exc:
            log.error("cannot write %s/metadata.yaml: %s", self.directory, exc.strerror)

    def __enter__(self) -> "BagWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# -- reading ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class BagMessage:
    topic: str
    type: str
    log_time: int
    publish_time: int
    data: bytes
    qos: tuple


def bag_files(path: str | os.PathLike[str]) -> list[Path]:
    """The ``.mcap`` files of a bag directory (in order) or the file itself."""
    p = Path(path)
    if p.is_file():
        return [p]
    if not p.is_dir():
        raise BagError(f"{p}: no such bag (a directory with metadata.yaml or an .mcap file)")
    meta = p / "metadata.yaml"
    if meta.is_file():
        try:
            info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
            files = [p / name for name in info["relative_file_paths"]]
            if all(f.is_file() for f in files):
                return files
        except (yaml.YAMLError, KeyError, TypeError):
            log.warning("%s: unreadable metadata.yaml; using the .mcap files found", p)
    files = sorted(p.glob("*.mcap"), key=lambda f: (len(f.name), f.name))
    if not files:
        raise BagError(f"{p}: no .mcap files in the bag directory")
    return files


def _stream_records(fh) -> Iterator[Any]:
    """Records of an MCAP stream up to the first damaged one (a file cut mid-write)."""
    try:
        for rec in StreamReader(fh, skip_magic=False).records:
            yield rec
    except Exception as exc:  # noqa: BLE001 - any damage (truncation, garbage): stop at the last good record
        log.warning("stopped at a damaged or truncated record (%s): later data is lost", type(exc).__name__)


def _iter_file(path: Path, topics: set[str] | None) -> Iterator[BagMessage]:
    with open(path, "rb") as fh:
        try:
            reader = make_reader(fh)
            summary = reader.get_summary()
            if summary is None:
                raise McapError("no summary")
            for schema, channel, msg in reader.iter_messages(topics=list(topics) if topics else None,
                                                             log_time_order=True):
                yield BagMessage(channel.topic, schema.name if schema else "", msg.log_time, msg.publish_time,
                                 msg.data, tuple(parse_qos(channel.metadata.get("offered_qos_profiles", ""))))
            return
        except (McapError, EOFError, ValueError, KeyError) as exc:
            log.warning("%s: %s; reading it record by record (tolerant mode)", path, exc)
        fh.seek(0)
        schemas: dict[int, Schema] = {}
        channels: dict[int, Channel] = {}
        for rec in _stream_records(fh):
            if isinstance(rec, Schema):
                schemas[rec.id] = rec
            elif isinstance(rec, Channel):
                channels[rec.id] = rec
            elif isinstance(rec, Message):
                ch = channels.get(rec.channel_id)
                if ch is None or (topics and ch.topic not in topics):
                    continue
                sc = schemas.get(ch.schema_id)
                yield BagMessage(ch.topic, sc.name if sc else "", rec.log_time, rec.publish_time, rec.data,
                                 tuple(parse_qos(ch.metadata.get("offered_qos_profiles", ""))))


def iter_messages(path: str | os.PathLike[str], topics: Sequence[str] | None = None) -> Iterator[BagMessage]:
    """Every message of a bag, file by file in log-time order; tolerant of a file cut mid-write."""
    wanted = set(topics) if topics else None
    for f in bag_files(path):
        yield from _iter_file(f, wanted)


def topics_of(path: str | os.PathLike[str]) -> dict[str, TopicInfo]:
    """``{topic: TopicInfo}`` of a bag, from the files' summaries (or a scan when a file has none)."""
    out: dict[str, TopicInfo] = {}
    for f in bag_files(path):
        with open(f, "rb") as fh:
            summary = None
            try:
                summary = make_reader(fh).get_summary()
            except (McapError, EOFError, ValueError):
                pass
            if summary is not None:
                chans, schemas = summary.channels.values(), summary.schemas
            else:
                fh.seek(0)
                chans, schemas = [], {}
                for rec in _stream_records(fh):
                    if isinstance(rec, Schema):
                        schemas[rec.id] = rec
                    elif isinstance(rec, Channel):
                        chans.append(rec)
            for ch in chans:
                sc = schemas.get(ch.schema_id)
                out.setdefault(ch.topic, TopicInfo(ch.topic, sc.name if sc else "",
                                                   tuple(parse_qos(ch.metadata.get("offered_qos_profiles", "")))))
    return out


def schemas_of(path: str | os.PathLike[str]) -> dict[str, str]:
    """``{type name: ros2msg text}`` of a bag."""
    out: dict[str, str] = {}
    for f in bag_files(path):
        with open(f, "rb") as fh:
            for rec in _stream_records(fh):
                if isinstance(rec, Schema):
                    out.setdefault(rec.name, rec.data.decode())
                elif isinstance(rec, Message):
                    break
    return out


# -- CDR decoding of the few types the core needs (no rclpy) ------------------------------------
class _Cdr:
    """Minimal little-endian CDR reader (XCDR1, as ROS 2 Jazzy serializes)."""

    def __init__(self, data: bytes) -> None:
        if len(data) < 4 or data[1] not in (0, 1):
            raise BagError("not a CDR message")
        self.little = data[1] == 1
        self.buf = memoryview(data)[4:]
        self.pos = 0

    def _align(self, n: int) -> None:
        self.pos += (-self.pos) % n

    def u(self, size: int, signed: bool = False) -> int:
        self._align(size)
        v = int.from_bytes(self.buf[self.pos:self.pos + size], "little" if self.little else "big", signed=signed)
        self.pos += size
        return v

    def string(self) -> str:
        n = self.u(4)
        s = bytes(self.buf[self.pos:self.pos + n - 1]).decode()
        self.pos += n
        return s

    def octets(self, n: int) -> memoryview:
        v = self.buf[self.pos:self.pos + n]
        self.pos += n
        return v


def decode_probe_block(data: bytes) -> ProbeBlock:
    """A serialized ``sensor_msgs/PointCloud2`` probe block to arrays."""
    r = _Cdr(data)
    sec, nsec = r.u(4, True), r.u(4)
    frame = r.string()
    height, width = r.u(4), r.u(4)
    fields = []
    for _ in range(r.u(4)):
        name = r.string()
        offset = r.u(4)
        dtype = r.u(1)
        r.u(4)  # count
        fields.append((name, offset, dtype))
    big = bool(r.u(1))
    point_step, _row_step = r.u(4), r.u(4)
    n = r.u(4)
    raw = r.octets(n)
    pts = unpack(bytes(raw), fields, point_step, width, height, big)
    return ProbeBlock(sec * 1_000_000_000 + nsec, pts["t"].copy(), pts["x"].copy(), pts["y"].copy(),
                      pts["phase"].copy(), frame)


def decode_diagnostics(data: bytes) -> list[dict]:
    """A serialized ``diagnostic_msgs/DiagnosticArray`` to ``[{level, name, message, hardware_id, values}]``."""
    r = _Cdr(data)
    r.u(4), r.u(4)
    r.string()
    out = []
    for _ in range(r.u(4)):
        level = r.u(1)
        name, message, hw = r.string(), r.string(), r.string()
        values = {}
        for _ in range(r.u(4)):
            k = r.string()
            values[k] = r.string()
        out.append({"level": level, "name": name, "message": message, "hardware_id": hw, "values": values})
    return out


# -- probe planes as arrays ------------------------------------------------------------------------
@dataclass
class ProbeTrack:
    """Continuous samples of one probe topic from a bag.

    Attributes
    ----------
    t, x, y, phase : ndarray
        Sample times (s), X and Y readings (m), keyphasor phase (rad).
    gaps : list of (float, float)
        ``(time of the last sample before, time of the first after)`` for
        every break in the stream (dropped blocks), s.
    duplicates : int
        Blocks (or samples) dropped because they repeated earlier ones.
    sample_rate : float
        Hz.
    """

    topic: str
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    phase: np.ndarray
    gaps: list[tuple[float, float]] = field(default_factory=list)
    duplicates: int = 0
    sample_rate: float = float("nan")
    blocks: list[ProbeBlock] = field(default_factory=list, repr=False)


def is_probe_topic(topic: str, type_name: str) -> bool:
    return type_name == "sensor_msgs/msg/PointCloud2" and topic.rsplit("/", 2)[-2:-1] == ["probes"]


@dataclass
class _Scan:
    """What one pass over a bag collects."""

    topics: dict[str, dict] = field(default_factory=dict)
    blocks: dict[str, list[ProbeBlock]] = field(default_factory=dict)
    start: int | None = None
    end: int | None = None
    case: tuple[int, str] | None = None  # (case, bearing) from the simulator's /diagnostics


def _scan(path: str | os.PathLike[str]) -> _Scan:
    sc = _Scan()
    for m in iter_messages(path):
        t = sc.topics.setdefault(m.topic, {"type": m.type, "count": 0})
        t["count"] += 1
        sc.start = m.log_time if sc.start is None else min(sc.start, m.log_time)
        sc.end = m.log_time if sc.end is None else max(sc.end, m.log_time)
        if is_probe_topic(m.topic, m.type):
            sc.blocks.setdefault(m.topic, []).append(decode_probe_block(m.data))
        elif sc.case is None and m.type == "diagnostic_msgs/msg/DiagnosticArray":
            for st in decode_diagnostics(m.data):
                case = st["values"].get("case")
                if st["name"].endswith("rotor model") and case and case.isdigit():
                    sc.case = (int(case), st["values"].get("bearing", "uncavitated"))
                    break
    return sc


def read_probe_planes(path: str | os.PathLike[str]) -> dict[str, ProbeTrack]:
    """The probe topics of a bag (``.../probes/<plane>``) as continuous arrays, keyed by topic."""
    return {topic: _track(topic, bl) for topic, bl in _scan(path).blocks.items()}


def _track(topic: str, blocks: list[ProbeBlock]) -> ProbeTrack:
    blocks = sorted(blocks, key=lambda b: b.stamp_ns)
    dts = [float(np.median(np.diff(b.t))) for b in blocks if len(b) > 1]
    period = float(np.median(dts)) if dts else float("nan")
    ts, xs, ys, ps, gaps, dup = [], [], [], [], [], 0
    last = None
    kept = []
    for b in blocks:
        if not len(b):
            continue
        t = b.times
        if last is not None:
            fresh = t > last + 0.5 * period
            if not fresh.any():
                dup += 1
                continue
            if not fresh.all():
                dup += 1
                t, b = t[fresh], ProbeBlock(b.stamp_ns, b.t[fresh], b.x[fresh], b.y[fresh], b.phase[fresh], b.frame_id)
            if t[0] - last > 1.5 * period:
                gaps.append((float(last), float(t[0])))
        ts.append(t)
        xs.append(b.x)
        ys.append(b.y)
        ps.append(b.phase)
        kept.append(b)
        last = t[-1]
    cat = lambda a: np.concatenate(a) if a else np.empty(0)
    return ProbeTrack(topic, cat(ts), cat(xs), cat(ys), cat(ps), gaps, dup, 1.0 / period if period > 0 else float("nan"), kept)


# -- summaries ---------------------------------------------------------------------------------------
def info(path: str | os.PathLike[str]) -> dict:
    """Topics, counts, duration and probe-stream gaps of a bag."""
    sc = _scan(path)
    out = {
        "bag": str(path),
        "files": [str(f) for f in bag_files(path)],
        "messages": sum(t["count"] for t in sc.topics.values()),
        "duration_s": ((sc.end - sc.start) * 1e-9) if sc.start is not None else 0.0,
        "topics": sc.topics,
        "probe_streams": {},
    }
    for topic, bl in sc.blocks.items():
        tr = _track(topic, bl)
        out["probe_streams"][topic] = {
            "samples": int(tr.t.size), "sample_rate_hz": tr.sample_rate,
            "from_s": float(tr.t[0]) if tr.t.size else None, "to_s": float(tr.t[-1]) if tr.t.size else None,
            "gaps": [{"after_s": a, "before_s": b, "missing_s": b - a} for a, b in tr.gaps],
            "duplicates": tr.duplicates,
        }
    return out


def repair(path: str | os.PathLike[str], out: str | os.PathLike[str]) -> dict:
    """Copy every readable message of a (possibly truncated) bag into a new, complete bag at ``out``."""
    msgs = list(iter_messages(path))
    topics: dict[str, TopicInfo] = {}
    for m in msgs:
        topics.setdefault(m.topic, TopicInfo(m.topic, m.type, m.qos))
    with BagWriter(out) as w:
        for t in topics.values():
            w.add_topic(t)
        for m in msgs:
            w.write(m.topic, m.data, m.log_time, m.publish_time)
    return {"bag": str(out), "messages": len(msgs), "topics": {k: w.counts[k] for k in topics}}


def signals_for_analysis(path: str | os.PathLike[str]):
    """A :class:`rotor_sim.report.SignalSet` from a bag's probe topics (one pass over the bag).

    The natural frequency and clearance come from the simulator's
    ``/diagnostics`` in the bag (its case number), when recorded.  Planes are
    named by the topic's last part (``journal``), or by the whole topic when
    two namespaces share one.
    """
    from .cases import resolve_run
    from .report import PlaneSignal, SignalSet

    sc = _scan(path)
    if not sc.blocks:
        raise BagError(f"{path}: no probe topics (.../probes/<plane>, sensor_msgs/msg/PointCloud2) in the bag")
    fn = clearance = None
    if sc.case is not None:
        p = resolve_run(sc.case[0], sc.case[1], {}).params
        fn, clearance = p.natural_frequency, p.clearance
    leaves = [topic.rsplit("/", 1)[-1] for topic in sc.blocks]
    planes = [PlaneSignal(leaf if leaves.count(leaf) == 1 else topic, _track(topic, bl).blocks, 45.0, -45.0)
              for leaf, (topic, bl) in zip(leaves, sc.blocks.items())]
    return SignalSet(planes, None, fn, clearance, str(path))
