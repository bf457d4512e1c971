"""rosbag2-compatible MCAP bags: the public API to write, read, inspect and repair them (no rclpy).

The pieces live in their own modules: :mod:`.bag_writer` (writing),
:mod:`.bag_reader` (streaming reads with integrity checks),
:mod:`.probe_tracks` (probe topics as arrays).  This module adds the two
whole-bag operations, :func:`info` and :func:`repair`; both stream, so memory
is bounded by one chunk, not by the bag.
"""

from __future__ import annotations

import itertools
import os
from pathlib import Path

from .bag_reader import (
    BagError,
    BagMessage,
    BagReader,
    Integrity,
    TopicInfo,
    bag_files,
    iter_messages,
    topics_of,
)
from .bag_writer import COMPRESSION, BagWriter, qos_dict
from .probe_tracks import ProbeCollector, ProbeTrack, is_probe_topic, read_probe_planes

__all__ = [
    "BagError",
    "BagMessage",
    "BagReader",
    "BagWriter",
    "COMPRESSION",
    "Integrity",
    "ProbeTrack",
    "TopicInfo",
    "bag_files",
    "info",
    "is_probe_topic",
    "iter_messages",
    "qos_dict",
    "read_probe_planes",
    "repair",
    "topics_of",
]


def info(path: str | os.PathLike[str]) -> dict:
    """Topics, counts, duration, probe-stream continuity and the integrity report of a bag.

    ``integrity.ok`` is False when anything the bag promises is not in its
    bytes: messages indexed but missing, an unfinished file, a chunk that
    fails its CRC, statistics or ``metadata.yaml`` that disagree with the
    messages present.
    """
    reader = BagReader(path)
    probes = ProbeCollector(keep_samples=False)
    topics: dict[str, dict] = {}
    start = end = None
    for m in reader.messages():
        t = topics.get(m.topic)
        if t is None:
            t = topics[m.topic] = {"type": m.type, "count": 0}
        t["count"] += 1
        start = m.log_time if start is None else min(start, m.log_time)
        end = m.log_time if end is None else max(end, m.log_time)
        probes.offer(m)
    return {
        "bag": str(path),
        "files": [str(f) for f in reader.files],
        "messages": sum(t["count"] for t in topics.values()),
        "duration_s": (end - start) * 1e-9 if start is not None else 0.0,
        "topics": topics,
        "probe_streams": {topic: b.summary() for topic, b in probes.builders.items()},
        "integrity": reader.integrity.as_dict(),
    }


def repair(
    path: str | os.PathLike[str], out: str | os.PathLike[str], compression: str = "zstd"
) -> dict:
    """Copy every readable message of a (possibly damaged) bag into a new, complete bag at ``out``.

    The new bag's index, statistics and ``metadata.yaml`` describe exactly the
    messages copied; what could not be read is listed under ``source_problems``.

    Raises
    ------
    BagError
        When the source holds no readable message (nothing is written then).
    """
    reader = BagReader(path)
    messages = reader.messages()
    first = next(messages, None)
    if first is None:
        problems = "; ".join(reader.integrity.all_problems()) or "it is empty"
        raise BagError(f"{path}: no readable message to repair ({problems}); nothing written")
    with BagWriter(out, compression) as w:
        for m in itertools.chain((first,), messages):
            if m.topic not in w.topics:
                w.add_topic(TopicInfo(m.topic, m.type, m.qos, m.schema))
            w.write(m.topic, m.data, m.log_time, m.publish_time)
    return {
        "bag": str(out),
        "messages": sum(w.counts.values()),
        "topics": dict(w.counts),
        "source_problems": reader.integrity.all_problems(),
    }


def default_repair_path(src: Path) -> Path:
    """``<bag>-repaired`` beside the source."""
    return src.with_name(src.stem + "-repaired")
