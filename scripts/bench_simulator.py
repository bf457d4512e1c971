#!/usr/bin/env python3
"""Benchmark of the simulator node through the real ROS graph (issue 3 targets).

1. time_scale 0, case 2, 10 kHz, both probe planes, one subscriber (another
   process, reliable KEEP_ALL, taking the serialized messages as a recorder
   does) that must receive every block: simulated seconds per wall second,
   target >= 200 (median of --repeats runs).
2. time_scale 1, same stream: CPU of the simulator process, target <= 10 % of
   one core.

Run inside the environment (source scripts/env.sh):
    python scripts/bench_simulator.py [--sim-seconds 60] [--cpu-seconds 20]
"""

from __future__ import annotations

import argparse
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time

from benchlib import bench_env, cpu_seconds, ros2_run

SUBSCRIBER = r"""
import sys, time, struct, rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile, HistoryPolicy, ReliabilityPolicy
from rclpy.task import Future
from sensor_msgs.msg import PointCloud2
# rclpy's EventsExecutor (dispatch in C++): the Python executor costs ~100 us per message, which
# at 200x real time (8000 blocks/s) is a whole core of this 2-core machine, taken from the
# simulator being measured.  Where it is missing, the Python one.
try:
    from rclpy.experimental import EventsExecutor as Executor
except ImportError:
    from rclpy.executors import SingleThreadedExecutor as Executor
ns, expect = sys.argv[1], int(sys.argv[2])
rclpy.init()
n = Node('bench_sub')
qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
seen = {'disc': [], 'journal': []}
first = [None]
done = Future()
def cb(plane):
    # raw CDR, as a recorder takes it: 4-byte encapsulation header, then header.stamp
    def f(m):
        if first[0] is None:
            first[0] = time.monotonic()
        sec, nsec = struct.unpack_from('<iI', m, 4)
        seen[plane].append(sec * 10**9 + nsec)
        if len(seen[plane]) >= expect and min(len(v) for v in seen.values()) >= expect:
            done.set_result(True)
    return f
for p in seen:
    n.create_subscription(PointCloud2, ns + '/probes/' + p, cb(p), qos, raw=True)
ex = Executor()
ex.add_node(n)
print('ready', flush=True)
try:
    ex.spin_until_future_complete(done, timeout_sec=600)
except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
    pass
if first[0] is None:
    first[0] = time.monotonic()
last = time.monotonic()
gaps = sum(1 for v in seen.values() for a, b in zip(v, v[1:]) if b - a != 50_000_000)
print(len(seen['disc']), len(seen['journal']), gaps, last - first[0], flush=True)
"""


def simulator(*args: str) -> subprocess.Popen:
    return ros2_run("simulator", *args)


#: --with-scenario: the same stream (case 2, 10 kHz) while a scenario is active all the time: a
#: drifting unbalance (a parameter update every 10 ms) and spiking, noisy probes.
SCENARIO = """
case: 2
bearing: uncavitated
duration: {duration}
probe: {{noise_rms: 1.0e-7}}
events:
  - {{name: fouling, kind: drift, at: 0.0, end: {duration}, fault: unbalance, param: unbalance,
     to: 1.5e-3}}
  - {{name: spikes, kind: sensor, at: 0.0, sensor: spike, plane: both, rate: 5.0,
     amplitude: 1.0e-5}}
"""


def scenario_args(duration: float, enabled: bool) -> list[str]:
    """Simulator arguments for the case-2 stream, with the benchmark scenario if enabled."""
    if not enabled:
        return ["-p", "case:=2"]
    fd, path = tempfile.mkstemp(suffix=".yaml", prefix="bench_scenario_")
    with os.fdopen(fd, "w") as fh:
        fh.write(SCENARIO.format(duration=duration))
    return ["-p", f"scenario:={path}"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim-seconds", type=float, default=60.0)
    ap.add_argument("--cpu-seconds", type=float, default=20.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument(
        "--with-scenario",
        action="store_true",
        help="run with a scenario active (a drifting unbalance, spiking noisy probes)",
    )
    a = ap.parse_args()
    bench_env()

    # 1. as fast as possible, every block received; the median of --repeats runs
    expect = int(round(a.sim_seconds * 20))
    rtfs, complete = [], True
    for _ in range(a.repeats):
        sub = subprocess.Popen(
            [sys.executable, "-c", SUBSCRIBER, "/bench", str(expect)],
            stdout=subprocess.PIPE,
            text=True,
        )
        assert sub.stdout.readline().strip() == "ready"
        time.sleep(1.0)
        sim = simulator(
            *scenario_args(a.sim_seconds, a.with_scenario),
            "-p",
            "time_scale:=0.0",
            "-p",
            f"duration:={a.sim_seconds}",
            "-p",
            "wait_for_subscribers:=1",
            "-r",
            "__ns:=/bench",
        )
        # wall time counts from the first block the subscriber receives to the last
        n_disc, n_journal, gaps, wall = sub.stdout.readline().split()
        sub.wait()
        sim.wait(timeout=60)
        rtfs.append(a.sim_seconds / float(wall))
        complete &= int(n_disc) == expect and int(n_journal) == expect and int(gaps) == 0
    rtf = statistics.median(rtfs)
    print(
        f"time_scale 0: {a.sim_seconds:g} s simulated, median of {a.repeats} runs "
        f"{rtf:.1f} x real time (runs: {', '.join(f'{r:.0f}' for r in rtfs)}; target >= 200); "
        f"every block received, no gap: {complete} {'ok' if rtf >= 200 and complete else 'FAIL'}"
    )

    # 2. real time: CPU share of the simulator, with the same subscriber attached
    sub = subprocess.Popen(
        [sys.executable, "-c", SUBSCRIBER, "/bench", str(10**9)], stdout=subprocess.PIPE, text=True
    )
    assert sub.stdout.readline().strip() == "ready"
    sim = simulator(
        *scenario_args(1e6, a.with_scenario), "-p", "time_scale:=1.0", "-r", "__ns:=/bench"
    )
    time.sleep(5.0)  # start-up (imports, JIT cache) excluded
    c0, t0 = cpu_seconds(sim.pid), time.monotonic()
    time.sleep(a.cpu_seconds)
    c1, t1 = cpu_seconds(sim.pid), time.monotonic()
    sim.send_signal(signal.SIGINT)
    sim.wait(timeout=30)
    sub.kill()
    share = (c1 - c0) / (t1 - t0)
    print(
        f"time_scale 1: simulator CPU {100 * share:.1f} % of one core over {t1 - t0:.0f} s "
        f"(target <= 10 %) {'ok' if share <= 0.10 else 'FAIL'}"
    )


if __name__ == "__main__":
    main()
