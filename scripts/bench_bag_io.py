#!/usr/bin/env python3
"""Benchmark: ``bag info`` and ``bag repair`` on a large bag stream (memory bounded by a chunk).

Writes a bag of at least --gigabytes GB (default 1) of probe blocks (the
simulator's layout, uncompressed, 1 MiB chunks), then runs ``python -m
rotor_sim bag info`` and ``bag repair`` on it -- once intact and once with
its footer cut off (an unfinished recording) -- and reports each command's
peak RSS and wall time.  Target: peak RSS below 300 MB, whatever the size.

    python scripts/bench_bag_io.py [--gigabytes 1]
"""

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from rclpy.serialization import serialize_message

from rotor_sim.bag import BagWriter, TopicInfo, qos_dict
from rotor_sim.blocks import ProbeBlock
from rotor_sim.nodes.ros_common import block_msg

TARGET_MB = 300.0
N = 500  # samples per block, as the simulator at 10 kHz and 20 blocks/s


def write_big(out: Path, gigabytes: float) -> int:
    t = np.arange(N) * 1e-4
    template = bytearray(
        serialize_message(block_msg(ProbeBlock(0, t, np.sin(t), np.cos(t), t), "disc"))
    )
    n = int(gigabytes * 1e9 / len(template)) + 1
    with BagWriter(out, "none") as w:
        w.add_topic(
            TopicInfo("/big/probes/disc", "sensor_msgs/msg/PointCloud2", (qos_dict(depth=1000),))
        )
        for k in range(n):
            stamp = k * 50_000_000
            template[4:8] = (stamp // 10**9).to_bytes(
                4, "little"
            )  # header.stamp after the CDR header
            template[8:12] = (stamp % 10**9).to_bytes(4, "little")
            w.write("/big/probes/disc", bytes(template), 1_000_000_000 + stamp)
    return n


_WRAPPER = (
    "import resource, subprocess, sys; "
    "r = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL); "
    "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, r.returncode)"
)


def measure(*args: str) -> tuple[float, float, int]:
    """(peak RSS MB, wall s, exit code) of ``python -m rotor_sim ARGS`` in a fresh wrapper."""
    t0 = time.monotonic()
    r = subprocess.run(
        [sys.executable, "-c", _WRAPPER, sys.executable, "-m", "rotor_sim", *args],
        capture_output=True,
        text=True,
        check=True,
    )
    wall = time.monotonic() - t0
    kb, code = map(int, r.stdout.split())
    return kb / 1024.0, wall, code


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gigabytes", type=float, default=1.0)
    a = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="rotor_sim_bagio_"))
    try:
        src = work / "big"
        n = write_big(src, a.gigabytes)
        size = sum(f.stat().st_size for f in src.glob("*.mcap"))
        print(f"bag of {n} blocks, {size / 1e9:.2f} GB")
        ok = True
        rows = [
            ("info (intact)", ("bag", "info", str(src))),
            ("repair (intact)", ("bag", "repair", str(src), "--out", str(work / "fixed1"))),
        ]
        for label, args in rows:
            peak, wall, code = measure(*args)
            ok &= peak < TARGET_MB and code == 0
            print(f"{label:18s} peak RSS {peak:6.1f} MB, {wall:5.1f} s, exit {code}")
        shutil.rmtree(work / "fixed1")
        f = next(src.glob("*.mcap"))
        with open(f, "r+b") as fh:
            fh.truncate(
                f.stat().st_size - 4096
            )  # footer, summary and the end of the data: unfinished
        os.remove(src / "metadata.yaml")
        for label, args in [
            ("info (unfinished)", ("bag", "info", str(src))),
            ("repair (unfinished)", ("bag", "repair", str(src), "--out", str(work / "fixed2"))),
        ]:
            peak, wall, code = measure(*args)
            ok &= peak < TARGET_MB and code == (1 if "info" in label else 0)
            print(f"{label:18s} peak RSS {peak:6.1f} MB, {wall:5.1f} s, exit {code}")
        print(f"bag io: {'ok' if ok else 'FAIL'} (target: peak RSS < {TARGET_MB:g} MB)")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
