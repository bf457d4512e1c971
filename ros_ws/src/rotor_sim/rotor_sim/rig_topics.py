"""The simulator's topics and the serialized messages of one block (no rclpy).

One table, :data:`TOPICS`, names every topic the rig publishes per block, with its ROS type
and the QoS the publisher offers (rosbag2's ``offered_qos_profiles`` form).  The live node
creates its publishers from it and the offline bag writer (:mod:`rotor_sim.rig_bag`) its
channels, and both send the bytes :func:`block_messages` makes: a recording of the live rig
and an offline one carry the same messages (:func:`block_columns` makes those of many like
blocks at once, for the offline writer).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator, Sequence

import numpy as np

from .bag_writer import qos_dict
from .blocks import (
    FRAMES,
    clock_rows,
    serialize,
    serialize_clock,
    serialize_rows,
    serialize_shaft,
    shaft_rows,
)
from .stream import BlockColumns, RigBlock, RigStream
from .truth import Truth
from .truth_cdr import events_message, truth_message, truth_rows


@dataclass(frozen=True)
class RigTopic:
    """A topic of the rig: name (relative to the node's namespace unless absolute), type, QoS."""

    name: str
    type: str
    qos: dict


#: Probe blocks: reliable, deep enough for several seconds of blocks so a recorder that stalls
#: briefly loses nothing (a best-effort subscriber matches too).
PROBE_QOS = qos_dict(depth=1000)
#: Low-rate state topics (diagnostics, the analyzer's outputs).
STATE_QOS = qos_dict(depth=100)
#: /clock as rosbag2 and rclpy's time source use it.
CLOCK_QOS = qos_dict(depth=10)
#: Ground truth: transient local ("latched"), so a recorder or monitor that matches a little
#: after the first block still receives it (rosbag2 and our recorder adapt to it).
TRUTH_QOS = qos_dict(depth=1000, durability="transient_local")

TOPICS: dict[str, RigTopic] = {
    "disc": RigTopic("probes/disc", "sensor_msgs/msg/PointCloud2", PROBE_QOS),
    "journal": RigTopic("probes/journal", "sensor_msgs/msg/PointCloud2", PROBE_QOS),
    # one message per block, so as deep as the probe blocks: at time_scale 0 the node can run
    # far ahead of a recorder, and a writer that keeps 100 lost shaft messages the probes kept
    "shaft": RigTopic("shaft", "sensor_msgs/msg/JointState", PROBE_QOS),
    "clock": RigTopic("/clock", "rosgraph_msgs/msg/Clock", CLOCK_QOS),
    "truth": RigTopic("truth", "diagnostic_msgs/msg/DiagnosticArray", TRUTH_QOS),
    "events": RigTopic("truth/events", "diagnostic_msgs/msg/DiagnosticArray", TRUTH_QOS),
}
#: The hardware id of the truth statuses.
TRUTH_HARDWARE_ID = "rotor_sim/model"


def block_messages(
    stream: RigStream, block: RigBlock, clock: bool = True, truth: bool = True, align: int = 1
) -> list[tuple[str, bytes]]:
    """``[(key of TOPICS, CDR bytes), ...]`` of one block, in publication order.

    Probe planes lost to a dropout are absent; ``truth/events`` only when an event started or
    ended in the block.  ``align`` > 1 pads the probe blocks to a multiple of that many bytes
    as they are made (the offline writer's wire form, without a second copy).
    """
    out = [(plane, serialize(pb, FRAMES[plane], align)) for plane, pb in block.planes.items()]
    out.append(("shaft", serialize_shaft(block.last_ns, block.theta, block.omega)))
    if clock:
        out.append(("clock", serialize_clock(block.end_ns)))
    if truth and block.truth is not None:
        name = stream.scenario.name if stream.scenario is not None else ""
        runner = stream.runner
        ends = {} if runner is None else {e.name: runner.end_time(e) for e in block.active}
        offset = stream.stream_time(0.0)
        out.append(
            (
                "truth",
                truth_message(
                    block.last_ns, block.truth, name, block.active, ends, offset, TRUTH_HARDWARE_ID
                ),
            )
        )
        if block.edges:
            ends = {e.event.name: runner.end_time(e.event) for e in block.edges}
            out.append(
                (
                    "events",
                    events_message(
                        block.last_ns, block.edges, name, ends, offset, TRUTH_HARDWARE_ID
                    ),
                )
            )
    return out


def block_columns(
    stream: RigStream, blocks: Sequence[RigBlock], align: int = 1
) -> tuple[list[str], list[np.ndarray]] | None:
    """:func:`block_messages` of like blocks at once: ``(keys, columns)``, where
    ``columns[k][i]`` (a uint8 row) is block ``i``'s message on ``keys[k]``, the same bytes.

    Like blocks (:func:`like_blocks`) have the same messages in the same layout.  None when
    their truth messages differ in layout after all; then make them one by one.
    """
    first = blocks[0]
    planes = {
        plane: (
            [b.planes[plane].points for b in blocks],
            np.array([b.planes[plane].stamp_ns for b in blocks], np.int64),
        )
        for plane in first.planes
    }
    return _rows(
        stream,
        planes,
        np.array([b.last_ns for b in blocks], np.int64),
        np.array([b.theta for b in blocks]),
        np.array([b.omega for b in blocks]),
        np.array([b.end_ns for b in blocks], np.int64),
        None if first.truth is None else [b.truth for b in blocks],
        first.active,
        align,
    )


def batch_columns(
    stream: RigStream, cols: BlockColumns, align: int = 1
) -> Iterator[tuple[list[str], list[np.ndarray], np.ndarray]]:
    """:func:`block_columns` of the blocks of ``cols``, run by run of like truth messages (one
    regime, in contact or not): ``(keys, columns, end_ns)`` per run, ``end_ns`` the blocks'
    (int64 ns).  The rows :func:`block_messages` gives each block, without its objects."""
    n = cols.samples
    for run in _truth_runs(cols.truths, len(cols)):
        made = _rows(
            stream,
            {
                plane: (pts[run.start * n : run.stop * n], cols.stamp_ns[run])
                for plane, pts in cols.points.items()
            },
            cols.last_ns[run],
            cols.theta[run],
            cols.omega[run],
            cols.end_ns[run],
            None if cols.truths is None else cols.truths[run],
            cols.active,
            align,
        )
        assert made is not None  # a run's truths share their layout
        yield *made, cols.end_ns[run]


def _truth_runs(truths: list[Truth] | None, count: int) -> Iterator[slice]:
    """``range(count)`` cut where the truth messages' layout changes (:func:`like_blocks`)."""
    if truths is None:
        yield slice(0, count)
        return
    kinds = [(t.regime, t.contact_force > 0) for t in truths]
    i = 0
    for j in range(1, count + 1):
        if j == count or kinds[j] != kinds[i]:
            yield slice(i, j)
            i = j


def _rows(
    stream: RigStream,
    planes: dict[str, tuple[Sequence[np.ndarray] | np.ndarray, np.ndarray]],
    last_ns: np.ndarray,
    theta: np.ndarray,
    omega: np.ndarray,
    end_ns: np.ndarray,
    truths: Sequence[Truth] | None,
    active: list,
    align: int,
) -> tuple[list[str], list[np.ndarray]] | None:
    """The rows of :func:`block_columns` from the blocks' values: per plane ``(points, stamps
    ns)`` (points as :func:`~rotor_sim.blocks.serialize_rows` takes them), then per block the
    last and end stamps (ns), shaft angle (rad) and speed (rad/s), and the truths (or None)."""
    keys, columns = [], []
    for plane, (points, stamps) in planes.items():
        keys.append(plane)
        columns.append(serialize_rows(points, stamps, FRAMES[plane], align))
    keys.append("shaft")
    columns.append(shaft_rows(last_ns, theta, omega))
    keys.append("clock")
    columns.append(clock_rows(end_ns))
    if truths is not None:
        name = stream.scenario.name if stream.scenario is not None else ""
        runner = stream.runner
        ends = {} if runner is None else {e.name: runner.end_time(e) for e in active}
        rows = truth_rows(
            last_ns,
            truths,
            name,
            active,
            ends,
            stream.stream_time(0.0),
            TRUTH_HARDWARE_ID,
        )
        if rows is None:
            return None
        keys.append("truth")
        columns.append(rows)
    return keys, columns


def like_blocks(a: RigBlock, b: RigBlock) -> bool:
    """``a`` and ``b`` have the same messages in the same layout (:func:`block_columns`): the
    same planes of whole, pre-built rows of one size, no event edge or error, the same events
    active, truth in both or neither."""
    if any(x.edges or x.error is not None for x in (a, b)) or b.planes.keys() != a.planes.keys():
        return False
    for plane, pb in b.planes.items():
        pa = a.planes[plane]
        if pb.points is None or pa.points is None or len(pb) != len(pa):
            return False
    if (a.truth is None) != (b.truth is None) or b.active != a.active:
        return False
    return a.truth is None or (
        a.truth.regime == b.truth.regime
        and (a.truth.contact_force > 0) == (b.truth.contact_force > 0)
    )


def like_runs(blocks: Sequence[RigBlock]) -> Iterator[Sequence[RigBlock]]:
    """``blocks`` cut into runs of consecutive like blocks (:func:`like_blocks` of the first)."""
    i = 0
    while i < len(blocks):
        j = i + 1
        while j < len(blocks) and like_blocks(blocks[i], blocks[j]):
            j += 1
        yield blocks[i:j]
        i = j
