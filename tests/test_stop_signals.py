"""Stops the way users make them, under CPU load, repeated; every bag checked from its bytes.

* Ctrl-C in a terminal: SIGINT to the whole foreground process group, pressed twice;
* ``timeout -s INT``: timeout(1) signals its child, then its whole group;
* SIGTERM from a service manager: to the main process, or (systemd's
  control-group mode) to every process of the service;
* the same three to ``python -m rotor_sim dataset`` with one and two worker processes,
  after which the same command finishes the corpus to the bytes of an uninterrupted run.

Two busy loops keep both cores loaded throughout (a loaded workstation):
that is what opened the races this guards against (a KeyboardInterrupt inside
MCAP chunk finalisation, inside ``close()``, inside ``destroy_node``).  Bags
are verified by :mod:`mcap_bytes`, an independent reading of the MCAP
specification, and the probe streams by decoding every block with rclpy.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import PointCloud2

from mcap_bytes import messages, verify_bag

#: Each stop kind is repeated this many times (a rare race shows up within a few).
REPEATS = int(os.environ.get("ROTOR_SIM_STOP_REPEATS", "3"))
BAD_OUTPUT = (
    "Traceback",
    "KeyboardInterrupt",
    "publisher's context is invalid",
    "Segmentation",
    "core dumped",
)


@pytest.fixture(scope="module")
def cpu_load():
    """Two CPU-bound loops beside the test, as on a busy workstation."""
    loops = [
        subprocess.Popen(["sh", "-c", "while :; do :; done"], start_new_session=True)
        for _ in range(2)
    ]
    yield
    for p in loops:
        os.killpg(p.pid, signal.SIGKILL)
        p.wait()


class Run:
    """An executable started the way a user starts it, in its own process group (a terminal's job)."""

    def __init__(self, argv: list[str], log: Path) -> None:
        self.log = log
        self._fh = open(log, "w")
        self.proc = subprocess.Popen(
            argv, stdout=self._fh, stderr=subprocess.STDOUT, start_new_session=True
        )

    @property
    def output(self) -> str:
        return self.log.read_text(errors="replace")

    def wait_for(self, text: str, timeout: float = 60.0) -> None:
        end = time.monotonic() + timeout
        while text not in self.output:
            assert self.proc.poll() is None, (
                f"exited {self.proc.returncode} before {text!r}:\n{self.output[-3000:]}"
            )
            assert time.monotonic() < end, (
                f"no {text!r} within {timeout} s:\n{self.output[-3000:]}"
            )
            time.sleep(0.1)

    def finish(self, timeout: float = 40.0) -> int:
        try:
            code = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait()
            pytest.fail(f"did not exit within {timeout} s after the stop:\n{self.output[-3000:]}")
        self._fh.close()
        return code

    def group_pids(self) -> list[int]:
        """Every process started under this run (the rig's children live in their own groups)."""
        out = subprocess.run(
            ["ps", "-e", "-o", "pid=,ppid="], capture_output=True, text=True
        ).stdout
        children: dict[int, list[int]] = {}
        for line in out.splitlines():
            pid, ppid = map(int, line.split())
            children.setdefault(ppid, []).append(pid)
        todo, found = [self.proc.pid], []
        while todo:
            p = todo.pop()
            found.append(p)
            todo.extend(children.get(p, []))
        return found


def ros2() -> str:
    exe = shutil.which("ros2")
    assert exe, "ros2 (real or the setup's run-only shim) must be on PATH"
    return exe


def check_bag(out: Path, *, complete_tail: bool = True) -> dict[str, int]:
    """The bag is perfect from its bytes; probe streams start at 0 and have no gap; blocks per plane."""
    assert verify_bag(out) == []
    last: dict[str, int] = {}
    blocks: dict[str, int] = {}
    for topic, _log_time, data in messages(out):
        if not topic.endswith(("/probes/disc", "/probes/journal")):
            continue
        m = deserialize_message(data, PointCloud2)
        start = m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
        if topic not in last:
            assert start == 0, f"{topic} starts at {start} ns, not 0"
        else:
            assert start == last[topic], (
                f"{topic}: a gap or repeat at {start} ns (expected {last[topic]})"
            )
        last[topic] = start + m.width * 100_000  # 10 kHz samples
        blocks[topic] = blocks.get(topic, 0) + 1
    assert set(blocks) == {"/probes/disc", "/probes/journal"}, blocks
    assert min(blocks.values()) >= 10, blocks  # at least half a second of data
    if complete_tail:
        # the simulator waited for the recorder's acknowledgements: both planes end on the same block
        assert blocks["/probes/disc"] == blocks["/probes/journal"], blocks
    return blocks


def start_rig(tmp_path: Path, k: int, argv_prefix: list[str] | None = None) -> tuple[Run, Path]:
    out = tmp_path / f"bag{k}"
    run = Run(
        [*(argv_prefix or []), ros2(), "run", "rotor_sim", "rig", "--out", str(out)],
        tmp_path / f"rig{k}.log",
    )
    return run, out


def assert_clean(run: Run, code: int) -> None:
    text = run.output
    assert code == 0, f"exit code {code}:\n{text[-4000:]}"
    for bad in BAD_OUTPUT:
        assert bad not in text, f"{bad!r} in the output:\n{text[-4000:]}"


@pytest.mark.parametrize("k", range(REPEATS))
def test_ctrl_c_twice_to_the_foreground_group(cpu_load, tmp_path, k):
    run, out = start_rig(tmp_path, k)
    run.wait_for("on the probe topics: starting")
    time.sleep(2.0 + 0.37 * k)
    os.killpg(run.proc.pid, signal.SIGINT)
    time.sleep(0.2 + 0.1 * k)
    os.killpg(run.proc.pid, signal.SIGINT)  # the impatient second press
    assert_clean(run, run.finish())
    assert "rig: bag in" in run.output
    check_bag(out)


@pytest.mark.parametrize("k", range(REPEATS))
def test_timeout_signals_child_then_group(cpu_load, tmp_path, k):
    # --preserve-status: exit with the rig's own code (plain timeout(1) reports 124 for any timed-out command)
    # the rig must be streaming when timeout(1) fires: under the two busy loops its three nodes
    # take 7-8 s to start (measured), and once more than 12 s (a cold compiled-code cache)
    run, out = start_rig(
        tmp_path, k, ["timeout", "--preserve-status", "-s", "INT", str(16 + 0.4 * k)]
    )
    assert_clean(run, run.finish(60))
    check_bag(out)


@pytest.mark.parametrize("k", range(REPEATS))
def test_sigterm_from_a_service_manager(cpu_load, tmp_path, k):
    run, out = start_rig(tmp_path, k)
    run.wait_for("on the probe topics: starting")
    time.sleep(2.0 + 0.29 * k)
    if k % 2 == 0:
        run.proc.send_signal(signal.SIGTERM)  # a container stop: the main process only
        assert_clean(run, run.finish())
        check_bag(out)
    else:
        for (
            pid
        ) in run.group_pids():  # systemd KillMode=control-group: every process of the service
            try:
                os.kill(pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        assert_clean(run, run.finish())
        # every node got its own SIGTERM as well as the rig's: nothing waits, nothing is corrupted
        check_bag(out, complete_tail=False)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
@pytest.mark.parametrize(
    "exe,args",
    [
        ("simulator", ["-p", "time_scale:=1.0"]),
        ("analyzer", []),
        ("recorder", []),
    ],
)
def test_each_node_stops_cleanly_and_quickly(cpu_load, tmp_path, exe, args, sig):
    if exe == "recorder":
        args = ["-p", f"output:={tmp_path / 'rec'}"]
    run = Run([ros2(), "run", "rotor_sim", exe, "--ros-args", *args], tmp_path / f"{exe}.log")
    time.sleep(3.0)
    t0 = time.monotonic()
    os.killpg(run.proc.pid, sig)
    os.killpg(run.proc.pid, sig)  # twice, straight after: changes nothing
    code = run.finish(20)
    assert_clean(run, code)
    assert time.monotonic() - t0 < 8.0, f"{exe} took {time.monotonic() - t0:.1f} s to stop"
    if exe == "recorder":
        assert verify_bag(tmp_path / "rec") == []


def test_signal_during_start_up_is_a_clean_stop(cpu_load, tmp_path):
    # from 0.15 s on, the shim has blocked the stop signals (before that: the interpreter is starting)
    for k, delay in enumerate((0.15, 0.3, 0.6, 1.0, 1.5)):
        run = Run([ros2(), "run", "rotor_sim", "simulator"], tmp_path / f"early{k}.log")
        time.sleep(delay)
        os.killpg(run.proc.pid, signal.SIGINT)
        assert_clean(run, run.finish(30))


# one run each: SIGINT every 2 ms over the whole exit meets the window every time (all eight runs
# of the first version of this test failed before the fix)
@pytest.mark.parametrize("k", range(1))
@pytest.mark.parametrize(
    "exe,args",
    [
        ("simulator", ["--ros-args", "-p", "time_scale:=1.0"]),
        ("analyzer", []),
        ("recorder", []),
        ("rig", ["--no-record"]),
    ],
)
def test_signals_while_the_process_exits_change_nothing(cpu_load, tmp_path, exe, args, k):
    # The rig stops a node with SIGINT that may already be exiting from its own SIGTERM (systemd's
    # control-group stop): a signal while the interpreter finalises, when CPython has put the
    # default handlers back, used to kill the finished node (exit -2).  Here SIGINT arrives every
    # 2 ms from the SIGTERM until the process is gone, so every moment of the exit gets one.
    if exe == "recorder":
        args = ["--ros-args", "-p", f"output:={tmp_path / 'rec'}"]
    run = Run([ros2(), "run", "rotor_sim", exe, *args], tmp_path / f"{exe}{k}.log")
    time.sleep(4.0 + 0.5 * k)
    run.proc.send_signal(signal.SIGTERM)
    end = time.monotonic() + 20.0
    while run.proc.poll() is None and time.monotonic() < end:
        try:
            os.kill(run.proc.pid, signal.SIGINT)
        except ProcessLookupError:
            break
        time.sleep(0.002)
    assert_clean(run, run.finish(20))
    if exe == "recorder":
        assert verify_bag(tmp_path / "rec") == []


# -- python -m rotor_sim dataset: the long multi-process command ------------------------------
STOP_CORPUS = {
    "name": "stop",
    "seed": 9,
    "groups": [
        {
            "name": "healthy",
            "count": 10,
            "template": {"case": 4, "bearing": "cavitated", "duration": 20.0, "events": []},
            "draw": {"overrides.speed": {"uniform": [28.0, 34.0]}},
        }
    ],
}


@pytest.fixture(scope="module")
def stop_corpus(tmp_path_factory) -> tuple[Path, dict[str, bytes]]:
    """The spec file, and the corpus it makes in one uninterrupted run (every file's bytes)."""
    from rotor_sim import dataset

    d = tmp_path_factory.mktemp("stop_corpus")
    spec = d / "stop.yaml"
    spec.write_text(yaml.safe_dump(STOP_CORPUS, sort_keys=False), encoding="utf-8")
    dataset.generate(dataset.load_spec(spec), d / "whole", jobs=1)
    return spec, _tree(d / "whole")


def _tree(d: Path) -> dict[str, bytes]:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


@pytest.mark.parametrize("jobs", [1, 2])
@pytest.mark.parametrize("how", ["ctrl_c_twice", "sigterm_main", "sigterm_every_process"])
def test_dataset_stops_cleanly_then_resumes(cpu_load, stop_corpus, tmp_path, jobs, how):
    spec, whole = stop_corpus
    out = tmp_path / "corpus"
    run = Run(
        [sys.executable, "-m", "rotor_sim", "dataset", str(spec), "--out", str(out)]
        + ["--jobs", str(jobs)],
        tmp_path / "dataset.log",
    )
    end = time.monotonic() + 60
    while not (out / "items").is_dir() or not any((out / "items").iterdir()):
        assert run.proc.poll() is None, run.output[-3000:]
        assert time.monotonic() < end, run.output[-3000:]
        time.sleep(0.02)
    time.sleep(0.1 * jobs)  # items in flight, a worker mid-bag
    sig = signal.SIGTERM
    if how == "ctrl_c_twice":
        sig = signal.SIGINT
        os.killpg(run.proc.pid, sig)
        time.sleep(0.05)
        os.killpg(run.proc.pid, sig)
    elif how == "sigterm_main":
        run.proc.send_signal(sig)
    else:
        pids = run.group_pids()
        for pid in pids:
            try:
                os.kill(pid, sig)
            except ProcessLookupError:
                pass
    code = run.finish(30)
    text = run.output
    assert code == 128 + sig, f"exit {code}:\n{text[-3000:]}"
    assert f"stopped by {sig.name}" in text and "Traceback" not in text, text[-3000:]
    left = subprocess.run(
        ["pgrep", "-s", str(run.proc.pid)], capture_output=True, text=True
    ).stdout.split()
    assert left == [], f"processes of the run still alive: {left}"
    # from the bytes: the manifest lists finished items only, each intact and as listed
    doc = json.loads((out / "manifest.json").read_text())
    assert doc["complete"] is False
    listed = {i["id"]: i for i in doc["items"]}
    on_disk = sorted(p.name for p in (out / "items").iterdir())
    assert set(listed) <= set(on_disk) and len(on_disk) < 10, (sorted(listed), on_disk)
    assert not (out / ".partial").exists()
    for name in on_disk:
        assert verify_bag(out / "items" / name) == [], name
    for name, rec in listed.items():
        for f, sha in rec["sha256"].items():
            assert hashlib.sha256((out / "items" / name / f).read_bytes()).hexdigest() == sha
    # the same command again finishes it: the corpus of one uninterrupted run, byte for byte
    again = subprocess.run(
        [sys.executable, "-m", "rotor_sim", "dataset", str(spec), "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert again.returncode == 0, again.stderr[-3000:]
    assert _tree(out) == whole


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_offline_scenario_bag_is_finished_on_a_stop(cpu_load, tmp_path, sig):
    # python -m rotor_sim simulate --scenario writes a bag straight from the model: a stop
    # (twice, to the whole group) ends it between two batches, every file finished
    out = tmp_path / "bag"
    run = Run(
        [sys.executable, "-m", "rotor_sim", "simulate", "--scenario", "fouling"]
        + ["--duration", "600", "--out", str(out)],
        tmp_path / "simulate.log",
    )
    end = time.monotonic() + 60
    while not (out.is_dir() and any(out.glob("*.mcap"))):
        assert run.proc.poll() is None, run.output[-3000:]
        assert time.monotonic() < end, run.output[-3000:]
        time.sleep(0.05)
    time.sleep(1.0)
    os.killpg(run.proc.pid, sig)
    time.sleep(0.05)
    os.killpg(run.proc.pid, sig)
    code = run.finish(30)
    text = run.output
    assert code == 128 + sig, f"exit {code}:\n{text[-3000:]}"
    assert f"stopped by {sig.name}" in text and "Traceback" not in text, text[-3000:]
    blocks = check_bag(out)  # from its bytes: complete, from t = 0, no gap, both planes
    assert max(blocks.values()) < 600 * 20  # stopped, not run to its end
