"""The probe topics of a bag as continuous arrays per plane; gaps, duplicates, restarts listed.

Blocks are taken in the order they were recorded and judged by the rule of
:mod:`rotor_sim.continuity` (the same rule the analyzer applies live).  A
track keeps the first run of its source: if the source restarted (a looping
player, a restarted simulator) the later runs are counted in
``ProbeTrack.restarts`` but not appended, since their times go backwards.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from .bag_reader import BagMessage, BagReader
from .blocks import BlockFormatError, ProbeBlock
from .continuity import StreamContinuity, Verdict
from .msgdecode import MessageDecoder

PROBE_TYPE = "sensor_msgs/msg/PointCloud2"


def is_probe_topic(topic: str, type_name: str) -> bool:
    """``.../probes/<plane>`` carrying PointCloud2 blocks."""
    return type_name == PROBE_TYPE and topic.rsplit("/", 2)[-2:-1] == ["probes"]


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
        Blocks (or parts of blocks) dropped because they repeated earlier samples.
    restarts : list of float
        Stream times (s) at which the source started again; not in the arrays.
    malformed : list of str
        Blocks that could not be decoded (skipped), with the reason.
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
    restarts: list[float] = field(default_factory=list)
    malformed: list[str] = field(default_factory=list)
    sample_rate: float = float("nan")
    blocks: list[ProbeBlock] = field(default_factory=list, repr=False)

    def summary(self) -> dict:
        """The track in ``bag info`` form."""
        return {
            "samples": int(self.t.size),
            "sample_rate_hz": self.sample_rate,
            "from_s": float(self.t[0]) if self.t.size else None,
            "to_s": float(self.t[-1]) if self.t.size else None,
            "gaps": [{"after_s": a, "before_s": b, "missing_s": b - a} for a, b in self.gaps],
            "duplicates": self.duplicates,
            "restarts_s": self.restarts,
            "malformed_blocks": self.malformed,
        }


class TrackBuilder:
    """Builds one :class:`ProbeTrack` block by block.

    Parameters
    ----------
    topic : str
    keep_samples : bool
        Keep the arrays (for analysis); ``False`` keeps only counts, times and
        gaps, so memory stays constant however long the bag (``bag info``).
    """

    def __init__(self, topic: str, keep_samples: bool = True) -> None:
        self.topic = topic
        self.keep = keep_samples
        self.cont = StreamContinuity()
        self.period_ns: float | None = None
        self.blocks: list[ProbeBlock] = []
        self.samples = 0
        self.first: float | None = None
        self.last: float | None = None
        self.gaps: list[tuple[float, float]] = []
        self.duplicates = 0
        self.restarts: list[float] = []
        self.malformed: list[str] = []
        self.stopped = False  # after a restart: later runs are not appended

    def add(self, block: ProbeBlock) -> None:
        """Take a block's new samples; count duplicates, gaps, restarts (later runs dropped)."""
        if not len(block):
            return
        if self.period_ns is None:
            if len(block) < 2:
                return
            self.period_ns = float(np.median(np.diff(block.t))) * 1e9
            if not self.period_ns > 0:
                self.malformed.append(
                    f"block at {block.stamp_ns * 1e-9:.6g} s: sample times do not increase"
                )
                self.period_ns = None
                return
        t_ns = block.stamp_ns + np.round(block.t * 1e9)
        c = self.cont.check(t_ns, self.period_ns, block.x.tobytes())
        if c.verdict is Verdict.DUPLICATE:
            self.duplicates += 1
            return
        if c.verdict is Verdict.RESTART:
            self.restarts.append(float(t_ns[0]) * 1e-9)
            self.stopped = True
            return
        if self.stopped:
            return
        if c.verdict is Verdict.OVERLAP:
            self.duplicates += 1
            block = ProbeBlock(
                block.stamp_ns,
                block.t[c.keep],
                block.x[c.keep],
                block.y[c.keep],
                block.phase[c.keep],
                block.frame_id,
            )
        if c.verdict is Verdict.GAP and self.last is not None:
            self.gaps.append((self.last, float(block.times[0])))
        times = block.times
        self.first = float(times[0]) if self.first is None else self.first
        self.last = float(times[-1])
        self.samples += len(block)
        if self.keep:
            self.blocks.append(block)

    def track(self) -> ProbeTrack:
        """The track so far (its arrays are empty when samples are not kept)."""

        def cat(key):
            return (
                np.concatenate([getattr(b, key) for b in self.blocks])
                if self.blocks
                else np.empty(0)
            )

        t = np.concatenate([b.times for b in self.blocks]) if self.blocks else np.empty(0)
        rate = 1e9 / self.period_ns if self.period_ns else float("nan")
        tr = ProbeTrack(
            self.topic,
            t,
            cat("x"),
            cat("y"),
            cat("phase"),
            self.gaps,
            self.duplicates,
            self.restarts,
            self.malformed,
            rate,
            self.blocks,
        )
        if not self.keep:
            tr.t = np.empty(0)
        return tr

    def summary(self) -> dict:
        """The track in ``bag info`` form; sample count and span are right even without samples."""
        out = self.track().summary()
        out.update(samples=self.samples, from_s=self.first, to_s=self.last)
        return out


class ProbeCollector:
    """Feeds a bag's probe messages, as they stream by, to one :class:`TrackBuilder` per topic."""

    def __init__(self, keep_samples: bool = True) -> None:
        self.keep = keep_samples
        self.decoder = MessageDecoder()
        self.builders: dict[str, TrackBuilder] = {}

    def offer(self, m: BagMessage) -> bool:
        """Take ``m`` if it is a probe block; True if it was one."""
        if not is_probe_topic(m.topic, m.type):
            return False
        b = self.builders.get(m.topic)
        if b is None:
            b = self.builders[m.topic] = TrackBuilder(m.topic, self.keep)
        try:
            block = self.decoder.probe_block(m.data, m.schema)
        except BlockFormatError as exc:
            b.malformed.append(f"message at log time {m.log_time * 1e-9:.6f} s: {exc}")
            return True
        b.add(block)
        return True


def read_probe_planes(path: str | os.PathLike[str]) -> dict[str, ProbeTrack]:
    """The probe topics of a bag (``.../probes/<plane>``) as continuous arrays, keyed by topic."""
    col = ProbeCollector()
    for m in BagReader(path).messages():
        col.offer(m)
    return {topic: b.track() for topic, b in col.builders.items()}
