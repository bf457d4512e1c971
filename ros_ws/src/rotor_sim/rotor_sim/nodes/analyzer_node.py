"""``ros2 run rotor_sim analyzer``: rolling spectra and whirl detection on the probe streams.

A thin adapter around :class:`rotor_sim.analysis.PlaneAnalyzer`: blocks in,
spectra, scalar features and ``/diagnostics`` out.  The same analysis runs
offline (``python -m rotor_sim analyze``) on arrays and bags.

Cheap by design (it runs beside the simulator, 40 blocks and ~460 messages a second): blocks
are taken serialized and parsed straight to arrays, the small messages are published as
serialized bytes (:mod:`rotor_sim.msgencode`; the same bytes rclpy would send), and the node
is spun by rclpy's EventsExecutor (:data:`RotorSimNode.EXECUTOR`).  The ``analysis/<plane>/*``
outputs are made only while something subscribes to them (:class:`ros_common.LazyOutput`).

Blocks are analysed in bursts: the subscription only queues a block's bytes, and a plane's
queue goes through the analyzer when it holds the signal of the plane's next report
(:meth:`PlaneAnalyzer.samples_to_report`), or, at the latest, one report period
(``1 / update_rate`` s of wall time) after the oldest queued block arrived (a one-shot timer), and
before every staleness check and on a stop.  A report is published when the block that completes
it arrives, as before; what a block brings besides a report (a stream event) may come up to one
report period later.  Each block is analysed in arrival order with its arrival time (staleness,
the hold of stream events), so every output is what analysing it on arrival gives; the burst
only lets the heavy code run warm, once per report instead of once per block.
"""

from __future__ import annotations

import dataclasses
import math
import operator
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Float64, String

from . import ros_common as rc
from .base import RotorSimNode, StartupError, run_node
from ..analysis import Level, PlaneAnalyzer, StreamEvent, WindowReport
from ..analyzer_config import ANALYZER_DEFAULTS, ANALYZER_SETTINGS, AnalyzerConfig
from .. import msgencode
from ..blocks import BlockFormatError, FRAMES
from ..msgdecode import MessageDecoder, block_samples
from ..errors import ParameterError

SPECTRUM_FIELDS = ("frequency", "forward", "backward", "x_power", "y_power")
#: Scalar features published as std_msgs/Float64 on analysis/<plane>/<name> (plottable by name
#: anywhere).
SCALARS = (
    "speed",
    "amp_1x_x",
    "phase_1x_x",
    "amp_1x_y",
    "phase_1x_y",
    "amp_2x_x",
    "phase_2x_x",
    "amp_2x_y",
    "phase_2x_y",
    "forward_1x",
    "backward_1x",
    "pk_pk_x",
    "pk_pk_y",
    "mean_x",
    "mean_y",
    "eccentricity",
    "eccentricity_max",
    "sub_frequency",
    "sub_amplitude",
    "sub_ratio",
)
#: The :data:`SCALARS` of a report's features, in that order.
_scalars = operator.attrgetter(*SCALARS)
EVENT_HOLD = 2.0  # s of wall time a stream fault stays visible in /diagnostics


class AnalyzerNode(RotorSimNode):
    """Subscribes to probes/<plane>, publishes analysis/<plane>/* and /diagnostics."""

    NODE_NAME = "analyzer"
    EXECUTOR = "events"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)  # rclpy Node options (namespace=...), for embedding and tests
        # fixed for the node's life; asked of rclpy once, not for every status
        self._hw = self.get_fully_qualified_name()
        self._prefix = f"{self.get_name()}: "
        self._status_names: dict[str, _StatusNames] = {}
        self.params = rc.ParameterSet(self)
        self.params.declare(
            [
                rc.ParamDef(
                    "planes",
                    ["disc", "journal"],
                    "probe planes to analyse (topics probes/<plane>)",
                )
            ]
            + rc.defs_from_specs(ANALYZER_SETTINGS, ANALYZER_DEFAULTS)
            + [
                rc.ParamDef(
                    "best_effort",
                    False,
                    "subscribe best effort (to match a best-effort publisher)",
                )
            ]
        )
        self.check_overrides()  # before any side effect (files, publishers)
        v = self.params.value
        try:
            conf = AnalyzerConfig.from_flat(
                {n: v(n) for n in ANALYZER_SETTINGS}, list(v("planes"))
            )
        except ParameterError as exc:
            raise StartupError(str(exc)) from None
        self.cfg = cfg = conf.analysis
        self.stale_timeout = conf.stale_timeout
        self.spectrum_period = conf.spectrum_period
        planes = conf.planes
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=rc.PROBE_QOS.depth,
            reliability=ReliabilityPolicy.BEST_EFFORT
            if v("best_effort")
            else ReliabilityPolicy.RELIABLE,
        )
        self.decoder = MessageDecoder()
        # a block's bytes wait in its plane's queue at most this long (wall time, s)
        self._flush_period = 1.0 / cfg.update_rate
        self._flush_timer = self.create_timer(self._flush_period, self._flush_due)
        self._flush_timer.cancel()  # armed by the first queued block
        self._flush_armed = False
        self.planes = {}
        for p in planes:
            st = _PlaneState(PlaneAnalyzer(p, cfg))
            # serialized: decoding the block straight to arrays costs a tenth of rclpy's message
            # objects
            st.sub = self.create_subscription(
                PointCloud2, f"probes/{p}", lambda m, p=p: self._on_block(p, m), qos, raw=True
            )
            # outputs made only while someone subscribes (rc.LazyOutput: no message anyone gets
            # is lost); serialized, straight to rclpy's publish of bytes
            st.pub_spec, st.pub_state, st.pub_detections = (
                rc.LazyOutput.of(
                    rc.quiet_publisher(self, kind, f"analysis/{p}/{name}", rc.STATE_QOS)
                )
                for kind, name in (
                    (PointCloud2, "spectrum"),
                    (String, "state"),
                    (DiagnosticArray, "detections"),
                )
            )
            st.pub_scalar = [  # in the order of SCALARS
                rc.LazyOutput.of(
                    rc.quiet_publisher(self, Float64, f"analysis/{p}/{n}", rc.STATE_QOS)
                )
                for n in SCALARS
            ]
            self.planes[p] = st
        self.pub_diag = rc.raw_publish(
            self.create_publisher(DiagnosticArray, "/diagnostics", rc.STATE_QOS)
        )
        self.create_timer(1.0, self._check_stale)
        self.get_logger().info(
            f"analysing {', '.join(planes)}: window {cfg.window:g} s, {cfg.update_rate:g} "
            "updates/s, natural frequency "
            + (f"{cfg.natural_frequency:.4g} Hz" if cfg.natural_frequency else "unknown")
        )

    # -- input ------------------------------------------------------------------------
    def _on_block(self, plane: str, data: bytes) -> None:
        self.activity += 1
        st = self.planes[plane]
        st.received = True
        st.queue.append((data, time.monotonic()))
        st.queued += block_samples(data)
        if st.queued >= st.analyzer.samples_to_report():
            self._drain(st)
        elif not self._flush_armed:
            self._flush_armed = True
            self._flush_timer.reset()

    def _drain(self, st: "_PlaneState") -> None:
        """Analyse the plane's queued blocks, in arrival order."""
        queue, st.queue, st.queued = st.queue, [], 0
        for data, arrived in queue:
            self._analyse(st, data, arrived)
        if self._flush_armed and not any(s.queue for s in self.planes.values()):
            self._flush_armed = False
            self._flush_timer.cancel()

    def _drain_all(self) -> None:
        for st in self.planes.values():
            if st.queue:
                self._drain(st)

    def _flush_due(self) -> None:
        # one report period after the oldest queued block arrived: whatever is queued goes now
        self._flush_armed = False
        self._flush_timer.cancel()
        self._drain_all()

    def _analyse(self, st: "_PlaneState", data: bytes, arrived: float) -> None:
        plane = st.analyzer.name
        try:
            block = self.decoder.probe_block(data, copy=False)
        except BlockFormatError as exc:
            self._event(
                plane,
                StreamEvent(
                    Level.ERROR, f"{plane}: malformed block ({exc}); dropped", float("nan")
                ),
                arrived,
            )
            return
        usable = True
        for item in st.analyzer.push(block):
            if isinstance(item, StreamEvent):
                usable &= item.level < Level.ERROR
                self._event(plane, item, arrived)
            else:
                self._report(plane, item)
        if usable:  # STALE means no *usable* data: faulty blocks do not keep a plane alive
            st.last_rx = arrived

    def close(self) -> None:
        """Analyse (and publish) what is still queued."""
        self._drain_all()

    def _event(self, plane: str, ev: StreamEvent, arrived: float) -> None:
        st = self.planes[plane]
        # held from the arrival of the block that raised it (not from when it was analysed)
        st.event, st.event_until = ev, arrived + EVENT_HOLD
        # one call site per severity: rclpy refuses a call site whose severity changes between
        # calls
        if ev.level >= Level.ERROR:
            self.get_logger().error(ev.reason, throttle_duration_sec=1.0)
        else:
            self.get_logger().warning(ev.reason, throttle_duration_sec=1.0)
        self._publish_status(plane)

    # -- output -----------------------------------------------------------------------------
    def _report(self, plane: str, rep: WindowReport) -> None:
        st = self.planes[plane]
        st.report = rep
        f = rep.features
        stamp = int(round(f.t_end * 1e9))
        frame = FRAMES.get(plane, plane)
        # spectra (about 200 kB each) at most spectrum_rate per second of signal, data-driven like
        # the reports
        if (
            self.spectrum_period
            and f.t_end - st.last_spectrum >= self.spectrum_period - 0.5 / self.cfg.update_rate
        ):
            st.last_spectrum = f.t_end  # the cadence holds whether or not anyone listens
            if st.pub_spec.listened():
                st.pub_spec.publish(_spectrum_message(stamp, frame, rep.spectrum))
        for out, value in zip(st.pub_scalar, _scalars(f)):
            # never publish NaN (e.g. eccentricity without a clearance)
            if math.isfinite(value) and out.listened():
                out.publish(msgencode.float64(value))
        if st.pub_state.listened():
            st.pub_state.publish(msgencode.string(rep.state.value))
        det = rep.detection
        detector_states = tuple(s.state for s in det.statuses) + det.claims
        if st.pub_detections.listened():
            # the window's detector statuses, stamped at the window's end (stream time)
            st.pub_detections.publish(
                msgencode.diagnostic_array(stamp, self._detector_statuses(plane, det))
            )
        if detector_states != st.detector_states:
            st.detector_states = detector_states
            self._publish_status(plane)
        if (rep.state, rep.level) != st.logged_state:
            # /diagnostics at once on a change, otherwise at 1 Hz (as diagnostic_updater does)
            st.logged_state = (rep.state, rep.level)
            self.get_logger().info(
                f"{plane}: whirl state {rep.state.value} at t = {f.t_end:.6g} s"
            )
            self._publish_status(plane)

    def _detector_statuses(self, plane: str, det) -> list[tuple]:
        """One status per detector, then ``<plane> claims`` (the claimed labels).

        Each is ``(level, name, message, hardware_id, values)`` for
        :func:`rotor_sim.msgencode.diagnostic_array`.
        """
        hw = self._hw
        names = self._status_names.get(plane)
        if names is None:  # "<node>: <plane> <detector>", made once per plane and detector
            names = self._status_names[plane] = _StatusNames(f"{self._prefix}{plane} ")
        out = [
            (s.level, names[s.name], s.state, hw, (("detail", s.message),)) for s in det.statuses
        ]
        out.append(
            (1 if det.claims else 0, names["claims"], ",".join(det.claims) or "none", hw, ())
        )
        return out

    def _check_stale(self) -> None:
        now = time.monotonic()
        for st in self.planes.values():
            # judged on every block that arrived, as if analysed on arrival (the queue can only
            # make last_rx later, so it matters only to a plane that would be stale without it)
            if st.queue and now - st.last_rx > self.stale_timeout:
                self._drain(st)
        for plane, st in self.planes.items():
            if now - st.last_rx > self.stale_timeout:
                if not st.stale and st.received:
                    st.analyzer.restart()
                    self.get_logger().warning(
                        f"{plane}: no data on probes/{plane} for {self.stale_timeout:g} s"
                    )
                st.stale = True
            else:
                st.stale = False
            self._publish_status(plane)

    def _publish_status(self, plane: str) -> None:
        st = self.planes[plane]
        now = time.monotonic()
        values: dict = {}
        if st.report is not None:
            values.update({k: v for k, v in st.report.features.as_dict().items()})
            values["state"] = st.report.state.value
            values["candidate"] = st.report.candidate.value
        fault_active = st.event is not None and now < st.event_until
        if st.stale:
            level = Level.STALE
            message = (
                f"no usable data on probes/{plane} for more than {self.stale_timeout:g} s"
                if st.received
                else f"waiting for data on probes/{plane}"
            )
            if fault_active:  # both: the plane is stale *and* what did arrive was faulty
                message += f"; stream fault: {st.event.reason}"
        elif st.event is not None and now < st.event_until:
            level = max(st.event.level, st.report.level if st.report else Level.OK)
            message = st.event.reason
        elif st.report is not None:
            level, message = st.report.level, st.report.message
        else:
            level, message = Level.OK, "waiting for a full window"
        if st.event is not None:
            values["last_stream_event"] = st.event.reason
        # Level has the numbers of DiagnosticStatus.level (OK 0 ... STALE 3)
        statuses = [
            (
                int(level),
                self._prefix + plane,
                message,
                self._hw,
                msgencode.diagnostic_values(values),
            )
        ]
        if st.report is not None and st.report.detection is not None and not st.stale:
            statuses += self._detector_statuses(plane, st.report.detection)
        self.pub_diag(msgencode.diagnostic_array(self.get_clock().now().nanoseconds, statuses))


def _spectrum_message(stamp: int, frame: str, spec) -> bytes:
    """The serialized PointCloud2 of a full spectrum (:data:`SPECTRUM_FIELDS`)."""
    cols = (
        spec.frequency,
        spec.forward,
        spec.backward,
        spec.normalized_power("x"),
        spec.normalized_power("y"),
    )
    data = np.ascontiguousarray(np.column_stack(cols), dtype="<f8").tobytes()
    return msgencode.float64_cloud(stamp, frame, SPECTRUM_FIELDS, data, len(spec.frequency))


class _StatusNames(dict):
    """``prefix + name`` of each detector name asked for (made once)."""

    def __init__(self, prefix: str) -> None:
        super().__init__()
        self.prefix = prefix

    def __missing__(self, name: str) -> str:
        self[name] = full = self.prefix + name
        return full


@dataclasses.dataclass
class _PlaneState:
    analyzer: PlaneAnalyzer
    sub: object = None
    pub_spec: object = None
    pub_state: object = None
    pub_detections: object = None
    detector_states: tuple = ()
    pub_scalar: list = dataclasses.field(default_factory=list)
    #: (serialized block, arrival time) not analysed yet, and their samples
    queue: list = dataclasses.field(default_factory=list)
    queued: int = 0
    last_spectrum: float = -math.inf
    report: WindowReport | None = None
    event: StreamEvent | None = None
    event_until: float = 0.0
    last_rx: float = dataclasses.field(default_factory=time.monotonic)
    stale: bool = False
    received: bool = False
    logged_state: object = None


def main(args=None, stop=None) -> None:
    """Run an :class:`AnalyzerNode` until it is done or stopped; exit with its code."""
    run_node(AnalyzerNode, args, stop)


if __name__ == "__main__":
    main()
