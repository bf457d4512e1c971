"""Label intervals from a bag's ground truth: ``python -m rotor_sim labels BAG`` (no ROS).

Two sources, both recorded by default:

* ``scenario``: the events of ``truth/events`` (:mod:`rotor_sim.truth_cdr`), one interval
  per event from its ``start`` edge to its ``end`` edge; an event still holding when the
  recording ends closes at the last truth stamp.  Label = the event's fault kind, name = the
  event's name.
* ``model``: the regime of ``truth`` (one message per block), one interval per run of equal
  regimes.  A block's truth is stamped at its last sample, so a run starts at the stamp of the
  block before it (the first block: one block spacing before its own stamp) and ends at the
  stamp of its last block: boundaries are exact to one block.

Times are the bag's stream times (s, the probe blocks' ``header.stamp`` clock).
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

from .bag_reader import BagReader, topics_of
from .errors import RotorSimError
from .msgdecode import MessageDecoder
from .truth_cdr import REGIME_STATUS

TRUTH_TYPE = "diagnostic_msgs/msg/DiagnosticArray"
COLUMNS = ("start_s", "end_s", "label", "source", "name")


class LabelError(RotorSimError):
    """A bag without ground truth, or truth that does not decode."""


@dataclass(frozen=True)
class Interval:
    """One labelled interval (s)."""

    start: float
    end: float
    label: str
    source: str
    name: str


def read_labels(path: str | Path) -> list[Interval]:
    """Every label interval of a bag, sorted by start time (then source, label).

    Raises
    ------
    LabelError
        If the bag has no ``truth`` topic.
    """
    topics = topics_of(path)
    truth = sorted(n for n, t in topics.items() if n.endswith("/truth") and t.type == TRUTH_TYPE)
    events = sorted(
        n for n, t in topics.items() if n.endswith("/truth/events") and t.type == TRUTH_TYPE
    )
    if not truth:
        raise LabelError(
            f"{path}: no ground truth (no */truth topic of type {TRUTH_TYPE}); record the "
            "simulator's truth and truth/events topics (the recorder's defaults)"
        )
    dec = MessageDecoder()
    regimes: list[tuple[float, str]] = []
    opened: dict[str, tuple[float, str]] = {}
    out: list[Interval] = []
    last = 0.0
    # the bag is read for its truth alone, through the files' indexes (an intact bag's probe
    # blocks are not parsed; a damaged file is streamed)
    for m in BagReader(path).indexed_messages(truth + events):
        if m.topic in truth:
            stamp_ns, regime = dec.status_message(m.data, m.schema, REGIME_STATUS)
            stamp = stamp_ns * 1e-9
            if regime is not None:
                regimes.append((stamp, regime))
            last = max(last, stamp)
            continue
        stamp_ns, statuses = dec.diagnostic_array(m.data, m.schema)
        stamp = stamp_ns * 1e-9
        for s in statuses:
            name = s["name"]
            vals = s["values"]
            t = float(vals.get("time_s", stamp))
            if s["message"] == "start":
                opened[name] = (t, vals.get("label", ""))
            elif s["message"] == "end" and name in opened:
                start, label = opened.pop(name)
                out.append(Interval(start, t, label, "scenario", name.split("/", 1)[-1]))
    for name, (start, label) in opened.items():
        out.append(Interval(start, max(last, start), label, "scenario", name.split("/", 1)[-1]))
    out += _regime_intervals(regimes)
    return sorted(out, key=lambda i: (i.start, i.source, i.label))


def _regime_intervals(regimes: list[tuple[float, str]]) -> list[Interval]:
    regimes.sort()
    out: list[Interval] = []
    if not regimes:
        return out
    spacing = regimes[1][0] - regimes[0][0] if len(regimes) > 1 else 0.0
    run_start = max(0.0, regimes[0][0] - spacing)
    for i, (stamp, regime) in enumerate(regimes):
        nxt = regimes[i + 1][1] if i + 1 < len(regimes) else None
        if nxt != regime:
            out.append(Interval(run_start, stamp, regime, "model", regime))
            run_start = stamp
    return out


def to_csv(intervals: list[Interval]) -> str:
    """The intervals as CSV text with a header (:data:`COLUMNS`); times with every digit."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for i in intervals:
        w.writerow((repr(i.start), repr(i.end), i.label, i.source, i.name))
    return buf.getvalue()
