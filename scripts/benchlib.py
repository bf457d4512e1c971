"""Helpers shared by the benchmark scripts (run from the environment of scripts/env.sh)."""

from __future__ import annotations

import os
import shutil
import subprocess


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process so far, s (from /proc)."""
    with open(f"/proc/{pid}/stat") as fh:
        fields = fh.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def ros2_run(exe: str, *ros_args: str) -> subprocess.Popen:
    """``ros2 run rotor_sim EXE --ros-args ...`` with its output kept quiet."""
    return subprocess.Popen(
        [shutil.which("ros2"), "run", "rotor_sim", exe, "--ros-args", *ros_args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )


def bench_env() -> None:
    os.environ.setdefault("ROS_DOMAIN_ID", "100")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
