#!/usr/bin/env python3
"""Benchmark: the recorder on the default stream (issue 5 targets).

Case 2 at 10 kHz, both probe planes, time_scale 1, for --minutes simulated
minutes (default 10) with zstd: the recorder's CPU (target <= 15 % of one
core) and whether every block is in the bag; then --size-minutes (default 1)
with each compression for the bag size per minute.

    python scripts/bench_recorder.py [--minutes 10] [--size-minutes 1]
"""

import argparse
import shutil
import signal
import tempfile
import time
from pathlib import Path

from benchlib import bench_env, cpu_seconds, ros2_run

from rotor_sim import bag


def record(minutes: float, compression: str, workdir: Path) -> tuple[float, dict, int]:
    out = workdir / f"bag_{compression}"
    rec = ros2_run(
        "recorder",
        "-p",
        f"output:={out}",
        "-p",
        f"compression:={compression}",
        "-r",
        "__ns:=/bench",
    )
    time.sleep(1.0)
    sim = ros2_run(
        "simulator",
        "-p",
        "case:=2",
        "-p",
        "time_scale:=1.0",
        "-p",
        f"duration:={minutes * 60}",
        "-p",
        "wait_for_subscribers:=1",
        "-r",
        "__ns:=/bench",
    )
    c0 = cpu_seconds(rec.pid)
    t0 = time.monotonic()
    sim.wait()
    time.sleep(1.0)
    c1, t1 = cpu_seconds(rec.pid), time.monotonic()
    rec.send_signal(signal.SIGINT)
    rec.wait(timeout=60)
    size = sum(f.stat().st_size for f in out.glob("*.mcap"))
    return (c1 - c0) / (t1 - t0), bag.info(out), size


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--size-minutes", type=float, default=1.0)
    a = ap.parse_args()
    bench_env()
    work = Path(tempfile.mkdtemp(prefix="rotor_sim_bench_"))
    try:
        share, info, size = record(a.minutes, "zstd", work)
        expect = int(round(a.minutes * 60 * 20))
        got = {
            p: info["topics"].get(f"/bench/probes/{p}", {}).get("count", 0)
            for p in ("disc", "journal")
        }
        gaps = sum(len(s["gaps"]) for s in info["probe_streams"].values())
        ok = share <= 0.15 and all(v == expect for v in got.values()) and gaps == 0
        print(
            f"recorder, {a.minutes:g} simulated min at time_scale 1: CPU {100 * share:.1f} % of "
            f"one core (target <= 15 %); blocks {got['disc']}+{got['journal']} of "
            f"{expect}+{expect}, gaps {gaps}; zstd {size / a.minutes / 1e6:.1f} MB/min "
            f"{'ok' if ok else 'FAIL'}"
        )
        for comp in ("lz4", "none"):
            _, _, size = record(a.size_minutes, comp, work)
            print(f"bag size with {comp}: {size / a.size_minutes / 1e6:.1f} MB per minute")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
