"""Offline analysis of recorded signals: ``python -m rotor_sim analyze FILE``.

Reads an ``.npz`` written by ``python -m rotor_sim simulate`` (arrays ``t,
xc, yc, xj, yj``, ``theta`` and the metadata), any ``.npz`` with arrays ``t,
x, y, phase`` and a ``speed`` value (Hz), or a bag (see :mod:`rotor_sim.bag`),
runs :class:`~rotor_sim.analysis.PlaneAnalyzer` over it and returns a
JSON-able report.  NaN never reaches the report: unknown values are null.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from .analysis import AnalysisConfig, PlaneAnalyzer, StreamEvent, WindowReport, blocks_from_arrays
from .blocks import ProbeBlock
from .errors import RotorSimError

log = logging.getLogger(__name__)


class InputError(RotorSimError):
    """An input file is missing, unreadable or lacks the needed arrays."""


@dataclass
class PlaneSignal:
    """Continuous samples of one probe plane (s, m, m, rad) or its blocks."""

    name: str
    blocks: Iterable[ProbeBlock]
    x_angle: float
    y_angle: float


@dataclass
class SignalSet:
    planes: list[PlaneSignal]
    speed: float | None
    natural_frequency: float | None
    clearance: float | None
    source: str


def _npz(path: Path) -> SignalSet:
    try:
        z = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: not a readable .npz file ({exc})") from None
    with z:
        files = set(z.files)
        meta = json.loads(str(z["metadata"])) if "metadata" in files else {}
        params = meta.get("params", {}) if isinstance(meta, dict) else {}
        speed = float(z["speed"]) if "speed" in files else params.get("speed")
        fn = None
        if params.get("mass") and params.get("stiffness"):
            fn = math.sqrt(params["stiffness"] / params["mass"]) / (2 * math.pi)
        clearance = params.get("clearance")
        if {"t", "xc", "yc", "xj", "yj"} <= files:
            t = z["t"]
            if "theta" in files:
                phase = np.mod(z["theta"], 2 * math.pi)
            elif speed:
                phase = np.mod(2 * math.pi * speed * t, 2 * math.pi)
            else:
                raise InputError(f"{path}: no 'theta' array and no speed to derive the keyphasor phase from")
            planes = [
                # model axes: x horizontal (probe "at 90 deg"), y vertical (at 0 deg)
                PlaneSignal("disc", list(blocks_from_arrays(t, z["xc"], z["yc"], phase)), 90.0, 0.0),
                PlaneSignal("journal", list(blocks_from_arrays(t, z["xj"], z["yj"], phase)), 90.0, 0.0),
            ]
        elif {"t", "x", "y", "phase"} <= files:
            if speed is None:
                raise InputError(f"{path}: arrays t, x, y, phase need a 'speed' value (Hz) beside them")
            planes = [PlaneSignal("signal", list(blocks_from_arrays(z["t"], z["x"], z["y"], z["phase"])), 90.0, 0.0)]
        else:
            raise InputError(f"{path}: expected arrays t, xc, yc, xj, yj (simulate output) or t, x, y, phase and "
                             f"speed; found {sorted(files)}")
        for p in planes:
            for b in p.blocks:
                if len(b) and not (np.all(np.diff(b.t) > 0) if len(b) > 1 else True):
                    raise InputError(f"{path}: sample times must increase")
    return SignalSet(planes, float(speed) if speed else None, fn, clearance, str(path))


def load_signals(path: str | Path) -> SignalSet:
    """Open an ``.npz`` file or a bag for analysis."""
    p = Path(path)
    if not p.exists():
        raise InputError(f"{p}: no such file or directory")
    if p.suffix.lower() == ".npz":
        return _npz(p)
    return bag_signals(p)


def bag_signals(path: Path) -> SignalSet:
    """The probe planes of a bag (one pass over it).

    The natural frequency and clearance come from the simulator's
    ``/diagnostics`` in the bag (its case number), when recorded.  Planes are
    named by the topic's last part (``journal``), or by the whole topic when
    two namespaces share one.
    """
    from .bag_reader import BagReader
    from .cases import resolve_run
    from .errors import ParameterError
    from .msgdecode import MessageDecodeError
    from .probe_tracks import ProbeCollector

    probes = ProbeCollector()
    case = None
    reader = BagReader(path)
    for m in reader.messages():
        if probes.offer(m) or case is not None or m.type != "diagnostic_msgs/msg/DiagnosticArray":
            continue
        try:
            statuses = probes.decoder.diagnostics(m.data, m.schema)
        except MessageDecodeError:
            continue
        for st in statuses:
            c = st["values"].get("case")
            if st["name"].endswith("rotor model") and c and c.isdigit():
                case = (int(c), st["values"].get("bearing", "uncavitated"))
                break
    tracks = {topic: b.track() for topic, b in probes.builders.items()}
    damage = reader.integrity.all_problems() + [f"{t}: {x}" for t, tr in tracks.items() for x in tr.malformed]
    if damage:
        log.warning("%s: analysing what is readable; skipped: %s", path, "; ".join(damage[:3])
                    + (f" (and {len(damage) - 3} more)" if len(damage) > 3 else ""))
    if not any(tr.blocks for tr in tracks.values()):
        raise InputError(f"{path}: no readable probe blocks (.../probes/<plane>, sensor_msgs/msg/PointCloud2) "
                         "in the bag")
    fn = clearance = None
    if case is not None:
        try:
            p = resolve_run(case[0], case[1], {}).params
            fn, clearance = p.natural_frequency, p.clearance
        except ParameterError:
            pass
    leaves = [topic.rsplit("/", 1)[-1] for topic in tracks]
    planes = [PlaneSignal(leaf if leaves.count(leaf) == 1 else topic, tr.blocks, 45.0, -45.0)
              for leaf, (topic, tr) in zip(leaves, tracks.items()) if tr.blocks]
    return SignalSet(planes, None, fn, clearance, str(path))


def clean_json(v: Any) -> Any:
    """``v`` with every non-finite float replaced by None (JSON has no NaN)."""
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, (np.floating,)):
        return clean_json(float(v))
    if isinstance(v, (np.bool_,)):
        return bool(v)
    if isinstance(v, dict):
        return {k: clean_json(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [clean_json(x) for x in v]
    return v


def analyze(signals: SignalSet, cfg: AnalysisConfig, start: float = 0.0) -> dict:
    """Run the analysis over every plane; the report as plain data (no NaN)."""
    base = dataclasses.replace(
        cfg,
        natural_frequency=cfg.natural_frequency or signals.natural_frequency,
        clearance=cfg.clearance or signals.clearance,
    )
    out: dict[str, Any] = {"source": signals.source, "config": dataclasses.asdict(base), "planes": {}}
    for plane in signals.planes:
        pcfg = dataclasses.replace(base, x_angle=plane.x_angle, y_angle=plane.y_angle)
        an = PlaneAnalyzer(plane.name, pcfg)
        windows, events, changes = [], [], []
        last_state = None
        for block in plane.blocks:
            for item in an.push(block):
                if isinstance(item, StreamEvent):
                    events.append({"t": item.time, "level": item.level, "reason": item.reason})
                elif isinstance(item, WindowReport) and item.features.t_end >= start:
                    w = item.features.as_dict()
                    w.update(candidate=item.candidate.value, state=item.state.value, level=item.level, message=item.message)
                    windows.append(w)
                    if item.state != last_state:
                        changes.append({"t": item.features.t_end, "state": item.state.value})
                        last_state = item.state
        out["planes"][plane.name] = {
            "sample_rate": an.sample_rate,
            "final_state": last_state.value if last_state else None,
            "states": changes,
            "events": events,
            "windows": windows,
        }
    return clean_json(out)
