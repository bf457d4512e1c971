"""The simulator executable end to end, through the real ROS graph."""

from __future__ import annotations

import math
import signal
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, PointCloud2, PointField
from std_srvs.srv import Trigger

from rosgraph import NodeProcess, call, spin_until, unique_ns
from rotor_sim.output import read_samples
from rotor_sim.probe import probes_to_xy
from rotor_sim.nodes.ros_common import block_from_msg


class Collector:
    """Two subscriptions per probe topic (reliable, best effort): simulators under test use wait_for_subscribers:=2."""

    def __init__(self, node, ns: str, reliable_depth: int = 1000):
        self.node = node
        self.msgs = {
            "disc": [],
            "journal": [],
            "disc_be": [],
            "journal_be": [],
            "shaft": [],
            "diag": [],
            "clock": [],
        }
        self.subs = [
            node.create_subscription(
                PointCloud2,
                f"{ns}/probes/disc",
                self.msgs["disc"].append,
                QoSProfile(depth=reliable_depth),
            ),
            node.create_subscription(
                PointCloud2,
                f"{ns}/probes/journal",
                self.msgs["journal"].append,
                QoSProfile(depth=reliable_depth),
            ),
            node.create_subscription(
                PointCloud2,
                f"{ns}/probes/disc",
                self.msgs["disc_be"].append,
                qos_profile_sensor_data,
            ),
            node.create_subscription(
                PointCloud2,
                f"{ns}/probes/journal",
                self.msgs["journal_be"].append,
                qos_profile_sensor_data,
            ),
            node.create_subscription(JointState, f"{ns}/shaft", self.msgs["shaft"].append, 100),
            node.create_subscription(
                DiagnosticArray, "/diagnostics", self.msgs["diag"].append, 100
            ),
            node.create_subscription(Clock, "/clock", self.msgs["clock"].append, 100),
        ]

    def close(self):
        for s in self.subs:
            self.node.destroy_subscription(s)

    def diag_status(self):
        out = []
        for arr in self.msgs["diag"]:
            for st in arr.status:
                if "rotor model" in st.name:
                    out.append(st)
        return out


def param(name, value):
    v = ParameterValue()
    if isinstance(value, float):
        v.type, v.double_value = ParameterType.PARAMETER_DOUBLE, value
    elif isinstance(value, int):
        v.type, v.integer_value = ParameterType.PARAMETER_INTEGER, value
    return Parameter(name=name, value=v)


def fresh_ns():
    return unique_ns("simtest")


def test_stream_layout_rate_continuity_and_qos(ros_node):
    ns = fresh_ns()
    col = Collector(ros_node, ns)
    # both subscriptions per topic matched before the first block, so t = 0 arrives too
    with NodeProcess(
        "simulator", "-p", "case:=2", "-p", "wait_for_subscribers:=2", "-r", f"__ns:={ns}"
    ) as proc:
        assert spin_until(ros_node, lambda: len(col.msgs["disc"]) >= 1, 30), (
            proc.stop() or proc.stderr
        )
        n0, t0 = len(col.msgs["disc"]), time.monotonic()
        spin_until(ros_node, lambda: False, 3.0)
        rate = (len(col.msgs["disc"]) - n0) / (time.monotonic() - t0)
        rc = proc.stop()
    col.close()
    assert rc == 0
    # 20 blocks per simulated second at time_scale 1
    assert rate == pytest.approx(20.0, rel=0.15)
    msgs = col.msgs["disc"]
    m = msgs[0]
    assert (
        m.height == 1
        and m.width == 500
        and m.point_step == 32
        and not m.is_bigendian
        and m.is_dense
    )
    assert [(f.name, f.offset, f.datatype, f.count) for f in m.fields] == [
        ("t", 0, PointField.FLOAT64, 1),
        ("x", 8, PointField.FLOAT64, 1),
        ("y", 16, PointField.FLOAT64, 1),
        ("phase", 24, PointField.FLOAT64, 1),
    ]
    assert m.header.frame_id.endswith("disc_probes")
    blocks = [block_from_msg(x) for x in msgs]
    # every sample exactly once: stamps advance by 500 samples of 1e-4 s, t = k * 1e-4 s
    stamps = np.array([b.stamp_ns for b in blocks])
    assert stamps[0] == 0
    assert np.all(np.diff(stamps) == 50_000_000)
    for b in blocks:
        assert np.allclose(b.t, np.arange(500) * 1e-4, rtol=0, atol=1e-12)
        assert np.all((b.phase >= 0) & (b.phase < 2 * math.pi))
        assert np.all(np.isfinite(b.x)) and np.all(np.isfinite(b.y))
    # keyphasor phase: 100 Hz shaft, phase = 2 pi 100 t mod 2 pi
    allt = np.concatenate([b.times for b in blocks])
    allp = np.concatenate([b.phase for b in blocks])
    d = np.angle(np.exp(1j * (allp - 2 * math.pi * 100.0 * allt)))
    assert np.max(np.abs(d)) < 1e-9
    # journal plane too, and a best-effort subscriber gets blocks as well
    assert len(col.msgs["journal"]) >= len(msgs) - 1
    assert len(col.msgs["disc_be"]) > 0.9 * len(msgs)
    # shaft state and clock
    js = col.msgs["shaft"][-1]
    assert js.name == ["shaft"] and js.velocity[0] == pytest.approx(2 * math.pi * 100.0)
    clocks = [c.clock.sec + c.clock.nanosec * 1e-9 for c in col.msgs["clock"]]
    assert len(clocks) > 10 and np.all(np.diff(clocks) > 0)


def test_samples_equal_the_offline_command_line(ros_node, cli, tmp_path):
    ns = fresh_ns()
    col = Collector(ros_node, ns)
    with NodeProcess(
        "simulator",
        "-p",
        "case:=2",
        "-p",
        "bearing:=cavitated",
        "-p",
        "dt:=0.0001",
        "-p",
        "time_scale:=0.0",
        "-p",
        "duration:=1.0",
        "-p",
        "wait_for_subscribers:=2",
        "-r",
        f"__ns:={ns}",
    ) as proc:
        assert spin_until(
            ros_node, lambda: len(col.msgs["disc"]) >= 20 and len(col.msgs["journal"]) >= 20, 60
        ), proc.stderr
        assert proc.wait(30) == 0  # exits by itself after `duration`
    col.close()
    out = tmp_path / "ref.npz"
    r = cli(
        "simulate",
        "--case",
        "2",
        "--bearing",
        "cavitated",
        "--dt",
        "1e-4",
        "--duration",
        "1.0",
        "--sample-rate",
        "10000",
        "--out",
        str(out),
    )
    assert r.returncode == 0, r.stderr
    ref, _ = read_samples(out)
    for plane, (cx, cy) in (("disc", ("xc", "yc")), ("journal", ("xj", "yj"))):
        blocks = [block_from_msg(m) for m in col.msgs[plane]]
        t = np.concatenate([b.times for b in blocks])
        px = np.concatenate([b.x for b in blocks])
        py = np.concatenate([b.y for b in blocks])
        assert len(t) == 10000  # 1 s at 10 kHz: t = 0 ... 0.9999 s
        x, y = probes_to_xy(
            px, py, 45.0, -45.0
        )  # the default pair, 45 deg either side of vertical
        assert np.allclose(t, ref["t"][:10000], rtol=0, atol=1e-9)
        scale = np.max(np.abs(ref[cx]))
        assert np.max(np.abs(x - ref[cx][:10000])) < 1e-12 * scale
        assert np.max(np.abs(y - ref[cy][:10000])) < 1e-12 * scale


def set_params(node, ns, *params):
    client = node.create_client(SetParameters, f"{ns}/simulator/set_parameters")
    try:
        res = call(node, client, SetParameters.Request(parameters=list(params)))
    finally:
        node.destroy_client(client)
    return res.results


def test_runtime_speed_ramp_and_refusals(ros_node):
    ns = fresh_ns()
    col = Collector(ros_node, ns)
    with NodeProcess(
        "simulator", "-p", "case:=2", "-p", "time_scale:=1.0", "-r", f"__ns:={ns}"
    ) as proc:
        assert spin_until(ros_node, lambda: len(col.msgs["shaft"]) >= 2, 30), proc.stderr
        # refused: negative speed, read-only structure, bad probe noise; node keeps running
        bad = set_params(ros_node, ns, param("speed", -5.0))
        assert not bad[0].successful and "speed" in bad[0].reason
        ro = set_params(ros_node, ns, param("case", 3))
        assert not ro[0].successful and "read-only" in ro[0].reason.lower()
        noise = set_params(ros_node, ns, param("probe.noise_rms", -1e-6))
        assert not noise[0].successful and "noise_rms" in noise[0].reason
        # ramp 100 -> 110 Hz at 20 Hz/s: 0.5 s of simulated time
        ok = set_params(ros_node, ns, param("speed_ramp_rate", 20.0), param("speed", 110.0))
        assert all(r.successful for r in ok)
        spin_until(
            ros_node, lambda: col.msgs["shaft"][-1].velocity[0] >= 2 * math.pi * 110 - 1e-6, 10
        )
        spin_until(ros_node, lambda: False, 0.5)
        assert proc.proc.poll() is None
    col.close()
    js = col.msgs["shaft"]
    t = np.array([m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in js])
    hz = np.array([m.velocity[0] for m in js]) / (2 * math.pi)
    assert hz[0] == pytest.approx(100.0) and hz[-1] == pytest.approx(110.0)
    ramp = (hz > 100.0 + 1e-9) & (hz < 110.0 - 1e-9)
    assert ramp.sum() >= 5  # seen mid-ramp, not a step
    slope = np.polyfit(t[ramp], hz[ramp], 1)[0]
    assert slope == pytest.approx(20.0, rel=0.02)
    assert np.all(np.diff(hz) >= -1e-9)


@pytest.mark.parametrize(
    "args,field",
    [
        (["-p", "mass:=-1.0"], "mass"),
        (["-p", "case:=9"], "case"),
        (["-p", "bearing:=half"], "bearing"),
        (["-p", "publish_rate:=7.0"], "publish_rate"),
        (["-p", "sample_rate:=3000.0"], "sample_rate"),
        (["-p", "initial.yj:=-1.0e-4"], "eccentricity"),
        (["-p", "time_scale:=-1.0"], "time_scale"),
    ],
)
def test_bad_startup_parameter_exits_cleanly(args, field):
    proc = NodeProcess("simulator", *args)
    rc = proc.wait(60)
    assert rc == 2
    assert "Traceback" not in proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and field in lines[0], proc.stderr


def test_wall_contact_gives_error_diagnostic_no_nan_and_reset_recovers(ros_node):
    # Simulation 2 cavitated at the Table's 1e-3 s step reaches the wall at ~0.6 s.
    ns = fresh_ns()
    col = Collector(ros_node, ns)
    with NodeProcess(
        "simulator",
        "-p",
        "case:=2",
        "-p",
        "bearing:=cavitated",
        "-p",
        "time_scale:=0.0",
        "-p",
        "publish_rate:=100.0",
        "-p",
        "wait_for_subscribers:=2",
        "-r",
        f"__ns:={ns}",
    ) as proc:

        def err():
            return any(s.level == DiagnosticStatus.ERROR for s in col.diag_status())

        assert spin_until(ros_node, err, 60), proc.stderr
        spin_until(ros_node, lambda: False, 1.0)  # drain what is still in flight
        n_before = len(col.msgs["journal"])
        spin_until(ros_node, lambda: False, 1.0)
        assert len(col.msgs["journal"]) == n_before  # stopped integrating
        # 0.594 s at 100 blocks/s: the blocks before contact all arrived, the last one partial
        assert 55 <= n_before <= 60
        assert len(block_from_msg(col.msgs["journal"][-1])) < 100
        assert proc.proc.poll() is None  # stays up
        st = [s for s in col.diag_status() if s.level == DiagnosticStatus.ERROR][-1]
        vals = {kv.key: kv.value for kv in st.values}
        assert "wall" in st.message and float(vals["error_eccentricity_ratio"]) > 0.9
        client = ros_node.create_client(Trigger, f"{ns}/simulator/reset")
        res = call(ros_node, client, Trigger.Request())
        ros_node.destroy_client(client)
        assert res.success
        assert spin_until(ros_node, lambda: len(col.msgs["journal"]) > n_before + 5, 30)
    col.close()
    blocks = [block_from_msg(m) for m in col.msgs["journal"]]
    for b in blocks:
        assert np.all(np.isfinite(b.x)) and np.all(np.isfinite(b.y)) and np.all(np.isfinite(b.t))
        assert np.all(np.hypot(*probes_to_xy(b.x, b.y)) < 3.16e-5)
    stamps = [b.stamp_ns for b in blocks]
    assert np.all(np.diff(stamps) > 0)  # the clock never goes back across the reset
    # after the reset the journal restarts from its initial condition (0, -1e-6 m)
    first_after = blocks[n_before]
    x0, y0 = probes_to_xy(first_after.x[:1], first_after.y[:1])
    assert x0[0] == pytest.approx(0.0, abs=1e-15) and y0[0] == pytest.approx(-1e-6, rel=1e-9)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
@pytest.mark.parametrize("scale", ["1.0", "0.0"])
def test_signal_ends_the_node_with_exit_code_0(ros_node, sig, scale):
    # time_scale 0 keeps the node busy publishing, so the signal lands mid-callback
    ns = fresh_ns()
    col = Collector(ros_node, ns)
    proc = NodeProcess(
        "simulator", "-p", "case:=1", "-p", f"time_scale:={scale}", "-r", f"__ns:={ns}"
    )
    try:
        assert spin_until(ros_node, lambda: len(col.msgs["disc"]) >= 2, 30), proc.stderr
    finally:
        rc = proc.stop(sig)
        col.close()
    assert rc == 0, proc.stderr
    assert "Traceback" not in proc.stderr


def test_params_file_overrides_the_case(ros_node, tmp_path):
    # nested YAML as ROS writes it: initial.* and probe.* become dotted parameters
    # ("/**/simulator" matches the node in any namespace)
    pf = tmp_path / "rig.yaml"
    pf.write_text(
        "/**/simulator:\n  ros__parameters:\n    case: 3\n    speed: 20\n    initial:\n      yj: -2.0e-6\n"
        "    probe:\n      x_angle: 90.0\n      y_angle: 0.0\n"
    )
    ns = fresh_ns()
    col = Collector(ros_node, ns)
    with NodeProcess(
        "simulator",
        "--params-file",
        str(pf),
        "-p",
        "time_scale:=0.0",
        "-p",
        "duration:=0.5",
        "-p",
        "wait_for_subscribers:=2",
        "-r",
        f"__ns:={ns}",
    ) as proc:
        assert spin_until(
            ros_node, lambda: len(col.msgs["journal"]) >= 1 and len(col.msgs["shaft"]) >= 1, 60
        ), proc.stderr
        proc.wait(30)
    col.close()
    b = block_from_msg(col.msgs["journal"][0])
    # probes at 90 deg (horizontal) and 0 deg (vertical) read x and y directly: t = 0 is the initial condition
    assert b.x[0] == pytest.approx(0.0, abs=1e-18) and b.y[0] == pytest.approx(-2.0e-6, rel=1e-12)
    assert col.msgs["shaft"][0].velocity[0] == pytest.approx(2 * math.pi * 20.0)
    assert len(b) == 1000 // 20  # case 3 uncavitated: dt 1e-3 s -> 1 kHz, 20 blocks/s


@pytest.mark.parametrize(
    "frame", ["", "a", "ab", "abc", "abcd", "rotor_sim/disc_probes", "rotor_sim/journal_probes"]
)
@pytest.mark.parametrize("n", [0, 1, 3, 500])
def test_direct_block_serialization_is_what_rclpy_makes(frame, n):
    """blocks.serialize (what the simulator publishes) against rclpy's own serializer and deserializer."""
    from rclpy.serialization import deserialize_message, serialize_message

    from rotor_sim.blocks import ProbeBlock, serialize
    from rotor_sim.nodes.ros_common import block_msg

    t = np.arange(n) * 1e-4
    b = ProbeBlock(123_456_789_012, t, np.sin(t + 1), np.cos(t), np.mod(t * 7, 6.0))
    ours = serialize(b, frame)
    ref = serialize_message(block_msg(b, frame))
    assert len(ours) == len(ref)
    got, want = deserialize_message(ours, PointCloud2), deserialize_message(ref, PointCloud2)
    assert (got.header.stamp.sec, got.header.stamp.nanosec, got.header.frame_id) == (
        123,
        456_789_012,
        frame,
    )
    for f in ("height", "width", "is_bigendian", "point_step", "row_step", "is_dense"):
        assert getattr(got, f) == getattr(want, f), f
    assert [(f.name, f.offset, f.datatype, f.count) for f in got.fields] == [
        (f.name, f.offset, f.datatype, f.count) for f in want.fields
    ]
    assert bytes(got.data) == bytes(want.data)
    # and an independent CDR reader that checks the message size exactly
    from rosbags.typesys import Stores, get_typestore

    r = get_typestore(Stores.ROS2_JAZZY).deserialize_cdr(ours, "sensor_msgs/msg/PointCloud2")
    assert r.width == n and r.header.frame_id == frame and bytes(r.data) == bytes(want.data)


def test_direct_shaft_and_clock_serialization_is_what_rclpy_makes():
    """blocks.serialize_shaft / serialize_clock (what the simulator publishes) decode with rclpy
    and with rosbags (an independent CDR reader that also checks the message size exactly)."""
    from rclpy.serialization import deserialize_message
    from rosbags.typesys import Stores, get_typestore
    from rosgraph_msgs.msg import Clock

    from rotor_sim.blocks import serialize_clock, serialize_shaft

    store = get_typestore(Stores.ROS2_JAZZY)
    for stamp, angle, speed in [
        (0, 0.0, 0.0),
        (123_456_789_012, 1.25, 628.3),
        (2**40, 6.28, -1e3),
    ]:
        ours = serialize_shaft(stamp, angle, speed)
        m = deserialize_message(ours, JointState)
        assert (m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, m.header.frame_id) == (
            stamp,
            "",
        )
        assert (list(m.name), list(m.position), list(m.velocity), list(m.effort)) == (
            ["shaft"],
            [angle],
            [speed],
            [],
        )
        r = store.deserialize_cdr(ours, "sensor_msgs/msg/JointState")
        assert (
            list(r.name) == ["shaft"]
            and list(r.position) == [angle]
            and list(r.velocity) == [speed]
        )
        c = deserialize_message(serialize_clock(stamp), Clock)
        assert c.clock.sec * 10**9 + c.clock.nanosec == stamp
        rc_ = store.deserialize_cdr(serialize_clock(stamp), "rosgraph_msgs/msg/Clock")
        assert rc_.clock.sec * 10**9 + rc_.clock.nanosec == stamp
