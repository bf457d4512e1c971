"""Helpers for end-to-end tests through the real ROS graph."""

from __future__ import annotations

import itertools
import os
import shutil
import signal
import subprocess
import time
from typing import Callable

import rclpy
from rclpy.node import Node


_NS_COUNTER = itertools.count()


def unique_ns(prefix: str) -> str:
    """A namespace no other test (or earlier run on this host) uses: ``/<prefix><n>_<ms>``."""
    return f"/{prefix}{next(_NS_COUNTER)}_{int(time.time() * 1000) % 100000}"


def ros_env() -> dict:
    return dict(os.environ)


class NodeProcess:
    """Start an executable as a user would (``ros2 run rotor_sim EXE --ros-args ...``)."""

    def __init__(
        self, exe: str, *ros_args: str, pkg: str = "rotor_sim", extra: tuple = ()
    ) -> None:
        ros2 = shutil.which("ros2")
        assert ros2, "ros2 (real or the setup's run-only shim) must be on PATH"
        self.argv = [ros2, "run", pkg, exe, *extra]
        if ros_args:
            self.argv += ["--ros-args", *ros_args]
        self.proc = subprocess.Popen(
            self.argv,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=ros_env(),
            start_new_session=True,
        )
        self.stdout = ""
        self.stderr = ""

    def stop(self, sig: int = signal.SIGINT, timeout: float = 20.0) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            out, err = self.proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            out, err = self.proc.communicate()
        self.stdout += out or ""
        self.stderr += err or ""
        return self.proc.returncode

    def wait(self, timeout: float = 60.0) -> int:
        try:
            out, err = self.proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            return self.stop()
        self.stdout += out or ""
        self.stderr += err or ""
        return self.proc.returncode

    def __enter__(self) -> "NodeProcess":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def spin_until(node: Node, cond: Callable[[], bool], timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        rclpy.spin_once(node, timeout_sec=0.05)
    return cond()


def call(node: Node, client, request, timeout: float = 10.0):
    assert client.wait_for_service(timeout_sec=timeout), f"service {client.srv_name} not available"
    fut = client.call_async(request)
    rclpy.spin_until_future_complete(node, fut, timeout_sec=timeout)
    assert fut.done(), f"no reply from {client.srv_name}"
    return fut.result()
