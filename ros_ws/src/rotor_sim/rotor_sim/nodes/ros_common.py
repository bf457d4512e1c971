"""Conversions and declarations every rotor_sim node shares.

* :class:`ParameterSet`: declare parameters once, with descriptors that carry
  the unit and range, and read them back as plain Python values.
* Conversions between core objects and messages: probe blocks
  (``sensor_msgs/PointCloud2``), times, diagnostics.
* QoS profiles.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, Callable, Iterable

import rclpy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2, PointField

from .. import blocks, msgencode, rig_topics
from ..errors import ParameterError
from .base import StartupError


def qos_to_dict(q) -> dict:
    """An rclpy QoSProfile in rosbag2's v9 ``offered_qos_profiles`` form."""
    from ..bag_writer import qos_dict

    d = qos_dict(
        reliability=q.reliability.name.lower(),
        durability=q.durability.name.lower(),
        history=q.history.name.lower(),
        depth=q.depth,
    )
    for key in ("deadline", "lifespan", "liveliness_lease_duration"):
        ns = getattr(q, key).nanoseconds
        if 0 < ns < 2147483647 * 10**9:
            d[key] = {"sec": ns // 10**9, "nsec": ns % 10**9}
    d["liveliness"] = q.liveliness.name.lower()
    return d


def qos_from_dict(d: dict) -> QoSProfile:
    """The QoSProfile a recorded ``offered_qos_profiles`` entry describes (defaults if missing)."""
    from rclpy.qos import LivelinessPolicy

    def enum(cls, key, default):
        v = d.get(key, default)
        try:
            return cls[str(v).upper()] if not isinstance(v, int) else cls(v)
        except (KeyError, ValueError):
            return cls[default.upper()]

    history = enum(HistoryPolicy, "history", "keep_last")
    depth = int(d.get("depth") or 10)
    return QoSProfile(
        history=history if history != HistoryPolicy.UNKNOWN else HistoryPolicy.KEEP_LAST,
        depth=max(depth, 1),
        reliability=enum(ReliabilityPolicy, "reliability", "reliable"),
        durability=enum(DurabilityPolicy, "durability", "volatile"),
        liveliness=enum(LivelinessPolicy, "liveliness", "automatic"),
    )


#: The QoS of the rig's topics (one table: rotor_sim.rig_topics), as rclpy profiles.
PROBE_QOS = qos_from_dict(rig_topics.PROBE_QOS)
STATE_QOS = qos_from_dict(rig_topics.STATE_QOS)
CLOCK_QOS = qos_from_dict(rig_topics.CLOCK_QOS)


def steady_clock():
    """A monotonic wall clock for housekeeping timers (unaffected by use_sim_time)."""
    from rclpy.clock import Clock, ClockType

    return Clock(clock_type=ClockType.STEADY_TIME)


def message_class(type_name: str):
    """The Python class of ``pkg/msg/Name``."""
    import importlib

    pkg, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def quiet_publisher(node: Node, msg_type, topic: str, qos: QoSProfile):
    """A publisher without QoS-event handlers.

    rclpy gives every publisher a default incompatible-QoS handler, and each
    one is a waitable the executor walks on every wake-up; with dozens of
    feature topics that costs more CPU than the analysis itself.
    """
    from rclpy.event_handler import PublisherEventCallbacks

    return node.create_publisher(
        msg_type, topic, qos, event_callbacks=PublisherEventCallbacks(use_default_callbacks=False)
    )


def raw_publish(pub):
    """A function that publishes serialized messages (``bytes``) on ``pub``.

    rclpy's own publish of bytes, without :meth:`rclpy.publisher.Publisher.publish`'s type
    dispatch (for a node that publishes hundreds of serialized messages a second); the publisher
    must outlive the function.  ``pub.publish`` where this rclpy has no such call.
    """
    handle = getattr(pub, "handle", None)
    return getattr(handle, "publish_raw", None) or pub.publish


@dataclass(frozen=True)
class LazyOutput:
    """An output topic whose messages are made only while someone subscribes.

    For a volatile topic (all the analyzer's outputs) this loses no message anyone gets: a
    message reaches only the subscriptions matched when it is published, and :attr:`listened`
    asks DDS for exactly those, just before.  A subscriber that joins at any moment receives
    every message from then on, as before.

    Attributes
    ----------
    publish : callable
        Publishes serialized bytes (:func:`raw_publish`).
    listened : callable
        The number of subscriptions matched now (rclpy's publisher handle, without its
        ``with handle`` wrapper; the publisher must outlive this object).
    """

    publish: Callable[[bytes], None]
    listened: Callable[[], int]

    @classmethod
    def of(cls, pub) -> "LazyOutput":
        """The lazy output of an rclpy publisher."""
        handle = getattr(pub, "handle", None)
        count = getattr(handle, "get_subscription_count", None) or pub.get_subscription_count
        return cls(raw_publish(pub), count)


# -- parameters ---------------------------------------------------------------
@dataclass(frozen=True)
class ParamDef:
    """A parameter to declare: name, default, text, and whether it may change at run time."""

    name: str
    default: Any
    description: str
    read_only: bool = True
    constraints: str = ""


def defs_from_specs(
    specs: dict, defaults: dict, runtime: Iterable[str] = (), prefix: str = ""
) -> list[ParamDef]:
    """Parameter declarations from a core spec table (unit, meaning and range in the descriptor).

    ``defaults`` gives each value's type too: an int default declares an integer parameter.
    """
    out = []
    for name, spec in specs.items():
        default = defaults[name]
        if not isinstance(default, int) or isinstance(default, bool):
            default = float(default)
        out.append(
            ParamDef(
                f"{prefix}{name}",
                default,
                f"{spec.description}, {spec.unit}",
                read_only=name not in runtime,
                constraints=spec.allowed,
            )
        )
    return out


class ParameterSet:
    """Declares a node's parameters once and reads them back as Python values.

    Floating-point parameters accept integers too (``-p speed:=100``), so they
    are declared with dynamic typing and checked in the node's validation
    callback instead of by the descriptor's type.
    """

    def __init__(self, node: Node) -> None:
        self.node = node
        self.defs: dict[str, ParamDef] = {}

    def declare(self, defs: Iterable[ParamDef]) -> None:
        """Declare ``defs`` on the node and check each value's type now, with a clear message."""
        for d in defs:
            is_float = isinstance(d.default, float)
            desc = ParameterDescriptor(
                name=d.name,
                description=d.description,
                read_only=d.read_only,
                additional_constraints=d.constraints,
                dynamic_typing=is_float,
            )
            try:
                self.node.declare_parameter(d.name, d.default, desc)
            except rclpy.exceptions.ParameterException as exc:
                raise StartupError(f"parameter {d.name}: {exc}") from None
            self.defs[d.name] = d
            # type check now, with a clear message (dynamic typing admits anything)
            self.value(d.name)

    def value(self, name: str) -> Any:
        """The parameter's value; floats come back as float whatever was typed."""
        try:
            p = self.node.get_parameter(name)
        except rclpy.exceptions.ParameterUninitializedException:
            # `-p planes:=[]`: an empty list has no element type, so rclpy leaves the parameter
            # unset
            raise ParameterError(
                name,
                "has no value: an empty list [] is not allowed here (give at least one "
                f"element, e.g. {self.defs[name].default!r})",
            ) from None
        return coerce(self.defs[name], p)


def coerce(d: ParamDef, p: Parameter) -> Any:
    """Convert a parameter to the type of its default, or raise ParameterError."""
    v = p.value
    if isinstance(d.default, float):
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ParameterError(d.name, f"expected a number, got {v!r}")
        return float(v)
    if isinstance(d.default, bool):
        if not isinstance(v, bool):
            raise ParameterError(d.name, f"expected true or false, got {v!r}")
        return v
    if isinstance(d.default, int):
        if isinstance(v, bool) or not isinstance(v, int):
            raise ParameterError(d.name, f"expected an integer, got {v!r}")
        return v
    if isinstance(d.default, str):
        if not isinstance(v, str):
            raise ParameterError(d.name, f"expected a string, got {v!r}")
        return v
    return v


def refuse(reason: str) -> SetParametersResult:
    """A failed SetParametersResult whose ``reason`` is what ``ros2 param set`` prints."""
    return SetParametersResult(successful=False, reason=reason)


def accept() -> SetParametersResult:
    """A successful SetParametersResult."""
    return SetParametersResult(successful=True)


# -- time and messages ----------------------------------------------------------
def time_msg(ns: int) -> Time:
    """A ``builtin_interfaces/Time`` of ``ns`` nanoseconds."""
    sec, nsec = blocks.ns_to_stamp(ns)
    return Time(sec=sec, nanosec=nsec)


def time_ns(stamp: Time) -> int:
    """Integer nanoseconds of a ``builtin_interfaces/Time``."""
    return blocks.stamp_to_ns(stamp.sec, stamp.nanosec)


@functools.lru_cache(maxsize=64)
def _float64_fields(names: tuple[str, ...]) -> tuple[PointField, ...]:
    # built once per layout: constructing PointFields costs more than the rest of a block message
    return tuple(
        PointField(name=n, offset=i * 8, datatype=PointField.FLOAT64, count=1)
        for i, n in enumerate(names)
    )


def float64_cloud(
    stamp_ns: int, frame_id: str, names: tuple[str, ...], data: bytes, width: int
) -> PointCloud2:
    """An unorganised PointCloud2 whose points are ``len(names)`` little-endian float64 fields."""
    msg = PointCloud2()
    sec, nsec = blocks.ns_to_stamp(stamp_ns)
    msg.header.stamp.sec = sec
    msg.header.stamp.nanosec = nsec
    msg.header.frame_id = frame_id
    msg.height = 1
    msg.width = width
    msg.fields = list(_float64_fields(tuple(names)))
    msg.is_bigendian = False
    msg.point_step = 8 * len(names)
    msg.row_step = msg.point_step * width
    msg.data = data
    msg.is_dense = True
    return msg


def block_msg(block: blocks.ProbeBlock, frame_id: str) -> PointCloud2:
    """A probe block as ``sensor_msgs/PointCloud2`` (layout in :mod:`rotor_sim.blocks`)."""
    return float64_cloud(
        block.stamp_ns,
        frame_id,
        blocks.FIELD_NAMES,
        blocks.pack(block.t, block.x, block.y, block.phase),
        len(block),
    )


def block_from_msg(msg: PointCloud2) -> blocks.ProbeBlock:
    """Decode a probe-block message (raises :class:`blocks.BlockFormatError`)."""
    pts = blocks.unpack(
        msg.data,
        [(f.name, f.offset, f.datatype) for f in msg.fields],
        msg.point_step,
        msg.width,
        msg.height,
        msg.is_bigendian,
    )
    return blocks.ProbeBlock(
        time_ns(msg.header.stamp),
        pts["t"].copy(),
        pts["x"].copy(),
        pts["y"].copy(),
        pts["phase"].copy(),
        msg.header.frame_id,
    )


def diagnostic(
    name: str, hardware_id: str, level: int, message: str, values: dict[str, Any]
) -> DiagnosticStatus:
    """A DiagnosticStatus; floats with 6 significant digits.

    Unknown (non-finite) values are left out, never published as 'nan'
    (:func:`rotor_sim.msgencode.diagnostic_values`).
    """
    kv = [KeyValue(key=k, value=text) for k, text in msgencode.diagnostic_values(values)]
    return DiagnosticStatus(
        level=level if isinstance(level, bytes) else bytes([level]),
        name=name,
        message=message,
        hardware_id=hardware_id,
        values=kv,
    )
