"""``ros2 run rotor_sim simulator``: the virtual rig on the ROS graph.

A thin adapter: parameters in, :class:`rotor_sim.stream.RigStream` blocks out
as messages, paced against wall time by ``time_scale``.  Physics, probe model
and block layout live in the core.
"""

from __future__ import annotations

import math
import time
from collections import deque

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.duration import Duration
from std_srvs.srv import Trigger

from . import ros_common as rc
from .base import RotorSimNode, StartupError, run_node
from ..cases import load_table, resolve_run
from ..errors import ParameterError
from ..params import PARAMETERS, BearingModel
from ..probe import PROBE_SETTINGS, ProbeConfig
from ..rig_topics import TOPICS, block_messages
from ..scenario import Scenario
from ..scenario import load as load_scenario
from ..simulator_config import (
    RUNTIME_NODE_SETTINGS,
    RUNTIME_PHYSICAL,
    RUNTIME_PROBE,
    SIMULATOR_SETTINGS,
    SimulatorConfig,
    scenario_values,
)
from ..stream import PLANES

#: Defaults of the node's own settings (their units and ranges: SIMULATOR_SETTINGS).
SETTING_DEFAULTS = {
    "dt": 0.0,
    "sample_rate": 0.0,
    "publish_rate": 20.0,
    "time_scale": 1.0,
    "duration": 0.0,
    "wait_for_subscribers": 0,
    "speed_ramp_rate": 0.0,
}
#: Warn when the simulation lags the requested time by more than this many blocks.
LAG_BLOCKS = 4
#: When `duration` is reached, wait at most this long (s) for reliable subscribers to acknowledge.
FINISH_ACK_TIMEOUT = 5.0
#: On a stop signal, wait at most this long (s) for reliable subscribers to acknowledge (Fast DDS
#: acknowledges on its heartbeat, every 3 s by default).
STOP_ACK_TIMEOUT = 4.0
#: At time_scale 0, work at most this long (s) per timer callback so services and parameters stay
#: responsive.
FAST_SLICE = 0.02
#: Blocks integrated per model call at time_scale 0 or when catching up (RigStream.next_blocks:
#: the same blocks, cheaper): 1 s of the default stream, about 5 ms of work.
FAST_BATCH = 20


class SimulatorNode(RotorSimNode):
    """Integrates the rotor model; publishes probe blocks, shaft state, /clock and /diagnostics."""

    NODE_NAME = "simulator"

    def __init__(self) -> None:
        super().__init__()
        self.params = rc.ParameterSet(self)
        self.table = load_table()
        scenario, case, bearing = self._declare_run()
        physical = self._physical_defaults(case, bearing, scenario)
        self.params.declare(self._parameter_defs(physical, scenario))
        self.check_overrides()  # before any side effect (files, publishers)
        if self.get_parameter("use_sim_time").value:
            raise StartupError(
                "use_sim_time: the simulator is the source of /clock and runs on wall time; "
                "set use_sim_time on the nodes that listen to it"
            )
        self.cfg = SimulatorConfig.from_flat(case, bearing, self._values(), self.table, scenario)
        self.stream = self.cfg.make_stream()
        self.stream.sim.warm_up()  # before the clock starts: the first block must not be late
        self._time_scale = self.cfg.time_scale
        self._ramp_rate = self.cfg.speed_ramp_rate
        self._wait_for = self.cfg.wait_for_subscribers
        self._create_interfaces()
        cfg = self.cfg
        self.get_logger().info(
            f"case {cfg.run.case} {cfg.run.bearing.value}: dt {cfg.run.dt:g} s, "
            f"{cfg.sample_rate:g} Hz, {cfg.block_samples} samples/block, time_scale "
            f"{self._time_scale:g}, speed {cfg.run.params.speed:g} Hz"
            + (f", scenario {scenario.name} ({len(scenario.events)} events)" if scenario else "")
        )

    def _declare_run(self) -> tuple[Scenario | None, int, BearingModel]:
        """Declare ``scenario``, ``case`` and ``bearing``; a scenario gives the last two."""
        self.params.declare(
            [rc.ParamDef("scenario", "", "scenario name or YAML path; '' = none", read_only=True)]
        )
        name = self.params.value("scenario")
        scenario = load_scenario(name) if name else None
        case0, bearing0 = (
            (scenario.case, scenario.bearing.value) if scenario else (2, "uncavitated")
        )
        self.params.declare(
            [
                rc.ParamDef("case", case0, "Table 1 case of the seed paper", constraints="1 to 5"),
                rc.ParamDef(
                    "bearing", bearing0, "fluid-film model", constraints="uncavitated or cavitated"
                ),
            ]
        )
        case, bearing = self.params.value("case"), BearingModel.parse(self.params.value("bearing"))
        if scenario and (case, bearing) != (scenario.case, scenario.bearing):
            raise StartupError(
                f"scenario {scenario.name} runs case {scenario.case} {scenario.bearing.value}; "
                f"case/bearing {case} {bearing.value} contradict it (leave them out)"
            )
        return scenario, case, bearing

    def _physical_defaults(self, case, bearing, scenario) -> dict[str, float]:
        overrides = scenario.overrides if scenario else {}
        return resolve_run(case, bearing, overrides, table=self.table).params.to_flat()

    @staticmethod
    def _parameter_defs(physical: dict[str, float], scenario) -> list[rc.ParamDef]:
        """Every parameter, described by the core's spec tables: unit, meaning, range, runtime."""
        settings = dict(SETTING_DEFAULTS)
        probe = {n: getattr(ProbeConfig(), n) for n in PROBE_SETTINGS}
        if scenario is not None:  # the scenario's values are the defaults; -p still wins
            values = scenario_values(scenario)
            settings["duration"] = values["duration"]
            probe.update({n: values[f"probe.{n}"] for n in scenario.probe})
        defs = rc.defs_from_specs(SIMULATOR_SETTINGS, settings, RUNTIME_NODE_SETTINGS)
        defs.append(rc.ParamDef("publish_clock", True, "publish /clock with the simulated time"))
        defs += rc.defs_from_specs(PARAMETERS, physical, RUNTIME_PHYSICAL)
        defs += rc.defs_from_specs(PROBE_SETTINGS, probe, RUNTIME_PROBE, prefix="probe.")
        return defs

    def _values(self, changes: dict | None = None) -> dict:
        """Flat values of every declared parameter, with ``changes`` applied."""
        vals = {n: self.params.value(n) for n in self.params.defs}
        vals.update(changes or {})
        return vals

    def _create_interfaces(self) -> None:
        self.sample_rate = self.cfg.sample_rate
        self.duration = self.cfg.duration
        self.block_ns = self.cfg.block_ns
        self.publish_clock = self.params.value("publish_clock")
        self.pubs = {
            key: self.create_publisher(
                rc.message_class(topic.type), topic.name, rc.qos_from_dict(topic.qos)
            )
            for key, topic in TOPICS.items()
            if key != "clock" or self.publish_clock
        }
        self.pub_planes = {p: self.pubs[p] for p in PLANES}
        self._send = {key: rc.raw_publish(pub) for key, pub in self.pubs.items()}
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", rc.STATE_QOS)
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.add_on_set_parameters_callback(self._validate_change)
        self.add_post_set_parameters_callback(self._apply_change)
        self._rtf_window: deque[tuple[float, int]] = deque()
        self._lagging = False
        self._last_warn = -math.inf
        self._error_reported = False
        self._timer = None
        self._anchor()
        self._schedule()
        self.create_timer(1.0, self._publish_diagnostics, clock=rc.steady_clock())
        if self._wait_for:
            self.get_logger().info(
                f"waiting for {self._wait_for} subscriber(s) on probes/disc and probes/journal"
            )

    # -- parameter handling --------------------------------------------------------------
    def _validate_change(self, params: list) -> "rc.SetParametersResult":
        """Check a runtime change as a whole, against the start-up tables; never half-apply it."""
        try:
            changes = {}
            for p in params:
                if p.name == "use_sim_time":
                    if p.value:
                        return rc.refuse(
                            "the simulator is the source of /clock: use_sim_time does not apply"
                        )
                    continue
                if p.name not in self.params.defs:
                    return rc.refuse(f"unknown parameter {p.name}")
                changes[p.name] = rc.coerce(self.params.defs[p.name], p)
            SimulatorConfig.from_flat(
                self.cfg.run.case, self.cfg.run.bearing, self._values(changes), self.table
            )
        except ParameterError as exc:
            return rc.refuse(str(exc))
        return rc.accept()

    def _apply_change(self, params: list) -> None:
        changes = {
            p.name: rc.coerce(self.params.defs[p.name], p)
            for p in params
            if p.name in self.params.defs
        }
        sim = self.stream.sim
        if "speed_ramp_rate" in changes:
            self._ramp_rate = changes["speed_ramp_rate"]
        phys = {n: v for n, v in changes.items() if n in PARAMETERS and n != "speed"}
        if phys:
            sim.set_params(sim.params.with_overrides(phys))
        if "speed" in changes:
            sim.set_speed(changes["speed"], self._ramp_rate)
            self.get_logger().info(
                f"speed -> {changes['speed']:g} Hz"
                + (f" at {self._ramp_rate:g} Hz/s" if self._ramp_rate else "")
            )
        if any(n.startswith("probe.") for n in changes):
            vals = self._values(changes)
            self.stream.set_probe(ProbeConfig(**{n: vals[f"probe.{n}"] for n in PROBE_SETTINGS}))
        if "time_scale" in changes:
            self._time_scale = changes["time_scale"]
            self._anchor()
            self._schedule()

    # -- pacing ---------------------------------------------------------------------------
    def _anchor(self) -> None:
        self._wall0 = time.monotonic()
        self._sim0 = self.stream.time_ns

    def _schedule(self) -> None:
        if self._timer is not None:
            self.destroy_timer(self._timer)
        period = (
            0.001 if self._time_scale == 0 else min(0.05, self.block_ns * 1e-9 / self._time_scale)
        )
        self._timer = self.create_timer(max(period, 0.001), self._tick)

    def _tick(self) -> None:
        if self.stream.error is not None or self.done.done():
            return
        if self._wait_for:
            if min(p.get_subscription_count() for p in self.pub_planes.values()) < self._wait_for:
                return
            self.get_logger().info(f"{self._wait_for} subscriber(s) on the probe topics: starting")
            self._wait_for = 0
            self._anchor()
        start = time.monotonic()
        if self._time_scale == 0:
            # As fast as possible.  No application-level pacing: the reliable
            # DDS writer keeps PROBE_QOS.depth blocks for retransmission, and a
            # subscriber whose DDS reader keeps up (KEEP_ALL or a deep queue,
            # as the recorder uses) receives every block (see the benchmark).
            while time.monotonic() - start < FAST_SLICE and self._step(FAST_BATCH):
                pass
            return
        target = self._sim0 + (start - self._wall0) * self._time_scale * 1e9
        budget = start + 0.5  # never hog the executor for more than half a second
        while self.stream.time_ns + self.block_ns <= target + 1 and time.monotonic() < budget:
            due = int((target + 1 - self.stream.time_ns) // self.block_ns)  # a catch-up: > 1
            if not self._step(min(due, FAST_BATCH)):
                return
        lag = (target - self.stream.time_ns) / self.block_ns
        if lag > LAG_BLOCKS:
            self._lagging = True
            now = time.monotonic()
            if now - self._last_warn > 5.0:
                self._last_warn = now
                self.get_logger().warning(
                    f"cannot keep up with time_scale {self._time_scale:g}: achieved real-time "
                    f"factor {self.achieved_rtf():.3g}, {lag * self.block_ns * 1e-9:.3g} s of "
                    "simulated time behind"
                )
            if lag > 10 * LAG_BLOCKS:
                self._anchor()  # carry no ever-growing debt: run as fast as we can from here
        else:
            self._lagging = False

    def achieved_rtf(self) -> float:
        """Simulated over wall time in the last ~2 s of wall time; NaN before two blocks."""
        w = self._rtf_window
        if len(w) < 2 or w[-1][0] <= w[0][0]:
            return float("nan")
        return (w[-1][1] - w[0][1]) * 1e-9 / (w[-1][0] - w[0][0])

    # -- one block --------------------------------------------------------------------------
    def _step(self, count: int = 1) -> bool:
        """Integrate and publish up to ``count`` blocks; False when there is nothing more to do."""
        if self.duration and self.stream.time >= self.duration - 1e-12:
            self._finish()
            return False
        if self.stop is not None and self.stop.requested:  # SIGINT/SIGTERM: stop between blocks
            return False
        end_ns = int(round(self.duration * 1e9)) if self.duration else None
        blocks = self.stream.next_blocks(count, end_ns)
        if not blocks:
            return False
        for block in blocks:
            for key, data in block_messages(self.stream, block, self.publish_clock):
                self._send[key](data)  # serialized once, by the core
        block = blocks[-1]
        self.activity += len(blocks)
        now = time.monotonic()
        self._rtf_window.append((now, block.end_ns))
        while len(self._rtf_window) > 2 and now - self._rtf_window[0][0] > 2.0:
            self._rtf_window.popleft()
        if block.error is not None:
            if not self._error_reported:
                self._error_reported = True
                self.get_logger().error(
                    f"{block.error}; integration stopped, call ~/reset to restart"
                )
            self._publish_diagnostics()
            return False
        return True

    def _finish(self) -> None:
        if not self.done.done():
            self._publish_diagnostics()
            # The node exits next, and a reliable writer's unacknowledged samples die with it: a
            # subscriber matched late (at time_scale 0 a short run is over in milliseconds) would
            # lose the tail of the run.  Wait, bounded, until reliable subscribers have it all.
            self._wait_acknowledged(FINISH_ACK_TIMEOUT)
            self.get_logger().info(
                f"duration {self.duration:g} s reached; {self.stream.blocks_emitted} blocks "
                "published"
            )
            self.done.set_result(0)

    def _wait_acknowledged(self, timeout: float) -> None:
        """Wait until reliable subscribers have every message of every rig topic (bounded; a
        second stop skips it): the event edges and /clock too, not only the blocks."""
        end = time.monotonic() + timeout
        for pub in self.pubs.values():
            while pub.get_subscription_count() and not pub.wait_for_all_acked(
                Duration(seconds=0.1)
            ):
                if time.monotonic() > end or (self.stop is not None and self.stop.hurry):
                    self.get_logger().warning(
                        f"{pub.topic_name}: not every subscriber acknowledged the last blocks"
                    )
                    return

    def close(self) -> None:
        """After a stop signal: let subscribers take the tail (bounded), log where it stopped."""
        if not self.done.done():  # stopped by a signal: let subscribers (a recorder) take the tail
            self._wait_acknowledged(STOP_ACK_TIMEOUT)
            self.get_logger().info(
                f"stopped at simulated time {self.stream.time:.6g} s; "
                f"{self.stream.blocks_emitted} blocks published"
            )

    # -- services and diagnostics -------------------------------------------------------------
    def _on_reset(self, request, response):
        self.stream.reset()
        self._error_reported = False
        self._anchor()
        response.success = True
        response.message = (
            f"restarted from the initial conditions at simulated time {self.stream.time:.6g} s"
        )
        self.get_logger().info(response.message)
        self._publish_diagnostics()
        return response

    def _publish_diagnostics(self) -> None:
        sim = self.stream.sim
        err = sim.error
        if err is not None:
            level, state, msg = DiagnosticStatus.ERROR, "stopped", str(err)
        elif self.done.done():
            level, state, msg = DiagnosticStatus.OK, "finished", "duration reached"
        elif self._lagging:
            level, state, msg = (
                DiagnosticStatus.WARN,
                "running",
                "cannot keep up with the requested time_scale",
            )
        else:
            level, state, msg = DiagnosticStatus.OK, "running", "running"
        values = {
            "state": state,
            "case": self.cfg.run.case,
            "bearing": self.cfg.run.bearing.value,
            "simulated_time_s": self.stream.time,
            "time_scale_requested": self._time_scale,
            "real_time_factor_achieved": self.achieved_rtf(),
            "speed_hz": sim.omega / (2 * math.pi),
            "journal_eccentricity_ratio": sim.eccentricity,
            "journal_attitude_deg": math.degrees(sim.attitude),
            "blocks_published": self.stream.blocks_emitted,
        }
        if self.stream.scenario is not None:
            values["scenario"] = self.stream.scenario.name
            values["active_events"] = ",".join(e.name for e in self.stream.runner.active(sim.time))
        if err is not None:
            values["error_time_s"] = self.stream.stream_time(err.time)
            values["error_eccentricity_ratio"] = err.eccentricity
        arr = DiagnosticArray()
        arr.header.stamp = rc.time_msg(self.stream.time_ns)
        arr.status = [
            rc.diagnostic(
                f"{self.get_name()}: rotor model",
                self.get_fully_qualified_name(),
                level,
                msg,
                values,
            )
        ]
        self.pub_diag.publish(arr)


def main(args=None, stop=None) -> None:
    """Run a :class:`SimulatorNode` until its duration or a stop signal; exit with its code."""
    run_node(SimulatorNode, args, stop)


if __name__ == "__main__":
    main()
