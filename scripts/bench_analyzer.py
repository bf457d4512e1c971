#!/usr/bin/env python3
"""Benchmark: CPU of the analyzer node (issue 4 target).

The simulator streams case 2 at 10 kHz in real time (both probe planes); the
analyzer runs a 1 s window at 10 updates per second on both planes.  Target:
the analyzer uses at most 3 % of one core (the median of --repeats runs), with nobody
subscribed to its outputs (it makes only what someone subscribes to).  --recorder adds a
recorder of the default topics (every feature, state and detections topic of the analyzer but
its spectra): the analyzer's share when all of that is published.

    python scripts/bench_analyzer.py [--seconds 20] [--repeats 3] [--recorder]
"""

import argparse
import os
import signal
import shutil
import statistics
import tempfile
import time

from benchlib import bench_env, cpu_seconds, ros2_run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--recorder", action="store_true", help="record the default topics too")
    a = ap.parse_args()
    bench_env()
    shares, loads = [], []
    for _ in range(a.repeats):
        an = ros2_run(
            "analyzer",
            "-p",
            "case:=2",
            "-p",
            "window:=1.0",
            "-p",
            "update_rate:=10.0",
            "-r",
            "__ns:=/bench",
        )
        rec, out = None, None
        if a.recorder:
            out = tempfile.mkdtemp(prefix="bench_analyzer-")
            rec = ros2_run("recorder", "-p", f"output:={out}/bag", "-r", "__ns:=/bench")
        sim = ros2_run("simulator", "-p", "case:=2", "-p", "time_scale:=1.0", "-r", "__ns:=/bench")
        time.sleep(6.0)  # start-up and the first full window excluded
        c0, t0 = cpu_seconds(an.pid), time.monotonic()
        time.sleep(a.seconds)
        c1, t1 = cpu_seconds(an.pid), time.monotonic()
        procs = [p for p in (sim, an, rec) if p is not None]
        for p in procs:
            p.send_signal(signal.SIGINT)
        for p in procs:
            p.wait(timeout=30)
        if out:
            shutil.rmtree(out, ignore_errors=True)
        shares.append((c1 - c0) / (t1 - t0))
        # the machine's load beside each figure: other work on these cores inflates it
        loads.append(os.getloadavg()[0])
    share = statistics.median(shares)
    runs = ", ".join(f"{100 * x:.1f} (load {ld:.2f})" for x, ld in zip(shares, loads))
    print(
        f"analyzer: 2 planes x 10 kHz, 1 s window, 10 updates/s"
        f"{', outputs recorded' if a.recorder else ''}: CPU {100 * share:.1f} % of one "
        f"core, median of {a.repeats} runs of {a.seconds:g} s ({runs}"
        + ("; the target is for no subscribers)" if a.recorder else "; target <= 3 %) ")
        + ("" if a.recorder else "ok" if share <= 0.03 else "FAIL")
    )
    raise SystemExit(0 if a.recorder or share <= 0.03 else 1)


if __name__ == "__main__":
    main()
