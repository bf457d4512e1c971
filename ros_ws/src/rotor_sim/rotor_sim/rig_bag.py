"""Bags written offline, straight from the model: the live rig's messages without DDS (no rclpy).

:func:`write_bag` runs a :class:`~rotor_sim.simulator_config.SimulatorConfig` (a scenario or a
plain case) through the same :class:`~rotor_sim.stream.RigStream` and the same
:func:`~rotor_sim.rig_topics.block_messages` as the ``simulator`` node and writes what the node
would publish -- probe blocks, shaft, /clock, truth and truth events, with the publishers' QoS
-- to a rosbag2 MCAP bag, byte for byte as a recording of the live node holds them
(:func:`wire_form`).  Each message is logged at the simulated time the node would send it
(the end of its block), so the bag is deterministic: the same configuration gives the same
messages.  ``/diagnostics`` (a 1 Hz wall-clock status of the live node) is not part of it.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Callable

import numpy as np

from .bag_reader import TopicInfo
from .bag_writer import BagWriter
from .rig_topics import TOPICS, batch_columns, block_columns, block_messages, like_runs
from .simulator_config import SimulatorConfig

log = logging.getLogger(__name__)
#: Blocks integrated per call (:meth:`RigStream.next_blocks`): 5 s of the default stream, so the
#: per-call costs of the model and of the message rows (array operations on a few rows cost
#: what they cost on many) are spread over 100 blocks; twice that was slower (measured: the
#: rows of a batch, 3.3 MB, then no longer stay in the core's 4 MB cache).  The bag is the same
#: whatever it is.
BATCH_BLOCKS = 100


def topic_name(namespace: str, name: str) -> str:
    """The absolute topic a node in ``namespace`` publishes ``name`` on."""
    if name.startswith("/"):
        return name
    ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
    return f"{ns}/{name}"


#: rmw_fastrtps pads every serialized payload to a multiple of this many bytes.
WIRE_ALIGN = 4


def wire_form(data: bytes) -> bytes:
    """A serialized message as Fast DDS sends it, and so as a live recording holds it.

    rmw_fastrtps pads every serialized payload with zeros to a multiple of 4 bytes (measured:
    a 16153-byte probe block arrives as 16156 bytes, a 72-byte shaft message unchanged); the
    padding lies after the last field, so every CDR reader ignores it.
    """
    pad = -len(data) % WIRE_ALIGN
    return data + b"\0" * pad if pad else data


def wire_rows(rows: np.ndarray) -> np.ndarray:
    """:func:`wire_form` of every row of a ``(B, length)`` uint8 array of messages."""
    pad = -rows.shape[1] % WIRE_ALIGN
    if not pad:
        return rows
    out = np.empty((rows.shape[0], rows.shape[1] + pad), np.uint8)  # np.pad: 4 times the time
    out[:, : rows.shape[1]] = rows
    out[:, rows.shape[1] :] = 0
    return out


def _write_batch(writer: BagWriter, stream, names: dict[str, str], blocks: list) -> None:
    """Write a batch of blocks: each run of like blocks as columns of messages, made with
    array copies, and any other block message by message (the same bytes either way)."""
    for run in like_runs(blocks):
        made = block_columns(stream, run, align=WIRE_ALIGN) if len(run) > 1 else None
        if made is None:
            writer.write_blocks(
                [
                    (
                        [
                            (names[key], wire_form(data))
                            for key, data in block_messages(stream, b, align=WIRE_ALIGN)
                        ],
                        b.end_ns,
                    )
                    for b in run
                ]
            )
        else:
            keys, columns = made
            writer.write_columns(
                [names[k] for k in keys],
                [wire_rows(c) for c in columns],
                np.array([b.end_ns for b in run], np.int64),
            )


def _write_columns(writer: BagWriter, stream, names: dict[str, str], cols) -> None:
    """Write the like blocks of a batch given as columns (:meth:`RigStream.next_batch`): the
    bytes :func:`_write_batch` writes of the same blocks."""
    for keys, columns, end_ns in batch_columns(stream, cols, align=WIRE_ALIGN):
        writer.write_columns([names[k] for k in keys], [wire_rows(c) for c in columns], end_ns)


def write_bag(
    cfg: SimulatorConfig,
    out: str | Path,
    namespace: str = "/",
    compression: str = "zstd",
    progress: Callable[[float], None] | None = None,
    chunk_size: int = 1 << 20,
    strict: bool = False,
) -> tuple[Path, dict[str, int]]:
    """Simulate ``cfg`` for its duration and write the rig's messages to a new bag ``out``.

    Returns the bag directory and the messages written per topic.  On journal contact the bag
    ends with the last good block (its truth and events included).

    Parameters
    ----------
    compression : {"zstd", "lz4", "none"}
        MCAP chunk compression (the messages are the same whatever it is).
    chunk_size : int
        Uncompressed bytes per MCAP chunk.
    strict : bool
        Raise the journal-contact error (after finishing the bag) instead of logging it.

    Raises
    ------
    rotor_sim.bag_reader.BagError
        If ``out`` exists and is not empty, or the disk fills up (the bag then holds every
        completed chunk).
    rotor_sim.errors.SimulationError
        With ``strict``, when the journal reached the wall before the end.
    """
    if cfg.duration <= 0:
        raise ValueError("write_bag needs a configuration with a duration > 0")
    stream = cfg.make_stream()
    names = {key: topic_name(namespace, t.name) for key, t in TOPICS.items()}
    end_ns = int(round(cfg.duration * 1e9))
    error = None
    with BagWriter(out, compression, chunk_size=chunk_size) as writer:
        for key, t in TOPICS.items():
            writer.add_topic(TopicInfo(names[key], t.type, (t.qos,)))
        while stream.time_ns < end_ns and error is None:
            cols, blocks = stream.next_batch(BATCH_BLOCKS, end_ns)
            if cols is None and not blocks:
                break
            if cols is not None:
                _write_columns(writer, stream, names, cols)
            _write_batch(writer, stream, names, blocks)
            error = blocks[-1].error if blocks else None  # only a batch's last block has one
            if progress is not None:
                progress(min(1.0, stream.time_ns / end_ns))
        counts = dict(writer.counts)
    if error is not None:
        if strict:
            raise error
        log.error("%s", error)
    return Path(out), counts
