"""Hostile input to the nodes and the rig: generated bad blocks into a live analyzer, refused start-up
input, absurd runtime values, a failing child in the rig, use_sim_time on the recorder.

Every case goes through the real executables (``ros2 run rotor_sim ...``).
"""

from __future__ import annotations

import math
import signal
import subprocess
import shutil
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from sensor_msgs.msg import PointCloud2, PointField

from mcap_bytes import verify_bag
from rosgraph import NodeProcess, call, spin_until, unique_ns
from rotor_sim.blocks import ProbeBlock
from rotor_sim.nodes import ros_common as rc

FS = 10_000.0
N = 500


def good_block(k: int, start: int = 0, period: float = 1.0 / FS) -> PointCloud2:
    """Block k of a clean 10 kHz stream of a 100 Hz orbit (stamps from ``start`` blocks)."""
    t = np.arange(N) * period
    t_abs = (start + k) * N * period + t
    x = 1e-5 * np.sin(2 * np.pi * 100 * t_abs)
    y = 1e-5 * np.cos(2 * np.pi * 100 * t_abs)
    phase = np.mod(2 * np.pi * 100 * t_abs, 2 * np.pi)
    return rc.block_msg(
        ProbeBlock(int(round((start + k) * N * period * 1e9)), t, x, y, phase), "disc"
    )


def malformed(kind: str) -> PointCloud2:
    m = good_block(0)
    if kind == "empty":
        m.width, m.row_step, m.data = 0, 0, b""
    elif kind == "nan":
        d = bytearray(m.data)
        d[8:16] = np.array([np.nan], "<f8").tobytes()
        m.data = bytes(d)
    elif kind == "point_step_0":
        m.point_step = 0
    elif kind == "point_step_small":
        m.point_step = 16  # fields at offsets 0..24 do not fit
    elif kind == "offset_huge":
        m.fields = [
            PointField(
                name=f.name,
                offset=(2**31 if f.name == "x" else f.offset),
                datatype=f.datatype,
                count=1,
            )
            for f in m.fields
        ]
    elif kind == "missing_field":
        m.fields = m.fields[:3]
    elif kind == "short_data":
        m.data = bytes(m.data)[:100]
    elif kind == "float32":
        m.fields = [
            PointField(name=f.name, offset=f.offset, datatype=PointField.FLOAT32, count=1)
            for f in m.fields
        ]
    elif kind == "ghz":  # contiguous blocks claiming a 1 ns step: 1 GHz
        m = good_block(0, period=1e-9)
    return m


def statuses(diags, ns, plane="disc"):
    return [
        s
        for a in diags
        for s in a.status
        if s.name == f"analyzer: {plane}" and s.hardware_id.startswith(ns)
    ]


def test_analyzer_survives_every_bad_block_and_reports_each(ros_node):
    ns = unique_ns("fuzz")
    diags = []
    sub = ros_node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 1000)
    pub = ros_node.create_publisher(PointCloud2, f"{ns}/probes/disc", rc.PROBE_QOS)
    an = NodeProcess(
        "analyzer",
        "-p",
        "planes:=[disc]",
        "-p",
        "speed:=100.0",
        "-p",
        "stale_timeout:=2.0",
        "-r",
        f"__ns:={ns}",
    )
    try:
        assert spin_until(ros_node, lambda: pub.get_subscription_count() > 0, 30)
        kinds = [
            "empty",
            "nan",
            "point_step_0",
            "point_step_small",
            "offset_huge",
            "missing_field",
            "short_data",
            "float32",
            "empty",
            "nan",
        ]  # severities alternate WARN/ERROR: the logger must not mind
        for kind in kinds:
            pub.publish(malformed(kind))
            spin_until(ros_node, lambda: False, 0.15)
        for k in range(30):  # a clean second and a half: analysis runs
            pub.publish(good_block(k))
            spin_until(ros_node, lambda: False, 0.02)
        assert spin_until(
            ros_node,
            lambda: any(
                s.message.startswith(("none", "subsynchronous", "oil"))
                for s in statuses(diags, ns)
            ),
            20,
        ), an.stderr
        # the source restarts at t = 0 (a looping player): detected, reported, analysed again
        seen = len(diags)
        for k in range(30):
            pub.publish(good_block(k))
            spin_until(ros_node, lambda: False, 0.02)
        assert spin_until(
            ros_node, lambda: any("restarted" in s.message for s in statuses(diags[seen:], ns)), 10
        )
        restart_at = len(diags)
        for k in range(30, 45):
            pub.publish(good_block(k))
            spin_until(ros_node, lambda: False, 0.02)
        assert spin_until(
            ros_node,
            lambda: any(
                s.message.startswith(("none", "subsynchronous", "oil"))
                for s in statuses(diags[restart_at:], ns)
            ),
            20,
        )
        # a claimed 1 GHz stream for a while: refused, memory stays bounded
        for k in range(200):
            pub.publish(malformed("ghz"))
            spin_until(ros_node, lambda: False, 0.005)
        spin_until(ros_node, lambda: False, 1.0)
        rss = rss_of_tree(an.proc.pid)
        assert rss < 400, f"analyzer RSS {rss:.0f} MB"

        # only faulty blocks for a while: the plane goes STALE, and the faults are reported beside it
        def both():
            return any(
                s.level == b"\x03" and "stream fault" in s.message
                for s in statuses(diags, ns)[-3:]
            )

        end = time.monotonic() + 10
        while not both() and time.monotonic() < end:
            pub.publish(malformed("nan"))
            spin_until(ros_node, lambda: False, 0.3)
        assert both()
        assert an.proc.poll() is None, an.stderr
    finally:
        code = an.stop()
        ros_node.destroy_subscription(sub)
        ros_node.destroy_publisher(pub)
    assert code == 0 and "Traceback" not in an.stderr, an.stderr
    text = " ".join(s.message for s in statuses(diags, ns))
    for fragment in (
        "empty block",
        "non-finite",
        "point_step 0",
        "do not fit",
        "lacks fields",
        "FLOAT64",
        "holds 100 bytes",
        "claims 1e+09 Hz",
    ):
        assert fragment in text, fragment


def rss_of_tree(pid: int) -> float:
    out = subprocess.run(
        ["ps", "-o", "rss=", "--ppid", str(pid), "-p", str(pid)], capture_output=True, text=True
    )
    return sum(int(v) for v in out.stdout.split()) / 1024.0


# -- start-up: one line, exit 2, nothing published or written ------------------------------------------
def _file(tmp_path, name, content: bytes):
    p = tmp_path / name
    p.write_bytes(content)
    return str(p)


STARTUP_CASES = [
    ("simulator", ["-p", "time_sclae:=0.0"], "did you mean 'time_scale'"),
    ("analyzer", ["-p", "windw:=2.0"], "did you mean 'window'"),
    ("recorder", ["-p", "outptu:=x"], "did you mean 'output'"),
    ("player", ["-p", "bag:=x", "-p", "rat:=2.0"], "did you mean 'rate'"),
    ("simulator", ["-p", "case"], "expected NAME:=VALUE"),
    ("simulator", ["--bogus"], "unknown --ros-args argument"),
    ("simulator", ["--params-file", "MISSING"], "no such file"),
    ("simulator", ["--params-file", "NOTYAML"], "not a YAML text file"),
    ("simulator", ["--params-file", "BINARY"], "not a YAML text file"),
    ("simulator", ["--params-file", "LIST"], "expected a mapping"),
    ("simulator", ["--params-file", "TYPO"], "did you mean 'time_scale'"),
    ("simulator", ["-p", "probe.seed:=-1"], "probe.seed"),
    ("analyzer", ["-p", "planes:=[]"], "planes"),
    ("analyzer", ["-p", "planes:=[disc,disc]"], "distinct"),
    ("recorder", ["-p", "topics:=[]"], "topics"),
    ("simulator", ["-p", "dt:=1.0e-9"], "dt"),
    ("simulator", ["-p", "dt:=1.0e-7", "-p", "publish_rate:=0.1"], "limits are"),
    ("simulator", ["-p", "probe.noise_rms:=1.0e308"], "probe.noise_rms"),
    ("simulator", ["-p", "probe.gap_offset:=1.0e308"], "probe.gap_offset"),
    ("simulator", ["-p", "probe.runout:=1.7e308"], "probe.runout"),
    ("simulator", ["-p", "speed_ramp_rate:=1.0e-300"], "speed_ramp_rate"),
    ("simulator", ["-p", "mass:=1.0e300"], "mass"),
    ("simulator", ["-p", "use_sim_time:=true"], "source of /clock"),
    ("simulator", ["-p", "case:=9"], "unknown case"),
]


@pytest.mark.parametrize(
    "exe,args,fragment", STARTUP_CASES, ids=[f"{c[0]}:{' '.join(c[1])}" for c in STARTUP_CASES]
)
def test_bad_startup_input_is_one_line_and_exit_2(tmp_path, exe, args, fragment):
    files = {
        "MISSING": str(tmp_path / "missing.yaml"),
        "NOTYAML": _file(tmp_path, "bad.yaml", b"not: [yaml"),
        "BINARY": _file(tmp_path, "bin.yaml", bytes(range(256))),
        "LIST": _file(tmp_path, "list.yaml", b"- a\n- b\n"),
        "TYPO": _file(
            tmp_path, "typo.yaml", b"simulator:\n  ros__parameters:\n    time_sclae: 0.0\n"
        ),
    }
    args = [files.get(a, a) for a in args]
    if exe == "recorder":
        args += ["-p", f"output:={tmp_path / 'bag'}"]
    p = NodeProcess(exe, *args)
    assert p.wait(60) == 2, p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and fragment in lines[0], p.stderr
    assert "Traceback" not in p.stderr + p.stdout
    assert not (tmp_path / "bag").exists()  # nothing written


# -- runtime: absurd values are refused, the node keeps running ---------------------------------------------
def double(name, value):
    return Parameter(
        name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
    )


@pytest.mark.parametrize(
    "name,value",
    [
        ("probe.noise_rms", 1e308),
        ("probe.gap_offset", 1.7e308),
        ("probe.runout", 1.7e308),
        ("speed_ramp_rate", 1e-310),
        ("speed", 1e300),
        ("viscosity", math.inf),
        ("time_scale", 1e9),
    ],
)
def test_absurd_runtime_values_are_refused(ros_node, name, value):
    ns = unique_ns("absurd")
    with NodeProcess("simulator", "-p", "time_scale:=1.0", "-r", f"__ns:={ns}") as sim:
        client = ros_node.create_client(SetParameters, f"{ns}/simulator/set_parameters")
        try:
            res = call(
                ros_node,
                client,
                SetParameters.Request(parameters=[double(name, value)]),
                timeout=30,
            )
            assert not res.results[0].successful and name.split(".")[-1] in res.results[0].reason
            # and a speed change after a refused ramp rate is an ordinary ramp/step, no overflow
            ok = call(
                ros_node,
                client,
                SetParameters.Request(parameters=[double("speed", 90.0)]),
                timeout=30,
            )
            assert ok.results[0].successful
            spin_until(ros_node, lambda: False, 1.0)
            assert sim.proc.poll() is None, sim.stderr
        finally:
            ros_node.destroy_client(client)
        assert sim.stop() == 0 and "Traceback" not in sim.stderr


# -- the rig ends when a child fails ----------------------------------------------------------------------------
def test_rig_refuses_a_non_empty_output_at_once(tmp_path):
    out = tmp_path / "full"
    out.mkdir()
    (out / "keep").write_text("x")
    t0 = time.monotonic()
    r = subprocess.run(
        [shutil.which("ros2"), "run", "rotor_sim", "rig", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2 and "not an empty directory" in r.stderr
    assert "bag in" not in r.stdout and time.monotonic() - t0 < 20
    assert (out / "keep").read_text() == "x" and len(list(out.iterdir())) == 1


def test_rig_ends_with_the_failing_childs_code(tmp_path):
    out = tmp_path / "bag"
    t0 = time.monotonic()
    r = subprocess.run(
        [
            shutil.which("ros2"),
            "run",
            "rotor_sim",
            "rig",
            "--out",
            str(out),
            "--",
            "-p",
            "dt:=1.0",
        ],
        capture_output=True,
        text=True,
        timeout=90,
    )
    assert r.returncode == 2, r.stdout + r.stderr
    assert "simulator failed (exit code 2)" in r.stderr and "dt" in r.stderr
    assert time.monotonic() - t0 < 45
    # a bag path is printed only for a bag that exists, and whatever the recorder wrote is finished
    assert ("bag in" in r.stdout) == out.is_dir()
    assert not out.exists() or verify_bag(out) == []


def test_recorder_with_sim_time_does_not_deadlock_with_a_waiting_simulator(tmp_path):
    ns = unique_ns("simtime")
    out = tmp_path / "bag"
    rec = NodeProcess(
        "recorder",
        "-p",
        f"output:={out}",
        "-p",
        "use_sim_time:=true",
        "-p",
        "topics:=[probes/*]",
        "-r",
        f"__ns:={ns}",
    )
    sim = NodeProcess(
        "simulator",
        "-p",
        "time_scale:=2.0",
        "-p",
        "duration:=3.0",
        "-p",
        "wait_for_subscribers:=1",
        "-r",
        f"__ns:={ns}",
    )
    try:
        assert sim.wait(60) == 0, sim.stderr
    finally:
        sim.stop()
        assert rec.stop(signal.SIGINT) == 0, rec.stderr
    assert verify_bag(out) == []
    from rotor_sim import bag

    info = bag.info(out)
    s = info["probe_streams"][f"{ns}/probes/disc"]
    assert s["from_s"] == 0.0 and s["gaps"] == [] and s["samples"] == 30000


def test_full_disk_stops_the_recorder_with_one_error_and_an_honest_metadata_yaml(tmp_path):
    import resource

    import mcap_bytes as mb

    ns = unique_ns("full")
    out = tmp_path / "bag"

    def small_disk():  # writes beyond 400 kB fail as on a full disk (EFBIG; SIGXFSZ is ignored by Python)
        resource.setrlimit(resource.RLIMIT_FSIZE, (400_000, 400_000))

    rec = subprocess.Popen(
        [
            shutil.which("ros2"),
            "run",
            "rotor_sim",
            "recorder",
            "--ros-args",
            "-p",
            f"output:={out}",
            "-p",
            "topics:=[probes/*]",
            "-p",
            "chunk_size:=65536",
            "-p",
            "compression:=none",
            "-r",
            f"__ns:={ns}",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=small_disk,
        start_new_session=True,
    )
    sim = NodeProcess(
        "simulator", "-p", "time_scale:=1.0", "-p", "wait_for_subscribers:=1", "-r", f"__ns:={ns}"
    )
    try:
        _, err = rec.communicate(timeout=60)  # it ends by itself: exit 1
    finally:
        sim.stop()
        if rec.poll() is None:
            rec.kill()
    assert rec.returncode == 1, err
    errors = [ln for ln in err.splitlines() if "ERROR" in ln]
    assert len(errors) == 1 and "disk full" in errors[0] and "repair" in errors[0], err
    assert "Traceback" not in err
    assert not (out / ".metadata.yaml.part").exists()
    meta = __import__("yaml").safe_load((out / "metadata.yaml").read_text())[
        "rosbag2_bagfile_information"
    ]
    held = sum(1 for _ in mb.messages(out))
    assert (
        held > 0 and meta["message_count"] == held
    )  # what the bytes hold, not what was attempted
