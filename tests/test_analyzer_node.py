"""simulator -> analyzer -> a test subscriber reading /diagnostics, through the real graph."""

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Float64, String

from rosgraph import NodeProcess, spin_until, unique_ns


def test_live_analyzer_reports_oil_whirl_then_stale(ros_node):
    ns = unique_ns("antest")
    diags, spectra, ratio, state = [], [], [], []
    subs = [
        ros_node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 100),
        ros_node.create_subscription(
            PointCloud2, f"{ns}/analysis/journal/spectrum", spectra.append, 10
        ),
        ros_node.create_subscription(
            Float64, f"{ns}/analysis/journal/sub_ratio", ratio.append, 100
        ),
        # deep: the analyzer reports 40 states per wall second at time_scale 4, and this node
        # does not spin while sim.stop() waits; a depth of 100 dropped the whirl's states
        ros_node.create_subscription(String, f"{ns}/analysis/journal/state", state.append, 10000),
    ]

    def journal_status():
        return [
            s
            for a in diags
            for s in a.status
            if s.name == "analyzer: journal" and s.hardware_id.startswith(ns)
        ]

    # spectra at every report (the default is one per second of signal), so a late match still sees some
    an = NodeProcess(
        "analyzer",
        "-p",
        "case:=2",
        "-p",
        "stale_timeout:=1.0",
        "-p",
        "spectrum_rate:=10.0",
        "-r",
        f"__ns:={ns}",
    )
    sim = NodeProcess("simulator", "-p", "case:=2", "-p", "time_scale:=4.0", "-r", f"__ns:={ns}")
    try:

        def whirl():
            return any(
                s.level == DiagnosticStatus.WARN and s.message.startswith("oil_whirl")
                for s in journal_status()
            )

        assert spin_until(ros_node, whirl, 90), an.stop() or an.stderr
        st = [s for s in journal_status() if s.message.startswith("oil_whirl")][-1]
        vals = {kv.key: kv.value for kv in st.values}
        assert float(vals["sub_ratio"]) == pytest.approx(
            0.5, abs=0.02
        )  # Sec. 3.2: whirl at half speed
        assert float(vals["speed"]) == pytest.approx(100.0, rel=1e-6)
        assert vals["sub_forward"] == "True"
        # beside the plane's status, one status per detector and the window's claims
        from rotor_sim.detectors import DETECTORS

        names = {s.name for a in diags for s in a.status if s.hardware_id.startswith(ns)}
        assert {f"analyzer: journal {d}" for d in DETECTORS + ("claims",)} <= names
        whirl_st = [s for a in diags for s in a.status if s.name == "analyzer: journal whirl"]
        assert any(s.message == "oil_whirl" for s in whirl_st)
        assert sim.stop() == 0

        def stale():
            return any(s.level == DiagnosticStatus.STALE for s in journal_status()[-3:])

        assert spin_until(ros_node, stale, 10)
        assert an.proc.poll() is None  # keeps running
    finally:
        sim.stop()
        rc = an.stop()
        for s in subs:
            ros_node.destroy_subscription(s)
    assert rc == 0
    # the state topic carried the whirl; the last state it sent depends on when the stop
    # arrived: in the first seconds the whirl settles from about 0.55 X to 0.50 X (Sec. 3.2),
    # across the edge of the oil-whirl band, so it may end on its neighbour "subsynchronous"
    assert state and any(m.data == "oil_whirl" for m in state)
    assert state[-1].data in ("oil_whirl", "subsynchronous")
    assert ratio and all(np.isfinite(r.data) for r in ratio)
    m = spectra[-1]
    assert [f.name for f in m.fields] == ["frequency", "forward", "backward", "x_power", "y_power"]
    pts = np.frombuffer(bytes(m.data), dtype="<f8").reshape(m.width, 5)
    k = int(np.argmax(pts[:, 1]))
    assert pts[k, 0] == pytest.approx(
        50.0, abs=2.5
    )  # forward peak near 0.5 X of 100 Hz (still settling at ~5 s)


def test_analyzer_bad_startup_parameter():
    p = NodeProcess("analyzer", "-p", "window:=-1.0")
    assert p.wait(60) == 2
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "window" in lines[0] and "Traceback" not in p.stderr


def test_serialized_outputs_are_what_rclpy_sends():
    """The analyzer publishes bytes from rotor_sim.msgencode: rclpy's own serialization."""
    from diagnostic_msgs.msg import KeyValue
    from rclpy.serialization import deserialize_message, serialize_message

    from rotor_sim import msgencode

    for v in (0.0, -1.5e-7, 123.456):
        assert msgencode.float64(v) == serialize_message(Float64(data=v))
    for text in ("", "abc", "oil_whirl", "subsynchronous"):
        assert msgencode.string(text) == serialize_message(String(data=text))
    from rotor_sim.nodes import ros_common as rc

    names = ("frequency", "forward", "backward", "x_power", "y_power")
    for frame in ("rotor_sim/disc_probes", "", "a", "ab", "abc"):
        for width in (0, 1, 3, 501):
            data = np.random.default_rng(width).standard_normal(width * len(names)).tobytes()
            msg = rc.float64_cloud(1_234_567_890_123, frame, names, data, width)
            got = msgencode.float64_cloud(1_234_567_890_123, frame, names, data, width)
            # the same length and message (Fast-CDR leaves its padding bytes uninitialised)
            assert len(got) == len(serialize_message(msg))
            assert deserialize_message(got, PointCloud2) == msg
    rng = np.random.default_rng(2)

    def text():
        return "".join(rng.choice(list("ab: _/.0ü"), int(rng.integers(0, 9))))

    for trial in range(50):
        statuses = [
            (
                int(rng.integers(0, 4)),
                text(),
                text(),
                text(),
                [(text(), text()) for _ in range(int(rng.integers(0, 4)))],
            )
            for _ in range(int(rng.integers(0, 6)))
        ]
        arr = DiagnosticArray()
        arr.header.stamp.sec, arr.header.stamp.nanosec = trial, 1000 * trial
        arr.status = [
            DiagnosticStatus(
                level=bytes([lv]),
                name=n,
                message=m,
                hardware_id=h,
                values=[KeyValue(key=k, value=v) for k, v in kv],
            )
            for lv, n, m, h, kv in statuses
        ]
        data = msgencode.diagnostic_array(trial * 10**9 + 1000 * trial, statuses)
        # the same length and message (Fast-CDR leaves its padding bytes uninitialised)
        assert len(data) == len(serialize_message(arr))
        assert deserialize_message(data, DiagnosticArray) == arr


def test_the_analyzer_is_spun_by_the_events_executor(ros_node):
    """Its node class asks for the EventsExecutor; the other nodes keep the default."""
    from rclpy.executors import SingleThreadedExecutor

    from rotor_sim.nodes.analyzer_node import AnalyzerNode
    from rotor_sim.nodes.base import RotorSimNode, make_executor
    from rotor_sim.nodes.simulator_node import SimulatorNode

    assert AnalyzerNode.EXECUTOR == "events"
    assert SimulatorNode.EXECUTOR == RotorSimNode.EXECUTOR == "single_threaded"
    assert isinstance(make_executor("single_threaded"), SingleThreadedExecutor)
    try:
        from rclpy.experimental import EventsExecutor  # noqa: F401 - rclpy >= 7.1.4
    except ImportError:
        assert isinstance(make_executor("events"), SingleThreadedExecutor)
    else:
        ex = make_executor("events")
        assert type(ex).__name__ == "EventsExecutor"
        ex.shutdown()
    with pytest.raises(ValueError, match="unknown executor"):
        make_executor("multi")


def test_an_output_reaches_a_subscriber_that_joins_mid_stream(ros_node):
    """Outputs are made only while someone subscribes (ros_common.LazyOutput): once a
    subscription has matched, every report reaches it, one message per report with the
    report's value (case 2 runs at 100 Hz, Table 1), as when the topic was always published."""
    from rotor_sim.nodes.analyzer_node import SCALARS, AnalyzerNode
    from rotor_sim.rig_topics import block_messages
    from rotor_sim.simulator_config import SimulatorConfig

    stream = SimulatorConfig.from_flat(2, "uncavitated", {}).make_stream()
    blocks = [dict(block_messages(stream, stream.next_block()))["disc"] for _ in range(60)]
    ns = unique_ns("lazy")
    node = AnalyzerNode(namespace=ns)
    got = []
    try:
        st = node.planes["disc"]
        speed = st.pub_scalar[SCALARS.index("speed")]
        for data in blocks[:30]:  # the first window and five reports more, nobody listening
            node._on_block("disc", data)
        assert speed.listened() == 0 and st.analyzer.reports == 6
        sub = ros_node.create_subscription(Float64, f"{ns}/analysis/disc/speed", got.append, 100)
        assert spin_until(ros_node, lambda: speed.listened() > 0, 10)
        for data in blocks[30:]:
            node._on_block("disc", data)
        node.close()  # what is queued
        assert st.analyzer.reports == 21
        assert spin_until(ros_node, lambda: len(got) >= 15, 10)
        spin_until(ros_node, lambda: False, 0.3)  # and no more than that
        assert len(got) == 15
        assert all(m.data == pytest.approx(100.0, rel=1e-6) for m in got)
        ros_node.destroy_subscription(sub)
    finally:
        node.destroy_node()
