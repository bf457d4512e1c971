"""Write rosbag2-compatible MCAP bags (no rclpy).

A bag is a directory holding ``<name>_<i>.mcap`` files and ``metadata.yaml``,
as ``ros2 bag record -s mcap`` makes on ROS 2 Jazzy: profile ``ros2``,
message encoding ``cdr``, schema encoding ``ros2msg`` with the full
dependency text, channel metadata ``offered_qos_profiles`` and
``topic_type_hash``, chunk message indexes, a summary with statistics and the
``rosbag2`` metadata record.

The writer is a context manager that always finishes its files.  It is not
itself protected against ``KeyboardInterrupt``: rotor_sim's processes never
raise one (:mod:`rotor_sim.stop`); a program of one's own that writes
bags should do the same, or mask signals around :meth:`BagWriter.close`.
When a write fails (disk full), the bag is closed as far as the disk allows
and ``metadata.yaml`` is written from what the files really hold, read back
from their bytes.
"""

from __future__ import annotations

import errno
import io
import logging
import os
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import yaml

from . import __version__, msgdefs
from .bag_reader import BagError, BagReader, TopicInfo
from .mcap_writer import McapWriter

log = logging.getLogger(__name__)

#: Chunk compression: our name -> the MCAP chunk's compression field.
COMPRESSION = {"zstd": "zstd", "lz4": "lz4", "none": ""}
ROS_DISTRO = "jazzy"
METADATA_VERSION = 9
#: An infinite QoS duration as rosbag2 Jazzy writes it (RMW_DURATION_INFINITE of rmw/types.h).
_FOREVER = {"sec": 9223372036, "nsec": 854775807}


# -- QoS as rosbag2 (metadata version 9) writes it ---------------------------------------
def qos_dict(
    reliability: str = "reliable",
    durability: str = "volatile",
    history: str = "keep_last",
    depth: int = 10,
) -> dict[str, Any]:
    """One offered QoS profile in rosbag2's v9 YAML form."""
    return {
        "history": history,
        "depth": int(depth),
        "reliability": reliability,
        "durability": durability,
        "deadline": dict(_FOREVER),
        "lifespan": dict(_FOREVER),
        "liveliness": "automatic",
        "liveliness_lease_duration": dict(_FOREVER),
        "avoid_ros_namespace_conventions": False,
    }


#: libyaml's emitter when PyYAML has it (the same text as the pure-Python one for these plain
#: maps and lists, tested; a fifth of the time, which a short corpus bag notices).
_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def _dump_yaml(data, **options) -> str:
    """``yaml.safe_dump(data, sort_keys=False, **options)``, with the fastest safe emitter."""
    return yaml.dump(data, Dumper=_DUMPER, sort_keys=False, **options)


def dump_qos(profiles: Sequence[dict]) -> str:
    """The channel-metadata form: the YAML sequence as one string (every rosbag2 mcap plugin)."""
    key = repr(profiles)  # a bag's topics share a few profiles: each is emitted once per process
    text = _QOS_TEXT.get(key)
    if text is None:
        if len(_QOS_TEXT) >= 64:
            _QOS_TEXT.clear()
        text = _QOS_TEXT[key] = _dump_yaml(
            [dict(p) for p in profiles], default_flow_style=False
        ).strip()
    return text


_QOS_TEXT: dict[str, str] = {}


def _qos_sequence(profiles: Sequence[dict]) -> list[dict]:
    # metadata.yaml v9 form: a YAML sequence of maps.  Fresh copies, so PyYAML writes no anchors
    # (topics share profiles); a profile is a map of scalars and of maps of scalars, so two
    # levels of copying are all of it, at a tenth of deepcopy's cost.
    return [{k: dict(v) if isinstance(v, dict) else v for k, v in p.items()} for p in profiles]


def default_bag_name() -> str:
    """``rotor_sim_<date>_<time>``: the bag directory when the user names none (local time)."""
    return f"rotor_sim_{datetime.now():%Y%m%d_%H%M%S}"


def _type_hash(type_name: str) -> str:
    try:
        return msgdefs.type_hash(type_name)
    except msgdefs.MessageDefinitionError:
        return ""  # a type from elsewhere (repair of a foreign bag): rosbag2 accepts an empty hash


@dataclass
class _FileStats:
    path: Path
    start: int | None = None
    end: int | None = None
    count: int = 0
    topic_counts: dict = field(default_factory=dict)

    def add(self, topics, log_time: int, last_time: int | None = None, each: int = 1) -> None:
        """Count ``each`` messages of each of ``topics``, logged at ``log_time`` (ns) or, with
        ``last_time``, between the two (ns): the file's time span takes in both."""
        self.count += len(topics) * each
        for topic in topics:
            self.topic_counts[topic] = self.topic_counts.get(topic, 0) + each
        last = log_time if last_time is None else last_time
        if self.start is None:
            self.start, self.end = log_time, last
        else:
            self.start = min(self.start, log_time)
            self.end = max(self.end, last)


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

    def __init__(
        self,
        directory: str | os.PathLike[str],
        compression: str = "zstd",
        max_file_size: int = 0,
        max_file_duration: float = 0.0,
        chunk_size: int = 1 << 20,
    ) -> None:
        if compression not in COMPRESSION:
            raise BagError(
                f"compression: unknown {compression!r}; allowed: {', '.join(COMPRESSION)}"
            )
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
        self._writer: McapWriter | None = None
        self._fh: io.BufferedWriter | None = None
        self._channels: dict[str, int] = {}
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
                raise BagError(
                    f"output directory {d} exists and is not empty; choose another (nothing "
                    "overwritten)"
                )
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
        self._writer = McapWriter(
            self._fh, chunk_size=self.chunk_size, compression=COMPRESSION[self.compression]
        )
        self._writer.start(profile="ros2", library=f"rotor_sim {__version__}")
        self._channels = {}
        self._schemas: dict[str, int] = {}
        self.files.append(_FileStats(path))
        for t in self.topics.values():
            self._register(t)

    def _register(self, topic: TopicInfo) -> None:
        assert self._writer is not None
        if topic.type not in self._schemas:
            self._schemas[topic.type] = self._writer.register_schema(
                name=topic.type,
                encoding="ros2msg",
                data=(topic.schema or msgdefs.definition(topic.type)).encode(),
            )
        self._channels[topic.name] = self._writer.register_channel(
            topic=topic.name,
            message_encoding="cdr",
            schema_id=self._schemas[topic.type],
            # as rosbag2 (Jazzy) writes: QoS profiles and the RIHS01 type hash
            metadata={
                "offered_qos_profiles": dump_qos(topic.qos),
                "topic_type_hash": _type_hash(topic.type),
            },
        )

    def _finish_file(self) -> None:
        if self._writer is None:
            return
        f = self.files[-1]
        # as rosbag2's mcap plugin: the BagMetadata encoding without its root key (ros_distro
        # inside)
        self._writer.add_metadata(
            "rosbag2",
            {
                "serialized_metadata": _dump_yaml(
                    self._bag_info([f])["rosbag2_bagfile_information"]
                ),
            },
        )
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

    def write(
        self, topic: str, data: bytes, log_time: int, publish_time: int | None = None
    ) -> None:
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
        # sequence 0, as rosbag2 Jazzy's mcap plugin writes (the publisher's own counter is not
        # kept there); inline rather than through _guard: this is the per-message hot path
        try:
            self._writer.add_message(
                self._channels[topic],
                log_time,
                data,
                publish_time if publish_time is not None else log_time,
            )
        except OSError as exc:
            self._guard_failed(exc)
        f.add((topic,), log_time)
        self.counts[topic] += 1

    def write_block(self, messages: Sequence[tuple[str, bytes]], log_time: int) -> None:
        """:meth:`write` of each ``(topic, data)`` of ``messages`` at one time (ns, log and
        publish): the same bag, with the per-message work done once (a block of the rig)."""
        self.write_blocks(((messages, log_time),))

    def write_blocks(self, blocks: Sequence[tuple[Sequence[tuple[str, bytes]], int]]) -> None:
        """:meth:`write_block` of each ``(messages, log_time)`` of ``blocks``, in one call."""
        if self.failed is not None:
            raise self.failed
        if self.max_file_size or self.max_file_duration_ns:
            for messages, log_time in blocks:
                for topic, data in messages:  # a file may end between two of them
                    self.write(topic, data, log_time, log_time)
            return
        channels = self._channels
        add = self._writer.add_messages
        written: list[str] = []
        first = last = None
        try:
            for messages, log_time in blocks:
                add([(channels[topic], data) for topic, data in messages], log_time, log_time)
                if messages:
                    written += [topic for topic, _ in messages]
                    first = log_time if first is None else min(first, log_time)
                    last = log_time if last is None else max(last, log_time)
        except OSError as exc:
            self._guard_failed(exc)
        finally:
            # counted once per call: the messages of every block the file took before a failure
            if written:
                self.files[-1].add(written, first, last)
                counts = self.counts
                for topic in written:
                    counts[topic] += 1

    def write_columns(
        self, topics: Sequence[str], columns: Sequence[np.ndarray], log_times: np.ndarray
    ) -> None:
        """:meth:`write_block` of each row: block ``i`` is the messages ``columns[k][i]`` (uint8
        rows of one length per column, already in the wire form) on ``topics[k]`` at
        ``log_times[i]`` (ns).  The same bag as :meth:`write_blocks`, with array copies."""
        if self.failed is not None:
            raise self.failed
        times = np.asarray(log_times, np.int64)
        if self.max_file_size or self.max_file_duration_ns:  # a file may end inside a batch
            self.write_blocks(
                [
                    ([(t, col[i].tobytes()) for t, col in zip(topics, columns)], int(times[i]))
                    for i in range(times.size)
                ]
            )
            return
        channels = self._channels
        try:
            self._writer.add_columns([channels[t] for t in topics], columns, times)
        except OSError as exc:
            self._guard_failed(exc)  # the statistics are then recounted from the file's bytes
        if times.size:
            self.files[-1].add(topics, int(times.min()), int(times.max()), times.size)
            for t in topics:
                self.counts[t] += times.size

    def flush(self) -> None:
        """Push completed chunks to the disk (a crash after this loses only the open chunk)."""
        if self._fh is not None and self.failed is None:
            self._guard(lambda: (self._fh.flush(), os.fsync(self._fh.fileno())))

    def _guard(self, action) -> None:
        try:
            action()
        except OSError as exc:
            self._guard_failed(exc)

    def _guard_failed(self, exc: OSError) -> None:
        """Record a failed write as :attr:`failed` and raise it (as a :class:`BagError`)."""
        what = (
            "disk full" if exc.errno in (errno.ENOSPC, errno.EFBIG, errno.EDQUOT) else exc.strerror
        )
        self.failed = BagError(
            f"cannot write {self.files[-1].path}: {what}; recording stopped. The bag keeps "
            "every message up to the last completed chunk: run 'python -m rotor_sim bag "
            f"repair {self.directory}'"
        )
        raise self.failed from None

    def close(self) -> Path:
        """Finish the files and write ``metadata.yaml``; idempotent.

        Raises
        ------
        BagError
            If finishing fails now (a failure already raised by :meth:`write`
            or :meth:`flush` is not raised a second time).
        """
        if self.closed:
            return self.directory
        self.closed = True
        earlier = self.failed
        if self.failed is None:
            try:
                self._finish_file()
            except OSError as exc:
                self.failed = BagError(f"cannot finish {self.files[-1].path}: {exc.strerror}")
        if self.failed is not None:
            self._abandon_file()
            self._recount_from_bytes()
        self._write_metadata_yaml()
        if self.failed is not None and self.failed is not earlier:
            raise self.failed
        return self.directory

    def _abandon_file(self) -> None:
        # After a failed write the mcap writer's state is unknown: close the file as it is.
        if self._fh is not None:
            try:
                self._fh.close()
            except OSError:
                pass
        self._writer = None
        self._fh = None

    def _recount_from_bytes(self) -> None:
        """Make the per-file statistics what the files really hold (after a failure)."""
        try:
            integrity = BagReader(self.directory).check()
        except BagError:
            return
        by_name = {f.path.name: f for f in integrity.files}
        for f in self.files:
            got = by_name.get(f.path.name)
            if got is not None:
                f.count, f.topic_counts, f.start, f.end = (
                    got.messages,
                    dict(got.topics),
                    got.start,
                    got.end,
                )

    def _bag_info(self, files: list[_FileStats]) -> dict:
        starts = [f.start for f in files if f.start is not None]
        ends = [f.end for f in files if f.end is not None]
        start = min(starts) if starts else 0
        end = max(ends) if ends else 0
        return {
            "rosbag2_bagfile_information": {
                "version": METADATA_VERSION,
                "storage_identifier": "mcap",
                "duration": {"nanoseconds": end - start},
                "starting_time": {"nanoseconds_since_epoch": start},
                "message_count": sum(f.count for f in files),
                "topics_with_message_count": [
                    {
                        "topic_metadata": {
                            "name": t.name,
                            "type": t.type,
                            "serialization_format": "cdr",
                            "offered_qos_profiles": _qos_sequence(t.qos),
                            "type_description_hash": _type_hash(t.type),
                        },
                        "message_count": sum(f.topic_counts.get(t.name, 0) for f in files),
                    }
                    for t in self.topics.values()
                ],
                "compression_format": "",
                "compression_mode": "",
                "relative_file_paths": [f.path.name for f in files],
                "files": [
                    {
                        "path": f.path.name,
                        "starting_time": {"nanoseconds_since_epoch": f.start or 0},
                        "duration": {"nanoseconds": (f.end or 0) - (f.start or 0)},
                        "message_count": f.count,
                    }
                    for f in files
                ],
                "custom_data": {"writer": f"rotor_sim {__version__}"},
                "ros_distro": ROS_DISTRO,
            }
        }

    def _write_metadata_yaml(self) -> None:
        tmp = self.directory / ".metadata.yaml.part"
        try:
            with open(tmp, "w", encoding="utf-8") as fh:
                fh.write(_dump_yaml(self._bag_info(self.files)))
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, self.directory / "metadata.yaml")
        except OSError as exc:
            tmp.unlink(missing_ok=True)
            log.error(
                "cannot write %s/metadata.yaml (%s): the .mcap files are the whole bag; "
                "'python -m rotor_sim bag repair %s' rebuilds it elsewhere",
                self.directory,
                exc.strerror,
                self.directory,
            )

    def __enter__(self) -> "BagWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
