"""Serialize the analyzer's small output messages to CDR bytes directly (no rclpy).

rclpy publishes a serialized message (``bytes``) as it is, without converting a Python message
object to its C struct first; for the analyzer's ~460 messages per second that conversion (and
building the objects) cost more than the rest of publishing.  The bytes are what
``rclpy.serialization.serialize_message`` makes (XCDR1, little endian; tested against it):

* ``std_msgs/Float64`` (:func:`float64`), ``std_msgs/String`` (:func:`string`);
* ``sensor_msgs/PointCloud2`` of float64 fields (:func:`float64_cloud`);
* ``diagnostic_msgs/DiagnosticArray`` (:func:`diagnostic_array`), whose key/value texts follow
  :func:`diagnostic_values`, the one formatting rule of every rotor_sim diagnostic.
"""

from __future__ import annotations

import functools
import math
import struct
from typing import Any, Iterable, Mapping, Sequence

#: Encapsulation header of little-endian plain CDR (every offset below counts from its end).
CDR_LE = b"\x00\x01\x00\x00"

_FLOAT64 = struct.Struct("<4sd")
_U32 = struct.Struct("<I")


def float64(value: float) -> bytes:
    """A serialized ``std_msgs/Float64`` holding ``value``."""
    return _FLOAT64.pack(CDR_LE, value)


def string(text: str) -> bytes:
    """A serialized ``std_msgs/String`` holding ``text``."""
    out = bytearray(CDR_LE)
    _put_string(out, text)
    return bytes(out)


def diagnostic_values(values: Mapping[str, Any]) -> list[tuple[str, str]]:
    """The ``(key, value)`` texts of a diagnostic status: floats with 6 significant digits.

    Unknown (non-finite) floats are left out, never published as 'nan'; anything else is
    ``str(value)``.
    """
    out = []
    for k, v in values.items():
        if isinstance(v, float):
            if not math.isfinite(v):
                continue
            out.append((k, f"{v:.6g}"))
        else:
            out.append((k, str(v)))
    return out


Status = tuple[int, str, str, str, Sequence[tuple[str, str]]]

_PAD = (b"", b"\0\0\0", b"\0\0", b"\0")  # indexed by offset % 4: bytes to the next multiple of 4


@functools.lru_cache(maxsize=4096)
def _cdr_string(text: str) -> bytes:
    """A CDR string without its alignment: uint32 length (NUL included), the UTF-8, NUL."""
    raw = text.encode() + b"\0"
    return struct.pack("<I", len(raw)) + raw


def diagnostic_array(stamp_ns: int, statuses: Iterable[Status], frame_id: str = "") -> bytes:
    """A serialized ``diagnostic_msgs/DiagnosticArray`` (XCDR1, little endian).

    Parameters
    ----------
    stamp_ns : int
        ``header.stamp``, ns.
    statuses : iterable of (level, name, message, hardware_id, [(key, value), ...])
        One ``DiagnosticStatus`` each: ``level`` 0-3 (OK, WARN, ERROR, STALE), and the
        ``(key, value)`` texts (e.g. :func:`diagnostic_values`).
    frame_id : str
        ``header.frame_id``.

    Every primitive is aligned to its size from the end of the 4-byte encapsulation header;
    strings and sequence lengths are uint32 (4-aligned), the level an octet.  A status's bytes
    depend on it and on its offset modulo 4 only: those of a status that repeats (most do, from
    message to message) are made once (cached).
    """
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    statuses = list(statuses)
    frame = _cdr_string(frame_id)
    off = 8 + len(frame)  # bytes since the end of the encapsulation header
    pad = _PAD[off & 3]
    parts = [CDR_LE, struct.pack("<iI", sec, nsec), frame, pad, struct.pack("<I", len(statuses))]
    off += len(pad) + 4
    for level, name, message, hardware_id, values in statuses:
        enc = _status(off & 3, level, name, message, hardware_id, tuple(values))
        parts.append(enc)
        off += len(enc)
    return b"".join(parts)


@functools.lru_cache(maxsize=4096)
def _status(
    at: int, level: int, name: str, message: str, hardware_id: str, values: tuple
) -> bytes:
    """The bytes of one ``DiagnosticStatus`` that starts ``at`` (mod 4) after the header."""
    parts = [bytes((level,))]
    off = at + 1
    for text in (name, message, hardware_id):
        enc = _cdr_string(text)
        pad = _PAD[off & 3]
        parts += (pad, enc)
        off += len(pad) + len(enc)
    pad = _PAD[off & 3]
    parts += (pad, struct.pack("<I", len(values)))
    off += len(pad) + 4
    for key, value in values:
        enc = _cdr_string(key)
        pad = _PAD[off & 3]
        raw = value.encode() + b"\0"
        off += len(pad) + len(enc)
        pad2 = _PAD[off & 3]
        parts += (pad, enc, pad2, struct.pack("<I", len(raw)), raw)
        off += len(pad2) + 4 + len(raw)
    return b"".join(parts)


@functools.lru_cache(maxsize=64)
def _cloud_layout(frame_id: str, names: tuple[str, ...]) -> tuple[bytes, bytes]:
    """The parts of a float64 PointCloud2 around its stamp, width and points (see below)."""
    head = bytearray()
    _put_string(head, frame_id)  # after the 8-byte stamp: the offsets match
    fields = bytearray(head)
    _align4(fields)
    fields += b"\0" * 4  # height, then width: filled in per message
    fields += b"\0" * 4
    fields += _U32.pack(len(names))
    for i, name in enumerate(names):
        _put_string(fields, name)
        _align4(fields)
        fields += _U32.pack(8 * i) + bytes((8,))  # offset, datatype FLOAT64
        _align4(fields)
        fields += _U32.pack(1)  # count
    fields.append(0)  # is_bigendian
    _align4(fields)
    return bytes(head), bytes(fields[len(head) :])


def float64_cloud(
    stamp_ns: int, frame_id: str, names: Sequence[str], data: bytes, width: int
) -> bytes:
    """A serialized unorganised ``sensor_msgs/PointCloud2`` of little-endian float64 fields.

    The message :func:`rotor_sim.nodes.ros_common.float64_cloud` builds, as rclpy serializes it:
    one point of ``len(names)`` float64 fields (``count`` 1) per ``width``, ``data`` their
    bytes, ``is_dense`` true.
    """
    names = tuple(names)
    head, fields = _cloud_layout(frame_id, names)
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    step = 8 * len(names)
    fields = bytearray(fields)
    # height and width, after the padding that follows the frame id
    struct.pack_into("<II", fields, -len(head) % 4, 1, width)
    return b"".join(
        (
            CDR_LE,
            struct.pack("<iI", sec, nsec),
            head,
            fields,
            struct.pack("<III", step, step * width, len(data)),
            data,
            b"\x01",  # is_dense
        )
    )


def _align4(out: bytearray) -> None:
    # offsets count from the end of the 4-byte encapsulation header, so aligning the buffer's
    # length to 4 aligns the offset
    out += b"\0" * (-len(out) % 4)


def _put_string(out: bytearray, text: str) -> None:
    raw = text.encode()
    _align4(out)
    out += _U32.pack(len(raw) + 1)
    out += raw
    out.append(0)
