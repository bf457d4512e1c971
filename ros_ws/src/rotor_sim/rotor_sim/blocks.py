"""Layout of a probe block: the binary format of ``probes/<plane>`` messages.

A block is a ``sensor_msgs/PointCloud2`` following the LiDAR convention of
per-point time fields: ``header.stamp`` is the simulated time of the first
sample; each point has four little-endian float64 fields

=======  ====  =====================================================
field    unit  meaning
=======  ====  =====================================================
t        s     time of the sample since ``header.stamp``
x        m     reading of the X probe (along its axis)
y        m     reading of the Y probe (along its axis)
phase    rad   shaft angle since the once-per-revolution mark, [0, 2 pi)
=======  ====  =====================================================

This module knows only bytes and numpy arrays (no rclpy), so a bag reader,
the analyzer and the tests use the same definition as the simulator.
"""

from __future__ import annotations

import functools
import struct
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from .errors import RotorSimError
from .msgencode import CDR_LE

FIELD_NAMES = ("t", "x", "y", "phase")
#: numpy dtype of one point (little-endian float64 x 4, 32 bytes).
POINT_DTYPE = np.dtype([(name, "<f8") for name in FIELD_NAMES])
POINT_STEP = POINT_DTYPE.itemsize
#: PointField datatype code of FLOAT64 (sensor_msgs/PointField).
FLOAT64 = 8
#: Largest block a reader accepts (samples): 10 s at 100 kHz; anything larger is a malformed
#: message.
MAX_BLOCK_SAMPLES = 1_000_000
#: Largest point accepted, bytes (our points are 32 bytes; room for extra fields).
MAX_POINT_STEP = 4096
#: Frame ids naming the probe planes.
FRAMES = {"disc": "rotor_sim/disc_probes", "journal": "rotor_sim/journal_probes"}


class BlockFormatError(RotorSimError):
    """A message does not have the probe-block layout."""


@dataclass(frozen=True)
class ProbeBlock:
    """One block of one probe plane, as arrays.

    Attributes
    ----------
    stamp_ns : int
        Simulated time of the first sample, ns.
    t : ndarray
        Sample times since the stamp, s.
    x, y : ndarray
        X and Y probe readings, m.
    phase : ndarray
        Keyphasor phase, rad.
    frame_id : str
        Probe plane.
    points : ndarray or None
        The same samples as C-ordered ``(n, 4)`` float64 rows (t, x, y, phase), all finite,
        when the producer built them that way (:class:`rotor_sim.stream.RigStream` does):
        :func:`serialize` then sends them without re-packing.  ``t``, ``x``, ``y`` and
        ``phase`` are views of its columns.
    """

    stamp_ns: int
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    phase: np.ndarray
    frame_id: str = ""
    points: np.ndarray | None = field(default=None, repr=False, compare=False)

    @classmethod
    def from_points(cls, stamp_ns: int, points: np.ndarray, frame_id: str = "") -> "ProbeBlock":
        """A block whose arrays are the columns of finite ``(n, 4)`` rows (t, x, y, phase)."""
        return cls(
            stamp_ns, points[:, 0], points[:, 1], points[:, 2], points[:, 3], frame_id, points
        )

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def times(self) -> np.ndarray:
        """Absolute sample times, s."""
        return self.stamp_ns * 1e-9 + self.t


def pack(t: np.ndarray, x: np.ndarray, y: np.ndarray, phase: np.ndarray) -> bytes:
    """Block point data (``width * POINT_STEP`` bytes): rows of little-endian (t, x, y, phase)."""
    pts = np.stack((t, x, y, phase), axis=1).astype(
        "<f8", copy=False
    )  # C order: the POINT_DTYPE layout
    if not np.isfinite(pts).all():
        raise BlockFormatError("refusing to pack non-finite samples")
    return pts.tobytes()


class _CdrLayout:
    """The constant parts of a probe block's CDR (XCDR1, little endian) for one frame id.

    A serialized ``sensor_msgs/PointCloud2`` is: encapsulation header; ``header.stamp`` (int32,
    uint32); ``frame_id``; height, width; the fields; is_bigendian; point_step, row_step; data;
    is_dense -- each primitive aligned to its size from the end of the encapsulation header.  Only
    the stamp, the width, row_step and the data change from block to block, and every alignment
    is fixed by the frame id, so the rest is computed once here.
    """

    def __init__(self, frame_id: str) -> None:
        body = bytearray()

        def align(n: int) -> None:
            body.extend(b"\0" * ((-len(body)) % n))

        def string(text: str) -> None:
            raw = text.encode() + b"\0"
            align(4)
            body.extend(struct.pack("<I", len(raw)) + raw)

        body.extend(b"\0" * 8)  # the stamp, filled in per block
        string(frame_id)
        align(4)
        self.dims_at = len(body)  # height, width: per block
        body.extend(b"\0" * 8)
        body.extend(struct.pack("<I", len(FIELD_NAMES)))
        for i, name in enumerate(FIELD_NAMES):
            string(name)
            align(4)
            body.extend(struct.pack("<I", i * 8) + bytes([FLOAT64]))
            align(4)
            body.extend(struct.pack("<I", 1))
        body.extend(b"\0")  # is_bigendian = false
        align(4)
        self.middle = bytes(body[self.dims_at + 8 :])  # fields .. is_bigendian and padding
        self.frame = bytes(body[8 : self.dims_at])


@functools.lru_cache(maxsize=64)
def _layout(frame_id: str) -> _CdrLayout:
    return _CdrLayout(frame_id)


def serialize(block: ProbeBlock, frame_id: str, align: int = 1) -> bytes:
    """A probe block as the serialized (CDR) ``sensor_msgs/PointCloud2`` ROS 2 publishes.

    The same message ``rclpy.serialization.serialize_message`` makes, of the same length (tested
    by deserializing with rclpy; only padding bytes differ, which Fast-CDR leaves uninitialised
    and we zero), at a fraction of the cost: the simulator publishes these bytes directly.
    ``align`` > 1 pads the message with zeros to a multiple of that many bytes, in the same copy
    (what :func:`rotor_sim.rig_bag.wire_form` adds).
    """
    lay = _layout(frame_id)
    if block.points is not None and block.points.flags.c_contiguous:
        # little-endian float64 rows, checked finite when built: joined from the array's own
        # memory, without a copy of their own first
        data = memoryview(block.points).cast("B")
    else:
        data = pack(block.t, block.x, block.y, block.phase)
    sec, nsec = ns_to_stamp(block.stamp_ns)
    parts = [*_cloud_head(lay, len(block), struct.pack("<iI", sec, nsec)), data, b"\x01"]
    if align > 1:
        parts.append(b"\0" * (-sum(map(len, parts)) % align))
    return b"".join(parts)


def _cloud_head(lay: _CdrLayout, n: int, stamp: bytes) -> tuple[bytes, ...]:
    """A probe block's message before its points: encapsulation, ``stamp`` (8 bytes), frame
    id, height and width, the fields, point_step, row_step and the points' length."""
    return (
        CDR_LE,
        stamp,
        lay.frame,
        struct.pack("<II", 1, n),
        lay.middle,
        struct.pack("<III", POINT_STEP, POINT_STEP * n, POINT_STEP * n),
    )


# -- many blocks at once: one row of bytes per message (the offline writer's batches) ---------
def stamp_rows(stamps_ns: np.ndarray) -> np.ndarray:
    """``header.stamp`` of each of ``stamps_ns`` (ns) as CDR bytes: ``(B, 8)`` uint8 rows of
    little-endian int32 s and uint32 ns (what :func:`ns_to_stamp` and ``struct`` give)."""
    sec, nsec = np.divmod(np.asarray(stamps_ns, np.int64), 1_000_000_000)
    if sec.size and (sec.min() < -(2**31) or sec.max() >= 2**31):
        raise BlockFormatError("a stamp beyond int32 seconds")
    out = np.empty((sec.size, 2), "<u4")
    out[:, 0] = sec.astype("<i4").view("<u4")
    out[:, 1] = nsec
    return out.view(np.uint8)


def serialize_rows(
    points: Sequence[np.ndarray] | np.ndarray, stamps_ns: np.ndarray, frame_id: str, align: int = 1
) -> np.ndarray:
    """:func:`serialize` of ``B`` blocks of ``n`` samples each, as ``(B, length)`` uint8 rows.

    Row ``i`` is the message of the block stamped ``stamps_ns[i]`` (ns) whose finite
    ``(n, 4)`` float64 rows (t, x, y, phase) are ``points[i]``: the same bytes as
    :func:`serialize` of that block, made with array copies instead of one join each.
    ``points`` may also be one ``(B n, 4)`` array, the blocks' rows one after another (copied
    in one go).
    """
    b = len(stamps_ns)
    joined = isinstance(points, np.ndarray)
    n = points.shape[0] // b if joined else points[0].shape[0]
    lay = _layout(frame_id)
    data_len = POINT_STEP * n
    head = b"".join(_cloud_head(lay, n, bytes(8)))  # the stamps go in below
    at = len(head) + data_len
    size = at + 1
    rows = np.empty((b, size + (-size % align if align > 1 else 0)), np.uint8)
    rows[:, : len(head)] = np.frombuffer(head, np.uint8)
    rows[:, 4:12] = stamp_rows(stamps_ns)
    data = rows[:, len(head) : at]
    if joined:
        data[:] = np.ascontiguousarray(points, "<f8").reshape(b, -1).view(np.uint8)
    for i, pts in enumerate(() if joined else points):
        data[i] = np.ascontiguousarray(pts, "<f8").reshape(-1).view(np.uint8)
    rows[:, at] = 1  # is_dense
    rows[:, at + 1 :] = 0
    return rows


def clock_rows(stamps_ns: np.ndarray) -> np.ndarray:
    """:func:`serialize_clock` of each of ``stamps_ns`` (ns), as ``(B, 12)`` uint8 rows."""
    rows = np.empty((len(stamps_ns), 12), np.uint8)
    rows[:, :4] = np.frombuffer(CDR_LE, np.uint8)
    rows[:, 4:] = stamp_rows(stamps_ns)
    return rows


def shaft_rows(stamps_ns: np.ndarray, angles: np.ndarray, speeds: np.ndarray) -> np.ndarray:
    """:func:`serialize_shaft` of each ``(stamp ns, angle rad, speed rad/s)``, as ``(B, 72)``
    uint8 rows."""
    template, angle_at, speed_at = _shaft_layout()
    rows = np.empty((len(stamps_ns), len(template)), np.uint8)
    rows[:] = np.frombuffer(template, np.uint8)
    rows[:, 4:12] = stamp_rows(stamps_ns)
    rows[:, angle_at : angle_at + 8] = np.asarray(angles, "<f8").reshape(-1, 1).view(np.uint8)
    rows[:, speed_at : speed_at + 8] = np.asarray(speeds, "<f8").reshape(-1, 1).view(np.uint8)
    return rows


def serialize_clock(ns: int) -> bytes:
    """A serialized ``rosgraph_msgs/Clock`` at ``ns`` (CDR: encapsulation, int32 s, uint32 ns)."""
    sec, nsec = ns_to_stamp(ns)
    return CDR_LE + struct.pack("<iI", sec, nsec)


def serialize_shaft(stamp_ns: int, angle: float, speed: float) -> bytes:
    """The simulator's ``shaft`` message: a serialized ``sensor_msgs/JointState``.

    One joint named ``shaft``, ``position`` = angle (rad), ``velocity`` = speed (rad/s), no
    effort, empty frame id.  CDR offsets count from the end of the encapsulation header; the
    float64 sequences start 8-aligned (tested against rclpy's deserializer).
    """
    sec, nsec = ns_to_stamp(stamp_ns)
    return b"".join(_shaft_parts(struct.pack("<iI", sec, nsec), angle, speed))


def _shaft_parts(stamp: bytes, angle: float, speed: float) -> tuple[bytes, ...]:
    # stamp 0..8, frame_id "" (len 1 + NUL) 8..13, pad to 16, names: count 16..20, "shaft" len
    # 20..24, bytes 24..30, pad to 32, position count 32..36, pad to 40, value 40..48, velocity
    # count 48..52, pad to 56, value 56..64, effort count 64..68; no trailing padding (what
    # Fast DDS puts on the wire, and what rosbags' exact-size check accepts)
    return (
        CDR_LE,
        stamp,
        b"\x01\x00\x00\x00\x00\x00\x00\x00",
        struct.pack("<II", 1, 6),
        b"shaft\x00\x00\x00",
        struct.pack("<I4xd", 1, angle),  # count, padding, value
        struct.pack("<I4xd", 1, speed),
        struct.pack("<I", 0),
    )


@functools.lru_cache(maxsize=1)
def _shaft_layout() -> tuple[bytes, int, int]:
    """The shaft message with zero stamp and values, and where the angle and speed go."""
    parts = _shaft_parts(bytes(8), 0.0, 0.0)
    angle_at = sum(map(len, parts[:5])) + 8  # after the position count and its padding
    speed_at = sum(map(len, parts[:6])) + 8
    return b"".join(parts), angle_at, speed_at


def unpack(
    data: bytes | bytearray | memoryview,
    fields: list[tuple[str, int, int]],
    point_step: int,
    width: int,
    height: int = 1,
    is_bigendian: bool = False,
) -> np.ndarray:
    """Decode PointCloud2 point data into a structured array with :data:`FIELD_NAMES`.

    Parameters
    ----------
    fields : list of (name, offset, datatype)
        The message's PointFields.
    Raises
    ------
    BlockFormatError
        Missing fields, a field that is not FLOAT64, or a size mismatch.
    """
    by_name = {name: (offset, dtype) for name, offset, dtype in fields}
    missing = [n for n in FIELD_NAMES if n not in by_name]
    if missing:
        raise BlockFormatError(f"probe block lacks fields {missing}")
    if any(by_name[n][1] != FLOAT64 for n in FIELD_NAMES):
        raise BlockFormatError("probe block fields must be FLOAT64")
    offsets = [by_name[n][0] for n in FIELD_NAMES]
    if not 0 < point_step <= MAX_POINT_STEP:
        raise BlockFormatError(
            f"probe block point_step {point_step} is out of range (1 to {MAX_POINT_STEP})"
        )
    if any(not 0 <= off <= point_step - 8 for off in offsets):
        raise BlockFormatError(
            f"probe block field offsets {offsets} do not fit in point_step {point_step}"
        )
    if len(set(offsets)) != len(offsets):
        raise BlockFormatError(f"probe block fields overlap (offsets {offsets})")
    if width < 0 or height < 0:
        raise BlockFormatError(f"probe block width {width} and height {height} must be >= 0")
    n = width * height
    if n > MAX_BLOCK_SAMPLES:
        raise BlockFormatError(
            f"probe block of {n} samples is larger than the limit {MAX_BLOCK_SAMPLES}"
        )
    buf = memoryview(data).cast("B") if not isinstance(data, (bytes, bytearray)) else data
    if len(buf) < n * point_step:
        raise BlockFormatError(f"probe block holds {len(buf)} bytes, expected {n * point_step}")
    order = ">" if is_bigendian else "<"
    dtype = np.dtype(
        {
            "names": list(FIELD_NAMES),
            "formats": [order + "f8"] * 4,
            "offsets": offsets,
            "itemsize": point_step,
        }
    )
    return np.frombuffer(buf, dtype=dtype, count=n)


def stamp_to_ns(sec: int, nanosec: int) -> int:
    """A ROS time stamp ``(sec, nanosec)`` as integer nanoseconds."""
    return int(sec) * 1_000_000_000 + int(nanosec)


def ns_to_stamp(ns: int) -> tuple[int, int]:
    """Integer nanoseconds as a ROS time stamp ``(sec, nanosec)``, ``nanosec`` in [0, 1e9)."""
    return divmod(int(ns), 1_000_000_000)
