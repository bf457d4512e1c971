#!/usr/bin/env python3
"""Benchmark: a long recording of the default rig; memory of every process, recorder CPU, bag size.

Simulator (case 2, 10 kHz, time_scale 1), analyzer and recorder (default
topics, zstd) run for --minutes simulated minutes (default 10).  The RSS of
each process is sampled every --every seconds; its growth is the slope of a
least-squares line through the samples after the first minute (start-up,
JIT and DDS discovery settle there).  Target: every process flat, at most
0.5 MB/min.  Also printed: the recorder's CPU share and the bag's size per
minute, and whether the bag is intact with every block.

    python scripts/bench_soak.py [--minutes 10] [--every 5]
"""

import argparse
import shutil
import signal
import tempfile
import time
from pathlib import Path

import numpy as np
from benchlib import bench_env, cpu_seconds, ros2_run

from rotor_sim import bag

TARGET_MB_PER_MIN = 0.5


def rss_mb(pid: int) -> float:
    with open(f"/proc/{pid}/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--every", type=float, default=5.0)
    a = ap.parse_args()
    bench_env()
    work = Path(tempfile.mkdtemp(prefix="rotor_sim_soak_"))
    out = work / "bag"
    ns = "__ns:=/soak"
    procs = {
        "recorder": ros2_run("recorder", "-p", f"output:={out}", "-r", ns),
        "analyzer": ros2_run("analyzer", "-p", "case:=2", "-r", ns),
    }
    time.sleep(1.0)
    procs["simulator"] = ros2_run(
        "simulator",
        "-p",
        "case:=2",
        "-p",
        "time_scale:=1.0",
        "-p",
        f"duration:={a.minutes * 60}",
        "-p",
        "wait_for_subscribers:=2",
        "-r",
        ns,
    )
    samples: dict[str, list[tuple[float, float]]] = {n: [] for n in procs}
    t0 = time.monotonic()
    c0 = cpu_seconds(procs["recorder"].pid)
    try:
        while procs["simulator"].poll() is None:
            now = (time.monotonic() - t0) / 60.0
            for name, p in procs.items():
                try:
                    samples[name].append((now, rss_mb(p.pid)))
                except OSError:
                    pass
            time.sleep(a.every)
        t1 = time.monotonic()
        c1 = cpu_seconds(procs["recorder"].pid)
        time.sleep(1.0)
        for name in ("analyzer", "recorder"):
            procs[name].send_signal(signal.SIGINT)
        for p in procs.values():
            p.wait(timeout=60)
        info = bag.info(out)
        size = sum(f.stat().st_size for f in out.glob("*.mcap"))
        ok = True
        for name, pts in samples.items():
            arr = np.array([pt for pt in pts if pt[0] >= 1.0])
            slope = float(np.polyfit(arr[:, 0], arr[:, 1], 1)[0]) if len(arr) > 2 else float("nan")
            flat = abs(slope) <= TARGET_MB_PER_MIN
            ok &= flat
            print(
                f"{name:9s} RSS {pts[0][1]:6.1f} -> {pts[-1][1]:6.1f} MB over {pts[-1][0]:.1f} "
                f"min; growth after the first minute {slope:+.3f} MB/min (target <= "
                f"{TARGET_MB_PER_MIN}) {'ok' if flat else 'FAIL'}"
            )
        expect = int(round(a.minutes * 60 * 20))
        got = {
            p: info["topics"].get(f"/soak/probes/{p}", {}).get("count", 0)
            for p in ("disc", "journal")
        }
        print(
            f"recorder CPU {100 * (c1 - c0) / (t1 - t0):.1f} % of one core; default recording "
            f"{size / a.minutes / 1e6:.1f} MB per simulated minute ({len(info['topics'])} "
            f"topics); blocks {got['disc']}+{got['journal']} of {expect}+{expect}; bag intact: "
            f"{info['integrity']['ok']}"
        )
        ok &= info["integrity"]["ok"] and all(v == expect for v in got.values())
        print("soak: ok" if ok else "soak: FAIL")
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
