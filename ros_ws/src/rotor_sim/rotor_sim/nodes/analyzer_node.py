"""``ros2 run rotor_sim analyzer``: rolling spectra and whirl detection on the probe streams.

A thin adapter around :class:`rotor_sim.analysis.PlaneAnalyzer`: blocks in,
spectra, scalar features and ``/diagnostics`` out.  The same analysis runs
offline (``python -m rotor_sim analyze``) on arrays and bags.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Float64, String

from . import ros_common as rc
from .base import RotorSimNode, StartupError, run_node
from ..analysis import AnalysisConfig, PlaneAnalyzer, StreamEvent, WindowReport
from ..blocks import BlockFormatError, FRAMES
from ..msgdecode import MessageDecoder
from ..cases import resolve_run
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
EVENT_HOLD = 2.0  # s of wall time a stream fault stays visible in /diagnostics
_LEVELS = {0: DiagnosticStatus.OK, 1: DiagnosticStatus.WARN, 2: DiagnosticStatus.ERROR}


class AnalyzerNode(RotorSimNode):
    """Subscribes to probes/<plane>, publishes analysis/<plane>/* and /diagnostics."""

    NODE_NAME = "analyzer"

    def __init__(self) -> None:
        super().__init__()
        d = AnalysisConfig()
        self.params = rc.ParameterSet(self)
        self.params.declare(
            [
                rc.ParamDef(
                    "planes",
                    ["disc", "journal"],
                    "probe planes to analyse (topics probes/<plane>)",
                ),
                rc.ParamDef("window", d.window, "window length, s", constraints="> 0"),
                rc.ParamDef(
                    "update_rate",
                    d.update_rate,
                    "reports per second of signal, Hz",
                    constraints="> 0",
                ),
                rc.ParamDef(
                    "case",
                    0,
                    "Table 1 case of the rig (for natural frequency and clearance); 0 = unknown",
                ),
                rc.ParamDef(
                    "natural_frequency", 0.0, "rotor natural frequency, Hz; 0 = from case"
                ),
                rc.ParamDef(
                    "clearance", 0.0, "radial clearance, m; 0 = from case (eccentricity needs it)"
                ),
                rc.ParamDef("speed", 0.0, "running speed, Hz; 0 = from the keyphasor phase"),
                rc.ParamDef(
                    "whirl_band_low", d.whirl_band[0], "lowest oil-whirl frequency ratio, X"
                ),
                rc.ParamDef(
                    "whirl_band_high", d.whirl_band[1], "highest oil-whirl frequency ratio, X"
                ),
                rc.ParamDef(
                    "dominance",
                    d.dominance,
                    "sub-synchronous / 1X amplitude ratio that counts as dominating",
                ),
                rc.ParamDef(
                    "subsync_ratio",
                    d.subsync_ratio,
                    "sub-synchronous / 1X ratio reported as 'subsynchronous'",
                ),
                rc.ParamDef("min_amplitude", d.min_amplitude, "noise floor, m"),
                rc.ParamDef(
                    "natural_tolerance",
                    d.natural_tolerance,
                    "relative distance that counts as at the natural frequency",
                ),
                rc.ParamDef(
                    "hysteresis", d.hysteresis, "consecutive windows a new state must persist"
                ),
                rc.ParamDef("warn_pk_pk", d.warn_pk_pk, "peak-to-peak warning limit, m; 0 = off"),
                rc.ParamDef("error_pk_pk", d.error_pk_pk, "peak-to-peak error limit, m; 0 = off"),
                rc.ParamDef(
                    "probe.x_angle",
                    d.x_angle,
                    "X probe angle from vertical towards +x, deg (as the simulator's)",
                ),
                rc.ParamDef(
                    "probe.y_angle",
                    d.y_angle,
                    "Y probe angle from vertical towards +x, deg (as the simulator's)",
                ),
                rc.ParamDef(
                    "stale_timeout",
                    2.0,
                    "wall seconds without a block before a plane is STALE",
                    constraints="> 0",
                ),
                rc.ParamDef(
                    "best_effort",
                    False,
                    "subscribe best effort (to match a best-effort publisher)",
                ),
                rc.ParamDef(
                    "spectrum_rate",
                    1.0,
                    "spectra published per second of signal, Hz; 0 = none",
                    constraints="0 to update_rate",
                ),
            ]
        )
        self.check_overrides()  # before any side effect (files, publishers)
        v = self.params.value
        try:
            fn, clearance = v("natural_frequency") or None, v("clearance") or None
            if v("case"):
                case = resolve_run(v("case"), "uncavitated", {}).params
                fn = fn or case.natural_frequency
                clearance = clearance or case.clearance
            cfg = AnalysisConfig(
                window=v("window"),
                update_rate=v("update_rate"),
                whirl_band=(v("whirl_band_low"), v("whirl_band_high")),
                dominance=v("dominance"),
                subsync_ratio=v("subsync_ratio"),
                min_amplitude=v("min_amplitude"),
                natural_tolerance=v("natural_tolerance"),
                hysteresis=v("hysteresis"),
                natural_frequency=fn,
                clearance=clearance,
                speed=v("speed") or None,
                x_angle=v("probe.x_angle"),
                y_angle=v("probe.y_angle"),
                warn_pk_pk=v("warn_pk_pk"),
                error_pk_pk=v("error_pk_pk"),
            )
            cfg.validate()
            planes = list(v("planes"))
            if (
                not planes
                or any(not p or "/" in p for p in planes)
                or len(set(planes)) != len(planes)
            ):
                raise ParameterError(
                    "planes", f"expected distinct plane names such as disc, journal; got {planes}"
                )
            rate = v("spectrum_rate")
            if not (math.isfinite(rate) and 0 <= rate <= cfg.update_rate):
                raise ParameterError(
                    "spectrum_rate", f"{rate:g} Hz is out of range: must be in [0, update_rate]"
                )
            self.spectrum_period = 1.0 / rate if rate else 0.0
            self.stale_timeout = v("stale_timeout")
            if not self.stale_timeout > 0:
                raise ParameterError(
                    "stale_timeout", f"{self.stale_timeout:g} s is out of range: must be > 0"
                )
        except ParameterError as exc:
            raise StartupError(str(exc)) from None
        self.cfg = cfg
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=rc.PROBE_QOS.depth,
            reliability=ReliabilityPolicy.BEST_EFFORT
            if v("best_effort")
            else ReliabilityPolicy.RELIABLE,
        )
        self.decoder = MessageDecoder()
        self.planes = {}
        for p in planes:
            st = _PlaneState(PlaneAnalyzer(p, cfg))
            # serialized: decoding the block straight to arrays costs a tenth of rclpy's message
            # objects
            st.sub = self.create_subscription(
                PointCloud2, f"probes/{p}", lambda m, p=p: self._on_block(p, m), qos, raw=True
            )
            st.pub_spec = rc.quiet_publisher(
                self, PointCloud2, f"analysis/{p}/spectrum", rc.STATE_QOS
            )
            st.pub_state = rc.quiet_publisher(self, String, f"analysis/{p}/state", rc.STATE_QOS)
            st.pub_scalar = {
                n: rc.quiet_publisher(self, Float64, f"analysis/{p}/{n}", rc.STATE_QOS)
                for n in SCALARS
            }
            self.planes[p] = st
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", rc.STATE_QOS)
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
        try:
            block = self.decoder.probe_block(data)
        except BlockFormatError as exc:
            self._event(
                plane, StreamEvent(2, f"{plane}: malformed block ({exc}); dropped", float("nan"))
            )
            return
        usable = True
        for item in st.analyzer.push(block):
            if isinstance(item, StreamEvent):
                usable &= item.level < 2
                self._event(plane, item)
            else:
                self._report(plane, item)
        if usable:  # STALE means no *usable* data: faulty blocks do not keep a plane alive
            st.last_rx = time.monotonic()

    def _event(self, plane: str, ev: StreamEvent) -> None:
        st = self.planes[plane]
        st.event, st.event_until = ev, time.monotonic() + EVENT_HOLD
        # one call site per severity: rclpy refuses a call site whose severity changes between
        # calls
        if ev.level >= 2:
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
            st.last_spectrum = f.t_end
            spec = rep.spectrum
            cols = (
                spec.frequency,
                spec.forward,
                spec.backward,
                spec.normalized_power("x"),
                spec.normalized_power("y"),
            )
            data = np.ascontiguousarray(np.column_stack(cols), dtype="<f8").tobytes()
            st.pub_spec.publish(
                rc.float64_cloud(stamp, frame, SPECTRUM_FIELDS, data, len(spec.frequency))
            )
        for name, pub in st.pub_scalar.items():
            value = getattr(f, name)
            if math.isfinite(value):  # never publish NaN (e.g. eccentricity without a clearance)
                pub.publish(Float64(data=float(value)))
        st.pub_state.publish(String(data=rep.state.value))
        if (rep.state, rep.level) != st.logged_state:
            # /diagnostics at once on a change, otherwise at 1 Hz (as diagnostic_updater does)
            st.logged_state = (rep.state, rep.level)
            self.get_logger().info(
                f"{plane}: whirl state {rep.state.value} at t = {f.t_end:.6g} s"
            )
            self._publish_status(plane)

    def _check_stale(self) -> None:
        now = time.monotonic()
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
            level = DiagnosticStatus.STALE
            message = (
                f"no usable data on probes/{plane} for more than {self.stale_timeout:g} s"
                if st.received
                else f"waiting for data on probes/{plane}"
            )
            if fault_active:  # both: the plane is stale *and* what did arrive was faulty
                message += f"; stream fault: {st.event.reason}"
        elif st.event is not None and now < st.event_until:
            level = _LEVELS[max(st.event.level, st.report.level if st.report else 0)]
            message = st.event.reason
        elif st.report is not None:
            level, message = _LEVELS[st.report.level], st.report.message
        else:
            level, message = DiagnosticStatus.OK, "waiting for a full window"
        if st.event is not None:
            values["last_stream_event"] = st.event.reason
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = [
            rc.diagnostic(
                f"{self.get_name()}: {plane}",
                self.get_fully_qualified_name(),
                level,
                message,
                values,
            )
        ]
        self.pub_diag.publish(arr)


@dataclasses.dataclass
class _PlaneState:
    analyzer: PlaneAnalyzer
    sub: object = None
    pub_spec: object = None
    pub_state: object = None
    pub_scalar: dict = dataclasses.field(default_factory=dict)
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
