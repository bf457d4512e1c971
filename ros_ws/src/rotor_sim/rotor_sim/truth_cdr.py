"""Ground truth as standard messages: ``diagnostic_msgs/DiagnosticArray`` in CDR (no rclpy).

Two topics carry a scenario's truth beside the probe streams (both recorded by default):

``truth`` (one message per block, stamped at the block's last sample)
    status ``truth: regime``: level OK (startup, normal), WARN (oil_whirl, subsynchronous,
    transient, resonance) or ERROR (oil_whip, rub); ``message`` = the regime; values
    (numbers as ``%+.9e``, 10 significant digits): ``regime``, ``scenario``, ``active``
    (comma-separated event names), ``speed_hz``, ``journal_eccentricity_ratio``,
    ``journal_attitude_deg``, ``contact_force_n``, ``contact`` (true/false) and per plane
    (``disc_``, ``journal_``) the fields of :data:`rotor_sim.truth.PLANE_FIELDS` with their
    unit as suffix (``_m``, ``_deg``, ``_hz``).  Then one status ``truth: event <name>`` per
    active event: ``message`` = its label; values ``label``, ``kind``, ``size``, ``start_s``
    and ``end_s`` (when known).
``truth/events`` (published when an event starts or ends)
    one status per edge, name ``<scenario>/<event>``, ``message`` = ``start`` or ``end``;
    values ``label``, ``kind``, ``size``, ``time_s`` (stream time of the edge), ``start_s``,
    ``end_s``.

Standard types only (custom ``.msg`` packages do not build from the ROS wheels), readable in
``ros2 topic echo``, Foxglove's diagnostics panel and PlotJuggler's DiagnosticArray parser.
The serializer writes what ``rclpy.serialization.serialize_message`` writes (tested).
"""

from __future__ import annotations

import struct
from typing import Sequence

import numpy as np
from numba import njit

from . import numtext
from .blocks import ns_to_stamp, stamp_rows
from .msgencode import CDR_LE, Status, diagnostic_array
from .scenario import Event
from .truth import PLANE_FIELDS, PLANES, Truth

#: Diagnostic levels of the regimes.
REGIME_LEVEL = {
    "startup": 0,
    "normal": 0,
    "transient": 1,
    "oil_whirl": 1,
    "subsynchronous": 1,
    "resonance": 1,
    "oil_whip": 2,
    "rub": 2,
}
_UNIT_SUFFIX = {"phase": "_deg", "whirl_frequency": "_hz"}
#: Value keys of the per-plane truth fields, in PLANE_FIELDS order.
PLANE_KEYS = {
    plane: [
        f"{plane}_{name}"
        + next((sfx for k, sfx in _UNIT_SUFFIX.items() if name.startswith(k)), "_m")
        for name in PLANE_FIELDS
    ]
    for plane in PLANES
}


def _num(v: float) -> str:
    return repr(float(v))


def _event_values(e: Event, end: float | None, offset: float) -> list[tuple[str, str]]:
    vals = [("label", e.label), ("kind", e.kind), ("size", _num(e.size))]
    vals.append(("start_s", _num(offset + e.start)))
    if end is not None:
        vals.append(("end_s", _num(offset + end)))
    return vals


#: The per-block numbers are written as ``%+.9e``: 10 significant digits (relative 5e-11, far
#: below anything an estimate is judged by; the probe topics carry the exact samples) in a fixed
#: 16 characters, so the message's layout depends only on its strings and is built once per
#: (regime, scenario, active events); each block then fills in its numbers, by compiled code
#: that writes what ``%`` would (:mod:`rotor_sim.numtext`).
NUMBER_FORMAT = numtext.FORMAT
_NUMBER_WIDTH = numtext.WIDTH
_SLOT = "\x01" * _NUMBER_WIDTH  # placeholder while a template is laid out
_TEMPLATES: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
#: The encapsulation header and header.stamp (int32 s, uint32 ns) in front of a template.
_STAMPED = struct.Struct("<4siI")
_MAX_TEMPLATES = 256
#: The name of a truth message's first status, whose message is the regime.
REGIME_STATUS = "truth: regime"


@njit(cache=True)
def _printable(v):
    """True if every value of ``v`` prints in NUMBER_FORMAT's fixed width (2-digit exponents)."""
    for x in v:
        a = abs(x)
        if not (a < 1e99 and (a >= 1e-99 or x == 0.0)):  # NaN fails too
            return False
    return True


def _fixed_width(v: np.ndarray) -> np.ndarray:
    """``v`` within the range NUMBER_FORMAT prints in its fixed width (2-digit exponents)."""
    if not _printable(v):
        a = np.abs(v)
        v = np.clip(np.where(a >= 1e-99, v, 0.0), -9.99e98, 9.99e98)  # NaN -> 0 too
    return v


def truth_message(
    stamp_ns: int,
    truth: Truth,
    scenario: str,
    active: Sequence[Event],
    ends: dict[str, float | None],
    offset: float,
    hardware_id: str,
) -> bytes:
    """The ``truth`` message of one block.

    ``ends`` maps event names to their end times (model s, None when open); ``offset`` turns
    model times into stream times (s).
    """
    laid_out, slots = _template_of(truth, scenario, active, ends, offset, hardware_id)
    buf = laid_out.copy()
    numtext.format_into(buf, slots, _fixed_width(_numbers(truth)))
    sec, nsec = ns_to_stamp(stamp_ns)
    return _STAMPED.pack(CDR_LE, sec, nsec) + buf.tobytes()


def truth_rows(
    stamps_ns: np.ndarray,
    truths: Sequence[Truth],
    scenario: str,
    active: Sequence[Event],
    ends: dict[str, float | None],
    offset: float,
    hardware_id: str,
) -> np.ndarray | None:
    """:func:`truth_message` of consecutive blocks with the same events, as ``(B, length)``
    uint8 rows (the same bytes); None when their messages differ in layout (the regime or the
    contact state changes among them), so that the caller makes them one by one."""
    first = truths[0]
    contact = first.contact_force > 0
    if any(t.regime != first.regime or (t.contact_force > 0) != contact for t in truths):
        return None
    laid_out, slots = _template_of(first, scenario, active, ends, offset, hardware_id)
    b = len(truths)
    rows = np.empty((b, _STAMPED.size + laid_out.size), np.uint8)
    rows[:, :4] = np.frombuffer(CDR_LE, np.uint8)
    rows[:, 4 : _STAMPED.size] = stamp_rows(stamps_ns)
    rows[:, _STAMPED.size :] = laid_out
    numbers = np.empty((b, 4 + first.values.size))  # each row _numbers(t), made at once
    numbers[:, :4] = [(t.speed, t.eccentricity, t.attitude, t.contact_force) for t in truths]
    numbers[:, 4:] = np.array([t.values for t in truths]).reshape(b, -1)
    at = np.arange(b)[:, None] * rows.shape[1] + _STAMPED.size + slots[None, :]
    numtext.format_into(rows.reshape(-1), at.ravel(), _fixed_width(numbers.reshape(-1)))
    return rows


def _numbers(truth: Truth) -> np.ndarray:
    """The numbers of a block's truth message, in the order of its template's slots."""
    numbers = np.empty(4 + truth.values.size)
    numbers[:4] = (truth.speed, truth.eccentricity, truth.attitude, truth.contact_force)
    numbers[4:] = truth.values.ravel()
    return numbers


def _template_of(truth, scenario, active, ends, offset, hardware_id):
    """The (cached) template of ``truth``'s message: laid-out bytes and number slots."""
    key = (
        truth.regime,
        scenario,
        # everything _event_values writes: runs of one process may reuse event names
        tuple((e.name, e.label, e.kind, e.size, e.start, ends.get(e.name, e.end)) for e in active)
        if active
        else (),
        offset,
        hardware_id,
        truth.contact_force > 0,
    )
    template = _TEMPLATES.get(key)
    if template is None:
        if len(_TEMPLATES) >= _MAX_TEMPLATES:
            _TEMPLATES.clear()
        template = _TEMPLATES[key] = _truth_template(
            truth.regime, scenario, active, ends, offset, hardware_id, truth.contact_force > 0
        )
    return template


def _truth_template(
    regime, scenario, active, ends, offset, hardware_id, contact
) -> tuple[np.ndarray, np.ndarray]:
    """The message after its stamp (uint8) and where each number of a block goes in it."""
    values = [
        ("regime", regime),
        ("scenario", scenario),
        ("active", ",".join(e.name for e in active)),
        ("speed_hz", _SLOT),
        ("journal_eccentricity_ratio", _SLOT),
        ("journal_attitude_deg", _SLOT),
        ("contact_force_n", _SLOT),
        ("contact", "true" if contact else "false"),
    ]
    for plane in PLANES:
        values += [(k, _SLOT) for k in PLANE_KEYS[plane]]
    statuses: list[Status] = [(REGIME_LEVEL[regime], REGIME_STATUS, regime, hardware_id, values)]
    for e in active:
        statuses.append(
            (
                0,
                f"truth: event {e.name}",
                e.label,
                hardware_id,
                _event_values(e, ends.get(e.name, e.end), offset),
            )
        )
    laid_out = diagnostic_array(0, statuses)[12:]  # after encapsulation header and stamp
    slots, at = [], -1
    while (at := laid_out.find(_SLOT.encode(), at + 1)) >= 0:
        slots.append(at)
        at += _NUMBER_WIDTH - 1
    return np.frombuffer(laid_out, np.uint8).copy(), np.array(slots, np.int64)


def events_message(
    stamp_ns: int,
    edges: Sequence,
    scenario: str,
    ends: dict[str, float | None],
    offset: float,
    hardware_id: str,
) -> bytes:
    """The ``truth/events`` message of the edges (:class:`rotor_sim.schedule.Edge`) of a block."""
    statuses: list[Status] = []
    for edge in edges:
        e = edge.event
        vals = _event_values(e, ends.get(e.name, e.end), offset)
        vals.insert(3, ("time_s", _num(offset + edge.time)))
        statuses.append((0, f"{scenario}/{e.name}", edge.edge, hardware_id, vals))
    return diagnostic_array(stamp_ns, statuses)
