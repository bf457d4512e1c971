"""Shared helpers.  Tests run from the repository root after scripts/env.sh."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

# One DDS domain per test run, so parallel runs on one machine don't hear each
# other; discovery stays on this host.
os.environ.setdefault("ROS_DOMAIN_ID", str(5 + os.getpid() % 95))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
sys.path.insert(0, str(Path(__file__).resolve().parent))


def run_cli(
    *args: str, timeout: float = 300, env: dict | None = None
) -> subprocess.CompletedProcess:
    """Run ``python -m rotor_sim ARGS`` and capture its output."""
    return subprocess.run(
        [sys.executable, "-m", "rotor_sim", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, **(env or {})},
    )


@pytest.fixture
def cli():
    return run_cli


@pytest.fixture(scope="session")
def ros_node():
    """An rclpy node living in the test process for the whole session."""
    import rclpy
    from rclpy.node import Node

    rclpy.init()
    node = Node("rotor_sim_test")
    yield node
    node.destroy_node()
    rclpy.try_shutdown()
