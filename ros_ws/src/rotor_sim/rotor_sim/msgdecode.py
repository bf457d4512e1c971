"""Decode recorded messages with the bag's own schema (mcap-ros2-support), no rclpy.

Each bag carries the ``ros2msg`` definition of every type it holds; decoding
with that text (not with a copy of our own) reads bags written by anyone,
including other versions of rotor_sim and rosbag2 itself.

Probe blocks (``sensor_msgs/PointCloud2``, the analyzer's input at 40 per second) have a
direct parser as well, a tenth of the generic decoder's cost; it takes only what it can read
exactly as the generic decoder does (little-endian CDR, every length within the message) and
hands anything else to the generic decoder, so malformed messages fail as they always did.
"""

from __future__ import annotations

import struct
from typing import Any, Callable

import numpy as np
from mcap.records import Schema
from numba import njit
from mcap_ros2.decoder import DecoderFactory

from . import msgdefs
from .blocks import (
    FIELD_NAMES,
    FLOAT64,
    MAX_BLOCK_SAMPLES,
    POINT_STEP,
    BlockFormatError,
    ProbeBlock,
    stamp_to_ns,
    unpack,
)
from .errors import RotorSimError
from .msgencode import CDR_LE

POINT_CLOUD2 = "sensor_msgs/msg/PointCloud2"
#: The PointFields of a block as the simulator writes them: (name, offset, datatype).
_CANONICAL_FIELDS = [(n, 8 * i, FLOAT64) for i, n in enumerate(FIELD_NAMES)]
_U32 = struct.Struct("<I").unpack_from
_STAMP = struct.Struct("<iI").unpack_from
_PAIR = struct.Struct("<II").unpack_from


class MessageDecodeError(RotorSimError):
    """A serialized message does not decode with its schema."""


class MessageDecoder:
    """Caches one decoder per (type, schema text)."""

    def __init__(self) -> None:
        self._factory = DecoderFactory()
        self._decoders: dict[tuple[str, str], Callable[[bytes], Any]] = {}
        # the block headers read directly, newest last: (their bytes after the stamp, what they
        # say); one per stream (frame id, size) the decoder sees, a few at most
        self._headers: list[tuple[bytes, tuple]] = []

    def decode(self, type_name: str, data: bytes, schema: str = "") -> Any:
        """The message as an object with the type's fields (attribute access)."""
        key = (type_name, schema)
        fn = self._decoders.get(key)
        if fn is None:
            text = schema or msgdefs.definition(type_name)
            # the factory caches by schema id: one id per (type, text)
            schema_rec = Schema(
                id=len(self._decoders) + 1, name=type_name, encoding="ros2msg", data=text.encode()
            )
            fn = self._factory.decoder_for("cdr", schema_rec)
            if fn is None:
                raise MessageDecodeError(f"no decoder for {type_name}")
            self._decoders[key] = fn
        try:
            return fn(data)
        except Exception as exc:  # noqa: BLE001 - truncated or garbage CDR raises anything
            raise MessageDecodeError(
                f"{type_name} does not decode ({type(exc).__name__}: {exc})"
            ) from None

    def probe_block(self, data: bytes, schema: str = "", copy: bool = True) -> ProbeBlock:
        """A serialized ``sensor_msgs/PointCloud2`` block as arrays (raises BlockFormatError).

        ``copy=False``: the arrays of a block in the simulator's layout are read-only views of
        ``data`` (which they keep alive), not copies.
        """
        if not schema or schema == msgdefs.definition(POINT_CLOUD2):
            cloud = self._cached_header(data)
            if cloud is None:
                cloud = _read_point_cloud(data)
            if cloud is not None:
                return _block(*cloud, copy=copy)
        return self.decode_probe_block(data, schema)

    def _cached_header(self, data: bytes) -> tuple | None:
        """:func:`_read_point_cloud` of a block whose header repeats an earlier one's.

        A stream's blocks differ in their stamp and points only: when the bytes from the frame id
        to the points are those of a header read before (and the message is as long as it must
        be), they say what they said then.  Otherwise the header is read and remembered (the
        last :data:`_HEADERS` of them: one per stream).
        """
        if data[:4] == CDR_LE:
            for key, info in self._headers:
                off, size = info[-2:]
                if len(data) > off + size and data[12:off] == key:
                    return _cloud(data, info[:-2], memoryview(data)[off : off + size])
        cloud, off = _read_point_cloud_at(data)
        if cloud is not None and data[:4] == CDR_LE:
            _, frame_id, fields, is_bigendian, point_step, width, height, view = cloud
            info = (frame_id, fields, is_bigendian, point_step, width, height, off, len(view))
            self._headers = self._headers[1 - _HEADERS :] + [(bytes(data[12:off]), info)]
        return cloud

    def decode_probe_block(self, data: bytes, schema: str = "") -> ProbeBlock:
        """:meth:`probe_block` by the generic decoder and ``schema`` (raises BlockFormatError)."""
        try:
            m = self.decode(POINT_CLOUD2, data, schema)
        except MessageDecodeError as exc:
            raise BlockFormatError(str(exc)) from None
        return _block(
            stamp_to_ns(m.header.stamp.sec, m.header.stamp.nanosec),
            m.header.frame_id,
            [(f.name, f.offset, f.datatype) for f in m.fields],
            m.is_bigendian,
            m.point_step,
            m.width,
            m.height,
            m.data,
        )

    def diagnostics(self, data: bytes, schema: str = "") -> list[dict]:
        """A serialized ``diagnostic_msgs/DiagnosticArray`` as a list of dicts.

        Each status is ``{level, name, message, hardware_id, values}``.
        """
        return self.diagnostic_array(data, schema)[1]

    def diagnostic_array(self, data: bytes, schema: str = "") -> tuple[int, list[dict]]:
        """``(header.stamp in ns, statuses)`` of a serialized ``DiagnosticArray``.

        Read directly (:func:`read_diagnostic_array`: the type's layout is fixed whatever the
        schema text) or, what that declines, by :meth:`decode_diagnostic_array`.
        """
        direct = read_diagnostic_array(data)
        return direct if direct is not None else self.decode_diagnostic_array(data, schema)

    def status_message(self, data: bytes, schema: str, name: str) -> tuple[int, str | None]:
        """``(header.stamp in ns, message of the first status called name)`` of a serialized
        ``DiagnosticArray`` (None: no such status), without decoding the rest.

        Read directly (:func:`read_status_message`) or, what that declines, from
        :meth:`decode_diagnostic_array`.
        """
        direct = read_status_message(data, name)
        if direct is not None:
            return direct
        stamp, statuses = self.decode_diagnostic_array(data, schema)
        return stamp, next((s["message"] for s in statuses if s["name"] == name), None)

    def decode_diagnostic_array(self, data: bytes, schema: str = "") -> tuple[int, list[dict]]:
        """:meth:`diagnostic_array` by the generic decoder and ``schema`` (raises its errors)."""
        m = self.decode("diagnostic_msgs/msg/DiagnosticArray", data, schema)
        stamp = stamp_to_ns(m.header.stamp.sec, m.header.stamp.nanosec)
        return stamp, [
            {
                "level": s.level
                if isinstance(s.level, int)
                else int.from_bytes(bytes(s.level), "little"),
                "name": s.name,
                "message": s.message,
                "hardware_id": s.hardware_id,
                "values": {kv.key: kv.value for kv in s.values},
            }
            for s in m.status
        ]


def _block(stamp_ns, frame_id, fields, is_bigendian, point_step, width, height, data, copy=True):
    """The :class:`ProbeBlock` of a decoded PointCloud2 (raises BlockFormatError).

    ``copy=False``: a block in the simulator's layout keeps read-only views of ``data``.
    """
    n = width * height
    if (
        fields == _CANONICAL_FIELDS
        and point_step == POINT_STEP
        and not is_bigendian
        and 0 <= n <= MAX_BLOCK_SAMPLES
        and len(data) >= n * POINT_STEP
    ):
        # the simulator's layout, which unpack() accepts as it is: the rows are the points
        rows = np.frombuffer(data, dtype="<f8", count=4 * n).reshape(n, 4)
        if copy:
            rows = rows.copy()
        if _all_finite(rows):  # from_points promises finite rows
            return ProbeBlock.from_points(stamp_ns, rows, frame_id)
        return ProbeBlock(stamp_ns, *(rows[:, i].copy() for i in range(4)), frame_id)
    pts = unpack(data, fields, point_step, width, height, is_bigendian)
    return ProbeBlock(
        stamp_ns,
        pts["t"].copy(),
        pts["x"].copy(),
        pts["y"].copy(),
        pts["phase"].copy(),
        frame_id,
    )


@njit(cache=True)
def _all_finite(rows):
    """``np.isfinite(rows).all()`` in one pass."""
    for v in rows.flat:
        if not np.isfinite(v):
            return False
    return True


def _read_point_cloud(data: bytes) -> tuple | None:
    """The fields of a serialized PointCloud2, read as mcap_ros2's CDR reader reads them.

    Returns ``(stamp_ns, frame_id, fields, is_bigendian, point_step, width, height, data)``, or
    None for anything but little-endian plain CDR whose every string and sequence lies within
    the message (the generic decoder then decides, with its own error).
    """
    return _read_point_cloud_at(data)[0]


def _read_point_cloud_at(data: bytes) -> tuple[tuple | None, int]:
    """:func:`_read_point_cloud` and the offset of the points in ``data`` (0 with None)."""
    end = len(data)
    if end < 12 or data[0] != 0 or data[1] != 1:
        return None, 0
    view = memoryview(data)
    try:
        frame_id, off = _read_string(view, 12, end)
        off += -off % 4
        height, width = _PAIR(data, off)
        count = _U32(data, off + 8)[0]
        off += 12
        if count > end:  # each field takes more than a byte: a garbage length
            return None, 0
        fields = []
        for _ in range(count):
            name, off = _read_string(view, off, end)
            off += -off % 4
            offset = _U32(data, off)[0]
            datatype = data[off + 4]
            off += 5
            off += -off % 4 + 4  # PointField.count, unused
            fields.append((name, offset, datatype))
        is_bigendian = data[off] != 0
        off += 1
        off += -off % 4
        point_step = _U32(data, off)[0]
        size = _U32(data, off + 8)[0]  # after row_step
        off += 12
        if off + size >= end:  # the points, then is_dense
            return None, 0
    except (struct.error, IndexError, UnicodeDecodeError):
        return None, 0
    header = (frame_id, fields, is_bigendian, point_step, width, height)
    return _cloud(data, header, view[off : off + size]), off


def block_samples(data: bytes) -> int:
    """``width * height`` of a serialized little-endian PointCloud2, read from its header alone.

    0 when the header is not that (the decoder then decides what the message is).
    """
    try:
        if data[0] != 0 or data[1] != 1:
            return 0
        n = _U32(data, 12)[0]  # frame_id's length; height and width follow, 4-aligned
        off = 16 + n
        height, width = _PAIR(data, off + (-off % 4))
    except (struct.error, IndexError):
        return 0
    return height * width


#: Block headers a :class:`MessageDecoder` remembers (one per stream it decodes).
_HEADERS = 8


def _cloud(data: bytes, header: tuple, points: memoryview) -> tuple:
    """:func:`_read_point_cloud`'s tuple: the stamp of ``data``, then ``header`` (frame id ...
    height) and the ``points``."""
    sec, nanosec = _STAMP(data, 4)
    return (stamp_to_ns(sec, nanosec), *header, points)


def _read_string(view: memoryview, off: int, end: int) -> tuple[str, int]:
    # a CDR string: uint32 length counting the terminating NUL, then the bytes
    off += -off % 4
    n = _U32(view, off)[0]
    off += 4
    if off + n > end:
        raise IndexError("string beyond the message")
    return (str(view[off : off + n - 1], "utf-8") if n > 1 else ""), off + n


def read_status_message(data: bytes, name: str) -> tuple[int, str | None] | None:
    """:meth:`MessageDecoder.status_message` read directly; None where
    :func:`read_diagnostic_array` would decline.

    The statuses before the one called ``name`` are stepped over, and nothing after its
    message is read: a truth message's regime (its first status) costs a few string reads,
    not the 76 of its values, which reading a corpus item's labels back would spend on every
    block.
    """
    if len(data) < 12 or data[:4] != CDR_LE:
        return None
    end = len(data)
    try:
        sec, nsec = _STAMP(data, 4)
        wanted = name.encode()
        off = _string_at(data, 12, end)[1]  # frame_id
        off += -(off - 4) & 3
        count = _U32(data, off)[0]
        off += 4
        if count > end:
            return None
        for _ in range(count):
            text, off = _string_at(data, off + 1, end)  # the name, after the level
            if data[text : off - 1] == wanted:
                text, after = _string_at(data, off, end)
                return sec * 1_000_000_000 + nsec, data[text : after - 1].decode()
            off = _string_at(data, off, end)[1]  # message
            off = _string_at(data, off, end)[1]  # hardware_id
            off += -(off - 4) & 3
            nv = _U32(data, off)[0]
            off += 4
            if nv > end:
                return None
            for _ in range(2 * nv):  # key, value
                off = _string_at(data, off, end)[1]
    except (ValueError, IndexError, struct.error, UnicodeDecodeError):
        return None
    return sec * 1_000_000_000 + nsec, None


def _string_at(data: bytes, off: int, end: int) -> tuple[int, int]:
    """``(start, after)`` of the CDR string at ``off`` of ``data`` (alignment counted from 4):
    its text is ``data[start : after - 1]``; ValueError unless it ends in its NUL before
    ``end``."""
    off += -(off - 4) & 3
    n = _U32(data, off)[0]
    stop = off + 3 + n
    if n == 0 or stop >= end or data[stop] != 0:
        raise ValueError("bad string")
    return off + 4, stop + 1


def read_diagnostic_array(data: bytes) -> tuple[int, list[dict]] | None:
    """``(header.stamp in ns, statuses)`` of a serialized ``DiagnosticArray``, or None.

    The direct reader behind :meth:`MessageDecoder.diagnostic_array` (equal to the generic
    decoder, tested): a tenth of its cost, which reading a corpus item's labels back spends on
    every truth message.  None for anything it does not read exactly as the generic decoder
    would (not little-endian CDR, a length past the end, text that is not UTF-8): the generic
    decoder then reports what is wrong.
    """
    if len(data) < 12 or data[:4] != CDR_LE:
        return None
    end = len(data)
    try:
        sec, nsec = _STAMP(data, 4)
        off = 12  # buffer offset; CDR alignment counts from 4

        def string(off: int) -> tuple[str, int]:
            start, after = _string_at(data, off, end)
            return data[start : after - 1].decode(), after

        _, off = string(off)  # frame_id
        off += -(off - 4) & 3
        count = _U32(data, off)[0]
        off += 4
        if count > end:
            return None
        statuses = []
        for _ in range(count):
            level = data[off]
            name, off = string(off + 1)
            message, off = string(off)
            hardware_id, off = string(off)
            off += -(off - 4) & 3
            nv = _U32(data, off)[0]
            off += 4
            if nv > end:
                return None
            values = {}
            for _ in range(nv):
                key, off = string(off)
                values[key], off = string(off)
            statuses.append(
                {
                    "level": level,
                    "name": name,
                    "message": message,
                    "hardware_id": hardware_id,
                    "values": values,
                }
            )
    except (ValueError, IndexError, struct.error, UnicodeDecodeError):
        return None
    return sec * 1_000_000_000 + nsec, statuses
